"""The typed Python client of a GenMOS server: numpy arrays in, dataclasses out.

:class:`GenMOSClient` wraps every RPC of ``genmos.v1.GenMOS``; a FAILED status or a transport
error raises :class:`GenMOSError` carrying the server's message. :class:`RemoteSearchAgent`
implements the :class:`genmos.agent.SearchAgent` facade over gRPC, so a mission runner (or any
driver loop) uses a remote agent exactly like an in-process one::

    with RemoteSearchAgent("127.0.0.1:50051", "spot-1", agent_config, cloud, pose) as agent:
        while not agent.done:
            action = agent.plan()
            ...
            agent.update(Observation(camera_pose=pose, detections=dets, action_id=action.action_id))
"""

from __future__ import annotations

import itertools
import os
import re
import socket
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import grpc
import numpy as np
import yaml

from genmos import interrupt
from genmos.agent import Action, BeliefSummary, FoundObject, Observation, SearchAgent
from genmos.geometry import Box3D, Pose
from genmos.proto import convert
from genmos.proto import genmos_pb2 as pb
from genmos.proto import genmos_pb2_grpc as pb_grpc
from genmos.types import UpdateReport

DEFAULT_ADDRESS = "127.0.0.1:50051"
DEFAULT_MAX_MESSAGE_BYTES = 64 << 20


class GenMOSError(RuntimeError):
    """An RPC failed: ``status`` FAILED (the server's message) or a gRPC ``code`` (transport)."""

    def __init__(
        self, rpc: str, message: str, code: grpc.StatusCode | None = None, status: str = "FAILED"
    ):
        self.rpc, self.message, self.code, self.status = rpc, message, code, status
        where = f" ({code.name})" if code is not None else ""
        super().__init__(f"{rpc}{where}: {message}")


@dataclass(frozen=True)
class CreationStatus:
    """``status`` is SUCCESSFUL (agent built), PENDING (waiting for the map) or FAILED."""

    status: str
    message: str


@dataclass(frozen=True)
class ObservationResult:
    """``exhausted``: nothing is left to search while a target is unfound (do not plan)."""

    report: UpdateReport
    found: dict[str, FoundObject]
    done: bool
    exhausted: bool = False


@dataclass(frozen=True)
class PlanResult:
    action: Action
    planning_time_s: float
    message: str


@dataclass(frozen=True)
class ObjectBelief:
    """One target's belief at ``level``: voxel centres (K, 3), probabilities (K,), its peak."""

    object_id: str
    level: int
    voxel_size: float
    centres: np.ndarray
    probs: np.ndarray
    peak_position: tuple[float, float, float]
    peak_prob: float
    found: bool


@dataclass(frozen=True)
class RobotBelief:
    camera_pose: Pose | None
    found: dict[str, FoundObject]
    done: bool
    pending_action_id: str | None
    exhausted: bool = False


@dataclass(frozen=True)
class ServerEvent:
    """A ListenServer message. ``kind``: listening | region_request | found | reset | info | failed."""

    robot_id: str
    seq: int
    kind: str
    message: str
    action_id: str = ""
    box: Box3D | None = None
    found: FoundObject | None = None


def _config_bytes(config: Mapping[str, Any] | str | bytes, field: str = "config") -> bytes:
    if isinstance(config, bytes):
        return config
    if isinstance(config, str):
        return config.encode("utf-8")
    if isinstance(config, Mapping):
        try:
            return yaml.safe_dump(dict(config), sort_keys=False).encode("utf-8")
        except yaml.YAMLError as exc:
            raise TypeError(
                f"{field}: only plain values (numbers, strings, lists, mappings) can be sent: {exc}"
            ) from None
    raise TypeError(f"{field}: expected a mapping, YAML text or bytes, got {type(config).__name__}")


class ServerStream:
    """The robot's ListenServer stream: iterate for :class:`ServerEvent`; ``cancel()`` to end it."""

    def __init__(self, call):
        self._call = call

    def __iter__(self) -> Iterator[ServerEvent]:
        try:
            for msg in self._call:
                yield _event_from_pb(msg)
        except grpc.RpcError as exc:
            if exc.code() == grpc.StatusCode.CANCELLED:
                return
            raise GenMOSError("ListenServer", exc.details() or str(exc), exc.code()) from None

    def cancel(self) -> None:
        self._call.cancel()

    def __enter__(self) -> ServerStream:
        return self

    def __exit__(self, *exc) -> None:
        self.cancel()


