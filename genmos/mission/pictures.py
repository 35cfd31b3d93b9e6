"""The report's pictures: a floor plan of the search, belief slices, an animated summary.

- :func:`plot_floor_plan` (``belief_map.png``): per target, the belief summed over height over
  a floor plan (obstacles from the map's points, grey by height; the scene's named boxes when the
  driver knows them), the camera path numbered by step, the view graph's nodes, the start, the
  found position and the true one.
- :func:`plot_belief_slices` (``belief_slices.png``): horizontal slices at the heights that hold
  the most belief (a hierarchical search's 3D belief over the area, not its 2D grid), each with
  its share of the mass and the map's points at that height.
- :class:`BeliefHistory`, a step observer that keeps each step's 2D belief and camera, and
  :func:`write_animation` (``search.gif``): the belief and the camera over the steps.

Everything is drawn with matplotlib's Agg backend, pictures at least 900 px wide.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from genmos.mission import agentview

CMAP = "viridis"
OBSTACLE_BAND = (0.05, 2.0)  # map points between these heights (m) are drawn as obstacles


def _plt():
    import matplotlib

    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt

    return plt


# --- geometry of a picture ------------------------------------------------------------------------


def marginal_2d(vox: agentview.Voxels, lo, hi, cell: float | None = None):
    """Sum over height on a regular xy grid over [lo, hi]: (image [y, x], extent)."""
    cell = float(cell or vox.size or 0.1)
    nx = max(int(math.ceil((hi[0] - lo[0]) / cell - 1e-9)), 1)
    ny = max(int(math.ceil((hi[1] - lo[1]) / cell - 1e-9)), 1)
    img = np.zeros((ny, nx))
    if len(vox):
        ix = np.clip(np.floor((vox.centres[:, 0] - lo[0]) / cell).astype(int), 0, nx - 1)
        iy = np.clip(np.floor((vox.centres[:, 1] - lo[1]) / cell).astype(int), 0, ny - 1)
        np.add.at(img, (iy, ix), vox.values)
    return img, (lo[0], lo[0] + nx * cell, lo[1], lo[1] + ny * cell)


def area_of(result, points: np.ndarray | None) -> tuple[np.ndarray, np.ndarray]:
    b = result.mission.area.bounds
    if b is not None:
        return np.asarray(b.min, float), np.asarray(b.max, float)
    if points is not None and len(points):
        return points.min(axis=0), points.max(axis=0)
    path = np.asarray(result.stats.path, float).reshape(-1, 3)
    if len(path):
        return path.min(axis=0) - 1, path.max(axis=0) + 1
    return np.zeros(3), np.ones(3)


def obstacle_image(points: np.ndarray | None, lo, hi, cell: float = 0.05, band=OBSTACLE_BAND):
    """The map's points in ``band`` as an RGBA floor plan: darker grey = taller."""
    nx = max(int(math.ceil((hi[0] - lo[0]) / cell)), 1)
    ny = max(int(math.ceil((hi[1] - lo[1]) / cell)), 1)
    top = np.full((ny, nx), -np.inf)
    if points is not None and len(points):
        p = np.asarray(points, float)
        p = p[(p[:, 2] > band[0]) & (p[:, 2] < band[1])]
        ix = np.floor((p[:, 0] - lo[0]) / cell).astype(int)
        iy = np.floor((p[:, 1] - lo[1]) / cell).astype(int)
        ok = (ix >= 0) & (ix < nx) & (iy >= 0) & (iy < ny)
        np.maximum.at(top, (iy[ok], ix[ok]), p[ok, 2])
    rgba = np.zeros((ny, nx, 4))
    hit = np.isfinite(top)
    shade = 0.62 - 0.4 * np.clip(top[hit] / band[1], 0, 1)
    rgba[hit, :3] = shade[:, None]
    rgba[hit, 3] = 1.0
    return rgba, (lo[0], lo[0] + nx * cell, lo[1], lo[1] + ny * cell)


