"""Fuzzing every RPC: random bytes, and random well-typed garbage (fields filled by reflection
over the request descriptors: NaN, inf, huge and negative numbers, random text and bytes,
valid and unknown robot ids, mangled YAML configs). Seeded, bounded in count and time; the
server must answer every call (an OK reply, FAILED, or a clean gRPC status, never a crash or a
hang), stay healthy, and keep serving a normal robot afterwards."""

from __future__ import annotations

import random
import time

import grpc
import numpy as np
import pytest
from google.protobuf.descriptor import FieldDescriptor as FD
from grpc_health.v1 import health_pb2, health_pb2_grpc

from genmos.client import GenMOSClient
from genmos.geometry import Pose
from genmos.proto import genmos_pb2 as pb
from genmos.server.service import SERVICE_NAME, GenMOSServer

SERVICE = pb.DESCRIPTOR.services_by_name["GenMOS"]
CALLS_PER_RPC = 30  # of each kind (bytes, typed); x 10 RPCs x 2 kinds
TIME_BOUND_S = 90.0
ROBOTS = ["fz-0", "fz-1", "fz-2"]
FLOATS = [0.0, -0.0, 1.0, -1.0, 1e-300, 1e300, -1e308, float("nan"), float("inf"), -float("inf")]
CONFIGS = [
    b"targets: [cup]\n",
    b"targets: [cup]\nplan_delay_s: 0.05\nregion_every: 2\n",
    b"targets: [cup, cup]\n",
    b"targets: &a [cup, *a]\n",
    b"{{{{",
    b"\xff\xfe\x00",
    b"targets: [cup]\ngrid: 1024\n",
    b"- a\n- b\n",
    b"a: " + b"[" * 200 + b"]" * 200,
    b"kind: pouct\nnum_sims: 5\n",
    b"kind: astar\n",
    b"targets: [{id: cup}]\nsearch: {octree_size: 16, resolution: 0.2}\n"
    b"area: {bounds: {min: [0, 0, 0], max: [3.2, 3.2, 3.2]}, point_cloud: none}\n",
    b"targets: [{id: cup, prior: {name: from-file, params: {path: /etc/passwd.npy}}}]\n",
]


def random_text(rng: random.Random) -> str:
    n = rng.choice([0, 1, 5, 40, 300])
    return "".join(
        chr(rng.choice([rng.randrange(32, 127), rng.randrange(0x80, 0x3000)])) for _ in range(n)
    )


def fill(msg, rng: random.Random, depth: int = 0) -> None:
    """Random values for every field of ``msg`` (recursively, depth-bounded)."""
    for field in msg.DESCRIPTOR.fields:
        if rng.random() < 0.3:
            continue  # leave some unset
        repeated = field.is_repeated
        for _ in range(rng.choice([1, 2, 5]) if repeated else 1):
            if field.type == FD.TYPE_MESSAGE:
                if depth > 3 or field.message_type.GetOptions().map_entry:
                    break
                sub = getattr(msg, field.name).add() if repeated else getattr(msg, field.name)
                fill(sub, rng, depth + 1)
                if not repeated:
                    sub.SetInParent()
                continue
            value = scalar(field, rng)
            if repeated:
                getattr(msg, field.name).append(value)
            else:
                setattr(msg, field.name, value)


def scalar(field, rng: random.Random):
    t = field.type
    if t in (FD.TYPE_DOUBLE, FD.TYPE_FLOAT):
        v = rng.choice(FLOATS + [rng.uniform(-10, 10)])
        return v if t == FD.TYPE_DOUBLE or not np.isfinite(v) or abs(v) < 3e38 else 3e38
    if t == FD.TYPE_BOOL:
        return rng.random() < 0.5
    if t == FD.TYPE_ENUM:
        return rng.choice(field.enum_type.values).number
    if t in (FD.TYPE_INT32, FD.TYPE_SINT32, FD.TYPE_SFIXED32):
        return rng.choice([0, 1, -1, 2**31 - 1, -(2**31), rng.randrange(-50, 50)])
    if t in (FD.TYPE_UINT32, FD.TYPE_FIXED32):
        return rng.choice([0, 1, 2**32 - 1, rng.randrange(100)])
    if t in (FD.TYPE_INT64, FD.TYPE_SINT64, FD.TYPE_SFIXED64):
        return rng.choice([0, -1, 2**63 - 1, -(2**63), rng.randrange(-50, 50)])
    if t in (FD.TYPE_UINT64, FD.TYPE_FIXED64):
        return rng.choice([0, 2**64 - 1, rng.randrange(100)])
    if t == FD.TYPE_STRING:
        if field.name == "robot_id":
            return rng.choice(ROBOTS + ["", "../x", "a" * 200, random_text(rng)])
        return random_text(rng)
    if t == FD.TYPE_BYTES:
        if field.name == "config":
            return rng.choice(CONFIGS + [rng.randbytes(rng.choice([0, 7, 100]))])
        if field.name in ("xyz", "centers"):
            n = rng.choice([0, 1, 7, 12, 120, 1200])
            return rng.randbytes(n)
        return rng.randbytes(rng.choice([0, 3, 64]))
    raise AssertionError(f"unhandled field type {t}")


