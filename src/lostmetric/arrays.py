"""Array helpers shared by the stages."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike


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
