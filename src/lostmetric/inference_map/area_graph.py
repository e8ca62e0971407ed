"""Perception areas as a graph: a class and a size per area, and their neighbour relations."""

from __future__ import annotations

from collections.abc import Sequence
from functools import cached_property
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from lostmetric.arrays import unique_ints
from lostmetric.errors import InputError, counted


def encode_classes(labels: Sequence[Any] | np.ndarray) -> tuple[np.ndarray, list[Any]]:
    """Integer codes for class labels, in order of first appearance, and the class of each code.

    Labels are any hashable values, one per item; NaN is refused (no two NaNs are equal, so
    each would be a class of its own).
    """
    if isinstance(labels, str | bytes):
        raise InputError(
            f"class labels must be a sequence, one per location, got a {type(labels).__name__} "
            "(a string would be read character by character)"
        )
    try:
        n = len(labels)
    except TypeError:
        raise InputError(
            f"class labels must be a sequence, one per location, got {type(labels).__name__}"
        ) from None
    arr = np.asarray(labels) if n else np.zeros(0, dtype=np.int64)
    if arr.ndim != 1 and not isinstance(labels, np.ndarray):
        arr = np.empty(0, dtype=object)  # a list of tuples: hashable labels, read one by one
    elif arr.dtype.kind in "iub" and arr.ndim != 1:
        raise InputError(
            f"class labels must be one per location, got an array of shape {arr.shape}"
        )
    if arr.dtype.kind == "f" and arr.ndim == 1:
        bad = np.flatnonzero(np.isnan(arr))
        if bad.size:
            raise InputError(
                f"class label {bad[0]} is NaN (give unclassified locations a class of their own, "
                "or leave them out)"
            )
    if arr.dtype.kind in "iub":
        values, first, inverse = np.unique(arr, return_index=True, return_inverse=True)
        order = np.argsort(first, kind="stable")
        rank = np.empty_like(order)
        rank[order] = np.arange(len(order))
        return rank[inverse].astype(np.int64), [v.item() for v in values[order]]
    index: dict[Any, int] = {}
    try:
        codes = np.fromiter(
            (index.setdefault(_nan_checked(v, i), len(index)) for i, v in enumerate(labels)),
            dtype=np.int64,
            count=n,
        )
    except TypeError as exc:
        raise InputError(
            f"class labels must be hashable values, one per location ({exc})"
        ) from None
    return codes, list(index)


def _nan_checked(label: Any, i: int) -> Any:
    if isinstance(label, float | np.floating) and label != label:
        raise InputError(
            f"class label {i} is NaN (give unclassified locations a class of their own, "
            "or leave them out)"
        )
    return label


class AreaGraph:
    """Perception areas as a graph: a class and a size per area, and neighbour relations.

    Parameters
    ----------
    classes : sequence
        The perception class of each area (any hashable values).
    sizes : array_like
        Area sizes in robot-area units, finite and >= 0.
    edges : array_like of shape (n_edges, 2)
        Neighbouring area index pairs; duplicates are merged, direction is ignored.
    ids : sequence, optional
        Display identifiers of the areas (default: their indices).
    """

    def __init__(
        self,
        classes: Sequence[Any],
        sizes: ArrayLike,
        edges: ArrayLike,
        ids: Sequence[Any] | None = None,
    ):
        self.codes, self.class_values = encode_classes(classes)
        try:
            self.sizes = np.asarray(sizes, dtype=float).reshape(-1)
        except (TypeError, ValueError):
            raise InputError("area sizes must be numbers, one per area") from None
        if len(self.sizes) != len(self.codes):
            raise InputError(f"{len(self.codes)} classes but {len(self.sizes)} sizes")
        if not np.all(np.isfinite(self.sizes)) or np.any(self.sizes < 0):
            raise InputError("area sizes must be finite and >= 0")
        n = len(self.codes)
        self.ids = list(range(n)) if ids is None else list(ids)
        if len(self.ids) != n:
            raise InputError(f"{n} areas but {len(self.ids)} ids")
        try:
            e = np.asarray(edges)
        except (TypeError, ValueError):
            raise InputError("edges must be pairs of area indices, shape (n_edges, 2)") from None
        if e.size == 0:
            e = np.zeros((0, 2), dtype=np.int64)
        elif e.ndim != 2 or e.shape[1] != 2 or e.dtype.kind not in "iu":
            raise InputError(
                "edges must be integer pairs of area indices, shape (n_edges, 2), got "
                f"{e.dtype} of shape {e.shape}"
            )
        e = e.astype(np.int64)
        if e.size and (e.min() < 0 or e.max() >= n):
            raise InputError("an edge names an area index out of range")
        e = np.sort(e[e[:, 0] != e[:, 1]], axis=1)
        key = unique_ints(e[:, 0] * n + e[:, 1])
        self.edges = np.column_stack([key // n, key % n])
        both = unique_ints(np.concatenate([key, (key % n) * n + key // n]))
        self._indptr = np.searchsorted(both // n, np.arange(n + 1))
        self._indices = both % n

    def __repr__(self) -> str:
        return (
            f"AreaGraph({counted(self.n_areas, 'area')}, "
            f"{counted(len(self.class_values), 'class', 'classes')}, "
            f"{counted(len(self.edges), 'edge')})"
        )

    @property
    def n_areas(self) -> int:
        return len(self.codes)

    def neighbours(self, area: int) -> np.ndarray:
        """Indices of the areas neighbouring ``area``."""
        return self._indices[self._indptr[area] : self._indptr[area + 1]]

    @property
    def csr(self) -> tuple[np.ndarray, np.ndarray]:
        """Neighbour lists in compressed sparse row form: ``(indptr, indices)``."""
        return self._indptr, self._indices

    @cached_property
    def adjacency(self) -> list[list[int]]:
        """Neighbour lists of all areas, as Python lists."""
        return [self.neighbours(a).tolist() for a in range(self.n_areas)]

    @cached_property
    def neighbours_by_class(self) -> list[dict[int, frozenset[int]]]:
        """For each area, its neighbours grouped by class code."""
        codes = self.codes
        out: list[dict[int, frozenset[int]]] = []
        for nbrs in self.adjacency:
            groups: dict[int, set[int]] = {}
            for b in nbrs:
                groups.setdefault(int(codes[b]), set()).add(b)
            out.append({c: frozenset(s) for c, s in groups.items()})
        return out

    @cached_property
    def areas_by_class(self) -> dict[int, frozenset[int]]:
        """The areas of each class code."""
        groups: dict[int, list[int]] = {}
        for a, c in enumerate(self.codes.tolist()):
            groups.setdefault(c, []).append(a)
        return {c: frozenset(v) for c, v in groups.items()}
