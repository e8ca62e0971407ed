"""The inference map against closed forms, the grid reference, and the paper's rules."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from lostmetric.criteria import PIONEER_AREA_M2
from lostmetric.errors import InputError
from lostmetric.inference_map import AreaGraph, build_inference_map, robot_radius

R = robot_radius()


def corridor_area(n: int, spacing: float, r: float) -> float:
    """Union of n discs of radius r at equal spacing on a line (spacing < 2r), m²."""
    h = spacing / 2
    strip = 2 * (h * math.sqrt(r * r - h * h) + r * r * math.asin(h / r))
    return math.pi * r * r + (n - 1) * strip


def test_default_growth_radius_is_the_robot_radius():
    assert R == pytest.approx(math.sqrt(0.0418 / math.pi))
    imap = build_inference_map([[0.0, 0.0]], ["a"])
    assert imap.graph.sizes[0] == pytest.approx(1.0)  # one robot area
    assert imap.growth_radius == pytest.approx(R)


@pytest.mark.parametrize("method", ["exact", "grid"])
@pytest.mark.parametrize("spacing", [0.02, 0.05, 0.1])
def test_straight_corridor_closed_form(method, spacing):
    n = int(round(3.0 / spacing)) + 1
    xy = np.column_stack([np.arange(n) * spacing, np.zeros(n)])
    imap = build_inference_map(xy, [7] * n, method=method)
    expected = corridor_area(n, spacing, R) / PIONEER_AREA_M2
    assert imap.n_areas == 1
    tol = 1e-9 if method == "exact" else 0.01
    assert imap.graph.sizes[0] == pytest.approx(expected, rel=tol)


def test_corridor_rotated_is_the_same():
    n, d = 61, 0.05
    a = 0.7
    xy = np.column_stack([np.arange(n) * d * math.cos(a), np.arange(n) * d * math.sin(a)])
    imap = build_inference_map(xy + 3.0, [1] * n)
    assert imap.graph.sizes[0] == pytest.approx(corridor_area(n, d, R) / PIONEER_AREA_M2, rel=1e-9)


def test_alternating_classes_split_the_corridor_evenly():
    n, d = 40, 0.05
    xy = np.column_stack([np.arange(n) * d, np.zeros(n)])
    labels = np.repeat([0, 1], n // 2)
    imap = build_inference_map(xy, labels)
    assert imap.n_areas == 2
    # the boundary is the bisector between locations 19 and 20: sizes add up to the corridor
    assert imap.graph.sizes.sum() == pytest.approx(corridor_area(n, d, R) / PIONEER_AREA_M2)
    assert imap.graph.sizes[0] == pytest.approx(imap.graph.sizes[1])
    assert imap.graph.edges.tolist() == [[0, 1]]


def test_perceptual_aliasing_keeps_separate_areas():
    # same class at both ends, another class between, far apart: three areas, ends not merged
    xy = np.column_stack([np.arange(30) * 0.05, np.zeros(30)])
    labels = [0] * 10 + [1] * 10 + [0] * 10
    imap = build_inference_map(xy, labels)
    assert imap.n_areas == 3
    assert [a.label for a in imap.areas] == [0, 1, 0]
    assert sorted(map(tuple, imap.graph.edges.tolist())) == [(0, 1), (1, 2)]


@pytest.mark.filterwarnings("ignore::lostmetric.errors.GrowthRadiusWarning")  # sparse on purpose
def test_consecutive_locations_are_neighbours_even_apart():
    # a jump of 5 m along the path: regions never touch, yet the areas are neighbours
    imap = build_inference_map([[0, 0], [5, 0]], ["a", "b"])
    assert imap.n_areas == 2
    assert imap.graph.edges.tolist() == [[0, 1]]
    assert imap.graph.sizes.tolist() == pytest.approx([1.0, 1.0])


def test_touching_but_not_consecutive_areas_are_neighbours():
    # two parallel passes 0.15 m apart (< 2R): different classes touch across the gap
    x = np.arange(20) * 0.05
    xy = np.concatenate(
        [
            np.column_stack([x, np.zeros(20)]),
            np.column_stack([x[::-1], 5 + 0 * x]),
            np.column_stack([x, np.full(20, 0.15)]),
        ]
    )
    labels = ["a"] * 20 + ["b"] * 20 + ["c"] * 20
    imap = build_inference_map(xy, labels)
    edges = {tuple(e) for e in imap.graph.edges.tolist()}
    assert (0, 2) in edges  # a and c touch
    assert (0, 1) in edges and (1, 2) in edges  # along the path


def test_same_class_far_apart_not_merged_same_class_overlapping_merged():
    imap = build_inference_map([[0, 0], [1, 0], [1.1, 0]], [0, 0, 0])
    # 0 and 1 are 1 m apart: separate; 1 and 2 are 0.1 m apart: merged
    assert imap.n_areas == 2
    assert imap.location_area.tolist() == [0, 1, 1]


@pytest.mark.filterwarnings("ignore::lostmetric.errors.GrowthRadiusWarning")  # sparse on purpose
def test_tangent_regions_touch_but_do_not_merge():
    imap = build_inference_map([[0, 0], [5, 5], [2 * R, 0]], [0, 1, 0])
    assert imap.n_areas == 3
    assert (0, 2) in {tuple(e) for e in imap.graph.edges.tolist()}


def test_duplicate_locations():
    imap = build_inference_map([[0, 0], [0, 0], [0, 0]], [0, 0, 1])
    assert imap.n_areas == 2
    assert imap.graph.sizes.tolist() == pytest.approx([1.0, 0.0])  # a point area
    assert imap.graph.edges.tolist() == [[0, 1]]


@settings(max_examples=30, deadline=None)
@given(st.integers(0, 10_000), st.integers(2, 6))
def test_exact_agrees_with_the_grid_reference(seed, n_classes):
    rng = np.random.default_rng(seed)
    xy = np.cumsum(rng.normal(0, 0.06, (60, 2)), axis=0)
    labels = rng.integers(0, n_classes, 60)
    exact = build_inference_map(xy, labels)
    grid = build_inference_map(xy, labels, method="grid", cell_size=R / 60)
    # total covered area agrees closely; per-location sizes within a few cells
    assert grid.location_size.sum() == pytest.approx(exact.location_size.sum(), rel=0.01)
    assert np.abs(grid.location_size - exact.location_size).max() < 40 * (R / 60) ** 2 + 1e-4


@pytest.mark.filterwarnings("ignore::lostmetric.errors.GrowthRadiusWarning")  # sparse on purpose
def test_grid_memory_is_tiled_on_a_building_sized_map():
    # 100 m x 100 m: a dense grid at R/50 would be ~ 1.9e9 cells; tiles only cover the path
    rng = np.random.default_rng(3)
    xy = rng.uniform(0, 100, (40, 2))
    imap = build_inference_map(xy, rng.integers(0, 3, 40), method="grid", cell_size=R / 20)
    assert imap.graph.sizes.sum() == pytest.approx(40.0, rel=0.01)


def test_sizes_sum_to_the_union_of_discs():
    rng = np.random.default_rng(5)
    xy = np.cumsum(rng.normal(0, 0.05, (300, 2)), axis=0)
    one = build_inference_map(xy, [0] * 300)
    many = build_inference_map(xy, rng.integers(0, 5, 300))
    assert one.graph.sizes.sum() == pytest.approx(many.graph.sizes.sum(), rel=1e-9)


def test_outlines_enclose_each_area():
    xy = np.column_stack([np.arange(30) * 0.05, np.zeros(30)])
    imap = build_inference_map(xy, [0] * 10 + [1] * 10 + [0] * 10)
    outlines = imap.outlines()
    assert len(outlines) == 3
    for area, polys in zip(imap.areas, outlines, strict=True):
        assert polys
        xs = np.concatenate([p[:, 0] for p in polys])
        centre = imap.xy[area.locations].mean(axis=0)
        assert xs.min() <= centre[0] <= xs.max()


@pytest.mark.parametrize(
    "xy, labels, match",
    [
        ([], [], "empty"),
        ([[0, np.nan]], [1], "NaN or infinite"),
        ([[0, np.inf]], [1], "NaN or infinite"),
        ([[0, 0], [1, 1]], [1], "class labels"),
        ([[0, 0, 0]], [1], "shape"),
    ],
)
def test_bad_paths(xy, labels, match):
    with pytest.raises(InputError, match=match):
        build_inference_map(
            np.asarray(xy, dtype=float).reshape(-1, np.shape(xy)[-1] if len(xy) else 2), labels
        )


def test_bad_parameters():
    with pytest.raises(InputError):
        build_inference_map([[0, 0]], [1], growth_radius=-1)
    with pytest.raises(InputError):
        build_inference_map([[0, 0]], [1], robot_area=0)
    with pytest.raises(InputError):
        build_inference_map([[0, 0]], [1], method="magic")


def test_area_graph_validation():
    with pytest.raises(InputError):
        AreaGraph([0, 1], [1.0, -1.0], [])
    with pytest.raises(InputError):
        AreaGraph([0, 1], [1.0, 1.0], [[0, 2]])
    g = AreaGraph([0, 1, 0], [1, 1, 1], [[0, 1], [1, 0], [1, 2]])
    assert g.edges.tolist() == [[0, 1], [1, 2]]
    assert g.neighbours(1).tolist() == [0, 2]


def test_precomputed_geometry_gives_the_same_map():
    from lostmetric.inference_map import path_geometry

    rng = np.random.default_rng(9)
    xy = np.cumsum(rng.normal(0, 0.05, (400, 2)), axis=0)
    geometry = path_geometry(xy)
    for k in (2, 5, 40):
        labels = rng.integers(0, k, 400)
        a = build_inference_map(xy, labels)
        b = build_inference_map(xy, labels, geometry=geometry)
        np.testing.assert_array_equal(a.location_area, b.location_area)
        np.testing.assert_array_equal(a.graph.edges, b.graph.edges)
        np.testing.assert_allclose(a.graph.sizes, b.graph.sizes)
    with pytest.raises(InputError, match="other locations"):
        build_inference_map(xy[:-1], labels[:-1], geometry=geometry)


# Boundary cases a mutation audit (session 20) found untested.
def test_class_codes_follow_first_appearance_for_integer_and_text_labels():
    from lostmetric.inference_map.area_graph import encode_classes

    codes, values = encode_classes(np.array([5, 3, 5, 1]))
    assert codes.tolist() == [0, 1, 0, 2] and values == [5, 3, 1]
    text_codes, text_values = encode_classes(["5", "3", "5", "1"])
    assert text_codes.tolist() == codes.tolist() and text_values == ["5", "3", "1"]


def test_area_graph_drops_self_loops_and_refuses_nan_sizes():
    g = AreaGraph(["a", "b"], [1.0, 1.0], [[0, 0], [0, 1], [1, 1]])
    assert g.edges.tolist() == [[0, 1]] and list(g.adjacency[0]) == [1]
    with pytest.raises(InputError, match="finite and >= 0"):
        AreaGraph(["a", "b"], [1.0, float("nan")], [[0, 1]])


def test_a_robot_area_of_zero_is_refused():
    xy = np.column_stack([np.arange(5) * 0.05, np.zeros(5)])
    with pytest.raises(InputError, match="robot area must be a positive number"):
        build_inference_map(xy, [0, 0, 1, 1, 2], robot_area=0.0)


def test_each_perception_area_lists_exactly_its_locations():
    rng = np.random.default_rng(3)
    xy = np.cumsum(rng.normal(0, 0.04, (200, 2)), axis=0)
    imap = build_inference_map(xy, (np.arange(200) // 7) % 4)
    seen = np.concatenate([a.locations for a in imap.areas])
    assert sorted(seen.tolist()) == list(range(200))
    for a in imap.areas:
        assert len(a.locations) and np.all(imap.location_area[a.locations] == a.index)


def test_diagonal_corners_of_a_square_meet_at_a_point_and_do_not_touch():
    """Four locations on a square of side R: the Delaunay diagonal's Voronoi ridge has no length
    (both circumcentres are the square's centre), so the diagonal corners' regions share one
    point, not a stretch of ridge. The two b corners stay apart and a never neighbours c."""
    xy = np.array([[0.0, 0.0], [R, 0.0], [R, R], [0.0, R]]) + 5.0
    imap = build_inference_map(xy, ["a", "b", "c", "b"])
    assert imap.n_areas == 4
    codes = imap.graph.codes
    assert imap.graph.edges.tolist() == [[0, 1], [0, 3], [1, 2], [2, 3]]
    assert {tuple(sorted(codes[e])) for e in imap.graph.edges} == {(0, 1), (1, 2)}


def test_a_robot_area_in_square_centimetres_is_warned_about_not_taken():
    """418 (cm² given as m²) makes an 11.5 m radius: on a 2 m path every region would reach
    past the path; on a 20 m one with locations 1 cm apart each region would cover over a
    thousand of them. Either way the sizes are mostly ground the robot never saw."""
    import warnings

    from lostmetric.errors import GrowthRadiusWarning
    from lostmetric.inference_map import path_extent, path_geometry

    xy = np.c_[np.linspace(0, 2, 41), np.zeros(41)]
    assert path_extent(xy) == 2.0
    with pytest.warns(GrowthRadiusWarning, match=r"11\.5\d* m \(from the robot area of 418 m²"):
        build_inference_map(xy, [0] * 41, robot_area=418)
    with pytest.warns(GrowthRadiusWarning, match=r"3 m \(as given\).*extent of the path \(2 m\)"):
        path_geometry(xy, growth_radius=3.0)
    long = np.c_[np.arange(2001) * 0.01, np.zeros(2001)]
    with pytest.warns(
        GrowthRadiusWarning, match=r"1153 times the median location spacing.*0\.01 m"
    ):
        path_geometry(long, robot_area=418)
    cm = np.c_[np.arange(300) * 3.7, np.zeros(300)]  # a 5 Hz robot's centimetres read as m
    with pytest.warns(GrowthRadiusWarning, match=r"is 0.031 of the median location spacing"):
        path_geometry(cm)
    with warnings.catch_warnings():
        warnings.simplefilter("error", GrowthRadiusWarning)
        path_geometry(cm, growth_radius=0.19)  # 0.051 spacings: not under 0.05
        path_geometry(xy[::20])  # Carmen-like: 0.115 m at 1 m spacing, 0.115 spacings
        path_geometry(xy)  # the Pioneer's 0.115 m
        path_geometry(xy, growth_radius=2.0)  # equal to the extent: not larger
        path_geometry(long, growth_radius=0.99)  # 99 spacings: not over 100
        path_geometry(long)  # 11.5 spacings
        path_geometry(np.zeros((3, 2)), growth_radius=5.0)  # one point: nothing to compare
