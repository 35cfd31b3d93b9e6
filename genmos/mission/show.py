"""``genmos show REPORT_DIR``: open a run's rerun recording (``search.rrd``) in rerun's viewer.

With a display, the native viewer opens on the file. Without one (a server over ssh), it says
how to look: ``genmos show --web`` serves the viewer over HTTP on 127.0.0.1 (forward the port),
or copy the file to a machine with a display.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

from genmos.cliutil import add_command

RECORDING = "search.rrd"


def can_show() -> bool:
    """Whether a native viewer window can open here."""
    if sys.platform in ("darwin", "win32"):
        return True
    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


def rerun_executable() -> str | None:
    """The ``rerun`` viewer that comes with the installed rerun-sdk (next to this Python)."""
    here = Path(sys.executable).parent / ("rerun.exe" if sys.platform == "win32" else "rerun")
    return str(here) if here.exists() else shutil.which("rerun")


def find_recording(target: str | Path) -> Path | None:
    p = Path(target)
    if p.is_dir():
        p = p / RECORDING
    return p if p.is_file() else None


def how_to_look(path: Path) -> str:
    try:
        from importlib.metadata import version

        sdk = f"rerun-sdk=={version('rerun-sdk')}"
    except Exception:
        sdk = "rerun-sdk"
    return (
        f"no display here (DISPLAY / WAYLAND_DISPLAY unset), so no viewer window can open.\n"
        f"  in a browser: genmos show --web {path.parent}  (serves on 127.0.0.1:9090; over ssh:\n"
        f"                ssh -L 9090:127.0.0.1:9090 -L 9876:127.0.0.1:9876 THIS_HOST)\n"
        f"  elsewhere:    copy {path} to a machine with a display, pip install {sdk},\n"
        f"                then: rerun {path.name}"
    )


def show(target: str | Path, web: bool = False) -> int:
    path = find_recording(target)
    if path is None:
        print(
            f"{target}: no {RECORDING} here; run a mission first (genmos run MISSION --report "
            f"DIR), with recording on (it is by default)",
            file=sys.stderr,
        )
        return 1
    exe = rerun_executable()
    if exe is None:
        print("the rerun viewer is not installed: pip install rerun-sdk", file=sys.stderr)
        return 1
    if web:
        print(f"serving {path} on http://127.0.0.1:9090 (Ctrl-C to stop)")
        cmd = [exe, "--web-viewer", "--bind", "127.0.0.1", str(path)]
    elif not can_show():
        print(how_to_look(path))
        return 0
    else:
        cmd = [exe, str(path)]
    try:
        return subprocess.call(cmd)
    except KeyboardInterrupt:
        return 130


SHOW_HELP = """\
replay a run's recording in the rerun viewer

Open the recording genmos run wrote into a report folder (search.rrd) in rerun's viewer: the map,
each target's belief, the view graph, the camera with its images and detections, step by step on
the step and simulated-time timelines. Without a display it says how to look: --web serves the
viewer to a browser on 127.0.0.1.

examples:
  genmos show reports/lobby          open the lobby run's recording
  genmos show --web reports/lobby    serve it to a browser (http://127.0.0.1:9090)
"""


def register(subparsers) -> None:
    p = add_command(subparsers, "show", lambda args: show(args.report, args.web), SHOW_HELP)
    p.add_argument("report", metavar="REPORT_DIR", help="a report folder (or an .rrd file)")
    p.add_argument(
        "--web", action="store_true", help="serve the viewer to a browser on 127.0.0.1:9090"
    )
