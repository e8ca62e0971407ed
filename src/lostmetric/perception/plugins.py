"""Perception modules from names, import paths and third-party entry points.

What the benchmark needs to know of a module beyond the scikit-learn interface, its class may
say with these optional attributes (the built-in modules define all of them; a plug-in that
defines none gets the defaults):

- ``min_classes`` : int, default 1. Smallest N the module accepts.
- ``deterministic`` : bool, default False for a class with a ``random_state`` parameter and
  True for one without (it is given no seed). The result does not depend on ``random_state``,
  so the benchmark runs one seed.
- ``suggest_params(trial) -> dict`` : static or class method, default none (only N is
  searched). The parameters besides N that an Optuna ``trial`` suggests.
- ``scaled_params`` : tuple of str, default ``()``. Parameters that ``suggest_params`` gives in
  units of the training signatures' median Euclidean distance; the search multiplies them by it.
"""

from __future__ import annotations

import importlib
import inspect
from importlib import metadata
from typing import TYPE_CHECKING, Any

import numpy as np
from sklearn.base import BaseEstimator, ClusterMixin, clone
from sklearn.neighbors import NearestCentroid
from sklearn.utils.validation import check_is_fitted

from lostmetric.errors import InputError
from lostmetric.perception._validation import check_signatures
from lostmetric.perception.fcm import FuzzyCMeans
from lostmetric.perception.gcs import GrowingCellStructures
from lostmetric.perception.kmeans import KMeansModule
from lostmetric.perception.leader import Leader

if TYPE_CHECKING:
    from optuna.trial import Trial

MODULES: dict[str, type] = {
    "leader": Leader,
    "kmeans": KMeansModule,
    "gcs": GrowingCellStructures,
    "fcm": FuzzyCMeans,
}
"""The built-in perception modules by name, in the paper's order (Table 2 rows)."""

#: Entry-point group in which third-party packages register perception modules.
ENTRY_POINT_GROUP = "lostmetric.modules"

#: Parameter names, in order of preference, that receive the paper's N.
CLASS_COUNT_PARAMS = ("n_classes", "n_clusters", "n_components")


def _import_path(spec: str) -> object:
    module_name, _, qualname = spec.partition(":")
    if not module_name or not qualname:
        raise InputError(f"module spec {spec!r} is not of the form 'package.module:Class'")
    try:
        obj = importlib.import_module(module_name)
    except ImportError as err:
        raise InputError(f"cannot import {module_name!r} for module {spec!r}: {err}") from None
    for part in qualname.split("."):
        try:
            obj = getattr(obj, part)
        except AttributeError:
            hint = (
                "; a class defined in a notebook or script is not there in worker processes: "
                "put it in an importable module, or run with n_jobs=1"
                if module_name == "__main__"
                else ""
            )
            raise InputError(
                f"{module_name!r} has no {qualname!r} (module {spec!r}){hint}"
            ) from None
    return obj


def _entry_point(name: str) -> object:
    found = [ep for ep in metadata.entry_points(group=ENTRY_POINT_GROUP) if ep.name == name]
    if not found:
        known = sorted(MODULES)
        plugins = sorted(ep.name for ep in metadata.entry_points(group=ENTRY_POINT_GROUP))
        raise InputError(
            f"unknown perception module {name!r}: built-in modules are {known}, registered "
            f"plug-ins ({ENTRY_POINT_GROUP!r}) are {plugins}, or give 'package.module:Class'"
        )
    try:
        return found[0].load()
    except Exception as err:  # a broken third-party package must not crash with a traceback
        raise InputError(f"plug-in {name!r} ({found[0].value}) failed to load: {err}") from None


def resolve_module(spec: str | type) -> type:
    """The estimator class named by ``spec``.

    Parameters
    ----------
    spec : str or type
        A built-in name (``"leader"``, ``"kmeans"``, ``"gcs"``, ``"fcm"``), an import path
        ``"package.module:Class"``, the name of an entry point in the group
        ``lostmetric.modules``, or a class.

    Returns
    -------
    type
        A class with ``fit`` and either ``predict`` or ``fit_predict``.

    Raises
    ------
    InputError
        If the name is unknown, the import fails, or the object is not a clusterer class.
    """
    cls: object
    if isinstance(spec, type):
        cls = spec
    elif not isinstance(spec, str) or not spec:
        raise InputError(f"perception module must be a name or a class, got {spec!r}")
    elif spec in MODULES:
        cls = MODULES[spec]
    elif ":" in spec:
        cls = _import_path(spec)
    else:
        cls = _entry_point(spec)
    if not isinstance(cls, type) or not hasattr(cls, "fit"):
        raise InputError(f"perception module {spec!r} is not an estimator class with fit()")
    if not (hasattr(cls, "predict") or hasattr(cls, "fit_predict")):
        raise InputError(f"perception module {spec!r} has neither predict() nor fit_predict()")
    return cls


def min_classes(spec: str | type) -> int:
    """Smallest N the module ``spec`` accepts: its class's ``min_classes`` (default 1)."""
    return int(getattr(resolve_module(spec), "min_classes", 1))


