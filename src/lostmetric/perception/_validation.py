"""Input checks shared by the perception space modules."""

from __future__ import annotations

import warnings

import numpy as np
from sklearn.base import BaseEstimator
from sklearn.metrics import pairwise_distances_argmin
from sklearn.utils.validation import check_is_fitted, validate_data

from lostmetric.errors import InputError, InputWarning, is_finite_real, is_integer


def check_signatures(
    estimator: BaseEstimator, X, *, reset: bool, min_samples: int = 1
) -> np.ndarray:
    """Validate a signature matrix and return it as a float32/float64 C-contiguous array.

    Parameters
    ----------
    estimator : BaseEstimator
        The module; ``n_features_in_`` is set on it when ``reset`` is true and checked otherwise.
    X : array-like of shape (n_samples, n_features)
        Perception signatures (sensor units).
    reset : bool
        True in ``fit``, False in ``predict``.
    min_samples : int
        Fewest samples accepted.

    Raises
    ------
    InputError
        For NaN or infinite values, a wrong shape, too few samples or a feature count that
        differs from the one seen in ``fit``.
    """
    name = type(estimator).__name__
    try:
        X = validate_data(estimator, X, reset=reset, dtype=[np.float64, np.float32], order="C")
    except InputError:
        raise
    except ValueError as err:
        raise InputError(f"{name}: bad signatures: {err}") from None
    if X.shape[0] < min_samples:
        raise InputError(
            f"{name}: n_samples={X.shape[0]} is too few: at least {min_samples} are needed"
        )
    if X.size:
        largest, limit = float(np.abs(X).max()), distance_limit(X.dtype, X.shape[1])
        if largest > limit:
            raise InputError(
                f"{name}: signature values reach {largest:.3g}, beyond {limit:.3g}, where squared "
                f"distances of {X.dtype} overflow; rescale the signatures"
            )
    return X


def warn_if_constant(X: np.ndarray, name: str) -> None:
    """Warn (`InputWarning`) when every training signature is the same: one class at most."""
    if X.shape[0] > 1 and np.array_equal(X.min(axis=0), X.max(axis=0)):
        warnings.warn(
            f"{name}: all {X.shape[0]:,} training signatures are the same, so they make one class "
            "(a covered camera, a blank scan?)",
            InputWarning,
            stacklevel=3,
        )


def distance_limit(dtype: np.dtype, n_features: int) -> float:
    """The largest signature magnitude whose squared distances cannot overflow ``dtype``:
    a difference is at most twice it in each of ``n_features`` features."""
    return float(np.sqrt(np.finfo(dtype).max / max(n_features, 1)) / 2)


def check_int(value, what: str, name: str, minimum: int = 1) -> int:
    """Return ``value`` as an int, or raise InputError if it is not an integer >= minimum."""
    if not is_integer(value):
        raise InputError(f"{name}: {what} must be an integer >= {minimum}, got {value!r}")
    if value < minimum:
        raise InputError(f"{name}: {what} must be >= {minimum}, got {value}")
    return int(value)


def check_n_classes(n_classes, name: str) -> int:
    """Return ``n_classes`` (the paper's N) as an int, or raise InputError if it is < 1."""
    return check_int(n_classes, "n_classes", name)


def check_enough_samples(X: np.ndarray, n_classes: int, name: str) -> None:
    """Raise InputError if ``X`` has fewer samples than ``n_classes``."""
    if X.shape[0] < n_classes:
        raise InputError(f"{name}: n_samples={X.shape[0]} should be >= n_classes={n_classes}")


def check_positive(
    value, what: str, name: str, *, allow_zero: bool = False, upper: float | None = None
) -> float:
    """Return ``value`` as a float, or raise InputError if it is out of range."""
    if not is_finite_real(value):  # a Real (int, float, numpy scalar), compared as it is
        raise InputError(f"{name}: {what} must be a finite number, got {value!r}")
    if value < 0 or (value == 0 and not allow_zero) or (upper is not None and value > upper):
        bound = ">= 0" if allow_zero else "> 0"
        if upper is not None:
            bound += f" and <= {upper}"
        raise InputError(f"{name}: {what} must be {bound}, got {value!r}")
    return float(value)


def nearest_centre(estimator: BaseEstimator, X) -> np.ndarray:
    """Index of the nearest reference vector (Euclidean) for each row of ``X``."""
    check_is_fitted(estimator, "cluster_centers_")
    X = check_signatures(estimator, X, reset=False)
    centres = estimator.cluster_centers_.astype(X.dtype, copy=False)
    return pairwise_distances_argmin(X, centres).astype(np.intp)
