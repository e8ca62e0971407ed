"""Fuzzy C-Means' sparse steps: the same numbers as the dense ones, by construction and by test."""

from __future__ import annotations

import numba
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from sklearn.datasets import make_blobs
from threadpoolctl import threadpool_limits

from lostmetric.perception import FuzzyCMeans, fcm
from lostmetric.perception._fused import fma

TINY = np.finfo(np.float32).tiny


@numba.njit
def dense_chain(X, um, bounds):
    """Every product, zeros and subnormals too, in the partial sums of `fcm.sum_bounds`."""
    n, f = X.shape
    c = um.shape[1]
    out = np.zeros((c, f), dtype=np.float32)
    for b in range(bounds.size - 2):
        acc = np.zeros((c, f), dtype=np.float32)
        for i in range(bounds[b], bounds[b + 1]):
            for j in range(c):
                for k in range(f):
                    acc[j, k] = fma(um[i, j], X[i, k], acc[j, k])
        for j in range(c):
            for k in range(f):
                out[j, k] = out[j, k] + acc[j, k]
    return out


def sparse(X, um):
    c, f = um.shape[1], X.shape[1]
    live = np.flatnonzero(um)
    v = um.reshape(-1)[live]
    acc, out = np.empty((2, c, f), dtype=np.float32)
    colsum = np.empty(c, dtype=np.float32)
    floor = fcm.absorbed_floor(X)
    bounds = fcm.sum_bounds(X.shape[0])
    fcm.sparse_centres(X, live, v, v.view(np.uint32), floor, c, bounds, acc, out, colsum)
    return out, colsum


def test_sum_bounds_follow_the_blocking_rule():
    assert fcm.sum_bounds(448)[:-1].tolist() == [0, 448]
    assert fcm.sum_bounds(449)[:-1].tolist() == [0, 224, 449]
    assert fcm.sum_bounds(896)[:-1].tolist() == [0, 448, 896]
    assert fcm.sum_bounds(1300)[:-1].tolist() == [0, 448, 880, 1300]
    b = fcm.sum_bounds(16021)[:-1]
    assert b[-1] == 16021 and np.diff(b).max() == 448 and b[-3] == 448 * 34


def test_partial_sums_are_added_block_by_block():
    # 2^24 + 1 rounds back to 2^24 in float32: a single chain keeps 2^24, the blocks 2^24 + 852.
    X = np.ones((1300, 1), dtype=np.float32)
    X[0, 0] = 2.0**24
    um = np.ones((1300, 1), dtype=np.float32)
    out, colsum = sparse(X, um)
    assert out[0, 0] == 2.0**24 + 852
    assert colsum[0] == um.sum(axis=0)[0] == 1300


weights = st.one_of(
    st.just(0.0),
    st.integers(1, 2**23 - 1).map(lambda k: float(k * np.float32(2.0**-149))),
    st.floats(2.0**-20, 1.0, width=32),
)


@settings(max_examples=60, deadline=None)
@given(
    n=st.integers(1, 1400),
    c=st.integers(2, 5),
    f=st.integers(1, 7),
    seed=st.integers(0, 2**32 - 1),
    pool=st.lists(weights, min_size=1, max_size=12),
)
def test_skipped_weights_change_no_sum(n, c, f, seed, pool):
    rng = np.random.default_rng(seed)
    X = rng.choice([0.0, 1.0, 37.25, 254.9, 1e-3], size=(n, f)).astype(np.float32)
    X *= rng.random((n, f), dtype=np.float32) < 0.9
    um = rng.choice(np.array(pool, dtype=np.float32), size=(n, c))
    out, colsum = sparse(X, um)
    np.testing.assert_array_equal(out, dense_chain(X, um, fcm.sum_bounds(n)))
    np.testing.assert_array_equal(colsum, um.sum(axis=0))


@settings(max_examples=200, deadline=None)
@given(
    m=st.floats(1.001, 1.99),
    low=st.floats(2.0**-100, 2.0**40, width=32),
    above=st.floats(1.0, 1.0 + 2.0**-10),
)
def test_far_distances_give_ratios_below_the_cutoff(m, low, above):
    cutoff = np.float32(fcm._power_cutoff(m, np.float32))
    far = fcm._far_ratio(float(cutoff), np.float32)
    low = np.float32(low)
    with np.errstate(over="ignore"):
        d2 = np.nextafter(np.float32(low * far * np.float32(above)), np.float32(np.inf))
    if np.isfinite(d2) and d2 > low * far:
        assert low / max(d2, np.float32(fcm._EPS2)) < cutoff


def blobs_fit(**kw):
    X, _ = make_blobs(
        2000, n_features=128, centers=60, cluster_std=6.0, center_box=(0, 100), random_state=4
    )
    X = X.astype(np.float32)
    with threadpool_limits(1, user_api="blas"):
        return FuzzyCMeans(n_classes=60, random_state=0, max_iter=15, **kw).fit(X)


def test_sparse_steps_give_the_dense_steps_numbers(monkeypatch):
    calls = {"centres": 0, "normalise": 0}
    for name, key in (("sparse_centres", "centres"), ("_sparse_normalise", "normalise")):
        real = getattr(fcm, name)

        def counted(*args, _real=real, _key=key):
            calls[_key] += 1
            return _real(*args)

        monkeypatch.setattr(fcm, name, counted)
    sparse_fit = blobs_fit()
    assert calls["normalise"] > 0
    assert calls["centres"] > 0 or not fcm.blas_sums_as_sparse(2000, 60, 128)
    monkeypatch.setattr(fcm, "SPARSE_SHARE", -1.0)
    dense_fit = blobs_fit()
    np.testing.assert_array_equal(sparse_fit.cluster_centers_, dense_fit.cluster_centers_)
    np.testing.assert_array_equal(sparse_fit.labels_, dense_fit.labels_)
    assert sparse_fit.objective_ == dense_fit.objective_
    assert sparse_fit.n_iter_ == dense_fit.n_iter_


def test_blas_check_catches_another_order(monkeypatch):
    if not fcm.blas_sums_as_sparse(2000, 20, 128):
        pytest.skip("this BLAS sums um^T X in another order: the centres come from it")
    monkeypatch.setattr(fcm, "_AGREES", {})
    monkeypatch.setattr(fcm, "SUM_BLOCK", 384)
    assert not fcm.blas_sums_as_sparse(2000, 20, 128)


@settings(max_examples=100, deadline=None)
@given(n=st.integers(1, 40), c=st.integers(2, 9), seed=st.integers(0, 2**32 - 1))
def test_sparse_normalise_is_the_dense_one(n, c, seed):
    rng = np.random.default_rng(seed)
    v = rng.random((n, c), dtype=np.float32) * (rng.random((n, c)) < 0.3)
    u = rng.random((n, c), dtype=np.float32) * (rng.random((n, c)) < 0.3)
    u[rng.integers(n), rng.integers(c)] = 0.9  # may leave the live set: the largest change
    total = v.sum(axis=1) + np.float32(1.0)
    v2, u2 = v.copy(), u.copy()
    live, before = np.flatnonzero(v), np.flatnonzero(u)
    change = fcm._sparse_normalise(v, total, u, live, before)
    um, colsum = np.empty_like(u2), np.empty(c, dtype=np.float32)
    expected = fcm._normalise(v2, total, u2, um, colsum, False)
    assert change == expected
    np.testing.assert_array_equal(u, u2)
