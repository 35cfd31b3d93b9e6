"""The rerun recording of a mission: ``search.rrd``, on two timelines (``step``, ``sim_time``).

:class:`Recording` is a step observer (:mod:`genmos.mission.steplog`). Entities::

    world/map                 the map's points (static; region clouds under world/map/region)
    world/occupied            occupied voxels of the agent's map (at the start and new regions)
    world/belief/<target>     the voxels holding 95% of the target's 3D belief, coloured by
                              probability (hierarchical: the active local search's)
    world/belief2d/<target>   hierarchical: the 2D belief grid, one tile a cell
    world/local_boxes         hierarchical: the local search boxes (the active one brighter)
    world/view_graph          nodes and edges the agent plans on
    world/camera              the camera pose; world/camera/image its pinhole (the frustum in
                              the viewer) and RGB frame
    world/path                the camera path so far
    world/detections          this step's detections as 3D boxes, labelled
    world/found, world/truth  found positions (as found) and the true ones (at the end)
    stats/...                 planning and update seconds, belief peaks (scalars)

Beliefs are the costly part: they are logged every ``belief_every`` steps (and at the last),
at most ``max_voxels`` voxels each.
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

import numpy as np

from genmos.mission import agentview


def prob_colors(values: np.ndarray, alpha: int = 200) -> np.ndarray:
    """RGBA (K, 4) uint8 from probabilities: dark blue (least) to yellow (most), by their rank
    on a log scale relative to the largest."""
    v = np.asarray(values, dtype=float)
    if not len(v):
        return np.zeros((0, 4), np.uint8)
    with np.errstate(divide="ignore"):
        t = np.log(np.maximum(v, 1e-300) / v.max())
    t = np.clip(1 + t / np.log(1e3), 0, 1)  # 1e-3 of the peak and below: darkest
    stops = np.array([[68, 1, 84], [59, 82, 139], [33, 145, 140], [94, 201, 98], [253, 231, 37]])
    x = t * (len(stops) - 1)
    i = np.minimum(x.astype(int), len(stops) - 2)
    f = (x - i)[:, None]
    rgb = stops[i] * (1 - f) + stops[i + 1] * f
    return np.column_stack([rgb, np.full(len(v), alpha)]).astype(np.uint8)


def _downsample(points: np.ndarray, voxel: float, cap: int = 200_000) -> np.ndarray:
    from genmos.sim.render import voxel_downsample

    pts = np.asarray(points, dtype=float).reshape(-1, 3)
    if len(pts) > cap // 4:
        pts = voxel_downsample(pts, voxel)
    return pts[:cap]


class Recording:
    """Records a run to ``path`` (and streams it to a live viewer with ``live``)."""

    def __init__(
        self,
        path: str | Path,
        *,
        live: bool = False,
        belief_every: int = 1,
        max_voxels: int = 3000,
        application_id: str = "genmos",
    ):
        import rerun as rr

        self.rr = rr
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self.belief_every = max(int(belief_every), 1)
        self.max_voxels = int(max_voxels)
        self.rec = rr.RecordingStream(application_id)
        if live:
            rr.spawn(connect=False, recording=self.rec)
            self.rec.set_sinks(rr.FileSink(str(self.path)), rr.GrpcSink())
        else:
            self.rec.save(str(self.path))
        self.targets: list[str] = []
        self.path_xyz: list[np.ndarray] = []
        self.camera = None
        self.agent = None
        self.steps = 0
        self._last_step: Any = None
        self._found: set[str] = set()
        self.busy_s = 0.0  # wall time spent recording (what it costs the run)

    def _timed(fn):  # noqa: N805 - a decorator of the methods below
        def wrapper(self, *args):
            t0 = time.perf_counter()
            try:
                return fn(self, *args)
            finally:
                self.busy_s += time.perf_counter() - t0

        wrapper.__name__, wrapper.__doc__ = fn.__name__, fn.__doc__
        return wrapper

    # --- the observer protocol ------------------------------------------------------------------

    @_timed
    def start(self, mission, agent, point_cloud, camera) -> None:
        rr, rec = self.rr, self.rec
        self.agent = agent
        self.targets = [t.id for t in mission.targets]
        self.camera = self._camera(mission, agent, camera)
        rec.log("world", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
        if point_cloud is not None and len(point_cloud):
            pts = _downsample(point_cloud, 0.03)
            rec.log(
                "world/map",
                rr.Points3D(pts, radii=0.01, colors=_height_colors(pts)),
                static=True,
            )
        rec.set_time("step", sequence=0)
        rec.set_time("sim_time", duration=0.0)
        pose = getattr(agent, "camera_pose", None)
        if pose is not None:
            self._log_camera(pose)
        self._log_occupied()
        self._log_beliefs()
        self._log_view_graph()

    @_timed
    def step(self, data) -> None:
        rr, rec = self.rr, self.rec
        record = data.record
        self.steps = record["step"]
        rec.set_time("step", sequence=int(record["step"]))
        rec.set_time("sim_time", duration=float(record["time_s"] or 0.0))
        pose = None
        if data.frame is not None:
            pose = data.frame.pose
        elif getattr(data.agent, "camera_pose", None) is not None:
            pose = data.agent.camera_pose
        if pose is not None:
            self._log_camera(pose, data.frame)
        if data.region_cloud is not None and len(data.region_cloud):
            pts = _downsample(data.region_cloud, 0.03)
            rec.log("world/map/region", rr.Points3D(pts, radii=0.01, colors=_height_colors(pts)))
            self._log_occupied()
        dets = [d for d in data.detections if d.box is not None]
        rec.log(
            "world/detections",
            rr.Boxes3D(
                centers=[d.box.center for d in dets] or np.zeros((0, 3)),
                sizes=[d.box.size for d in dets] or np.zeros((0, 3)),
                labels=[f"{d.object_id} {d.score:.2f}" for d in dets],
                colors=[[255, 40, 40]] * len(dets) or np.zeros((0, 3), np.uint8),
                radii=0.01,
            ),
        )
        for oid in record["found"]:
            if oid not in self._found:
                self._found.add(oid)
                self._log_found()
        if self.steps % self.belief_every == 0:
            self._log_beliefs()
        self._log_view_graph()
        rec.log("stats/planning_s", rr.Scalars(float(record["planning_s"] or 0.0)))
        rec.log("stats/update_s", rr.Scalars(float(record["update_s"] or 0.0)))
        for oid, b in record["beliefs"].items():
            rec.log(f"stats/peak/{oid}", rr.Scalars(float(b["peak_prob"] or 0.0)))
        self._last_step = self.steps

    @_timed
    def end(self, ground_truth) -> None:
        if self.agent is not None and self.steps % self.belief_every != 0:
            self._log_beliefs()  # the last state, whatever k
        if ground_truth:
            ids = sorted(ground_truth)
            self.rec.log(
                "world/truth",
                self.rr.Points3D(
                    [ground_truth[i] for i in ids], labels=[f"{i} (true)" for i in ids],
                    radii=0.04, colors=[[255, 255, 255]] * len(ids),
                ),
            )  # fmt: skip

    @_timed
    def close(self) -> None:
        if self.rec is not None:
            self.rec.flush()
            self.rec.disconnect()
            self.rec = None

    # --- pieces ---------------------------------------------------------------------------------

    def _camera(self, mission, agent, camera):
        cam = getattr(agent, "camera", None) or camera
        if cam is None and mission.search.camera is not None:
            from genmos.local3d.camera import FrustumCamera

            c = mission.search.camera
            cam = FrustumCamera(fov=c.fov_deg, aspect=c.aspect, near=c.near, far=c.far)
        return cam

    def _log_camera(self, pose, frame=None) -> None:
        rr, rec = self.rr, self.rec
        rec.log(
            "world/camera",
            rr.Transform3D(translation=pose.position, quaternion=pose.quaternion),
        )
        cam = self.camera
        rgb = None if frame is None else frame.rgb
        if rgb is not None:
            h, w = np.asarray(rgb).shape[:2]
            rec.log(
                "world/camera/image",
                rr.Pinhole(
                    image_from_camera=np.asarray(frame.intrinsics, dtype=float),
                    resolution=[w, h],
                    camera_xyz=rr.ViewCoordinates.RDF,
                    image_plane_distance=0.3 if cam is None else min(cam.far, 0.5),
                ),
            )
            rec.log("world/camera/image", rr.Image(np.asarray(rgb, dtype=np.uint8)))
        elif cam is not None:
            rec.log(
                "world/camera/image",
                rr.Pinhole(
                    fov_y=float(np.radians(cam.fov)),
                    aspect_ratio=float(cam.aspect),
                    camera_xyz=rr.ViewCoordinates.RDF,
                    image_plane_distance=min(cam.far, 0.5),
                ),
            )
        self.path_xyz.append(np.asarray(pose.position, dtype=float))
        rec.log(
            "world/path",
            rr.LineStrips3D([np.asarray(self.path_xyz)], radii=0.015, colors=[[255, 165, 0]]),
        )

    def _log_occupied(self) -> None:
        vox = agentview.occupied(self.agent)
        if not len(vox):
            return
        self.rec.log(
            "world/occupied",
            self.rr.Boxes3D(
                centers=vox.centres,
                half_sizes=np.full((len(vox), 3), vox.size / 2),
                colors=[[150, 150, 150, 90]],
                fill_mode="solid",
            ),
        )

    def _log_beliefs(self) -> None:
        rr, rec, agent = self.rr, self.rec, self.agent
        for k, oid in enumerate(self.targets):
            level = agentview.coarse_level(agent)  # at most 32^3 voxels read a step
            if agentview.is_hierarchical(agent):
                vox = agentview.local_belief_3d(agent, oid, level)
            else:
                vox = agentview.belief_3d(agent, oid, level)
            top = agentview.top_mass(vox, 0.95, self.max_voxels)
            rec.log(
                f"world/belief/{oid}",
                rr.Boxes3D(
                    centers=top.centres,
                    half_sizes=np.full((len(top), 3), top.size * 0.45),
                    colors=prob_colors(top.values, 160),
                    fill_mode="solid",
                ),
            )
            b2 = agentview.belief_2d(agent, oid)
            if b2 is not None:
                xy, cell, p = b2
                keep = p >= p.max() * 1e-3
                rec.log(
                    f"world/belief2d/{oid}",
                    rr.Boxes3D(
                        centers=np.column_stack([xy[keep], np.full(keep.sum(), 0.005 * (k + 1))]),
                        half_sizes=[[cell * 0.48, cell * 0.48, 0.004]],
                        colors=prob_colors(p[keep], 200),
                        fill_mode="solid",
                    ),
                )
        boxes = agentview.local_boxes(agent)
        if boxes:
            rec.log(
                "world/local_boxes",
                rr.Boxes3D(
                    mins=[b[0] for b in boxes],
                    sizes=[b[1] - b[0] for b in boxes],
                    colors=[[255, 80, 200] if b[2] else [120, 60, 110] for b in boxes],
                    labels=["active local search" if b[2] else "local search" for b in boxes],
                    radii=0.015,
                ),
            )

    def _log_view_graph(self) -> None:
        rr, rec = self.rr, self.rec
        nodes, edges = agentview.view_graph(self.agent)
        if not len(nodes):
            return
        rec.log("world/view_graph", rr.Points3D(nodes, radii=0.04, colors=[[0, 200, 255]]))
        valid = [(a, b) for a, b in edges if 0 <= a < len(nodes) and 0 <= b < len(nodes)]
        rec.log(
            "world/view_graph/edges",
            rr.LineStrips3D(
                [nodes[[a, b]] for a, b in valid] or np.zeros((0, 2, 3)),
                radii=0.005,
                colors=[[0, 130, 170]],
            ),
        )

    def _log_found(self) -> None:
        try:
            found = self.agent.found()
        except Exception:
            return
        ids = sorted(found)
        self.rec.log(
            "world/found",
            self.rr.Points3D(
                [found[i].position for i in ids], labels=[f"{i} (found)" for i in ids],
                radii=0.05, colors=[[255, 0, 0]] * len(ids),
            ),
        )  # fmt: skip


def _height_colors(points: np.ndarray) -> np.ndarray:
    z = points[:, 2]
    t = (z - z.min()) / max(float(np.ptp(z)), 1e-9)
    grey = (90 + 130 * t).astype(np.uint8)
    return np.column_stack([grey, grey, grey])


# --- reading back -------------------------------------------------------------------------------


def read_recording(path: str | Path) -> dict[str, set[int]]:
    """Entity path -> the ``step`` values it was logged at (static entities: an empty set), read
    through rerun's own chunk reader."""
    import pyarrow as pa
    from rerun.chunk import RrdReader

    out: dict[str, set[int]] = {}
    for chunk in RrdReader(str(path)).stream():
        steps = out.setdefault(chunk.entity_path, set())
        if "step" in chunk.timeline_names:
            col = chunk.to_record_batch().column("step")
            values = col.cast(pa.int64()) if not pa.types.is_integer(col.type) else col
            steps.update(int(v) for v in values.to_pylist() if v is not None)
    return out
