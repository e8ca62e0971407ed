"""k-means++ seeding with pruned distances: scikit-learn's draws, the same seeds."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from sklearn.cluster import KMeans
from sklearn.cluster import kmeans_plusplus as sklearn_kmeans_plusplus
from sklearn.metrics import pairwise

from lostmetric.perception import FuzzyCMeans, KMeansModule, _seeding
from lostmetric.perception import fcm as fcm_module
from lostmetric.perception._seeding import (
    chain_dots,
    kmeans_plusplus,
    pruned_kmeans_plusplus,
    sklearn_chunk,
)


@pytest.fixture
def pruned_path(monkeypatch):
    """Take the pruned path wherever the shape allows (exact data agrees with any BLAS)."""
    monkeypatch.setattr(_seeding, "blas_agrees", lambda n, f, trials: True)


def _integers(seed, n, f, high=256, dtype=np.float32):
    """Integer-valued samples: every dot product is exact, so any summation order agrees."""
    return np.random.default_rng(seed).integers(0, high, (n, f)).astype(dtype)


@pytest.mark.parametrize("dtype", [np.float32, np.float64])
@pytest.mark.parametrize(("n_clusters", "seed"), [(1, 0), (2, 1), (7, 2), (40, 3), (150, 4)])
def test_same_seeds_as_sklearn_on_exact_data(dtype, n_clusters, seed):
    X = _integers(seed, 1500, 24, dtype=dtype)
    centres, indices = pruned_kmeans_plusplus(X, n_clusters, np.random.RandomState(seed))
    ref_centres, ref_indices = sklearn_kmeans_plusplus(X, n_clusters, random_state=seed)
    np.testing.assert_array_equal(indices, ref_indices)
    np.testing.assert_array_equal(centres, ref_centres)
    assert centres.dtype == X.dtype


@settings(max_examples=40, deadline=None)
@given(
    n=st.integers(2, 120),
    f=st.integers(1, 9),
    high=st.sampled_from([2, 5, 256]),
    frac=st.floats(0.0, 1.0),
    seed=st.integers(0, 2**31 - 1),
    dtype=st.sampled_from([np.float32, np.float64]),
)
def test_same_seeds_as_sklearn_property(n, f, high, frac, seed, dtype):
    X = _integers(seed, n, f, high=high, dtype=dtype)
    n_clusters = max(1, int(frac * n))
    _, indices = pruned_kmeans_plusplus(X, n_clusters, np.random.RandomState(seed))
    _, ref = sklearn_kmeans_plusplus(X, n_clusters, random_state=seed)
    np.testing.assert_array_equal(indices, ref)


@settings(max_examples=40, deadline=None)
@given(
    n=st.integers(2, 300),
    f=st.integers(1, 40),
    frac=st.floats(0.0, 1.0),
    clusters=st.integers(1, 12),
    spread=st.floats(1e-3, 10.0),
    seed=st.integers(0, 2**31 - 1),
    dtype=st.sampled_from([np.float32, np.float64]),
)
def test_pruning_changes_nothing(n, f, frac, clusters, spread, seed, dtype):
    rng = np.random.default_rng(seed)
    centres = rng.normal(0, 100, (clusters, f))
    X = (centres[rng.integers(0, clusters, n)] + rng.normal(0, spread, (n, f))).astype(dtype)
    X[rng.random(n) < 0.1] = X[0]
    n_clusters = max(1, int(frac * n))
    a, ia = pruned_kmeans_plusplus(X, n_clusters, np.random.RandomState(seed))
    b, ib = pruned_kmeans_plusplus(X, n_clusters, np.random.RandomState(seed), prune=False)
    np.testing.assert_array_equal(ia, ib)
    np.testing.assert_array_equal(a, b)


def test_draws_the_same_random_stream_as_sklearn():
    X = _integers(5, 800, 10)
    rng, ref_rng = np.random.RandomState(9), np.random.RandomState(9)
    pruned_kmeans_plusplus(X, 30, rng)
    sklearn_kmeans_plusplus(X, 30, random_state=ref_rng)
    assert rng.randint(2**31) == ref_rng.randint(2**31)


def test_identical_samples_and_all_zero_data():
    X = np.zeros((50, 4), dtype=np.float32)
    _, indices = pruned_kmeans_plusplus(X, 5, np.random.RandomState(0))
    _, ref = sklearn_kmeans_plusplus(X, 5, random_state=0)
    np.testing.assert_array_equal(indices, ref)


def test_chain_dots_are_the_dot_products():
    X = _integers(2, 300, 7)
    C = X[:5].astype(np.float64)
    out = np.empty((5, 300))
    chain_dots(C, X, out)
    np.testing.assert_array_equal(out, C @ X.astype(np.float64).T)


@pytest.mark.parametrize(("m", "n", "f"), [(2, 3000, 128), (7, 16021, 128), (12, 200000, 32)])
def test_chunks_are_scikit_learns(monkeypatch, m, n, f):
    seen = []
    real = pairwise.gen_batches

    def spy(total, batch_size, **kwargs):
        seen.append(batch_size)
        return real(total, batch_size, **kwargs)

    monkeypatch.setattr(pairwise, "gen_batches", spy)
    pairwise.euclidean_distances(np.zeros((m, f), np.float32), np.zeros((n, f), np.float32))
    assert set(seen) == {sklearn_chunk(m, n, f)}


@pytest.mark.parametrize("n_clusters", [3, 60, 250])
def test_same_seeds_as_sklearn_on_float_data(n_clusters):
    """Whichever path this machine takes, the seeds are scikit-learn's."""
    X = (np.random.default_rng(11).random((3000, 128)) * 255).astype(np.float32)
    _, indices = kmeans_plusplus(X, n_clusters, np.random.RandomState(n_clusters))
    _, ref = sklearn_kmeans_plusplus(X, n_clusters, random_state=n_clusters)
    np.testing.assert_array_equal(indices, ref)


