"""The report folder of a run: ``report.json`` and the pictures.

``report.json``::

    {"status": "success" | "partial" | "failed", "message": "...",
     "found": [{"id": .., "position": [x, y, z], "time_s": .., "error_m": ..}],
     "path_length_m": .., "planning_s": .., "total_s": .., "steps": ..,
     "targets": [{"id": .., "found": bool, "position": [..] | null, "time_s": .. | null,
                  "error_m": .., "truth": [..], "belief_peak": {"position": [..], "prob": ..}}],
     "failed_moves": [{"step": .., "action_id": .., "status": .., "reason": .., "elapsed_s": ..}],
     "mission": {"name": .., "file": path | null, "sha256": hex | null, "seed": ..},
     "versions": {"genmos": .., "robot": {plugin, distribution, version}, "detector": {..}}}

``error_m`` is there when the driver knows the ground truth (``driver.ground_truth()``);
``time_s`` is the search time (the budget's clock) when the target was declared found;
``total_s`` is planning + belief updates + observing + robot moves, as the paper counts it.

``report.json`` is written first and atomically; the pictures follow (see :func:`write_report`).

Pictures (matplotlib, Agg backend, written only when there is an agent to draw):
``belief_map.png`` (the 3D belief of each target summed over height, with the camera path, the
view graph when the agent exposes ``view_graph_positions()``, found and true positions) and
``belief_slices.png`` (horizontal slices of each target's 3D belief around its peak).
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from genmos.fileio import atomic_write_text
from genmos.mission.runner import MissionResult


def report_dict(result: MissionResult) -> dict[str, Any]:
    found = []
    for oid, f in sorted(
        result.found.items(), key=lambda kv: result.stats.found_at.get(kv[0], math.inf)
    ):
        entry = {
            "id": oid,
            "position": [round(float(v), 4) for v in f.position],
            "time_s": round(float(result.stats.found_at.get(oid, f.time_s)), 4),
        }
        if result.ground_truth and oid in result.ground_truth:
            entry["error_m"] = round(
                float(np.linalg.norm(np.asarray(f.position) - result.ground_truth[oid])), 4
            )
        found.append(entry)
    s = result.stats
    return {
        "status": result.status,
        "message": result.message,
        "found": found,
        "path_length_m": round(s.path_length_m, 4),
        "planning_s": round(s.planning_s, 4),
        "total_s": round(s.used_s, 4),
        "steps": s.steps,
        "targets": target_results(result, found),
        "failed_moves": list(result.trace.failed_moves) if result.trace is not None else [],
        "mission": mission_source(result),
        "versions": dict(result.versions),
    }


def target_results(result: MissionResult, found: list[dict]) -> list[dict[str, Any]]:
    """Every target of the mission: found or not, where and when, its truth and belief peak."""
    by_id = {f["id"]: f for f in found}
    out = []
    for t in result.mission.targets:
        f = by_id.get(t.id, {})
        entry: dict[str, Any] = {
            "id": t.id,
            "found": t.id in by_id,
            "position": f.get("position"),
            "time_s": f.get("time_s"),
        }
        if "error_m" in f:
            entry["error_m"] = f["error_m"]
        if result.ground_truth and t.id in result.ground_truth:
            entry["truth"] = [round(float(v), 4) for v in result.ground_truth[t.id]]
        b = result.stats.beliefs.get(t.id)
        if b is not None:
            entry["belief_peak"] = {
                "position": [round(float(v), 4) for v in b.peak_position],
                "prob": round(float(b.peak_prob), 6),
            }
        out.append(entry)
    return out


def mission_source(result: MissionResult) -> dict[str, Any]:
    """The mission's name and seed, and its file with the file's sha256 (what was run, exactly)."""
    import hashlib

    path = result.mission_file
    digest = None
    if path is not None:
        try:
            digest = hashlib.sha256(Path(path).read_bytes()).hexdigest()
        except OSError:
            digest = None
    return {
        "name": result.mission.name,
        "file": None if path is None else str(path),
        "sha256": digest,
        "seed": result.mission.seed if result.seed is None else result.seed,
    }


def write_report(
    result: MissionResult, out_dir: str | Path, *, draw: Callable[[], bool] | None = None
) -> list[Path]:
    """Write the report folder; returns the files written.

    ``report.json`` comes first, atomically (:func:`genmos.fileio.atomic_write_text`), so that
    nothing that happens while the pictures are drawn can lose it; it is rewritten (atomically
    too) only to add notes about pictures. A picture is drawn while ``draw()`` is true (the
    caller's "no stop requested since"); pictures that cannot be drawn (no agent, an agent
    without 3D beliefs) are skipped, never failing the report. A KeyboardInterrupt while a
    picture is drawn is noted in the report, then re-raised."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    data = report_dict(result)
    path = out / "report.json"
    atomic_write_text(path, json.dumps(data, indent=2) + "\n")
    written = [path]
    pictures: list[tuple[str, Any]] = [
        ("belief_map.png", plot_belief_map),
        ("belief_slices.png", plot_belief_slices),
    ]
    notes = []
    interrupted = None
    if result.agent is not None:
        for name, plot in pictures:
            if interrupted is not None or (draw is not None and not draw()):
                notes.append(f"{name} not drawn: the run was stopped")
                continue
            try:
                if plot(result, out / name):
                    written.append(out / name)
            except KeyboardInterrupt as exc:
                interrupted = exc
                notes.append(f"{name} not drawn: interrupted")
            except Exception as exc:  # a picture is a convenience: note it, keep the report
                notes.append(f"{name} not drawn: {type(exc).__name__}: {exc}")
    if notes:
        data["notes"] = notes
        atomic_write_text(path, json.dumps(data, indent=2) + "\n")
    if interrupted is not None:
        raise interrupted
    return written