def belief_rgba(img: np.ndarray, cmap: str = CMAP, vmax: float | None = None) -> np.ndarray:
    """The belief image as RGBA whose opacity grows with the probability (the floor plan shows
    through where the belief is low; where it is high the colour is solid)."""
    import matplotlib

    vmax = max(float(img.max() if vmax is None else vmax), 1e-12)
    t = np.clip(img / vmax, 0, 1)
    rgba = matplotlib.colormaps[cmap](t)
    rgba[..., 3] = np.where(t > 1e-3, 0.1 + 0.85 * t**0.6, 0.0)
    return rgba


def _colorbar(fig, ax, cmap: str, vmax: float, label: str):
    import matplotlib

    sm = matplotlib.cm.ScalarMappable(matplotlib.colors.Normalize(0, vmax), cmap)
    return fig.colorbar(sm, ax=ax, fraction=0.04, pad=0.02, label=label)


def _steps_path(result, history: BeliefHistory | None) -> tuple[np.ndarray, list[int]]:
    """Camera positions and the step each was reached at (0 = start)."""
    if history is not None and history.cameras:
        steps = [s for s, _ in history.cameras]
        return np.array([p for _, p in history.cameras]), steps
    path = np.asarray(result.stats.path, float).reshape(-1, 3)
    return path, list(range(len(path)))


def _ranges(steps: list[int]) -> str:
    """[3, 4, 6, 8, 9, 10] -> "3-4, 6, 8-10"."""
    out, run = [], [steps[0], steps[0]]
    for s in steps[1:]:
        if s == run[1] + 1:
            run[1] = s
        else:
            out.append(run)
            run = [s, s]
    out.append(run)
    text = [str(a) if a == b else f"{a}-{b}" for a, b in out]
    return ", ".join(text if len(text) <= 4 else [*text[:3], "..."])


def step_groups(path: np.ndarray, steps: list[int], near: float = 0.12) -> list[tuple[Any, str]]:
    """Steps taken at one place (within ``near`` m in xy: turning in place, a Find, a return
    visit) share one label: (position, "3-4, 6, 8")."""
    groups: list[tuple[np.ndarray, list[int]]] = []
    for p, s in zip(np.asarray(path, float), steps):
        for q, members in groups:
            if np.linalg.norm(p[:2] - q[:2]) < near:
                members.append(int(s))
                break
        else:
            groups.append((p, [int(s)]))
    return [(p, _ranges(sorted(members))) for p, members in groups]


def _label_steps(ax, path: np.ndarray, steps: list[int], max_labels: int = 45) -> None:
    groups = step_groups(path, steps)
    every = max(1, math.ceil(len(groups) / max_labels))
    for i, (p, text) in enumerate(groups):
        if i % every and i != len(groups) - 1:
            continue
        ax.annotate(
            text, p[:2], xytext=(5, 5), textcoords="offset points", fontsize=8, color="black",
            bbox={"boxstyle": "round,pad=0.15", "fc": "white", "ec": "darkorange", "lw": 0.6,
                  "alpha": 0.9},
            zorder=8,
        )  # fmt: skip


def _draw_local_boxes(ax, agent) -> bool:
    """A hierarchical search's local search regions, dashed (the active one thicker)."""
    from matplotlib.patches import Rectangle

    boxes = agentview.local_boxes(agent)
    for lo, hi, active in boxes:
        ax.add_patch(
            Rectangle(
                (lo[0], lo[1]), hi[0] - lo[0], hi[1] - lo[1], fill=False, ec="#c0008a",
                ls="--", lw=2.2 if active else 1.3, zorder=3,
            )
        )  # fmt: skip
    return bool(boxes)


def _draw_scene_boxes(ax, scene: list[tuple[str, Any, Any]] | None, skip=()) -> None:
    """The driver's named boxes (furniture), outlined, one label a name (none for ``skip``:
    the targets, whose true position has its own mark)."""
    if not scene:
        return
    from matplotlib.patches import Rectangle

    groups: dict[str, list] = {}
    for name, lo, hi in scene:
        groups.setdefault(name, []).append((np.asarray(lo, float), np.asarray(hi, float)))
        ax.add_patch(
            Rectangle(
                (lo[0], lo[1]), hi[0] - lo[0], hi[1] - lo[1], fill=False, ec="black", lw=0.7,
                zorder=2,
            )
        )  # fmt: skip
    for name, boxes in groups.items():
        lo = np.min([b[0] for b in boxes], axis=0)
        hi = np.max([b[1] for b in boxes], axis=0)
        if name in skip or np.prod(hi[:2] - lo[:2]) < 0.05:  # small objects: no label
            continue
        ax.text(
            (lo[0] + hi[0]) / 2, hi[1], f"{name} ({hi[2]:.2f} m)", ha="center", va="bottom",
            fontsize=8, zorder=7,
            bbox={"boxstyle": "round,pad=0.15", "fc": "white", "ec": "none", "alpha": 0.75},
        )  # fmt: skip