def _event_from_pb(msg: pb.ServerMessage) -> ServerEvent:
    which = msg.WhichOneof("event")
    box = found = None
    if msg.status == pb.FAILED:
        kind = "failed"
    elif which == "region_request":
        kind, box = (
            "region_request",
            convert.box3d_from_pb(msg.region_request.box, "region_request.box"),
        )
    elif which == "found":
        kind, found = "found", convert.found_from_pb(msg.found)
    elif which == "reset":
        kind = "reset"
    else:
        kind = "listening" if msg.seq == 1 else "info"
    return ServerEvent(msg.robot_id, msg.seq, kind, msg.message, msg.action_id, box, found)


@dataclass(frozen=True)
class Credentials:
    """How a client proves itself to a server started with TLS and/or ``--token-file``.

    ``tls_ca``: the CA file that signed the server's certificate (TLS on); ``tls_cert`` and
    ``tls_key``: this client's certificate and key (servers with ``--tls-client-ca``);
    ``token_file``: a file whose first token line is sent as ``authorization: Bearer``.
    """

    tls_ca: str | None = None
    tls_cert: str | None = None
    tls_key: str | None = None
    token_file: str | None = None

    def channel_credentials(self) -> grpc.ChannelCredentials | None:
        if self.tls_ca is None and self.tls_cert is None:
            return None
        if (self.tls_cert is None) != (self.tls_key is None):
            raise ValueError("tls_cert and tls_key: give both (the client certificate and its key)")
        return grpc.ssl_channel_credentials(
            root_certificates=None if self.tls_ca is None else _read_file(self.tls_ca, "tls_ca"),
            private_key=None if self.tls_key is None else _read_file(self.tls_key, "tls_key"),
            certificate_chain=None
            if self.tls_cert is None
            else _read_file(self.tls_cert, "tls_cert"),
        )

    def metadata(self) -> tuple[tuple[str, str], ...]:
        if self.token_file is None:
            return ()
        text = _read_file(self.token_file, "token_file").decode("utf-8", "replace")
        lines = [ln.strip() for ln in text.splitlines() if ln.strip() and not ln.startswith("#")]
        if not lines:
            raise ValueError(f"token_file {self.token_file}: no token in it")
        return (("authorization", f"Bearer {lines[0]}"),)


def _read_file(path: str, what: str) -> bytes:
    try:
        with open(path, "rb") as f:
            return f.read()
    except OSError as exc:
        raise ValueError(f"{what} {path}: cannot read it ({exc.strerror})") from None


