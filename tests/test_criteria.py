"""One definition of the criteria: the compiled search's f_area, the paper's values, map indices."""

import dataclasses

import numpy as np
import pytest

from lostmetric import _explore_kernel as kernel
from lostmetric.benchmark.config import PAPER_CRITERIA, Settings
from lostmetric.criteria import PIONEER_AREA_M2, AreaBand, LostCriteria, area_score, f_area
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
    assert Settings().robot_area == PIONEER_AREA_M2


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
