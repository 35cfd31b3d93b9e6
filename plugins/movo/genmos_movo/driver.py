"""MovoDriver: genmos's RobotDriver for a Kinova MOVO, whose stack is ROS, through rosbridge.

What it owns: the rosbridge connection (roslibpy), a small tf buffer fed by ``/tf`` and
``/tf_static`` (the Kinect's pose comes from there), the Kinect's PointCloud2, colour and depth
topics, base moves through the ``move_base`` action, and the head (pan/tilt) and torso
(linear actuator) through their ``FollowJointTrajectory`` action servers.

A 6-DoF viewpoint is reached in two steps: the base drives (move_base) to where the camera,
with the head panned straight and tilted to the viewpoint's pitch, lands on the viewpoint's
x, y; then the torso raises the head to its height while the head tilts. MOVO's head cannot
roll, so only the look direction is matched. The result is checked against tf, not assumed.
Goals that time out are cancelled before the timeout is reported.
"""

from __future__ import annotations

import base64
import logging
import threading
import time

import numpy as np
import roslibpy
from roslibpy.ros1 import actionlib
from scipy.spatial.transform import Rotation

from genmos.geometry import Box3D, Pose
from genmos.local3d.camera import FrustumCamera
from genmos.plugins.interfaces import CameraFrame, MoveResult, MoveStatus, RobotDriver, RobotError
from genmos_movo.config import MovoConfig, parse_config

LOG = logging.getLogger(__name__)
# actionlib_msgs/GoalStatus
_PENDING, _ACTIVE, _PREEMPTED, _SUCCEEDED, _ABORTED, _REJECTED = 0, 1, 2, 3, 4, 5
_STATUS_NAMES = {
    0: "PENDING",
    1: "ACTIVE",
    2: "PREEMPTED",
    3: "SUCCEEDED",
    4: "ABORTED",
    5: "REJECTED",
    6: "PREEMPTING",
    7: "RECALLING",
    8: "RECALLED",
    9: "LOST",
}


def _compose(a: Pose, b: Pose) -> Pose:
    return Pose(
        a.rotation @ b.position + a.position,
        (Rotation.from_quat(a.quaternion) * Rotation.from_quat(b.quaternion)).as_quat(),
    )


def _inverse(a: Pose) -> Pose:
    return Pose(-a.rotation.T @ a.position, Rotation.from_quat(a.quaternion).inv().as_quat())


class TfBuffer:
    """Latest transform of every frame to its parent, from tf2_msgs/TFMessage dicts."""

    def __init__(self):
        self._lock = threading.Lock()
        self._edges: dict[
            str, tuple[str, Pose, float]
        ] = {}  # child -> (parent, parent_T_child, stamp)

    def add(self, msg: dict) -> None:
        with self._lock:
            for t in msg.get("transforms", []):
                tr, rot = t["transform"]["translation"], t["transform"]["rotation"]
                stamp = t["header"]["stamp"]
                self._edges[t["child_frame_id"].lstrip("/")] = (
                    t["header"]["frame_id"].lstrip("/"),
                    Pose([tr["x"], tr["y"], tr["z"]], [rot["x"], rot["y"], rot["z"], rot["w"]]),
                    stamp["secs"] + stamp["nsecs"] * 1e-9,
                )

    def _chain(self, frame: str) -> list[tuple[str, Pose, float]]:
        """[(frame, root_T_frame, oldest stamp on the way)] from ``frame`` up to its root."""
        out, pose, stamp, seen = (
            [(frame, Pose([0, 0, 0]), np.inf)],
            Pose([0, 0, 0]),
            np.inf,
            {frame},
        )
        while frame in self._edges:
            parent, parent_T_child, t = self._edges[frame]
            if parent in seen:
                raise RobotError(f"movo: tf has a loop at {parent!r}")
            seen.add(parent)
            pose = _compose(parent_T_child, pose)
            stamp = min(stamp, t)
            out.append((parent, pose, stamp))
            frame = parent
        return out

    def lookup(self, target: str, source: str) -> tuple[Pose, float]:
        """``target_T_source`` and the oldest stamp used (inf for an identity lookup)."""
        target, source = target.lstrip("/"), source.lstrip("/")
        with self._lock:
            up_src = self._chain(source)
            up_tgt = {f: (p, t) for f, p, t in self._chain(target)}
        for frame, frame_T_source, t_src in up_src:  # first common ancestor
            if frame in up_tgt:
                frame_T_target, t_tgt = up_tgt[frame]
                return _compose(_inverse(frame_T_target), frame_T_source), min(t_src, t_tgt)
        raise RobotError(
            f"movo: no tf path from {source!r} to {target!r}; is the robot publishing /tf?"
        )


