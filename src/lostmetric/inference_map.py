"""The Adaptive Perceptual Area Inference Map (paper section 3.1, Figure 2).

Each classified location grows to at most the growth radius ``R`` and shrinks so that no location
of a different class overlaps it: a point of the plane belongs to its nearest location, if that
location is within ``R``. The region of location ``i`` is therefore its Voronoi cell clipped to the
disc of radius ``R`` about it. Same-class regions that touch merge into one Perception Area; those
that do not stay separate (perceptual aliasing). Two areas are neighbours when they touch or hold
consecutive locations along the path.

Two methods compute this:

``exact`` (the default)
    Voronoi cells from Qhull (``scipy.spatial.Voronoi``); each cell's area inside the disc is summed
    in closed form over the triangles (location, ridge); two regions touch when their common
    ridge comes within ``R`` of them. Sizes are exact to rounding, memory is linear in locations.
``grid``
    Samples cell centres of a square grid of side ``cell_size`` (default ``R / 50``) tile by tile,
    so memory stays bounded on building-sized maps; it is the reference the exact method is
    checked against, and the raster behind the outlines drawn in plots.

Sizes are reported in robot-area units (the robot's footprint is 1).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from functools import cached_property
from typing import Any

import numpy as np
from numpy.typing import ArrayLike
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import Delaunay, cKDTree

from lostmetric.errors import InputError
from lostmetric.metric import PIONEER_AREA_M2

GRID_CELLS_PER_RADIUS = 50
"""Default grid cell side is ``R / 50``: corridor areas within 1% of the exact value."""

MAX_COORDINATE_M = 1e7
"""Locations beyond ±10,000 km are refused: UTM coordinates fit, and region areas computed at
that offset agree with those at the origin to 1e-8 m² (``build_inference_map`` centres them)."""

MAX_GRID_CELLS = 10**9
"""The ``grid`` method refuses a bounding box of more than 10⁹ cells (at the default cell size
R/50, a building about 70 m × 70 m); use the ``exact`` method, or a larger ``cell_size``."""

TOUCH_TOLERANCE = 1e-9
"""Relative slack when deciding that two regions touch (their common ridge is within R)."""


def robot_radius(robot_area: float = PIONEER_AREA_M2) -> float:
    """Radius in metres of a disc of ``robot_area`` square metres: the default growth radius."""
    return math.sqrt(robot_area / math.pi)


def encode_classes(labels: Sequence[Any] | np.ndarray) -> tuple[np.ndarray, list[Any]]:
    """Integer codes for class labels, in order of first appearance, and the class of each code."""
    arr = np.asarray(labels)
    if arr.dtype.kind in "iub":
        values, first, inverse = np.unique(arr, return_index=True, return_inverse=True)
        order = np.argsort(first, kind="stable")
        rank = np.empty_like(order)
        rank[order] = np.arange(len(order))
        return rank[inverse].astype(np.int64), [v.item() for v in values[order]]
    index: dict[Any, int] = {}
    codes = np.fromiter(
        (index.setdefault(v, len(index)) for v in labels), dtype=np.int64, count=len(labels)
    )
    return codes, list(index)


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
        self.sizes = np.asarray(sizes, dtype=float).reshape(-1)
        if len(self.sizes) != len(self.codes):
            raise InputError(f"{len(self.codes)} classes but {len(self.sizes)} sizes")
        if not np.all(np.isfinite(self.sizes)) or np.any(self.sizes < 0):
            raise InputError("area sizes must be finite and >= 0")
        self.ids = list(range(len(self.codes))) if ids is None else list(ids)
        e = np.asarray(edges, dtype=np.int64).reshape(-1, 2)
        n = len(self.codes)
        if e.size and (e.min() < 0 or e.max() >= n):
            raise InputError("an edge names an area index out of range")
        e = np.sort(e[e[:, 0] != e[:, 1]], axis=1)
        key = np.unique(e[:, 0] * n + e[:, 1])
        self.edges = np.column_stack([key // n, key % n])
        both = np.unique(np.concatenate([key, (key % n) * n + key // n]))
        self._indptr = np.searchsorted(both // n, np.arange(n + 1))
        self._indices = both % n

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

    def to_json(self, unit: str = "robot-area") -> dict[str, Any]:
        """The explicit area-graph format read by ``lostmetric evaluate-map``."""
        return {
            "unit": unit,
            "areas": [
                {
                    "id": self.ids[a],
                    "class": self.class_values[self.codes[a]],
                    "size": float(self.sizes[a]),
                }
                for a in range(self.n_areas)
            ],
            "edges": [[self.ids[a], self.ids[b]] for a, b in self.edges.tolist()],
        }


@dataclass
class PerceptionArea:
    """A homogeneous region of one perception class (paper section 2).

    Attributes
    ----------
    index : int
        Index of the area in its map.
    label : object
        Its perception class.
    size : float
        Its area, in robot-area units.
    locations : numpy.ndarray
        Indices of the path locations it holds.
    """

    index: int
    label: Any
    size: float
    locations: np.ndarray


@dataclass
class InferenceMap:
    """An Adaptive Perceptual Area Inference Map built from a classified path.

    Attributes
    ----------
    xy : numpy.ndarray of shape (n, 2)
        Locations in path order, metres.
    codes : numpy.ndarray of shape (n,)
        Class code of each location (``class_values[code]`` is the class).
    class_values : list
    location_area : numpy.ndarray of shape (n,)
        Index of the Perception Area holding each location.
    location_size : numpy.ndarray of shape (n,)
        Area of each location's region, square metres.
    graph : AreaGraph
        The areas (sizes in robot-area units) and their neighbour relations.
    growth_radius : float
        Metres.
    robot_area : float
        Square metres of one robot-area unit.
    method : str
    cell_size : float
        Grid cell side in metres of the ``grid`` method.
    """

    xy: np.ndarray
    codes: np.ndarray
    class_values: list[Any]
    location_area: np.ndarray
    location_size: np.ndarray
    graph: AreaGraph
    growth_radius: float
    robot_area: float
    method: str = "exact"
    cell_size: float = 0.0
    _outlines: dict[float, list[list[np.ndarray]]] = field(default_factory=dict, repr=False)

    @property
    def n_locations(self) -> int:
        return len(self.xy)

    @property
    def n_areas(self) -> int:
        return self.graph.n_areas

    @property
    def labels(self) -> list[Any]:
        """The class of each location."""
        return [self.class_values[c] for c in self.codes.tolist()]

    @cached_property
    def areas(self) -> list[PerceptionArea]:
        """The Perception Areas, in index order."""
        order = np.argsort(self.location_area, kind="stable")
        bounds = np.searchsorted(self.location_area[order], np.arange(self.n_areas + 1))
        g = self.graph
        return [
            PerceptionArea(
                a, g.class_values[g.codes[a]], float(g.sizes[a]), order[bounds[a] : bounds[a + 1]]
            )
            for a in range(self.n_areas)
        ]

    def raster(
        self, cell_size: float | None = None, max_cells: int = 4_000_000
    ) -> tuple[np.ndarray, tuple[float, float, float, float]]:
        """The area index of each grid cell (-1 outside every region), for plots.

        Returns
        -------
        grid : numpy.ndarray of shape (rows, cols)
            Row 0 is the smallest y.
        extent : tuple
            ``(xmin, xmax, ymin, ymax)`` in metres, as matplotlib's ``imshow`` takes it.
        """
        c = cell_size or self.growth_radius / 25
        lo = self.xy.min(axis=0) - self.growth_radius
        hi = self.xy.max(axis=0) + self.growth_radius
        shape = np.maximum(np.ceil((hi - lo) / c).astype(int), 1)
        if shape[0] * shape[1] > max_cells:
            c = float(np.sqrt((hi - lo).prod() / max_cells)) * 1.001
            shape = np.maximum(np.ceil((hi - lo) / c).astype(int), 1)
        owner = _owners_on_grid(self.xy, self.growth_radius, lo, c, (0, shape[0]), (0, shape[1]))
        grid = np.where(owner >= 0, self.location_area[np.maximum(owner, 0)], -1)
        return grid, (lo[0], lo[0] + shape[0] * c, lo[1], lo[1] + shape[1] * c)

    def outlines(self, cell_size: float | None = None) -> list[list[np.ndarray]]:
        """Each area's outline: a list of closed polygons (k, 2) in metres, traced on a raster."""
        import cv2

        key = float(cell_size or 0.0)
        if key in self._outlines:
            return self._outlines[key]
        grid, (x0, x1, y0, y1) = self.raster(cell_size)
        sx = (x1 - x0) / grid.shape[1]
        sy = (y1 - y0) / grid.shape[0]
        result: list[list[np.ndarray]] = [[] for _ in range(self.n_areas)]
        for a in np.unique(grid[grid >= 0]).tolist():
            mask = (grid == a).astype(np.uint8)
            contours, _ = cv2.findContours(mask, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_SIMPLE)
            for cnt in contours:
                pts = cnt.reshape(-1, 2).astype(float)
                result[a].append(
                    np.column_stack([x0 + (pts[:, 0] + 0.5) * sx, y0 + (pts[:, 1] + 0.5) * sy])
                )
        self._outlines[key] = result
        return result


