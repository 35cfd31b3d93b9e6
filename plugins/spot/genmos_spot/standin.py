"""A Spot stand-in: the robot's gRPC services, served from the SDK's own definitions (bosdyn-api).

It lets the real ``bosdyn-client`` talk to something on a loopback port with the real wire
protocol: TLS with a test CA (``genmos_spot.testcert``), service authorities from a directory,
user tokens, time sync (with a robot clock deliberately skewed from the local one, so a client
that skips time sync sends expired commands), leases (take, retain, return; another client can
steal the lease), power, e-stop status, the frame tree, body SE2 trajectories, arm Cartesian
and named moves, and the hand camera's RGB and aligned depth images of a tiny ray-cast scene
(a floor plus boxes).

Fault knobs on :class:`StandinKnobs` drive the failure tests: a body that never reaches its
goal, an RPC that answers late, an e-stopped robot, a stolen lease. This is a test double, not a
simulator: motion is a straight-line interpolation at a fixed speed.
"""

from __future__ import annotations

import threading
import time
from concurrent import futures
from dataclasses import dataclass, field

import grpc
import jwt
import numpy as np
from bosdyn.api import (
    arm_command_pb2,
    auth_pb2,
    auth_service_pb2_grpc,
    basic_command_pb2,
    directory_pb2,
    directory_service_pb2_grpc,
    estop_pb2,
    estop_service_pb2_grpc,
    geometry_pb2,
    header_pb2,
    image_pb2,
    image_service_pb2_grpc,
    lease_pb2,
    lease_service_pb2_grpc,
    power_pb2,
    power_service_pb2_grpc,
    robot_command_pb2,
    robot_command_service_pb2_grpc,
    robot_id_pb2,
    robot_id_service_pb2_grpc,
    robot_state_pb2,
    robot_state_service_pb2_grpc,
    time_sync_pb2,
    time_sync_service_pb2_grpc,
)
from bosdyn.client.lease import Lease
from google.protobuf import timestamp_pb2
from scipy.spatial.transform import Rotation

from genmos.geometry import Pose
from genmos_spot.frames import compose, from_se3, inverse, to_se3_proto, yaw_pose
from genmos_spot.testcert import TestCertificates, make_test_certificates

USERNAME, PASSWORD = "user", "standin-password"
SERIAL = "standin-0001"
CLOCK_ID = "standin-clock"
BODY_Z = 0.5  # body frame height above the floor when standing (m)
STOW_HAND = yaw_pose(0.55, 0.0, 0.25, 0.0)  # body_T_hand with the arm stowed
# hand_T_sensor: the optical frame sits 5 cm ahead of the hand; optical z = hand x, x = -hand y.
HAND_T_SENSOR = Pose(
    [0.05, 0.0, 0.02],
    Rotation.from_matrix(np.array([[0, 0, 1], [-1, 0, 0], [0, -1, 0]], float)).as_quat(),
)
VISION_T_ODOM = yaw_pose(1.5, -0.5, 0.0, 0.3)  # the two world frames differ, as on a real robot
COLOR_SOURCE, DEPTH_SOURCE = "hand_color_image", "hand_depth_in_hand_color_frame"
SENSOR_FRAME = "hand_color_image_sensor"
ROWS, COLS, FX, FY = 120, 160, 130.0, 130.0
DEPTH_SCALE, MAX_DEPTH = 1000.0, 4.0
ARM_REACH = 1.1  # max distance shoulder -> hand (m)
SHOULDER = np.array([0.29, 0.0, 0.1])  # in the body frame

# (name, authority, service type) as the real robot lists them in its directory.
SERVICES = [
    ("auth", "auth.spot.robot", "bosdyn.api.AuthService"),
    ("robot-id", "id.spot.robot", "bosdyn.api.RobotIdService"),
    ("directory", "api.spot.robot", "bosdyn.api.DirectoryService"),
    ("time-sync", "api.spot.robot", "bosdyn.api.TimeSyncService"),
    ("lease", "api.spot.robot", "bosdyn.api.LeaseService"),
    ("estop", "estop.spot.robot", "bosdyn.api.EstopService"),
    ("power", "power.spot.robot", "bosdyn.api.PowerService"),
    ("robot-state", "state.spot.robot", "bosdyn.api.RobotStateService"),
    ("robot-command", "command.spot.robot", "bosdyn.api.RobotCommandService"),
    ("image", "api.spot.robot", "bosdyn.api.ImageService"),
]


@dataclass
class StandinKnobs:
    """Faults and speeds the tests set. All take effect on the next request."""

    stall_body: bool = False  # the body never reaches an SE2 goal (a command that times out)
    rpc_delay_s: dict[str, float] = field(default_factory=dict)  # method name -> answer delay
    estopped: bool = False
    clock_skew_s: float = 1000.0  # robot clock = local clock + skew
    speed: float = 2.0  # m/s of the body
    yaw_rate: float = 3.0  # rad/s of the body
    arm_speed: float = 2.0  # m/s of the hand
    boxes: list[
        tuple[tuple[float, float, float], tuple[float, float, float], tuple[int, int, int]]
    ] = field(
        default_factory=lambda: [((2.0, 0.0, 0.25), (0.5, 0.5, 0.5), (200, 40, 40))]
    )  # (centre, size, rgb) in odom


