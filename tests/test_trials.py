"""The trial executor (genmos.bench.executor): in-process and on a local Ray with 2 CPUs.

One Ray instance is shared by the whole module (its start-up costs seconds); the executor uses
an instance it finds running and leaves it running. The trials are tiny: bench paper settings
with 50 simulations and 2 steps.
"""

from __future__ import annotations

import dataclasses
import math
import os
import subprocess
import sys
from pathlib import Path

import pytest

from genmos.bench import paper
from genmos.bench.executor import finish_bench, print_execution, run_trials
from genmos.sweep import run as sweep_run
from genmos.sweep.run import ResultsFile, columns, run_sweep
from genmos.sweep.spec import (
    SweepError,
    check_mission_path,
    load_sweep,
    parse_path,
    parse_values,
)
from genmos.sweep.summary import summarise, t_interval, wilson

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
    gt = dataclasses.replace(paper.BY_NAME["groundtruth-32-pouct"], octree_size=16, num_sims=50)
    uni = dataclasses.replace(paper.BY_NAME["uniform-16-pouct"], num_sims=50)
    return [(s, seed, "resting", 2) for s in (gt, uni) for seed in (2, 3)]


def test_bench_paper_same_serially_and_on_ray(local_ray):
    jobs = tiny_paper_jobs()
    serial = run_trials(paper.run_trial, jobs, workers=1)
    on_ray = run_trials(paper.run_trial, jobs, workers=2)
    assert not serial.failed and not on_ray.failed
    a = [{k: o.value[k] for k in DETERMINISTIC} for o in serial.outcomes]
    b = [{k: o.value[k] for k in DETERMINISTIC} for o in on_ray.outcomes]
    assert a == b
    assert len({x["length_m"] for x in a}) > 1, "the trials must differ from each other"


# --- sweeps: the file ---------------------------------------------------------------------------

MISSIONS = Path(__file__).resolve().parent.parent / "missions"


def write(tmp_path: Path, text: str, name: str = "s.yaml") -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


def test_range_grammar_is_parsed_not_evaluated():
    assert parse_values("range(0, 3)") == [0, 1, 2]
    assert parse_values(" range( 2 ,11, 4 ) ") == [2, 6, 10]
    assert parse_values("range(3, 0, -1)") == [3, 2, 1]
    assert parse_values([200, 1000]) == [200, 1000] and parse_values(7) == [7]
    assert parse_values("__import__('os')") == ["__import__('os')"]  # a plain string value
    for bad in ("range(0, x)", "range(0, 3); 1", "range(0)", "range(1, 1)", "range(0, 5, 0)"):
        with pytest.raises(ValueError, match="range"):
            parse_values(bad)
    with pytest.raises(ValueError, match="quote it"):  # {seed: range(0, 3)} splits at the comma
        parse_values("range(0")
    with pytest.raises(ValueError, match="at least one"):
        parse_values([])


def test_mission_paths_checked_against_the_schema():
    assert check_mission_path(parse_path("search.planner.num_sims")) is None
    assert check_mission_path(parse_path("targets[0].prior")) is None
    assert check_mission_path(parse_path("targets[0].prior.name")) is None
    assert check_mission_path(parse_path("robot.params.anything.below")) is None  # plugin's
    assert check_mission_path(parse_path("seed")) is None
    assert "did you mean 'planner'" in check_mission_path(parse_path("search.planer.num_sims"))
    assert "did you mean 'num_sims'" in check_mission_path(parse_path("search.planner.num_sim"))
    assert "index it" in check_mission_path(parse_path("targets.prior"))
    assert "has no key" in check_mission_path(parse_path("seed.x"))
    with pytest.raises(ValueError, match="key path"):
        parse_path("search..planner")


