"""One definition of the criteria: the compiled search's f_area, the paper's values, map indices."""

import dataclasses

import numpy as np
import pytest

from lostmetric import _explore_kernel as kernel
from lostmetric.benchmark.config import PAPER_CRITERIA, Settings
from lostmetric.criteria import PIONEER_AREA_M2, AreaBand, LostCriteria, area_score, f_area
from lostmetric.errors import InputError
from lostmetric.formats import starmaze_graph
from lostmetric.inference_map import AreaGraph, build_inference_map
from lostmetric.localisation import _band_score, area_band
from lostmetric.metric import evaluate_graphs, evaluate_maps

CRITERIA = [
    LostCriteria(),
    LostCriteria.paper_figure4(),
    LostCriteria(omega=3.0, lam=1.7, t_w=0.2, t_lambda=7.0),
    LostCriteria(omega=0.0, lam=0.0, t_w=2.0, t_lambda=2.0),
]
AREAS = np.concatenate([np.linspace(0.0, 40.0, 4001), np.geomspace(1e-9, 1e4, 500), [0.5, 1.5]])


@pytest.mark.parametrize("criteria", CRITERIA)
def test_compiled_area_score_equals_criteria_exactly(criteria):
    band = criteria.band()
    arr = band.as_array()
    for y in AREAS.tolist():
        expected = area_score(y, criteria.omega, criteria.t_w, criteria.lam, criteria.t_lambda)
        assert kernel._score(y, arr, True) == expected
        assert _band_score(y, band) == expected
        assert kernel._score(y, arr, False) == _band_score(y, None) == -y


@pytest.mark.parametrize("criteria", CRITERIA)
def test_area_score_is_equation_2(criteria):
    # numpy's exp and math.exp may differ in the last bit; the formula is the same.
    band = criteria.band()
    scalar = np.array([band.score(y) for y in AREAS.tolist()])
    np.testing.assert_array_max_ulp(f_area(AREAS, criteria), scalar, maxulp=1)


def test_area_band_is_a_typed_view_of_the_criteria():
    c = LostCriteria(omega=2.0, lam=0.25, t_w=0.75, t_lambda=3.0)
    assert area_band(c) == c.band() == AreaBand(omega=2.0, t_w=0.75, lam=0.25, t_lambda=3.0)
    assert c.band().as_array().tolist() == [2.0, 0.75, 0.25, 3.0]


def test_paper_values_are_defined_once():
    assert PAPER_CRITERIA == dataclasses.asdict(LostCriteria())
    assert Settings().criteria == PAPER_CRITERIA
    assert Settings().resolve("camera", 0.04).robot_area == PIONEER_AREA_M2


def test_paths_of_a_second_graph_say_map_1():
    g0, g1 = starmaze_graph(9), AreaGraph([0, 1, 0, 1], [1.0, 1.0, 1.0, 1.0], [[0, 1], [1, 2]])
    result = evaluate_graphs([g0, g1], LostCriteria())
    expected = [0] * g0.n_areas + [1] * g1.n_areas
    assert [p.map for p in result.paths] == expected
    assert result.map_index.tolist() == expected


def test_paths_of_a_second_map_say_map_1():
    xy = np.column_stack([np.arange(30) * 0.05, np.zeros(30)])
    labels = (np.arange(30) // 5) % 2
    maps = [build_inference_map(xy, labels), build_inference_map(xy[:20], labels[:20])]
    result = evaluate_maps(maps, LostCriteria(), start_fraction=0.5)
    index = [p.map for p in result.paths]
    assert index == sorted(index) and set(index) == {0, 1}
    assert result.map_index.tolist() == index


# Boundary cases a mutation audit (session 20) found untested: each test fails for a mutant
# that the suite let pass before.
def test_step_limit_keeps_a_step_whose_f_steps_equals_the_floor():
    """theta^2 = 0.0081 is the floor: 12 steps (t_theta + 2) still qualify, though
    log(0.0081) / log(0.09) is 1.9999999999999996 in floating point."""
    from lostmetric.criteria import f_steps

    c = LostCriteria(theta=0.09, t_theta=10)
    assert c.max_steps(floor=0.09**2) == 12
    assert f_steps(12, c) >= 0.09**2 > f_steps(13, c)


def test_step_limit_edges_of_theta_and_t_theta():
    assert LostCriteria(theta=1.0).max_steps() == 1000  # f_steps never falls: the cap
    assert LostCriteria(theta=1.0).max_steps(cap=40) == 40
    assert LostCriteria(theta=0.0, t_theta=10.5).max_steps() == 10  # f_steps(11) = 0
    # a fractional t_theta: floor(t_theta + log(1e-3) / log(theta)), not floor(t_theta) + ...
    from lostmetric.criteria import f_steps

    for t_theta, expected in ((10.5, 76), (10.2, 75), (10.0, 75)):
        c = LostCriteria(theta=0.9, t_theta=t_theta)
        assert c.max_steps() == expected
        assert f_steps(expected, c) >= 1e-3 > f_steps(expected + 1, c)
    assert LostCriteria(theta=0.5, t_theta=10.5).max_steps() == 20  # 0.5^9.5 >= 1e-3


@pytest.mark.parametrize("field", ["lam", "omega", "t_w"])
def test_negative_rates_and_band_edges_are_refused(field):
    with pytest.raises(InputError, match="must be >= 0"):
        LostCriteria(**{field: -0.5})


def test_as_dict_names_lambda_as_the_paper_does():
    d = LostCriteria(lam=0.7).as_dict()
    assert d["lambda"] == 0.7 and "lam" not in d
    assert set(d) == {"omega", "lambda", "t_w", "t_lambda", "theta", "t_theta"}