class GenMOSClient:
    """One channel to a GenMOS server; every method is one RPC. Thread-safe (gRPC channels are)."""

    def __init__(
        self,
        address: str = DEFAULT_ADDRESS,
        *,
        timeout_s: float = 120.0,
        max_message_bytes: int = DEFAULT_MAX_MESSAGE_BYTES,
        credentials: Credentials | None = None,
    ):
        self.address = address
        self.timeout_s = timeout_s
        credentials = credentials or Credentials()
        self._metadata = credentials.metadata()
        options = [
            ("grpc.max_receive_message_length", max_message_bytes),
            ("grpc.max_send_message_length", max_message_bytes),
        ]
        tls = credentials.channel_credentials()
        self._channel = (
            grpc.insecure_channel(address, options=options)
            if tls is None
            else grpc.secure_channel(address, tls, options=options)
        )
        self._stub = pb_grpc.GenMOSStub(self._channel)

    def close(self) -> None:
        self._channel.close()

    def __enter__(self) -> GenMOSClient:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def wait_ready(self, timeout_s: float = 10.0) -> None:
        try:
            grpc.channel_ready_future(self._channel).result(timeout=timeout_s)
        except grpc.FutureTimeoutError:
            raise GenMOSError(
                "connect", f"no GenMOS server at {self.address} after {timeout_s} s"
            ) from None

    def _call(self, name: str, request, *, allow=(pb.SUCCESSFUL,)):
        # The current genmos.interrupt token (a mission's budget left) bounds the call: its
        # deadline becomes the call's, and a cancel cancels the call (the server's work stops).
        token = interrupt.current()
        timeout = min(self.timeout_s, token.remaining())
        try:
            future = getattr(self._stub, name).future(
                request, timeout=timeout, metadata=self._metadata
            )
            while True:
                try:
                    reply = future.result(timeout=0.05)
                    break
                except grpc.FutureTimeoutError:
                    if token.cancelled:
                        future.cancel()
                        token.check()
        except grpc.RpcError as exc:
            raise GenMOSError(name, exc.details() or str(exc), exc.code()) from None
        if reply.status not in allow:
            raise GenMOSError(
                name, reply.message or "no message", status=pb.Status.Name(reply.status)
            )
        return reply

    # -- RPCs ------------------------------------------------------------------------------
    def create_agent(self, robot_id: str, config: Mapping[str, Any] | str | bytes) -> str:
        return self._call(
            "CreateAgent", pb.CreateAgentRequest(robot_id=robot_id, config=_config_bytes(config))
        ).message

    def creation_status(self, robot_id: str) -> CreationStatus:
        req = pb.GetAgentCreationStatusRequest(robot_id=robot_id)
        reply = self._call(
            "GetAgentCreationStatus", req, allow=(pb.SUCCESSFUL, pb.PENDING, pb.FAILED)
        )
        return CreationStatus(pb.Status.Name(reply.status), reply.message)

    def update_search_region(
        self,
        robot_id: str,
        point_cloud: np.ndarray | None,
        camera_pose: Pose,
        *,
        region_box: Box3D | None = None,
        action_id: str | None = None,
    ) -> int:
        """Send the region's point cloud (N, 3); returns the points the server accepted."""
        req = pb.UpdateSearchRegionRequest(
            robot_id=robot_id,
            camera_pose=convert.pose_to_pb(camera_pose),
            point_cloud=pb.PointCloud(xyz=convert.points_to_bytes(point_cloud)),
            action_id=action_id or "",
        )
        if region_box is not None:
            req.region_box.CopyFrom(convert.box3d_to_pb(region_box))
        return self._call("UpdateSearchRegion", req).num_points

    def process_observation(self, robot_id: str, observation: Observation) -> ObservationResult:
        req = pb.ProcessObservationRequest(
            robot_id=robot_id,
            camera_pose=convert.pose_to_pb(observation.camera_pose),
            detections=convert.detections_to_pb(observation.detections),
            action_id=observation.action_id or "",
            action_finished=bool(observation.action_finished),
            elapsed_s=float(observation.elapsed_s),
        )
        if observation.point_cloud is not None:
            req.point_cloud.xyz = convert.points_to_bytes(observation.point_cloud)
        reply = self._call("ProcessObservation", req)
        found = {f.object_id: convert.found_from_pb(f) for f in reply.found}
        return ObservationResult(convert.report_from_pb(reply), found, reply.done, reply.exhausted)

    def object_beliefs(
        self,
        robot_id: str,
        object_ids: Sequence[str] = (),
        level: int = 0,
        *,
        summary_only: bool = False,
    ) -> dict[str, ObjectBelief]:
        if not isinstance(level, int | np.integer) or level < 0:
            raise ValueError(f"level: expected an integer >= 0 (0 is the finest), got {level!r}")
        req = pb.GetObjectBeliefsRequest(
            robot_id=robot_id,
            object_ids=list(object_ids),
            level=int(level),
            summary_only=summary_only,
        )
        reply = self._call("GetObjectBeliefs", req)
        return {
            b.object_id: ObjectBelief(
                b.object_id,
                b.level,
                b.voxel_size,
                convert.centres_from_bytes(b.centers),
                convert.probs_from_bytes(b.probs),
                convert.vec3_from_pb(b.peak_position),
                b.peak_prob,
                b.found,
            )
            for b in reply.beliefs
        }

    def robot_belief(self, robot_id: str) -> RobotBelief:
        reply = self._call("GetRobotBelief", pb.GetRobotBeliefRequest(robot_id=robot_id))
        pose = convert.pose_from_pb(reply.camera_pose) if reply.HasField("camera_pose") else None
        found = {f.object_id: convert.found_from_pb(f) for f in reply.found}
        return RobotBelief(
            pose, found, reply.done, reply.pending_action_id or None, reply.exhausted
        )

    def create_planner(self, robot_id: str, config: Mapping[str, Any] | str | bytes) -> str:
        req = pb.CreatePlannerRequest(robot_id=robot_id, config=_config_bytes(config, "planner"))
        return self._call("CreatePlanner", req).message

    def plan_action(self, robot_id: str) -> PlanResult:
        reply = self._call("PlanAction", pb.PlanActionRequest(robot_id=robot_id))
        return PlanResult(convert.action_from_pb(reply), reply.planning_time_s, reply.message)

    def listen(self, robot_id: str) -> ServerStream:
        """Open the robot's ListenServer stream (no deadline: it lives until cancelled or reset)."""
        request = pb.ListenServerRequest(robot_id=robot_id)
        return ServerStream(self._stub.ListenServer(request, metadata=self._metadata))

    def reset(self, robot_id: str) -> str:
        return self._call("Reset", pb.ResetRequest(robot_id=robot_id)).message


