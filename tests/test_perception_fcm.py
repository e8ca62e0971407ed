"""Fuzzy C-Means perception module, cross-checked against scikit-fuzzy."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from sklearn.cluster import kmeans_plusplus
from sklearn.datasets import make_blobs
from sklearn.exceptions import NotFittedError

from lostmetric.errors import InputError
from lostmetric.perception import CentreCollapseWarning, FuzzyCMeans
from lostmetric.perception.fcm import _sq_distances, fuzzifier, memberships

skfuzzy = pytest.importorskip("skfuzzy")


def start(X, c, seed):
    centres, _ = kmeans_plusplus(X, c, random_state=seed)
    d2 = ((X[:, None] - centres[None]) ** 2).sum(axis=2)
    return centres, memberships(d2, 2.0)


@pytest.mark.parametrize(("m", "iters"), [(2.0, 1), (2.0, 7), (1.6, 7), (3.0, 25)])
def test_same_numbers_as_skfuzzy_from_same_start(m, iters):
    X, _ = make_blobs(300, n_features=5, centers=4, random_state=1)
    centres0, _ = start(X, 4, 0)
    d2 = ((X[:, None] - centres0[None]) ** 2).sum(axis=2)
    u0 = memberships(d2, m)
    est = FuzzyCMeans(n_classes=4, m=m, tol=0.0, max_iter=iters, init=centres0).fit(X)
    cntr, u, *_ = skfuzzy.cluster.cmeans(X.T, 4, m, error=0.0, maxiter=iters, init=u0.T)
    np.testing.assert_allclose(est.cluster_centers_, cntr, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(est.predict_proba(X), u.T, rtol=1e-7, atol=1e-9)
    np.testing.assert_array_equal(est.labels_, u.argmax(axis=0))
    assert est.n_iter_ == iters


def uncut_memberships(d2, m):
    """Bezdek's memberships relative to each row's smallest distance, subnormals and all."""
    r = np.maximum(d2, float(np.finfo(np.float64).eps) ** 2)
    r = r.min(axis=1, keepdims=True) / r
    r = r ** (1.0 / (m - 1.0))
    return r / r.sum(axis=1, keepdims=True)


def plain_numpy_fit(X, u, m, tol, max_iter, memberships=memberships):
    """The straightforward NumPy iteration that the compiled loop must reproduce bit for bit."""
    x_sq = np.einsum("ij,ij->i", X, X)
    n_iter = 0
    while n_iter < max_iter:
        n_iter += 1
        um = u * u if m == 2.0 else u**m
        centres = (um.T @ X) / um.sum(axis=0)[:, None]
        d2 = _sq_distances(X, x_sq, centres)
        objective = float(np.vdot(um.astype(np.float64), d2.astype(np.float64)))
        u_new = memberships(d2, m)
        change = float(np.abs(u_new - u).max())
        u = u_new
        if change <= tol:
            break
    return centres, u, n_iter, objective


@pytest.mark.parametrize("dtype", [np.float32, np.float64])
@pytest.mark.parametrize(("m", "c"), [(2.0, 3), (2.0, 40), (1.3, 7), (1.3, 130), (2.5, 12)])
def test_compiled_iteration_is_bitwise_the_plain_numpy_one(dtype, m, c):
    X = np.random.default_rng(c).gamma(2.0, 30.0, size=(900, 16)).astype(dtype)
    centres0, _ = kmeans_plusplus(X, c, random_state=3)
    x_sq = np.einsum("ij,ij->i", X, X)
    u0 = memberships(_sq_distances(X, x_sq, centres0), m)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", CentreCollapseWarning)
        est = FuzzyCMeans(n_classes=c, m=m, tol=1e-5, max_iter=60, init=centres0).fit(X)
    centres, u, n_iter, objective = plain_numpy_fit(X, u0, m, 1e-5, 60)
    assert est.cluster_centers_.dtype == dtype and est.n_iter_ == n_iter
    np.testing.assert_array_equal(est.cluster_centers_, centres)
    np.testing.assert_array_equal(est.labels_, u.argmax(axis=1))
    assert est.objective_ == pytest.approx(objective, rel=1e-9)


def test_converged_fixed_point_matches_skfuzzy():
    X, _ = make_blobs(500, n_features=3, centers=3, cluster_std=2.0, random_state=2)
    centres0, u0 = start(X, 3, 1)
    est = FuzzyCMeans(n_classes=3, tol=1e-10, max_iter=1000, init=centres0).fit(X)
    cntr, u, _, _, jm, p, _ = skfuzzy.cluster.cmeans(
        X.T, 3, 2.0, error=1e-10, maxiter=1000, init=u0.T
    )
    assert est.n_iter_ < 1000
    np.testing.assert_allclose(est.cluster_centers_, cntr, atol=1e-6)
    np.testing.assert_allclose(est.predict_proba(X), u.T, atol=1e-6)


def test_one_step_by_hand():
    X = np.array([[0.0], [1.0], [4.0]])
    u0 = np.array([[1.0, 0.0], [0.5, 0.5], [0.0, 1.0]])
    c = (u0**2).T @ X / (u0**2).sum(axis=0)[:, None]
    np.testing.assert_allclose(c.ravel(), [0.2, 3.4])
    d2 = (X - c.ravel()) ** 2
    u1 = (1 / d2) / (1 / d2).sum(axis=1, keepdims=True)
    np.testing.assert_allclose(memberships(d2, 2.0), u1)
    # a sample on a centre gets membership 1 there, not a division by zero
    np.testing.assert_allclose(memberships(np.array([[0.0, 4.0]]), 2.0), [[1.0, 0.0]], atol=1e-12)


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), c=st.integers(1, 6), m=st.floats(1.1, 4.0))
def test_memberships_are_a_fuzzy_partition(seed, c, m):
    X = np.random.default_rng(seed).normal(size=(40, 3))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", CentreCollapseWarning)
        est = FuzzyCMeans(n_classes=c, m=m, random_state=seed).fit(X)
    u = est.predict_proba(X)
    assert u.shape == (40, c) and (u >= 0).all() and (u <= 1 + 1e-12).all()
    np.testing.assert_allclose(u.sum(axis=1), 1.0)
    np.testing.assert_array_equal(est.predict(X), u.argmax(axis=1))


def test_high_dimensional_collapse_warns():
    X = np.random.default_rng(0).uniform(size=(2000, 128)).astype(np.float32)
    with pytest.warns(CentreCollapseWarning, match="collapsed onto the data mean"):
        est = FuzzyCMeans(n_classes=10, random_state=0).fit(X)
    assert est.n_collapsed_ >= 2
    spread = np.linalg.norm(est.cluster_centers_ - X.mean(axis=0), axis=1)
    assert spread.max() < 0.1 * np.sqrt(((X - X.mean(axis=0)) ** 2).sum(axis=1).mean())


def test_no_warning_on_separated_classes():
    X, y = make_blobs(600, n_features=128, centers=5, cluster_std=1.0, random_state=0)
    with warnings.catch_warnings():
        warnings.simplefilter("error", CentreCollapseWarning)
        est = FuzzyCMeans(n_classes=5, random_state=0).fit(X)
    assert est.n_collapsed_ == 0
    assert len(np.unique(est.labels_)) == 5


def test_float32_kept():
    X = np.random.default_rng(0).normal(size=(100, 4)).astype(np.float32)
    est = FuzzyCMeans(n_classes=3, random_state=0).fit(X)
    assert est.cluster_centers_.dtype == np.float32
    est = FuzzyCMeans(n_classes=3, init="random", random_state=0).fit(X)
    assert est.cluster_centers_.dtype == np.float32


@pytest.mark.parametrize(
    ("kwargs", "X", "match"),
    [
        ({"m": 1.0}, np.zeros((9, 2)), "m must be > 1"),
        ({"n_classes": 0}, np.zeros((9, 2)), "n_classes must be >= 1"),
        ({"n_classes": 10}, np.zeros((9, 2)), "n_samples=9 should be >= n_classes=10"),
        ({"init": "bogus"}, np.arange(18.0).reshape(9, 2), "init must be"),
        ({"n_classes": 2, "init": np.zeros((3, 2))}, np.arange(18.0).reshape(9, 2), "shape"),
        ({"max_iter": 0}, np.zeros((9, 2)), "max_iter"),
        ({}, [[np.nan, 0.0]] * 9, "NaN"),
    ],
)
def test_bad_input(kwargs, X, match):
    with pytest.raises(InputError, match=match):
        FuzzyCMeans(**kwargs).fit(X)


def test_predict_errors():
    with pytest.raises(NotFittedError):
        FuzzyCMeans().predict_proba(np.zeros((2, 2)))
    est = FuzzyCMeans(n_classes=2, random_state=0).fit(np.random.default_rng(0).normal(size=(9, 2)))
    with pytest.raises(InputError, match="2 features"):
        est.predict(np.zeros((1, 3)))


def test_default_fuzzifier_follows_schwaemmle_jensen():
    # eq. 5 of Schwaemmle & Jensen (2010) at N = 16,021, D = 128, evaluated by hand
    assert fuzzifier(16021, 128) == pytest.approx(1.02223, abs=5e-5)
    assert fuzzifier(20, 2) == 2.0  # capped at Bezdek's customary m
    ms = [fuzzifier(5000, d) for d in (8, 16, 32, 64, 128)]
    assert all(a > b > 1.0 for a, b in zip(ms, ms[1:], strict=False))


def test_default_fuzzifier_does_not_collapse_in_128_dimensions():
    X, _ = make_blobs(n_samples=3000, n_features=128, centers=40, cluster_std=4.0, random_state=1)
    with warnings.catch_warnings():
        warnings.simplefilter("error", CentreCollapseWarning)
        est = FuzzyCMeans(n_classes=30, random_state=0).fit(X)
    assert est.m_ == pytest.approx(fuzzifier(3000, 128)) and est.n_collapsed_ == 0
    assert np.unique(est.predict(X)).size == 30
    with pytest.warns(CentreCollapseWarning):
        FuzzyCMeans(n_classes=30, m=2.0, random_state=0).fit(X)


def test_subnormal_memberships_set_to_zero_change_no_number():
    X, _ = make_blobs(1500, n_features=128, centers=50, cluster_std=4.0, random_state=5)
    X = X.astype(np.float32)
    m, c = 1.022, 50
    centres0, _ = kmeans_plusplus(X, c, random_state=3)
    x_sq = np.einsum("ij,ij->i", X, X)
    d2 = _sq_distances(X, x_sq, centres0)
    u0 = uncut_memberships(d2, m)
    np.testing.assert_array_equal(memberships(d2, m), u0)
    est = FuzzyCMeans(n_classes=c, m=m, tol=0.0, max_iter=8, init=centres0).fit(X)
    centres, u, n_iter, _ = plain_numpy_fit(X, u0, m, 0.0, 8, memberships=uncut_memberships)
    assert ((u > 0) & (u < np.finfo(np.float32).tiny)).sum() > 1000
    np.testing.assert_array_equal(est.cluster_centers_, centres)
    np.testing.assert_array_equal(est.labels_, u.argmax(axis=1))
    np.testing.assert_array_equal(est.predict(X), u.argmax(axis=1))


# Boundary cases a mutation audit (session 20) found untested.
def test_a_negative_collapse_tolerance_is_refused():
    x = np.random.default_rng(0).random((30, 4))
    with pytest.raises(InputError, match="collapse_tol must be >= 0"):
        FuzzyCMeans(n_classes=3, collapse_tol=-1.0, random_state=0).fit(x)


@pytest.mark.parametrize(("collapsed", "warns"), [(1, False), (2, True)])
def test_two_collapsed_centres_are_enough_to_warn(monkeypatch, collapsed, warns):
    monkeypatch.setattr(FuzzyCMeans, "_count_collapsed", staticmethod(lambda *a: collapsed))
    x = np.random.default_rng(0).random((30, 4))
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        fcm = FuzzyCMeans(n_classes=3, random_state=0).fit(x)
    assert fcm.n_collapsed_ == collapsed
    assert any(issubclass(w.category, CentreCollapseWarning) for w in caught) is warns


def test_random_initial_memberships_sum_to_one_and_bad_init_centres_are_refused():
    x = np.random.default_rng(0).random((30, 4))
    fcm = FuzzyCMeans(n_classes=3, init="random")
    u = fcm._initial_memberships(x, (x * x).sum(1), 3, 2.0, np.random.RandomState(0))
    np.testing.assert_allclose(u.sum(axis=1), 1.0, rtol=1e-12)
    bad = np.full((3, 4), 0.5)
    bad[1, 2] = np.nan
    with pytest.raises(InputError, match="init centres must be finite"):
        FuzzyCMeans(n_classes=3, init=bad).fit(x)


def test_a_tolerance_of_zero_stops_once_nothing_changes():
    """tol is the largest membership change that counts as converged, inclusive: two pairs of
    points reach a fixed point in floating point after 7 iterations, and tol = 0 stops there
    instead of running all of max_iter."""
    x = np.array([[0.0, 1.0], [0.2, 1.0], [10.0, 3.0], [10.5, 3.0]])
    fcm = FuzzyCMeans(n_classes=2, tol=0.0, max_iter=100, random_state=0).fit(x)
    assert fcm.n_iter_ < 100
