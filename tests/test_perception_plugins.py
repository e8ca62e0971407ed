"""Perception modules from names, import paths and entry points."""

from __future__ import annotations

from importlib import metadata

import numpy as np
import pytest
from sklearn.cluster import AgglomerativeClustering, Birch, MiniBatchKMeans
from sklearn.datasets import make_blobs
from sklearn.exceptions import NotFittedError

from lostmetric.errors import InputError
from lostmetric.perception import MODULES, FuzzyCMeans, GrowingCellStructures, KMeansModule
from lostmetric.perception.plugins import (
    ENTRY_POINT_GROUP,
    NearestCentroidPredictor,
    is_deterministic,
    make_module,
    min_classes,
    resolve_module,
    scaled_params,
    suggest_params,
)


@pytest.mark.parametrize("name", sorted(MODULES))
def test_builtin_names(name):
    assert resolve_module(name) is MODULES[name]
    est = make_module(name, n_classes=7, random_state=3)
    assert isinstance(est, MODULES[name])
    assert est.n_classes == 7 and est.random_state == 3


def test_import_path_maps_n_classes_and_params():
    assert resolve_module("sklearn.cluster:MiniBatchKMeans") is MiniBatchKMeans
    est = make_module("sklearn.cluster:MiniBatchKMeans", n_classes=5, random_state=1, batch_size=64)
    assert isinstance(est, MiniBatchKMeans)
    assert (est.n_clusters, est.random_state, est.batch_size) == (5, 1, 64)
    gm = make_module("sklearn.mixture:GaussianMixture", n_classes=4, random_state=0)
    assert gm.n_components == 4


def test_own_params_pass_through():
    est = make_module("gcs", n_classes=9, lam=50, k=3)
    assert isinstance(est, GrowingCellStructures) and (est.lam, est.k) == (50, 3)
    assert make_module(FuzzyCMeans, n_classes=2, m=1.5).m == 1.5


@pytest.mark.parametrize(
    ("spec", "match"),
    [
        ("sklearn.cluster:NoSuchThing", "has no 'NoSuchThing'"),
        ("no_such_package_xyz:Thing", "cannot import 'no_such_package_xyz'"),
        ("sklearn.cluster:", "not of the form"),
        ("nonexistent", "unknown perception module 'nonexistent'.*'kmeans'"),
        ("numpy:pi", "not an estimator class"),
        ("sklearn.cluster:DBSCAN", "no class-count parameter"),
    ],
)
def test_bad_specs(spec, match):
    with pytest.raises(InputError, match=match):
        make_module(spec, n_classes=3)


def test_unknown_param():
    with pytest.raises(InputError, match=r"no parameter\(s\) \['bogus'\]"):
        make_module("kmeans", n_classes=3, bogus=1)


def _fake_entry_points(monkeypatch, *eps):
    def entry_points(group=None, **kw):
        return metadata.EntryPoints(ep for ep in eps if ep.group == group)

    monkeypatch.setattr(metadata, "entry_points", entry_points)


def test_entry_point(monkeypatch):
    _fake_entry_points(
        monkeypatch,
        metadata.EntryPoint("birch", "sklearn.cluster:Birch", ENTRY_POINT_GROUP),
        metadata.EntryPoint("other", "sklearn.cluster:KMeans", "some.other.group"),
    )
    assert resolve_module("birch") is Birch
    est = make_module("birch", n_classes=4, threshold=0.3)
    assert isinstance(est, Birch) and est.n_clusters == 4
    with pytest.raises(InputError, match=r"plug-ins \('lostmetric.modules'\) are \['birch'\]"):
        resolve_module("other")


def test_broken_entry_point(monkeypatch):
    _fake_entry_points(
        monkeypatch, metadata.EntryPoint("bad", "no_such_package_xyz:Thing", ENTRY_POINT_GROUP)
    )
    with pytest.raises(InputError, match="plug-in 'bad'.*failed to load"):
        resolve_module("bad")