def decode_bytes(data) -> bytes:
    """rosbridge sends uint8[] base64-encoded (default) or as a list of ints."""
    if isinstance(data, str):
        return base64.b64decode(data)
    return bytes(bytearray(data))


_PC2_TYPES = {1: "i1", 2: "u1", 3: "i2", 4: "u2", 5: "i4", 6: "u4", 7: "f4", 8: "f8"}


def decode_pointcloud2(msg: dict) -> np.ndarray:
    """(N, 3) float64 finite x, y, z of a sensor_msgs/PointCloud2 dict, in its header frame."""
    fields = {f["name"]: f for f in msg["fields"]}
    missing = [n for n in "xyz" if n not in fields]
    if missing:
        raise RobotError(f"movo: PointCloud2 lacks fields {missing}; has {sorted(fields)}")
    order = ">" if msg.get("is_bigendian") else "<"
    dtype = np.dtype(
        {
            "names": list("xyz"),
            "formats": [order + _PC2_TYPES[fields[n]["datatype"]] for n in "xyz"],
            "offsets": [fields[n]["offset"] for n in "xyz"],
            "itemsize": msg["point_step"],
        }
    )
    raw = decode_bytes(msg["data"])
    h, w, row_step = msg["height"], msg["width"], msg["row_step"]
    rows = np.frombuffer(raw, np.uint8)[: h * row_step].reshape(h, row_step)[
        :, : w * msg["point_step"]
    ]
    pts = np.ascontiguousarray(rows).view(dtype).reshape(-1)
    xyz = np.stack([pts["x"], pts["y"], pts["z"]], axis=1).astype(np.float64)
    return xyz[np.all(np.isfinite(xyz), axis=1)]


def decode_image(msg: dict) -> np.ndarray:
    """A sensor_msgs/Image dict as an array: (H, W, 3) uint8 for colour, (H, W) float32 metres
    for depth (16UC1 millimetres or 32FC1 metres), (H, W) uint8 for mono8."""
    enc, h, w, step = msg["encoding"], msg["height"], msg["width"], msg["step"]
    kinds = {
        "rgb8": ("u1", 3),
        "bgr8": ("u1", 3),
        "mono8": ("u1", 1),
        "16UC1": ("u2", 1),
        "32FC1": ("f4", 1),
    }
    if enc not in kinds:
        raise RobotError(f"movo: image encoding {enc!r} not supported; use one of {sorted(kinds)}")
    base, ch = kinds[enc]
    order = ">" if msg.get("is_bigendian") else "<"
    dt = np.dtype(order + base)
    raw = np.frombuffer(decode_bytes(msg["data"]), np.uint8)[: h * step].reshape(h, step)[
        :, : w * ch * dt.itemsize
    ]
    arr = (
        np.ascontiguousarray(raw).view(dt).reshape(h, w, ch)
        if ch > 1
        else np.ascontiguousarray(raw).view(dt).reshape(h, w)
    )
    if enc == "bgr8":
        arr = arr[..., ::-1]
    if enc == "16UC1":
        return arr.astype(np.float32) / np.float32(1000.0)
    if enc == "32FC1":
        return arr.astype(np.float32)
    return np.ascontiguousarray(arr)


