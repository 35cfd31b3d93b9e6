"""Plugin discovery, hook validation, conflicts and the built-in priors."""

from __future__ import annotations

import json
import sys
import textwrap
import types

import numpy as np
import pytest

from genmos.local3d.grid import VoxelGrid
from genmos.plugins import builtin, hookimpl
from genmos.plugins.interfaces import PriorContext, RobotDriver
from genmos.plugins.manager import (
    PluginConflictError,
    PluginLoadError,
    UnknownPluginError,
    discover,
)


def make_dist(root, dist: str, version: str, module: str, source: str, group: str = "genmos"):
    """A fake installed distribution: ``<dist>-<version>.dist-info`` plus a plugin module."""
    info = root / f"{dist}-{version}.dist-info"
    info.mkdir()
    (info / "METADATA").write_text(f"Metadata-Version: 2.1\nName: {dist}\nVersion: {version}\n")
    (info / "entry_points.txt").write_text(f"[{group}]\n{dist} = {module}\n")
    (root / f"{module}.py").write_text(textwrap.dedent(source))


GROUP = "genmos_test_plugins"
ROBOT_SRC = """
    from genmos.plugins import hookimpl
    from genmos.plugins.interfaces import RobotDriver

    class Bot(RobotDriver):
        def __init__(self, params):
            self.params = params
        def connect(self): pass
        def camera_pose(self): raise NotImplementedError
        def camera_model(self): raise NotImplementedError
        def point_cloud(self, region=None): raise NotImplementedError
        def move_to(self, viewpoint, timeout_s=60.0): raise NotImplementedError
        def capture(self): raise NotImplementedError

    @hookimpl
    def genmos_robot_drivers():
        return {NAME: Bot}
"""


@pytest.fixture
def site(tmp_path, monkeypatch):
    """A directory on sys.path where fake distributions can be installed."""
    monkeypatch.syspath_prepend(str(tmp_path))
    yield tmp_path
    for name in [m for m in sys.modules if m.startswith("fake_")]:
        del sys.modules[name]


def test_builtin_priors_come_from_the_entry_point():
    registry = discover()
    names = registry.names("prior")
    assert {"uniform", "occupancy", "support", "groundtruth", "from-file"} <= set(names)
    info = registry.get("prior", "uniform")
    assert info.source.distribution == "genmos" and info.source.plugin == "genmos:builtin"
    assert info.source.version  # taken from the installed metadata


def test_fake_distribution_is_discovered_with_name_and_version(site):
    make_dist(
        site, "fakebot", "1.2.3", "fake_bot", "NAME = 'fakebot'\n" + textwrap.dedent(ROBOT_SRC)
    )
    registry = discover()
    info = registry.get("robot", "fakebot")
    assert (info.source.distribution, info.source.version) == ("fakebot", "1.2.3")
    driver = registry.robot_driver("fakebot", {"host": "x"})
    assert isinstance(driver, RobotDriver) and driver.params == {"host": "x"}


def test_two_distributions_claiming_one_name_is_an_error_naming_both(site):
    src = "NAME = 'twin'\n" + textwrap.dedent(ROBOT_SRC)
    # a private group: independent of whatever else is installed in this environment
    make_dist(site, "alpha-robots", "1.0", "fake_alpha", src, group=GROUP)
    make_dist(site, "beta-robots", "2.0", "fake_beta", src, group=GROUP)
    registry = discover(group=GROUP)
    with pytest.raises(PluginConflictError) as err:
        registry.get("robot", "twin")
    msg = str(err.value)
    assert "alpha-robots 1.0" in msg and "beta-robots 2.0" in msg and "'twin'" in msg
    assert "uninstall" in msg.lower()
    with pytest.raises(PluginConflictError, match="alpha-robots"):
        discover(group=GROUP, strict=True)


def test_broken_entry_point_names_its_distribution(site):
    make_dist(site, "crashy", "0.1", "fake_crashy", "import not_a_real_module_xyz\n", group=GROUP)
    make_dist(
        site,
        "fine",
        "0.2",
        "fake_fine",
        "from genmos.plugins.builtin import genmos_priors\n",
        group=GROUP,
    )
    registry = discover(group=GROUP)
    [broken] = [b for b in registry.broken if b.source.distribution == "crashy"]
    assert "not_a_real_module_xyz" in broken.error and "fake_crashy" in broken.error
    with pytest.raises(UnknownPluginError) as err:
        registry.get("robot", "crashy")
    assert "crashy 0.1" in str(err.value) and "failed to load" in str(err.value)
    with pytest.raises(PluginLoadError, match="distribution crashy 0.1"):
        discover(group=GROUP, strict=True)
    assert "uniform" in registry.names("prior")  # the healthy plugins still work


