"""Runs a plugin's own tests (``plugins/<name>/tests``) in the main pytest run, whose testpaths
is only tests/.

Each ``tests/test_plugin_<name>.py`` is one line calling :func:`plugin_tests`, which loads the
plugin's test modules by path and returns their tests and fixtures for the shim to re-export (one
shim per plugin, so fixture names of different plugins cannot clash). If the plugin is not
installed, the one test returned skips. If pyproject's testpaths ever includes "plugins", delete
the shims and this file.
"""

from __future__ import annotations

import importlib.util
from pathlib import Path

import pytest

PLUGINS = Path(__file__).resolve().parents[1] / "plugins"


def plugin_tests(name: str) -> dict[str, object]:
    """The tests and fixtures of ``plugins/<name>/tests`` (the genmos-<name> distribution)."""
    if importlib.util.find_spec(f"genmos_{name}") is None:

        def test_installed():
            pytest.skip(f"genmos-{name} is not installed (pip install -e plugins/{name})")

        return {f"test_genmos_{name}_installed": test_installed}
    found: dict[str, object] = {}
    for path in sorted((PLUGINS / name / "tests").glob("test_*.py")):
        spec = importlib.util.spec_from_file_location(
            f"genmos_plugin_tests_{name}.{path.stem}", path
        )
        module = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(module)
        found.update({k: v for k, v in vars(module).items() if not k.startswith("__")})
    return found
