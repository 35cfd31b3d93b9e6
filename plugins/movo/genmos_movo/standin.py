"""A MOVO stand-in behind a loopback server speaking the rosbridge v2 protocol over WebSocket.

Two parts:

- :class:`RosbridgeServer`: a small WebSocket server (RFC 6455, stdlib only) that speaks the
  rosbridge JSON protocol: ``advertise``/``unadvertise``, ``publish``, ``subscribe``/
  ``unsubscribe`` and ``call_service`` (unknown services answer ``result: false``), and
  publishes to subscribed clients. ``uint8[]`` fields travel base64-encoded, as rosbridge does.
- :class:`MovoStandin`: a MOVO on top of it: ``/tf`` (map -> odom -> base_link -> head tilt
  link) and ``/tf_static`` (tilt link -> Kinect optical frame), ``/joint_states``, a
  ``move_base`` action server, ``FollowJointTrajectory`` action servers for the torso
  (``linear_joint``) and the head (``pan_joint``, ``tilt_joint``), and the Kinect's
  ``PointCloud2``, colour and depth ``Image`` and ``CameraInfo`` of a ray-cast scene.

Knobs on :class:`MovoKnobs` drive failure tests (a base that never arrives, a planner that
aborts). Motion is straight-line interpolation: a test double, not a simulator.
"""

from __future__ import annotations

import base64
import hashlib
import json
import socket
import struct
import threading
import time
from dataclasses import dataclass, field

import numpy as np
from scipy.spatial.transform import Rotation

_GUID = "258EAFA5-E914-47DA-95CA-C5AB0DC85B11"

# ----------------------------------------------------------------- MOVO geometry (stand-in)
MOUNT_X, MOUNT_Z0 = 0.12, 1.05  # head pan/tilt axes in base_link at torso 0 (m)
CAM_FORWARD, CAM_UP = 0.08, 0.10  # optical centre from the tilt axis (m)
TORSO_RANGE = (0.0, 0.5)
PAN_RANGE, TILT_RANGE = (-1.5, 1.5), (-0.8, 1.2)
MAP_T_ODOM = (0.4, -0.2, 0.25)  # x, y, yaw: odometry drifted from the map
CAMERA_FRAME = "movo_camera_color_optical_frame"
ROWS, COLS, FX, FY = 60, 80, 70.0, 70.0
# tilt_link -> optical: z_opt = x_link, x_opt = -y_link, y_opt = -z_link
LINK_R_OPT = np.array([[0, 0, 1], [-1, 0, 0], [0, -1, 0]], float)


def _ws_accept(key: str) -> str:
    return base64.b64encode(hashlib.sha1((key + _GUID).encode()).digest()).decode()


