"""Plan views of scenes and the frame gallery (``lostmetric simulate --gallery fig.png``)."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from lostmetric.atomic import atomic_path
from lostmetric.sources.sim.scene import Scene, load_scene
from lostmetric.sources.sim.simulate import LabSimulator, SimConfig


def plot_plan(scene: Scene, ax, regions: bool = True, alpha: float = 1.0) -> None:
    """Draw a scene's plan view on a matplotlib axes (metres, equal aspect).

    Parameters
    ----------
    scene : Scene
    ax : matplotlib.axes.Axes
    regions : bool
        Also shade the floor regions (their colour, or grey when they have none).
    alpha : float
        Opacity of the obstacles.
    """
    from matplotlib.patches import Polygon, Rectangle

    x0, y0, x1, y1 = scene.bounds
    ax.add_patch(Rectangle((x0, y0), x1 - x0, y1 - y0, color=scene.floor_rgb, alpha=0.35, lw=0))
    if regions:
        for region in scene.regions:
            colour = region.rgb if region.rgb is not None else (0.6, 0.6, 0.6)
            ax.add_patch(Polygon(region.points, closed=True, color=colour, alpha=0.25, lw=0))
    for solid in scene.solids:
        ax.add_patch(
            Polygon(
                solid.footprint,
                closed=True,
                facecolor=solid.rgb,
                alpha=alpha,
                edgecolor="black",
                lw=0.4,
            )
        )
    pad = 0.05
    ax.set_xlim(x0 - pad, x1 + pad)
    ax.set_ylim(y0 - pad, y1 + pad)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")


def gallery(
    out: str | os.PathLike,
    scene: str | os.PathLike | Scene = "essex-lab",
    seed: int = 0,
    minutes: float = 1.0,
    n_frames: int = 6,
    config=None,
) -> Path:
    """Draw a few frames of a short wander with their positions on the plan, as a PNG.

    Parameters
    ----------
    out : path-like
        PNG file to write (atomically).
    scene : str, path or Scene
    seed : int
        Run seed.
    minutes : float
        Length of the wander the frames are taken from.
    n_frames : int
        Number of frames shown.
    config : SimConfig, optional
    """
    from matplotlib.figure import Figure

    sc = load_scene(scene)
    cfg = config or SimConfig()
    total = max(n_frames, int(round(minutes * 60 * cfg.frame_rate)))
    frames: list[np.ndarray] = []
    with LabSimulator(sc, tuple(sc.starts[0]), seed, cfg) as sim:
        record = sim.run(total, lambda i, f: frames.append(f.copy()))
    pick = np.linspace(0, len(frames) - 1, n_frames).round().astype(int)
    cols = 3
    rows = int(np.ceil(n_frames / cols))
    fig = Figure(figsize=(4.2 + 2.6 * cols, max(4.2, 2.1 * rows)), dpi=110)
    grid = fig.add_gridspec(rows, cols + 2)
    ax = fig.add_subplot(grid[:, :2])
    plot_plan(sc, ax)
    ax.plot(record.truth[:, 0], record.truth[:, 1], color="black", lw=0.6, alpha=0.6)
    for j, k in enumerate(pick):
        x, y, th = record.truth[k]
        ax.annotate(
            "",
            xy=(x + 0.15 * np.cos(th), y + 0.15 * np.sin(th)),
            xytext=(x, y),
            arrowprops={"arrowstyle": "->", "color": "black", "lw": 1.2},
        )
        ax.text(
            x,
            y,
            str(j + 1),
            fontsize=9,
            ha="center",
            va="center",
            bbox={"boxstyle": "circle,pad=0.15", "fc": "white", "ec": "black", "lw": 0.5},
        )
        sub = fig.add_subplot(grid[j // cols, 2 + j % cols])
        sub.imshow(frames[k])
        sub.set_title(f"{j + 1}: t = {record.t[k]:.1f} s", fontsize=8)
        sub.set_axis_off()
    ax.set_title(f"{sc.name}: true path of a {minutes:g} min wander (seed {seed})", fontsize=9)
    fig.tight_layout()
    with atomic_path(out, suffix=".png") as tmp:
        fig.savefig(tmp, format="png")
    return Path(out)
