"""SpotDriver: genmos's RobotDriver for a Spot with an arm, through the official Spot SDK.

What it owns: the SDK session (TLS, authentication, directory), the body lease and its
keep-alive, time sync, reading the hand camera's pose from the frame tree, reaching a 6-DoF
camera viewpoint (a body SE2 trajectory, then an arm Cartesian move of the hand), hand camera
RGB + aligned depth, and the point cloud made from depth images. On any failure mid-move it
sends a stop command before reporting; :meth:`close` stops, returns the lease and ends time
sync, and is safe to call twice.

Frames: the mission's world is the robot's ``world_frame`` ("odom" or "vision") placed by
``world_from_frame``. The hand camera frame is the image sensor frame of the colour source,
which Spot publishes in each image's frame tree snapshot.
"""

from __future__ import annotations

import io
import logging
import time

import numpy as np
from bosdyn.api import arm_command_pb2, basic_command_pb2, image_pb2
from bosdyn.client import create_standard_sdk, frame_helpers
from bosdyn.client.exceptions import Error as SdkError
from bosdyn.client.exceptions import LeaseUseError, RpcError, TimedOutError
from bosdyn.client.image import ImageClient, build_image_request
from bosdyn.client.lease import Error as LeaseWalletError
from bosdyn.client.lease import (
    LeaseClient,
    LeaseKeepAlive,
    LeaseResponseError,
    ResourceAlreadyClaimedError,
)
from bosdyn.client.robot_command import RobotCommandBuilder, RobotCommandClient, blocking_stand
from bosdyn.client.robot_state import RobotStateClient

from genmos.geometry import Box3D, Pose
from genmos.local3d.camera import FrustumCamera
from genmos.plugins.interfaces import CameraFrame, MoveResult, MoveStatus, RobotDriver, RobotError
from genmos_spot.config import SpotConfig, parse_config
from genmos_spot.frames import (
    angle_between,
    compose,
    from_se3,
    inverse,
    plan_viewpoint,
    to_se3_proto,
)

LOG = logging.getLogger(__name__)
_RCFS = basic_command_pb2.RobotCommandFeedbackStatus
_SE2FB = basic_command_pb2.SE2TrajectoryCommand.Feedback
_ARMFB = arm_command_pb2.ArmCartesianCommand.Feedback


class _LeaseLost(RobotError):
    pass


