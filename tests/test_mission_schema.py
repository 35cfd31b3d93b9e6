"""Mission file validation: each broken fixture gives the exact messages written in its header."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from genmos.mission.schema import Mission, MissionError, load_mission, parse, read_yaml

FIXTURES = Path(__file__).parent / "fixtures" / "missions"
BROKEN = sorted(p for p in FIXTURES.glob("*.yaml") if not p.name.startswith("valid"))
DOCS = Path(__file__).parent.parent / "docs" / "missions.md"


def expectations(path: Path) -> list[str]:
    return [m.group(1) for m in re.finditer(r"^# expect: (.+)$", path.read_text(), re.M)]


@pytest.mark.parametrize("path", BROKEN, ids=lambda p: p.stem)
def test_broken_mission_gives_exact_messages(path):
    expected = expectations(path)
    assert expected, f"{path.name} has no '# expect:' line"
    with pytest.raises(MissionError) as err:
        load_mission(path)
    errors = err.value.errors
    for text in expected:
        assert any(text in e for e in errors), f"{text!r} not in {errors}"
    assert len(errors) == len(expected), errors  # nothing unexpected either
    assert str(path.name) in str(err.value)


def test_there_are_many_broken_fixtures():
    assert len(BROKEN) >= 20


def test_valid_missions_load_with_their_values():
    m = load_mission(FIXTURES / "valid_full.yaml")
    assert m.name == "kitchen" and m.seed == 7 and m.robot.params == {"scenario": "kitchen"}
    assert m.targets[1].size == (0.14, 0.08, 0.10)
    assert m.targets[0].prior.name == "occupancy" and m.targets[0].prior.params == {}
    assert m.targets[1].prior.params == {"position": [1.0, 2.0, 0.7]}
    assert m.search.camera.fov_deg == 53 and m.search.view_graph.degree == (2, 4)
    assert m.budget.move_retries == 1

    minimal = load_mission(FIXTURES / "valid_minimal.yaml")
    assert (
        minimal.budget.time_s == 180
        and minimal.budget.steps == 100
        and minimal.area.point_cloud == "robot"
    )
    assert (
        minimal.search.mode == "local"
        and minimal.search.hierarchical is None
        and minimal.server is None
    )

    h = load_mission(FIXTURES / "valid_hierarchical.yaml")
    assert h.search.hierarchical.cell_size == 0.25 and h.server == "127.0.0.1:50051"


def test_hierarchical_mode_gets_default_section():
    m = parse(
        {
            "robot": {"plugin": "a"},
            "detector": {"plugin": "b"},
            "targets": [{"id": "x"}],
            "search": {"mode": "hierarchical"},
        },
        Mission,
    )
    h = m.search.hierarchical
    assert (h.cell_size, h.local_octree_size, h.local_resolution) == (0.3, 32, 0.1)


def test_docs_example_is_a_valid_mission():
    text = DOCS.read_text()
    blocks = re.findall(r"```yaml\n(.*?)```", text, re.S)
    assert blocks, "docs/missions.md must hold a yaml example"
    data, node = read_yaml(blocks[0], "docs example")
    mission = parse(data, Mission, node=node, filename="docs example")
    assert mission.targets


def test_every_schema_key_is_documented():
    text = DOCS.read_text()

    seen: set[type] = set()

    def keys(model, prefix=""):
        """Every key path; a section type met twice (a planner) is documented once."""
        from genmos.mission.schema import _unwrap_model

        seen.add(model)
        for name, field in model.model_fields.items():
            yield prefix + name
            sub = _unwrap_model(field.annotation)
            if sub is not None and sub not in seen:
                is_list = getattr(field.annotation, "__origin__", None) is list
                yield from keys(sub, prefix + name + ("[i]." if is_list else "."))

    missing = [k for k in keys(Mission) if f"`{k}`" not in text]
    assert not missing, f"undocumented keys in docs/missions.md: {missing}"


def test_errors_do_not_depend_on_dict_order_and_name_the_path():
    data = {
        "targets": [{"id": "a", "size": [1, 2]}],
        "detector": {"plugin": "d"},
        "robot": {"plugin": "r"},
    }
    with pytest.raises(MissionError) as err:
        parse(data, Mission)
    assert err.value.errors == [
        "targets[0].size: expected 3 positive numbers in metres, got [1, 2]"
    ]
