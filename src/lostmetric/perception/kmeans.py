"""K-Means perception module: scikit-learn's KMeans under the module contract."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np
from sklearn.base import BaseEstimator, ClusterMixin
from sklearn.cluster import KMeans
from sklearn.utils import check_random_state
from sklearn.utils.validation import check_is_fitted

from lostmetric.errors import InputError, is_integer
from lostmetric.perception._seeding import kmeans_plusplus
from lostmetric.perception._validation import (
    check_enough_samples,
    check_n_classes,
    check_signatures,
)

if TYPE_CHECKING:
    from optuna.trial import Trial


class KMeansModule(ClusterMixin, BaseEstimator):
    """K-Means (MacQueen) through :class:`sklearn.cluster.KMeans` (Lloyd's algorithm).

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
    random_state : int, RandomState or None, default=None

    Attributes
    ----------
    kmeans_ : sklearn.cluster.KMeans
        The fitted scikit-learn estimator.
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
    ):
        self.n_classes = n_classes
        self.n_init = n_init
        self.max_iter = max_iter
        self.tol = tol
        self.random_state = random_state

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
        check_is_fitted(self, "kmeans_")
        X = check_signatures(self, X, reset=False).astype(self.cluster_centers_.dtype, copy=False)
        return self.kmeans_.predict(X).astype(np.intp)