class _Latest:
    """The newest message of a topic and the local time it arrived."""

    def __init__(self):
        self.cond = threading.Condition()
        self.msg: dict | None = None
        self.arrived = 0.0

    def __call__(self, msg: dict) -> None:
        with self.cond:
            self.msg, self.arrived = msg, time.monotonic()
            self.cond.notify_all()

    def wait_newer(self, since: float, timeout: float, what: str) -> dict:
        deadline = time.monotonic() + timeout
        with self.cond:
            while self.msg is None or self.arrived <= since:
                left = deadline - time.monotonic()
                if left <= 0:
                    raise RobotError(
                        f"movo: no fresh message on {what} within {timeout:.1f} s; is it published?"
                    )
                self.cond.wait(left)
            return self.msg


class MovoDriver(RobotDriver):
    """A MOVO through rosbridge. ``MovoDriver({"host": ..., ...})``; see :class:`MovoConfig`."""

    def __init__(self, config: dict | MovoConfig):
        self.config = config if isinstance(config, MovoConfig) else parse_config(config)
        self.ros: roslibpy.Ros | None = None
        self.tf = TfBuffer()
        self._topics: list[roslibpy.Topic] = []
        self._latest: dict[str, _Latest] = {}
        self._actions: dict[str, actionlib.ActionClient] = {}
        self._joints = _Latest()
        self._cloud = np.zeros((0, 3))
        self._closed = False
        self._last_stamp = (0.0, 0.0)  # (ROS stamp, local monotonic) of the newest tf

    # ------------------------------------------------------------------ connection
    def connect(self) -> None:
        cfg = self.config
        try:
            self.ros = roslibpy.Ros(host=cfg.host, port=cfg.port)
            self.ros.run(timeout=cfg.connect_timeout)
        except Exception as exc:  # roslibpy raises its own and Twisted errors
            self.close()
            raise RobotError(
                f"movo: cannot reach rosbridge at ws://{cfg.host}:{cfg.port} ({type(exc).__name__}: {exc}); is rosbridge_server running?"
            ) from exc
        try:
            self._subscribe("/tf", "tf2_msgs/TFMessage", self._on_tf)
            self._subscribe("/tf_static", "tf2_msgs/TFMessage", self._on_tf)
            self._subscribe(cfg.joint_states_topic, "sensor_msgs/JointState", self._joints)
            for key, topic, typ in [
                ("cloud", cfg.cloud_topic, "sensor_msgs/PointCloud2"),
                ("color", cfg.color_topic, "sensor_msgs/Image"),
                ("depth", cfg.depth_topic, "sensor_msgs/Image"),
                ("info", cfg.camera_info_topic, "sensor_msgs/CameraInfo"),
            ]:
                self._latest[key] = _Latest()
                self._subscribe(topic, typ, self._latest[key])
            for key, server, action in [
                ("base", cfg.move_base, "move_base_msgs/MoveBaseAction"),
                ("torso", cfg.torso_action, "control_msgs/FollowJointTrajectoryAction"),
                ("head", cfg.head_action, "control_msgs/FollowJointTrajectoryAction"),
            ]:
                try:
                    self._actions[key] = actionlib.ActionClient(self.ros, server, action)
                except Exception as exc:
                    raise RobotError(
                        f"movo: action server {server} ({action}) did not answer; check {key} action name in the config"
                    ) from exc
            self._wait_for_tf()
            info = self._latest["info"].wait_newer(0.0, cfg.message_timeout, cfg.camera_info_topic)
            self._intrinsics = np.array(info["K"], float).reshape(3, 3)
            self._image_size = (int(info["height"]), int(info["width"]))
        except RobotError:
            self.close()
            raise

    def _subscribe(self, topic: str, typ: str, cb) -> None:
        t = roslibpy.Topic(self.ros, topic, typ, queue_length=1)
        t.subscribe(cb)
        self._topics.append(t)

    def _on_tf(self, msg: dict) -> None:
        self.tf.add(msg)
        ts = msg.get("transforms") or []
        if ts:
            s = ts[0]["header"]["stamp"]
            self._last_stamp = (s["secs"] + s["nsecs"] * 1e-9, time.monotonic())

    def _wait_for_tf(self) -> None:
        deadline = time.monotonic() + self.config.message_timeout
        while True:
            try:
                self.tf.lookup(self.config.world_frame, self.config.camera_frame)
                return
            except RobotError:
                if time.monotonic() > deadline:
                    raise
                time.sleep(0.02)

    def _require(self) -> None:
        if self.ros is None or self._closed:
            raise RobotError("movo: not connected; call connect() first")
        if not self.ros.is_connected:
            raise RobotError("movo: lost the rosbridge connection")

    # ------------------------------------------------------------------ poses
    def _world(self, frame_T_x: Pose) -> Pose:
        return _compose(self.config.world_T_frame, frame_T_x)

    def _fresh_lookup(self, target: str, source: str, since: float) -> Pose:
        """A transform built only from tf messages received after local time ``since``."""
        deadline = time.monotonic() + self.config.message_timeout
        while self._last_stamp[1] <= since:
            if time.monotonic() > deadline:
                raise RobotError("movo: /tf stopped updating")
            time.sleep(0.01)
        return self.tf.lookup(target, source)[0]

    def camera_pose(self) -> Pose:
        self._require()
        return self._world(self.tf.lookup(self.config.world_frame, self.config.camera_frame)[0])

    def camera_model(self) -> FrustumCamera:
        self._require()
        cam = self.config.camera
        rows, cols = self._image_size
        fov = (
            cam.fov
            if cam.fov is not None
            else float(np.degrees(2 * np.arctan(rows / (2 * self._intrinsics[1, 1]))))
        )
        aspect = cam.aspect if cam.aspect is not None else cols / rows
        return FrustumCamera(fov=fov, aspect=aspect, near=cam.near, far=cam.far)

    def joint_positions(self) -> dict[str, float]:
        msg = self._joints.msg or {"name": [], "position": []}
        return dict(zip(msg["name"], msg["position"]))

    # ------------------------------------------------------------------ motion
    def plan(self, viewpoint: Pose) -> tuple[tuple[float, float, float], float, float, float] | str:
        """((base x, y, yaw) in world_frame, torso, pan, tilt), or why it is unreachable."""
        cfg = self.config
        frame_T_cam = _compose(_inverse(cfg.world_T_frame), viewpoint)
        d = frame_T_cam.rotation[:, 2]
        horiz = float(np.hypot(d[0], d[1]))
        if horiz < 1e-3:
            return "the viewpoint looks straight up or down; MOVO's head tilt cannot"
        yaw = float(np.arctan2(d[1], d[0]))
        tilt = float(np.arctan2(-d[2], horiz))  # positive looks down
        lo, hi = cfg.tilt_range
        if not lo <= tilt <= hi:
            return f"viewpoint pitch {np.degrees(tilt):.1f} deg is outside tilt_range [{np.degrees(lo):.1f}, {np.degrees(hi):.1f}] deg"
        mx, mz0 = cfg.head_mount
        cf, cu = cfg.camera_offset
        reach = mx + cf * np.cos(tilt) + cu * np.sin(tilt)  # base origin -> camera, horizontally
        torso = float(frame_T_cam.position[2] - (mz0 - cf * np.sin(tilt) + cu * np.cos(tilt)))
        tlo, thi = cfg.torso_range
        if not tlo - 1e-9 <= torso <= thi + 1e-9:
            return f"viewpoint height {frame_T_cam.position[2]:.2f} m needs torso {torso:.2f} m, outside torso_range [{tlo}, {thi}] m"
        x = float(frame_T_cam.position[0] - reach * np.cos(yaw))
        y = float(frame_T_cam.position[1] - reach * np.sin(yaw))
        return (x, y, yaw), float(np.clip(torso, tlo, thi)), 0.0, tilt

    def move_to(self, viewpoint: Pose, timeout_s: float = 60.0) -> MoveResult:
        self._require()
        cfg = self.config
        t0 = time.monotonic()
        deadline = t0 + timeout_s
        plan = self.plan(viewpoint)
        if isinstance(plan, str):
            return MoveResult(MoveStatus.FAILED, plan, 0.0, self.camera_pose())
        (x, y, yaw), torso, pan, tilt = plan
        q = Rotation.from_euler("z", yaw).as_quat()
        base_goal = {
            "target_pose": {
                "header": {"seq": 0, "stamp": {"secs": 0, "nsecs": 0}, "frame_id": cfg.world_frame},
                "pose": {
                    "position": {"x": x, "y": y, "z": 0.0},
                    "orientation": dict(zip("xyzw", map(float, q))),
                },
            }
        }
        status = self._run_goals({"base": base_goal}, deadline)
        if status is not None:
            return self._result(status, t0)
        status = self._run_goals(
            {
                "torso": self._joint_goal([cfg.torso_joint], [torso]),
                "head": self._joint_goal([cfg.pan_joint, cfg.tilt_joint], [pan, tilt]),
            },
            deadline,
        )
        if status is not None:
            return self._result(status, t0)
        final = self._world(self._fresh_lookup(cfg.world_frame, cfg.camera_frame, time.monotonic()))
        err_p = float(np.linalg.norm(final.position - viewpoint.position))
        cosang = float(np.clip(np.dot(final.rotation[:, 2], viewpoint.rotation[:, 2]), -1, 1))
        err_a = float(np.degrees(np.arccos(cosang)))
        if err_p > cfg.position_tolerance or err_a > cfg.angle_tolerance:
            return MoveResult(
                MoveStatus.FAILED,
                f"camera ended {err_p:.3f} m / {err_a:.1f} deg from the viewpoint (check head_mount/camera_offset)",
                time.monotonic() - t0,
                final,
            )
        return MoveResult(MoveStatus.SUCCESS, "", time.monotonic() - t0, final)

    def _joint_goal(self, names: list[str], positions: list[float]) -> dict:
        secs = self.config.joint_seconds
        return {
            "trajectory": {
                "header": {"seq": 0, "stamp": {"secs": 0, "nsecs": 0}, "frame_id": ""},
                "joint_names": names,
                "points": [
                    {
                        "positions": [float(p) for p in positions],
                        "velocities": [],
                        "accelerations": [],
                        "effort": [],
                        "time_from_start": {"secs": int(secs), "nsecs": int((secs % 1) * 1e9)},
                    }
                ],
            },
            "path_tolerance": [],
            "goal_tolerance": [],
            "goal_time_tolerance": {"secs": 0, "nsecs": 0},
        }

    def _run_goals(self, goals: dict[str, dict], deadline: float) -> tuple[MoveStatus, str] | None:
        """Send goals to action servers and wait for all; cancel everything on a problem."""
        sent = {}
        for key, msg in goals.items():
            g = actionlib.Goal(self._actions[key], roslibpy.Message(msg))
            g.send()
            sent[key] = g
        while True:
            if not self.ros.is_connected:
                raise RobotError("movo: lost the rosbridge connection during a move")
            pending = []
            for key, g in sent.items():
                code = (g.status or {}).get("status", _PENDING)
                if code == _SUCCEEDED and g.result is not None:
                    continue
                if code in (_PREEMPTED, _ABORTED, _REJECTED) or code > _REJECTED:
                    self._cancel(sent)
                    text = (g.status or {}).get("text", "")
                    return (
                        MoveStatus.FAILED,
                        f"{key} goal {_STATUS_NAMES.get(code, code)}: {text}".rstrip(": "),
                    )
                pending.append(key)
            if not pending:
                return None
            if time.monotonic() >= deadline:
                self._cancel(sent)
                return (
                    MoveStatus.TIMEOUT,
                    f"{', '.join(pending)} did not finish within the time allowed; goals cancelled",
                )
            time.sleep(self.config.poll_period)

    def _cancel(self, sent: dict) -> None:
        for g in sent.values():
            try:
                g.cancel()
            except Exception as exc:  # noqa: BLE001 - stopping must not throw
                LOG.warning("movo: cancel failed: %s", exc)

    def _result(self, status: tuple[MoveStatus, str], t0: float) -> MoveResult:
        try:
            final = self.camera_pose()
        except RobotError:
            final = None
        return MoveResult(status[0], status[1], time.monotonic() - t0, final)

    # ------------------------------------------------------------------ sensing
    def capture(self) -> CameraFrame:
        self._require()
        cfg = self.config
        since = time.monotonic()
        color = self._latest["color"].wait_newer(since, cfg.message_timeout, cfg.color_topic)
        depth_msg = self._latest["depth"].wait_newer(since, cfg.message_timeout, cfg.depth_topic)
        rgb = decode_image(color)
        if rgb.ndim == 2:
            rgb = np.repeat(rgb[..., None], 3, axis=2)
        depth = decode_image(depth_msg)
        depth = np.where(np.isfinite(depth) & (depth <= cfg.max_depth), depth, 0.0).astype(
            np.float32
        )
        frame_id = depth_msg["header"]["frame_id"] or cfg.camera_frame
        pose = self._world(self.tf.lookup(cfg.world_frame, frame_id)[0])
        stamp = depth_msg["header"]["stamp"]
        return CameraFrame(
            rgb,
            depth,
            self._intrinsics.copy(),
            pose,
            stamp["secs"] + stamp["nsecs"] * 1e-9,
            extras={"robot": "movo"},
        )

    def point_cloud(self, region: Box3D | None = None) -> np.ndarray:
        self._require()
        cfg = self.config
        msg = self._latest["cloud"].wait_newer(
            time.monotonic(), cfg.message_timeout, cfg.cloud_topic
        )
        pts = decode_pointcloud2(msg)
        pts = pts[np.linalg.norm(pts, axis=1) <= cfg.max_depth]
        world_T_sensor = self._world(
            self.tf.lookup(cfg.world_frame, msg["header"]["frame_id"] or cfg.camera_frame)[0]
        )
        self._add_to_cloud(world_T_sensor.transform(pts))
        out = self._cloud
        if region is not None:
            out = out[np.all((out >= region.min) & (out <= region.max), axis=1)]
        return out.copy()

    def _add_to_cloud(self, points: np.ndarray) -> None:
        if len(points) == 0:
            return
        merged = np.concatenate([self._cloud, points])
        _, first = np.unique(
            np.floor(merged / self.config.cloud_voxel).astype(np.int64), axis=0, return_index=True
        )
        self._cloud = merged[np.sort(first)]

    def clock(self) -> float:
        """ROS time (s) extrapolated from the newest tf stamp; local time before any."""
        stamp, local = self._last_stamp
        return stamp + (time.monotonic() - local) if stamp else time.monotonic()

    def close(self) -> None:
        if self._closed:
            return
        self._closed = True
        if self.ros is None:
            return
        if self.ros.is_connected:
            for client in self._actions.values():
                try:
                    client.cancel()  # stop whatever is still moving
                except Exception:  # noqa: BLE001
                    pass
            # Sends are queued on the Twisted thread: let the cancels go out before closing.
            # (Subscriptions need no unsubscribe: rosbridge drops them with the connection.)
            time.sleep(0.2)
        try:
            # roslibpy reconnects forever by default: stop that first. Then close() only:
            # terminate() would stop the process-wide Twisted reactor for good.
            self.ros.factory.stopTrying()
            self.ros.close()
        except Exception:  # noqa: BLE001
            pass