def _validate_path(xy: ArrayLike, labels: Sequence[Any] | np.ndarray | None) -> np.ndarray:
    try:
        pts = np.asarray(xy, dtype=float)
    except (TypeError, ValueError):
        raise InputError("locations must be numbers") from None
    if pts.ndim != 2 or pts.shape[1] != 2:
        raise InputError(f"locations must have shape (n, 2), got {pts.shape}")
    if len(pts) == 0:
        raise InputError("the path is empty")
    bad = ~np.isfinite(pts).all(axis=1)
    if bad.any():
        raise InputError(f"location {int(np.argmax(bad))} has a NaN or infinite coordinate")
    far = (np.abs(pts) > MAX_COORDINATE_M).any(axis=1)
    if far.any():
        raise InputError(
            f"location {int(np.argmax(far))} lies beyond ±{MAX_COORDINATE_M:g} m "
            f"({pts[int(np.argmax(far))].tolist()})"
        )
    if labels is not None and len(labels) != len(pts):
        raise InputError(f"{len(pts)} locations but {len(labels)} class labels")
    return pts


@dataclass(frozen=True)
class PathGeometry:
    """The class-independent part of an inference map: each location's region and contacts.

    Computing it is most of the cost of a map; a benchmark that classifies the same run many
    times computes it once (``path_geometry``) and passes it to ``build_inference_map``.

    Attributes
    ----------
    xy : numpy.ndarray of shape (n, 2)
        Locations, metres.
    growth_radius : float
        Metres.
    robot_area : float
        Square metres.
    method : str
    cell_size : float
        Metres.
    sizes_m2 : numpy.ndarray of shape (n,)
        Region area of each location, square metres.
    touch, overlap : numpy.ndarray of shape (k, 2)
        Location pairs whose regions touch, and those that share a boundary of positive length.
    """

    xy: np.ndarray
    growth_radius: float
    robot_area: float
    method: str
    cell_size: float
    sizes_m2: np.ndarray
    touch: np.ndarray
    overlap: np.ndarray