class SpotDriver(RobotDriver):
    """A Spot robot with an arm. ``SpotDriver({"hostname": ..., ...})``; see :class:`SpotConfig`."""

    def __init__(self, config: dict | SpotConfig):
        self.config = config if isinstance(config, SpotConfig) else parse_config(config)
        self.robot = None
        self._keepalive: LeaseKeepAlive | None = None
        self._command: RobotCommandClient | None = None
        self._state: RobotStateClient | None = None
        self._images: ImageClient | None = None
        self._hand_T_camera: Pose | None = None
        self._camera_frame: str | None = None
        self._intrinsics: np.ndarray | None = None
        self._image_size: tuple[int, int] | None = None  # (rows, cols)
        self._cloud = np.zeros((0, 3))
        self._closed = False

    # ------------------------------------------------------------------ connection
    def connect(self) -> None:
        cfg = self.config
        user, password = cfg.credentials()
        try:
            sdk = create_standard_sdk("genmos-spot")
            if cfg.cert:
                sdk.load_robot_cert(cfg.cert)  # trust this CA (a robot with its own, or a test)
            robot = sdk.create_robot(cfg.hostname)
            robot.update_secure_channel_port(cfg.port)
            self.robot = robot
            robot.authenticate(user, password, timeout=cfg.rpc_timeout)
            robot.sync_with_directory()
            robot.time_sync.wait_for_sync(timeout_sec=cfg.rpc_timeout)
            if robot.is_estopped(timeout=cfg.rpc_timeout):
                raise RobotError(
                    "spot: the robot is e-stopped; release the e-stop (tablet or estop client) first"
                )
            self._state = robot.ensure_client(RobotStateClient.default_service_name)
            self._command = robot.ensure_client(RobotCommandClient.default_service_name)
            self._images = robot.ensure_client(ImageClient.default_service_name)
            lease_client = robot.ensure_client(LeaseClient.default_service_name)
            try:
                if cfg.lease == "take":
                    lease_client.take(timeout=cfg.rpc_timeout)
                else:
                    lease_client.acquire(timeout=cfg.rpc_timeout)
            except ResourceAlreadyClaimedError as exc:
                raise RobotError(
                    f"spot: another client holds the body lease ({exc}); release it on the tablet or set lease: take"
                ) from None
            # The keep-alive retains the lease in the background; return it when we close.
            self._keepalive = LeaseKeepAlive(
                lease_client, rpc_interval_seconds=1.0, return_at_exit=True, warnings=False
            )
            self._check_sources()
            if cfg.power_on:
                robot.power_on(timeout_sec=20)
                blocking_stand(
                    self._command, timeout_sec=10, update_frequency=1.0 / cfg.poll_period
                )
            self._read_camera_calibration()
        except RobotError:
            self.close()
            raise
        except SdkError as exc:  # includes RpcError, auth, lease and time-sync errors
            self.close()
            raise RobotError(
                f"spot: could not connect to {cfg.hostname}:{cfg.port}: {type(exc).__name__}: {exc}"
            ) from exc

    def _check_sources(self) -> None:
        cfg = self.config
        names = {s.name for s in self._images.list_image_sources(timeout=cfg.rpc_timeout)}
        wanted = [cfg.color_source, cfg.depth_source, *(cfg.cloud_sources or [])]
        missing = [n for n in wanted if n not in names]
        if missing:
            raise RobotError(
                f"spot: image sources {missing} not on the robot; it has {sorted(names)} (fix color_source/depth_source/cloud_sources)"
            )

    def _read_camera_calibration(self) -> None:
        """Hand -> camera from the colour image's frame tree, and the camera's intrinsics."""
        (resp,) = self._get_images([self.config.color_source])
        shot = resp.shot
        self._camera_frame = shot.frame_name_image_sensor
        self._hand_T_camera = from_se3(
            frame_helpers.get_a_tform_b(
                shot.transforms_snapshot, frame_helpers.HAND_FRAME_NAME, self._camera_frame
            )
        )
        self._intrinsics = _intrinsics(resp.source)
        self._image_size = (resp.source.rows, resp.source.cols)

    def _require(self):
        if self.robot is None or self._closed:
            raise RobotError("spot: not connected; call connect() first")

    # ------------------------------------------------------------------ poses
    def _world_T_frame(self) -> Pose:
        return self.config.world_T_frame

    def _world_T_sensor(self, image_response) -> Pose:
        """The world pose of the sensor that took ``image_response``, from its own snapshot."""
        shot = image_response.shot
        return compose(
            self._world_T_frame(),
            from_se3(
                frame_helpers.get_a_tform_b(
                    shot.transforms_snapshot, self.config.world_frame, shot.frame_name_image_sensor
                )
            ),
        )

    def _snapshot(self):
        state = self._call(lambda: self._state.get_robot_state(timeout=self.config.rpc_timeout))
        return state.kinematic_state.transforms_snapshot

    def _frame_T_hand(self) -> Pose:
        return from_se3(
            frame_helpers.get_a_tform_b(
                self._snapshot(), self.config.world_frame, frame_helpers.HAND_FRAME_NAME
            )
        )

    def camera_pose(self) -> Pose:
        self._require()
        return compose(compose(self._world_T_frame(), self._frame_T_hand()), self._hand_T_camera)

    def camera_model(self) -> FrustumCamera:
        self._require()
        cam = self.config.camera
        rows, cols = self._image_size
        fy = self._intrinsics[1, 1]
        fov = cam.fov if cam.fov is not None else float(np.degrees(2 * np.arctan(rows / (2 * fy))))
        aspect = cam.aspect if cam.aspect is not None else cols / rows
        return FrustumCamera(fov=fov, aspect=aspect, near=cam.near, far=cam.far)

    # ------------------------------------------------------------------ motion
    def move_to(self, viewpoint: Pose, timeout_s: float = 60.0) -> MoveResult:
        self._require()
        cfg = self.config
        t0 = time.monotonic()
        deadline = t0 + timeout_s
        frame_T_camera = compose(inverse(self._world_T_frame()), viewpoint)
        try:
            snapshot = self._snapshot()
            frame_T_body = from_se3(
                frame_helpers.get_a_tform_b(
                    snapshot, cfg.world_frame, frame_helpers.BODY_FRAME_NAME
                )
            )
            yaw_now = float(np.arctan2(frame_T_body.rotation[1, 0], frame_T_body.rotation[0, 0]))
            plan = plan_viewpoint(frame_T_camera, self._hand_T_camera, cfg.standoff, yaw_now)
            hz = compose(self._world_T_frame(), plan.frame_T_hand).position[2]
            lo, hi = cfg.hand_height
            if not lo <= hz <= hi:
                return MoveResult(
                    MoveStatus.FAILED,
                    f"viewpoint needs the hand at {hz:.2f} m, outside hand_height [{lo}, {hi}] m",
                    0.0,
                    self.camera_pose(),
                )
            # 1. Walk: an SE2 trajectory in the world frame, ending by the deadline.
            walk = RobotCommandBuilder.synchro_se2_trajectory_point_command(
                plan.body_x, plan.body_y, plan.body_yaw, frame_name=cfg.world_frame
            )
            status = self._run(walk, deadline, self._walk_done, "body")
            if status is not None:
                return self._finish(status, t0)
            # 2. Reach: the hand to its pose in the world frame.
            hand = to_se3_proto(plan.frame_T_hand)
            reach = RobotCommandBuilder.arm_pose_command_from_pose(
                hand, cfg.world_frame, seconds=cfg.arm_seconds
            )
            status = self._run(reach, deadline, self._arm_done, "arm")
            if status is not None:
                return self._finish(status, t0)
            final = self.camera_pose()
            err_p = float(np.linalg.norm(final.position - viewpoint.position))
            err_a = float(np.degrees(angle_between(final, viewpoint)))
            if err_p > cfg.position_tolerance or err_a > cfg.angle_tolerance:
                return MoveResult(
                    MoveStatus.FAILED,
                    f"stopped {err_p:.3f} m / {err_a:.1f} deg from the viewpoint",
                    time.monotonic() - t0,
                    final,
                )
            return MoveResult(MoveStatus.SUCCESS, "", time.monotonic() - t0, final)
        except _LeaseLost:
            self._safe_stop()
            raise
        except (SdkError, RobotError) as exc:
            self._safe_stop()
            if isinstance(exc, TimedOutError):
                return self._finish(
                    (MoveStatus.TIMEOUT, f"the robot did not answer in time: {exc}"), t0
                )
            raise RobotError(f"spot: move failed: {type(exc).__name__}: {exc}") from exc

    def _finish(self, status: tuple[MoveStatus, str], t0: float) -> MoveResult:
        try:
            final = self.camera_pose()
        except (SdkError, RobotError):
            final = None
        return MoveResult(status[0], status[1], time.monotonic() - t0, final)

    def _run(self, command, deadline: float, done, what: str) -> tuple[MoveStatus, str] | None:
        """Send ``command`` and poll its feedback until ``done`` says finished or the deadline.

        Returns None on success, else (status, message) after a safety stop.
        """
        cfg = self.config
        # A trajectory command needs an end time: given in local seconds, the SDK converts it
        # to robot time through the time-sync endpoint (an unsynced clock expires the command).
        end_time = time.time() + max(0.5, deadline - time.monotonic()) if what == "body" else None
        cid = self._call(
            lambda: self._command.robot_command(
                command,
                end_time_secs=end_time,
                timesync_endpoint=self.robot.time_sync.endpoint,
                timeout=cfg.rpc_timeout,
            )
        )
        while True:
            fb = self._call(
                lambda: self._command.robot_command_feedback(cid, timeout=cfg.rpc_timeout)
            )
            verdict = done(fb)
            if verdict is True:
                return None
            if isinstance(verdict, str):
                self._safe_stop()
                return (MoveStatus.FAILED, f"{what}: {verdict}")
            if time.monotonic() >= deadline:
                self._safe_stop()
                return (
                    MoveStatus.TIMEOUT,
                    f"{what} move did not finish within the time allowed; stopped the robot",
                )
            time.sleep(min(cfg.poll_period, max(0.0, deadline - time.monotonic())))

    @staticmethod
    def _walk_done(fb) -> bool | str:
        mob = fb.feedback.synchronized_feedback.mobility_command_feedback
        if mob.status == _RCFS.STATUS_COMMAND_TIMED_OUT:
            return False  # the robot gave up at the command's end time; our deadline reports it
        if mob.status != _RCFS.STATUS_PROCESSING:
            return f"walk ended with {_RCFS.Status.Name(mob.status)}"
        se2 = mob.se2_trajectory_feedback
        return (
            se2.status == _SE2FB.STATUS_AT_GOAL
            and se2.body_movement_status == _SE2FB.BODY_STATUS_SETTLED
        )

    @staticmethod
    def _arm_done(fb) -> bool | str:
        arm = fb.feedback.synchronized_feedback.arm_command_feedback
        if arm.status != _RCFS.STATUS_PROCESSING:
            return f"arm command ended with {_RCFS.Status.Name(arm.status)}"
        status = arm.arm_cartesian_feedback.status
        if status == _ARMFB.STATUS_TRAJECTORY_COMPLETE:
            return True
        if status in (_ARMFB.STATUS_TRAJECTORY_STALLED, _ARMFB.STATUS_TRAJECTORY_CANCELLED):
            return f"the hand could not reach the viewpoint ({_ARMFB.Status.Name(status)})"
        return False

    def _call(self, fn):
        """Run one SDK call, turning a lost lease into RobotError (the mission must stop)."""
        try:
            return fn()
        except (LeaseUseError, LeaseResponseError, LeaseWalletError) as exc:
            # The robot refused our lease (another client took it) or the wallet no longer
            # holds one: driving on would fight the new owner, so the mission has to stop.
            raise _LeaseLost(
                f"spot: lost the body lease ({type(exc).__name__}: {exc}); another client took control"
            ) from exc

    def _safe_stop(self) -> None:
        """Best effort: stop the body where it is. Never raises."""
        if self._command is None:
            return
        try:
            self._command.robot_command(
                RobotCommandBuilder.stop_command(), timeout=self.config.rpc_timeout
            )
        except (SdkError, RpcError, Exception) as exc:  # noqa: BLE001 - stopping must not throw
            LOG.warning("spot: stop command failed: %s", exc)

    # ------------------------------------------------------------------ images
    def _get_images(self, sources: list[str]):
        cfg = self.config
        reqs = [
            build_image_request(
                s,
                image_format=image_pb2.Image.FORMAT_RAW,
                pixel_format=(
                    image_pb2.Image.PIXEL_FORMAT_DEPTH_U16
                    if s != cfg.color_source
                    else image_pb2.Image.PIXEL_FORMAT_RGB_U8
                ),
            )
            for s in sources
        ]
        responses = self._call(lambda: self._images.get_image(reqs, timeout=cfg.rpc_timeout))
        for r in responses:
            if r.status != image_pb2.ImageResponse.STATUS_OK:
                raise RobotError(
                    f"spot: image source {r.source.name!r} answered {image_pb2.ImageResponse.Status.Name(r.status)}"
                )
        return responses

    def capture(self) -> CameraFrame:
        self._require()
        cfg = self.config
        color, depth = self._get_images([cfg.color_source, cfg.depth_source])
        rgb = decode_rgb(color)
        depth_m = decode_depth(depth, cfg.max_depth)
        world_T_cam = self._world_T_sensor(color)
        stamp = color.shot.acquisition_time.seconds + color.shot.acquisition_time.nanos * 1e-9
        frame = CameraFrame(
            rgb, depth_m, _intrinsics(color.source), world_T_cam, stamp, extras={"robot": "spot"}
        )
        self._add_to_cloud(depth_to_points(depth_m, _intrinsics(depth.source), world_T_cam))
        return frame

    def point_cloud(self, region: Box3D | None = None) -> np.ndarray:
        self._require()
        cfg = self.config
        for resp in self._get_images(list(cfg.cloud_sources or [cfg.depth_source])):
            depth_m = decode_depth(resp, cfg.max_depth)
            world_T_sensor = self._world_T_sensor(resp)
            self._add_to_cloud(depth_to_points(depth_m, _intrinsics(resp.source), world_T_sensor))
        pts = self._cloud
        if region is not None:
            inside = np.all((pts >= region.min) & (pts <= region.max), axis=1)
            pts = pts[inside]
        return pts.copy()

    def _add_to_cloud(self, points: np.ndarray) -> None:
        """Accumulate, keeping one point per ``cloud_voxel`` cell (the first one seen)."""
        if len(points) == 0:
            return
        merged = np.concatenate([self._cloud, points])
        keys = np.floor(merged / self.config.cloud_voxel).astype(np.int64)
        _, first = np.unique(keys, axis=0, return_index=True)
        self._cloud = merged[np.sort(first)]

    # ------------------------------------------------------------------ time, shutdown
    def clock(self) -> float:
        """Robot time (s), through the time-sync estimate; local monotonic time if not synced."""
        if self.robot is None or self._closed:
            return time.monotonic()
        try:
            return (
                self.robot.time_sync.robot_timestamp_from_local_secs(time.time()).ToNanoseconds()
                * 1e-9
            )
        except SdkError:
            return time.monotonic()

    def close(self) -> None:
        if self._closed:
            return
        self._closed = True
        if self.robot is None:
            return
        self._safe_stop()
        if self._keepalive is not None:
            try:
                self._keepalive.shutdown()  # stops retaining and returns the lease
            except Exception as exc:  # noqa: BLE001 - closing must not throw
                LOG.warning("spot: returning the lease failed: %s", exc)
            self._keepalive = None
        try:
            self.robot.time_sync.stop()
        except Exception:  # noqa: BLE001
            pass
        try:
            self.robot.shutdown()
        except Exception:  # noqa: BLE001
            pass