class _Conn:
    """One WebSocket client connection: framing, and the rosbridge ops it sent."""

    def __init__(self, server: RosbridgeServer, sock: socket.socket):
        self.server, self.sock = server, sock
        self.send_lock = threading.Lock()
        self.subs: dict[str, dict] = {}  # topic -> subscribe message
        self.alive = True

    def handshake(self) -> bool:
        data = b""
        while b"\r\n\r\n" not in data:
            chunk = self.sock.recv(4096)
            if not chunk:
                return False
            data += chunk
            if len(data) > 65536:
                return False
        headers = {}
        for line in data.decode("latin1").split("\r\n")[1:]:
            if ":" in line:
                k, v = line.split(":", 1)
                headers[k.strip().lower()] = v.strip()
        key = headers.get("sec-websocket-key")
        if not key:
            return False
        reply = (
            "HTTP/1.1 101 Switching Protocols\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n"
            f"Sec-WebSocket-Accept: {_ws_accept(key)}\r\n\r\n"
        )
        self.sock.sendall(reply.encode())
        return True

    def _recv_exact(self, n: int) -> bytes:
        buf = b""
        while len(buf) < n:
            chunk = self.sock.recv(n - len(buf))
            if not chunk:
                raise ConnectionError("closed")
            buf += chunk
        return buf

    def read_message(self) -> str | None:
        """The next complete text message (None on close)."""
        parts: list[bytes] = []
        while True:
            b0, b1 = self._recv_exact(2)
            fin, opcode = b0 & 0x80, b0 & 0x0F
            n = b1 & 0x7F
            if n == 126:
                n = struct.unpack(">H", self._recv_exact(2))[0]
            elif n == 127:
                n = struct.unpack(">Q", self._recv_exact(8))[0]
            mask = self._recv_exact(4) if b1 & 0x80 else b"\0\0\0\0"
            payload = bytearray(self._recv_exact(n))
            payload = bytes(
                np.bitwise_xor(
                    np.frombuffer(payload, np.uint8), np.resize(np.frombuffer(mask, np.uint8), n)
                )
            )
            if opcode == 0x8:
                self.send_frame(0x8, payload[:2])
                return None
            if opcode == 0x9:
                self.send_frame(0xA, payload)
                continue
            if opcode == 0xA:
                continue
            parts.append(payload)
            if fin:
                return b"".join(parts).decode("utf8")

    def send_frame(self, opcode: int, payload: bytes) -> None:
        n = len(payload)
        if n < 126:
            head = struct.pack(">BB", 0x80 | opcode, n)
        elif n < 65536:
            head = struct.pack(">BBH", 0x80 | opcode, 126, n)
        else:
            head = struct.pack(">BBQ", 0x80 | opcode, 127, n)
        with self.send_lock:
            try:
                self.sock.sendall(head + payload)
            except OSError:
                self.alive = False

    def send_json(self, msg: dict) -> None:
        self.send_frame(0x1, json.dumps(msg).encode())

    def serve(self) -> None:
        try:
            if not self.handshake():
                return
            while self.server.running:
                text = self.read_message()
                if text is None:
                    break
                self.server.handle(self, json.loads(text))
        except (ConnectionError, OSError, ValueError):
            pass
        finally:
            self.alive = False
            try:
                self.sock.close()
            except OSError:
                pass


class RosbridgeServer:
    """The rosbridge protocol on 127.0.0.1; subclasses react to published messages."""

    def __init__(self):
        self.running = False
        self.port = 0
        self._sock: socket.socket | None = None
        self.conns: list[_Conn] = []
        self.latched: dict[str, dict] = {}  # topic -> last message, sent on subscribe
        self.log: list[dict] = []  # every op received (for assertions)
        self._threads: list[threading.Thread] = []

    def start(self) -> int:
        self._sock = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        self._sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        self._sock.bind(("127.0.0.1", 0))
        self._sock.listen(8)
        self._sock.settimeout(0.2)
        self.port = self._sock.getsockname()[1]
        self.running = True
        t = threading.Thread(target=self._accept_loop, name="rosbridge-accept", daemon=True)
        t.start()
        self._threads.append(t)
        return self.port

    def _accept_loop(self) -> None:
        while self.running:
            try:
                sock, _ = self._sock.accept()
            except TimeoutError:
                continue
            except OSError:
                break
            sock.settimeout(None)
            conn = _Conn(self, sock)
            self.conns.append(conn)
            threading.Thread(target=conn.serve, name="rosbridge-conn", daemon=True).start()

    def stop(self) -> None:
        self.running = False
        for conn in list(self.conns):
            conn.send_frame(0x8, struct.pack(">H", 1001))
            try:
                conn.sock.shutdown(socket.SHUT_RDWR)
                conn.sock.close()
            except OSError:
                pass
        if self._sock is not None:
            self._sock.close()
        for t in self._threads:
            t.join(2.0)

    def handle(self, conn: _Conn, msg: dict) -> None:
        self.log.append(msg)
        op = msg.get("op")
        if op == "subscribe":
            conn.subs[msg["topic"]] = msg
            if msg["topic"] in self.latched:
                conn.send_json(
                    {"op": "publish", "topic": msg["topic"], "msg": self.latched[msg["topic"]]}
                )
        elif op == "unsubscribe":
            conn.subs.pop(msg["topic"], None)
        elif op == "publish":
            self.on_publish(msg["topic"], msg.get("msg", {}))
        elif op == "call_service":
            result, values = self.on_service(msg["service"], msg.get("args", {}))
            reply = {
                "op": "service_response",
                "service": msg["service"],
                "result": result,
                "values": values,
            }
            if "id" in msg:
                reply["id"] = msg["id"]
            conn.send_json(reply)

    def publish(self, topic: str, msg: dict, latch: bool = False) -> None:
        if latch:
            self.latched[topic] = msg
        for conn in list(self.conns):
            if conn.alive and topic in conn.subs:
                conn.send_json({"op": "publish", "topic": topic, "msg": msg})

    def subscribed(self, topic: str) -> bool:
        return any(c.alive and topic in c.subs for c in self.conns)

    def on_publish(self, topic: str, msg: dict) -> None:  # pragma: no cover - overridden
        pass

    def on_service(self, service: str, args: dict) -> tuple[bool, object]:
        return False, f"service {service} does not exist"