def path_geometry(
    xy: ArrayLike,
    growth_radius: float | None = None,
    robot_area: float = PIONEER_AREA_M2,
    method: str = "exact",
    cell_size: float | None = None,
) -> PathGeometry:
    """The regions of a path's locations, before classes are known (see ``build_inference_map``)."""
    pts = _validate_path(xy, None)
    if not (isinstance(robot_area, int | float) and math.isfinite(robot_area) and robot_area > 0):
        raise InputError(f"robot area must be a positive number of square metres, got {robot_area}")
    radius = robot_radius(robot_area) if growth_radius is None else float(growth_radius)
    if not math.isfinite(radius) or radius <= 0:
        raise InputError(f"growth radius must be a positive number of metres, got {growth_radius}")
    if radius > MAX_COORDINATE_M:
        raise InputError(
            f"growth radius {radius:g} m (from the robot area, or given) exceeds "
            f"{MAX_COORDINATE_M:g} m"
        )
    cell = radius / GRID_CELLS_PER_RADIUS if cell_size is None else float(cell_size)
    if not math.isfinite(cell) or cell <= 0:
        raise InputError(f"cell size must be a positive number of metres, got {cell_size}")
    if method == "exact":
        sizes_m2, touch, overlap = _regions_exact(pts, radius)
    elif method == "grid":
        extent = np.ptp(pts, axis=0) + 2 * radius
        cells = float(np.prod(np.ceil(extent / cell) + 1))
        if cells > MAX_GRID_CELLS:
            raise InputError(
                f"the grid method would need {cells:.3g} cells of {cell:g} m, more than "
                f"{MAX_GRID_CELLS:.0e}; use the exact method or a larger cell size"
            )
        sizes_m2, touch = _regions_grid(pts, radius, cell)
        overlap = touch
    else:
        raise InputError(f"unknown inference-map method {method!r} (use 'exact' or 'grid')")
    return PathGeometry(pts, radius, float(robot_area), method, cell, sizes_m2, touch, overlap)


