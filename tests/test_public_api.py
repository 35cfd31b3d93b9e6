"""The public API (``genmos.__all__``) and the layering of the contract types."""

from __future__ import annotations

import subprocess
import sys

import pytest

import genmos


@pytest.mark.parametrize("name", [n for n in genmos.__all__ if n != "__version__"])
def test_every_public_name_resolves_to_its_definition(name):
    value = getattr(genmos, name)
    module = genmos._EXPORTS[name]
    assert getattr(sys.modules[module], name) is value


def test_unknown_names_are_an_attribute_error():
    with pytest.raises(AttributeError, match="no attribute 'LocalSearchAgnet'"):
        genmos.LocalSearchAgnet  # noqa: B018


def _imported_after(statement: str) -> set[str]:
    code = f"import sys; {statement}; print('\\n'.join(sorted(sys.modules)))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    return set(out.stdout.split())


def test_the_contract_floors_import_no_higher_floor():
    # the facade, the contract types and the plugin interfaces sit below local3d and global2d
    loaded = _imported_after("import genmos, genmos.types, genmos.agent, genmos.plugins.interfaces")
    high = sorted(
        m
        for m in loaded
        if m.startswith(("genmos.local3d", "genmos.global2d", "genmos.mission", "genmos.server"))
    )
    assert high == []


def test_the_agents_implement_the_facade_with_its_defaults():
    from genmos.agent import SearchAgent
    from genmos.client import RemoteSearchAgent
    from genmos.global2d.hierarchy import HierarchicalSearch
    from genmos.local3d.agent import LocalSearchAgent
    from genmos.server.echo import EchoAgent

    for cls in (LocalSearchAgent, HierarchicalSearch, EchoAgent, RemoteSearchAgent):
        assert SearchAgent in cls.__mro__
        for member in ("belief_grid", "set_planner", "update_search_region"):
            assert callable(getattr(cls, member))


def test_the_server_builds_agents_without_the_mission_runner():
    # CreateAgent / CreatePlanner parse and build through genmos.spec and genmos.factory
    statement = (
        "from genmos.server.agents import GenmosBuilder, planner_from_dict; "
        "from genmos.geometry import Pose; "
        "b = GenmosBuilder(); p = b.parse({'targets': [{'id': 'cup'}], "
        "'search': {'octree_size': 8, 'planner': {'kind': 'greedy'}}, "
        "'area': {'bounds': {'min': [0, 0, 0], 'max': [1.6, 1.6, 0.8]}}}); "
        "b.build(b.with_planner(p, planner_from_dict({'kind': 'random'})), None, Pose([0.8, 0.8, 0.5]), None)"
    )
    loaded = _imported_after(statement)
    assert "genmos.factory" in loaded and "genmos.local3d.agent" in loaded
    assert sorted(m for m in loaded if m.startswith("genmos.mission")) == []


def test_no_server_module_imports_the_mission_package():
    import ast
    from pathlib import Path

    server = Path(genmos.__file__).parent / "server"
    offenders = []
    for path in sorted(server.glob("*.py")):
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            names = []
            if isinstance(node, ast.ImportFrom) and node.module:
                names = [node.module]
            elif isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            offenders += [f"{path.name}: {n}" for n in names if n.startswith("genmos.mission")]
    assert offenders == []
