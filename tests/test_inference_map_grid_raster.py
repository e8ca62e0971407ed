"""The grid and exact geometries, rasters, area graphs."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest

from lostmetric.errors import GrowthRadiusWarning, InputError
from lostmetric.inference_map import AreaGraph, build_inference_map, encode_classes
from lostmetric.inference_map.grid import _regions_grid
from lostmetric.inference_map.raster import area_outlines, area_raster

R = 1.0


def test_grid_samples_cell_centres_so_mirrored_locations_get_equal_areas():
    """Two locations of different classes, mirrored about x = 0.5, on a grid whose cells fit
    the extent exactly (62 x 40 cells of 0.05 m): cell centres are mirrored too, so the two
    regions hold the same number of cells."""
    xy = np.array([[0.0, 0.0], [1.0, 0.0]])
    for cell in (0.05, 0.1):
        imap = build_inference_map(xy, [0, 1], growth_radius=R, method="grid", cell_size=cell)
        a, b = imap.graph.sizes
        assert a == pytest.approx(b, rel=1e-12)
        mirrored = build_inference_map(
            xy[:, ::-1], [0, 1], growth_radius=R, method="grid", cell_size=cell
        )
        np.testing.assert_allclose(mirrored.graph.sizes, imap.graph.sizes, rtol=1e-12)


def test_grid_touching_is_found_across_rows_as_well_as_columns():
    """A and C touch across a horizontal boundary and are not consecutive; B is far away."""
    xy = np.array([[0.0, 0.0], [10.0, 0.0], [0.0, 1.5]])
    for method in ("exact", "grid"):
        imap = build_inference_map(xy, [0, 1, 2], growth_radius=R, method=method, cell_size=0.05)
        assert imap.graph.adjacency == [[1, 2], [0, 2], [0, 1]], method
        # the same path turned by 90 degrees: the boundary is now vertical
        turned = build_inference_map(
            xy[:, ::-1], [0, 1, 2], growth_radius=R, method=method, cell_size=0.05
        )
        assert turned.graph.adjacency == imap.graph.adjacency, method


def test_grid_areas_of_a_tall_map_in_several_tiles_match_one_tile():
    """Tiling is a memory bound only: a path taller than wide, cut into many small tiles,
    gives the sizes and touching pairs of a single tile."""
    rng = np.random.default_rng(0)
    xy = np.column_stack([rng.uniform(0, 1.0, 30), rng.uniform(0, 6.0, 30)])
    one_sizes, one_touch = _regions_grid(xy, 0.4, 0.02, tile=10_000)
    for tile in (7, 16, 33):
        sizes, touch = _regions_grid(xy, 0.4, 0.02, tile=tile)
        np.testing.assert_allclose(sizes, one_sizes, rtol=1e-12)
        assert {tuple(p) for p in np.sort(touch, axis=1)} == {
            tuple(p) for p in np.sort(one_touch, axis=1)
        }


def test_grid_single_location_area_converges_to_the_disc():
    for cell in (0.05, 0.02):
        imap = build_inference_map(
            np.zeros((1, 2)), [0], growth_radius=R, robot_area=1.0, method="grid", cell_size=cell
        )
        assert imap.graph.sizes[0] == pytest.approx(math.pi, rel=4 * cell)


def test_exact_square_lattice_diagonals_do_not_touch():
    """Four locations on a square, walked round its sides: the diagonal regions meet at one
    point (a zero-length Voronoi ridge), not along a stretch of ridge, so they do not touch."""
    xy = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
    for radius in (0.8, 2.0):
        with warnings.catch_warnings():  # 2 m is over the square's 1 m extent, on purpose
            warnings.simplefilter("ignore", GrowthRadiusWarning)
            imap = build_inference_map(xy, [0, 1, 2, 3], growth_radius=radius)
        edges = {tuple(e) for e in imap.graph.edges.tolist()}
        assert edges == {(0, 1), (1, 2), (2, 3), (0, 3)}, radius


def test_exact_one_location_is_the_disc_and_duplicates_share_it():
    one = build_inference_map(np.zeros((1, 2)), ["a"], growth_radius=0.5, robot_area=1.0)
    assert one.graph.sizes[0] == pytest.approx(math.pi * 0.25, rel=1e-12)
    three = build_inference_map(np.zeros((3, 2)), ["a", "a", "a"], growth_radius=0.5, robot_area=1)
    assert three.n_areas == 1 and three.graph.sizes[0] == pytest.approx(math.pi * 0.25)


def test_exact_sizes_follow_their_locations_when_duplicates_come_first():
    """A duplicate early in the path: each location's size is its own region's."""
    xy = np.array([[5.0, 0.0], [5.0, 0.0], [0.0, 0.0], [20.0, 0.0]])
    imap = build_inference_map(xy, [0, 1, 2, 3], growth_radius=R, robot_area=1.0)
    disc = math.pi
    np.testing.assert_allclose(imap.location_size, [disc, 0.0, disc, disc], rtol=1e-9)


def test_raster_default_cell_and_extent():
    """Default cell R/25; the extent is a whole number of cells of that side on both axes,
    starting at the locations' minimum minus R."""
    xy = np.array([[0.0, 0.0], [3.013, 1.007]])
    grid, (x0, x1, y0, y1) = area_raster(xy, np.array([0, 1]), 0.5)
    c = 0.5 / 25
    assert (x0, y0) == (-0.5, -0.5)
    assert grid.shape == (math.ceil(2.007 / c), math.ceil(4.013 / c))
    assert (x1 - x0) / grid.shape[1] == pytest.approx(c, rel=1e-9)
    assert (y1 - y0) / grid.shape[0] == pytest.approx(c, rel=1e-9)
    assert x1 >= 3.513 and y1 >= 1.507