def is_deterministic(spec: str | type) -> bool:
    """Whether the module ``spec`` ignores its seed: its class's ``deterministic``, or, when the
    class does not say, whether it has no ``random_state`` parameter to take a seed.

    ``False`` when the class cannot be resolved.
    """
    try:
        cls = resolve_module(spec)
        if hasattr(cls, "deterministic"):
            return bool(cls.deterministic)
        return "random_state" not in _param_names(cls)
    except Exception:
        return False


def suggest_params(spec: str | type, trial: Trial) -> dict[str, Any]:
    """Parameters of the module ``spec`` besides N suggested by an Optuna ``trial``.

    From its class's ``suggest_params(trial)``; ``{}`` (only N is searched) without one.
    """
    hook = getattr(resolve_module(spec), "suggest_params", None)
    return dict(hook(trial)) if callable(hook) else {}


def scaled_params(spec: str | type) -> tuple[str, ...]:
    """Parameters that the module's ``suggest_params`` gives in median-distance units."""
    return tuple(getattr(resolve_module(spec), "scaled_params", ()))


def _param_names(cls: type) -> list[str]:
    klass: Any = cls  # scikit-learn has no type information
    if issubclass(klass, BaseEstimator):
        return list(klass._get_param_names())
    sig = inspect.signature(klass.__init__)
    return [p for p in sig.parameters if p != "self"]


def make_module(spec: str | type, n_classes: int, random_state=None, **params) -> BaseEstimator:
    """Build a perception module with at most ``n_classes`` classes.

    ``n_classes`` goes to the estimator's own class-count parameter (the first of
    ``n_classes``, ``n_clusters``, ``n_components`` it has), ``random_state`` to its
    ``random_state`` if it has one, ``params`` unchanged. A clusterer that cannot predict
    unseen data (no ``predict``, e.g. AgglomerativeClustering) is wrapped in
    :class:`NearestCentroidPredictor`.

    Raises
    ------
    InputError
        If ``spec`` cannot be resolved, the estimator has no class-count parameter, a
        parameter is unknown, or construction fails.
    """
    cls = resolve_module(spec)
    names = _param_names(cls)
    count = next((p for p in CLASS_COUNT_PARAMS if p in names), None)
    if count is None:
        raise InputError(
            f"perception module {cls.__name__} has no class-count parameter "
            f"({', '.join(CLASS_COUNT_PARAMS)}), so the benchmark cannot set N"
        )
    unknown = sorted(set(params) - set(names))
    if unknown:
        raise InputError(f"{cls.__name__} has no parameter(s) {unknown}; it takes {names}")
    params = {**params, count: n_classes}
    if "random_state" in names:
        params["random_state"] = random_state
    try:
        est = cls(**params)
    except (TypeError, ValueError) as err:
        raise InputError(f"cannot build {cls.__name__}({params}): {err}") from None
    if not hasattr(est, "predict"):
        est = NearestCentroidPredictor(est)
    return est


class NearestCentroidPredictor(ClusterMixin, BaseEstimator):
    """Give a clusterer without ``predict`` a nearest-centroid ``predict``.

    ``fit`` runs the wrapped clusterer's ``fit_predict``; its classes are renumbered
    0..n-1 (noise labels below 0, as DBSCAN gives, are dropped) and
    :class:`sklearn.neighbors.NearestCentroid` is fitted to the labelled samples.
    ``predict`` assigns the class whose centroid (mean signature) is nearest (Euclidean).

    Parameters
    ----------
    estimator : estimator
        A clusterer with ``fit_predict`` or ``fit`` and ``labels_``.

    Attributes
    ----------
    estimator_ : estimator
        The fitted clone.
    cluster_centers_ : ndarray of shape (n_found, n_features)
    labels_ : ndarray of shape (n_samples,)
    n_features_in_ : int
    """

    def __init__(self, estimator=None):
        self.estimator = estimator

    def fit(self, X, y=None):
        """Cluster ``X`` with the wrapped estimator and fit the centroids.

        Returns
        -------
        self
        """
        if self.estimator is None:
            raise InputError("NearestCentroidPredictor: no estimator to wrap")
        X = check_signatures(self, X, reset=True)
        est = clone(self.estimator)
        raw = np.asarray(est.fit_predict(X) if hasattr(est, "fit_predict") else est.fit(X).labels_)
        keep = raw >= 0
        classes, labels = np.unique(raw[keep], return_inverse=True)
        if classes.size == 0:
            raise InputError(f"{type(est).__name__} put every sample in noise; nothing to predict")
        out = np.full(raw.shape, -1, dtype=np.intp)
        out[keep] = labels
        if classes.size == 1:
            self.centroid_model_ = None
            self.cluster_centers_ = X[keep].mean(axis=0, keepdims=True)
        else:
            self.centroid_model_ = NearestCentroid().fit(X[keep], labels)
            self.cluster_centers_ = self.centroid_model_.centroids_
        self.estimator_ = est
        self.labels_ = out
        return self

    def predict(self, X) -> np.ndarray:
        """Class of the nearest centroid of each sample (n_samples,)."""
        check_is_fitted(self, "estimator_")
        X = check_signatures(self, X, reset=False)
        if self.centroid_model_ is None:
            return np.zeros(X.shape[0], dtype=np.intp)
        return self.centroid_model_.predict(X).astype(np.intp)
