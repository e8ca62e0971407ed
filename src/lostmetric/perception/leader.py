"""Hartigan's leader algorithm as a scikit-learn clusterer."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numba
import numpy as np
from sklearn.base import BaseEstimator, ClusterMixin
from sklearn.metrics import (
    pairwise_distances,
    pairwise_distances_argmin,
    pairwise_distances_argmin_min,
)

from lostmetric.perception._validation import (
    check_n_classes,
    check_positive,
    check_signatures,
    nearest_centre,
    warn_if_constant,
)

if TYPE_CHECKING:
    from optuna.trial import Trial

#: Samples used by the threshold rules.
THRESHOLD_SUBSAMPLE = 2000
#: Fraction of those samples the ``"coverage"`` threshold must cover (see default_threshold).
THRESHOLD_COVERAGE = 0.9
#: The default threshold as a fraction of the median distance between signatures.
THRESHOLD_FRACTION = 0.5


@numba.njit(cache=True, fastmath=True, nogil=True)
def _leader_pass(X, threshold2, n_max, leader_rows, labels):  # pragma: no cover - compiled
    """Leader phase of the pass: stop once ``n_max`` leaders exist; return (stop row, leaders)."""
    n, d = X.shape
    n_leaders = 0
    for i in range(n):
        found = -1
        for j in range(n_leaders):
            row = leader_rows[j]
            dist = 0.0
            k = 0
            while k < d:
                stop = min(k + 16, d)
                for t in range(k, stop):
                    diff = X[i, t] - X[row, t]
                    dist += diff * diff
                if dist > threshold2:
                    break
                k = stop
            if dist <= threshold2:
                found = j
                break
        if found >= 0:
            labels[i] = found
        else:
            leader_rows[n_leaders] = i
            labels[i] = n_leaders
            n_leaders += 1
            if n_leaders == n_max:
                return i + 1, n_leaders
    return n, n_leaders


def _uncovered(sub: np.ndarray, threshold: float, n_classes: int) -> int:
    """Samples of ``sub`` farther than ``threshold`` from every leader of a capped pass."""
    rows = np.empty(n_classes, dtype=np.intp)
    labels = np.empty(sub.shape[0], dtype=np.intp)
    stop, n_leaders = _leader_pass(sub, threshold * threshold, n_classes, rows, labels)
    if stop == sub.shape[0]:
        return 0
    _, dist = pairwise_distances_argmin_min(sub[stop:], sub[rows[:n_leaders]])
    return int((dist > threshold).sum())


def _subsample(X: np.ndarray) -> np.ndarray:
    step = max(1, X.shape[0] // THRESHOLD_SUBSAMPLE)
    return np.ascontiguousarray(X[::step][:THRESHOLD_SUBSAMPLE])


def uncovered_allowed(n_samples: int) -> int:
    """Most of ``n_samples`` that the ``"coverage"`` threshold may leave uncovered:
    ``floor((1 - THRESHOLD_COVERAGE) * n_samples)``, with the float product's rounding
    absorbed (``(1 - 0.9) * 2000`` is 199.99999999999997, and 200 are allowed)."""
    return int(np.floor((1.0 - THRESHOLD_COVERAGE) * n_samples + 1e-9))


def median_distance(X: np.ndarray) -> float:
    """Median Euclidean distance between pairs of ``THRESHOLD_SUBSAMPLE`` evenly spaced rows
    of ``X`` (signature units); 0 for fewer than two rows."""
    sub = _subsample(np.asarray(X))
    if sub.shape[0] < 2:
        return 0.0
    d = pairwise_distances(sub.astype(np.float64))
    return float(np.median(d[np.triu_indices(sub.shape[0], 1)]))


def fixed_threshold(X: np.ndarray) -> float:
    """The default leader threshold T (signature units), chosen once from the training data.

    T is ``THRESHOLD_FRACTION`` (one half) of the median distance between two training
    signatures (:func:`median_distance`): a signature joins a leader that is nearer than half
    the typical separation of two views of the environment. T does not depend on N, which only
    caps the number of leaders (the paper fixes every module parameter but N).
    """
    return THRESHOLD_FRACTION * median_distance(X)


def default_threshold(X: np.ndarray, n_classes: int) -> float:
    """The ``"coverage"`` leader threshold T (signature units), which depends on N.

    A leader pass with at most ``n_classes`` leaders is run over ``THRESHOLD_SUBSAMPLE``
    evenly spaced samples, in data order. T is the smallest threshold (by bisection, to 1e-4
    relative precision) at which no more than ``1 - THRESHOLD_COVERAGE`` of those samples
    end up farther than T from every leader. A smaller T would use the leaders up on the
    first samples and leave much of the data unrepresented; a few outlying signatures do
    not inflate T. T is 0 when there are no more samples than classes.

    Parameters
    ----------
    X : ndarray of shape (n_samples, n_features)
    n_classes : int

    Returns
    -------
    float
    """
    n = X.shape[0]
    if n <= n_classes:
        return 0.0
    sub = _subsample(X)
    allowed = uncovered_allowed(sub.shape[0])
    lo, hi = 0.0, 2.0 * float(np.sqrt(((sub - sub[0]) ** 2).sum(axis=1).max()))
    if hi == 0.0:
        return 0.0
    while hi - lo > 1e-4 * hi:
        mid = 0.5 * (lo + hi)
        if _uncovered(sub, mid, n_classes) <= allowed:
            hi = mid
        else:
            lo = mid
    return hi


class Leader(ClusterMixin, BaseEstimator):
    """Hartigan's leader algorithm: one pass over the signatures in data order.

    A sample joins the first existing leader within distance ``threshold``, otherwise it
    becomes a new leader. Once ``n_classes`` leaders exist, every further sample joins its
    nearest leader. ``predict`` assigns the nearest leader.

    Parameters
    ----------
    n_classes : int, default=8
        Most classes (leaders) the module may create: the paper's N.
    threshold : float, "coverage" or None, default=None
        Distance threshold T in signature units (Euclidean). None chooses it once from the
        training data, independent of N (:func:`fixed_threshold`); ``"coverage"`` is this
        project's earlier rule, recomputed for every N (:func:`default_threshold`).
    random_state : None
        Accepted for the common module interface; the algorithm is deterministic.

    Attributes
    ----------
    cluster_centers_ : ndarray of shape (n_leaders, n_features)
        The leaders (copies of the samples that founded each class).
    leader_indices_ : ndarray of shape (n_leaders,)
        Row of each leader in the training data.
    labels_ : ndarray of shape (n_samples,)
        Class given to each training sample by the pass (first leader within T during the
        growth phase, nearest leader afterwards); it can differ from ``predict`` on the same
        data, which always takes the nearest leader.
    threshold_ : float
        The threshold used.
    n_leaders_ : int
        Leaders (classes) the pass created, at most ``n_classes``.
    n_features_in_ : int
    """

    deterministic = True
    """The pass ignores ``random_state``: the benchmark runs one seed."""
    scaled_params: tuple[str, ...] = ("threshold",)
    """``threshold`` is suggested in units of the training signatures' median distance."""

    @staticmethod
    def suggest_params(trial: Trial) -> dict[str, Any]:
        """Parameters besides N suggested by an Optuna ``trial``; ``threshold`` is a scale."""
        return {"threshold": trial.suggest_float("threshold_scale", 0.05, 3.0, log=True)}

    def __init__(self, n_classes: int = 8, threshold: float | None = None, random_state=None):
        self.n_classes = n_classes
        self.threshold = threshold
        self.random_state = random_state

    def fit(self, X, y=None):
        """Run the leader pass over ``X`` in row order.

        Parameters
        ----------
        X : array-like of shape (n_samples, n_features)
            Signatures, in the order the robot saw them.
        y : ignored

        Returns
        -------
        self
        """
        name = type(self).__name__
        n_classes = check_n_classes(self.n_classes, name)
        X = check_signatures(self, X, reset=True)
        warn_if_constant(X, type(self).__name__)
        if self.threshold is None:
            threshold = fixed_threshold(X)
        elif isinstance(self.threshold, str) and self.threshold == "coverage":
            threshold = default_threshold(X, n_classes)
        else:
            threshold = check_positive(self.threshold, "threshold", name, allow_zero=True)
        labels = np.empty(X.shape[0], dtype=np.intp)
        rows = np.empty(n_classes, dtype=np.intp)
        stop, n_leaders = _leader_pass(X, threshold * threshold, n_classes, rows, labels)
        rows = rows[:n_leaders].copy()
        centres = X[rows].copy()
        if stop < X.shape[0]:
            labels[stop:] = pairwise_distances_argmin(X[stop:], centres)
        self.threshold_ = threshold
        self.n_leaders_ = int(n_leaders)
        self.leader_indices_ = rows
        self.cluster_centers_ = centres
        self.labels_ = labels
        return self

    def predict(self, X) -> np.ndarray:
        """Nearest leader of each sample.

        Parameters
        ----------
        X : array-like of shape (n_samples, n_features)

        Returns
        -------
        ndarray of shape (n_samples,)
        """
        return nearest_centre(self, X)