def test_sweep_errors_name_line_and_fix(tmp_path):
    path = write(
        tmp_path,
        f"mission: {MISSIONS / 'tables.yaml'}\n"
        "grid:\n"
        "  search.planer.num_sims: [200, 1000]\n"
        "  seed: range(0, x)\n"
        "outptu: x.csv\n",
    )
    with pytest.raises(SweepError) as info:
        load_sweep(path)
    errors = info.value.errors
    assert len(errors) == 3
    assert errors[0].startswith("s.yaml:3: grid.search.planer.num_sims: unknown key 'planer'")
    assert "did you mean 'planner'" in errors[0]
    assert errors[1].startswith("s.yaml:4: grid.seed: expected range(start, stop)")
    assert errors[2].startswith("s.yaml:5: outptu: unknown key; did you mean 'output'?")


def test_bad_cell_values_are_refused_before_running(tmp_path):
    path = write(
        tmp_path,
        f"mission: {MISSIONS / 'tables.yaml'}\ngrid:\n  search.planner.num_sims: [200, 0]\n",
    )
    with pytest.raises(SweepError) as info:
        load_sweep(path)
    (error,) = info.value.errors
    assert "num_sims': 0" in error and "search.planner.num_sims: expected a number >= 1" in error
    path = write(
        tmp_path, f"mission: {MISSIONS / 'tables.yaml'}\ngrid:\n  targets[5].prior: [uniform]\n"
    )
    with pytest.raises(SweepError, match=r"targets\[5\].prior: index \[5\] is out of range"):
        load_sweep(path)
    path = write(tmp_path, "bench: paper\ngrid:\n  num_sim: [1]\n  octree_size: [12]\n")
    with pytest.raises(SweepError) as info:
        load_sweep(path)
    assert "did you mean 'num_sims'" in info.value.errors[0]
    assert "power of 2" in info.value.errors[1]


def test_grid_points_seeds_expand_to_cells_with_stable_keys(tmp_path):
    path = write(
        tmp_path,
        f"mission: {MISSIONS / 'tables.yaml'}\n"
        "grid:\n"
        "  search.planner.num_sims: [200, 1000]\n"
        "  targets[0].prior: [uniform, occupancy]\n"
        "points:\n"
        # in a {flow mapping} a key with [ ] is quoted
        '  - {search.planner.num_sims: 4000, "targets[0].prior": groundtruth}\n'
        "  - search.planner.num_sims: 200\n"  # also in the grid
        "    targets[0].prior: uniform\n"
        "seeds: range(0, 3)\n"
        "fixed: {budget.steps: 3, world: kitchen}\n",
    )
    sweep = load_sweep(path)
    assert len(sweep.cells) == (4 + 1) * 3  # the duplicate point is run once
    assert sweep.columns == [
        "search.planner.num_sims", "targets[0].prior", "budget.steps", "world", "seed",
    ]  # fmt: skip
    first = sweep.cells[0]
    assert first.config["search"]["planner"]["num_sims"] == 200
    assert first.config["targets"][0]["prior"] == "uniform"
    assert first.config["robot"]["params"]["world"] == "kitchen"
    assert first.config["budget"]["steps"] == 3 and first.config["seed"] == 0
    assert len({c.key for c in sweep.cells}) == len(sweep.cells)
    assert [c.key for c in load_sweep(path).cells] == [c.key for c in sweep.cells]  # stable
    # a key is what the cell runs, not how the sweep wrote it
    other = write(
        tmp_path,
        f"mission: {MISSIONS / 'tables.yaml'}\n"
        "grid: {seed: [0], search.planner.num_sims: [200]}\n"
        'fixed: {"targets[0].prior": uniform, budget.steps: 3, robot.params.world: kitchen}\n',
        "other.yaml",
    )
    assert load_sweep(other).cells[0].key == first.key
    assert sweep.output == tmp_path / "s.csv"


# --- sweeps: running, resuming, failures --------------------------------------------------------

TINY_PAPER = (
    "bench: paper\n"
    "grid:\n"
    "  prior: [groundtruth, uniform]\n"
    "seeds: range(0, 2)\n"
    "fixed: {num_sims: 50, max_steps: 2, octree_size: 16}\n"
)
SAME = ("success", "steps", "found", "length_m")


def by_key(rows: dict) -> dict:
    return {k: {f: r[f] for f in ("status", *SAME)} for k, r in rows.items()}


