"""Equations (1)-(4) at hand-computed points, and the criteria."""

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from lostmetric.criteria import LostCriteria, f_area, f_lost, f_steps
from lostmetric.errors import InputError
from lostmetric.metric import rmse

C = LostCriteria()


def test_defaults_are_the_papers_benchmark_criteria():
    assert (C.omega, C.lam, C.t_w, C.t_lambda, C.theta, C.t_theta) == (5.0, 0.5, 0.5, 1.5, 0.9, 10)
    f4 = LostCriteria.paper_figure4()
    assert (f4.t_w, f4.t_lambda) == (1.0, 10.0)


def test_equation_1_steps():
    assert f_steps(1, C) == 1.0
    assert f_steps(10, C) == 1.0
    assert f_steps(11, C) == pytest.approx(0.9)
    assert f_steps(15, C) == pytest.approx(0.9**5)
    zero_tol = LostCriteria(theta=0.0, t_theta=5)
    assert f_steps(5, zero_tol) == 1.0 and f_steps(6, zero_tol) == 0.0


def test_equation_2_as_the_text_describes():
    # inside the ideal band [t_w, t_lambda]
    assert f_area([0.5, 1.0, 1.5], C).tolist() == [1.0, 1.0, 1.0]
    # below t_w: exp(-omega (t_w - y)); 0.3 -> exp(-5 * 0.2) = exp(-1)
    assert f_area(0.3, C) == pytest.approx(math.exp(-1.0))
    # above t_lambda: exp(-lambda (y - t_lambda)); 3.5 -> exp(-0.5 * 2) = exp(-1)
    assert f_area(3.5, C) == pytest.approx(math.exp(-1.0))
    # the printed (swapped) equation would give exp(-5 * (0.5 - 3.5)) > 1 here
    assert f_area(3.5, C) < 1


def test_equation_3_is_the_product():
    assert f_lost(12, 3.5, C) == pytest.approx(0.81 * math.exp(-1))


def test_infinite_and_undefined_score_zero():
    assert f_steps(np.inf, C) == 0.0
    assert f_area(np.inf, C) == 0.0
    assert f_lost(np.nan, 1.0, C) == 0.0
    assert f_lost(3, np.nan, C) == 0.0


def test_equation_4_rmse():
    assert rmse([1.0, 1.0]) == 0.0
    assert rmse([0.0, 0.0, 0.0]) == 1.0
    assert rmse([1.0, 0.0]) == pytest.approx(math.sqrt(0.5))
    assert rmse([0.5, 0.9, np.nan]) == pytest.approx(math.sqrt((0.25 + 0.01 + 1) / 3))
    with pytest.raises(InputError):
        rmse([])


def test_vectorised_over_arrays():
    x = np.array([[1, 11], [12, 20]])
    y = np.array([[1.0, 0.3], [3.5, 1.0]])
    out = f_lost(x, y, C)
    assert out.shape == (2, 2)
    assert out[0, 1] == pytest.approx(0.9 * math.exp(-1))


@given(st.floats(0, 1e6), st.floats(0, 1e6))
def test_range_is_unit_interval(x, y):
    v = float(f_lost(x, y, C))
    assert 0.0 <= v <= 1.0


def test_step_limit_is_where_f_steps_falls_below_1e_3():
    limit = C.max_steps()
    assert f_steps(limit, C) >= 1e-3 > f_steps(limit + 1, C)
    assert LostCriteria(theta=0).max_steps() == 10


def test_overrides_and_validation():
    c = C.with_overrides(["omega=2", "lambda=1"])
    assert (c.omega, c.lam) == (2.0, 1.0)
    with pytest.raises(InputError, match="unknown criterion"):
        C.with_overrides(["bogus=1"])
    with pytest.raises(InputError, match="name=value"):
        C.with_overrides(["omega"])
    with pytest.raises(InputError):
        LostCriteria(t_w=2, t_lambda=1)
    with pytest.raises(InputError):
        LostCriteria(omega=float("nan"))


@pytest.mark.parametrize("bad", [0, -1, 1.5, 2**62 + 1, 10**30, True, "7", float("nan")])
def test_step_limit_refuses_what_the_compiled_search_cannot_count(bad):
    from lostmetric.metric import step_limit

    with pytest.raises(InputError, match="step limit must be an integer from 1 to"):
        step_limit(LostCriteria(), bad)


def test_step_limit_takes_integers_up_to_the_budget_cap():
    from lostmetric.localisation import MAX_BUDGET
    from lostmetric.metric import step_limit

    assert step_limit(LostCriteria(), 5.0) == 5
    assert step_limit(LostCriteria(), np.int64(12)) == 12
    assert step_limit(LostCriteria(), MAX_BUDGET) == MAX_BUDGET
    assert step_limit(LostCriteria(), None) == LostCriteria().max_steps()


# Boundary cases a mutation audit (session 20) found untested.
def test_start_count_rounds_the_fraction_and_honours_at_least():
    from lostmetric.metric import start_count

    assert start_count(19, 0.1) == 2  # round(1.9), not int(1.9)
    assert start_count(100, 0.1, at_least=30) == 30
    assert start_count(20, 0.1, at_least=30) == 20  # never more than the locations
    assert start_count(3, 0.01) == 1


def test_starts_are_sorted_distinct_locations():
    from lostmetric.metric import choose_starts

    starts = choose_starts(1000, 0.1, np.random.default_rng(5))
    assert len(starts) == 100 and len(set(starts.tolist())) == 100
    assert np.all(np.diff(starts) > 0)


def _line_map(n: int, offset: float):
    from lostmetric.inference_map import build_inference_map

    xy = np.column_stack([offset + np.arange(n) * 0.05, np.zeros(n)])
    return build_inference_map(xy, (np.arange(n) // 5) % 3)


def test_min_starts_are_shared_out_rounding_up_and_n_areas_add_up():
    """Maps of 10 and 20 locations, at least 10 starts: ceil(10 * 10 / 30) = 4 and
    ceil(10 * 20 / 30) = 7 starts (a floor would give 3 and 6)."""
    from lostmetric.metric import evaluate_maps

    maps = [_line_map(10, 0.0), _line_map(20, 5.0)]
    result = evaluate_maps(maps, LostCriteria(), start_fraction=0.01, min_starts=10, threads=1)
    assert [sum(p.map == m for p in result.paths) for m in (0, 1)] == [4, 7]
    assert result.n_areas == maps[0].n_areas + maps[1].n_areas


def test_mean_area_and_mean_steps_are_of_the_localised_paths():
    from lostmetric.inference_map import AreaGraph
    from lostmetric.metric import evaluate_graphs

    # a unique centre (1 step, area 2.5) and two twins that never localise
    g = AreaGraph(["c", "a", "a"], [2.5, 0.5, 0.5], [[0, 1], [0, 2]])
    r = evaluate_graphs([g], LostCriteria(), "where-was-i")
    assert r.localised_fraction == pytest.approx(1 / 3)
    assert r.mean_steps == 1.0 and r.mean_area == 2.5