# ----------------------------------------------------------------- message helpers
def ros_time(t: float) -> dict:
    return {"secs": int(t), "nsecs": int((t - int(t)) * 1e9)}


def header(frame: str, t: float) -> dict:
    return {"seq": 0, "stamp": ros_time(t), "frame_id": frame}


def tf_msg(parent: str, child: str, xyz, quat_xyzw, t: float) -> dict:
    x, y, z = map(float, xyz)
    qx, qy, qz, qw = map(float, quat_xyzw)
    return {
        "header": header(parent, t),
        "child_frame_id": child,
        "transform": {
            "translation": {"x": x, "y": y, "z": z},
            "rotation": {"x": qx, "y": qy, "z": qz, "w": qw},
        },
    }


def yaw_quat(yaw: float) -> np.ndarray:
    return Rotation.from_euler("z", yaw).as_quat()


# GoalStatus codes of actionlib_msgs
PENDING, ACTIVE, PREEMPTED, SUCCEEDED, ABORTED = 0, 1, 2, 3, 4


@dataclass
class _Goal:
    gid: str
    start: np.ndarray
    target: np.ndarray
    t0: float
    duration: float
    status: int = ACTIVE
    text: str = ""
    result_sent: bool = False


@dataclass
class MovoKnobs:
    """Failure and speed settings the tests change."""

    stall_base: bool = False  # move_base never arrives (a goal that times out)
    abort_base: bool = False  # move_base aborts at once ("no path")
    base_speed: float = 2.0  # m/s
    yaw_rate: float = 3.0  # rad/s
    joint_speed: float = 2.0  # rad/s or m/s for head and torso
    rate_hz: float = 30.0
    boxes: list[
        tuple[tuple[float, float, float], tuple[float, float, float], tuple[int, int, int]]
    ] = field(
        default_factory=lambda: [((2.5, 0.0, 0.3), (0.6, 0.6, 0.6), (40, 160, 40))]
    )  # (centre, size, rgb) in map