def test_sweep_on_ray_equals_serial(local_ray, tmp_path):
    sweep = load_sweep(write(tmp_path, TINY_PAPER))
    serial = run_sweep(sweep, workers=1, output=tmp_path / "serial.csv")
    on_ray = run_sweep(sweep, workers=2, output=tmp_path / "ray.csv")
    assert serial.ran == on_ray.ran == 4 and not serial.failed and not on_ray.failed
    assert on_ray.execution["mode"] == "ray-local" and on_ray.execution["trials_at_once"] == 2
    a, b = by_key(serial.results.rows), by_key(on_ray.results.rows)
    assert a == b and set(a) == {c.key for c in sweep.cells}
    assert len({r["length_m"] for r in a.values()}) > 1
    # the file read back holds the same rows (and where they ran)
    again = ResultsFile(tmp_path / "ray.csv", columns(sweep))
    assert by_key(again.rows) == b
    assert {r["trials_at_once"] for r in again.rows.values()} == {"2"}


def fake_cell(calls: list, stop_at: int | None = None, fail_key: str | None = None):
    def run(kind, config, base_dir):
        calls.append(config["seed"])
        if stop_at is not None and len(calls) == stop_at:
            raise KeyboardInterrupt
        if fail_key is not None and config["prior"] == fail_key:
            raise RuntimeError(f"prior {fail_key} broke")
        return {"success": config["seed"] % 2 == 0, "steps": 1, "found": 0, "length_m": 1.0,
                "planning_s": 0.1, "total_s": float(config["seed"])}  # fmt: skip

    return run


def test_interrupted_sweep_resumes_skipping_finished_cells(tmp_path, monkeypatch):
    sweep = load_sweep(write(tmp_path, TINY_PAPER))
    out = tmp_path / "r.csv"
    calls: list = []
    monkeypatch.setattr(sweep_run, "run_cell", fake_cell(calls, stop_at=3))
    first = run_sweep(sweep, output=out)
    assert first.interrupted and first.ran == 2
    assert len(ResultsFile(out, columns(sweep)).done()) == 2
    calls.clear()
    starts = []
    monkeypatch.setattr(sweep_run, "run_cell", fake_cell(calls))
    second = run_sweep(sweep, output=out, on_start=lambda s, t: starts.append((s, t)))
    assert starts == [(2, 2)] and second.skipped == 2 and second.ran == 2
    assert calls == [c.config["seed"] for c in sweep.cells[2:]], "only the unfinished cells ran"
    rows = ResultsFile(out, columns(sweep)).rows
    assert set(rows) == {c.key for c in sweep.cells} and all(
        r["status"] == "ok" for r in rows.values()
    )
    calls.clear()
    assert run_sweep(sweep, output=out).ran == 0 and calls == []


def test_a_cut_last_line_is_rerun_not_merged(tmp_path, monkeypatch):
    sweep = load_sweep(write(tmp_path, TINY_PAPER))
    out = tmp_path / "r.csv"
    monkeypatch.setattr(sweep_run, "run_cell", fake_cell([]))
    run_sweep(sweep, output=out)
    text = out.read_text()
    out.write_text(text[: text.rindex("\n", 0, len(text) - 1) + 12])  # a crash mid-write
    results = ResultsFile(out, columns(sweep))
    assert results.skipped_lines == 1 and len(results.done()) == 3
    again = run_sweep(sweep, output=out)
    assert again.ran == 1
    assert len(ResultsFile(out, columns(sweep)).done()) == 4


def test_a_cell_that_raises_is_retried_once_and_reported(tmp_path, monkeypatch):
    sweep = load_sweep(write(tmp_path, TINY_PAPER))
    out = tmp_path / "r.csv"
    calls: list = []
    monkeypatch.setattr(sweep_run, "run_cell", fake_cell(calls, fail_key="uniform"))
    run = run_sweep(sweep, output=out)
    assert len(calls) == 2 + 2 * 2  # each failing cell twice
    assert [e for _, e in run.failed] == ["RuntimeError: prior uniform broke"] * 2
    rows = ResultsFile(out, columns(sweep)).rows
    bad = [r for r in rows.values() if r["status"] == "error"]
    assert len(bad) == 2 and all(r["attempts"] == "2" and "broke" in r["error"] for r in bad)
    (gt, uni) = summarise(sweep, rows)
    assert (gt.trials, gt.failed, uni.trials, uni.failed) == (2, 0, 0, 2)
    # a later run retries the failed cells only
    calls.clear()
    monkeypatch.setattr(sweep_run, "run_cell", fake_cell(calls))
    assert run_sweep(sweep, output=out).ran == 2 and len(calls) == 2


