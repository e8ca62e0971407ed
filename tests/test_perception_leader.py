"""Leader (Hartigan) perception module."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.distance import pdist
from sklearn.exceptions import NotFittedError

from lostmetric.errors import InputError
from lostmetric.perception import Leader
from lostmetric.perception.leader import (
    THRESHOLD_COVERAGE,
    THRESHOLD_SUBSAMPLE,
    default_threshold,
    fixed_threshold,
    uncovered_allowed,
)


def reference_leader(X: np.ndarray, threshold: float, n_max: int):
    """Plain-Python leader pass, written straight from Hartigan's description."""
    leaders: list[int] = []
    labels = []
    for i, x in enumerate(X):
        dists = [np.linalg.norm(x - X[j]) for j in leaders]
        if len(leaders) == n_max:
            labels.append(int(np.argmin(dists)))
            continue
        first = next((c for c, d in enumerate(dists) if d <= threshold), None)
        if first is None:
            leaders.append(i)
            labels.append(len(leaders) - 1)
        else:
            labels.append(first)
    return np.array(leaders), np.array(labels)


def column(*values: float) -> np.ndarray:
    return np.array(values, dtype=float)[:, None]


def test_closed_form_one_pass():
    est = Leader(n_classes=10, threshold=1.0).fit(column(0, 0.5, 3, 3.2, 10))
    np.testing.assert_array_equal(est.leader_indices_, [0, 2, 4])
    np.testing.assert_array_equal(est.labels_, [0, 0, 1, 1, 2])
    np.testing.assert_array_equal(est.cluster_centers_, column(0, 3, 10))


def test_joins_first_leader_within_threshold_but_predicts_nearest():
    X = column(0, 2, 1.5)
    est = Leader(n_classes=10, threshold=1.6).fit(X)
    np.testing.assert_array_equal(est.labels_, [0, 1, 0])
    np.testing.assert_array_equal(est.predict(column(1.5, -1, 2.1)), [1, 0, 1])


def test_nearest_leader_once_n_classes_exist():
    est = Leader(n_classes=2, threshold=1.0).fit(column(0, 5, 10, 4, 1.9))
    np.testing.assert_array_equal(est.leader_indices_, [0, 1])
    np.testing.assert_array_equal(est.labels_, [0, 1, 1, 1, 0])


def test_order_matters():
    X = column(0, 1, 2)
    assert Leader(n_classes=5, threshold=1.0).fit(X).leader_indices_.tolist() == [0, 2]
    assert Leader(n_classes=5, threshold=1.0).fit(X[::-1]).leader_indices_.tolist() == [0, 2]
    assert Leader(n_classes=5, threshold=1.0).fit(column(1, 0, 2)).leader_indices_.size == 1


@settings(max_examples=60, deadline=None)
@given(
    seed=st.integers(0, 2**31 - 1),
    n=st.integers(1, 60),
    d=st.integers(1, 40),
    n_max=st.integers(1, 12),
    scale=st.floats(0.0, 2.0),
)
def test_matches_reference_pass(seed, n, d, n_max, scale):
    X = np.random.default_rng(seed).normal(size=(n, d))
    threshold = scale * np.sqrt(d)
    est = Leader(n_classes=n_max, threshold=threshold).fit(X)
    leaders, labels = reference_leader(X, threshold, n_max)
    np.testing.assert_array_equal(est.leader_indices_, leaders)
    # fastmath may reorder sums, so only samples not on a threshold edge must agree
    dist = np.linalg.norm(X[:, None] - X[leaders][None], axis=2)
    clear = np.all(np.abs(dist - threshold) > 1e-9, axis=1)
    np.testing.assert_array_equal(est.labels_[clear], labels[clear])
    assert est.labels_.max() < n_max


def uncovered(X, threshold, n_max):
    leaders, _ = reference_leader(X, threshold, n_max)
    dist = np.linalg.norm(X[:, None] - X[leaders][None], axis=2).min(axis=1)
    return (dist > threshold).sum()


