"""The GenMOS gRPC service (``genmos.v1.GenMOS``) and the server that hosts it.

:class:`GenMOSService` implements every RPC on top of the :class:`genmos.agent.SearchAgent`
facade; :class:`GenMOSServer` binds it (127.0.0.1 by default) with gRPC health checking, server
reflection and bounded message sizes.

Error model: a handler never raises. Bad input (malformed config, NaN points, an unknown
robot_id, a mismatched action id, ...) and failures inside an agent come back as an OK RPC with
``status = FAILED`` and a message naming the field and the fix; the robot's session stays as it
was, and other robots are untouched. Only the transport rejects a message above the size bound
(RESOURCE_EXHAUSTED) before any handler runs.
"""

from __future__ import annotations

import contextlib
import functools
import logging
import threading
import time
from collections.abc import Iterator, Sequence
from concurrent import futures
from pathlib import Path
from typing import Any

import grpc
import numpy as np
from grpc_health.v1 import health, health_pb2, health_pb2_grpc
from grpc_reflection.v1alpha import reflection

from genmos import interrupt
from genmos.agent import FindAction, MoveAction, Observation, RegionRequest, search_exhausted
from genmos.proto import convert
from genmos.proto import genmos_pb2 as pb
from genmos.proto import genmos_pb2_grpc as pb_grpc
from genmos.proto.convert import WireError
from genmos.server import area
from genmos.server.agents import BUILDERS, AgentBuilder, load_yaml_mapping, planner_from_dict
from genmos.server.auth import TokenInterceptor, principal
from genmos.server.limits import (
    AdmissionInterceptor,
    Busy,
    PlanSlots,
    default_plan_slots,
    default_workers,
)
from genmos.server.logs import RequestLogInterceptor
from genmos.server.memory import DEFAULT_SESSION_MB, MIB, check_session_bytes, default_total_mb
from genmos.server.sessions import ServerEvent, Session, SessionError, SessionRegistry

log = logging.getLogger("genmos.server")

SERVICE_NAME = pb.DESCRIPTOR.services_by_name["GenMOS"].full_name
DEFAULT_MAX_MESSAGE_BYTES = 64 << 20


def _unary_replies() -> dict[str, type]:
    """Unary method name -> its reply class (the admission's FAILED replies)."""
    service = pb.DESCRIPTOR.services_by_name["GenMOS"]
    return {
        m.name: getattr(pb, m.output_type.name) for m in service.methods if not m.server_streaming
    }


def _rpc(reply_cls):
    """Turn every exception of a unary handler into a FAILED reply with a message."""

    def deco(fn):
        @functools.wraps(fn)
        def wrapper(self: GenMOSService, request, context):
            with self._track():
                try:
                    reply = fn(self, request, context)
                    if reply.status == pb.STATUS_UNSPECIFIED:
                        reply.status = pb.SUCCESSFUL
                except (SessionError, WireError, Busy) as exc:
                    reply = reply_cls(status=pb.FAILED, message=str(exc))
                except interrupt.Cancelled as exc:
                    reply = reply_cls(status=pb.FAILED, message=f"{fn.__name__} stopped: {exc}")
                except Exception as exc:  # an agent's error must not take the server down
                    if not isinstance(exc, ValueError | KeyError | RuntimeError | TypeError):
                        log.exception("%s failed for robot %r", fn.__name__, request.robot_id)
                    text = exc.args[0] if isinstance(exc, KeyError) and exc.args else exc
                    reply = reply_cls(
                        status=pb.FAILED, message=f"{fn.__name__}: {type(exc).__name__}: {text}"
                    )
                reply.robot_id = request.robot_id
                return reply

        return wrapper

    return deco


def _dropped_text(dropped: int) -> str:
    return f"; {dropped} points outside the search area dropped" if dropped else ""


def _action_kind(action) -> str:
    return {MoveAction: "move", FindAction: "find", RegionRequest: "region"}.get(
        type(action), "action"
    )


