"""``genmos bench hier``'s per-spot table and ``--seed`` ranges."""

from __future__ import annotations

import pytest

from genmos.bench.hier import per_spot, spots
from genmos.cli import build_parser


def test_per_spot_counts_trials_successes_and_mean_time_in_spot_order():
    names = [n for n, _ in spots()]
    results = [
        {"spot": names[2], "success": True, "total_s": 40.0},
        {"spot": names[0], "success": False, "total_s": 180.0},
        {"spot": names[2], "success": False, "total_s": 100.0},
    ]
    assert per_spot(results) == [
        {"spot": names[0], "trials": 1, "successes": 0, "mean_s": 180.0},
        {"spot": names[2], "trials": 2, "successes": 1, "mean_s": 70.0},
    ]


@pytest.mark.parametrize(
    "text,seed,count", [("100", 100, None), ("100-119", 100, 20), ("7-7", 7, 1)]
)
def test_seed_takes_a_base_or_an_inclusive_range(text, seed, count):
    args = build_parser().parse_args(["bench", "hier", "--seed", text])
    assert args.seed == (seed, count)


@pytest.mark.parametrize("text", ["x", "10-2", "1-b"])
def test_a_bad_seed_range_is_a_clear_error(text, capsys):
    with pytest.raises(SystemExit):
        build_parser().parse_args(["bench", "hier", "--seed", text])
    assert "seed" in capsys.readouterr().err


def recorded_configs(monkeypatch) -> list:
    """The configurations bench hier's trials build their searches with, as they are made."""
    from genmos.bench import hier

    made = []

    class Recording(hier.HierarchicalSearch):
        def __init__(self, cfg, *args, **kwargs):
            made.append(cfg)
            super().__init__(cfg, *args, **kwargs)

    monkeypatch.setattr(hier, "HierarchicalSearch", Recording)
    return made


def test_the_lobby_trials_take_belief_looks_and_the_borrowed_configuration_none(monkeypatch):
    from dataclasses import replace

    from genmos.bench import hier, paper

    made = recorded_configs(monkeypatch)
    monkeypatch.setattr(hier, "BELIEF_LOOKS", 2)  # today 0: the plumbing is what is tested
    hier.run_trial(0, max_steps=0)
    assert [c.local.view_graph.belief_looks for c in made] == [2]
    # bench floor and bench global borrow config(seed): their local searches are unchanged
    assert hier.config(0).local.view_graph.belief_looks == 0
    plain, looks = hier.config(0), hier.config(0, 2)
    assert looks.local.view_graph == plain.local.view_graph.model_copy(update={"belief_looks": 2})
    assert replace(looks, local=replace(looks.local, view_graph=plain.local.view_graph)) == plain
    setting = paper.BY_NAME["occupancy-32-pouct"]
    assert paper.agent_config(setting, {"t": (1.0, 1.0, 0.06)}, 1).view_graph.belief_looks == 0


def test_the_lobby_trials_take_their_view_headings_and_the_borrowed_configuration_8(monkeypatch):
    from genmos.bench import hier

    made = recorded_configs(monkeypatch)
    hier.run_trial(0, max_steps=0)
    lobby = hier.VIEW_HEADINGS
    monkeypatch.setattr(hier, "VIEW_HEADINGS", 12)  # the plumbing is what is tested
    hier.run_trial(0, max_steps=0)
    assert [c.local.view_graph.headings for c in made] == [lobby, 12]
    plain, sixteen = hier.config(0), hier.config(0, headings=16)
    assert plain.local.view_graph.headings == 8  # bench floor and global borrow config(seed)
    assert sixteen.local.view_graph == plain.local.view_graph.model_copy(update={"headings": 16})