# --- the floor plan -----------------------------------------------------------------------------


def _map_and_beliefs(result):
    """The run's map points, the drawn area (lo, hi) and each target's non-empty 3D belief."""
    points = None if result.trace is None else result.trace.point_cloud
    lo, hi = area_of(result, points)
    beliefs = {t.id: agentview.belief_3d(result.agent, t.id, 0) for t in result.mission.targets}
    return points, lo, hi, {k: v for k, v in beliefs.items() if len(v)}


def plot_floor_plan(result, path: Path, history: BeliefHistory | None = None) -> bool:
    plt = _plt()
    from matplotlib.lines import Line2D

    targets = [t.id for t in result.mission.targets]
    points, lo, hi, beliefs = _map_and_beliefs(result)
    if not beliefs:
        return False
    n = len(beliefs)
    fig, axes = plt.subplots(1, n, figsize=(9.6 * n, 9.0), squeeze=False)
    floor, floor_extent = obstacle_image(points, lo, hi)
    cams, steps = _steps_path(result, history)
    nodes, _ = agentview.view_graph(result.agent)
    has_local = False
    for ax, (oid, vox) in zip(axes[0], beliefs.items()):
        ax.set_facecolor("#f4f1ea")
        ax.imshow(floor, origin="lower", extent=floor_extent, interpolation="nearest", zorder=0)
        img, extent = marginal_2d(vox, lo, hi)
        ax.imshow(
            belief_rgba(img), origin="lower", extent=extent, interpolation="nearest", zorder=1
        )
        _colorbar(fig, ax, CMAP, float(img.max()), f"P({oid} in the column)")
        _draw_scene_boxes(ax, result.scene, skip=targets)
        has_local = _draw_local_boxes(ax, result.agent)
        if len(nodes):
            ax.scatter(
                nodes[:, 0], nodes[:, 1], s=70, facecolors="none", edgecolors="#0077aa", lw=1.6,
                zorder=3,
            )  # fmt: skip
        if len(cams):
            ax.plot(cams[:, 0], cams[:, 1], "-", c="darkorange", lw=1.8, zorder=4)
            ax.scatter(cams[:, 0], cams[:, 1], s=22, c="darkorange", ec="black", lw=0.5, zorder=5)
            ax.plot(*cams[0, :2], "s", c="darkorange", mec="black", ms=11, zorder=5)
            _label_steps(ax, cams, steps)
        if oid in result.found:
            f = result.found[oid].position
            ax.plot(f[0], f[1], "*", c="red", mec="black", ms=22, zorder=8)
        if result.ground_truth and oid in result.ground_truth:
            t = result.ground_truth[oid]
            ax.plot(t[0], t[1], "X", c="white", mec="black", ms=10, mew=1.2, zorder=9)
        status = "found" if oid in result.found else "not found"
        ax.set_title(f"{oid}: belief summed over height ({status})", fontsize=13)
        ax.set_xlim(lo[0], hi[0])
        ax.set_ylim(lo[1], hi[1])
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
        ax.set_aspect("equal")
    handles = [
        Line2D([], [], ls="none", marker="s", ms=10, mfc=(0.35, 0.35, 0.35), mec="none",
               label="obstacles (map points, darker = taller)"),
        Line2D([], [], ls="none", marker="s", ms=10, mfc="none", mec="black",
               label="scene objects (height)"),
        Line2D([], [], ls="none", marker="o", ms=9, mfc="none", mec="#0077aa", mew=1.6,
               label="view graph nodes"),
        Line2D([], [], c="darkorange", marker="o", ms=5, mec="black", label="camera path (step)"),
        Line2D([], [], ls="none", marker="s", ms=10, mfc="darkorange", mec="black", label="start"),
        Line2D([], [], ls="none", marker="*", ms=15, mfc="red", mec="black", label="found at"),
        Line2D([], [], ls="none", marker="X", ms=11, mfc="white", mec="black", label="true position"),
    ]  # fmt: skip
    if has_local:
        handles.insert(
            2, Line2D([], [], c="#c0008a", ls="--", lw=2, label="local 3D search regions")
        )
    if not result.scene:
        handles.pop(1)
    fig.legend(
        handles=handles, loc="lower center", ncol=4, fontsize=10, frameon=True, facecolor="white",
        edgecolor="grey", framealpha=1.0,
    )  # fmt: skip
    s = result.stats
    fig.suptitle(
        f"{result.mission.name}: {result.status} - {s.steps} steps, {s.used_s:.1f} s search time, "
        f"path {s.path_length_m:.1f} m",
        fontsize=14,
    )
    fig.tight_layout(rect=(0, 0.07, 1, 0.97))
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return True


