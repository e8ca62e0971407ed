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

Rooms: ``area_graph`` (``AreaGraph``), ``map`` (``InferenceMap``, ``build_inference_map``),
``exact`` and ``grid`` (the two geometries), ``raster`` (plot rasters and outlines). The public
names are re-exported here.
"""

from lostmetric.inference_map.area_graph import AreaGraph, encode_classes
from lostmetric.inference_map.exact import TOUCH_TOLERANCE
from lostmetric.inference_map.map import (
    GRID_CELLS_PER_RADIUS,
    MAX_COORDINATE_M,
    MAX_GRID_CELLS,
    InferenceMap,
    PathGeometry,
    PerceptionArea,
    build_inference_map,
    path_extent,
    path_geometry,
    radius_mismatch,
    robot_radius,
)

__all__ = [
    "GRID_CELLS_PER_RADIUS",
    "MAX_COORDINATE_M",
    "MAX_GRID_CELLS",
    "TOUCH_TOLERANCE",
    "AreaGraph",
    "InferenceMap",
    "PathGeometry",
    "PerceptionArea",
    "build_inference_map",
    "encode_classes",
    "path_extent",
    "path_geometry",
    "radius_mismatch",
    "robot_radius",
]
