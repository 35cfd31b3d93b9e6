"""Run the local lobby mission with the yolo detector and with the simulated one, and compare.

For each (target placement, world seed) it writes a copy of
``plugins/yolo/missions/lobby_local_yolo.yaml`` with that world and detector, runs
``genmos run`` on it and reads ``report.json``. A run counts as a true find only when the
reported position is within ``--tolerance`` m of the cat's true centre (``error_m``; the
mission itself reports a Find more than 0.2 m off as ``false find``). Only placements that put the cat inside the
mission's region are used (0: on the tall chair, 3: on the shelf); world seeds are ones the
detector's training data never used.

    python plugins/yolo/scripts/lobby_missions.py --seeds 0 5 6
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
from pathlib import Path

import yaml

MISSION = Path(__file__).resolve().parents[1] / "missions" / "lobby_local_yolo.yaml"
DETECTORS = {
    "yolo": {"plugin": "yolo", "params": {"objects": ["cat"]}},
    "sim": {"plugin": "sim", "params": {"objects": ["cat"], "min_pixels": 30}},
}


def run(detector: str, placement: int, seed: int, workdir: Path) -> dict:
    mission = yaml.safe_load(MISSION.read_text())
    mission["name"] = f"lobby-local-{detector}-p{placement}-s{seed}"
    mission["robot"]["params"].update(target_placement=placement, seed=seed)
    mission["detector"] = DETECTORS[detector]
    path = workdir / f"{mission['name']}.yaml"
    path.write_text(yaml.safe_dump(mission, sort_keys=False))
    report = workdir / mission["name"]
    subprocess.run(
        [sys.executable, "-m", "genmos.cli", "run", str(path), "--report", str(report), "--quiet"],
        check=False,
        capture_output=True,
        timeout=1200,
    )
    return json.loads((report / "report.json").read_text())


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, nargs="+", default=[0, 5, 6])
    ap.add_argument("--placements", type=int, nargs="+", default=[0, 3])
    ap.add_argument("--detectors", nargs="+", default=["yolo", "sim"])
    ap.add_argument("--tolerance", type=float, default=0.3)
    args = ap.parse_args()
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for det in args.detectors:
            for p in args.placements:
                for s in args.seeds:
                    r = run(det, p, s, Path(tmp))
                    found = [f for f in r.get("found", []) if f["id"] == "cat"]
                    err = found[0]["error_m"] if found else None
                    ok = err is not None and err <= args.tolerance
                    rows.append((det, p, s, r["status"], err, r.get("total_s"), ok))
                    print(
                        f"{det:5s} placement {p} seed {s}: {r['status']:8s} error {err if err is None else round(err, 3)} m, "
                        f"{r.get('total_s', 0):.1f} s -> {'found' if ok else 'not found'}",
                        flush=True,
                    )
    for det in args.detectors:
        mine = [r for r in rows if r[0] == det]
        print(
            f"{det}: {sum(r[6] for r in mine)}/{len(mine)} true finds (error <= {args.tolerance} m)"
        )


if __name__ == "__main__":
    main()