def _spy(monkeypatch):
    calls = []
    real = _seeding.pruned_kmeans_plusplus

    def spy(*args, **kwargs):
        calls.append(args[0].shape)
        return real(*args, **kwargs)

    monkeypatch.setattr(_seeding, "pruned_kmeans_plusplus", spy)
    return calls


@pytest.mark.parametrize(
    ("shape", "dtype", "agrees", "pruned"),
    [
        ((3000, 16), np.float32, True, True),
        ((3000, 16), np.float32, False, False),
        ((2047, 16), np.float32, True, False),
        ((3000, 385), np.float32, True, False),
        ((3000, 16), np.float64, True, False),
    ],
)
def test_the_pruned_path_only_where_it_is_scikit_learns(monkeypatch, shape, dtype, agrees, pruned):
    calls = _spy(monkeypatch)
    monkeypatch.setattr(_seeding, "blas_agrees", lambda n, f, trials: agrees)
    X = _integers(0, *shape, high=8, dtype=dtype)
    _, indices = kmeans_plusplus(X, 5, np.random.RandomState(1))
    _, ref = sklearn_kmeans_plusplus(X, 5, random_state=1)
    np.testing.assert_array_equal(indices, ref)
    assert bool(calls) == pruned


def test_blas_check_is_cached_per_shape(monkeypatch):
    monkeypatch.setattr(_seeding, "_AGREES", {})
    first = _seeding.blas_agrees(2100, 12, 4)
    assert _seeding._AGREES == {(2100, 12, 4): first}
    monkeypatch.setattr(_seeding, "chain_dots", None)
    assert _seeding.blas_agrees(2100, 12, 4) == first


@pytest.mark.parametrize("dtype", [np.float32, np.float64])
@pytest.mark.parametrize("n_classes", [3, 25, 90])
def test_kmeans_module_matches_sklearn_kmeans(pruned_path, dtype, n_classes):
    X = _integers(n_classes, 2500, 16, dtype=dtype)
    est = KMeansModule(n_classes=n_classes, random_state=4).fit(X)
    ref = KMeans(n_clusters=n_classes, n_init=1, random_state=4).fit(X)
    np.testing.assert_array_equal(est.cluster_centers_, ref.cluster_centers_)
    np.testing.assert_array_equal(est.labels_, ref.labels_)
    assert est.inertia_ == ref.inertia_
    assert est.n_iter_ == ref.n_iter_


def test_kmeans_module_with_a_random_state_instance_and_restarts(pruned_path):
    X = _integers(1, 2500, 8)
    est = KMeansModule(n_classes=12, random_state=np.random.RandomState(2)).fit(X)
    ref = KMeans(n_clusters=12, n_init=1, random_state=np.random.RandomState(2)).fit(X)
    np.testing.assert_array_equal(est.labels_, ref.labels_)
    est = KMeansModule(n_classes=12, n_init=3, random_state=2).fit(X)
    ref = KMeans(n_clusters=12, n_init=3, random_state=2).fit(X)
    np.testing.assert_array_equal(est.labels_, ref.labels_)


def test_fcm_start_matches_sklearn_seeds(pruned_path, monkeypatch):
    rng = np.random.default_rng(3)
    X = np.rint(
        rng.normal(0, 60, (20, 12))[rng.integers(0, 20, 2500)] + rng.normal(0, 5, (2500, 12))
    )
    X = X.astype(np.float32)
    calls = _spy(monkeypatch)
    ours = FuzzyCMeans(n_classes=20, random_state=6).fit(X)
    assert ours.n_collapsed_ == 0
    assert calls == [X.shape]
    monkeypatch.setattr(
        fcm_module,
        "kmeans_plusplus",
        lambda X, n, rng: sklearn_kmeans_plusplus(X, n, random_state=rng),
    )
    ref = FuzzyCMeans(n_classes=20, random_state=6).fit(X)
    np.testing.assert_array_equal(ours.cluster_centers_, ref.cluster_centers_)
    np.testing.assert_array_equal(ours.labels_, ref.labels_)