def call(channel: grpc.Channel, method, payload: bytes) -> str:
    """One raw call; returns 'ok' or the gRPC status name (never raises for a clean status)."""
    path = f"/{SERVICE.full_name}/{method.name}"
    reply_cls = getattr(pb, method.output_type.name)
    try:
        if method.server_streaming:
            stream = channel.unary_stream(path, response_deserializer=reply_cls.FromString)(
                payload, timeout=1.0
            )
            for _ in zip(range(2), stream):  # the first messages, then hang up
                pass
            stream.cancel()
        else:
            channel.unary_unary(path, response_deserializer=reply_cls.FromString)(
                payload, timeout=10.0
            )
        return "ok"
    except grpc.RpcError as exc:
        code = exc.code()
        # INTERNAL: gRPC could not parse the bytes; DEADLINE_EXCEEDED: only an open stream
        allowed = {grpc.StatusCode.INTERNAL, grpc.StatusCode.RESOURCE_EXHAUSTED}
        if method.server_streaming:
            allowed.add(grpc.StatusCode.DEADLINE_EXCEEDED)
        assert code in allowed, f"{method.name}: {code.name}: {exc.details()}"
        return code.name


def healthy(address: str) -> bool:
    with grpc.insecure_channel(address) as ch:
        reply = health_pb2_grpc.HealthStub(ch).Check(
            health_pb2.HealthCheckRequest(service=SERVICE_NAME), timeout=5
        )
    return reply.status == health_pb2.HealthCheckResponse.SERVING


@pytest.mark.parametrize("agent", ["echo", "genmos"])
def test_random_bytes_and_typed_garbage_on_every_rpc(agent):
    rng = random.Random(20 if agent == "echo" else 21)
    counts: dict[str, int] = {}
    t0 = time.monotonic()
    with GenMOSServer(port=0, agent=agent, max_workers=16, lock_timeout_s=5) as server:
        with GenMOSClient(server.address, timeout_s=30) as c:
            if agent == "echo":  # some ids have live agents, so garbage reaches them
                for rid in ROBOTS[:2]:
                    c.create_agent(rid, {"targets": ["cup"]})
                    c.update_search_region(rid, None, Pose([0.5, 0.5, 1.0]))
        with grpc.insecure_channel(server.address) as ch:
            for method in SERVICE.methods:
                request_cls = getattr(pb, method.input_type.name)
                for k in range(CALLS_PER_RPC):
                    assert time.monotonic() - t0 < TIME_BOUND_S, "fuzzing took too long"
                    payload = rng.randbytes(rng.choice([0, 1, 2, 16, 300]))
                    outcome = call(ch, method, payload)
                    counts[outcome] = counts.get(outcome, 0) + 1
                    msg = request_cls()
                    fill(msg, rng)
                    outcome = call(ch, method, msg.SerializeToString())
                    counts[outcome] = counts.get(outcome, 0) + 1
                    if k % 10 == 0:
                        assert healthy(server.address)
        assert healthy(server.address)
        total = sum(counts.values())
        print(f"fuzz {agent}: {counts}")
        assert total == 2 * CALLS_PER_RPC * len(SERVICE.methods)
        assert counts.get("ok", 0) > total // 2, counts  # most calls reached a handler
        # a normal robot still works, start to end
        with GenMOSClient(server.address, timeout_s=30) as c:
            for rid in ROBOTS:
                try:
                    c.reset(rid)
                except Exception:
                    pass
            if agent == "echo":
                c.create_agent("after", {"targets": ["cup"]})
                c.update_search_region("after", np.zeros((3, 3)), Pose([0.5, 0.5, 1.0]))
                assert c.plan_action("after").action is not None
                c.reset("after")
        assert server.service.plan_slots.running == 0
        assert server.admission.in_flight == 0