def test_foreign_results_file_is_refused(tmp_path):
    sweep = load_sweep(write(tmp_path, TINY_PAPER))
    out = tmp_path / "other.csv"
    out.write_text("a,b\n1,2\n")
    with pytest.raises(ValueError, match="written by another sweep"):
        ResultsFile(out, columns(sweep))


# --- sweeps: the summary ------------------------------------------------------------------------


@pytest.mark.parametrize("k,n", [(0, 10), (3, 10), (10, 10), (1, 1), (17, 20)])
def test_wilson_interval_solves_its_defining_equation(k, n):
    lo, hi = wilson(k, n)
    p, z = k / n, 1.959963984540054
    assert 0 <= lo <= p <= hi <= 1
    for bound in (lo, hi):  # the score interval's ends: |p - b| = z sqrt(b (1 - b) / n)
        assert (p - bound) ** 2 == pytest.approx(z * z * bound * (1 - bound) / n, abs=1e-12)
    assert all(math.isnan(b) for b in wilson(0, 0))  # nothing to say without trials


def test_t_interval_matches_scipy():
    from scipy import stats

    values = [3.0, 5.5, 4.25, 9.0, 6.5]
    m, lo, hi = t_interval(values)
    ref = stats.t.interval(0.95, len(values) - 1, loc=stats.tmean(values), scale=stats.sem(values))
    assert m == pytest.approx(5.65) and (lo, hi) == pytest.approx(ref)
    assert t_interval([2.0])[0] == 2.0 and math.isnan(t_interval([2.0])[1])
    assert t_interval([0.1, 0.2, 30.0])[1] == 0.0  # a time interval does not go below 0


def test_sweep_command_end_to_end(tmp_path, monkeypatch, capsys):
    from genmos import cli

    path = write(tmp_path, TINY_PAPER)
    monkeypatch.setattr(sweep_run, "run_cell", fake_cell([]))
    monkeypatch.setenv("COLUMNS", "200")  # rich: one table row a line
    assert cli.main(["sweep", str(path)]) == 0
    assert (tmp_path / "s.csv").exists() and (tmp_path / "s.png").stat().st_size > 1000
    out = capsys.readouterr().out
    assert "prior=groundtruth" in out and "prior=uniform" in out and "4 of 4 trials" in out
    assert cli.main(["sweep", str(path)]) == 0
    assert "resuming: 4 cells already done, 0 to run" in capsys.readouterr().out
    bad = write(tmp_path, "bench: paper\ngrid: {num_sim: [1]}\n", "bad.yaml")
    assert cli.main(["sweep", str(bad)]) == 2
    assert "did you mean 'num_sims'" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        cli.main(["sweep", str(path), "--workers", "0"])


@pytest.mark.slow
def test_mission_sweep_same_serially_and_on_ray(local_ray, tmp_path):
    path = write(
        tmp_path,
        f"mission: {MISSIONS / 'tables.yaml'}\n"
        "grid:\n"
        "  targets[0].prior: [occupancy]\n"
        "fixed: {budget.steps: 2, search.planner.num_sims: 50}\n",
    )
    sweep = load_sweep(path)
    serial = run_sweep(sweep, workers=1, output=tmp_path / "serial.csv")
    on_ray = run_sweep(sweep, workers=2, output=tmp_path / "ray.csv")
    assert not serial.failed and not on_ray.failed, (serial.failed, on_ray.failed)
    a, b = serial.results.rows, on_ray.results.rows
    fields = ("mission_status", "steps", "found", "length_m")
    assert {k: [r[f] for f in fields] for k, r in a.items()} == {
        k: [r[f] for f in fields] for k, r in b.items()
    }
    (row,) = a.values()
    assert row["status"] == "ok" and row["steps"] == "2" and float(row["length_m"]) > 0
    (summary,) = summarise(sweep, a)
    assert summary.trials == 1 and summary.failed == 0


