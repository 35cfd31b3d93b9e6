"""Server security on loopback with material made in the test: TLS, mutual TLS, bearer tokens
(UNAUTHENTICATED without one, health checks open), sessions owned by the credential that
created them, and `genmos serve` refusing a non-loopback bind without TLS and a token."""

from __future__ import annotations

import grpc
import numpy as np
import pytest
from grpc_health.v1 import health_pb2, health_pb2_grpc
from tls_material import CA, write

from genmos.client import Credentials, GenMOSClient, GenMOSError
from genmos.geometry import Pose
from genmos.server.auth import TokenInterceptor, bearer_token, load_tokens, server_credentials
from genmos.server.service import GenMOSServer

POSE = Pose([0.5, 0.5, 1.0])
CLOUD = np.random.default_rng(0).random((20, 3)) * 4
TOKEN_A = "token-a-0123456789abcdef"
TOKEN_B = "token-b-0123456789abcdef"


@pytest.fixture(scope="module")
def pki(tmp_path_factory):
    d = tmp_path_factory.mktemp("pki")
    ca, rogue = CA(), CA("rogue CA")
    server_cert, server_key = ca.issue("genmos server", server=True)
    alice_cert, alice_key = ca.issue("alice", server=False)
    bob_cert, bob_key = ca.issue("bob", server=False)
    mallory_cert, mallory_key = rogue.issue("mallory", server=False)
    files = {
        "ca": write(d, "ca.pem", ca.pem),
        "rogue_ca": write(d, "rogue-ca.pem", rogue.pem),
        "server_cert": write(d, "server.pem", server_cert),
        "server_key": write(d, "server.key", server_key),
        "alice": (write(d, "alice.pem", alice_cert), write(d, "alice.key", alice_key)),
        "bob": (write(d, "bob.pem", bob_cert), write(d, "bob.key", bob_key)),
        "mallory": (write(d, "mallory.pem", mallory_cert), write(d, "mallory.key", mallory_key)),
        "tokens": write(d, "tokens", f"# two clients\n{TOKEN_A}\n\n{TOKEN_B}\n".encode()),
        "token_a": write(d, "a.token", TOKEN_A.encode()),
        "token_b": write(d, "b.token", TOKEN_B.encode()),
        "token_x": write(d, "x.token", b"not-a-known-token-000000"),
    }
    return files


def health(address: str, creds: grpc.ChannelCredentials | None = None) -> int:
    ch = grpc.insecure_channel(address) if creds is None else grpc.secure_channel(address, creds)
    with ch:
        stub = health_pb2_grpc.HealthStub(ch)
        return stub.Check(health_pb2.HealthCheckRequest(), timeout=5).status


def test_token_file_and_header_parsing(tmp_path):
    path = tmp_path / "t"
    path.write_text("# comment\n\n  abcdefghijklmnopqrstu  \n")
    assert load_tokens(path) == ["abcdefghijklmnopqrstu"]
    for text, words in [
        ("", "no token"),
        ("short\n", "shorter than 16"),
        ("a b c d e f g h i j\n", "spaces"),
    ]:
        path.write_text(text)
        with pytest.raises(ValueError, match=words):
            load_tokens(path)
    with pytest.raises(ValueError, match="cannot read"):
        load_tokens(tmp_path / "missing")
    assert bearer_token([("authorization", "Bearer xyz")]) == "xyz"
    assert bearer_token([("authorization", "Basic xyz")]) is None
    assert bearer_token([]) is None
    check = TokenInterceptor(["a" * 16, "b" * 16])
    assert check.accepts("b" * 16) and not check.accepts("c" * 16) and not check.accepts(None)
    assert not check.accepts("")


