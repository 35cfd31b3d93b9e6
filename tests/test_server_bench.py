"""``genmos bench server`` on the echo agent: one row per robot count with its throughput,
memory and the server's CPU per step, no failed call."""

from __future__ import annotations

import math

from genmos.server.bench import run_server


def test_a_short_echo_run_reports_the_servers_cpu_per_step():
    (row,) = run_server((2,), steps=5, warm=1, agent="echo", workers=(1,), clients=1)
    assert row["robots"] == 2 and row["steps"] == 10 and row["failed"] == {}
    assert row["steps_per_s"] > 0 and row["p99_ms"] >= row["p50_ms"] > 0
    cpu = row["server_cpu_ms_per_step"]
    assert math.isfinite(cpu) and cpu >= 0
    # the same CPU seconds, over the wall time or over the steps
    assert math.isclose(cpu, 1e3 * row["server_cores"] / row["steps_per_s"], rel_tol=1e-6)
