"""Coincident locations, shared by the exact and the grid geometry."""

from __future__ import annotations

import numpy as np


def _dedupe(pts: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Distinct points, the first location at each, and each location's distinct point."""
    order = np.lexsort((np.arange(len(pts)), pts[:, 1], pts[:, 0]))
    sp = pts[order]
    new = np.ones(len(pts), dtype=bool)
    new[1:] = (sp[1:] != sp[:-1]).any(axis=1)
    group = np.cumsum(new) - 1
    inverse = np.empty(len(pts), dtype=np.int64)
    inverse[order] = group
    first = order[new]
    return sp[new], first, inverse


def _duplicate_touches(first: np.ndarray, inverse: np.ndarray) -> np.ndarray:
    """A location at the same point as an earlier one owns no region and touches that one."""
    owner = first[inverse]
    idx = np.flatnonzero(owner != np.arange(len(inverse)))
    return np.column_stack([owner[idx], idx])