@pytest.mark.parametrize(
    "address,message", [("10.0.0.5", "expected HOST:PORT"), ("127.0.0.1:1", "nothing answers")]
)
def test_unreachable_cluster_is_a_clear_error(address, message):
    # checked before Ray is asked (it would retry for minutes), so no Ray instance is needed
    from genmos.bench.executor import _check_reachable

    with pytest.raises(SystemExit, match=message):
        _check_reachable(address, timeout_s=1.0)


@pytest.mark.parametrize("name", ["tables-planner", "paper-sims"])
def test_shipped_sweeps_validate(name):
    sweep = load_sweep(Path(__file__).resolve().parent.parent / "sweeps" / f"{name}.yaml")
    assert len(sweep.cells) == {"tables-planner": 40, "paper-sims": 160}[name]


def test_a_huge_sweep_is_refused_before_expanding(tmp_path):
    with pytest.raises(ValueError, match="at most 100,000"):
        parse_values("range(0, 1000000000)")
    path = write(
        tmp_path, "bench: paper\ngrid:\n  num_sims: range(1, 1001)\nseeds: range(0, 1000)\n"
    )
    with pytest.raises(SweepError, match="1,000,000 cells; at most 100,000"):
        load_sweep(path)


def test_execution_report_says_how_trials_ran():
    from rich.console import Console

    console = Console(record=True, width=200)
    r = run_trials(fails_on, [(0, 1), (1, 1)])
    assert print_execution(r.execution(), console) is True  # a failure
    text = console.export_text()
    assert "1 at once" in text and "failed [1, 1] after 2 attempt(s): ValueError" in text
    crowded = {**r.execution(), "mode": "ray-local", "trials_at_once": 8, "failed": []}
    crowded["machine_cpus"] = 2
    assert print_execution(crowded, console) is False
    text = console.export_text()
    assert "8 trials at once on 2 CPUs" in text and "one trial per core" in text


def test_finish_bench_writes_the_json_and_gives_the_exit_status(tmp_path):
    import json

    from rich.console import Console

    console = Console(record=True, width=200)
    failed = {"rows": [1], "execution": run_trials(fails_on, [(1, 1)]).execution()}
    path = tmp_path / "out.json"
    assert finish_bench(failed, str(path), console) == 1
    assert json.loads(path.read_text()) == json.loads(json.dumps(failed))
    assert f"wrote {path}" in console.export_text()
    ok = {"rows": [], "execution": run_trials(fails_on, [(0, 1)]).execution()}
    assert finish_bench(ok, None, console) == 0


def test_unreadable_sweep_files_are_clear_errors(tmp_path):
    (tmp_path / "latin1.yaml").write_bytes("bench: paper\n# caf\xe9\n".encode("latin-1"))
    (tmp_path / "twice.yaml").write_text("bench: paper\nbench: hier\ngrid: {seed: [0]}\n")
    for name in ("latin1.yaml", "twice.yaml", "missing.yaml"):
        with pytest.raises(SweepError) as info:
            load_sweep(tmp_path / name)
        assert info.value.errors and "Traceback" not in str(info.value)


@pytest.mark.slow
def test_bench_hier_same_serially_and_on_ray(local_ray):
    from genmos.bench import hier

    jobs = [(seed, 2) for seed in (0, 1)]
    serial = run_trials(hier.run_trial, jobs, workers=1)
    on_ray = run_trials(hier.run_trial, jobs, workers=2)
    assert not serial.failed and not on_ray.failed, (serial.failed, on_ray.failed)
    fields = ("success", "steps", "length_m", "spot", "local_searches")
    a = [{k: o.value[k] for k in fields} for o in serial.outcomes]
    b = [{k: o.value[k] for k in fields} for o in on_ray.outcomes]
    assert a == b and a[0]["spot"] != a[1]["spot"]
