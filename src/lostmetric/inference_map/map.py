"""The inference map of a classified path: its Perception Areas, sizes and neighbours.

``path_geometry`` computes each location's region (``exact`` or ``grid`` geometry, see the
package notes); ``build_inference_map`` merges same-class regions that overlap into areas.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Sequence
from dataclasses import dataclass, field
from functools import cached_property
from typing import Any

import numpy as np
from numpy.typing import ArrayLike
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from lostmetric.arrays import MAX_COORDINATE_M, median_spacing
from lostmetric.criteria import PIONEER_AREA_M2
from lostmetric.errors import GrowthRadiusWarning, InputError, counted, is_finite_real, is_real
from lostmetric.inference_map.area_graph import AreaGraph, encode_classes
from lostmetric.inference_map.exact import _regions_exact
from lostmetric.inference_map.grid import _regions_grid
from lostmetric.inference_map.raster import area_outlines, area_raster

GRID_CELLS_PER_RADIUS = 50
"""Default grid cell side is ``R / 50``: corridor areas within 1% of the exact value."""

MIN_GROWTH_RADIUS_M = 1e-6
"""Smallest growth radius, metres (a micrometre): below it the regions' areas lose their
precision and, far below, underflow to 0."""

MAX_RADIUS_SPACINGS = 100
"""A growth radius over this many median location spacings draws a `GrowthRadiusWarning`: an
area in cm² given as m² makes the radius 100 times the meant one (the paper's robot radius is
3.1 spacings of the simulated 5 Hz lab, 0.1-0.2 of the Carmen logs)."""

MIN_RADIUS_SPACINGS = 0.05
"""A growth radius under this many median location spacings draws a `GrowthRadiusWarning`:
coordinates in cm read as metres make the spacing 100 times too large (the Carmen logs' 0.1-0.2
spacings at the robot scale are the sparsest real data here)."""

MAX_GRID_CELLS = 10**9
"""The ``grid`` method refuses a bounding box of more than 10⁹ cells (at the default cell size
R/50, a building about 70 m × 70 m); use the ``exact`` method, or a larger ``cell_size``."""


def robot_radius(robot_area: float = PIONEER_AREA_M2) -> float:
    """Radius in metres of a disc of ``robot_area`` square metres: the default growth radius."""
    return math.sqrt(robot_area / math.pi)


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

    def __repr__(self) -> str:
        return (
            f"PerceptionArea(index={self.index}, label={self.label!r}, size={self.size:.4g}, "
            f"{counted(len(self.locations), 'location')})"
        )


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

    def __repr__(self) -> str:
        return (
            f"InferenceMap({counted(self.n_locations, 'location')}, "
            f"{counted(self.n_areas, 'area')}, "
            f"{counted(len(self.class_values), 'class', 'classes')}, "
            f"{counted(len(self.graph.edges), 'edge')}, method={self.method!r}, "
            f"growth_radius={self.growth_radius:.4g})"
        )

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
        """Area index of each grid cell and the extent in metres, for plots (``area_raster``)."""
        return area_raster(self.xy, self.location_area, self.growth_radius, cell_size, max_cells)

    def outlines(self, cell_size: float | None = None) -> list[list[np.ndarray]]:
        """Each area's outline: a list of closed polygons (k, 2) in metres, traced on a raster."""
        key = float(cell_size or 0.0)
        if key not in self._outlines:
            self._outlines[key] = area_outlines(*self.raster(cell_size), self.n_areas)
        return self._outlines[key]


def _validate_path(xy: ArrayLike, labels: Sequence[Any] | np.ndarray | None) -> np.ndarray:
    try:
        if np.iscomplexobj(xy):
            raise TypeError("complex")
        pts = np.asarray(xy, dtype=float)
    except (TypeError, ValueError):
        raise InputError("locations must be real numbers") from None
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

    def __repr__(self) -> str:
        return (
            f"PathGeometry({counted(len(self.xy), 'location')}, "
            f"{counted(len(self.touch), 'touching pair')}, "
            f"{counted(len(self.overlap), 'overlapping pair')}, method={self.method!r}, "
            f"growth_radius={self.growth_radius:.4g})"
        )