def test_unknown_name_lists_what_is_installed():
    registry = discover(entry_points=False, plugins=[builtin])
    with pytest.raises(UnknownPluginError) as err:
        registry.get("prior", "unifrom")
    msg = str(err.value)
    assert "'unifrom'" in msg
    for name in ("uniform", "occupancy", "groundtruth", "from-file"):
        assert name in msg
    with pytest.raises(UnknownPluginError, match="installed robot drivers: none"):
        registry.robot_driver("spot")
    with pytest.raises(ValueError, match="plugin kind"):
        registry.get("camera", "x")


def test_misspelt_hook_is_reported_even_without_marker():
    plugin = types.ModuleType("fake_typo")

    def genmos_robot_driver():  # missing the final "s"
        return {}

    plugin.genmos_robot_driver = genmos_robot_driver
    registry = discover(entry_points=False, plugins=[plugin])
    [broken] = registry.broken
    assert "unknown hook 'genmos_robot_driver'" in broken.error
    assert "genmos_robot_drivers" in broken.error  # the fix: the known names


def test_hook_with_arguments_the_spec_lacks_is_rejected():
    plugin = types.ModuleType("fake_args")

    @hookimpl
    def genmos_detectors(config):
        return {}

    plugin.genmos_detectors = genmos_detectors
    registry = discover(entry_points=False, plugins=[plugin])
    [broken] = registry.broken
    assert "invalid hook implementation" in broken.error and "config" in broken.error


@pytest.mark.parametrize(
    ("provided", "problem"),
    [
        (["sim"], "must return a dict"),
        ({"sim": 3}, "non-callable factory for 'sim'"),
        ({"-bad": dict}, "invalid name '-bad'"),
    ],
)
def test_hook_results_are_validated(provided, problem):
    plugin = types.ModuleType("fake_bad")
    plugin.genmos_robot_drivers = hookimpl(lambda: provided)
    registry = discover(entry_points=False, plugins=[plugin])
    [broken] = registry.broken
    assert problem in broken.error and "genmos_robot_drivers()" in broken.error
    assert registry.names("robot") == []


def test_hook_that_raises_is_reported():
    plugin = types.ModuleType("fake_raise")

    @hookimpl
    def genmos_priors():
        raise RuntimeError("no licence")

    plugin.genmos_priors = genmos_priors
    registry = discover(entry_points=False, plugins=[plugin, builtin])
    assert any("no licence" in b.error for b in registry.broken)
    assert "uniform" in registry.names("prior")


def test_factory_must_return_the_right_kind():
    plugin = types.ModuleType("fake_wrongkind")
    plugin.genmos_detectors = hookimpl(lambda: {"fake": lambda params: object()})
    registry = discover(entry_points=False, plugins=[plugin])
    with pytest.raises(PluginLoadError, match="returned object, not a .*Detector"):
        registry.detector("fake")


