"""One definition per config section: the schema, the agents, CreatePlanner and the docs agree,
and the bounds refuse at validation what the build would refuse or mishandle."""

from __future__ import annotations

import dataclasses
import math
import re
from pathlib import Path
from typing import Any

import pytest
import yaml
from pydantic import BaseModel
from pydantic_core import PydanticUndefined

from genmos.global2d.config import RUNTIME_FIELDS, HierarchicalConfig
from genmos.local3d.config import LocalSearchConfig, PlannerConfig
from genmos.mission.build import agent_config_from_dict, hierarchical_config, local_config
from genmos.mission.schema import AgentSpec, Hierarchical, Mission, MissionError, PriorSpec, parse
from genmos.server.agents import planner_from_dict
from genmos.spec import _unwrap_model

DOCS = Path(__file__).parents[1] / "docs" / "missions.md"


def errors_of(search: dict | None = None, **top) -> list[str]:
    data = {"targets": [{"id": "cup"}], **top}
    if search is not None:
        data["search"] = search
    with pytest.raises(MissionError) as err:
        parse(data, AgentSpec)
    return err.value.errors


@pytest.mark.parametrize(
    ("search", "expected"),
    [
        ({"octree_size": 4096}, "search.octree_size: expected a power of 2 at most 1024"),
        ({"octree_size": 2048}, "search.octree_size: expected a power of 2 at most 1024"),
        ({"resolution": math.inf}, "search.resolution: input should be a finite number"),
        ({"resolution": 1e-6}, "search.resolution: expected a side from 0.001 to 10.0 m"),
        ({"resolution": 50.0}, "search.resolution: expected a side from 0.001 to 10.0 m"),
        ({"view_graph": {"inflation": math.inf}}, "search.view_graph.inflation: input should be a finite number"),
        ({"view_graph": {"inflation": 20}}, "search.view_graph.inflation: expected a number <= 10"),
        ({"camera": {"far": 1e9}}, "search.camera.far: expected a number <= 100.0"),
        ({"motion": {"speed": math.inf}}, "search.motion.speed: input should be a finite number"),
        ({"motion": {"turn_speed": math.nan}}, "search.motion.turn_speed: input should be a finite number"),
        ({"planner": {"num_sims": 10**8}}, "search.planner.num_sims: expected a number <= 100000"),
        ({"planner": {"max_depth": 10**4}}, "search.planner.max_depth: expected a number <= 200"),
        ({"planner": {"planning_time": 1e6}}, "search.planner.planning_time: expected a number <= 600.0"),
        ({"find_angle_deg": math.inf}, "search.find_angle_deg: input should be a finite number"),
        (
            {"mode": "hierarchical", "hierarchical": {"cell_size": 1e-6}},
            "search.hierarchical.cell_size: expected a side from 0.001 to 10.0 m",
        ),
        (
            {"mode": "hierarchical", "hierarchical": {"local_octree_size": 2048}},
            "search.hierarchical.local_octree_size: expected a power of 2 at most 1024",
        ),
        (
            {"mode": "hierarchical", "hierarchical": {"map_resolution": math.inf}},
            "search.hierarchical.map_resolution: input should be a finite number",
        ),
        (
            {"mode": "hierarchical", "hierarchical": {"planner": {"num_sims": 10**7}}},
            "search.hierarchical.planner.num_sims: expected a number <= 100000",
        ),
    ],
)  # fmt: skip
def test_bounds_name_the_field_and_the_bound(search, expected):
    errors = errors_of(search)
    assert len(errors) == 1 and errors[0].startswith(expected), errors


@pytest.mark.parametrize(
    ("changes", "field"),
    [
        ({"octree_size": 2048}, "octree_size"),
        ({"resolution": 1e-6}, "resolution"),
        ({"resolution": math.inf}, "resolution"),
        ({"find_angle_deg": math.nan}, "find_angle_deg"),
    ],
)
def test_the_agents_config_refuses_what_the_schema_refuses(changes, field):
    # one definition: the build cannot accept a value validation refused, nor the reverse
    base = LocalSearchConfig(targets=())
    with pytest.raises(ValueError, match=field):
        dataclasses.replace(base, **changes)
    with pytest.raises(ValueError, match=field):
        LocalSearchConfig(targets=(), **changes)