# ---------------------------------------------------------------------- image decoding
def _intrinsics(source) -> np.ndarray:
    pin = source.pinhole.intrinsics
    return np.array(
        [
            [pin.focal_length.x, 0.0, pin.principal_point.x],
            [0.0, pin.focal_length.y, pin.principal_point.y],
            [0.0, 0.0, 1.0],
        ]
    )


def decode_rgb(resp) -> np.ndarray:
    """(rows, cols, 3) uint8 from an RGB_U8 / GREYSCALE_U8 image, raw or JPEG."""
    img = resp.shot.image
    if img.format == image_pb2.Image.FORMAT_JPEG:
        from PIL import Image as PILImage

        arr = np.asarray(PILImage.open(io.BytesIO(img.data)).convert("RGB"))
    elif img.pixel_format == image_pb2.Image.PIXEL_FORMAT_RGB_U8:
        arr = np.frombuffer(img.data, np.uint8).reshape(img.rows, img.cols, 3)
    elif img.pixel_format == image_pb2.Image.PIXEL_FORMAT_GREYSCALE_U8:
        arr = np.repeat(np.frombuffer(img.data, np.uint8).reshape(img.rows, img.cols, 1), 3, axis=2)
    else:
        raise RobotError(
            f"spot: colour source sent pixel format {image_pb2.Image.PixelFormat.Name(img.pixel_format)}; expected RGB_U8"
        )
    return np.ascontiguousarray(arr)