@dataclass
class _Motion:
    start: np.ndarray  # (x, y, yaw)
    goal: np.ndarray
    t0: float
    duration: float
    end_time: float  # robot-clock end time of the command
    stopped_at: np.ndarray | None = None


@dataclass
class _ArmMotion:
    start: Pose  # body_T_hand
    goal: Pose
    t0: float
    duration: float
    reachable: bool


class SpotStandin:
    """The robot's state plus every servicer. Start with :meth:`start`, stop with :meth:`stop`."""

    def __init__(self, knobs: StandinKnobs | None = None, certs: TestCertificates | None = None):
        self.knobs = knobs or StandinKnobs()
        self.certs = certs or make_test_certificates()
        self._lock = threading.RLock()
        self._secret = "genmos-spot-standin-hmac-secret-0123456789"
        self._tokens: set[str] = set()
        self.body = np.array([0.0, 0.0, 0.0])  # odom x, y, yaw
        self.body_T_hand = STOW_HAND
        self.powered = False
        self.standing = False
        self._motion: _Motion | None = None
        self._arm: _ArmMotion | None = None
        self._lease: lease_pb2.Lease | None = None
        self._lease_owner = lease_pb2.LeaseOwner()
        self._lease_count = 0
        self._commands: dict[int, tuple[str, object]] = {}
        self._next_id = 1
        self.requests: list[str] = []  # RPC method names, in order (for assertions)
        self.rejected: list[str] = []  # why requests were refused
        self.server: grpc.Server | None = None
        self.port = 0

    # ----------------------------------------------------------------- lifecycle
    def start(self) -> int:
        """Serve on 127.0.0.1 (a free port); returns the port."""
        self.server = grpc.server(futures.ThreadPoolExecutor(max_workers=8))
        servicers = [
            (auth_service_pb2_grpc.add_AuthServiceServicer_to_server, _Auth),
            (robot_id_service_pb2_grpc.add_RobotIdServiceServicer_to_server, _RobotId),
            (directory_service_pb2_grpc.add_DirectoryServiceServicer_to_server, _Directory),
            (time_sync_service_pb2_grpc.add_TimeSyncServiceServicer_to_server, _TimeSync),
            (lease_service_pb2_grpc.add_LeaseServiceServicer_to_server, _LeaseService),
            (estop_service_pb2_grpc.add_EstopServiceServicer_to_server, _Estop),
            (power_service_pb2_grpc.add_PowerServiceServicer_to_server, _Power),
            (robot_state_service_pb2_grpc.add_RobotStateServiceServicer_to_server, _RobotState),
            (
                robot_command_service_pb2_grpc.add_RobotCommandServiceServicer_to_server,
                _RobotCommand,
            ),
            (image_service_pb2_grpc.add_ImageServiceServicer_to_server, _Image),
        ]
        for add, cls in servicers:
            add(cls(self), self.server)
        creds = grpc.ssl_server_credentials([(self.certs.server_key, self.certs.server_cert)])
        self.port = self.server.add_secure_port("127.0.0.1:0", creds)
        self.server.start()
        return self.port

    def stop(self) -> None:
        if self.server is not None:
            self.server.stop(grace=0.2).wait(2.0)
            self.server = None

    def __enter__(self) -> SpotStandin:
        self.start()
        return self

    def __exit__(self, *exc) -> None:
        self.stop()

    # ----------------------------------------------------------------- clocks, headers
    def robot_now(self) -> float:
        return time.time() + self.knobs.clock_skew_s

    def _stamp(self, ts: timestamp_pb2.Timestamp, t: float | None = None) -> None:
        ts.FromNanoseconds(int((self.robot_now() if t is None else t) * 1e9))

    def begin(self, name: str, request, response, context, auth: bool = True):
        """Common request handling: record, delay, authenticate, fill the response header."""
        self.requests.append(name)
        delay = self.knobs.rpc_delay_s.get(name, 0.0)
        if delay > 0:
            time.sleep(delay)
        if auth:
            meta = dict(context.invocation_metadata())
            token = meta.get("authorization", "").removeprefix("Bearer ")
            if token not in self._tokens:
                self.rejected.append(f"{name}: no valid user token")
                context.abort(grpc.StatusCode.UNAUTHENTICATED, "a valid user token is required")
        hdr = response.header
        hdr.request_header.CopyFrom(request.header)
        self._stamp(hdr.request_received_timestamp)
        self._stamp(hdr.response_timestamp)
        hdr.error.code = header_pb2.CommonError.CODE_OK
        return response

    def mint_token(self, username: str) -> str:
        token = jwt.encode(
            {"sub": username, "iat": int(time.time()), "exp": int(time.time()) + 3600},
            self._secret,
            algorithm="HS256",
        )
        self._tokens.add(token)
        return token

    # ----------------------------------------------------------------- leases
    def issue_lease(self, client_name: str) -> lease_pb2.Lease:
        with self._lock:
            self._lease_count += 1
            self._lease = lease_pb2.Lease(
                resource="body",
                epoch="standin-epoch",
                sequence=[self._lease_count],
                client_names=[client_name],
            )
            self._lease_owner = lease_pb2.LeaseOwner(client_name=client_name, user_name=USERNAME)
            return self._lease

    def steal_lease(self, client_name: str = "tablet") -> None:
        """Another client takes the body lease (as the tablet's "take control" does)."""
        self.issue_lease(client_name)

    def check_lease(self, attempted: lease_pb2.Lease) -> lease_pb2.LeaseUseResult:
        with self._lock:
            result = lease_pb2.LeaseUseResult(owner=self._lease_owner, attempted_lease=attempted)
            if self._lease is None:
                result.status = lease_pb2.LeaseUseResult.STATUS_REVOKED
                return result
            result.latest_known_lease.CopyFrom(self._lease)
            cmp = Lease(attempted).compare(Lease(self._lease))
            if cmp in (Lease.CompareResult.SAME, Lease.CompareResult.SUB_LEASE):
                result.status = lease_pb2.LeaseUseResult.STATUS_OK
            elif cmp is Lease.CompareResult.NEWER:
                result.status = lease_pb2.LeaseUseResult.STATUS_OK
                self._lease = attempted  # the newest lease seen becomes the active one
            elif cmp is Lease.CompareResult.DIFFERENT_EPOCHS:
                result.status = lease_pb2.LeaseUseResult.STATUS_WRONG_EPOCH
            elif cmp is Lease.CompareResult.DIFFERENT_RESOURCES:
                result.status = lease_pb2.LeaseUseResult.STATUS_INVALID_LEASE
            else:
                result.status = lease_pb2.LeaseUseResult.STATUS_OLDER
            if result.status != lease_pb2.LeaseUseResult.STATUS_OK:
                self.rejected.append(
                    f"lease {list(attempted.sequence)}: {lease_pb2.LeaseUseResult.Status.Name(result.status)}"
                )
            return result

    # ----------------------------------------------------------------- kinematics
    def body_state(self) -> np.ndarray:
        """Current body (x, y, yaw) in odom, advancing any SE2 motion."""
        with self._lock:
            m = self._motion
            if m is None:
                return self.body.copy()
            if m.stopped_at is not None:
                return m.stopped_at.copy()
            if self.knobs.stall_body:
                return m.start.copy()
            frac = 1.0 if m.duration <= 0 else min(1.0, (time.monotonic() - m.t0) / m.duration)
            d = m.goal - m.start
            d[2] = (d[2] + np.pi) % (2 * np.pi) - np.pi
            cur = m.start + frac * d
            if frac >= 1.0:
                self.body = m.goal.copy()
            return cur

    def hand_in_body(self) -> Pose:
        with self._lock:
            a = self._arm
            if a is None or not a.reachable:
                return self.body_T_hand
            if time.monotonic() - a.t0 >= a.duration:
                self.body_T_hand = a.goal
                return a.goal
            return a.start  # the stand-in reports the hand at its start until it arrives

    def odom_T_body(self) -> Pose:
        x, y, yaw = self.body_state()
        return yaw_pose(x, y, BODY_Z if self.standing else 0.15, yaw)

    def frame_tree(self, with_sensor: bool) -> geometry_pb2.FrameTreeSnapshot:
        """The snapshot as the robot sends it: rooted at "body", world frames as its children."""
        odom_T_body = self.odom_T_body()
        body_T_odom = inverse(odom_T_body)
        body_T_vision = compose(body_T_odom, inverse(VISION_T_ODOM))
        snap = geometry_pb2.FrameTreeSnapshot()
        edges = snap.child_to_parent_edge_map
        edges["body"].parent_frame_name = ""
        edges["body"].parent_tform_child.rotation.w = 1.0
        for name, parent, pose in [
            ("odom", "body", body_T_odom),
            ("vision", "body", body_T_vision),
            ("hand", "body", self.hand_in_body()),
        ] + ([(SENSOR_FRAME, "hand", HAND_T_SENSOR)] if with_sensor else []):
            edges[name].parent_frame_name = parent
            edges[name].parent_tform_child.CopyFrom(to_se3_proto(pose))
        return snap

    def frame_T_body(self, frame: str) -> Pose | None:
        if frame == "odom":
            return self.odom_T_body()
        if frame == "vision":
            return compose(VISION_T_ODOM, self.odom_T_body())
        if frame in ("body", "flat_body"):
            return Pose([0, 0, 0])
        return None

    def odom_from(self, frame: str) -> Pose | None:
        """odom_T_frame for the frames commands may name."""
        if frame == "odom":
            return Pose([0, 0, 0])
        if frame == "vision":
            return inverse(VISION_T_ODOM)
        if frame in ("body", "flat_body"):
            return self.odom_T_body()
        return None

    # ----------------------------------------------------------------- camera
    def render(self) -> tuple[np.ndarray, np.ndarray, Pose]:
        """RGB (rows, cols, 3) uint8 and depth (rows, cols) uint16 (mm) from the hand camera."""
        odom_T_cam = compose(compose(self.odom_T_body(), self.hand_in_body()), HAND_T_SENSOR)
        v, u = np.mgrid[0:ROWS, 0:COLS].astype(np.float64)
        rays_cam = np.stack(
            [(u - COLS / 2) / FX, (v - ROWS / 2) / FY, np.ones_like(u)], axis=-1
        ).reshape(-1, 3)
        dirs = rays_cam @ odom_T_cam.rotation.T  # per unit optical depth
        origin = odom_T_cam.position
        t_best = np.full(len(dirs), np.inf)
        colour = np.zeros((len(dirs), 3), np.uint8)
        with np.errstate(divide="ignore", invalid="ignore"):
            t_floor = np.where(dirs[:, 2] < -1e-9, -origin[2] / dirs[:, 2], np.inf)
            hit = t_floor < t_best
            t_best[hit] = t_floor[hit]
            colour[hit] = (120, 120, 120)
            for centre, size, rgb in self.knobs.boxes:
                lo = np.asarray(centre) - np.asarray(size) / 2
                hi = np.asarray(centre) + np.asarray(size) / 2
                t1, t2 = (lo - origin) / dirs, (hi - origin) / dirs
                t_near = np.nanmax(np.minimum(t1, t2), axis=1)
                t_far = np.nanmin(np.maximum(t1, t2), axis=1)
                box_hit = (t_near <= t_far) & (t_near > 0) & (t_near < t_best)
                t_best[box_hit] = t_near[box_hit]
                colour[box_hit] = rgb
        depth = np.where(t_best <= MAX_DEPTH, np.rint(t_best * DEPTH_SCALE), 0).astype(np.uint16)
        return colour.reshape(ROWS, COLS, 3), depth.reshape(ROWS, COLS), odom_T_cam

    def source(self, name: str) -> image_pb2.ImageSource:
        src = image_pb2.ImageSource(name=name, rows=ROWS, cols=COLS)
        src.pinhole.intrinsics.focal_length.x = FX
        src.pinhole.intrinsics.focal_length.y = FY
        src.pinhole.intrinsics.principal_point.x = COLS / 2
        src.pinhole.intrinsics.principal_point.y = ROWS / 2
        if name == DEPTH_SOURCE:
            src.image_type = image_pb2.ImageSource.IMAGE_TYPE_DEPTH
            src.depth_scale = DEPTH_SCALE
            src.pixel_formats.append(image_pb2.Image.PIXEL_FORMAT_DEPTH_U16)
        else:
            src.image_type = image_pb2.ImageSource.IMAGE_TYPE_VISUAL
            src.pixel_formats.append(image_pb2.Image.PIXEL_FORMAT_RGB_U8)
        return src


