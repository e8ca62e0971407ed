"""The ``grid`` geometry: regions sampled on a square grid, tile by tile.

Memory stays bounded on building-sized maps; it is the reference the exact method is checked
against, and the raster behind the outlines drawn in plots.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

from lostmetric.inference_map.points import _dedupe, _duplicate_touches


def _owners_on_grid(
    pts: np.ndarray,
    radius: float,
    origin: np.ndarray,
    cell: float,
    cols: tuple[int, int],
    rows: tuple[int, int],
    tree: cKDTree | None = None,
) -> np.ndarray:
    """Nearest location within ``radius`` of each cell centre in a block (-1 for none)."""
    tree = cKDTree(pts) if tree is None else tree
    xs = origin[0] + (np.arange(*cols) + 0.5) * cell
    ys = origin[1] + (np.arange(*rows) + 0.5) * cell
    gx, gy = np.meshgrid(xs, ys)
    _, idx = tree.query(np.column_stack([gx.ravel(), gy.ravel()]), distance_upper_bound=radius)
    idx = np.where(idx >= len(pts), -1, idx)
    return idx.reshape(len(ys), len(xs))


def _regions_grid(
    pts: np.ndarray, radius: float, cell: float, tile: int = 512
) -> tuple[np.ndarray, np.ndarray]:
    """Grid version of ``_regions_exact``: counts cells, touching by shared cell edges."""
    n = len(pts)
    uniq, first, inverse = _dedupe(pts)
    tree = cKDTree(uniq)
    lo = uniq.min(axis=0) - radius
    shape = np.maximum(np.ceil((uniq.max(axis=0) + radius - lo) / cell).astype(int), 1)
    counts = np.zeros(len(uniq))
    pair_blocks = [np.empty((0, 2), dtype=np.int64)]
    for r0 in range(0, shape[1], tile):
        for c0 in range(0, shape[0], tile):
            r1, c1 = min(r0 + tile, shape[1]), min(c0 + tile, shape[0])
            box_lo = lo + np.array([c0, r0]) * cell - radius
            box_hi = lo + np.array([c1 + 1, r1 + 1]) * cell + radius
            near = tree.query_ball_point((box_lo + box_hi) / 2, np.linalg.norm(box_hi - box_lo) / 2)
            if not near:
                continue
            owner = _owners_on_grid(
                uniq,
                radius,
                lo,
                cell,
                (c0, min(c1 + 1, shape[0])),
                (r0, min(r1 + 1, shape[1])),
                tree,
            )
            core = owner[: r1 - r0, : c1 - c0]
            counts += np.bincount(core[core >= 0], minlength=len(uniq))
            for a, b in ((owner[:, :-1], owner[:, 1:]), (owner[:-1, :], owner[1:, :])):
                diff = (a != b) & (a >= 0) & (b >= 0)
                if diff.any():
                    pair_blocks.append(np.column_stack([a[diff], b[diff]]))
    pairs = np.concatenate(pair_blocks)
    pairs = np.unique(np.sort(pairs, axis=1), axis=0) if len(pairs) else pairs.astype(np.int64)
    sizes = np.zeros(n)
    sizes[first] = counts * cell * cell
    touch = np.concatenate([first[pairs], _duplicate_touches(first, inverse)])
    return sizes, touch
