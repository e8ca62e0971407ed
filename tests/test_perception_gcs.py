"""Growing Cell Structures perception module (Fritzke 1993)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from sklearn.cluster import KMeans
from sklearn.exceptions import ConvergenceWarning, NotFittedError

from lostmetric.errors import InputError
from lostmetric.perception import GrowingCellStructures
from lostmetric.perception.gcs import _insert, simplex_violations


def check_insertions(X, **params):
    """Fit step by step and check Fritzke's invariants after every insertion."""
    est = GrowingCellStructures(**params)
    k = est.k
    prev = ~np.eye(k + 1, dtype=bool)
    count = 0
    for ins in est.iter_insertions(X):
        adj = ins.adjacency
        n = ins.n_cells
        q, f, r = ins.q, ins.f, ins.r
        assert adj.shape == (n, n) and r == n - 1 and n == prev.shape[0] + 1
        assert np.array_equal(adj, adj.T) and not adj.diagonal().any()
        assert prev[q, f], "q and f were neighbours"
        common = set(np.flatnonzero(prev[q] & prev[f]))
        assert set(np.flatnonzero(adj[r])) == common | {q, f}
        assert set(ins.common) == common
        assert not adj[q, f], "edge q-f removed"
        old = adj[: n - 1, : n - 1].copy()
        old[q, f] = old[f, q] = True
        assert np.array_equal(old, prev), "no other edge changed"
        np.testing.assert_allclose(
            ins.centres[r], 0.5 * (ins.centres[q] + ins.centres[f]), rtol=1e-6, atol=1e-6
        )
        assert simplex_violations(adj, k) == []
        prev = adj
        count += 1
    assert count == est.n_classes - (k + 1)
    edges = [tuple(e) for e in est.edges_]
    assert len(edges) == len(set(edges)) and all(i < j for i, j in edges)
    assert len(edges) == est.adjacency_.sum() // 2
    return est


@pytest.mark.parametrize("k", [1, 2, 3])
def test_invariants_after_every_insertion_128d(k):
    X = np.random.default_rng(k).normal(size=(3000, 128)).astype(np.float32)
    est = check_insertions(X, n_classes=40, k=k, lam=50, random_state=k)
    assert est.cluster_centers_.shape == (40, 128)


@settings(max_examples=15, deadline=None)
@given(
    seed=st.integers(0, 2**31 - 1),
    k=st.integers(1, 4),
    n_classes=st.integers(5, 30),
    lam=st.integers(1, 30),
    d=st.integers(1, 10),
)
def test_invariants_property(seed, k, n_classes, lam, d):
    X = np.random.default_rng(seed).uniform(size=(200, d))
    check_insertions(X, n_classes=max(n_classes, k + 1), k=k, lam=lam, random_state=seed)


def test_starts_from_k_plus_1_random_samples():
    X = np.random.default_rng(0).normal(size=(50, 128))
    est = GrowingCellStructures(n_classes=4, k=3, min_epochs=0, random_state=5).fit(X)
    rows = [np.flatnonzero((X == c).all(axis=1)) for c in est.cluster_centers_]
    assert all(len(r) == 1 for r in rows) and len({int(r[0]) for r in rows}) == 4
    assert est.adjacency_.sum() == 12 and est.n_inputs_ == 0


def test_insertion_counter_redistribution():
    # a square q=0, f=2 split across its diagonal: common neighbours of 0 and 2 are 1 and 3
    W = np.array([[0, 0], [1, 0], [3, 1], [0, 1], [0, 0]], dtype=float)
    adj = np.zeros((5, 5), dtype=bool)
    for i, j in [(0, 1), (1, 2), (2, 3), (3, 0), (0, 2)]:
        adj[i, j] = adj[j, i] = True
    tau = np.array([10.0, 4.0, 6.0, 2.0, 0.0])
    q, f, r = _insert(W, adj, tau, 4, 1.0)
    assert (q, f, r) == (0, 2, 4)
    np.testing.assert_allclose(W[4], [1.5, 0.5])
    assert set(np.flatnonzero(adj[4])) == {0, 1, 2, 3} and not adj[0, 2]
    np.testing.assert_allclose(tau[:4], [7.5, 3.0, 4.5, 1.5])
    assert tau[4] == pytest.approx(5.5) and tau.sum() == pytest.approx(22.0)


def test_counters_decay_and_count_signals():
    X = np.zeros((10, 2))
    X[:, 0] = np.arange(10)
    est = GrowingCellStructures(n_classes=3, min_epochs=1.0, beta=0.0, random_state=0).fit(X)
    assert est.counters_.sum() == pytest.approx(10.0)
    est = GrowingCellStructures(n_classes=3, min_epochs=1.0, beta=0.5, random_state=0).fit(X)
    assert est.counters_.sum() == pytest.approx(sum(0.5**i for i in range(1, 11)))


def test_quantisation_close_to_kmeans():
    X = np.random.default_rng(0).uniform(size=(4000, 2))
    gcs = GrowingCellStructures(n_classes=50, lam=100, min_epochs=3, random_state=0).fit(X)
    km = KMeans(50, n_init=1, random_state=0).fit(X)
    err = ((X - gcs.cluster_centers_[gcs.labels_]) ** 2).sum()
    assert err < 1.5 * km.inertia_
    assert np.unique(gcs.labels_).size >= 45


def test_deterministic():
    X = np.random.default_rng(3).normal(size=(500, 16))
    a = GrowingCellStructures(n_classes=20, lam=20, random_state=7).fit(X)
    b = GrowingCellStructures(n_classes=20, lam=20, random_state=7).fit(X)
    np.testing.assert_array_equal(a.cluster_centers_, b.cluster_centers_)
    np.testing.assert_array_equal(a.labels_, b.labels_)