class _Servicer:
    def __init__(self, robot: SpotStandin):
        self.robot = robot


class _Auth(_Servicer, auth_service_pb2_grpc.AuthServiceServicer):
    def GetAuthToken(self, request, context):
        resp = self.robot.begin(
            "GetAuthToken", request, auth_pb2.GetAuthTokenResponse(), context, auth=False
        )
        if request.token and request.token in self.robot._tokens:
            resp.status, resp.token = (
                auth_pb2.GetAuthTokenResponse.STATUS_OK,
                self.robot.mint_token(USERNAME),
            )
        elif request.username == USERNAME and request.password == PASSWORD:
            resp.status, resp.token = (
                auth_pb2.GetAuthTokenResponse.STATUS_OK,
                self.robot.mint_token(request.username),
            )
        else:
            resp.status = auth_pb2.GetAuthTokenResponse.STATUS_INVALID_LOGIN
        return resp


class _RobotId(_Servicer, robot_id_service_pb2_grpc.RobotIdServiceServicer):
    def GetRobotId(self, request, context):
        resp = self.robot.begin(
            "GetRobotId", request, robot_id_pb2.RobotIdResponse(), context, auth=False
        )
        resp.robot_id.serial_number, resp.robot_id.species, resp.robot_id.nickname = (
            SERIAL,
            "spot",
            "standin",
        )
        resp.robot_id.software_release.version.major_version = 5
        return resp


