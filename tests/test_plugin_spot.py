"""Runs plugins/spot/tests (genmos-spot) in the main pytest run, whose testpaths is only tests/.

Loads each plugin test module by path and re-exports its tests and fixtures here (one shim per
plugin, so fixture names of different plugins cannot clash). Skips if genmos-spot is not
installed. If pyproject's testpaths ever includes "plugins", delete this file.
"""

from __future__ import annotations

import importlib.util
from pathlib import Path

import pytest

_TESTS = Path(__file__).resolve().parents[1] / "plugins" / "spot" / "tests"

if importlib.util.find_spec("genmos_spot") is None:

    def test_genmos_spot_installed():
        pytest.skip("genmos-spot is not installed (pip install -e plugins/spot)")

else:
    for _path in sorted(_TESTS.glob("test_*.py")):
        _spec = importlib.util.spec_from_file_location(
            f"genmos_plugin_tests_spot.{_path.stem}", _path
        )
        _module = importlib.util.module_from_spec(_spec)
        _spec.loader.exec_module(_module)
        globals().update({k: v for k, v in vars(_module).items() if not k.startswith("__")})