def test_removal_of_low_density_cells():
    rng = np.random.default_rng(4)
    X = np.vstack([rng.normal(0, 0.1, (400, 2)), rng.normal(5, 0.1, (400, 2))])
    est = GrowingCellStructures(n_classes=30, lam=20, removal_threshold=0.05, random_state=0).fit(X)
    plain = GrowingCellStructures(n_classes=30, lam=20, random_state=0).fit(X)
    assert simplex_violations(est.adjacency_, 2) == []
    assert est.cluster_centers_.shape[0] == 30

    def stranded(c):
        return (np.minimum(np.linalg.norm(c, axis=1), np.linalg.norm(c - 5, axis=1)) > 1).sum()

    # cells left in the empty gap between the clusters are the ones removal drops
    assert stranded(est.cluster_centers_) < stranded(plain.cluster_centers_)


def test_aggressive_removal_warns_when_n_is_not_reached():
    X = np.random.default_rng(4).normal(size=(300, 2))
    with pytest.warns(ConvergenceWarning, match="stopped at"):
        est = GrowingCellStructures(
            n_classes=30, lam=10, removal_threshold=0.9, random_state=0
        ).fit(X)
    assert 3 <= est.cluster_centers_.shape[0] < 30
    assert simplex_violations(est.adjacency_, 2) == []


@pytest.mark.parametrize(
    ("kwargs", "X", "match"),
    [
        ({}, np.zeros((2, 4)), "n_samples=2 is too few: at least 3"),
        ({"k": 3, "n_classes": 8}, np.zeros((3, 4)), "at least 4"),
        ({}, [[0.0, np.nan]] * 5, "NaN"),
        ({}, [[0.0, np.inf]] * 5, "infinity"),
        ({"n_classes": 0}, np.zeros((5, 2)), "n_classes must be >= 1"),
        ({"n_classes": 2}, np.zeros((5, 2)), "below the k\\+1=3 cells"),
        ({"k": 0}, np.zeros((5, 2)), "k must be >= 1"),
        ({"eps_b": 2.0}, np.zeros((5, 2)), "eps_b must be"),
        ({"lam": 0}, np.zeros((5, 2)), "lam must be"),
    ],
)
def test_bad_input(kwargs, X, match):
    with pytest.raises(InputError, match=match):
        GrowingCellStructures(**kwargs).fit(X)


def test_predict_errors():
    with pytest.raises(NotFittedError):
        GrowingCellStructures().predict(np.zeros((2, 2)))
    est = GrowingCellStructures(n_classes=3).fit(np.random.default_rng(0).normal(size=(9, 2)))
    with pytest.raises(InputError, match="2 features"):
        est.predict(np.zeros((1, 3)))


# Boundary cases a mutation audit (session 20) found untested.
@pytest.mark.parametrize("param", ["eps_b", "eps_n", "alpha", "beta"])
def test_rates_above_one_are_refused(param):
    x = np.random.default_rng(0).random((20, 3))
    with pytest.raises(InputError, match=f"{param} must be"):
        GrowingCellStructures(n_classes=4, random_state=0, **{param: 1.5}).fit(x)


@pytest.mark.parametrize("seed", range(6))
def test_the_first_simplex_sits_on_distinct_samples(seed):
    """k + 1 = 3 samples and N = 3: the start cells are the three samples, one each, so each
    sample is its own class (a draw with replacement would put two cells on one sample)."""
    x = np.array([[0.0, 0.0], [10.0, 0.0], [0.0, 10.0]])
    gcs = GrowingCellStructures(n_classes=3, random_state=seed).fit(x)
    assert sorted(gcs.predict(x).tolist()) == [0, 1, 2]


def _strip_of_three_triangles():
    """Cells (0,0), (1,0), (0,1), (1,1), (2,1) in triangles (0,1,2), (1,2,3), (1,3,4)."""
    W = np.array([[0.0, 0], [1, 0], [0, 1], [1, 1], [2, 1]])
    adj = np.zeros((5, 5), bool)
    for i, j in [(0, 1), (0, 2), (1, 2), (1, 3), (2, 3), (3, 4), (1, 4)]:
        adj[i, j] = adj[j, i] = True
    return W, adj


@pytest.mark.parametrize(
    ("tau4", "threshold", "kept"),
    [
        # densities tau / (mean edge length)^2: 10, 6.863, 7.720, 10 and tau4 / 1.457
        (6.0, 0.5, 5),  # 4.118 >= 0.5 x mean 7.740 (with the longest edge it would be 3 < 3.3)
        (5.5, 0.49, 5),  # 3.775 >= 0.49 x mean 7.672 = 3.759 (the median 7.720 gives 3.783)
        (5.5, 0.495, 4),  # 3.775 < 0.495 x 7.672 = 3.798
    ],
)
def test_low_density_removal_in_closed_form(tau4, threshold, kept):
    W, adj = _strip_of_three_triangles()
    tau = np.array([10.0, 10, 10, 10, tau4])
    lengths = np.array([1, (2 + 2 * np.sqrt(2)) / 4, (2 + np.sqrt(2)) / 3, 1, (1 + np.sqrt(2)) / 2])
    density = tau / lengths**2
    assert (density[4] >= threshold * density.mean()) == (kept == 5)
    m = GrowingCellStructures._remove_low_density(W, adj, tau, 5, 2, threshold)
    assert m == kept
    if kept == 4:  # cell 4 and its triangle's two other edges are gone, (1, 3) stays
        np.testing.assert_array_equal(W[:4], [[0, 0], [1, 0], [0, 1], [1, 1]])
        assert np.argwhere(np.triu(adj)).tolist() == [[0, 1], [0, 2], [1, 2], [1, 3], [2, 3]]
        assert tau.tolist() == [10, 10, 10, 10, 0]