class _Directory(_Servicer, directory_service_pb2_grpc.DirectoryServiceServicer):
    def ListServiceEntries(self, request, context):
        resp = self.robot.begin(
            "ListServiceEntries", request, directory_pb2.ListServiceEntriesResponse(), context
        )
        for name, authority, type_ in SERVICES:
            resp.service_entries.add(
                name=name,
                type=type_,
                authority=authority,
                user_token_required=name not in ("auth", "robot-id"),
            )
        return resp

    def GetServiceEntry(self, request, context):
        resp = self.robot.begin(
            "GetServiceEntry", request, directory_pb2.GetServiceEntryResponse(), context
        )
        for name, authority, type_ in SERVICES:
            if name == request.service_name:
                resp.status = directory_pb2.GetServiceEntryResponse.STATUS_OK
                resp.service_entry.CopyFrom(
                    directory_pb2.ServiceEntry(name=name, type=type_, authority=authority)
                )
                return resp
        resp.status = directory_pb2.GetServiceEntryResponse.STATUS_NONEXISTENT_SERVICE
        return resp


class _TimeSync(_Servicer, time_sync_service_pb2_grpc.TimeSyncServiceServicer):
    def TimeSyncUpdate(self, request, context):
        resp = self.robot.begin(
            "TimeSyncUpdate", request, time_sync_pb2.TimeSyncUpdateResponse(), context
        )
        resp.clock_identifier = CLOCK_ID
        # The stand-in knows its skew exactly; a real robot estimates it from round trips.
        resp.state.status = time_sync_pb2.TimeSyncState.STATUS_OK
        resp.state.best_estimate.clock_skew.FromNanoseconds(
            int(self.robot.knobs.clock_skew_s * 1e9)
        )
        resp.state.best_estimate.round_trip_time.FromNanoseconds(200_000)
        resp.state.measurement_time.FromNanoseconds(int(self.robot.robot_now() * 1e9))
        resp.previous_estimate.CopyFrom(resp.state.best_estimate)
        return resp