class MovoStandin(RosbridgeServer):
    """A MOVO's ROS interface as seen through rosbridge. ``start()``, then ``stop()``."""

    MOVE_BASE = "/move_base"
    TORSO = "/movo/torso_controller/follow_joint_trajectory"
    HEAD = "/movo/head_controller/follow_joint_trajectory"

    def __init__(self, knobs: MovoKnobs | None = None):
        super().__init__()
        self.knobs = knobs or MovoKnobs()
        self.lock = threading.RLock()
        self.base = np.array([0.0, 0.0, 0.0])  # x, y, yaw in map
        self.joints = {"linear_joint": 0.1, "pan_joint": 0.0, "tilt_joint": 0.0}
        self.goals: dict[str, dict[str, _Goal]] = {
            self.MOVE_BASE: {},
            self.TORSO: {},
            self.HEAD: {},
        }
        self._joint_goal_names: dict[str, list[str]] = {}
        self._pub_thread: threading.Thread | None = None
        self.cancels: list[tuple[str, str]] = []

    def start(self) -> int:
        port = super().start()
        t = time.time()
        ox, oy, oyaw = MAP_T_ODOM
        static = [
            tf_msg(
                "movo_head_tilt_link",
                CAMERA_FRAME,
                [CAM_FORWARD, 0, CAM_UP],
                Rotation.from_matrix(LINK_R_OPT).as_quat(),
                t,
            )
        ]
        self.publish("/tf_static", {"transforms": static}, latch=True)
        self._odom_tf = tf_msg("map", "odom", [ox, oy, 0], yaw_quat(oyaw), t)
        self._pub_thread = threading.Thread(
            target=self._publish_loop, name="movo-standin", daemon=True
        )
        self._pub_thread.start()
        self._threads.append(self._pub_thread)
        return port

    # ------------------------------------------------------------- state
    def _advance(self, goal: _Goal, now: float) -> np.ndarray:
        if goal.duration <= 0:
            return goal.target.copy()
        frac = min(1.0, (now - goal.t0) / goal.duration)
        d = goal.target - goal.start
        return goal.start + frac * d

    def _step(self, now: float) -> None:
        with self.lock:
            for name, goals in self.goals.items():
                for g in goals.values():
                    if g.status != ACTIVE:
                        continue
                    if name == self.MOVE_BASE:
                        if self.knobs.stall_base:
                            continue
                        cur = self._advance(g, now)
                        self.base = cur
                    else:
                        cur = self._advance(g, now)
                        for jn, v in zip(self._joint_goal_names[g.gid], cur):
                            self.joints[jn] = float(v)
                    if now - g.t0 >= g.duration:
                        g.status = SUCCEEDED

    def odom_T_base(self) -> tuple[np.ndarray, float]:
        """(x, y) and yaw of base_link in odom."""
        ox, oy, oyaw = MAP_T_ODOM
        c, s = np.cos(-oyaw), np.sin(-oyaw)
        dx, dy = self.base[0] - ox, self.base[1] - oy
        return np.array([c * dx - s * dy, s * dx + c * dy]), self.base[2] - oyaw

    def camera_in_map(self) -> tuple[np.ndarray, np.ndarray]:
        """Optical-frame position and rotation (3x3) in map, from the state."""
        with self.lock:
            x, y, yaw = self.base
            torso, pan, tilt = (
                self.joints["linear_joint"],
                self.joints["pan_joint"],
                self.joints["tilt_joint"],
            )
        r_link = (
            Rotation.from_euler("z", yaw)
            * Rotation.from_euler("z", pan)
            * Rotation.from_euler("y", tilt)
        )
        mount = np.array([x, y, 0.0]) + Rotation.from_euler("z", yaw).apply(
            [MOUNT_X, 0, MOUNT_Z0 + torso]
        )
        pos = mount + r_link.apply([CAM_FORWARD, 0, CAM_UP])
        return pos, r_link.as_matrix() @ LINK_R_OPT

    # ------------------------------------------------------------- publishing
    def _publish_loop(self) -> None:
        period = 1.0 / self.knobs.rate_hz
        tick = 0
        while self.running:
            now = time.time()
            self._step(now)
            self._publish_state(now)
            if tick % 3 == 0 and any(
                self.subscribed(t)
                for t in (
                    "/movo_camera/sd/points",
                    "/movo_camera/sd/image_color_rect",
                    "/movo_camera/sd/image_depth_rect",
                )
            ):
                self._publish_camera(now)
            tick += 1
            time.sleep(period)

    def _publish_state(self, now: float) -> None:
        with self.lock:
            (bx, by), byaw = self.odom_T_base()
            torso, pan, tilt = (
                self.joints["linear_joint"],
                self.joints["pan_joint"],
                self.joints["tilt_joint"],
            )
            head_q = (Rotation.from_euler("z", pan) * Rotation.from_euler("y", tilt)).as_quat()
            tfs = [
                dict(self._odom_tf, header=header("map", now)),
                tf_msg("odom", "base_link", [bx, by, 0], yaw_quat(byaw), now),
                tf_msg(
                    "base_link", "movo_head_tilt_link", [MOUNT_X, 0, MOUNT_Z0 + torso], head_q, now
                ),
            ]
            names = list(self.joints)
            js = {
                "header": header("", now),
                "name": names,
                "position": [self.joints[n] for n in names],
                "velocity": [],
                "effort": [],
            }
            statuses = {}
            results = []
            for server, goals in self.goals.items():
                statuses[server] = [
                    {
                        "goal_id": {"stamp": ros_time(now), "id": g.gid},
                        "status": g.status,
                        "text": g.text,
                    }
                    for g in goals.values()
                ]
                for g in goals.values():
                    if g.status in (SUCCEEDED, ABORTED, PREEMPTED) and not g.result_sent:
                        g.result_sent = True
                        results.append((server, g))
        self.publish("/tf", {"transforms": tfs})
        self.publish("/joint_states", js)
        for server, status_list in statuses.items():
            self.publish(
                server + "/status", {"header": header("", now), "status_list": status_list}
            )
        for server, g in results:
            status = {
                "goal_id": {"stamp": ros_time(now), "id": g.gid},
                "status": g.status,
                "text": g.text,
            }
            result = {} if server == self.MOVE_BASE else {"error_code": 0, "error_string": ""}
            self.publish(
                server + "/result", {"header": header("", now), "status": status, "result": result}
            )

    def render(self) -> tuple[np.ndarray, np.ndarray]:
        """RGB (rows, cols, 3) uint8 and depth (rows, cols) float32 m (nan: no return)."""
        pos, rot = self.camera_in_map()
        v, u = np.mgrid[0:ROWS, 0:COLS].astype(np.float64)
        rays = np.stack([(u - COLS / 2) / FX, (v - ROWS / 2) / FY, np.ones_like(u)], -1).reshape(
            -1, 3
        )
        dirs = rays @ rot.T
        best = np.full(len(dirs), np.inf)
        colour = np.zeros((len(dirs), 3), np.uint8)
        with np.errstate(divide="ignore", invalid="ignore"):
            t_floor = np.where(dirs[:, 2] < -1e-9, -pos[2] / dirs[:, 2], np.inf)
            best, colour[np.isfinite(t_floor)] = t_floor, (110, 110, 110)
            for centre, size, rgb in self.knobs.boxes:
                lo, hi = (
                    np.asarray(centre) - np.asarray(size) / 2,
                    np.asarray(centre) + np.asarray(size) / 2,
                )
                t1, t2 = (lo - pos) / dirs, (hi - pos) / dirs
                tn, tf = np.nanmax(np.minimum(t1, t2), 1), np.nanmin(np.maximum(t1, t2), 1)
                hit = (tn <= tf) & (tn > 0) & (tn < best)
                best[hit] = tn[hit]
                colour[hit] = rgb
        depth = np.where(best <= 4.5, best, np.nan).astype(np.float32)
        return colour.reshape(ROWS, COLS, 3), depth.reshape(ROWS, COLS)

    def _publish_camera(self, now: float) -> None:
        rgb, depth = self.render()
        hdr = header(CAMERA_FRAME, now)
        v, u = np.mgrid[0:ROWS, 0:COLS].astype(np.float32)
        pts = np.stack(
            [(u - COLS / 2) / FX * depth, (v - ROWS / 2) / FY * depth, depth], -1
        ).astype("<f4")
        cloud = {
            "header": hdr,
            "height": ROWS,
            "width": COLS,
            "is_bigendian": False,
            "is_dense": False,
            "fields": [
                {"name": n, "offset": 4 * i, "datatype": 7, "count": 1} for i, n in enumerate("xyz")
            ],
            "point_step": 12,
            "row_step": 12 * COLS,
            "data": base64.b64encode(pts.tobytes()).decode(),
        }
        self.publish("/movo_camera/sd/points", cloud)
        self.publish(
            "/movo_camera/sd/image_color_rect",
            {
                "header": hdr,
                "height": ROWS,
                "width": COLS,
                "encoding": "rgb8",
                "is_bigendian": 0,
                "step": 3 * COLS,
                "data": base64.b64encode(rgb.tobytes()).decode(),
            },
        )
        self.publish(
            "/movo_camera/sd/image_depth_rect",
            {
                "header": hdr,
                "height": ROWS,
                "width": COLS,
                "encoding": "32FC1",
                "is_bigendian": 0,
                "step": 4 * COLS,
                "data": base64.b64encode(depth.astype("<f4").tobytes()).decode(),
            },
        )
        self.publish(
            "/movo_camera/sd/camera_info",
            {
                "header": hdr,
                "height": ROWS,
                "width": COLS,
                "distortion_model": "plumb_bob",
                "D": [0.0] * 5,
                "K": [FX, 0.0, COLS / 2, 0.0, FY, ROWS / 2, 0.0, 0.0, 1.0],
                "R": [1.0, 0, 0, 0, 1.0, 0, 0, 0, 1.0],
                "P": [FX, 0.0, COLS / 2, 0.0, 0.0, FY, ROWS / 2, 0.0, 0.0, 0.0, 1.0, 0.0],
            },
        )

    # ------------------------------------------------------------- goals from the client
    def on_publish(self, topic: str, msg: dict) -> None:
        now = time.time()
        for server in self.goals:
            if topic == server + "/goal":
                self._new_goal(server, msg, now)
            elif topic == server + "/cancel":
                gid = msg.get("id", "")
                self.cancels.append((server, gid))
                with self.lock:
                    for g in self.goals[server].values():
                        if g.status == ACTIVE and (gid in ("", g.gid)):
                            g.status = PREEMPTED
                            if server == self.MOVE_BASE:
                                g.target = self.base.copy()

    def _new_goal(self, server: str, msg: dict, now: float) -> None:
        gid = msg["goal_id"]["id"]
        goal = msg["goal"]
        with self.lock:
            for g in self.goals[server].values():  # a new goal preempts the old one
                if g.status == ACTIVE:
                    g.status = PREEMPTED
            if server == self.MOVE_BASE:
                tp = goal["target_pose"]
                p, q = tp["pose"]["position"], tp["pose"]["orientation"]
                yaw = Rotation.from_quat([q["x"], q["y"], q["z"], q["w"]]).as_euler("zyx")[0]
                target = np.array([p["x"], p["y"], yaw])
                frame = tp["header"]["frame_id"].lstrip("/")
                g = _Goal(gid, self.base.copy(), target, now, 0.0)
                if frame != "map":
                    g.status, g.text = ABORTED, f"unknown frame {frame}"
                elif self.knobs.abort_base:
                    g.status, g.text = ABORTED, "Failed to find a valid plan."
                else:
                    dyaw = (target[2] - self.base[2] + np.pi) % (2 * np.pi) - np.pi
                    g.target = np.array([target[0], target[1], self.base[2] + dyaw])
                    g.duration = max(
                        np.hypot(*(target[:2] - self.base[:2])) / self.knobs.base_speed,
                        abs(dyaw) / self.knobs.yaw_rate,
                    )
            else:
                traj = goal["trajectory"]
                names = traj["joint_names"]
                target = np.array(traj["points"][-1]["positions"], float)
                start = np.array([self.joints.get(n, 0.0) for n in names])
                g = _Goal(
                    gid,
                    start,
                    target,
                    now,
                    float(np.max(np.abs(target - start))) / self.knobs.joint_speed,
                )
                self._joint_goal_names[gid] = names
                limits = {
                    "linear_joint": TORSO_RANGE,
                    "pan_joint": PAN_RANGE,
                    "tilt_joint": TILT_RANGE,
                }
                for n, v in zip(names, target):
                    if n not in limits:
                        g.status, g.text = ABORTED, f"unknown joint {n}"
                    elif not limits[n][0] - 1e-9 <= v <= limits[n][1] + 1e-9:
                        g.status, g.text = ABORTED, f"{n} target {v} outside {limits[n]}"
            self.goals[server][gid] = g
