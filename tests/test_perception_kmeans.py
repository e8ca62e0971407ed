"""K-Means perception module: a thin wrapper of scikit-learn's KMeans."""

from __future__ import annotations

import numpy as np
import pytest
from sklearn.cluster import KMeans
from sklearn.datasets import make_blobs
from sklearn.exceptions import NotFittedError

from lostmetric.errors import InputError
from lostmetric.perception import KMeansModule


def test_same_result_as_sklearn():
    X, _ = make_blobs(500, n_features=16, centers=6, random_state=0)
    est = KMeansModule(n_classes=6, random_state=3).fit(X)
    ref = KMeans(n_clusters=6, n_init=1, random_state=3).fit(X)
    np.testing.assert_array_equal(est.cluster_centers_, ref.cluster_centers_)
    np.testing.assert_array_equal(est.labels_, ref.labels_)
    np.testing.assert_array_equal(est.predict(X[:50]), ref.predict(X[:50]))
    assert est.inertia_ == pytest.approx(ref.inertia_)


def test_recovers_separated_classes():
    X, y = make_blobs(300, n_features=2, centers=[[0, 0], [10, 0], [0, 10]], random_state=0)
    labels = KMeansModule(n_classes=3, random_state=0).fit_predict(X)
    assert {frozenset(np.flatnonzero(labels == c)) for c in range(3)} == {
        frozenset(np.flatnonzero(y == c)) for c in range(3)
    }


@pytest.mark.parametrize(
    ("kwargs", "X", "match"),
    [
        ({"n_classes": 0}, np.zeros((5, 2)), "n_classes must be >= 1"),
        ({"n_classes": 6}, np.zeros((5, 2)), "n_samples=5 should be >= n_classes=6"),
        ({}, [[np.inf, 0.0]] * 9, "infinity"),
        ({"n_classes": 2, "max_iter": 0}, np.zeros((5, 2)), "max_iter"),
    ],
)
def test_bad_input(kwargs, X, match):
    with pytest.raises(InputError, match=match):
        KMeansModule(**kwargs).fit(X)


def test_predict_errors():
    with pytest.raises(NotFittedError):
        KMeansModule().predict(np.zeros((2, 2)))
    est = KMeansModule(n_classes=2, random_state=0).fit(
        np.random.default_rng(0).normal(size=(9, 2))
    )
    with pytest.raises(InputError, match="2 features"):
        est.predict(np.zeros((1, 3)))


def test_macqueen_moves_each_centre_to_the_running_mean_of_its_samples():
    """Two 1-D clusters {0, 1, 2} and {10, 11, 12}, interleaved: whichever sample of each
    cluster k-means++ seeds with, the sequential pass leaves each centre at its cluster's mean."""
    x = np.array([[0.0], [10.0], [1.0], [11.0], [2.0], [12.0]])
    for seed in range(5):
        km = KMeansModule(n_classes=2, algorithm="macqueen", random_state=seed).fit(x)
        assert sorted(km.cluster_centers_.ravel().tolist()) == [1.0, 11.0]
        assert km.n_iter_ == 1 and km.kmeans_ is None
        low = int(np.argmin(km.cluster_centers_.ravel()))
        assert km.labels_.tolist() == [low, 1 - low] * 3 == km.predict(x).tolist()
        assert km.inertia_ == pytest.approx(4.0)  # 1 + 0 + 1 in each cluster


def test_macqueen_depends_on_the_order_of_the_samples():
    """Seeds 0 and 10, then 5.9 and 4.1. In that order 5.9 joins 10 (centre 7.95), and 4.1,
    now nearer 7.95 than 0, follows (centres 0 and 20/3). In the order 4.1, 5.9, 4.1 joins 0
    (centre 2.05), and 5.9, nearer 2.05 than 10, follows (centres 10/3 and 10). Lloyd's
    iterations would give one answer for both."""
    from lostmetric.perception.kmeans import macqueen_pass

    seeds = np.array([0, 1])
    first = macqueen_pass(np.array([[0.0], [10.0], [5.9], [4.1]]), seeds).ravel()
    np.testing.assert_allclose(first, [0.0, 20 / 3])
    second = macqueen_pass(np.array([[0.0], [10.0], [4.1], [5.9]]), seeds).ravel()
    np.testing.assert_allclose(second, [10 / 3, 10.0])


def test_an_unknown_algorithm_is_refused():
    with pytest.raises(InputError, match="algorithm must be one of"):
        KMeansModule(n_classes=2, algorithm="elkan").fit(np.random.default_rng(0).random((9, 2)))