class _LeaseService(_Servicer, lease_service_pb2_grpc.LeaseServiceServicer):
    def AcquireLease(self, request, context):
        resp = self.robot.begin("AcquireLease", request, lease_pb2.AcquireLeaseResponse(), context)
        if request.resource != "body":
            resp.status = lease_pb2.AcquireLeaseResponse.STATUS_INVALID_RESOURCE
        elif self.robot._lease is not None:
            resp.status = lease_pb2.AcquireLeaseResponse.STATUS_RESOURCE_ALREADY_CLAIMED
            resp.lease_owner.CopyFrom(self.robot._lease_owner)
        else:
            resp.status = lease_pb2.AcquireLeaseResponse.STATUS_OK
            resp.lease.CopyFrom(self.robot.issue_lease(request.header.client_name))
            resp.lease_owner.CopyFrom(self.robot._lease_owner)
        return resp

    def TakeLease(self, request, context):
        resp = self.robot.begin("TakeLease", request, lease_pb2.TakeLeaseResponse(), context)
        if request.resource != "body":
            resp.status = lease_pb2.TakeLeaseResponse.STATUS_INVALID_RESOURCE
            return resp
        resp.status = lease_pb2.TakeLeaseResponse.STATUS_OK
        resp.lease.CopyFrom(self.robot.issue_lease(request.header.client_name))
        resp.lease_owner.CopyFrom(self.robot._lease_owner)
        return resp

    def ReturnLease(self, request, context):
        resp = self.robot.begin("ReturnLease", request, lease_pb2.ReturnLeaseResponse(), context)
        result = self.robot.check_lease(request.lease)
        if result.status == lease_pb2.LeaseUseResult.STATUS_OK:
            with self.robot._lock:
                self.robot._lease = None
                self.robot._lease_owner = lease_pb2.LeaseOwner()
            resp.status = lease_pb2.ReturnLeaseResponse.STATUS_OK
        else:
            resp.status = lease_pb2.ReturnLeaseResponse.STATUS_NOT_ACTIVE_LEASE
        return resp

    def RetainLease(self, request, context):
        resp = self.robot.begin("RetainLease", request, lease_pb2.RetainLeaseResponse(), context)
        resp.lease_use_result.CopyFrom(self.robot.check_lease(request.lease))
        return resp

    def ListLeases(self, request, context):
        resp = self.robot.begin("ListLeases", request, lease_pb2.ListLeasesResponse(), context)
        res = resp.resources.add(resource="body")
        if self.robot._lease is not None:
            res.lease.CopyFrom(self.robot._lease)
            res.lease_owner.CopyFrom(self.robot._lease_owner)
        return resp


class _Estop(_Servicer, estop_service_pb2_grpc.EstopServiceServicer):
    def GetEstopSystemStatus(self, request, context):
        resp = self.robot.begin(
            "GetEstopSystemStatus", request, estop_pb2.GetEstopSystemStatusResponse(), context
        )
        level = (
            estop_pb2.ESTOP_LEVEL_CUT if self.robot.knobs.estopped else estop_pb2.ESTOP_LEVEL_NONE
        )
        resp.status.stop_level = level
        return resp