class RemoteSearchAgent(SearchAgent):
    """A :class:`genmos.agent.SearchAgent` whose agent lives on a GenMOS server.

    Args:
        server: ``host:port`` of the server, or a :class:`GenMOSClient` to share.
        robot_id: this robot's session name on the server.
        config: the agent config (the mapping the server's builder parses, e.g. a mission file's
            agent section), YAML text or bytes.
        point_cloud: (N, 3) world points of the search region (None: empty map).
        camera_pose: the current camera pose.
        region_box: optional search-region box overriding the config's.
        planner: optional planner mapping sent with CreatePlanner before the agent is built.
        replace: Reset an existing session of ``robot_id`` first.
        credentials: TLS files and token file for a server started with them.
    """

    def __init__(
        self,
        server: str | GenMOSClient,
        robot_id: str,
        config: Mapping[str, Any] | str | bytes,
        point_cloud: np.ndarray | None,
        camera_pose: Pose,
        *,
        region_box: Box3D | None = None,
        planner: Mapping[str, Any] | None = None,
        replace: bool = False,
        timeout_s: float = 120.0,
        credentials: Credentials | None = None,
    ):
        self._owns = not isinstance(server, GenMOSClient)
        self.client = (
            GenMOSClient(server, timeout_s=timeout_s, credentials=credentials)
            if self._owns
            else server
        )
        self.robot_id = robot_id
        self._done: bool | None = None
        self._exhausted: bool | None = None  # None: ask the server
        try:
            if replace:
                try:
                    self.client.reset(robot_id)
                except GenMOSError:
                    pass  # nothing to replace
            self.client.create_agent(robot_id, config)
            if planner is not None:
                self.client.create_planner(robot_id, planner)
            self.client.update_search_region(
                robot_id, point_cloud, camera_pose, region_box=region_box
            )
        except BaseException:
            if self._owns:
                self.client.close()
            raise
        self.last_planning_time_s = 0.0

    def plan(self) -> Action:
        self._exhausted = None
        result = self.client.plan_action(self.robot_id)
        self.last_planning_time_s = result.planning_time_s
        return result.action

    def update(self, observation: Observation) -> UpdateReport:
        result = self.client.process_observation(self.robot_id, observation)
        self._done, self._exhausted = result.done, result.exhausted
        return result.report

    def answer_region(self, action_id: str, point_cloud: np.ndarray, camera_pose: Pose) -> int:
        """Answer a RegionRequest with the point cloud of its box."""
        self._done = self._exhausted = None
        return self.client.update_search_region(
            self.robot_id, point_cloud, camera_pose, action_id=action_id
        )

    def found(self) -> dict[str, FoundObject]:
        return self.client.robot_belief(self.robot_id).found

    def beliefs(self) -> dict[str, BeliefSummary]:
        got = self.client.object_beliefs(self.robot_id, summary_only=True)
        return {k: BeliefSummary(k, b.peak_position, b.peak_prob, b.found) for k, b in got.items()}

    def object_belief(self, object_id: str, level: int = 0) -> tuple[np.ndarray, np.ndarray]:
        b = self.client.object_beliefs(self.robot_id, [object_id], level)[object_id]
        return b.centres, b.probs

    @property
    def done(self) -> bool:
        if self._done is None:
            self._done = self.client.robot_belief(self.robot_id).done
        return self._done

    @property
    def exhausted(self) -> bool:
        """The server agent's ``exhausted``: from the last ProcessObservation reply, else
        asked with GetRobotBelief (after the agent is built, a plan or a region answer)."""
        if self._exhausted is None:
            self._exhausted = self.client.robot_belief(self.robot_id).exhausted
        return self._exhausted

    def close(self, reset: bool = True) -> None:
        """Drop the server-side session (``reset``) and close the channel if this agent opened it."""
        try:
            if reset:
                try:
                    self.client.reset(self.robot_id)
                except GenMOSError:
                    pass  # already gone (server stopped or session reset)
        finally:
            if self._owns:
                self.client.close()

    def __enter__(self) -> RemoteSearchAgent:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


_remote_count = itertools.count(1)


def default_robot_id() -> str:
    """A session name unique to this process: ``<host>-<pid>-<n>`` (no randomness involved)."""
    host = re.sub(r"[^A-Za-z0-9_.-]", "-", socket.gethostname())[:64] or "robot"
    return f"{host}-{os.getpid()}-{next(_remote_count)}"


def remote_agent(
    address: str,
    config: Mapping[str, Any] | str | bytes,
    point_cloud: np.ndarray | None,
    camera_pose: Pose,
    *,
    robot_id: str | None = None,
    **kwargs: Any,
) -> RemoteSearchAgent:
    """The mission runner's remote mode (``server: host:port``): a SearchAgent on that server.

    ``config`` is the mission's agent sections (``genmos.mission.build.agent_yaml``); other
    keyword arguments go to :class:`RemoteSearchAgent`. Call ``close()`` when done with it to
    free the server-side session.
    """
    return RemoteSearchAgent(
        address, robot_id or default_robot_id(), config, point_cloud, camera_pose, **kwargs
    )