def build_inference_map(
    xy: ArrayLike,
    labels: Sequence[Any] | np.ndarray,
    growth_radius: float | None = None,
    robot_area: float = PIONEER_AREA_M2,
    method: str = "exact",
    cell_size: float | None = None,
    geometry: PathGeometry | None = None,
) -> InferenceMap:
    """Build the inference map of a classified path.

    Parameters
    ----------
    xy : array_like of shape (n, 2)
        Locations in path order, metres (the robot's odometry).
    labels : sequence of length n
        The perception class of each location.
    growth_radius : float, optional
        Largest growth of a location, metres; defaults to the robot radius
        ``sqrt(robot_area / pi)``.
    robot_area : float
        The robot's footprint, square metres: one robot-area unit (default the Pioneer's 418 cm²).
    method : {"exact", "grid"}
        See the module notes.
    cell_size : float, optional
        Grid cell side, metres (default ``growth_radius / 50``).
    geometry : PathGeometry, optional
        The precomputed geometry of these locations (``path_geometry``); the geometry options
        above are then taken from it.

    Returns
    -------
    InferenceMap
    """
    if geometry is None:
        geometry = path_geometry(xy, growth_radius, robot_area, method, cell_size)
    elif not np.array_equal(geometry.xy, xy):
        raise InputError("the precomputed geometry belongs to other locations")
    g = geometry
    n = len(g.xy)
    if len(labels) != n:
        raise InputError(f"{n} locations but {len(labels)} class labels")
    codes, class_values = encode_classes(labels)
    merge = g.overlap[codes[g.overlap[:, 0]] == codes[g.overlap[:, 1]]]
    adjacency = coo_matrix((np.ones(len(merge)), (merge[:, 0], merge[:, 1])), shape=(n, n))
    n_areas, comp = connected_components(adjacency, directed=False)
    comp = _renumber_by_first(comp)
    area_codes = np.empty(n_areas, dtype=np.int64)
    area_codes[comp] = codes
    area_sizes = np.bincount(comp, weights=g.sizes_m2, minlength=n_areas) / g.robot_area
    consecutive = np.column_stack([comp[:-1], comp[1:]])
    pairs = np.concatenate([comp[g.touch], consecutive])
    pairs = pairs[pairs[:, 0] != pairs[:, 1]]
    graph = AreaGraph([class_values[c] for c in area_codes], area_sizes, pairs)
    return InferenceMap(
        g.xy,
        codes,
        class_values,
        comp,
        g.sizes_m2,
        graph,
        g.growth_radius,
        g.robot_area,
        g.method,
        g.cell_size,
    )


def _renumber_by_first(comp: np.ndarray) -> np.ndarray:
    """Renumber component labels in order of first appearance along the path."""
    _, first = np.unique(comp, return_index=True)
    order = np.argsort(first, kind="stable")
    rank = np.empty(len(order), dtype=np.int64)
    rank[order] = np.arange(len(order))
    return rank[comp]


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