class _Power(_Servicer, power_service_pb2_grpc.PowerServiceServicer):
    def PowerCommand(self, request, context):
        resp = self.robot.begin("PowerCommand", request, power_pb2.PowerCommandResponse(), context)
        resp.lease_use_result.CopyFrom(self.robot.check_lease(request.lease))
        if resp.lease_use_result.status != lease_pb2.LeaseUseResult.STATUS_OK:
            return resp
        if self.robot.knobs.estopped:
            resp.status = power_pb2.STATUS_ESTOPPED
            return resp
        self.robot.powered = request.request == power_pb2.PowerCommandRequest.REQUEST_ON_MOTORS
        if not self.robot.powered:
            self.robot.standing = False
        resp.status = power_pb2.STATUS_SUCCESS
        resp.power_command_id = 1
        return resp

    def PowerCommandFeedback(self, request, context):
        resp = self.robot.begin(
            "PowerCommandFeedback", request, power_pb2.PowerCommandFeedbackResponse(), context
        )
        resp.status = power_pb2.STATUS_SUCCESS
        return resp


class _RobotState(_Servicer, robot_state_service_pb2_grpc.RobotStateServiceServicer):
    def GetRobotState(self, request, context):
        resp = self.robot.begin(
            "GetRobotState", request, robot_state_pb2.RobotStateResponse(), context
        )
        state = resp.robot_state
        state.power_state.motor_power_state = (
            robot_state_pb2.PowerState.MOTOR_POWER_STATE_ON
            if self.robot.powered
            else robot_state_pb2.PowerState.MOTOR_POWER_STATE_OFF
        )
        state.kinematic_state.transforms_snapshot.CopyFrom(self.robot.frame_tree(with_sensor=False))
        self.robot._stamp(state.kinematic_state.acquisition_timestamp)
        return resp


def _end_time(cmd: robot_command_pb2.RobotCommand) -> float | None:
    sync = cmd.synchronized_command
    if sync.HasField("mobility_command") and sync.mobility_command.HasField(
        "se2_trajectory_request"
    ):
        t = sync.mobility_command.se2_trajectory_request.end_time
        return t.seconds + t.nanos * 1e-9
    return None