def test_bounds_at_their_limit_pass():
    spec = parse(
        {
            "targets": [{"id": "cup"}],
            "search": {
                "octree_size": 1024,
                "resolution": 0.001,
                "camera": {"far": 100},
                "planner": {"num_sims": 100000, "max_depth": 200, "planning_time": 600.0},
            },
        },
        AgentSpec,
    )
    config = local_config(spec)
    assert (config.octree_size, config.resolution, config.camera.far) == (1024, 0.001, 100.0)


def test_a_groundtruth_position_outside_the_area_is_refused_at_validation():
    area = {"bounds": {"min": [0, 0, 0], "max": [4, 4, 2]}}
    prior = {"name": "groundtruth", "params": {"position": [5.0, 1.0, 0.5]}}
    errors = errors_of(area=area, targets=[{"id": "cup", "prior": prior}])
    assert errors == [
        "targets[0].prior.params.position: [5.0, 1.0, 0.5] lies outside the search area "
        "(area.bounds min [0.0, 0.0, 0.0], max [4.0, 4.0, 2.0]); fix the position or the bounds"
    ]
    inside = {"name": "groundtruth", "params": {"position": [1.0, 1.0, 0.5]}}
    parse({"targets": [{"id": "cup", "prior": inside}], "area": area}, AgentSpec)
    # without bounds the area is known only at build time: the prior checks it there
    parse({"targets": [{"id": "cup", "prior": prior}]}, AgentSpec)


def test_the_sections_are_the_agents_own_classes():
    spec = parse({"targets": [{"id": "cup"}], "search": {"planner": {"num_sims": 7}}}, AgentSpec)
    config = local_config(spec)
    assert config.planner is spec.search.planner and isinstance(config.planner, PlannerConfig)
    assert config.view_graph is spec.search.view_graph
    assert config.detector is spec.search.detector_model
    # CreatePlanner takes the same section and returns it as the agent uses it
    assert planner_from_dict({"num_sims": 7}) == spec.search.planner


def test_the_hierarchical_section_is_hierarchical_config_with_one_default_each():
    shared = [k for k in HierarchicalConfig.__pydantic_fields__ if k not in RUNTIME_FIELDS]
    assert set(Hierarchical.model_fields) == {*shared, "local_octree_size", "local_resolution"}
    section, config = Hierarchical(), HierarchicalConfig(targets=())
    for name in shared:
        assert getattr(section, name) == getattr(config, name), name
    assert section.planner.num_sims == 1000  # the global planner's default, written once
    assert (section.local_octree_size, section.local_resolution) == (
        config.local.octree_size,
        config.local.resolution,
    )
    spec = parse({"targets": [{"id": "cat"}], "search": {"mode": "hierarchical"}}, AgentSpec)
    mapped = hierarchical_config(spec, local_config(spec))
    assert mapped == HierarchicalConfig(targets=mapped.targets, local=mapped.local)


def test_mission_camera_and_motion_map_onto_the_agents_units():
    c = agent_config_from_dict(
        {
            "targets": [{"id": "cup"}],
            "search": {"motion": {"turn_speed": 90}, "camera": {"fov_deg": 45}},
        }
    )
    assert c.motion.turn_speed == pytest.approx(math.pi / 2) and c.camera.fov == 45
    default = agent_config_from_dict({"targets": [{"id": "cup"}]})
    assert default.motion.turn_speed == pytest.approx(
        LocalSearchConfig(targets=()).motion.turn_speed
    )


# --- the docs table ------------------------------------------------------------------------------


def doc_rows() -> dict[str, str]:
    rows = {}
    for line in DOCS.read_text(encoding="utf-8").splitlines():
        m = re.match(r"\|\s*`([^`]+)`\s*\|([^|]*)\|", line)
        if m:
            rows[m.group(1)] = m.group(2).strip()
    return rows