# --- slices -------------------------------------------------------------------------------------


def slice_heights(
    vox: agentview.Voxels, n: int = 4, min_share: float = 0.01
) -> list[tuple[float, float]]:
    """The (height, mass share) of the ``n`` voxel layers holding the most mass, low to high;
    layers under ``min_share`` are left out (the one with the most is always kept)."""
    if not len(vox):
        return []
    z = np.round(vox.centres[:, 2], 4)
    levels, inverse = np.unique(z, return_inverse=True)
    mass = np.bincount(inverse, weights=vox.values)
    share = mass / max(mass.sum(), 1e-300)
    best = [i for i in np.argsort(-share, kind="stable")[:n] if share[i] >= min_share]
    best = best or [int(np.argmax(share))]
    return [(float(levels[i]), float(share[i])) for i in sorted(best)]


def mass_window(
    vox: agentview.Voxels, lo, hi, share: float = 0.99, pad: float = 0.5, min_side: float = 2.0
) -> tuple[np.ndarray, np.ndarray]:
    """The xy window (lo, hi) holding ``share`` of the mass, padded, at least ``min_side`` m
    a side, inside the area."""
    top = agentview.top_mass(vox, share, cap=len(vox))
    if not len(top):
        return np.asarray(lo[:2], float), np.asarray(hi[:2], float)
    a = top.centres[:, :2].min(axis=0) - pad
    b = top.centres[:, :2].max(axis=0) + pad
    grow = np.maximum(min_side - (b - a), 0) / 2
    a, b = a - grow, b + grow
    return np.maximum(a, lo[:2]), np.minimum(b, hi[:2])


def plot_belief_slices(result, path: Path, n_slices: int = 4) -> bool:
    plt = _plt()
    points, lo, hi, beliefs = _map_and_beliefs(result)
    if not beliefs:
        return False
    rows = len(beliefs)
    layers = {oid: slice_heights(vox, n_slices) for oid, vox in beliefs.items()}
    cols = max(len(chosen) for chosen in layers.values())  # no room kept for layers none has
    fig, axes = plt.subplots(
        rows, cols, figsize=(4.4 * cols + 1.2, 4.4 * rows + 0.6), squeeze=False,
        layout="constrained",
    )  # fmt: skip
    for r, (oid, vox) in enumerate(beliefs.items()):
        chosen = layers[oid]
        vmax = max(float(vox.values.max()), 1e-12)
        wlo, whi = mass_window(vox, lo, hi)
        for c in range(cols):
            ax = axes[r, c]
            if c >= len(chosen):
                ax.set_axis_off()  # keeps its room: every row has the same layout
                continue
            z, share = chosen[c]
            layer = np.abs(vox.centres[:, 2] - z) < vox.size / 2
            sub = agentview.Voxels(vox.centres[layer], vox.size, vox.values[layer])
            band = (z - vox.size / 2, z + vox.size / 2)
            floor, fext = obstacle_image(points, lo, hi, band=band)
            floor[floor[..., 3] > 0, :3] = 0.55  # what is at this height, one grey
            ax.set_facecolor("#f4f1ea")
            ax.imshow(floor, origin="lower", extent=fext, interpolation="nearest")
            img, extent = marginal_2d(sub, lo, hi)
            ax.imshow(
                belief_rgba(img, "plasma", vmax), origin="lower", extent=extent,
                interpolation="nearest",
            )  # fmt: skip
            if result.ground_truth and oid in result.ground_truth:
                t = result.ground_truth[oid]
                if abs(t[2] - z) <= vox.size:
                    ax.plot(t[0], t[1], "X", c="white", mec="black", ms=12, mew=1.3)
            if oid in result.found:
                f = result.found[oid].position
                if abs(f[2] - z) <= vox.size:
                    ax.plot(f[0], f[1], "*", c="red", mec="black", ms=16)
            ax.set_title(f"{oid}: z = {z:.2f} m, {100 * share:.0f}% of the mass", fontsize=11)
            ax.set_xlim(wlo[0], whi[0])
            ax.set_ylim(wlo[1], whi[1])
            ax.set_aspect("equal")
            ax.set_xlabel("x (m)", fontsize=9)
            ax.tick_params(labelsize=8)
        _colorbar(fig, list(axes[r, : len(chosen)]), "plasma", vmax, "P (voxel)")
    fig.suptitle(
        "3D belief: the horizontal layers holding the most mass\n"
        "(grey: the map at that height; X true, * found)",
        fontsize=12,
    )
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return True


