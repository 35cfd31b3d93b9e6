"""A sweep's summary: success and time per setting, with 95% confidence intervals, as a table
and a plot.

A setting is a cell's parameters but its seed (those that vary across the sweep name it). Success is a proportion over the setting's
seeds: its interval is Wilson's score interval (right at 0% and 100% and for few trials, where
the normal approximation is not). Time is the mean of ``total_s`` (the search's system time)
over the setting's successful and unsuccessful trials alike, with Student's t interval.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

from genmos.sweep.spec import Sweep

Z95 = 1.959963984540054


def wilson(successes: int, n: int, z: float = Z95) -> tuple[float, float]:
    """Wilson's score interval for a proportion; (nan, nan) without trials."""
    if n == 0:
        return (math.nan, math.nan)
    p = successes / n
    denom = 1 + z * z / n
    centre = (p + z * z / (2 * n)) / denom
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / denom
    lo = 0.0 if successes == 0 else max(0.0, centre - half)  # exact ends at 0% and 100%
    hi = 1.0 if successes == n else min(1.0, centre + half)
    return (lo, hi)


def t_interval(values: list[float], level: float = 0.95) -> tuple[float, float, float]:
    """(mean, low, high) with Student's t interval of a mean of times (the low bound clipped at
    0); the bounds are nan for fewer than 2 values."""
    n = len(values)
    if n == 0:
        return (math.nan, math.nan, math.nan)
    m = sum(values) / n
    if n < 2:
        return (m, math.nan, math.nan)
    from scipy.stats import t

    sd = math.sqrt(sum((v - m) ** 2 for v in values) / (n - 1))
    half = float(t.ppf(0.5 + level / 2, n - 1)) * sd / math.sqrt(n)
    return (m, max(0.0, m - half), m + half)  # times are >= 0


@dataclass
class SettingSummary:
    setting: str
    trials: int  # cells with a result
    failed: int  # cells that raised (no result)
    successes: int
    success_ci: tuple[float, float]
    time: tuple[float, float, float]  # mean, low, high of total_s

    @property
    def success_rate(self) -> float:
        return self.successes / self.trials if self.trials else math.nan


def summarise(sweep: Sweep, rows: dict[str, dict]) -> list[SettingSummary]:
    """One summary per setting, in the sweep's order, from the results file's rows (by key)."""
    groups: dict[str, list[dict | None]] = {}
    varying = [
        c
        for c in sweep.columns
        if c != "seed" and len({repr(cell.params.get(c)) for cell in sweep.cells}) > 1
    ]
    for cell in sweep.cells:
        label = ", ".join(f"{c}={cell.params[c]}" for c in varying if c in cell.params)
        groups.setdefault(label or "(all cells)", []).append(rows.get(cell.key))
    out = []
    for setting, found in groups.items():
        ok = [r for r in found if r is not None and r["status"] == "ok"]
        failed = sum(1 for r in found if r is not None and r["status"] != "ok")
        wins = sum(1 for r in ok if r["success"] in ("True", "true", "1"))
        times = [float(r["total_s"]) for r in ok if r["total_s"] not in ("", None)]
        out.append(
            SettingSummary(setting, len(ok), failed, wins, wilson(wins, len(ok)), t_interval(times))
        )
    return out


def _fmt(x: float, spec: str) -> str:
    return "-" if math.isnan(x) else format(x, spec)


def _span(lo: float, hi: float, spec: str) -> str:
    return "-" if math.isnan(lo) else f"{format(lo, spec)}-{format(hi, spec)}"


def print_summary(summaries: list[SettingSummary], console, title: str = "sweep") -> None:
    from rich.table import Table

    t = Table(title=f"{title}: success and time per setting (95% intervals)")
    for col in ("setting", "trials", "failed", "success", "success 95%", "time s", "time 95%"):
        t.add_column(col, justify="left" if col == "setting" else "right", overflow="fold")
    for s in summaries:
        lo, hi = s.success_ci
        m, tlo, thi = s.time
        t.add_row(
            s.setting,
            str(s.trials),
            str(s.failed),
            _fmt(s.success_rate, ".0%"),
            _span(lo, hi, ".0%"),
            _fmt(m, ".1f"),
            _span(tlo, thi, ".1f"),
        )
    console.print(t)


def plot_summary(summaries: list[SettingSummary], path: Path, title: str = "sweep") -> Path:
    """Success rate and mean time per setting with their intervals, side by side (PNG)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    names = [s.setting for s in summaries]
    y = np.arange(len(names))
    rate = np.array([s.success_rate for s in summaries])
    ci = np.array([s.success_ci for s in summaries])
    tm = np.array([s.time for s in summaries])
    height = max(2.5, 0.45 * len(names) + 1.2)
    fig, (a, b) = plt.subplots(1, 2, figsize=(11, height), sharey=True)
    a.errorbar(rate, y, xerr=np.nan_to_num([rate - ci[:, 0], ci[:, 1] - rate]), fmt="o", capsize=3)
    a.set_xlim(-0.05, 1.05)
    a.set_xlabel("success rate (Wilson 95%)")
    a.set_yticks(y, names)
    a.invert_yaxis()
    b.errorbar(
        tm[:, 0],
        y,
        xerr=np.nan_to_num([tm[:, 0] - tm[:, 1], tm[:, 2] - tm[:, 0]]),
        fmt="o",
        capsize=3,
        color="tab:orange",
    )
    b.set_xlabel("search time s (mean, t 95%)")
    for ax in (a, b):
        ax.grid(alpha=0.3)
    fig.suptitle(title)
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