# --- pictures -----------------------------------------------------------------------------------


def _figure(n_panels: int, per_row: int = 3, size: float = 4.0):
    import matplotlib

    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt

    cols = min(n_panels, per_row)
    rows = math.ceil(n_panels / cols)
    fig, axes = plt.subplots(rows, cols, figsize=(size * cols, size * rows), squeeze=False)
    for ax in axes.ravel()[n_panels:]:
        ax.set_visible(False)
    return plt, fig, axes.ravel()


def _beliefs(agent, targets: list[str], level: int = 0) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    out = {}
    for oid in targets:
        try:
            centres, probs = agent.object_belief(oid, level)
        except (KeyError, NotImplementedError, AttributeError):
            continue
        centres = np.asarray(centres, dtype=float).reshape(-1, 3)
        probs = np.asarray(probs, dtype=float).reshape(-1)
        if len(centres) and len(centres) == len(probs):
            out[oid] = (centres, probs)
    return out


def _spacing(values: np.ndarray) -> float:
    u = np.unique(np.round(values, 6))
    d = np.diff(u)
    d = d[d > 1e-9]
    return float(d.min()) if d.size else 0.1


def _grid2d(centres: np.ndarray, probs: np.ndarray):
    """Sum over height: (image [y, x], extent) on the voxel spacing of the centres."""
    vx, vy = _spacing(centres[:, 0]), _spacing(centres[:, 1])
    x0, y0 = centres[:, 0].min() - vx / 2, centres[:, 1].min() - vy / 2
    ix = np.floor((centres[:, 0] - x0) / vx).astype(int)
    iy = np.floor((centres[:, 1] - y0) / vy).astype(int)
    img = np.zeros((iy.max() + 1, ix.max() + 1))
    np.add.at(img, (iy, ix), probs)
    return img, (x0, x0 + img.shape[1] * vx, y0, y0 + img.shape[0] * vy)


def plot_belief_map(result: MissionResult, path: Path) -> bool:
    targets = [t.id for t in result.mission.targets]
    beliefs = _beliefs(result.agent, targets)
    if not beliefs:
        return False
    plt, fig, axes = _figure(len(beliefs))
    path_xy = np.asarray(result.stats.path, dtype=float).reshape(-1, 3)
    graph = None
    if callable(getattr(result.agent, "view_graph_positions", None)):
        try:
            graph = np.asarray(result.agent.view_graph_positions(), dtype=float).reshape(-1, 3)
        except Exception:
            graph = None
    for ax, (oid, (centres, probs)) in zip(axes, beliefs.items()):
        img, extent = _grid2d(centres, probs)
        im = ax.imshow(img, origin="lower", extent=extent, cmap="viridis", interpolation="nearest")
        fig.colorbar(im, ax=ax, fraction=0.046, pad=0.04, label="P (column)")
        if graph is not None and len(graph):
            ax.scatter(
                graph[:, 0],
                graph[:, 1],
                s=60,
                facecolors="none",
                edgecolors="white",
                linewidths=1.5,
                zorder=3,
                label="view graph",
            )
        if len(path_xy):
            ax.plot(
                path_xy[:, 0], path_xy[:, 1], "-o", c="orange", ms=3, lw=1.2, label="camera path"
            )
            ax.plot(*path_xy[0, :2], "s", c="orange", ms=7)
        if oid in result.found:
            ax.plot(*result.found[oid].position[:2], "*", c="red", ms=14, label="found")
        if result.ground_truth and oid in result.ground_truth:
            ax.plot(*result.ground_truth[oid][:2], "x", c="white", ms=10, mew=2, label="true")
        ax.set_title(f"{oid}: belief over height")
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
        ax.set_aspect("equal")
        ax.legend(
            loc="upper center", bbox_to_anchor=(0.5, -0.14), ncol=4, fontsize=7, frameon=False
        )
    fig.suptitle(f"{result.mission.name}: {result.status}")
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return True


def plot_belief_slices(result: MissionResult, path: Path, n_slices: int = 4) -> bool:
    targets = [t.id for t in result.mission.targets]
    beliefs = _beliefs(result.agent, targets)
    if not beliefs:
        return False
    plt, fig, axes = _figure(len(beliefs) * n_slices, per_row=n_slices, size=3.0)
    k = 0
    for oid, (centres, probs) in beliefs.items():
        vz = _spacing(centres[:, 2])
        z_index = np.round((centres[:, 2] - centres[:, 2].min()) / vz).astype(int)
        mass = np.bincount(z_index, weights=probs)
        peak = int(np.argmax(mass))
        chosen = sorted(
            {int(np.clip(peak + d, 0, len(mass) - 1)) for d in range(-(n_slices // 2), n_slices)}
        )[:n_slices]
        vmax = max(float(probs.max()), 1e-12)
        for zi in chosen:
            ax = axes[k]
            k += 1
            sel = z_index == zi
            if sel.any():
                img, extent = _grid2d(centres[sel], probs[sel])
                ax.imshow(
                    img,
                    origin="lower",
                    extent=extent,
                    cmap="magma",
                    vmin=0,
                    vmax=vmax,
                    interpolation="nearest",
                )
            z = centres[:, 2].min() + zi * vz
            ax.set_title(f"{oid}  z = {z:.2f} m", fontsize=9)
            ax.set_aspect("equal")
            ax.tick_params(labelsize=7)
        for _ in range(len(chosen), n_slices):
            axes[k].set_visible(False)
            k += 1
    fig.suptitle("3D belief slices (horizontal, around the peak)")
    fig.tight_layout()
    fig.savefig(path, dpi=80)
    plt.close(fig)
    return True