def test_tokens_unauthenticated_without_health_open_and_sessions_owned(pki):
    tokens = load_tokens(pki["tokens"])
    with GenMOSServer(port=0, agent="echo", max_workers=8, tokens=tokens) as server:
        assert health(server.address) == health_pb2.HealthCheckResponse.SERVING
        with GenMOSClient(server.address, timeout_s=5) as anonymous:
            with pytest.raises(GenMOSError) as e:
                anonymous.create_agent("r1", {"targets": ["cup"]})
            assert e.value.code == grpc.StatusCode.UNAUTHENTICATED
            assert "no bearer token" in e.value.message
        stranger = Credentials(token_file=pki["token_x"])
        with GenMOSClient(server.address, timeout_s=5, credentials=stranger) as c:
            with pytest.raises(GenMOSError) as e:
                c.reset("r1")
            assert e.value.code == grpc.StatusCode.UNAUTHENTICATED
            assert "unknown bearer token" in e.value.message
            with pytest.raises(GenMOSError) as e:
                next(iter(c.listen("r1")))
        a = GenMOSClient(
            server.address, timeout_s=5, credentials=Credentials(token_file=pki["token_a"])
        )
        b = GenMOSClient(
            server.address, timeout_s=5, credentials=Credentials(token_file=pki["token_b"])
        )
        with a, b:
            a.create_agent("r1", {"targets": ["cup"]})
            a.update_search_region("r1", CLOUD, POSE)
            action = a.plan_action("r1").action
            for call in (
                lambda: b.plan_action("r1"),
                lambda: b.robot_belief("r1"),
                lambda: b.object_beliefs("r1"),
                lambda: b.reset("r1"),
                lambda: b.create_agent("r1", {"targets": ["mug"]}),
            ):
                with pytest.raises(GenMOSError, match="belongs to another client"):
                    call()
            status = b.creation_status("r1")
            assert status.status == "FAILED" and "belongs to another client" in status.message
            first = next(iter(b.listen("r1")))
            assert first.kind != "listening" and "belongs to another client" in first.message
            assert a.robot_belief("r1").pending_action_id == action.action_id  # untouched
            b.create_agent("r2", {"targets": ["mug"]})  # b's own robots work
            a.reset("r1")
            b.reset("r2")


def test_tls_and_mutual_tls(pki):
    creds = server_credentials(pki["server_cert"], pki["server_key"], pki["ca"])
    with GenMOSServer(port=0, agent="echo", max_workers=8, tls=creds) as server:
        address = f"localhost:{server.port}"
        alice = Credentials(tls_ca=pki["ca"], tls_cert=pki["alice"][0], tls_key=pki["alice"][1])
        bob = Credentials(tls_ca=pki["ca"], tls_cert=pki["bob"][0], tls_key=pki["bob"][1])
        with GenMOSClient(address, timeout_s=5, credentials=alice) as a:
            a.create_agent("r", {"targets": ["cup"]})
            a.update_search_region("r", CLOUD, POSE)
            assert a.plan_action("r").action is not None
            with GenMOSClient(address, timeout_s=5, credentials=bob) as b:
                with pytest.raises(GenMOSError, match="belongs to another client"):
                    b.reset("r")
            a.reset("r")
        # a certificate from another CA, no certificate, a plain-text client, a wrong server CA
        wrong = [
            Credentials(tls_ca=pki["ca"], tls_cert=pki["mallory"][0], tls_key=pki["mallory"][1]),
            Credentials(tls_ca=pki["ca"]),
            Credentials(),
            Credentials(tls_ca=pki["rogue_ca"], tls_cert=pki["alice"][0], tls_key=pki["alice"][1]),
        ]
        for creds in wrong:
            with GenMOSClient(address, timeout_s=3, credentials=creds) as c:
                with pytest.raises(GenMOSError) as e:
                    c.create_agent("x", {"targets": ["cup"]})
                assert e.value.code == grpc.StatusCode.UNAVAILABLE
        assert server.registry.robot_ids() == []


