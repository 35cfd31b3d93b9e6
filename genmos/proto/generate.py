"""Regenerates the Python code of ``genmos.proto`` (``python -m genmos.proto.generate``).

The files are written next to the ``.proto`` (``genmos_pb2.py``, ``genmos_pb2.pyi``,
``genmos_pb2_grpc.py``) and committed, so installing genmos needs no protoc. The staleness test
calls :func:`generate` into a temporary directory and compares with :func:`normalise`, which
blanks the lines that only record the generator's version.
"""

from __future__ import annotations

import re
import sys
from pathlib import Path

PROTO_DIR = Path(__file__).resolve().parent
PACKAGE_ROOT = PROTO_DIR.parent.parent  # the directory holding the ``genmos`` package
PROTO_FILE = "genmos/proto/genmos.proto"
GENERATED = ("genmos_pb2.py", "genmos_pb2.pyi", "genmos_pb2_grpc.py")

# Lines that carry only the generator's version: a different grpcio-tools patch release must not
# count as "stale", a change of the .proto or of the generated code's shape must.
_VERSION_LINES = re.compile(
    r"^(# Protobuf Python Version:.*|GRPC_GENERATED_VERSION = .*|\s*\d+,\s*$)$", re.MULTILINE
)


def generate(out_root: Path) -> list[Path]:
    """Run protoc (from grpcio-tools) on the .proto; returns the generated files under ``out_root``."""
    try:
        from grpc_tools import protoc
    except ModuleNotFoundError as exc:  # grpcio-tools is a test/dev dependency only
        raise RuntimeError(
            "grpcio-tools is needed to regenerate: pip install -e '.[test]'"
        ) from exc
    import grpc_tools

    out_root = Path(out_root)
    out_root.mkdir(parents=True, exist_ok=True)
    well_known = Path(grpc_tools.__file__).parent / "_proto"
    args = [
        "grpc_tools.protoc",
        f"--proto_path={PACKAGE_ROOT}",
        f"--proto_path={well_known}",
        f"--python_out={out_root}",
        f"--pyi_out={out_root}",
        f"--grpc_python_out={out_root}",
        PROTO_FILE,
    ]
    code = protoc.main(args)
    if code != 0:
        raise RuntimeError(f"protoc failed with exit code {code} on {PROTO_FILE}")
    out_dir = out_root / "genmos" / "proto"
    return [out_dir / name for name in GENERATED]


def normalise(text: str) -> str:
    """Generated code with the generator-version lines blanked (for the staleness comparison)."""
    return _VERSION_LINES.sub("<version>", text)


def main() -> int:
    import shutil
    import tempfile

    with tempfile.TemporaryDirectory() as tmp:
        for path in generate(Path(tmp)):
            shutil.copyfile(path, PROTO_DIR / path.name)
            print(f"wrote {PROTO_DIR / path.name}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
