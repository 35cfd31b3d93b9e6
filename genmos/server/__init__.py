"""The GenMOS gRPC server: any robot, in any language, drives a search through ``genmos.v1``.

- :mod:`genmos.server.service`: the RPC handlers and :class:`GenMOSServer` (health, reflection).
- :mod:`genmos.server.sessions`: per-robot sessions, locks and ListenServer subscriptions.
- :mod:`genmos.server.agents`: config bytes -> agent builders (``genmos``, ``echo``).
- :mod:`genmos.server.echo`: a computation-free agent for protocol tests and benchmarks.
- :mod:`genmos.server.workers`: the agents in worker processes (``genmos serve --workers``).
- :mod:`genmos.server.limits`: admission ("the server is full") and plan slots.
- :mod:`genmos.server.cli`: ``genmos serve``; :mod:`genmos.server.bench`: per-call overhead
  (``genmos bench grpc``) and throughput with many robots (``genmos bench server``).
"""
