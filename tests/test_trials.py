"""The trial executor (genmos.bench.executor): in-process and on a local Ray with 2 CPUs.

One Ray instance is shared by the whole module (its start-up costs seconds); the executor uses
an instance it finds running and leaves it running. The trials are tiny: bench paper settings
with 50 simulations and 3 steps.
"""

from __future__ import annotations

import dataclasses
import os
import subprocess
import sys
from pathlib import Path

import pytest

from genmos.bench import paper
from genmos.bench.executor import run_trials

ray = pytest.importorskip("ray")


@pytest.fixture(scope="module")
def local_ray():
    import ray.cloudpickle

    # the trial functions below live in this test module, which Ray workers cannot import
    ray.cloudpickle.register_pickle_by_value(sys.modules[__name__])
    os.environ.setdefault("RAY_USAGE_STATS_ENABLED", "0")
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False, logging_level="ERROR")
    yield ray
    ray.shutdown()


# --- trial functions (module level: shipped to the workers) ------------------------------------


def square(x: int) -> dict:
    return {"x": x, "square": x * x}


def fails_on(x: int, bad: int) -> dict:
    if x == bad:
        raise ValueError(f"trial {x} is bad")
    return {"x": x}


def fails_once(x: int, marker: str) -> dict:
    """Raises on its first attempt (a file remembers the attempt across processes)."""
    path = Path(marker) / f"{x}"
    if not path.exists():
        path.write_text("tried")
        raise RuntimeError("first attempt fails")
    return {"x": x}


def dies_once(x: int, marker: str) -> dict:
    """Kills its worker process on the first attempt (as an out-of-memory kill would)."""
    path = Path(marker) / f"{x}"
    if not path.exists():
        path.write_text("tried")
        os._exit(1)
    return {"x": x}


def always_dies(x: int) -> dict:
    os._exit(1)


def interrupts_at(x: int, at: int) -> dict:
    if x == at:
        raise KeyboardInterrupt
    return {"x": x}


# --- in-process ---------------------------------------------------------------------------------


def test_one_worker_runs_here_without_importing_ray():
    code = (
        "import sys\n"
        "from genmos.bench.executor import run_trials\n"
        "r = run_trials(divmod, [(7, 2), (9, 4)])\n"
        "assert [o.value for o in r.outcomes] == [(3, 1), (2, 1)], r\n"
        "assert r.mode == 'serial' and r.concurrency == 1\n"
        "assert 'ray' not in sys.modules, 'workers=1 imported ray'\n"
    )
    subprocess.run([sys.executable, "-c", code], check=True, timeout=120)


def test_serial_failure_is_retried_once_and_reported():
    r = run_trials(fails_on, [(0, 1), (1, 1), (2, 1)])
    assert [o.ok for o in r.outcomes] == [True, False, True]
    bad = r.outcomes[1]
    assert bad.error == "ValueError: trial 1 is bad" and bad.attempts == 2
    assert r.execution()["failed"] == [
        {"args": [1, 1], "error": "ValueError: trial 1 is bad", "attempts": 2}
    ]


def test_serial_retry_succeeds_on_second_attempt(tmp_path):
    r = run_trials(fails_once, [(0, str(tmp_path)), (1, str(tmp_path))])
    assert all(o.ok and o.attempts == 2 for o in r.outcomes)


def test_serial_ctrl_c_keeps_what_finished():
    seen = []
    r = run_trials(interrupts_at, [(i, 2) for i in range(5)], on_result=seen.append)
    assert r.interrupted
    assert [o.value for o in r.finished] == [{"x": 0}, {"x": 1}]
    assert r.outcomes[2:] == [None, None, None] and len(seen) == 2


def test_trial_records_where_it_ran():
    o = run_trials(square, [(3,)]).outcomes[0]
    assert o.value == {"x": 3, "square": 9}
    assert o.meta["machine_cpus"] == os.cpu_count() and o.meta["trial_cpus"] >= 1
    assert len(o.meta["load_before"]) == 3 and len(o.meta["load_after"]) == 3
    assert o.meta["wall_s"] >= 0 and o.meta["pid"] == os.getpid()


def test_bad_workers_refused():
    with pytest.raises(ValueError, match="--workers"):
        run_trials(square, [(1,)], workers=0)


# --- on a local Ray with 2 CPUs -----------------------------------------------------------------


def test_ray_runs_in_order_two_at_once(local_ray):
    r = run_trials(square, [(i,) for i in range(6)], workers=2)
    assert [o.value["square"] for o in r.outcomes] == [i * i for i in range(6)]
    assert r.mode == "ray-local" and r.concurrency == 2 and not r.failed
    assert all(o.meta["pid"] != os.getpid() and o.meta["trial_cpus"] == 1 for o in r.outcomes)
    assert local_ray.is_initialized(), "an instance the executor found must be left running"


def test_ray_failure_is_retried_once_and_reported(local_ray, tmp_path):
    r = run_trials(fails_on, [(i, 2) for i in range(4)], workers=2)
    assert [o.ok for o in r.outcomes] == [True, True, False, True]
    assert r.outcomes[2].error == "ValueError: trial 2 is bad" and r.outcomes[2].attempts == 2
    r = run_trials(fails_once, [(i, str(tmp_path)) for i in range(2)], workers=2)
    assert all(o.ok and o.attempts == 2 for o in r.outcomes)


def test_ray_killed_worker_is_retried_then_reported(local_ray, tmp_path):
    r = run_trials(dies_once, [(0, str(tmp_path))], workers=2)
    assert r.outcomes[0].ok and r.outcomes[0].attempts == 2
    r = run_trials(always_dies, [(0,), (1,)], workers=2, retries=1)
    assert all(not o.ok and o.attempts == 2 for o in r.outcomes)
    assert all("WorkerCrashedError" in o.error for o in r.outcomes), r.outcomes[0].error


def test_ray_ctrl_c_keeps_what_finished(local_ray):
    def stop(outcome):
        raise KeyboardInterrupt

    r = run_trials(square, [(i,) for i in range(8)], workers=2, on_result=stop)
    assert r.interrupted and len(r.finished) == 1 and r.finished[0].ok
    # the instance is still usable afterwards
    assert run_trials(square, [(5,)], workers=2).outcomes[0].value["square"] == 25


# --- determinism: the same seeds give the same trials serially and on Ray -----------------------

DETERMINISTIC = ("success", "steps", "length_m", "found")


def tiny_paper_jobs():
    gt = dataclasses.replace(paper.BY_NAME["groundtruth-32-pouct"], num_sims=50)
    uni = dataclasses.replace(paper.BY_NAME["uniform-16-pouct"], num_sims=50)
    return [(s, seed, "resting", 3) for s in (gt, uni) for seed in (0, 1)]


def test_bench_paper_same_serially_and_on_ray(local_ray):
    jobs = tiny_paper_jobs()
    serial = run_trials(paper.run_trial, jobs, workers=1)
    on_ray = run_trials(paper.run_trial, jobs, workers=2)
    assert not serial.failed and not on_ray.failed
    a = [{k: o.value[k] for k in DETERMINISTIC} for o in serial.outcomes]
    b = [{k: o.value[k] for k in DETERMINISTIC} for o in on_ray.outcomes]
    assert a == b
    assert len({x["length_m"] for x in a}) > 1, "the trials must differ from each other"
