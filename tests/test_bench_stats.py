"""Bootstrap intervals and paired tests against scipy and the docs."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import stats

from lostmetric.benchmark.stats import bootstrap_rmse, paired_comparison
from lostmetric.metric import rmse


def _rmse_stat(errors, axis=-1):
    return np.sqrt(np.mean(errors, axis=axis))


@pytest.mark.parametrize("confidence, seed", [(0.95, 0), (0.5, 3), (0.99, 11)])
def test_bootstrap_rmse_is_scipys_bca_interval(confidence, seed):
    """One seed row: the documented BCa interval of sqrt(mean((1 - f)^2)), resampling paths
    with the given confidence and seed, exactly as scipy computes it on the squared errors."""
    rng = np.random.default_rng(42)
    scores = rng.beta(2, 2, 120)
    errors = (1 - scores) ** 2
    ref = stats.bootstrap(
        (errors,),
        _rmse_stat,
        vectorized=True,
        confidence_level=confidence,
        n_resamples=2000,
        method="BCa",
        batch=250,
        rng=np.random.default_rng(seed),
    ).confidence_interval
    low, high = bootstrap_rmse(scores, confidence=confidence, seed=seed)
    assert low == pytest.approx(ref.low, rel=1e-9)
    assert high == pytest.approx(ref.high, rel=1e-9)


def test_bootstrap_rmse_confidence_orders_the_intervals():
    rng = np.random.default_rng(5)
    scores = rng.uniform(size=200)
    lo50, hi50 = bootstrap_rmse(scores, confidence=0.5, seed=1)
    lo95, hi95 = bootstrap_rmse(scores, confidence=0.95, seed=1)
    lo99, hi99 = bootstrap_rmse(scores, confidence=0.99, seed=1)
    assert lo99 < lo95 < lo50 < hi50 < hi95 < hi99


def test_bootstrap_rmse_non_finite_scores_count_as_lost():
    """docs/core.md: a path that does not localise scores 0; so does NaN."""
    assert bootstrap_rmse(np.array([0.0, np.nan, 0.0, np.inf])) == (1.0, 1.0)
    rng = np.random.default_rng(8)
    scores = rng.uniform(size=80)
    holed = scores.copy()
    holed[::7] = np.nan
    zeroed = np.where(np.isnan(holed), 0.0, holed)
    assert bootstrap_rmse(holed, seed=2) == bootstrap_rmse(zeroed, seed=2)
    low, high = bootstrap_rmse(holed, seed=2)
    assert low < rmse(holed) < high


def test_bootstrap_rmse_averages_the_seeds_rmses():
    """Rows are seeds: the statistic is the mean over seeds of each seed's RMSE."""
    scores = np.vstack([np.ones(10), np.zeros(10)])  # RMSE 0 and 1: mean 0.5
    assert bootstrap_rmse(scores) == (0.5, 0.5)
    c = paired_comparison(scores, np.zeros((2, 10)))
    assert c.rmse_a == 0.5 and c.rmse_b == 1.0 and c.difference == 0.5


def test_paired_interval_is_scipys_percentile_interval_of_the_difference():
    rng = np.random.default_rng(3)
    a, b = rng.uniform(size=150), rng.uniform(size=150)
    ea, eb = (1 - a) ** 2, (1 - b) ** 2
    for confidence, seed in ((0.95, 0), (0.6, 4)):
        ref = stats.bootstrap(
            (ea, eb),
            lambda x, y, axis=-1: _rmse_stat(y, axis) - _rmse_stat(x, axis),
            paired=True,
            vectorized=True,
            confidence_level=confidence,
            n_resamples=2000,
            method="percentile",
            batch=250,
            rng=np.random.default_rng(seed),
        ).confidence_interval
        c = paired_comparison(a, b, confidence=confidence, seed=seed)
        assert c.ci_low == pytest.approx(ref.low, rel=1e-9)
        assert c.ci_high == pytest.approx(ref.high, rel=1e-9)


def test_paired_p_value_is_two_sided_and_symmetric():
    """A two-sided sign-flip test: swapping the methods changes the sign of the mean
    difference, not the p-value."""
    rng = np.random.default_rng(1)
    base = rng.uniform(size=60)
    better = np.clip(base + rng.normal(0.05, 0.2, 60), 0, 1)
    ab, ba = paired_comparison(better, base), paired_comparison(base, better)
    assert ab.difference == -ba.difference > 0
    assert 0.02 < ab.p_value < 0.3  # a moderate effect: neither tail's p-value
    assert ab.p_value == pytest.approx(ba.p_value, abs=0.01)


def test_paired_constant_improvement_is_significant():
    """Every path better by the same amount: the sign-flip test's p is tiny, not 1."""
    a, b = np.full(40, 0.9), np.full(40, 0.5)
    c = paired_comparison(a, b)
    assert c.difference == pytest.approx(0.4)
    assert c.p_value < 0.001 and c.significant
