"""``genmos serve``: run the GenMOS gRPC server until Ctrl-C or SIGTERM."""

from __future__ import annotations

import argparse
import ipaddress
import signal
import sys
import threading
from pathlib import Path

from genmos.cliutil import add_command
from genmos.server import logs
from genmos.server.agents import BUILDERS
from genmos.server.memory import DEFAULT_SESSION_MB

SERVE_HELP = """\
serve searches over gRPC to robot programs in any language

Run the genmos gRPC server (service genmos.v1.GenMOS): a robot program creates a search agent,
sends its point cloud, then asks for the next viewpoint and reports what it saw, until every target
is found. One agent per robot id; many robots at once. Logs one line per call on stderr. Runs until
Ctrl-C or SIGTERM.

examples:
  genmos serve                          127.0.0.1:50051, this machine only
  genmos serve --port 0 --agent echo    any free port; a computation-free agent for protocol tests
  genmos serve --log-json --log-level warning   only failed calls, as JSON lines
protocol and how to drive it from your robot: docs/protocol.md
"""


def register(subparsers) -> None:
    p = add_command(subparsers, "serve", main, SERVE_HELP)
    p.add_argument(
        "--host", default="127.0.0.1", help="address to bind (default 127.0.0.1: this machine only)"
    )
    p.add_argument(
        "--port", type=int, default=50051, help="TCP port (0: any free port; default 50051)"
    )
    p.add_argument(
        "--agent",
        choices=sorted(BUILDERS),
        default="genmos",
        help="agents to build (echo: protocol tests)",
    )
    p.add_argument(
        "--workers",
        type=int,
        default=None,
        help="processes that hold the robots' agents, a robot always on the same one (default: "
        "the number of cores; 1: agents in the server's own process)",
    )
    p.add_argument(
        "--max-workers",
        type=int,
        default=None,
        help="RPC worker threads, created as calls need them (default: 2 x --max-robots + 2: "
        "a call and a ListenServer stream per robot, one for health checks, one for Reset)",
    )
    p.add_argument(
        "--max-message-mb",
        type=float,
        default=64.0,
        help="largest message either way, MiB (default 64)",
    )
    p.add_argument(
        "--max-robots", type=int, default=256, help="robot sessions at once (default 256)"
    )
    p.add_argument(
        "--max-plans",
        type=int,
        default=None,
        help="plans computed at once; more wait in a bounded queue (default: the number of "
        "cores with --workers 1, else --max-robots: each worker computes one call at a time)",
    )
    p.add_argument(
        "--max-session-mb",
        type=float,
        default=DEFAULT_SESSION_MB,
        help="memory one robot's agent may need (estimated from its config at CreateAgent; "
        f"default {DEFAULT_SESSION_MB})",
    )
    p.add_argument(
        "--max-total-mb",
        type=float,
        default=None,
        help="memory all robots' agents may need together (default: 3/4 of this machine's)",
    )
    sec = p.add_argument_group("security (needed to bind an address other machines reach)")
    sec.add_argument("--tls-cert", metavar="PEM", help="serve TLS with this certificate chain")
    sec.add_argument("--tls-key", metavar="PEM", help="the private key of --tls-cert")
    sec.add_argument(
        "--tls-client-ca",
        metavar="PEM",
        help="mutual TLS: clients must present a certificate signed by this CA",
    )
    sec.add_argument(
        "--token-file",
        metavar="FILE",
        help="bearer tokens, one per line: calls must send 'authorization: Bearer <token>' "
        "(health checks stay open); each token owns the sessions it creates",
    )
    sec.add_argument(
        "--data-dir",
        metavar="DIR",
        help="the only folder whose files a client's config may name (from-file priors); "
        "default: none",
    )
    sec.add_argument(
        "--insecure",
        action="store_true",
        help="allow a non-loopback --host without TLS and a token (anyone reaching it can use it)",
    )
    logs.add_arguments(p)


def _is_loopback(host: str) -> bool:
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False