def test_plugins_cli_json_and_exit_code(monkeypatch, capsys):
    from genmos import cli
    from genmos.plugins import manager

    monkeypatch.setattr(
        manager, "discover", lambda: discover(entry_points=False, plugins=[builtin])
    )
    assert cli.main(["plugins", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    names = {(p["name"], p["kind"]) for p in out["plugins"]}
    assert ("uniform", "prior") in names and out["broken"] == [] and out["conflicts"] == []
    assert set(out["plugins"][0]) == {"name", "kind", "distribution", "version", "plugin"}

    bad = types.ModuleType("fake_bad_cli")
    bad.genmos_priors = hookimpl(lambda: ["x"])
    monkeypatch.setattr(
        manager, "discover", lambda: discover(entry_points=False, plugins=[builtin, bad])
    )
    assert cli.main(["plugins"]) == 1
    captured = capsys.readouterr()
    assert "uniform" in captured.out and "fake_bad_cli" in captured.err


# --- built-in priors ---------------------------------------------------------------------------


class FakeOccupancy:
    def __init__(self, dense0: np.ndarray):
        self.d0 = dense0

    def dense(self, level: int = 0) -> np.ndarray:
        s, k = self.d0.shape[0] >> level, 1 << level
        return self.d0.reshape(s, k, s, k, s, k).any(axis=(1, 3, 5))


def context(size: int = 8, occupancy=None, mask=None) -> PriorContext:
    grid = VoxelGrid((0.0, 0.0, 0.0), 0.1, size)
    mask = np.ones((size,) * 3, dtype=bool) if mask is None else mask
    return PriorContext("cup", grid, mask, occupancy)


def test_uniform_prior_and_its_params():
    assert np.all(builtin.UniformPrior({}).values(context()) == 1.0)
    with pytest.raises(ValueError, match="prior 'uniform': unknown param"):
        builtin.UniformPrior({"weight": 2})


def test_occupancy_prior_raises_whole_level2_nodes():
    occ = np.zeros((8, 8, 8), dtype=bool)
    occ[5, 1, 2] = True  # lies in level-2 node (1, 0, 0)
    values = builtin.OccupancyPrior({"weight": 50}).values(context(occupancy=FakeOccupancy(occ)))
    assert np.all(values[4:8, 0:4, 0:4] == 50.0)
    values[4:8, 0:4, 0:4] = 1.0
    assert np.all(values == 1.0)
    assert np.all(builtin.OccupancyPrior({}).values(context()) == 1.0)  # no map: uniform
    with pytest.raises(ValueError, match="level must be an integer"):
        builtin.OccupancyPrior({"level": 1.5})
    with pytest.raises(ValueError, match="weight must be > 0"):
        builtin.OccupancyPrior({"weight": -1})


def test_support_prior_raises_the_top_of_each_surface_and_the_voxels_above():
    occ = np.zeros((8, 8, 8), dtype=bool)
    occ[2, 3, 1:4] = True  # a post: its top voxel is (2, 3, 3)
    values = builtin.SupportPrior({"weight": 30, "above": 2}).values(
        context(occupancy=FakeOccupancy(occ))
    )
    assert values[2, 3, 3] == values[2, 3, 4] == values[2, 3, 5] == 30.0
    assert values[2, 3, 2] == values[2, 3, 6] == 1.0  # inside the post; three above its top
    assert (values == 30.0).sum() == 3
    assert np.all(builtin.SupportPrior({}).values(context()) == 1.0)  # no map: uniform
    with pytest.raises(ValueError, match="above must be an integer"):
        builtin.SupportPrior({"above": -1})
    with pytest.raises(ValueError, match="prior 'support': unknown param"):
        builtin.SupportPrior({"level": 2})


def test_support_prior_area_power_shares_the_surface_weight_between_surfaces():
    occ = np.zeros((8, 8, 8), dtype=bool)
    occ[:, :, 0] = True  # a floor of 64 top voxels...
    occ[2, 3, 1:4] = True  # ...and a post (its top voxel (2, 3, 3) hides one of them)
    ctx = context(occupancy=FakeOccupancy(occ))
    values = builtin.SupportPrior({"weight": 30, "above": 0, "area_power": 0.0}).values(ctx)
    floor = values[:, :, 0][values[:, :, 0] > 1].sum()
    assert values[2, 3, 3] == pytest.approx(floor)  # two surfaces, equally likely
    assert (values > 1).sum() == 64 and values[values > 1].sum() == pytest.approx(30 * 64)
    same = builtin.SupportPrior({"weight": 30, "above": 0, "area_power": 1}).values(ctx)
    np.testing.assert_array_equal(
        same, builtin.SupportPrior({"weight": 30, "above": 0}).values(ctx)
    )
    with pytest.raises(ValueError, match="area_power must be in"):
        builtin.SupportPrior({"area_power": 1.5})
    with pytest.raises(ValueError, match="area_power must be >= 0"):
        builtin.SupportPrior({"area_power": -0.1})


def test_groundtruth_prior_puts_prob_on_the_true_voxel():
    mask = np.zeros((8, 8, 8), dtype=bool)
    mask[:, :, :4] = True
    values = builtin.GroundTruthPrior({"position": [0.35, 0.15, 0.25]}).values(context(mask=mask))
    probs = np.where(mask, values, 0) / np.where(mask, values, 0).sum()
    assert probs[3, 1, 2] == pytest.approx(0.99)
    assert np.unravel_index(np.argmax(probs), probs.shape) == (3, 1, 2)
    with pytest.raises(ValueError, match="outside the search region"):
        builtin.GroundTruthPrior({"position": [0.35, 0.15, 0.65]}).values(context(mask=mask))
    with pytest.raises(ValueError, match="needs params.position"):
        builtin.GroundTruthPrior({})
    with pytest.raises(ValueError, match="position must be 3 numbers"):
        builtin.GroundTruthPrior({"position": [1, "a", 2]})
    with pytest.raises(ValueError, match="unknown param"):
        builtin.GroundTruthPrior({"position": [0, 0, 0], "prob": 0.5})


def test_file_prior_npy_and_npz(tmp_path):
    dense = np.random.default_rng(0).random((8, 8, 8))
    np.save(tmp_path / "p.npy", dense)
    assert np.array_equal(
        builtin.FilePrior({"path": str(tmp_path / "p.npy")}).values(context()), dense
    )
    with pytest.raises(
        ValueError, match=r"shape \(8, 8, 8\) does not match the octree \(4, 4, 4\)"
    ):
        builtin.FilePrior({"path": str(tmp_path / "p.npy")}).values(context(size=4))

    np.savez(
        tmp_path / "p.npz",
        points=[[0.05, 0.05, 0.05], [0.06, 0.04, 0.01], [5, 5, 5]],
        values=[2.0, 3.0, 9.0],
    )
    values = builtin.FilePrior({"path": str(tmp_path / "p.npz"), "default": 0.5}).values(context())
    assert values[0, 0, 0] == 5.0 and values[1, 1, 1] == 0.5
    with pytest.raises(ValueError, match="does not exist"):
        builtin.FilePrior({"path": str(tmp_path / "missing.npy")})
    with pytest.raises(ValueError, match="must end in .npy or .npz"):
        builtin.FilePrior({"path": str(tmp_path / "p.txt")})


def test_occupancy_prior_above_raises_the_node_over_a_surface_that_ends_a_node():
    occ = np.zeros((8, 8, 8), dtype=bool)
    occ[5, 1, 3] = (
        True  # the top voxel of level-2 node (1, 0, 0): an object on it sits in (1, 0, 1)
    )
    fake = FakeOccupancy(occ)
    paper = builtin.OccupancyPrior({"weight": 50}).values(context(occupancy=fake))
    assert np.all(paper[4:8, 0:4, 4:8] == 1.0)  # the paper's: the node over it stays ordinary
    same = builtin.OccupancyPrior({"weight": 50, "above": 0}).values(context(occupancy=fake))
    np.testing.assert_array_equal(same, paper)
    raised = builtin.OccupancyPrior({"weight": 50, "above": 1}).values(context(occupancy=fake))
    expected = paper.copy()
    expected[4:8, 0:4, 4:8] = 50.0
    np.testing.assert_array_equal(raised, expected)
    # a voxel not at a node's top: one voxel over it stays in the same node, nothing changes
    occ2 = np.zeros((8, 8, 8), dtype=bool)
    occ2[5, 1, 1] = True
    fake2 = FakeOccupancy(occ2)
    np.testing.assert_array_equal(
        builtin.OccupancyPrior({"above": 1}).values(context(occupancy=fake2)),
        builtin.OccupancyPrior({}).values(context(occupancy=fake2)),
    )
    # the top layer of the map: nothing over it to raise, no wrap-around
    occ3 = np.zeros((8, 8, 8), dtype=bool)
    occ3[0, 0, 7] = True
    top = builtin.OccupancyPrior({"above": 3}).values(context(occupancy=FakeOccupancy(occ3)))
    assert np.all(top[0:4, 0:4, 4:8] == 100.0) and np.all(top[:, :, 0:4] == 1.0)
    for bad in (-1, 1.5, True, 65):
        with pytest.raises(ValueError, match="prior 'occupancy': above must be an integer"):
            builtin.OccupancyPrior({"above": bad})


def test_bench_paper_takes_occupancy_above_for_the_occupancy_rows_only():
    import argparse

    from genmos.bench import paper

    parser = argparse.ArgumentParser()
    paper.add_search_arguments(parser)
    search = paper.search_overrides(parser.parse_args(["--occupancy-above", "1"]))
    assert search == {"occupancy_above": 1}
    targets = {"t": np.array([1.0, 1.0, 0.06])}
    for name in ("occupancy-32-pouct", "occupancy-16-pouct", "occupancy-32-greedy"):
        on = paper.agent_config(paper.BY_NAME[name], targets, 1, search=search)
        assert on.targets[0].prior == "occupancy" and on.targets[0].prior_params == {"above": 1}
        assert paper.agent_config(paper.BY_NAME[name], targets, 1).targets[0].prior_params == {}
    for name in ("uniform-32-pouct", "groundtruth-32-pouct"):
        setting = paper.BY_NAME[name]
        on = paper.agent_config(setting, targets, 1, search=search)
        assert on == paper.agent_config(setting, targets, 1)
    for bad in ("-1", "65", "one"):
        with pytest.raises(SystemExit):
            parser.parse_args(["--occupancy-above", bad])