class _RobotCommand(_Servicer, robot_command_service_pb2_grpc.RobotCommandServiceServicer):
    def RobotCommand(self, request, context):
        robot = self.robot
        resp = robot.begin(
            "RobotCommand", request, robot_command_pb2.RobotCommandResponse(), context
        )
        resp.lease_use_result.CopyFrom(robot.check_lease(request.lease))
        if resp.lease_use_result.status != lease_pb2.LeaseUseResult.STATUS_OK:
            resp.status = robot_command_pb2.RobotCommandResponse.STATUS_UNKNOWN
            return resp
        if not robot.powered:
            resp.status = robot_command_pb2.RobotCommandResponse.STATUS_NOT_POWERED_ON
            return resp
        cmd = request.command
        end = _end_time(cmd)
        if end is not None:
            # Robot time is local + skew: an end time not converted through time sync is far
            # in the past and the command expires, as on the real robot.
            if end < robot.robot_now():
                robot.rejected.append("RobotCommand: expired")
                resp.status = robot_command_pb2.RobotCommandResponse.STATUS_EXPIRED
                return resp
        with robot._lock:
            cid = robot._next_id
            robot._next_id += 1
            status = self._apply(cid, cmd, end)
        resp.status = status
        resp.robot_command_id = (
            cid if status == robot_command_pb2.RobotCommandResponse.STATUS_OK else 0
        )
        return resp

    def _apply(self, cid: int, cmd: robot_command_pb2.RobotCommand, end: float | None) -> int:
        robot = self.robot
        ok = robot_command_pb2.RobotCommandResponse.STATUS_OK
        if cmd.HasField("full_body_command"):
            if cmd.full_body_command.HasField("stop_request"):
                self._stop_all()
                robot._commands[cid] = ("stop", None)
                return ok
            return robot_command_pb2.RobotCommandResponse.STATUS_UNSUPPORTED
        sync = cmd.synchronized_command
        kinds = []
        if sync.HasField("mobility_command"):
            mob = sync.mobility_command
            if mob.HasField("stand_request"):
                robot.standing = True
                kinds.append(("stand", None))
            elif mob.HasField("stop_request"):
                self._stop_all()
                kinds.append(("stop", None))
            elif mob.HasField("se2_trajectory_request"):
                req = mob.se2_trajectory_request
                odom_T_frame = robot.odom_from(req.se2_frame_name)
                if odom_T_frame is None or not req.trajectory.points:
                    return robot_command_pb2.RobotCommandResponse.STATUS_UNKNOWN_FRAME
                p = req.trajectory.points[-1].pose
                goal = compose(odom_T_frame, yaw_pose(p.position.x, p.position.y, 0.0, p.angle))
                start = robot.body_state()
                robot.body = start
                gyaw = float(Rotation.from_quat(goal.quaternion).as_euler("zyx")[0])
                goal_v = np.array([goal.position[0], goal.position[1], gyaw])
                dyaw = abs((gyaw - start[2] + np.pi) % (2 * np.pi) - np.pi)
                dist = float(np.hypot(*(goal_v[:2] - start[:2])))
                duration = max(dist / robot.knobs.speed, dyaw / robot.knobs.yaw_rate)
                motion = _Motion(
                    start, goal_v, time.monotonic(), duration, end if end is not None else np.inf
                )
                robot._motion = motion
                kinds.append(("se2", motion))
            else:
                return robot_command_pb2.RobotCommandResponse.STATUS_UNSUPPORTED
        if sync.HasField("arm_command"):
            arm = sync.arm_command
            if arm.HasField("arm_cartesian_command"):
                req = arm.arm_cartesian_command
                odom_T_root = robot.odom_from(req.root_frame_name)
                if odom_T_root is None or not req.pose_trajectory_in_task.points:
                    return robot_command_pb2.RobotCommandResponse.STATUS_UNKNOWN_FRAME
                odom_T_hand = compose(
                    odom_T_root, from_se3(req.pose_trajectory_in_task.points[-1].pose)
                )
                kinds.append(("arm", self._arm_to(odom_T_hand)))
            elif arm.HasField("named_arm_position_command"):
                kinds.append(("arm", self._arm_to(compose(robot.odom_T_body(), STOW_HAND))))
            else:
                return robot_command_pb2.RobotCommandResponse.STATUS_UNSUPPORTED
        if not kinds:
            return robot_command_pb2.RobotCommandResponse.STATUS_UNSUPPORTED
        robot._commands[cid] = ("sync", kinds)
        return ok

    def _arm_to(self, odom_T_hand: Pose) -> _ArmMotion:
        robot = self.robot
        body_T_hand = compose(inverse(robot.odom_T_body()), odom_T_hand)
        start = robot.hand_in_body()
        reachable = bool(np.linalg.norm(body_T_hand.position - SHOULDER) <= ARM_REACH)
        dist = float(np.linalg.norm(body_T_hand.position - start.position))
        motion = _ArmMotion(
            start, body_T_hand, time.monotonic(), dist / robot.knobs.arm_speed + 0.05, reachable
        )
        robot._arm = motion
        return motion

    def _stop_all(self) -> None:
        robot = self.robot
        if robot._motion is not None and robot._motion.stopped_at is None:
            robot._motion.stopped_at = robot.body_state()
            robot.body = robot._motion.stopped_at.copy()

    def RobotCommandFeedback(self, request, context):
        robot = self.robot
        resp = robot.begin(
            "RobotCommandFeedback",
            request,
            robot_command_pb2.RobotCommandFeedbackResponse(),
            context,
        )
        entry = robot._commands.get(request.robot_command_id)
        processing = basic_command_pb2.RobotCommandFeedbackStatus.STATUS_PROCESSING
        if entry is None:
            resp.feedback.full_body_feedback.status = (
                basic_command_pb2.RobotCommandFeedbackStatus.STATUS_COMMAND_OVERRIDDEN
            )
            return resp
        kind, payload = entry
        if kind == "stop":
            resp.feedback.full_body_feedback.status = processing
            resp.feedback.full_body_feedback.stop_feedback.SetInParent()
            return resp
        sync = resp.feedback.synchronized_feedback
        for sub, obj in payload:
            if sub == "stand":
                sync.mobility_command_feedback.status = processing
                sync.mobility_command_feedback.stand_feedback.status = (
                    basic_command_pb2.StandCommand.Feedback.STATUS_IS_STANDING
                )
            elif sub == "stop":
                sync.mobility_command_feedback.status = processing
                sync.mobility_command_feedback.stop_feedback.SetInParent()
            elif sub == "se2":
                fb = sync.mobility_command_feedback
                se2 = fb.se2_trajectory_feedback
                if obj is not robot._motion or obj.stopped_at is not None:
                    fb.status = (
                        basic_command_pb2.RobotCommandFeedbackStatus.STATUS_COMMAND_OVERRIDDEN
                    )
                    continue
                cur = robot.body_state()
                at_goal = np.allclose(cur, obj.goal, atol=1e-6)
                if not at_goal and robot.robot_now() > obj.end_time:
                    fb.status = (
                        basic_command_pb2.RobotCommandFeedbackStatus.STATUS_COMMAND_TIMED_OUT
                    )
                    continue
                fb.status = processing
                se2.status = (
                    basic_command_pb2.SE2TrajectoryCommand.Feedback.STATUS_AT_GOAL
                    if at_goal
                    else basic_command_pb2.SE2TrajectoryCommand.Feedback.STATUS_GOING_TO_GOAL
                )
                se2.body_movement_status = (
                    basic_command_pb2.SE2TrajectoryCommand.Feedback.BODY_STATUS_SETTLED
                    if at_goal
                    else basic_command_pb2.SE2TrajectoryCommand.Feedback.BODY_STATUS_MOVING
                )
            elif sub == "arm":
                fb = sync.arm_command_feedback
                fb.status = processing
                cart = fb.arm_cartesian_feedback
                if obj is not robot._arm:
                    fb.status = (
                        basic_command_pb2.RobotCommandFeedbackStatus.STATUS_COMMAND_OVERRIDDEN
                    )
                elif not obj.reachable:
                    cart.status = (
                        arm_command_pb2.ArmCartesianCommand.Feedback.STATUS_TRAJECTORY_STALLED
                    )
                elif time.monotonic() - obj.t0 >= obj.duration:
                    robot.hand_in_body()
                    cart.status = (
                        arm_command_pb2.ArmCartesianCommand.Feedback.STATUS_TRAJECTORY_COMPLETE
                    )
                else:
                    cart.status = arm_command_pb2.ArmCartesianCommand.Feedback.STATUS_IN_PROGRESS
        return resp

    def ClearBehaviorFault(self, request, context):
        resp = self.robot.begin(
            "ClearBehaviorFault", request, robot_command_pb2.ClearBehaviorFaultResponse(), context
        )
        resp.status = robot_command_pb2.ClearBehaviorFaultResponse.STATUS_CLEARED
        return resp


