"""The ``exact`` geometry: each location's Voronoi cell clipped to its disc, in closed form.

Voronoi cells from Qhull (``scipy.spatial.Delaunay``); each cell's area inside the disc is summed
in closed form over the triangles (location, ridge); two regions touch when their common ridge
comes within ``R`` of them. Sizes are exact to rounding, memory is linear in locations.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.spatial import Delaunay

from lostmetric.inference_map.points import _dedupe, _duplicate_touches

TOUCH_TOLERANCE = 1e-9
"""Relative slack when deciding that two regions touch (their common ridge is within R)."""


def _sector_area(u: np.ndarray, v: np.ndarray, r: float) -> np.ndarray:
    cross = u[:, 0] * v[:, 1] - u[:, 1] * v[:, 0]
    dot = (u * v).sum(axis=1)
    return 0.5 * r * r * np.arctan2(cross, dot)


def _triangle_disc_area(a: np.ndarray, b: np.ndarray, r: float) -> np.ndarray:
    """Area of triangle (0, a, b) inside the disc of radius r about 0, vectorised over rows."""
    d = b - a
    qa = (d * d).sum(axis=1)
    qb = 2 * (a * d).sum(axis=1)
    qc = (a * a).sum(axis=1) - r * r
    disc = qb * qb - 4 * qa * qc
    ok = (disc > 0) & (qa > 0)
    root = np.sqrt(np.where(ok, disc, 0.0))
    safe = np.where(qa > 0, qa, 1.0)
    t1 = np.where(ok, np.clip((-qb - root) / (2 * safe), 0, 1), 1.0)
    t2 = np.where(ok, np.clip((-qb + root) / (2 * safe), 0, 1), 1.0)
    p1 = a + t1[:, None] * d
    p2 = a + t2[:, None] * d
    inside = 0.5 * (p1[:, 0] * p2[:, 1] - p1[:, 1] * p2[:, 0])
    total = _sector_area(a, p1, r) + inside + _sector_area(p2, b, r)
    return np.abs(total)


def _segment_distance(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    d = b - a
    qa = (d * d).sum(axis=1)
    t = np.clip(((p - a) * d).sum(axis=1) / np.where(qa > 0, qa, 1.0), 0, 1)
    return np.linalg.norm(a + t[:, None] * d - p, axis=1)


def _circumcentres(p: np.ndarray, simplices: np.ndarray) -> np.ndarray:
    a, b, c = p[simplices[:, 0]], p[simplices[:, 1]], p[simplices[:, 2]]
    b, c = b - a, c - a
    d = 2 * (b[:, 0] * c[:, 1] - b[:, 1] * c[:, 0])
    bb, cc = (b * b).sum(axis=1), (c * c).sum(axis=1)
    ux = (c[:, 1] * bb - b[:, 1] * cc) / d
    uy = (b[:, 0] * cc - c[:, 0] * bb) / d
    return a + np.column_stack([ux, uy])


def _regions_exact(pts: np.ndarray, radius: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Region areas (m²) of each location, and the location pairs whose regions touch and overlap.

    Regions touch when their closures share a stretch of Voronoi ridge (tangency included) and
    overlap when that stretch has positive length inside both discs.
    """
    n = len(pts)
    uniq, first, inverse = _dedupe(pts)
    m = len(uniq)
    sizes = np.zeros(n)
    dup = _duplicate_touches(first, inverse)
    if m == 1:
        sizes[first[0]] = math.pi * radius * radius
        return sizes, dup, dup
    centre = uniq.mean(axis=0)
    span = float(np.ptp(uniq, axis=0).max()) + 4 * radius + 1.0
    ring = (
        3
        * span
        * np.array(
            [[1, 0], [0, 1], [-1, 0], [0, -1], [1, 1], [-1, 1], [-1, -1], [1, -1]], dtype=float
        )
    )
    local = np.concatenate([uniq - centre, ring])
    tri = Delaunay(local)
    cc = _circumcentres(local, tri.simplices)
    ti, ni, ai, bi = [], [], [], []
    for k in range(3):
        nb = tri.neighbors[:, k]
        keep = np.flatnonzero(nb > np.arange(len(nb)))
        ti.append(keep)
        ni.append(nb[keep])
        ai.append(tri.simplices[keep, (k + 1) % 3])
        bi.append(tri.simplices[keep, (k + 2) % 3])
    rp = np.column_stack([np.concatenate(ai), np.concatenate(bi)])
    va, vb = cc[np.concatenate(ti)], cc[np.concatenate(ni)]
    area_u = np.zeros(m)
    for side in (0, 1):
        sel = rp[:, side] < m
        p = local[rp[sel, side]]
        area_u += np.bincount(
            rp[sel, side], _triangle_disc_area(va[sel] - p, vb[sel] - p, radius), minlength=m
        )
    sizes[first] = area_u
    both = (rp < m).all(axis=1)
    pr, va, vb = rp[both], va[both], vb[both]
    dist = _segment_distance(local[pr[:, 0]], va, vb)
    long = np.linalg.norm(vb - va, axis=1) > TOUCH_TOLERANCE * radius
    touching = pr[long & (dist <= radius * (1 + TOUCH_TOLERANCE))]
    overlapping = pr[long & (dist < radius * (1 - TOUCH_TOLERANCE))]
    return (
        sizes,
        np.concatenate([first[touching], dup]),
        np.concatenate([first[overlapping], dup]),
    )
