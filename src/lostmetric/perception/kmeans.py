"""K-Means perception module: scikit-learn's KMeans under the module contract."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np
from sklearn.base import BaseEstimator, ClusterMixin
from sklearn.cluster import KMeans
from sklearn.metrics import pairwise_distances_argmin
from sklearn.utils import check_random_state
from sklearn.utils.validation import check_is_fitted

from lostmetric.errors import InputError, is_integer
from lostmetric.perception._seeding import kmeans_plusplus
from lostmetric.perception._validation import (
    check_enough_samples,
    check_n_classes,
    check_signatures,
    nearest_centre,
)

if TYPE_CHECKING:
    from optuna.trial import Trial


ALGORITHMS = ("lloyd", "macqueen")
"""``lloyd``: scikit-learn's batch iterations to convergence (the default); ``macqueen``: the
sequential update of MacQueen (1967), the paper's reference [8]."""


class KMeansModule(ClusterMixin, BaseEstimator):
    """K-Means: :class:`sklearn.cluster.KMeans` (Lloyd's algorithm), or MacQueen's sequential one.

    Parameters
    ----------
    n_classes : int, default=8
        Number of classes: the paper's N (passed as ``n_clusters``).
    n_init : int, default=1
        Number of k-means++ restarts; the best inertia is kept. With one, the seeds come from
        ``perception._seeding.kmeans_plusplus`` on the centred samples, as scikit-learn seeds
        them, with the distances that cannot change a choice skipped.
    max_iter : int, default=300
        Most Lloyd iterations a run.
    tol : float, default=1e-4
        Relative tolerance on the centre shift (scikit-learn's definition).
    algorithm : {"lloyd", "macqueen"}, default="lloyd"
        ``macqueen``: from the same k-means++ seeds (one draw; ``n_init``, ``max_iter`` and
        ``tol`` unused), one pass over the other samples in data order, each moving its nearest
        centre to the running mean of the samples it has taken (MacQueen 1967). Unlike Lloyd's,
        the result depends on the order of the samples.
    random_state : int, RandomState or None, default=None

    Attributes
    ----------
    kmeans_ : sklearn.cluster.KMeans or None
        The fitted scikit-learn estimator (``None`` for ``macqueen``).
    cluster_centers_ : ndarray of shape (n_classes, n_features)
    labels_ : ndarray of shape (n_samples,)
    inertia_ : float
        Sum of squared distances to the nearest centre (signature units squared).
    n_iter_ : int
    n_features_in_ : int
    """

    @staticmethod
    def suggest_params(trial: Trial) -> dict[str, Any]:
        """Parameters besides N suggested by an Optuna ``trial`` (see `perception.plugins`)."""
        return {
            "n_init": trial.suggest_int("n_init", 1, 5),
            "max_iter": trial.suggest_int("max_iter", 50, 500, log=True),
            "tol": trial.suggest_float("tol", 1e-6, 1e-2, log=True),
        }

    def __init__(
        self,
        n_classes: int = 8,
        n_init: int = 1,
        max_iter: int = 300,
        tol: float = 1e-4,
        random_state=None,
        algorithm: str = "lloyd",
    ):
        self.n_classes = n_classes
        self.n_init = n_init
        self.max_iter = max_iter
        self.tol = tol
        self.random_state = random_state
        self.algorithm = algorithm

    def fit(self, X, y=None):
        """Fit K-Means to the signatures ``X`` (n_samples, n_features).

        Returns
        -------
        self
        """
        name = type(self).__name__
        n_classes = check_n_classes(self.n_classes, name)
        X = check_signatures(self, X, reset=True)
        check_enough_samples(X, n_classes, name)
        if self.algorithm not in ALGORITHMS:
            raise InputError(
                f"{name}: algorithm must be one of {ALGORITHMS}, got {self.algorithm!r}"
            )
        if self.algorithm == "macqueen":
            rows = kmeans_plusplus(
                X - X.mean(axis=0), n_classes, check_random_state(self.random_state)
            )[1]
            centres = macqueen_pass(X, rows)
            self.kmeans_ = None
            self.cluster_centers_ = centres
            self.labels_ = pairwise_distances_argmin(X, centres).astype(np.intp)
            self.inertia_ = float(((X - centres[self.labels_]) ** 2).sum())
            self.n_iter_ = 1
            return self
        random_state = self.random_state
        init = "k-means++"
        if is_integer(self.n_init) and self.n_init == 1:
            random_state = check_random_state(random_state)
            init = X[kmeans_plusplus(X - X.mean(axis=0), n_classes, random_state)[1]]
        try:
            km = KMeans(
                n_clusters=n_classes,
                init=init,
                n_init=self.n_init,
                max_iter=self.max_iter,
                tol=self.tol,
                random_state=random_state,
            ).fit(X)
        except InputError:
            raise
        except (ValueError, TypeError) as err:
            raise InputError(f"{name}: {err}") from None
        self.kmeans_ = km
        self.cluster_centers_ = km.cluster_centers_
        self.labels_ = km.labels_.astype(np.intp)
        self.inertia_ = float(km.inertia_)
        self.n_iter_ = int(km.n_iter_)
        return self

    def predict(self, X) -> np.ndarray:
        """Nearest centre of each sample (n_samples,)."""
        check_is_fitted(self, "cluster_centers_")
        if self.kmeans_ is None:  # macqueen
            return nearest_centre(self, X)
        X = check_signatures(self, X, reset=False).astype(self.cluster_centers_.dtype, copy=False)
        return self.kmeans_.predict(X).astype(np.intp)


def macqueen_pass(X: np.ndarray, seeds: np.ndarray) -> np.ndarray:
    """MacQueen's sequential k-means from the centres ``X[seeds]``: each other sample, in
    order, joins its nearest centre (the first on a tie), which moves to the mean of the samples
    it holds. Returns the centres (len(seeds), n_features), in ``X``'s dtype."""
    centres = X[seeds].astype(np.float64)
    counts = np.ones(len(seeds))
    norms = (centres**2).sum(axis=1)
    skip = np.zeros(X.shape[0], dtype=bool)
    skip[seeds] = True
    for i in np.flatnonzero(~skip):
        x = X[i].astype(np.float64)
        j = int(np.argmin(norms - 2.0 * (centres @ x)))
        counts[j] += 1.0
        centres[j] += (x - centres[j]) / counts[j]
        norms[j] = centres[j] @ centres[j]
    return centres.astype(X.dtype)