# --- the animation ------------------------------------------------------------------------------


@dataclass
class BeliefHistory:
    """A step observer keeping what the animation needs: each step's 2D belief, camera, finds."""

    max_frames: int = 60
    frames: list[dict[str, Any]] = field(default_factory=list)
    cameras: list[tuple[int, np.ndarray]] = field(default_factory=list)
    agent: Any = None
    targets: list[str] = field(default_factory=list)
    area: tuple | None = None

    def start(self, mission, agent, point_cloud, camera) -> None:
        self.agent, self.targets = agent, [t.id for t in mission.targets]
        b = mission.area.bounds
        if b is not None:
            self.area = (np.asarray(b.min, float), np.asarray(b.max, float))
        elif point_cloud is not None and len(point_cloud):
            pts = np.asarray(point_cloud, float)
            self.area = (pts.min(axis=0), pts.max(axis=0))
        pose = getattr(agent, "camera_pose", None)
        if pose is not None:
            self.cameras.append((0, np.asarray(pose.position, float)))
        self._snap(0, 0.0, pose, [], [])

    def step(self, data) -> None:
        rec = data.record
        pose = data.frame.pose if data.frame is not None else None
        if pose is not None:
            self.cameras.append((rec["step"], np.asarray(pose.position, float)))
        self._snap(rec["step"], rec["time_s"] or 0.0, pose, rec["found"], data.detections)

    def close(self) -> None:
        pass

    def _snap(self, step, time_s, pose, found, detections) -> None:
        if self.area is None:
            return
        lo, hi = self.area
        imgs = {}
        level = agentview.coarse_level(self.agent)
        for oid in self.targets:
            vox = agentview.belief_3d(self.agent, oid, level)
            if len(vox):
                imgs[oid], extent = marginal_2d(vox, lo, hi)
        if not imgs:
            return
        self.frames.append({
            "step": step, "time_s": float(time_s), "beliefs": imgs, "extent": extent,
            "pose": pose, "found": list(found),
            "detections": [d.box.center[:2].copy() for d in detections if d.box is not None],
            "path": np.array([p for _, p in self.cameras]).reshape(-1, 3),
        })  # fmt: skip


def _fov_wedge(pose, fov_deg: float, aspect: float, reach: float = 1.2) -> np.ndarray:
    """The camera's horizontal field of view as a triangle on the floor plan (3, 2)."""
    fwd = pose.rotation[:, 2]
    yaw = math.atan2(fwd[1], fwd[0])
    half = math.atan(math.tan(math.radians(fov_deg) / 2) * aspect)
    p = np.asarray(pose.position[:2], float)
    return np.array(
        [p, p + reach * np.array([math.cos(yaw - half), math.sin(yaw - half)]),
         p + reach * np.array([math.cos(yaw + half), math.sin(yaw + half)])]
    )  # fmt: skip


