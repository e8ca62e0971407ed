"""Array helpers shared by the stages."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike

MAX_COORDINATE_M = 1e7
"""Locations beyond ±10,000 km are refused, by the readers (`Run`) and by the inference map:
UTM coordinates fit, and region areas computed at that offset agree with those at the origin to
1e-8 m² (``build_inference_map`` centres them)."""

STILL_STEP_M = 1e-3
"""Steps shorter than this (metres) are a robot standing still: `median_spacing` skips them."""


def median_spacing(paths: Sequence[ArrayLike]) -> float:
    """Median distance (metres) between consecutive locations x, y of ``paths`` (each of shape
    (n, 2) or more columns, the first two taken), steps under `STILL_STEP_M` left out; NaN when
    no path moves."""
    xys = [np.asarray(p)[:, :2] for p in paths]
    per_path = [np.hypot(*np.diff(xy, axis=0).T) for xy in xys if len(xy) > 1]
    steps = np.concatenate(per_path) if per_path else np.zeros(0)
    steps = steps[steps >= STILL_STEP_M]
    return float(np.median(steps)) if steps.size else float("nan")


def unique_ints(values: ArrayLike) -> np.ndarray:
    """The sorted distinct values of an integer array, as ``np.unique(values.ravel())``.

    By a sort: NumPy 2.4's ``np.unique`` of integers without ``return_*`` uses a hash table,
    10 to 70 times slower on 10,000 to 1,000,000 integers here (docs/core.md, "Map building").
    Floats with NaN need ``np.unique``.
    """
    a = np.sort(np.asarray(values).ravel())
    keep = np.ones(a.size, dtype=bool)
    np.not_equal(a[1:], a[:-1], out=keep[1:])
    return a[keep]