class GenMOSService(pb_grpc.GenMOSServicer):
    """The RPC handlers. Thread-safe: per-robot locks, a short registry lock."""

    def __init__(
        self,
        builder: AgentBuilder,
        registry: SessionRegistry | None = None,
        *,
        lock_timeout_s: float = 60.0,
        listen_wake_s: float = 5.0,
        max_message_bytes: int = DEFAULT_MAX_MESSAGE_BYTES,
        plan_slots: PlanSlots | None = None,
        tokens_checked: bool = False,
        max_session_bytes: int = DEFAULT_SESSION_MB * MIB,
    ):
        self.builder = builder
        self.tokens_checked = tokens_checked  # a call's bearer token names its principal
        self.max_session_bytes = max_session_bytes
        self.plan_slots = plan_slots or PlanSlots(default_plan_slots(), 8, lock_timeout_s)
        self.registry = registry or SessionRegistry()
        self.lock_timeout_s = lock_timeout_s
        self.listen_wake_s = listen_wake_s  # safety net only: close() wakes a stream at once
        self.max_message_bytes = max_message_bytes
        self.stopping = threading.Event()
        self._count_lock = threading.Lock()
        self.in_flight = 0  # handlers running now (unary and streams)
        self.streams = 0  # ListenServer streams open now

    def _track(self):
        service = self

        class _Tracker:
            def __enter__(self):
                with service._count_lock:
                    service.in_flight += 1

            def __exit__(self, *exc):
                with service._count_lock:
                    service.in_flight -= 1

        return _Tracker()

    # -- creation --------------------------------------------------------------------------
    @_rpc(pb.CreateAgentReply)
    def CreateAgent(self, request, context):
        self.registry.check_robot_id(request.robot_id)
        parsed = self._parse(lambda: self.builder.parse(load_yaml_mapping(request.config)))
        estimate = self.builder.estimate_bytes(parsed)
        self._parse(lambda: check_session_bytes(estimate, self.max_session_bytes))
        self.registry.create(
            request.robot_id, parsed, owner=self._owner(context), memory_bytes=estimate
        )
        reply = pb.CreateAgentReply(
            message="config accepted: the agent is built on the first UpdateSearchRegion (send the point cloud)"
        )
        camera, default = area.agent_camera(parsed)
        if camera is not None:
            reply.camera.CopyFrom(
                pb.CameraModel(
                    fov_deg=camera.fov, aspect=camera.aspect, near=camera.near, far=camera.far
                )
            )
            reply.camera_default = default
            if default:
                reply.message += (
                    f"; no search.camera in the config: planning with the default camera "
                    f"(fov {camera.fov:g} deg, aspect {camera.aspect:g}, {camera.near:g}-{camera.far:g} m); "
                    "send your robot's camera in search.camera"
                )
        return reply

    @_rpc(pb.GetAgentCreationStatusReply)
    def GetAgentCreationStatus(self, request, context):
        session = self.registry.get(request.robot_id, self._owner(context))
        status = {"pending": pb.PENDING, "ready": pb.SUCCESSFUL, "failed": pb.FAILED}[session.state]
        return pb.GetAgentCreationStatusReply(status=status, message=session.message)

    @_rpc(pb.UpdateSearchRegionReply)
    def UpdateSearchRegion(self, request, context):
        session = self.registry.get(request.robot_id, self._owner(context))
        pose = convert.required_pose(request)
        points = convert.points_from_bytes(request.point_cloud.xyz, "point_cloud.xyz")
        region = (
            convert.box3d_from_pb(request.region_box, "region_box")
            if request.HasField("region_box")
            else None
        )
        with session.locked(self.lock_timeout_s):
            if session.agent is None:
                if request.action_id:
                    raise WireError(
                        "action_id: must be empty on the call that builds the agent (nothing was planned yet)"
                    )
                the_area = area.configured_area(session.parsed, region)
                area.check_pose_near(pose, the_area)
                points, dropped = area.crop(points, the_area)
                if dropped and points is not None and not len(points):
                    raise WireError(
                        f"point_cloud.xyz: none of the {dropped} points is inside the search area "
                        f"{area.describe(the_area)}: send world-frame points (see docs/protocol.md)"
                    )
                n = 0 if points is None else len(points)
                try:
                    agent = self.builder.build(session.parsed, points, pose, region)
                except Exception as exc:
                    session.state = "failed"
                    session.message = f"building the agent failed: {type(exc).__name__}: {exc}"
                    raise SessionError(
                        f"{session.message} (fix it and send UpdateSearchRegion again)"
                    ) from None
                session.agent, session.state, session.pose = agent, "ready", pose
                session.area = the_area or area.bounding_box(points)
                session.message = f"agent built from {n} points" + _dropped_text(dropped)
                if the_area is None:
                    session.message += "; the config has no area.bounds: the search area is these points' bounding box"
                reply = pb.UpdateSearchRegionReply(
                    message=session.message, num_points=n, points_dropped=dropped
                )
                if session.area is not None:
                    reply.area.CopyFrom(convert.box3d_to_pb(session.area))
                return reply
            if region is not None:
                raise WireError(
                    "region_box: only allowed on the call that builds the agent; Reset to change the region"
                )
            area.check_pose_near(pose, session.area)
            action_id = self._check_action_id(session, request.action_id)
            points, dropped = area.crop(points, session.area)
            n = 0 if points is None else len(points)
            if action_id is None:  # a map piece that answers no action
                session.agent.update_search_region(points, pose)
            else:  # the facade's way: a point cloud in an Observation (answers a RegionRequest)
                obs = Observation(camera_pose=pose, point_cloud=points, action_id=action_id)
                session.agent.update(obs)
            session.pose = pose
            if action_id is not None:
                session.pending = None
            self._announce_found(session)
            reply = pb.UpdateSearchRegionReply(
                message=f"search region updated with {n} points" + _dropped_text(dropped),
                num_points=n,
                points_dropped=dropped,
            )
            if session.area is not None:
                reply.area.CopyFrom(convert.box3d_to_pb(session.area))
            return reply

    @_rpc(pb.CreatePlannerReply)
    def CreatePlanner(self, request, context):
        session = self.registry.get(request.robot_id, self._owner(context))
        planner = self._parse(lambda: planner_from_dict(load_yaml_mapping(request.config)))
        with session.locked(self.lock_timeout_s):
            if session.agent is None:
                session.parsed = self.builder.with_planner(session.parsed, planner)
                return pb.CreatePlannerReply(
                    message=f"{planner.kind} planner set; the agent is built with it"
                )
            try:
                session.agent.set_planner(planner)
            except NotImplementedError:
                raise SessionError(
                    "this agent cannot change its planner once built: send CreatePlanner before the first "
                    "UpdateSearchRegion, or put the planner in the CreateAgent config"
                ) from None
            return pb.CreatePlannerReply(message=f"{planner.kind} planner created")

    # -- the search loop -------------------------------------------------------------------
    @_rpc(pb.PlanActionReply)
    def PlanAction(self, request, context):
        with self._agent_session(request, context) as (session, agent):
            if session.pending is not None:
                p = session.pending
                raise SessionError(
                    f"the last planned action {p.action_id!r} ({_action_kind(p)}) has not been reported finished: "
                    f"send ProcessObservation with action_id={p.action_id!r} (action_finished unset or true) first"
                )
            token = self._call_token(context)
            session.plan_token = token  # Reset and server stop cancel it
            try:
                with self.plan_slots.slot(token), interrupt.scope(token):
                    t0 = time.perf_counter()
                    action = agent.plan()
                    dt = time.perf_counter() - t0
            finally:
                session.plan_token = None
            reply = pb.PlanActionReply(planning_time_s=dt)
            convert.action_into_pb(action, reply)
            session.pending = action
            if isinstance(action, RegionRequest):
                session.publish(
                    ServerEvent(
                        "region_request",
                        "send a point cloud of this box with UpdateSearchRegion (same action_id)",
                        action.action_id,
                        action.box,
                    )
                )
            reply.message = f"{_action_kind(action)} planned in {dt:.3f} s"
            return reply

    @_rpc(pb.ProcessObservationReply)
    def ProcessObservation(self, request, context):
        session = self.registry.get(request.robot_id, self._owner(context))
        pose = convert.required_pose(request)
        detections = [convert.detection_from_pb(d, i) for i, d in enumerate(request.detections)]
        points = convert.points_from_bytes(request.point_cloud.xyz, "point_cloud.xyz")
        if not (np.isfinite(request.elapsed_s) and request.elapsed_s >= 0):
            raise WireError(f"elapsed_s: expected seconds >= 0, got {request.elapsed_s}")
        finished = request.action_finished if request.HasField("action_finished") else True
        with session.locked(self.lock_timeout_s):
            agent = session.require_agent()
            area.check_pose_near(pose, session.area)
            action_id = self._check_action_id(session, request.action_id)
            points, dropped = area.crop(points, session.area)
            observation = Observation(
                camera_pose=pose,
                detections=detections,
                point_cloud=points,
                action_id=action_id,
                action_finished=finished,
                elapsed_s=request.elapsed_s,
            )
            report = agent.update(observation)
            session.pose = pose
            if action_id is not None and finished:
                session.pending = None
            found = self._announce_found(session)
            reply = pb.ProcessObservationReply(
                visible=int(report.visible),
                done=bool(agent.done),
                points_dropped=dropped,
                exhausted=search_exhausted(agent),
            )
            for oid, count in report.labelled.items():
                reply.labelled[oid] = int(count)
            for det, reason in report.ignored:
                reply.ignored.add(object_id=det.object_id, reason=reason)
            reply.found.extend(convert.found_to_pb(f) for f in found.values())
            reply.message = (
                f"belief updated ({len(detections)} detections, {report.visible} voxels in view)"
                + _dropped_text(dropped)
            )
            return reply

    # -- read-only views -------------------------------------------------------------------
    @_rpc(pb.GetObjectBeliefsReply)
    def GetObjectBeliefs(self, request, context):
        with self._agent_session(request, context) as (session, agent):
            summaries = agent.beliefs()
            ids = list(request.object_ids) or list(summaries)
            grid = agent.belief_grid()
            depth = None if grid is None else grid.depth
            if depth is not None and request.level > depth:
                raise WireError(
                    f"level: expected 0..{depth} for an octree of {2**depth} (0 is the finest), "
                    f"got {request.level}"
                )
            unknown = [oid for oid in ids if oid not in summaries]
            if unknown:
                raise WireError(
                    f"object_ids: {unknown} are not targets of this search (targets: {sorted(summaries)})"
                )
            reply = pb.GetObjectBeliefsReply()
            size = 0
            for oid in ids:
                s = summaries[oid]
                b = reply.beliefs.add(
                    object_id=oid,
                    level=request.level,
                    voxel_size=0.0
                    if grid is None
                    else grid.resolution * 2 ** min(request.level, 60),
                    peak_position=convert.vec3_to_pb(s.peak_position),
                    peak_prob=float(s.peak_prob),
                    found=bool(s.found),
                )
                if request.summary_only:
                    continue
                centres, probs = agent.object_belief(oid, int(request.level))
                keep = np.asarray(probs) > 0
                size += int(keep.sum()) * 20
                if size > self.max_message_bytes - (1 << 16):
                    raise WireError(
                        f"level: the beliefs at level {request.level} exceed the {self.max_message_bytes} byte "
                        "message bound: ask a coarser level or fewer object_ids"
                    )
                b.centers = np.ascontiguousarray(
                    np.asarray(centres)[keep], dtype=convert.POINT_DTYPE
                ).tobytes()
                b.probs = np.ascontiguousarray(
                    np.asarray(probs)[keep], dtype=convert.PROB_DTYPE
                ).tobytes()
            reply.message = f"{len(ids)} beliefs at level {request.level}"
            return reply

    @_rpc(pb.GetRobotBeliefReply)
    def GetRobotBelief(self, request, context):
        with self._agent_session(request, context) as (session, agent):
            reply = pb.GetRobotBeliefReply(done=bool(agent.done), exhausted=search_exhausted(agent))
            if session.pose is not None:
                reply.camera_pose.CopyFrom(convert.pose_to_pb(session.pose))
            reply.found.extend(convert.found_to_pb(f) for f in agent.found().values())
            if session.pending is not None:
                reply.pending_action_id = session.pending.action_id
            return reply

    @_rpc(pb.ResetReply)
    def Reset(self, request, context):
        self.registry.remove(
            request.robot_id, timeout=self.lock_timeout_s, owner=self._owner(context)
        )
        return pb.ResetReply(
            message=f"robot_id {request.robot_id!r} reset: its agent and streams are gone"
        )

    # -- the server-to-client stream -------------------------------------------------------
    def ListenServer(self, request, context):
        robot_id = request.robot_id
        try:
            session = self.registry.get(robot_id, self._owner(context))
            sub = self.registry.subscribe(session)
        except SessionError as exc:
            yield pb.ServerMessage(robot_id=robot_id, seq=1, status=pb.FAILED, message=str(exc))
            return
        with self._track():
            with self._count_lock:
                self.streams += 1
            try:
                # Wakes this handler as soon as the client cancels or disconnects: no polling.
                context.add_callback(sub.close)
                seq = 1
                yield pb.ServerMessage(
                    robot_id=robot_id, seq=seq, status=pb.SUCCESSFUL, message="listening"
                )
                while context.is_active() and not self.stopping.is_set():
                    event = sub.get(self.listen_wake_s)
                    if event is None:
                        if sub.closed:
                            break
                        continue
                    seq += 1
                    yield self._event_message(robot_id, seq, event)
                    if event.kind == "reset":
                        break
            finally:
                self.registry.unsubscribe(session, sub)
                with self._count_lock:
                    self.streams -= 1

    # -- helpers ---------------------------------------------------------------------------
    @contextlib.contextmanager
    def _agent_session(self, request, context) -> Iterator[tuple[Session, Any]]:
        """The caller's session of ``request.robot_id``, locked, and its agent (a SessionError
        if it has none yet)."""
        session = self.registry.get(request.robot_id, self._owner(context))
        with session.locked(self.lock_timeout_s):
            yield session, session.require_agent()

    def _owner(self, context) -> str:
        """The principal of this call: sessions belong to the one that created them."""
        return principal(context, self.tokens_checked)

    @staticmethod
    def _call_token(context) -> interrupt.CancelToken:
        """A token cancelled when the call ends early (client cancel, deadline, disconnect), with
        a deadline a little before the client's so that the reply still reaches it in time."""
        remaining = context.time_remaining() if context is not None else None
        if remaining is not None and remaining < 1e7:
            remaining -= min(0.25, 0.1 * remaining)
        else:
            remaining = None
        token = interrupt.CancelToken.after(remaining)
        if context is not None:
            context.add_callback(lambda: token.cancel("the client cancelled the call"))
        return token

    @staticmethod
    def _parse(fn) -> Any:
        try:
            return fn()
        except (
            ValueError,
            TypeError,
            KeyError,
        ) as exc:  # pydantic's ValidationError is a ValueError
            raise WireError(str(exc)) from None

    @staticmethod
    def _check_action_id(session: Session, action_id: str) -> str | None:
        if not action_id:
            return None
        pending = session.pending
        if pending is None:
            raise WireError(
                f"action_id {action_id!r} does not match: no planned action is pending (call PlanAction)"
            )
        if action_id != pending.action_id:
            raise WireError(
                f"action_id {action_id!r} does not match the last planned action {pending.action_id!r} "
                f"({_action_kind(pending)})"
            )
        return action_id

    @staticmethod
    def _announce_found(session: Session) -> dict:
        found = session.agent.found()
        for oid, f in found.items():
            if oid not in session.announced:
                session.announced.add(oid)
                session.publish(ServerEvent("found", f"{oid} found", payload=f))
        return found

    @staticmethod
    def _event_message(robot_id: str, seq: int, event: ServerEvent) -> pb.ServerMessage:
        msg = pb.ServerMessage(
            robot_id=robot_id, seq=seq, status=pb.SUCCESSFUL, message=event.message
        )
        msg.action_id = event.action_id
        if event.kind == "region_request":
            msg.region_request.box.CopyFrom(convert.box3d_to_pb(event.payload))
        elif event.kind == "found":
            msg.found.CopyFrom(convert.found_to_pb(event.payload))
        elif event.kind == "reset":
            msg.reset = True
        return msg


