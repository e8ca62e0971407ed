"""Figures of the core: the Lost Metric surface (Figure 4) and inference maps (Figures 2, 9).

Figures are made as ``matplotlib.figure.Figure`` objects, not through pyplot, and written by
`save_figure`: importing this module or drawing a figure never changes matplotlib's backend.
"""

from __future__ import annotations

import os
import sys
from collections.abc import Sequence
from typing import Any

import numpy as np
from matplotlib import colormaps, rc_context
from matplotlib.colors import ListedColormap
from matplotlib.figure import Figure

from lostmetric.atomic import atomic_path
from lostmetric.criteria import LostCriteria, f_lost
from lostmetric.errors import InputError
from lostmetric.inference_map import InferenceMap

FIGURE_SUFFIXES = (".png", ".svg", ".pdf")


def new_figure(**kwargs: Any) -> Figure:
    """A figure that belongs to no pyplot window or backend (``Figure(**kwargs)``)."""
    return Figure(**kwargs)


def save_figure(
    fig: Any, path: str | os.PathLike, dpi: float | None = 150, tight: bool = True
) -> None:
    """Save a matplotlib figure atomically; the suffix (.png, .svg, .pdf) picks the format.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
    path : path-like
        File to write.
    dpi : float, optional
        Dots per inch; ``None`` keeps the figure's own.
    tight : bool
        Crop to the drawn content (``bbox_inches="tight"``); ``False`` keeps the figure's size.
    """
    suffix = os.path.splitext(os.fspath(path))[1].lower()
    if suffix not in FIGURE_SUFFIXES:
        raise InputError(
            f"unsupported figure type {suffix or '(none)'}; use {', '.join(FIGURE_SUFFIXES)}", path
        )
    with atomic_path(path, suffix=suffix) as tmp, rc_context({"svg.hashsalt": "lostmetric"}):
        fig.savefig(
            tmp,
            dpi="figure" if dpi is None else dpi,
            format=suffix[1:],
            bbox_inches="tight" if tight else None,
            metadata={"Date": None} if suffix == ".svg" else None,
        )
    if "matplotlib.pyplot" in sys.modules:  # a pyplot figure: release its window
        sys.modules["matplotlib.pyplot"].close(fig)


def plot_criteria(
    criteria: LostCriteria = LostCriteria(),
    ax: Any = None,
    max_steps: float | None = None,
    max_area: float | None = None,
) -> Any:
    """The Lost Metric surface ``f_lost(x, y)`` over steps and area (paper Figure 4).

    Parameters
    ----------
    criteria : LostCriteria
    ax : matplotlib axes, optional
        A 3-D axes draws the surface (the default); a 2-D axes draws filled contours.
    max_steps : float, optional
        Largest localisation steps shown (default ``3 t_theta``).
    max_area : float, optional
        Largest area shown, robot-area units (default ``2 t_lambda + 2``).
    """
    if ax is None:
        ax = new_figure(figsize=(7, 5)).add_subplot(projection="3d")
    xs = np.linspace(1, max_steps or 3 * criteria.t_theta, 90)
    ys = np.linspace(0, max_area or 2 * criteria.t_lambda + 2, 90)
    gx, gy = np.meshgrid(xs, ys)
    z = f_lost(gx, gy, criteria)
    if getattr(ax, "name", "") == "3d":
        ax.plot_surface(gx, gy, z, cmap="viridis", linewidth=0, antialiased=True)
        ax.set_zlabel("f_lost")
        ax.set_zlim(0, 1)
    else:
        filled = ax.contourf(gx, gy, z, levels=np.linspace(0, 1, 21), cmap="viridis")
        ax.figure.colorbar(filled, ax=ax, label="f_lost")
    ax.set_xlabel("localisation steps x")
    ax.set_ylabel("localisation area y (robot areas)")
    c = criteria
    ax.set_title(
        f"ω={c.omega:g}, λ={c.lam:g}, t_w={c.t_w:g}, t_λ={c.t_lambda:g}, "
        f"θ={c.theta:g}, t_θ={c.t_theta:g}",
        fontsize=9,
    )
    return ax


def class_colours(n: int) -> np.ndarray:
    """``n`` distinct RGBA colours for perception classes."""
    base = colormaps["tab20"](np.arange(20))
    if n <= 20:
        return base[:n]
    hsv = colormaps["hsv"](np.linspace(0, 1, n, endpoint=False))
    return np.concatenate([base, hsv[: n - 20]])


def plot_inference_map(
    imap: InferenceMap,
    ax: Any = None,
    plan: Sequence[np.ndarray] | None = None,
    cell_size: float | None = None,
    show_path: bool = True,
) -> Any:
    """Draw an inference map: areas coloured by class, area outlines, and the path.

    Parameters
    ----------
    imap : InferenceMap
    ax : matplotlib axes, optional
    plan : sequence of (k, 2) arrays, optional
        Walls and obstacles as polygons in metres, drawn underneath (paper Figure 9).
    cell_size : float, optional
        Raster cell side in metres.
    show_path : bool
    """
    if ax is None:
        ax = new_figure(figsize=(7, 7)).subplots()
    for poly in plan or ():
        p = np.asarray(poly, dtype=float)
        ax.fill(p[:, 0], p[:, 1], color="0.85", edgecolor="0.4", linewidth=0.8, zorder=0)
    grid, extent = imap.raster(cell_size)
    codes = np.where(grid >= 0, imap.graph.codes[np.maximum(grid, 0)], -1)
    n_classes = len(imap.class_values)
    cmap = ListedColormap(class_colours(n_classes))
    ax.imshow(
        np.ma.masked_less(codes, 0),
        origin="lower",
        extent=extent,
        cmap=cmap,
        vmin=0,
        vmax=max(n_classes - 1, 1),
        interpolation="nearest",
        alpha=0.85,
        zorder=1,
    )
    edge = np.zeros(grid.shape, dtype=bool)
    edge[:, 1:] |= grid[:, 1:] != grid[:, :-1]
    edge[1:, :] |= grid[1:, :] != grid[:-1, :]
    ax.imshow(
        np.ma.masked_where(~edge, edge),
        origin="lower",
        extent=extent,
        cmap="gray_r",
        vmin=0,
        vmax=1,
        interpolation="nearest",
        zorder=2,
    )
    if show_path:
        ax.plot(imap.xy[:, 0], imap.xy[:, 1], color="k", linewidth=0.6, alpha=0.7, zorder=3)
        ax.plot(*imap.xy[0], marker="o", color="k", markersize=4, zorder=4)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title(
        f"{imap.n_areas} perception areas, {n_classes} classes, {imap.n_locations} locations",
        fontsize=9,
    )
    return ax