def write_animation(result, history: BeliefHistory, path: Path, seconds_per_frame: float = 0.5):
    """``search.gif``: one frame a step (at most ``history.max_frames``, evenly chosen, the last
    always): each target's belief over height (its own scale each frame), the camera path and
    field of view, the detections and the find."""
    import imageio.v3 as iio

    frames = history.frames
    if len(frames) < 2:
        return False
    if len(frames) > history.max_frames:
        keep = np.unique(np.linspace(0, len(frames) - 1, history.max_frames).round().astype(int))
        frames = [frames[i] for i in keep]
    plt = _plt()
    from matplotlib.patches import Polygon

    targets = [t for t in history.targets if t in frames[-1]["beliefs"]]
    points = None if result.trace is None else result.trace.point_cloud
    lo, hi = history.area
    floor, fext = obstacle_image(points, lo, hi)
    cam = agentview_camera(result)
    n = len(targets)
    fig, axes = plt.subplots(1, n, figsize=(7.2 * n, 7.4), squeeze=False, layout="constrained")
    artists = []
    for ax, oid in zip(axes[0], targets):
        ax.set_facecolor("#f4f1ea")
        ax.imshow(floor, origin="lower", extent=fext, interpolation="nearest")
        img = ax.imshow(
            belief_rgba(frames[0]["beliefs"][oid]), origin="lower", extent=frames[0]["extent"],
            interpolation="nearest",
        )  # fmt: skip
        (line,) = ax.plot([], [], "-o", c="darkorange", ms=3, lw=1.5, mec="black", mew=0.4)
        wedge = Polygon(np.zeros((3, 2)), closed=True, fc=(1, 0.55, 0, 0.25), ec="darkorange")
        ax.add_patch(wedge)
        (camdot,) = ax.plot([], [], "o", c="darkorange", mec="black", ms=11)
        (det,) = ax.plot([], [], "s", mfc="none", mec="red", ms=14, mew=2)
        (star,) = ax.plot([], [], "*", c="red", mec="black", ms=20)
        if result.ground_truth and oid in result.ground_truth:
            t = result.ground_truth[oid]
            ax.plot(t[0], t[1], "X", c="white", mec="black", ms=12, mew=1.4)
        ax.set_xlim(lo[0], hi[0])
        ax.set_ylim(lo[1], hi[1])
        ax.set_aspect("equal")
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
        title = ax.set_title("", fontsize=12)
        artists.append((oid, img, line, wedge, camdot, det, star, title))
    sup = fig.suptitle("", fontsize=13)
    found_at = {oid: f.position for oid, f in result.found.items()}
    images = []
    for fr in frames:
        for oid, img, line, wedge, camdot, det, star, title in artists:
            b = fr["beliefs"][oid]
            img.set_data(belief_rgba(b))
            line.set_data(fr["path"][:, 0], fr["path"][:, 1])
            if fr["pose"] is not None and cam is not None:
                wedge.set_xy(_fov_wedge(fr["pose"], cam.fov, cam.aspect, min(cam.far, 2.0)))
                wedge.set_visible(True)
                camdot.set_data([fr["pose"].position[0]], [fr["pose"].position[1]])
            else:
                wedge.set_visible(False)
                camdot.set_data([], [])
            d = np.array(fr["detections"]).reshape(-1, 2)
            det.set_data(d[:, 0], d[:, 1])
            if oid in fr["found"] and oid in found_at:
                star.set_data([found_at[oid][0]], [found_at[oid][1]])
            else:
                star.set_data([], [])
            title.set_text(f"{oid}: belief over height (peak {b.max():.2f})")
        sup.set_text(
            f"{result.mission.name}: step {fr['step']}, {fr['time_s']:.1f} s"
            + (f", found: {', '.join(fr['found'])}" if fr["found"] else "")
        )
        fig.canvas.draw()
        images.append(np.asarray(fig.canvas.buffer_rgba())[..., :3].copy())
    plt.close(fig)
    durations = [seconds_per_frame * 1000] * (len(images) - 1) + [2500]  # hold the last
    iio.imwrite(path, images, duration=durations, loop=0)
    return True


def agentview_camera(result):
    """The camera model of the run (the agent's, else the mission's)."""
    cam = getattr(result.agent, "camera", None)
    if cam is None and result.mission.search.camera is not None:
        from genmos.local3d.camera import FrustumCamera

        c = result.mission.search.camera
        cam = FrustumCamera(fov=c.fov_deg, aspect=c.aspect, near=c.near, far=c.far)
    return cam