class GenMOSServer:
    """A running GenMOS gRPC server. ``with GenMOSServer(port=0) as s: ... s.port``."""

    def __init__(
        self,
        host: str = "127.0.0.1",
        port: int = 50051,
        *,
        agent: str | AgentBuilder = "genmos",
        max_workers: int | None = None,
        max_message_bytes: int = DEFAULT_MAX_MESSAGE_BYTES,
        max_listeners: int | None = None,
        max_sessions: int = 256,
        lock_timeout_s: float = 60.0,
        max_plans: int | None = None,
        max_plan_queue: int | None = None,
        tls: grpc.ServerCredentials | None = None,
        tokens: Sequence[str] | None = None,
        data_dir: str | Path | None = None,
        max_session_mb: float = DEFAULT_SESSION_MB,
        max_total_mb: float | None = None,
        request_log: bool = True,
        workers: int = 1,
    ):
        if not isinstance(workers, int) or workers < 1:
            raise ValueError(f"workers: expected >= 1 (1: agents in this process), got {workers}")
        if workers > 1 and not isinstance(agent, str):
            raise ValueError(
                "workers: agents in worker processes need a builder named in BUILDERS "
                f"({sorted(BUILDERS)}), not a builder object"
            )
        self.agent_name = agent if isinstance(agent, str) else None
        if isinstance(agent, str):
            if agent not in BUILDERS:
                raise ValueError(f"agent: expected one of {sorted(BUILDERS)}, got {agent!r}")
            agent = BUILDERS[agent](data_dir=None if data_dir is None else Path(data_dir))
        self.workers, self.data_dir, self.pool = workers, data_dir, None
        if max_sessions < 1:
            raise ValueError(f"max_sessions: expected >= 1, got {max_sessions}")
        # Each open ListenServer stream holds a worker thread (sync gRPC). By default the pool
        # holds a stream and a unary call for every robot (--max-robots), so that robots up to
        # that bound are never refused; a pool given explicitly keeps half of it for calls.
        if max_listeners is None:
            max_listeners = max_sessions if max_workers is None else max_workers // 2
        if max_workers is None:
            max_workers = default_workers(max_sessions, max_listeners)
        if max_workers < 4:
            raise ValueError(f"max_workers: expected >= 4, got {max_workers}")
        if not 0 <= max_listeners <= max_workers - 2:
            raise ValueError(
                f"max_listeners: expected 0..{max_workers - 2} for {max_workers} workers"
            )
        self.host, self.port = host, port
        if not (0 < max_session_mb and (max_total_mb is None or 0 < max_total_mb)):
            raise ValueError(
                f"max_session_mb and max_total_mb: expected > 0, got {max_session_mb}, {max_total_mb}"
            )
        total_mb = default_total_mb() if max_total_mb is None else max_total_mb
        self.registry = SessionRegistry(
            max_sessions=max_sessions,
            max_listeners=max_listeners,
            max_total_bytes=int(total_mb * MIB),
        )
        # Unary calls admitted at once: the pool less the open streams, less one worker kept free
        # so that health checks are always answered.
        self.admission = AdmissionInterceptor(
            max_workers - 1,
            lambda: self.registry.listeners,
            replies=_unary_replies(),
            failed_status=pb.FAILED,
        )
        if max_workers < default_workers(max_sessions, max_listeners):
            log.warning(
                "%d RPC workers for %d robots and %d streams: with more than %d calls at once "
                "some are refused (FAILED: the server is full); leave --max-workers unset to "
                "size the pool from --max-robots",
                max_workers,
                max_sessions,
                max_listeners,
                max_workers - 2 - max_listeners,
            )
        if max_plans is None:  # a worker computes one call at a time: the workers bound plans
            max_plans = default_plan_slots() if workers == 1 else max(max_sessions, workers)
        queue = self.admission.max_in_flight if max_plan_queue is None else max_plan_queue
        self.service = GenMOSService(
            agent,
            self.registry,
            lock_timeout_s=lock_timeout_s,
            max_message_bytes=max_message_bytes,
            plan_slots=PlanSlots(max_plans, queue, lock_timeout_s),
            tokens_checked=bool(tokens),
            max_session_bytes=int(max_session_mb * MIB),
        )
        self.tls = tls
        # The request log outermost, so that it also logs the calls an inner interceptor refuses;
        # then the token check, so an unauthenticated call is refused before it is counted.
        self.interceptors: list[grpc.ServerInterceptor] = [self.admission]
        if tokens:
            self.interceptors.insert(0, TokenInterceptor(tokens))
        if request_log:
            self.interceptors.insert(0, RequestLogInterceptor())
        self.max_workers = max_workers
        self.max_message_bytes = max_message_bytes
        self.health = health.HealthServicer()
        self._server: grpc.Server | None = None

    @property
    def address(self) -> str:
        return f"{self.host}:{self.port}"

    def start(self) -> int:
        """Bind and serve; returns the port (useful with ``port=0``)."""
        options = [
            ("grpc.max_receive_message_length", self.max_message_bytes),
            ("grpc.max_send_message_length", self.max_message_bytes),
            ("grpc.so_reuseport", 0),  # two servers on one port would split the robots between them
        ]
        server = grpc.server(
            futures.ThreadPoolExecutor(
                max_workers=self.max_workers, thread_name_prefix="genmos-rpc"
            ),
            options=options,
            interceptors=self.interceptors,
            # Calls beyond the pool wait for a worker; only a flood of several calls per robot
            # at once reaches gRPC's own cap (RESOURCE_EXHAUSTED from the transport).
            maximum_concurrent_rpcs=self.max_workers * 2,
        )
        pb_grpc.add_GenMOSServicer_to_server(self.service, server)
        health_pb2_grpc.add_HealthServicer_to_server(self.health, server)
        reflection.enable_server_reflection(
            (SERVICE_NAME, health.SERVICE_NAME, reflection.SERVICE_NAME), server
        )
        host = f"[{self.host}]" if ":" in self.host else self.host
        try:
            if self.tls is None:
                port = server.add_insecure_port(f"{host}:{self.port}")
            else:
                port = server.add_secure_port(f"{host}:{self.port}", self.tls)
        except RuntimeError as exc:
            raise RuntimeError(f"cannot listen on {self.host}:{self.port}: {exc}") from None
        if port == 0:
            raise RuntimeError(
                f"cannot listen on {self.host}:{self.port} (in use, or not an address of this machine)"
            )
        self.port = port
        if self.workers > 1 and self.pool is None:
            from genmos.server.workers import PooledBuilder, WorkerPool

            self.pool = WorkerPool(self.workers, self.agent_name, self.data_dir)
            self.service.builder = PooledBuilder(self.service.builder, self.pool)
        server.start()
        self.health.set("", health_pb2.HealthCheckResponse.SERVING)
        self.health.set(SERVICE_NAME, health_pb2.HealthCheckResponse.SERVING)
        self._server = server
        log.info("genmos server listening on %s", self.address)
        return port

    def stop(self, grace: float | None = 2.0) -> None:
        """Stop accepting calls, end every stream, and wait up to ``grace`` s for handlers."""
        if self._server is None:
            return
        self.health.enter_graceful_shutdown()
        self.service.stopping.set()
        self.registry.close_all()
        self._server.stop(grace).wait()
        self._server = None
        if self.pool is not None:
            self.pool.close()
            self.service.builder = self.service.builder.inner
            self.pool = None

    def wait_for_termination(self, timeout: float | None = None) -> bool:
        return self._server.wait_for_termination(timeout) if self._server else True

    def __enter__(self) -> GenMOSServer:
        self.start()
        return self

    def __exit__(self, *exc) -> None:
        self.stop()