def path_extent(xy: ArrayLike) -> float:
    """The longer side (metres) of the bounding box of a path's locations x, y (0 for none)."""
    pts = np.asarray(xy, dtype=float).reshape(-1, 2)
    return float(np.ptp(pts, axis=0).max()) if len(pts) else 0.0


def radius_mismatch(
    radius: float,
    extent: float,
    spacing: float,
    robot_area: float,
    from_area: bool,
    where: str = "the path",
) -> str | None:
    """The warning for a growth radius (metres) that does not fit its path, else None.

    Too large: over a path's ``extent`` (metres, `path_extent`) or over `MAX_RADIUS_SPACINGS`
    times the median ``spacing`` of its locations (metres, `median_spacing`); every region then
    reaches past the whole path, or covers hundreds of locations, so the areas' sizes are mostly
    ground the robot never saw (a robot area in cm², most often). Too small: under
    `MIN_RADIUS_SPACINGS` spacings; every location is then an isolated disc (coordinates in cm,
    most often). ``from_area`` says the radius came from ``robot_area`` (square metres). A path
    at one point is not warned about.
    """
    too_large = True
    if extent > 0 and radius > extent:
        what = (
            f"is larger than the extent of {where} ({extent:.3g} m): every region reaches past "
            "the whole path"
        )
    elif spacing > 0 and radius > MAX_RADIUS_SPACINGS * spacing:
        what = (
            f"is {radius / spacing:.0f} times the median location spacing of {where} "
            f"({spacing:.3g} m): each region covers hundreds of locations"
        )
    elif spacing > 0 and radius < MIN_RADIUS_SPACINGS * spacing:
        too_large = False
        what = (
            f"is {radius / spacing:.2g} of the median location spacing of {where} "
            f"({spacing:.3g} m): every location is an isolated disc (are the coordinates in "
            "metres? a sparse log needs a larger growth radius)"
        )
    else:
        return None
    if not from_area:
        cause = "as given"
    elif too_large:  # the area's unit is the likely mistake
        cause = f"from the robot area of {robot_area:g} m², is that square metres?"
    else:
        cause = "from the robot area"
    return f"growth radius {radius:g} m ({cause}) {what}"


def path_geometry(
    xy: ArrayLike,
    growth_radius: float | None = None,
    robot_area: float = PIONEER_AREA_M2,
    method: str = "exact",
    cell_size: float | None = None,
) -> PathGeometry:
    """The regions of a path's locations, before classes are known (see ``build_inference_map``)."""
    pts = _validate_path(xy, None)
    if not (is_finite_real(robot_area) and robot_area > 0):
        raise InputError(f"robot area must be a positive number of square metres, got {robot_area}")
    robot_area = float(robot_area)
    for name, value in (("growth radius", growth_radius), ("cell size", cell_size)):
        if value is not None and not is_real(value):
            raise InputError(f"{name} must be a number of metres, got {value!r}")
    radius = robot_radius(robot_area) if growth_radius is None else float(growth_radius)
    if not math.isfinite(radius) or radius <= 0:
        raise InputError(f"growth radius must be a positive number of metres, got {growth_radius}")
    if radius > MAX_COORDINATE_M:
        raise InputError(
            f"growth radius {radius:g} m (from the robot area, or given) exceeds "
            f"{MAX_COORDINATE_M:g} m"
        )
    if radius < MIN_GROWTH_RADIUS_M:
        raise InputError(
            f"growth radius {radius:g} m (from the robot area, or given) is below "
            f"{MIN_GROWTH_RADIUS_M:g} m: its region areas would underflow"
        )
    cell = radius / GRID_CELLS_PER_RADIUS if cell_size is None else float(cell_size)
    if not math.isfinite(cell) or cell <= 0:
        raise InputError(f"cell size must be a positive number of metres, got {cell_size}")
    if method == "grid" and cell > radius:
        raise InputError(
            f"cell size {cell:g} m is larger than the growth radius {radius:g} m: the grid "
            f"cannot draw the regions (the default is R/{GRID_CELLS_PER_RADIUS})"
        )
    message = radius_mismatch(
        radius, path_extent(pts), median_spacing([pts]), robot_area, growth_radius is None
    )
    if message:
        warnings.warn(message, GrowthRadiusWarning, stacklevel=2)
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
    codes, class_values = encode_classes(labels)
    if len(codes) != n:
        raise InputError(f"{n} locations but {len(codes)} class labels")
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
