"""Shared helpers for the benchmark tests: a small synthetic dataset and test plug-in modules.

Importable by worker processes as ``bench_helpers`` (the tests put this folder on PYTHONPATH).
"""

from __future__ import annotations

import os
import time
from pathlib import Path

import numpy as np
from sklearn.base import BaseEstimator, ClusterMixin
from sklearn.cluster import KMeans


def fake_result(key: str = "k", **fields):
    """A stored-result row (`ConfigResult`) with plain defaults; ``fields`` override them."""
    from lostmetric.benchmark.config import Settings
    from lostmetric.benchmark.store import ConfigResult

    n = fields.get("n", 5)
    row = dict(
        key=key,
        dataset="lab",
        fingerprint="fp",
        settings=Settings().to_dict(),
        signature="hue",
        module="kmeans",
        params={"n_init": 3},
        n=n,
        seed=0,
        random_state=7,
        rmse=0.5,
        localised_fraction=0.75,
        mean_steps=2.0,
        mean_area=1.25,
        n_areas=12.0,
        n_classes=n,
        scores=np.linspace(0, 1, 7),
    )
    return ConfigResult(**(row | fields))


def make_run(name: str, seed: int, n: int = 240, kind: str = "camera"):
    """A loop around a room whose signatures are smooth functions of the position (metres);
    ``kind`` is the run's sensor kind (``"laser"``: the benchmark scales its maps by the
    location spacing)."""
    from lostmetric.sources.run import Run

    rng = np.random.default_rng(seed)
    t = np.arange(n) * 0.2
    ang = np.linspace(0, 3.7 * np.pi, n) + seed
    r = 1.0 + 0.3 * np.sin(3 * ang)
    x, y = r * np.cos(ang), r * np.sin(ang)
    feat = np.stack([np.sin(2 * x + 0.1 * k) + np.cos(3 * y - 0.2 * k) for k in range(12)], 1)
    feat += rng.normal(0, 0.05, feat.shape)
    sigs = {"hue": feat.astype(np.float32), "intensity": (feat**2).astype(np.float32)}
    return Run(name, t, np.c_[x, y, ang], signatures=sigs, kind=kind)


def make_dataset(
    path: Path, name: str = "synthetic", n_test: int = 3, kind: str = "camera"
) -> Path:
    """Save a dataset with one training run and ``n_test`` test runs, all of ``kind``, at
    ``path``."""
    from lostmetric.sources.run import Dataset

    train = [make_run("train-0", 0, 480, kind)]
    test = [make_run(f"test-{i}", i + 1, kind=kind) for i in range(n_test)]
    Dataset(name, train, test, {}).save(path)
    return path


class SlowKMeans(ClusterMixin, BaseEstimator):
    """k-means whose ``fit`` also sleeps ``delay`` seconds (to keep workers busy in tests), and
    with ``hold_upto`` waits while the file ``gate`` exists before fitting ``hold_upto`` classes
    or fewer (to stop a run at a known point; the bench runs the largest N first)."""

    def __init__(
        self,
        n_classes: int = 8,
        delay: float = 0.0,
        random_state=None,
        hold_upto: int = 0,
        gate: str = "",
    ):
        self.n_classes = n_classes
        self.delay = delay
        self.random_state = random_state
        self.hold_upto = hold_upto
        self.gate = gate

    def fit(self, X, y=None):
        time.sleep(self.delay)
        while self.n_classes <= self.hold_upto and os.path.exists(self.gate):
            time.sleep(0.05)
        self.model_ = KMeans(self.n_classes, n_init=1, random_state=self.random_state).fit(X)
        self.labels_ = self.model_.labels_
        return self

    def predict(self, X):
        return self.model_.predict(X)


class PositionOracle(ClusterMixin, BaseEstimator):
    """Ignores the data and gives every sample class 0: one perception area per map."""

    def __init__(self, n_classes: int = 1, random_state=None):
        self.n_classes = n_classes
        self.random_state = random_state

    def fit(self, X, y=None):
        self.labels_ = np.zeros(len(X), dtype=int)
        return self

    def predict(self, X):
        return np.zeros(len(X), dtype=int)


class FragileKMeans(ClusterMixin, BaseEstimator):
    """k-means that raises in ``fit`` above ``max_ok`` classes and warns below it."""

    def __init__(self, n_classes: int = 8, max_ok: int = 5, random_state=None):
        self.n_classes = n_classes
        self.max_ok = max_ok
        self.random_state = random_state

    def fit(self, X, y=None):
        import warnings

        if self.n_classes > self.max_ok:
            raise RuntimeError(f"cannot make {self.n_classes} classes\nsecond line")
        warnings.warn("fragile fit", UserWarning, stacklevel=2)
        self.model_ = KMeans(self.n_classes, n_init=1, random_state=self.random_state).fit(X)
        self.labels_ = self.model_.labels_
        return self

    def predict(self, X):
        return self.model_.predict(X)


class FaultyLabels(ClusterMixin, BaseEstimator):
    """k-means whose ``predict`` breaks the module contract as ``fault`` says: ``"nan"`` (a NaN
    label), ``"half"`` (a label of 0.5), ``"text"`` (string labels), ``"many"`` (one class a
    row), ``"floats"`` or ``"objects"`` (integer classes as floats or as Python ints in an
    object array, which the contract allows) or ``"none"``;
    always seeded 0, so that only ``fault`` tells two of them apart."""

    def __init__(self, n_classes: int = 8, fault: str = "nan"):
        self.n_classes = n_classes
        self.fault = fault

    def fit(self, X, y=None):
        self.model_ = KMeans(self.n_classes, n_init=1, random_state=0).fit(X)
        self.labels_ = self.model_.labels_
        return self

    def predict(self, X):
        labels = self.model_.predict(X)
        if self.fault == "many":
            return np.arange(len(X))
        if self.fault == "text":
            return labels.astype(str)
        if self.fault == "none":
            return labels
        if self.fault == "objects":
            return np.array(labels.tolist(), dtype=object)
        out = labels.astype(float)
        if self.fault == "nan":
            out[3] = np.nan
        elif self.fault == "half":
            out[5] = 0.5
        return out


def make_drifting_dataset(path: Path) -> Path:
    """Like `make_dataset`, but every run has a drift-free ``truth`` and an ``odom`` that
    drifts away from it (0.4 m over a run)."""
    from dataclasses import replace

    from lostmetric.sources.run import Dataset

    def drift(run):
        s = np.linspace(0.0, 1.0, len(run.t))[:, None]
        odom = run.odom + np.c_[0.4 * s, -0.3 * s, 0.0 * s]
        return replace(run, truth=run.odom.copy(), odom=odom)

    train = [drift(make_run("train-0", 0, 480))]
    test = [drift(make_run(f"test-{i}", i + 1)) for i in range(3)]
    Dataset("drifting", train, test, {}).save(path)
    return path
