"""The committed generated code matches genmos.proto (no hand step), and the wire format basics."""

from __future__ import annotations

from pathlib import Path

import pytest

from genmos.proto import generate


def test_generated_code_is_fresh(tmp_path: Path):
    pytest.importorskip("grpc_tools")
    for fresh in generate.generate(tmp_path):
        committed = generate.PROTO_DIR / fresh.name
        assert committed.exists(), f"{committed} missing: run python -m genmos.proto.generate"
        assert generate.normalise(committed.read_text()) == generate.normalise(fresh.read_text()), (
            f"{committed.name} is stale: run `python -m genmos.proto.generate` and commit the result"
        )


def test_normalise_ignores_only_version_lines():
    a = "# Protobuf Python Version: 7.35.1\nx = 1\n    7,\nGRPC_GENERATED_VERSION = '1.85.4'\n"
    b = "# Protobuf Python Version: 7.36.0\nx = 1\n    8,\nGRPC_GENERATED_VERSION = '1.86.0'\n"
    assert generate.normalise(a) == generate.normalise(b)
    assert generate.normalise(a) != generate.normalise(a.replace("x = 1", "x = 2"))


def test_service_has_every_rpc():
    from genmos.proto import genmos_pb2

    service = genmos_pb2.DESCRIPTOR.services_by_name["GenMOS"]
    assert service.full_name == "genmos.v1.GenMOS"
    names = {m.name for m in service.methods}
    assert names == {
        "CreateAgent",
        "GetAgentCreationStatus",
        "UpdateSearchRegion",
        "ProcessObservation",
        "GetObjectBeliefs",
        "GetRobotBelief",
        "CreatePlanner",
        "PlanAction",
        "ListenServer",
        "Reset",
    }
    listen = service.methods_by_name["ListenServer"]
    assert listen.server_streaming and not listen.client_streaming
