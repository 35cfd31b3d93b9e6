"""Over gRPC a config may name server files only inside `genmos serve --data-dir`: `..`,
absolute paths and symlinks out of it are refused with the same message whether or not the
file exists; without a data folder no file at all."""

from __future__ import annotations

import os

import numpy as np
import pytest

from genmos.client import GenMOSClient, GenMOSError
from genmos.geometry import Pose
from genmos.server.files import confine
from genmos.server.service import GenMOSServer

SHAPE = (16, 16, 16)


def mission(path: str) -> dict:
    return {
        "targets": [
            {
                "id": "cup",
                "size": [0.12, 0.12, 0.12],
                "prior": {"name": "from-file", "params": {"path": path}},
            }
        ],
        "search": {
            "octree_size": 16,
            "resolution": 0.2,
            "planner": {"kind": "greedy"},
            "view_graph": {"num_candidates": 60, "height_range": [0.3, 1.2]},
        },
        "area": {"bounds": {"min": [0, 0, 0], "max": [3.2, 3.2, 3.2]}, "point_cloud": "none"},
    }


@pytest.fixture()
def tree(tmp_path):
    data = tmp_path / "data"
    (data / "sub").mkdir(parents=True)
    prior = np.zeros(SHAPE)
    prior[3, 4, 2] = 1.0
    np.save(data / "sub" / "prior.npy", prior)
    np.save(tmp_path / "secret.npy", np.ones(SHAPE))
    os.symlink(tmp_path / "secret.npy", data / "link.npy")
    return tmp_path, data


def refusal(client: GenMOSClient, rid: str, path: str) -> str:
    with pytest.raises(GenMOSError) as e:
        client.create_agent(rid, mission(path))
    return e.value.message


def test_only_files_inside_the_data_dir(tree):
    root, data = tree
    with GenMOSServer(port=0, agent="genmos", max_workers=8, data_dir=data) as server:
        with GenMOSClient(server.address, timeout_s=30) as c:
            c.create_agent("ok", mission("sub/prior.npy"))
            c.update_search_region("ok", None, Pose([0.3, 0.3, 1.0]))
            peak = c.object_beliefs("ok", summary_only=True)["cup"].peak_position
            assert np.allclose(peak, [0.7, 0.9, 0.5])  # voxel (3, 4, 2) of 0.2 m
            c.reset("ok")
            absolute_inside = str(data / "sub" / "prior.npy")
            c.create_agent("abs", mission(absolute_inside))
            c.reset("abs")
            messages = {}
            for name, path in {
                "dotdot": "../secret.npy",
                "dotdot_missing": "../missing.npy",
                "absolute": str(root / "secret.npy"),
                "absolute_missing": str(root / "missing.npy"),
                "link": "link.npy",
                "etc": "/etc/passwd.npy",
                "deep": "sub/../../secret.npy",
            }.items():
                text = refusal(c, name, path)
                assert "targets[0].prior.params.path" in text
                assert "not a file inside the server's data folder" in text
                # the same words whether or not the file exists; never where it resolved
                messages[name] = text.replace(repr(path), "PATH")
                assert str(root / "secret.npy") not in text.replace(repr(path), "")
            assert len(set(messages.values())) == 1, messages
            assert server.registry.robot_ids() == []


def test_no_data_dir_no_files(tree):
    _, data = tree
    with GenMOSServer(port=0, agent="genmos", max_workers=8) as server:
        with GenMOSClient(server.address, timeout_s=30) as c:
            for path in ("sub/prior.npy", str(data / "sub" / "prior.npy")):
                assert "start it with `genmos serve --data-dir DIR`" in refusal(c, "x", path)


def test_confine_edge_cases(tmp_path):
    assert confine("a.npy", tmp_path, "f") == str(tmp_path.resolve() / "a.npy")
    for bad in (".", "", "..", "a/../..", "\0x"):
        with pytest.raises(ValueError, match="^f: "):
            confine(bad, tmp_path, "f")
    loop = tmp_path / "loop"
    os.symlink(loop, loop)
    with pytest.raises(ValueError, match="^f: "):
        confine("loop", tmp_path, "f")