def test_clusterer_without_predict_is_wrapped():
    X, y = make_blobs(300, n_features=4, centers=3, cluster_std=0.5, random_state=0)
    est = make_module("sklearn.cluster:AgglomerativeClustering", n_classes=3)
    assert isinstance(est, NearestCentroidPredictor)
    assert isinstance(est.estimator, AgglomerativeClustering) and est.estimator.n_clusters == 3
    labels = est.fit_predict(X)
    centroids = np.array([X[labels == c].mean(axis=0) for c in range(3)])
    np.testing.assert_allclose(est.cluster_centers_, centroids)
    Z = np.random.default_rng(0).normal(size=(50, 4)) * 5
    expected = np.argmin(((Z[:, None] - centroids[None]) ** 2).sum(axis=2), axis=1)
    np.testing.assert_array_equal(est.predict(Z), expected)
    np.testing.assert_array_equal(est.predict(X), labels)


def test_wrapper_drops_noise_labels():
    X = np.array([[0.0], [0.1], [5.0], [5.1], [100.0]])
    est = NearestCentroidPredictor(
        make_module("sklearn.cluster:AgglomerativeClustering", n_classes=3).estimator
    ).fit(X)
    assert est.cluster_centers_.shape == (3, 1)
    dbscan = resolve_module("sklearn.cluster:DBSCAN")(eps=0.5, min_samples=2)
    est = NearestCentroidPredictor(dbscan).fit(X)
    np.testing.assert_array_equal(est.labels_, [0, 0, 1, 1, -1])
    np.testing.assert_array_equal(est.predict([[90.0], [0.2]]), [1, 0])
    with pytest.raises(NotFittedError):
        NearestCentroidPredictor(dbscan).predict(X)


def test_kmeans_name_builds_the_wrapper_module():
    assert isinstance(make_module("kmeans", n_classes=2), KMeansModule)


class _FixedTrial:
    """An Optuna-like trial that suggests the low end of every range."""

    def __init__(self):
        self.asked = []

    def suggest_int(self, name, low, high, log=False):
        self.asked.append(name)
        return low

    def suggest_float(self, name, low, high, log=False):
        self.asked.append(name)
        return low


def test_module_hooks_live_on_the_classes():
    assert list(MODULES) == ["leader", "kmeans", "gcs", "fcm"]
    assert [min_classes(m) for m in MODULES] == [1, 1, 3, 1]
    assert [m for m in MODULES if is_deterministic(m)] == ["leader"]
    assert scaled_params("leader") == ("threshold",)
    assert all(scaled_params(m) == () for m in ("kmeans", "gcs", "fcm"))
    trial = _FixedTrial()
    assert suggest_params("leader", trial) == {"threshold": 0.05}
    assert trial.asked == ["threshold_scale"]
    assert set(suggest_params("gcs", _FixedTrial())) == {"eps_b", "eps_n", "lam", "alpha", "beta"}


def test_plugin_hooks_default_and_override():
    spec = "sklearn.cluster:MiniBatchKMeans"
    assert min_classes(spec) == 1 and not is_deterministic(spec)
    assert suggest_params(spec, _FixedTrial()) == {} and scaled_params(spec) == ()
    assert not is_deterministic("no-such-plugin")
    # no random_state to take a seed: one seed, however many are asked for
    assert is_deterministic("sklearn.cluster:AgglomerativeClustering")

    class SaysStochastic(MiniBatchKMeans):
        deterministic = False

    assert not is_deterministic(SaysStochastic)

    class Custom(MiniBatchKMeans):
        min_classes = 4
        deterministic = True

        @classmethod
        def suggest_params(cls, trial):
            return {"batch_size": trial.suggest_int("batch_size", 64, 512)}

    assert min_classes(Custom) == 4 and is_deterministic(Custom)
    assert suggest_params(Custom, _FixedTrial()) == {"batch_size": 64}