def test_tls_without_client_ca_accepts_any_client_with_the_server_ca(pki):
    creds = server_credentials(pki["server_cert"], pki["server_key"])
    with GenMOSServer(port=0, agent="echo", max_workers=8, tls=creds) as server:
        ca = grpc.ssl_channel_credentials(open(pki["ca"], "rb").read())
        assert health(f"localhost:{server.port}", ca) == health_pb2.HealthCheckResponse.SERVING
        with GenMOSClient(
            f"localhost:{server.port}", timeout_s=5, credentials=Credentials(tls_ca=pki["ca"])
        ) as c:
            c.create_agent("r", {"targets": ["cup"]})
            c.reset("r")


def test_server_credentials_name_the_unreadable_file(tmp_path):
    with pytest.raises(ValueError, match="--tls-cert .*missing.pem: cannot read"):
        server_credentials(tmp_path / "missing.pem", tmp_path / "k")


@pytest.mark.parametrize(
    "args, words",
    [
        (
            ["--host", "0.0.0.0"],
            "reachable from other machines but the server would have no TLS and a token",
        ),
        (["--host", "0.0.0.0", "--token-file", "TOKENS"], "would have no TLS:"),
        (["--tls-cert", "CERT"], "--tls-cert and --tls-key: give both"),
        (["--tls-client-ca", "CA"], "--tls-client-ca: needs --tls-cert"),
        (["--token-file", "/nonexistent/tokens"], "--token-file /nonexistent/tokens: cannot read"),
        (["--max-plans", "0"], "--max-plans: expected >= 1"),
    ],
)
def test_serve_refuses_unsafe_or_incomplete_security(pki, args, words, capsys):
    from genmos.cli import main

    args = [
        {"TOKENS": pki["tokens"], "CERT": pki["server_cert"], "CA": pki["ca"]}.get(a, a)
        for a in args
    ]
    rc = main(["serve", "--agent", "echo", "--port", "0", *args])
    assert rc == 2 and words in capsys.readouterr().err


def test_a_server_mission_takes_the_same_options(pki, tmp_path):
    from genmos.local3d.camera import FrustumCamera
    from genmos.mission.build import _remote_agent, resolve_paths
    from genmos.mission.schema import Mission, MissionError, parse

    (tmp_path / "a.token").write_text(TOKEN_A)
    creds = server_credentials(pki["server_cert"], pki["server_key"], pki["ca"])
    tokens = load_tokens(pki["tokens"])
    with GenMOSServer(port=0, agent="genmos", max_workers=8, tls=creds, tokens=tokens) as server:
        data = {
            "robot": {"plugin": "sim"},
            "detector": {"plugin": "sim"},
            "targets": [{"id": "cup"}],
            "search": {"octree_size": 16, "resolution": 0.2, "planner": {"kind": "greedy"}},
            "area": {"bounds": {"min": [0, 0, 0], "max": [3.2, 3.2, 3.2]}, "point_cloud": "none"},
            "server": f"localhost:{server.port}",
            "server_auth": {
                "tls_ca": pki["ca"],
                "tls_cert": pki["alice"][0],
                "tls_key": pki["alice"][1],
                "token_file": "a.token",  # relative to the mission file
            },
        }
        mission = resolve_paths(parse(data, Mission), tmp_path)
        assert mission.server_auth.token_file == str(tmp_path / "a.token")
        agent = _remote_agent(mission, None, Pose([0.3, 0.3, 1.0]), FrustumCamera())
        try:
            assert agent.plan() is not None
            assert len(server.registry.robot_ids()) == 1
        finally:
            agent.close()
        assert server.registry.robot_ids() == []
        without = {**data, "server_auth": None}
        with pytest.raises(GenMOSError) as e:
            _remote_agent(parse(without, Mission), None, Pose([0.3, 0.3, 1.0]), FrustumCamera())
        assert e.value.code == grpc.StatusCode.UNAVAILABLE  # no TLS: no handshake
    with pytest.raises(MissionError, match="server_auth.tls_cert: give tls_cert and tls_key"):
        parse({**data, "server_auth": {"tls_cert": "c.pem"}}, Mission)
