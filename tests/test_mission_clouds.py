"""Cloud files and driver returns: errors that name the file or the plugin and method, at
validate when the file is named, at run for the driver's cloud."""

from __future__ import annotations

import numpy as np
import pytest
from mission_fakes import FakeAgent, FakePlugin, ScriptedDriver
from test_mission_runner import mission

from genmos import cli
from genmos.local3d.occupancy import PointCloudError
from genmos.mission import build, clouds
from genmos.mission.runner import run_mission
from genmos.plugins import builtin, manager
from genmos.plugins.interfaces import RobotError

MISSION = """
robot: {plugin: scripted}
detector: {plugin: near}
targets: [{id: cup}]
area: {point_cloud: %s}
"""


def bad_files(tmp_path):
    (tmp_path / "empty.npy").write_bytes(b"")
    np.save(tmp_path / "zero.npy", np.zeros((0, 3)))
    np.save(tmp_path / "nan.npy", np.full((50, 3), np.nan))
    np.save(tmp_path / "flat.npy", np.ones(7))
    (tmp_path / "corrupt.npy").write_bytes(b"\x93NUMPY garbage that is not an array header")
    np.save(tmp_path / "pickled.npy", np.array([{"a": 1}], dtype=object), allow_pickle=True)
    (tmp_path / "nan.pcd").write_text(
        "VERSION .7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 2\nHEIGHT 1\n"
        "VIEWPOINT 0 0 0 1 0 0 0\nPOINTS 2\nDATA ascii\nnan nan nan\nnan nan nan\n"
    )
    (tmp_path / "text.ply").write_text("this is not a ply file\n")
    return {
        "/etc/passwd": "/etc/passwd: not a point cloud file (expected one of .npy",
        str(tmp_path / "empty.npy"): "empty.npy: the file is empty (0 bytes); the cloud has no finite points",
        str(tmp_path / "zero.npy"): "zero.npy: the cloud has no finite points (no points in it)",
        str(tmp_path / "nan.npy"): "nan.npy: the cloud has no finite points (50 points read, none finite)",
        str(tmp_path / "flat.npy"): "flat.npy: point cloud must have shape (N, 3), got (7,)",
        str(tmp_path / "corrupt.npy"): "corrupt.npy: cannot read a point cloud: ValueError",
        str(tmp_path / "pickled.npy"): "pickled.npy: cannot read a point cloud: ValueError",
        str(tmp_path / "nan.pcd"): "nan.pcd: the cloud has no finite points",
        str(tmp_path / "text.ply"): "text.ply: open3d read no points from the file",
        str(tmp_path / "missing.ply"): "missing.ply: no such file",
    }  # fmt: skip


def test_bad_cloud_files_are_refused_by_name(tmp_path):
    for path, words in bad_files(tmp_path).items():
        with pytest.raises(PointCloudError) as e:
            clouds.from_file(path)
        assert str(e.value).startswith(path) and words in str(e.value), str(e.value)
    np.save(tmp_path / "ok.npy", np.array([[0, 0, 0], [np.nan, 1, 1], [1, 2, 3]], float))
    assert clouds.from_file(tmp_path / "ok.npy").tolist() == [[0, 0, 0], [1, 2, 3]]
    assert clouds.check_file(tmp_path / "ok.npy") is None


@pytest.fixture
def fakes(monkeypatch):
    ScriptedDriver.instances.clear()
    registry = manager.discover(entry_points=False, plugins=[FakePlugin(), builtin])
    monkeypatch.setattr(manager, "default_registry", lambda: registry)
    monkeypatch.setattr(build, "make_agent", lambda m, *a: FakeAgent([t.id for t in m.targets]))
    return registry


def test_validate_names_the_bad_cloud_file(tmp_path, capsys, fakes):
    for path, words in bad_files(tmp_path).items():
        m = tmp_path / "m.yaml"
        m.write_text(MISSION % path)
        assert cli.main(["validate", str(m)]) == 1
        err = capsys.readouterr().err
        assert f"area.point_cloud: {path}" in err and words in err, err


def test_run_with_a_bad_cloud_file_names_the_file_not_the_robot(tmp_path, fakes):
    np.save(tmp_path / "nan.npy", np.full((5, 3), np.nan))
    m = mission(area={"point_cloud": str(tmp_path / "nan.npy")})
    result = run_mission(m, registry=fakes, agent_factory=lambda m, *a: FakeAgent(["cup"]))
    assert result.status == "failed"
    assert "reading area.point_cloud failed: PointCloudError: " in result.message
    assert "nan.npy: the cloud has no finite points" in result.message
    assert "robot point_cloud()" not in result.message
    assert ScriptedDriver.instances[-1].closed == 1


class Returns(ScriptedDriver):
    """point_cloud / camera_pose / camera_model return what params say."""

    def __init__(self, params):
        super().__init__(params)
        self.returns = params["returns"]

    def point_cloud(self, region=None):
        return self.returns.get("point_cloud", super().point_cloud(region))

    def camera_pose(self):
        return self.returns.get("camera_pose", super().camera_pose())

    def camera_model(self):
        return self.returns.get("camera_model", super().camera_model())


@pytest.mark.parametrize(
    "returns, words",
    [
        ({"point_cloud": "/etc/passwd"}, "point_cloud() returned a str, not an (N, 3) array"),
        ({"point_cloud": None}, "point_cloud() returned None"),
        ({"point_cloud": {"x": 1}}, "point_cloud() returned a dict that is not an (N, 3)"),
        ({"point_cloud": np.ones((4, 2))}, "must have shape (N, 3), got (4, 2)"),
        ({"point_cloud": np.zeros((0, 3))}, "point_cloud(): the cloud has no finite points"),
        ({"point_cloud": np.full((9, 3), np.nan)}, "(9 points read, none finite)"),
        ({"camera_pose": (0, 0, 1)}, "camera_pose() returned a tuple, not a Pose"),
        ({"camera_model": 60.0}, "camera_model() returned a float, not a FrustumCamera"),
    ],
)
def test_driver_returns_are_type_checked(returns, words):
    class Plugin:
        from genmos.plugins import hookimpl

        @hookimpl
        def genmos_robot_drivers(self):
            return {"returns": Returns}

    ScriptedDriver.instances.clear()
    registry = manager.discover(entry_points=False, plugins=[FakePlugin(), Plugin()])
    m = mission()
    m = m.model_copy(
        update={
            "robot": m.robot.model_copy(
                update={"plugin": "returns", "params": {"returns": returns}}
            )
        }
    )
    result = run_mission(m, registry=registry, agent_factory=lambda m, *a: FakeAgent(["cup"]))
    assert result.status == "failed"
    assert "RobotError: robot plugin 'returns': " in result.message and words in result.message, (
        result.message
    )
    assert ScriptedDriver.instances[-1].closed == 1


def test_region_cloud_of_a_driver_is_checked_too():
    with pytest.raises(RobotError, match=r"'p': point_cloud\(region\) returned a str"):
        clouds.from_driver("cloud.pcd", "p", "point_cloud(region)")
    assert clouds.from_driver(np.zeros((0, 3)), "p", "point_cloud(region)").shape == (0, 3)