def decode_depth(resp, max_depth: float) -> np.ndarray:
    """(rows, cols) float32 metres (0 = no return) from a DEPTH_U16 image."""
    img = resp.shot.image
    if img.pixel_format != image_pb2.Image.PIXEL_FORMAT_DEPTH_U16:
        raise RobotError(
            f"spot: depth source {resp.source.name!r} sent {image_pb2.Image.PixelFormat.Name(img.pixel_format)}; expected DEPTH_U16"
        )
    raw = np.frombuffer(img.data, "<u2").reshape(img.rows, img.cols)
    depth = raw.astype(np.float32) / np.float32(resp.source.depth_scale or 1000.0)
    depth[depth > max_depth] = 0.0
    return depth


def depth_to_points(depth: np.ndarray, K: np.ndarray, world_T_cam: Pose) -> np.ndarray:
    """World points of every pixel with a depth return (optical frame: z forward)."""
    v, u = np.nonzero(depth > 0)
    z = depth[v, u].astype(np.float64)
    # The SDK's convention (bosdyn.client.image.pixel_to_camera_space): no half-pixel shift.
    x = (u - K[0, 2]) * z / K[0, 0]
    y = (v - K[1, 2]) * z / K[1, 1]
    return world_T_cam.transform(np.stack([x, y, z], axis=1))