class _Image(_Servicer, image_service_pb2_grpc.ImageServiceServicer):
    def ListImageSources(self, request, context):
        resp = self.robot.begin(
            "ListImageSources", request, image_pb2.ListImageSourcesResponse(), context
        )
        for name in (COLOR_SOURCE, DEPTH_SOURCE):
            resp.image_sources.append(self.robot.source(name))
        return resp

    def GetImage(self, request, context):
        robot = self.robot
        resp = robot.begin("GetImage", request, image_pb2.GetImageResponse(), context)
        rgb, depth, _ = robot.render()
        snapshot = robot.frame_tree(with_sensor=True)
        for req in request.image_requests:
            out = resp.image_responses.add()
            if req.image_source_name not in (COLOR_SOURCE, DEPTH_SOURCE):
                out.status = image_pb2.ImageResponse.STATUS_UNKNOWN_CAMERA
                continue
            out.status = image_pb2.ImageResponse.STATUS_OK
            out.source.CopyFrom(robot.source(req.image_source_name))
            shot = out.shot
            shot.frame_name_image_sensor = SENSOR_FRAME
            shot.transforms_snapshot.CopyFrom(snapshot)
            robot._stamp(shot.acquisition_time)
            img = shot.image
            img.rows, img.cols = ROWS, COLS
            if req.image_source_name == DEPTH_SOURCE:
                img.format = image_pb2.Image.FORMAT_RAW
                img.pixel_format = image_pb2.Image.PIXEL_FORMAT_DEPTH_U16
                img.data = depth.astype("<u2").tobytes()
            elif req.image_format in (image_pb2.Image.FORMAT_RAW,):
                img.format = image_pb2.Image.FORMAT_RAW
                img.pixel_format = image_pb2.Image.PIXEL_FORMAT_RGB_U8
                img.data = rgb.tobytes()
            else:  # the robot's default for visual sources is JPEG
                import io

                from PIL import Image as PILImage

                buf = io.BytesIO()
                PILImage.fromarray(rgb).save(
                    buf, format="JPEG", quality=max(1, int(req.quality_percent or 75))
                )
                img.format = image_pb2.Image.FORMAT_JPEG
                img.pixel_format = image_pb2.Image.PIXEL_FORMAT_RGB_U8
                img.data = buf.getvalue()
        return resp


def main() -> None:  # pragma: no cover - manual dry runs
    """Serve a stand-in until interrupted and print how to point the driver at it."""
    import argparse
    import tempfile

    parser = argparse.ArgumentParser(description="Serve a Spot stand-in on 127.0.0.1 for dry runs.")
    parser.add_argument("--seconds", type=float, default=600.0, help="stop after this long")
    args = parser.parse_args()
    robot = SpotStandin()
    port = robot.start()
    ca = robot.certs.write_ca(tempfile.mkdtemp(prefix="spot-standin-"))
    print(
        f"spot stand-in on 127.0.0.1:{port}; robot config: hostname: 127.0.0.1, port: {port}, cert: {ca}"
    )
    print(f"credentials: BOSDYN_CLIENT_USERNAME={USERNAME} BOSDYN_CLIENT_PASSWORD={PASSWORD}")
    try:
        time.sleep(args.seconds)
    finally:
        robot.stop()


if __name__ == "__main__":  # pragma: no cover
    main()
