"""The kernel warm-up compiles every signature a search uses, before the search starts."""

import json
import subprocess
import sys

SCRIPT = """
import json
from genmos.local3d import warmup
warmup.warm_up()
again = warmup.warm_up()
before = {k: list(map(str, v.signatures)) for k, v in warmup.kernels().items()}
from genmos.bench import hier, paper
paper.run_trial(paper.BY_NAME["occupancy-32-pouct"], 3, max_steps=2)
hier.run_trial(101, max_steps=3)
after = {k: list(map(str, v.signatures)) for k, v in warmup.kernels().items()}
print(json.dumps({"again": again, "before": before, "after": after}))
"""


def test_a_search_after_the_warm_up_compiles_nothing_new():
    out = subprocess.run(
        [sys.executable, "-c", SCRIPT], capture_output=True, text=True, timeout=600, check=True
    )
    result = json.loads(out.stdout.strip().splitlines()[-1])
    assert result["again"] == 0.0  # once per process
    assert all(result["before"].values()), f"a kernel was not compiled: {result['before']}"
    assert result["after"] == result["before"]


def test_ctrl_c_during_the_warm_up_ends_the_run_before_any_plugin_exists(monkeypatch):
    from mission_fakes import ScriptedDriver, fake_mission, fake_registry

    from genmos.local3d import warmup
    from genmos.mission.runner import run_mission

    def interrupted(force: bool = False) -> float:
        raise KeyboardInterrupt

    monkeypatch.setattr(warmup, "warm_up", interrupted)
    registry = fake_registry()
    result = run_mission(fake_mission("warm-up"), registry=registry)  # genmos's own agent
    assert result.interrupted and result.status == "failed"
    assert "interrupted (Ctrl-C) before the start" in result.message
    assert ScriptedDriver.instances == []  # no robot was created, so none is left held