def _security(args: argparse.Namespace):
    """(server credentials or None, tokens or None) from the TLS and token options."""
    from genmos.server.auth import load_tokens, server_credentials

    if (args.tls_cert is None) != (args.tls_key is None):
        raise ValueError("--tls-cert and --tls-key: give both (the certificate and its key)")
    if args.tls_client_ca is not None and args.tls_cert is None:
        raise ValueError("--tls-client-ca: needs --tls-cert and --tls-key (mutual TLS is TLS)")
    if args.data_dir is not None and not Path(args.data_dir).is_dir():
        raise ValueError(f"--data-dir {args.data_dir}: not a folder")
    if args.workers is not None and args.workers < 1:
        raise ValueError(f"--workers: expected >= 1, got {args.workers}")
    if args.max_plans is not None and args.max_plans < 1:
        raise ValueError(f"--max-plans: expected >= 1, got {args.max_plans}")
    tls = (
        None
        if args.tls_cert is None
        else server_credentials(args.tls_cert, args.tls_key, args.tls_client_ca)
    )
    tokens = None if args.token_file is None else load_tokens(args.token_file)
    return tls, tokens


def _workers(n: int | None) -> int:
    if n is None:
        from genmos.server.workers import default_workers

        return default_workers()
    return n


def main(args: argparse.Namespace) -> int:
    from genmos.local3d import warmup
    from genmos.server.malloc import limit_arenas
    from genmos.server.service import GenMOSServer

    limit_arenas()  # before the RPC threads: robots' tables share a few arenas
    logs.configure(args.log_level, args.log_json)
    if not 0 <= args.port <= 65535:
        print(f"genmos serve: --port: expected 0..65535, got {args.port}", file=sys.stderr)
        return 2
    if not 0 < args.max_message_mb <= 2047:
        print(
            f"genmos serve: --max-message-mb: expected (0, 2047], got {args.max_message_mb}",
            file=sys.stderr,
        )
        return 2
    try:
        tls, tokens = _security(args)
    except ValueError as exc:
        print(f"genmos serve: {exc}", file=sys.stderr)
        return 2
    if not _is_loopback(args.host) and (tls is None or not tokens):
        missing = " and ".join(
            w for w, gone in (("TLS", tls is None), ("a token", not tokens)) if gone
        )
        if not args.insecure:
            print(
                f"genmos serve: --host {args.host} is reachable from other machines but the server "
                f"would have no {missing}: give --tls-cert/--tls-key and --token-file, or "
                "--insecure to serve it anyway",
                file=sys.stderr,
            )
            return 2
        print(
            f"genmos serve: warning: binding {args.host} without {missing} (--insecure)",
            file=sys.stderr,
        )
    try:
        server = GenMOSServer(
            args.host,
            args.port,
            agent=args.agent,
            max_workers=args.max_workers,
            workers=_workers(args.workers),
            max_message_bytes=int(args.max_message_mb * (1 << 20)),
            max_sessions=args.max_robots,
            max_plans=args.max_plans,
            tls=tls,
            tokens=tokens,
            data_dir=args.data_dir,
            max_session_mb=args.max_session_mb,
            max_total_mb=args.max_total_mb,
        )
        if args.agent != "echo" and server.workers == 1:  # compiled before the first plan
            warmup.warm_up()  # (worker processes warm up their own)
        server.start()
    except (ValueError, RuntimeError) as exc:
        print(f"genmos serve: {exc}", file=sys.stderr)
        return 1
    extras = "".join(
        f", {w}" for w, on in (("TLS", tls is not None), ("tokens", bool(tokens))) if on
    )
    extras += f", {server.workers} worker processes" if server.workers > 1 else ", in-process"
    print(
        f"genmos serve: listening on {server.address} (agent: {args.agent}{extras}); Ctrl-C to stop",
        flush=True,
    )
    stop = threading.Event()
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda *_: stop.set())
    stop.wait()
    print("genmos serve: stopping", flush=True)
    server.stop(grace=2.0)
    return 0