def leaf_fields(model: type[BaseModel], prefix: str = ""):
    """(path, FieldInfo, is_section) of every key of a mission, as the docs name them."""
    for name, info in model.model_fields.items():
        path = f"{prefix}{name}"
        sub = _unwrap_model(info.annotation)
        if name == "targets" and prefix == "":
            yield path, info, True
            yield from leaf_fields(sub, "targets[i].")
            continue
        yield path, info, sub is not None
        if sub is not None and path != "search.hierarchical.planner":
            yield from leaf_fields(sub, path + ".")


def _default(info) -> Any:
    if info.default_factory is not None:
        return info.default_factory()
    return info.default


def _same(doc: Any, real: Any) -> bool:
    if isinstance(real, bool) or isinstance(doc, bool):
        return doc is real
    if isinstance(real, int | float) and isinstance(doc, int | float):
        return math.isclose(doc, real, rel_tol=1e-3)
    if isinstance(real, tuple | list) and isinstance(doc, list):
        return len(doc) == len(real) and all(_same(a, b) for a, b in zip(doc, real))
    return doc == real


def _code(cell: str) -> Any:
    text = cell.strip()[1:-1]
    try:
        return float(text) if re.fullmatch(r"-?\d+(\.\d+)?e-?\d+", text) else yaml.safe_load(text)
    except yaml.YAMLError:
        return text


# keys whose default the docs give in another form than the value, and that form
DOCUMENTED_AS = {
    "targets[i].prior": "`uniform`",  # a PriorSpec, written as its name (the short form)
    "output": "`reports/<name>`",  # None: the runner's choice from the name
}


def test_the_docs_table_lists_every_key_with_its_real_default():
    rows = doc_rows()
    problems = []
    assert _default(Mission.model_fields["targets"]) is PydanticUndefined
    assert PriorSpec().name == "uniform" and Mission.model_fields["output"].default is None
    for path, info, is_section in leaf_fields(Mission):
        if path not in rows:
            problems.append(f"{path}: missing from docs/missions.md")
            continue
        cell = rows[path]
        default = _default(info)
        if path in DOCUMENTED_AS:
            if cell != DOCUMENTED_AS[path]:
                problems.append(f"{path}: the docs say {cell!r}, not {DOCUMENTED_AS[path]!r}")
        elif default is PydanticUndefined:
            if cell != "required":
                problems.append(f"{path}: required, the docs say {cell!r}")
        elif path == "search.hierarchical.planner":
            given = dict(re.findall(r"(\w+): ([\d.]+)", cell.split("`")[1]))
            base = PlannerConfig().model_dump()
            differs = {k for k, v in default.model_dump().items() if v != base[k]}
            if set(given) != differs or any(
                not _same(float(v), getattr(default, k)) for k, v in given.items()
            ):
                problems.append(f"{path}: the docs say {cell!r}, the default is {default!r}")
        elif is_section or isinstance(default, BaseModel) or default is None:
            if re.fullmatch(r"`[^`]*`", cell) and _code(cell) is not None:
                problems.append(f"{path}: no value by default, the docs say {cell!r}")
        elif not re.fullmatch(r"`[^`]*`", cell) or not _same(_code(cell), default):
            problems.append(f"{path}: the default is {default!r}, the docs say {cell!r}")
    assert problems == []


def test_the_docs_table_names_no_key_that_does_not_exist():
    known = {path for path, _, _ in leaf_fields(Mission)}
    tops = {name for name in Mission.model_fields} | {"targets[i]"}
    stale = [k for k in doc_rows() if k.split(".")[0] in tops and k not in known]
    assert stale == []


def test_two_fields_out_of_order_are_named_with_their_values():
    from genmos.sections import check_less
    from genmos.sim.params import MappingParams, SimRobotParams

    check_less("near", 0.1, "far", 2.0)
    for low, high in ((2.0, 1.0), (1.0, 1.0)):
        with pytest.raises(ValueError, match=rf"^near \({low}\) must be < far \({high}\)$"):
            check_less("near", low, "far", high)
    with pytest.raises(ValueError, match=r"min_height \(2.0\) must be < max_height \(1.0\)"):
        SimRobotParams(min_height=2, max_height=1)
    with pytest.raises(ValueError, match=r"near \(5.0\) must be < far \(4.0\)"):
        MappingParams(near=5, far=4)