def test_default_threshold_rule():
    X = np.random.default_rng(1).normal(size=(5000, 8))
    sub = X[:: 5000 // THRESHOLD_SUBSAMPLE][:THRESHOLD_SUBSAMPLE]
    allowed = uncovered_allowed(len(sub))
    t = default_threshold(X, 20)
    assert uncovered(sub, t, 20) <= allowed
    assert uncovered(sub, t * (1 - 1.0001e-4), 20) > allowed  # bisected to 1e-4 of T
    assert Leader(n_classes=20, threshold="coverage").fit(X).threshold_ == t
    assert default_threshold(X[:5], 20) == 0.0
    assert default_threshold(np.ones((50, 3)), 2) == 0.0


def test_uncovered_allowed_is_ten_percent_rounded_down():
    assert THRESHOLD_COVERAGE == 0.9
    assert (1 - THRESHOLD_COVERAGE) * 2000 < 200  # the float product falls short of 200
    assert [uncovered_allowed(n) for n in (2000, 1999, 10, 19, 9, 0)] == [200, 199, 1, 1, 0, 0]


def test_default_threshold_ignores_a_few_outliers():
    X = np.random.default_rng(5).normal(size=(1000, 8))
    t = default_threshold(X, 20)
    X[::50] += 1000.0  # 2 % far outliers
    assert default_threshold(X, 20) < 2 * t


def test_default_threshold_covers_the_data():
    X = np.random.default_rng(2).normal(size=(4000, 16))
    est = Leader(n_classes=50, threshold="coverage").fit(X)
    assert est.leader_indices_.size == 50
    dist = np.linalg.norm(X[:, None] - est.cluster_centers_[None], axis=2).min(axis=1)
    assert (dist <= est.threshold_).mean() >= THRESHOLD_COVERAGE - 0.03
    half = Leader(n_classes=50, threshold=0.5 * est.threshold_).fit(X)
    dist = np.linalg.norm(X[:, None] - half.cluster_centers_[None], axis=2).min(axis=1)
    assert (dist <= half.threshold_).mean() < 0.5


@pytest.mark.parametrize(
    ("kwargs", "X", "match"),
    [
        ({}, [[0.0, np.nan]], "NaN"),
        ({}, [[0.0, np.inf]], "infinity"),
        ({"n_classes": 0}, [[0.0]], "n_classes must be >= 1"),
        ({"n_classes": 2.5}, [[0.0]], "n_classes must be an integer"),
        ({"threshold": -1.0}, [[0.0]], "threshold must be >= 0"),
    ],
)
def test_bad_input(kwargs, X, match):
    with pytest.raises(InputError, match=match):
        Leader(**kwargs).fit(X)


def test_predict_errors():
    with pytest.raises(NotFittedError):
        Leader().predict([[0.0, 1.0]])
    est = Leader(n_classes=2).fit(np.arange(12.0).reshape(4, 3))
    with pytest.raises(InputError, match="3 features"):
        est.predict(np.zeros((2, 5)))


def test_fixed_threshold_is_half_the_median_distance_and_independent_of_n():
    X = np.random.default_rng(7).normal(size=(3000, 6))
    sub = X[:: 3000 // THRESHOLD_SUBSAMPLE][:THRESHOLD_SUBSAMPLE]
    expected = 0.5 * np.median(pdist(sub))
    ten, fifty = Leader(n_classes=10).fit(X), Leader(n_classes=50).fit(X)
    assert ten.threshold_ == fifty.threshold_ == pytest.approx(expected, rel=1e-12)
    assert fixed_threshold(X) == ten.threshold_
    assert fixed_threshold(X[:1]) == 0.0 and fixed_threshold(np.ones((40, 3))) == 0.0


def test_n_only_caps_the_leaders_of_the_fixed_threshold():
    X = np.random.default_rng(8).normal(size=(2000, 4))
    free = Leader(n_classes=len(X)).fit(X)
    k = free.n_leaders_
    assert 1 < k < len(X) and free.leader_indices_.size == k
    capped = Leader(n_classes=k // 2).fit(X)
    assert capped.n_leaders_ == k // 2
    assert capped.leader_indices_.tolist() == free.leader_indices_[: k // 2].tolist()
    assert Leader(n_classes=k + 50).fit(X).leader_indices_.tolist() == free.leader_indices_.tolist()


def test_the_row_after_the_last_leader_is_assigned_to_its_nearest_leader():
    """Cap N = 2 reached at row 1 of 3: row 2 (at 9) joins the nearer leader (at 10), also
    when it is the only row left after the pass stops."""
    x = np.array([[0.0], [10.0], [9.0]])
    leader = Leader(n_classes=2, threshold=1.0).fit(x)
    assert leader.n_leaders_ == 2 and leader.labels_.tolist() == [0, 1, 1]
    assert leader.predict(x).tolist() == [0, 1, 1]


def test_a_sample_exactly_at_the_threshold_joins_and_one_beyond_does_not():
    """Within distance T joins (docs/perception.md). The distance is summed 16 features at a
    time with an early exit; a sample whose first 16 features alone reach T but whose 17th adds
    more is beyond T and must lead (an early exit at >= T would let it join)."""
    at = np.array([[0.0] * 17, [1.0] + [0.0] * 16])
    assert Leader(n_classes=5, threshold=1.0).fit(at).n_leaders_ == 1
    beyond = np.array([[0.0] * 17, [1.0] + [0.0] * 15 + [1.0]])
    assert Leader(n_classes=5, threshold=1.0).fit(beyond).n_leaders_ == 2
