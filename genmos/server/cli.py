"""``genmos serve``: run the GenMOS gRPC server until Ctrl-C or SIGTERM."""

from __future__ import annotations

import argparse
import ipaddress
import logging
import signal
import sys
import threading

from genmos.server.agents import BUILDERS


def register(subparsers) -> None:
    p = subparsers.add_parser("serve", help="run the GenMOS gRPC server (genmos.v1.GenMOS)")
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
    p.add_argument("--max-workers", type=int, default=32, help="RPC worker threads (default 32)")
    p.add_argument(
        "--max-message-mb",
        type=float,
        default=64.0,
        help="largest message either way, MiB (default 64)",
    )
    p.add_argument(
        "--max-robots", type=int, default=256, help="robot sessions at once (default 256)"
    )
    p.set_defaults(func=main)


def _is_loopback(host: str) -> bool:
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False


def main(args: argparse.Namespace) -> int:
    from genmos.server.service import GenMOSServer

    logging.basicConfig(level=logging.INFO, format="%(asctime)s %(name)s %(levelname)s %(message)s")
    if not 0 <= args.port <= 65535:
        print(f"genmos serve: --port: expected 0..65535, got {args.port}", file=sys.stderr)
        return 2
    if not 0 < args.max_message_mb <= 2047:
        print(
            f"genmos serve: --max-message-mb: expected (0, 2047], got {args.max_message_mb}",
            file=sys.stderr,
        )
        return 2
    if not _is_loopback(args.host):
        print(
            f"genmos serve: warning: binding {args.host}, reachable from other machines; "
            "the server has no authentication or TLS",
            file=sys.stderr,
        )
    try:
        server = GenMOSServer(
            args.host,
            args.port,
            agent=args.agent,
            max_workers=args.max_workers,
            max_message_bytes=int(args.max_message_mb * (1 << 20)),
            max_sessions=args.max_robots,
        )
        server.start()
    except (ValueError, RuntimeError) as exc:
        print(f"genmos serve: {exc}", file=sys.stderr)
        return 1
    print(
        f"genmos serve: listening on {server.address} (agent: {args.agent}); Ctrl-C to stop",
        flush=True,
    )
    stop = threading.Event()
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda *_: stop.set())
    stop.wait()
    print("genmos serve: stopping", flush=True)
    server.stop(grace=2.0)
    return 0