def test_raster_respects_max_cells_and_marks_every_location():
    xy = np.array([[0.0, 0.0], [3.0, 1.0], [1.0, 0.5]])
    for max_cells in (500, 10_000, 77_777):
        grid, extent = area_raster(xy, np.array([0, 1, 2]), 0.5, max_cells=max_cells)
        # "coarsened to at most max_cells cells": up to rounding of each side to whole cells
        # (see test_raster_never_exceeds_max_cells for the exact bound, which fails)
        assert grid.size <= 1.1 * max_cells
        x0, x1, y0, y1 = extent
        sx, sy = (x1 - x0) / grid.shape[1], (y1 - y0) / grid.shape[0]
        assert sx == pytest.approx(sy)
        for k, (x, y) in enumerate(xy):
            assert grid[int((y - y0) // sy), int((x - x0) // sx)] == k


def test_raster_cell_of_a_location_holds_its_area_on_a_wide_map():
    xy = np.array([[0.0, 0.0], [4.0, 0.3]])
    grid, (x0, x1, y0, y1) = area_raster(xy, np.array([7, 3]), 0.4)
    sx, sy = (x1 - x0) / grid.shape[1], (y1 - y0) / grid.shape[0]
    for (x, y), a in zip(xy, (7, 3), strict=True):
        assert grid[int((y - y0) // sy), int((x - x0) // sx)] == a
    assert (grid == -1).any()


def test_outline_of_one_disc_is_centred_on_it():
    """The outline traced on the raster of one location is centred on the location (to a
    fraction of a cell) and spans the disc."""
    xy = np.array([[0.3, -0.2]])
    grid, extent = area_raster(xy, np.array([0]), 0.5, cell_size=0.01)
    (poly,) = area_outlines(grid, extent, 1)[0]
    centre = (poly.max(axis=0) + poly.min(axis=0)) / 2
    np.testing.assert_allclose(centre, xy[0], atol=0.002)  # a fifth of a cell
    np.testing.assert_allclose(poly.max(axis=0) - poly.min(axis=0), [1.0, 1.0], atol=0.03)


def test_outline_on_a_wide_raster_keeps_the_aspect():
    xy = np.array([[0.0, 0.0], [3.0, 0.0]])
    grid, extent = area_raster(xy, np.array([0, 1]), 0.5, cell_size=0.02)
    assert grid.shape[1] > 2 * grid.shape[0]
    polys = area_outlines(grid, extent, 2)
    for (x, _y), (poly,) in zip(xy, polys, strict=True):
        lo, hi = poly.min(axis=0), poly.max(axis=0)
        assert lo[0] - 0.03 <= x - 0.5 and x + 0.5 <= hi[0] + 0.03
        assert hi[1] - lo[1] == pytest.approx(1.0, abs=0.05)


def test_area_graph_refuses_labels_that_are_not_one_per_location():
    with pytest.raises(InputError, match="one per location"):
        encode_classes(np.zeros((3, 2), dtype=int))
    with pytest.raises(InputError, match="one per location"):
        AreaGraph(np.zeros((2, 2), dtype=int), [1.0, 1.0], [])


def test_area_graph_accepts_zero_sizes_and_refuses_mismatched_ids_and_sizes():
    g = AreaGraph(["a", "b"], [0.0, 1.0], [[0, 1]])  # documented: finite and >= 0
    assert g.sizes.tolist() == [0.0, 1.0]
    with pytest.raises(InputError, match="ids"):
        AreaGraph(["a", "b"], [1.0, 1.0], [[0, 1]], ids=["x"])
    with pytest.raises(InputError, match="sizes"):
        AreaGraph(["a", "b"], [1.0], [[0, 1]])


@pytest.mark.parametrize("edges", [[[0, 2]], [[-1, 0]], [[0.0, 1.0]], [[0, 1.5]]])
def test_area_graph_refuses_bad_edges(edges):
    with pytest.raises(InputError):
        AreaGraph(["a", "b"], [1.0, 1.0], edges)


def test_area_graph_neighbours_are_symmetric_and_merged():
    g = AreaGraph(list("abcd"), np.ones(4), [[0, 1], [1, 0], [2, 1], [3, 3], [0, 1]])
    assert g.edges.tolist() == [[0, 1], [1, 2]]
    assert g.adjacency == [[1], [0, 2], [1], []]
    indptr, indices = g.csr
    assert indptr.tolist() == [0, 1, 3, 4, 4] and indices.tolist() == [1, 0, 2, 1]


def test_integer_class_codes_keep_large_labels_distinct():
    codes, values = encode_classes(np.array([2**40, 7, 2**40 + 1, 7], dtype=np.int64))
    assert codes.tolist() == [0, 1, 2, 1] and values == [2**40, 7, 2**40 + 1]


def test_raster_never_exceeds_max_cells():
    """The docstring: the cell is "coarsened to at most ``max_cells`` cells"."""
    xy = np.array([[0.0, 0.0], [3.0, 1.0]])
    grid, _ = area_raster(xy, np.array([0, 1]), 0.5, max_cells=500)
    assert grid.size <= 500


@pytest.mark.parametrize("cells_per_diameter", [40.75, 41.0, 33.6, 25.25])
def test_grid_area_of_one_location_counts_the_cell_centres_inside_its_disc(cells_per_diameter):
    """The grid method samples the centres of square cells laid from (x - R, y - R): the
    area of a lone location is the number of those centres within R, times a cell, whatever
    the last partial row and column."""
    cell = 2 * R / cells_per_diameter
    k = np.arange(-2, int(cells_per_diameter) + 3)
    cx = (k + 0.5) * cell - R
    inside = np.add.outer(cx**2, cx**2) < R * R
    xy = np.array([[2.5, -1.25]])
    imap = build_inference_map(
        xy, [0], growth_radius=R, robot_area=1.0, method="grid", cell_size=cell
    )
    assert imap.graph.sizes[0] == pytest.approx(inside.sum() * cell * cell, rel=1e-12)


@pytest.mark.parametrize("method", ["exact", "grid"])
def test_regions_that_touch_nothing_neighbour_only_their_path_neighbours(method):
    """Far-apart locations: the only neighbours are consecutive ones (a chain), whatever lies
    outside every region."""
    xy = np.array([[0.0, 0.0], [5.0, 0.0], [5.0, 5.0], [0.0, 5.0], [2.5, 2.5]])
    imap = build_inference_map(xy, list("abcde"), growth_radius=R, method=method, cell_size=0.05)
    assert imap.graph.edges.tolist() == [[0, 1], [1, 2], [2, 3], [3, 4]]


def test_grid_touching_across_a_tile_edge_is_found():
    """Two regions whose common boundary (x = 0.5) is the edge between two tiles (column
    30 of cells of 0.05 m from x = -1): their touching is seen only across the tiles."""
    xy = np.array([[0.0, 0.0], [1.0, 0.0]])
    for tile in (30, 15, 10_000):
        sizes, touch = _regions_grid(xy, R, 0.05, tile=tile)
        assert np.sort(touch, axis=1).tolist() == [[0, 1]], tile
        assert sizes[0] == pytest.approx(sizes[1], rel=1e-12)


def test_raster_of_a_square_extent_fits_max_cells_exactly():
    """A lone location of R = 1.1 (a 2.2 m square) and max_cells = 900: 30 x 30 cells,
    not the 31 x 31 that sqrt(area / max_cells) gives after rounding."""
    grid, _ = area_raster(np.zeros((1, 2)), np.array([0]), 1.1, max_cells=900)
    assert grid.shape == (30, 30)
