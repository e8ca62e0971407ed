"""The ``inspect`` figure: a run's path, and a sample frame with the sampled region or a scan."""

from __future__ import annotations

import os
import warnings
from typing import Any

import cv2
import numpy as np

from lostmetric.errors import InputError, InputWarning
from lostmetric.report.figures import new_figure, save_figure
from lostmetric.signatures import SignatureConfig, check_sampling
from lostmetric.sources.run import Run

INSPECT_DPI = 100
"""Resolution of the written PNG in dots per inch (the figure is 11 × 5 inches)."""


def _draw_region(img: np.ndarray, cfg: SignatureConfig) -> None:
    h, w = img.shape[:2]
    col = (255, 0, 255)
    th = max(1, round(max(h, w) / 300))
    if cfg.panorama_rows is not None:
        for r in cfg.panorama_rows:
            cv2.line(img, (0, min(r, h - 1)), (w - 1, min(r, h - 1)), col, th)
        return
    centre: tuple[float, float] = (
        cfg.centre if cfg.centre is not None else ((w - 1) / 2, (h - 1) / 2)
    )
    cx, cy = centre
    for radius in cfg.radii:
        cv2.circle(img, (round(cx), round(cy)), round(radius), col, th, cv2.LINE_AA)
    for k in range(0, cfg.sectors, max(1, cfg.sectors // 16)):
        a = 2 * np.pi * k / cfg.sectors
        p0 = (round(cx + cfg.radii[0] * np.cos(a)), round(cy + cfg.radii[0] * np.sin(a)))
        p1 = (round(cx + cfg.radii[1] * np.cos(a)), round(cy + cfg.radii[1] * np.sin(a)))
        cv2.line(img, p0, p1, col, th, cv2.LINE_AA)


def _draw_scan(ax: Any, run: Run, scan: np.ndarray, mid: int) -> None:
    ang = np.linspace(-np.pi / 2, np.pi / 2, scan.size)
    nr = run.meta.get("source", {}).get("no_return_m") or np.inf
    miss = np.isposinf(scan) | (np.isfinite(scan) & (scan >= nr))
    ok = np.isfinite(scan) & (scan > 0) & ~miss
    ax.plot(scan[ok] * np.cos(ang[ok]), scan[ok] * np.sin(ang[ok]), ".", ms=2, label="return")
    if miss.any():
        reach = float(scan[ok].max()) if ok.any() else 1.0
        for a in ang[miss]:
            ax.plot([0, reach * np.cos(a)], [0, reach * np.sin(a)], c="0.8", lw=0.5)
        ax.plot([], [], c="0.8", lw=0.5, label=f"no return ({int(miss.sum())} beams)")
    ax.plot(0, 0, "r^")
    ax.legend(loc="best", fontsize=8)
    ax.set(
        title=f"scan {mid} (robot frame, 180 degrees assumed)",
        xlabel="forward (m)",
        ylabel="left (m)",
        aspect="equal",
    )


def inspect_figure(run: Run, cfg: SignatureConfig | None = None) -> Any:
    """The ``inspect`` figure of a run: its path, and its middle frame or scan.

    Parameters
    ----------
    run : Run
        A camera run (frames drawn with the sampled annulus or panorama band) or a laser run
        (the middle scan in the robot frame, beams with no return in grey).
    cfg : SignatureConfig, optional
        The sampling to draw on the frame; default the paper's.

    Returns
    -------
    matplotlib.figure.Figure
        An 11 × 5 inch figure, made without pyplot (no backend is switched).
    """

    cfg = SignatureConfig() if cfg is None else cfg
    fig = new_figure(figsize=(11, 5))
    ax_path, ax_img = fig.subplots(1, 2)
    pose = run.meta.get("source", {}).get("pose")
    label = f"odometry ({pose} pose)" if pose else "odometry"
    ax_path.plot(run.odom[:, 0], run.odom[:, 1], lw=1, label=label)
    if run.truth is not None and not np.array_equal(run.truth, run.odom):
        truth = "corrected pose" if pose else "ground truth"
        ax_path.plot(run.truth[:, 0], run.truth[:, 1], lw=1, label=truth)
    ax_path.plot(*run.odom[0, :2], "go", label="start")
    ax_path.set(xlabel="x (m)", ylabel="y (m)", title=f"{run.name}: path", aspect="equal")
    ax_path.legend(loc="best", fontsize=8)
    mid = len(run) // 2
    if run.frames is not None and len(run.frames):
        img = run.frames[mid].copy()
        try:
            check_sampling(cfg, *img.shape[:2])
        except InputError as exc:
            warnings.warn(
                f"{exc.what}: signatures, dataset and bench would refuse it", InputWarning, 2
            )
        _draw_region(img, cfg)
        ax_img.imshow(img)
        ax_img.set(title=f"frame {mid} with the sampled region", xticks=[], yticks=[])
    elif run.scans is not None:
        _draw_scan(ax_img, run, run.scans[mid], mid)
    else:
        ax_img.set_axis_off()
    fig.tight_layout()
    return fig


def save_inspect_figure(
    run: Run, target: str | os.PathLike, cfg: SignatureConfig | None = None
) -> None:
    """Write `inspect_figure` of ``run`` to the PNG ``target`` atomically, at `INSPECT_DPI`."""
    save_figure(inspect_figure(run, cfg), target, dpi=INSPECT_DPI, tight=False)
