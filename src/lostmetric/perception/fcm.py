"""Fuzzy C-Means (Bezdek 1981) as a scikit-learn clusterer."""

from __future__ import annotations

import warnings
from typing import TYPE_CHECKING, Any

import numba
import numpy as np
from sklearn.base import BaseEstimator, ClusterMixin
from sklearn.utils import check_random_state
from sklearn.utils.validation import check_is_fitted
from threadpoolctl import threadpool_limits

from lostmetric.errors import InputError
from lostmetric.perception._fused import fma
from lostmetric.perception._seeding import kmeans_plusplus
from lostmetric.perception._validation import (
    check_enough_samples,
    check_int,
    check_n_classes,
    check_positive,
    check_signatures,
)

if TYPE_CHECKING:
    from optuna.trial import Trial

_EPS2 = float(np.finfo(np.float64).eps) ** 2

MIN_SPREAD = 1e-12
"""Smallest RMS distance of the signatures to their mean that FCM fits (signature units).

Squared distances are clamped at ``_EPS2`` (distances at 2.2e-16, as scikit-fuzzy does), so
data about that small all look equally far from every centre: at 1e-16 it found 2 of 3 clear
clusters, at 1e-17 none. 1e-12 keeps a margin of four orders of magnitude."""


def _power_cutoff(m: float, dtype) -> float:
    """Smallest ratio ``r`` whose ``r ** (1 / (m - 1))`` is a normal number of ``dtype``.

    Smaller ratios would give subnormal memberships, which change no sum they enter (each row
    holds a membership of 1 before normalising) but make ``power`` many times slower; they are
    set to zero instead. 0 for m = 2, where no power is taken.
    """
    if m == 2.0:
        return 0.0
    return float(np.finfo(dtype).tiny) ** (m - 1.0)


def fuzzifier(n_samples: int, n_features: int) -> float:
    """The default fuzzifier m for ``n_samples`` points in ``n_features`` dimensions.

    Schwaemmle & Jensen (2010, Bioinformatics 26(22):2841, eq. 5) fit the largest m at which
    Fuzzy C-Means still finds structure in random data of that size:
    ``m = 1 + (1418 / N + 22.05) D^-2 + (12.33 / N + 0.243) D^(-0.0406 ln N - 0.1134)``.
    Larger m makes every centre collapse onto the data mean. The value is capped at Bezdek's
    customary m = 2, which the formula exceeds for few samples in few dimensions. For 16,000
    signatures of 128 sectors m = 1.022.
    """
    n = float(max(2, n_samples))
    d = float(max(1, n_features))
    m = (
        1.0
        + (1418.0 / n + 22.05) * d**-2
        + (12.33 / n + 0.243) * d ** (-0.0406 * np.log(n) - 0.1134)
    )
    return float(min(2.0, m))


class CentreCollapseWarning(UserWarning):
    """Two or more Fuzzy C-Means centres collapsed onto the data mean (high dimensions)."""


def _sq_distances(X: np.ndarray, x_sq: np.ndarray, centres: np.ndarray) -> np.ndarray:
    d2 = X @ centres.T
    d2 *= -2.0
    d2 += x_sq[:, None]
    d2 += np.einsum("ij,ij->i", centres, centres)[None, :]
    return np.maximum(d2, 0.0, out=d2)


def memberships(d2: np.ndarray, m: float, *, copy: bool = True) -> np.ndarray:
    """Fuzzy memberships from squared distances ``d2`` (n_samples, n_classes).

    ``u_ij = 1 / sum_k (d_ij / d_ik) ** (2 / (m - 1))``, computed relative to each row's
    smallest distance so that it neither overflows nor divides by zero; distances are
    clamped at machine epsilon as scikit-fuzzy does. ``copy=False`` overwrites ``d2``.
    """
    u = np.array(d2, copy=True) if copy else d2
    np.maximum(u, _EPS2, out=u)
    np.divide(u.min(axis=1, keepdims=True), u, out=u)
    if m != 2.0:
        live = u >= _power_cutoff(m, u.dtype)
        u[~live] = 0.0
        _power_where(u, 1.0 / (m - 1.0), live)
    u /= u.sum(axis=1, keepdims=True)
    return u


def _power_where(a: np.ndarray, p: float, live: np.ndarray) -> np.ndarray:
    """In place: ``a = a ** p`` where ``live`` (``a`` is 0 elsewhere).

    Near m = 1 only a few per cent of the memberships are non-zero, and ``power`` is the most
    expensive step; the elements are the same values as those of ``np.power(a, p)``.
    """
    a[live] = np.power(a[live], p)
    return a


def _weights(u: np.ndarray, m: float, out: np.ndarray | None = None) -> np.ndarray:
    if m == 2.0:
        return np.multiply(u, u, out=out)
    return np.power(u, m, out=out)


@numba.njit(cache=True, nogil=True)
def _relative_inverse(
    g, x_sq, c_sq, um, eps2, neg2, zero, cutoff, far, idx, vals, record, weighted, listed
):
    """In place: ``g`` (X c^T) -> min_k d_ik^2 / d_ij^2; returns sum um * d^2 (float64), k.

    Element for element the operations, in the dtype of ``g``, of `_sq_distances` followed by
    the first steps of `memberships` (``eps2``, ``neg2``, ``zero``, ``cutoff`` are of that
    dtype; ratios below ``cutoff`` become zero, see `_power_cutoff`). With ``record`` the ``k``
    non-zero ratios also go, in row-major order, to ``vals[:k]`` and their flat indices to
    ``idx[:k]``. A squared distance above ``far`` times the row's smallest gives a ratio below
    ``cutoff`` whatever the rounding, and is not divided. The objective sums in row-major
    order the weights that are not zero: with ``listed``, those at the flat indices
    ``weighted`` (row-major, and every non-zero weight among them).
    """
    n, c = g.shape
    flat_um = um.reshape(-1)
    objective = 0.0
    k = 0
    t = 0
    lows = np.empty(8, dtype=g.dtype)
    for i in range(n):
        row = g[i]
        xs = x_sq[i]
        for j in range(c):
            d2 = row[j] * neg2
            d2 = d2 + xs
            row[j] = max(d2 + c_sq[j], zero)
        low = max(_smallest(row, lows), eps2)
        if listed:
            end = (i + 1) * c
            while t < weighted.size and weighted[t] < end:
                e = weighted[t]
                if flat_um[e] != 0:
                    objective += float(flat_um[e]) * float(row[e - i * c])
                t += 1
        else:
            weights = um[i]
            for j in range(c):
                if weights[j] != 0:
                    objective += float(weights[j]) * float(row[j])
        beyond = low * far
        for j in range(c):
            d2 = row[j]
            if d2 > beyond:
                row[j] = zero
                continue
            r = low / max(d2, eps2)
            if r < cutoff:
                row[j] = zero
            else:
                row[j] = r
                if record:
                    idx[k] = i * c + j
                    vals[k] = r
                    k += 1
    return objective, k


@numba.njit(cache=True, inline="always")
def _smallest(row, lows):
    """The smallest of ``row``, in eight running minima (the same value in any order)."""
    c = row.size
    for q in range(8):
        lows[q] = row[0]
    j = 0
    while j + 8 <= c:
        for q in range(8):
            v = row[j + q]
            lows[q] = v if v < lows[q] else lows[q]
        j += 8
    low = lows[0]
    for q in range(1, 8):
        low = lows[q] if lows[q] < low else low
    for q in range(j, c):
        low = row[q] if row[q] < low else low
    return low


def _far_ratio(cutoff: float, dtype) -> np.floating:
    """A ratio ``f`` of ``dtype`` such that ``low / d < cutoff`` (rounded) when ``d > f low``.

    ``1 / cutoff`` raised by 2^-18, far more than the roundings of ``f low`` and of the
    division; infinite for ``cutoff == 0``.
    """
    if cutoff == 0.0:
        return dtype(np.inf)
    return dtype(min((1.0 / cutoff) * (1.0 + 2.0**-18), float(np.finfo(dtype).max)))


@numba.njit(cache=True)
def _scatter(a, idx, vals, clear):
    """In place: ``a.flat[idx] = vals``, every other element set to 0 first if ``clear``."""
    flat = a.reshape(-1)
    if clear:
        flat[:] = 0
    for t in range(vals.size):
        flat[idx[t]] = vals[t]


@numba.njit(cache=True)
def _gather(a, idx, vals):
    """In place: ``vals = a.flat[idx]``."""
    flat = a.reshape(-1)
    for t in range(vals.size):
        vals[t] = flat[idx[t]]


@numba.njit(cache=True, nogil=True)
def _sparse_normalise(v, total, u, live, before):
    """`_normalise` (m != 2) where ``v`` is zero but at ``live`` and ``u`` but at ``before``.

    Both lists are flat indices, ``live`` in row-major order; the change is the largest over
    the entries of either, the others being 0 before and after.
    """
    c = v.shape[1]
    flat_v, flat_u = v.reshape(-1), u.reshape(-1)
    i, start = 0, 0
    for t in range(live.size):
        e = live[t]
        while e >= start + c:
            i += 1
            start += c
        flat_v[e] = flat_v[e] / total[i]
    change = 0.0
    for lst in (before, live):
        for t in range(lst.size):
            e = lst[t]
            change = max(change, abs(flat_v[e] - flat_u[e]))
            flat_u[e] = flat_v[e]
    return change


@numba.njit(cache=True, nogil=True)
def _rescatter(a, before, live, vals):
    """In place: ``a.flat[before] = 0``, then ``a.flat[live] = vals``."""
    flat = a.reshape(-1)
    for t in range(before.size):
        flat[before[t]] = 0
    for t in range(live.size):
        flat[live[t]] = vals[t]


@numba.njit(cache=True, fastmath={"nnan", "ninf"})
def _normalise(v, total, u, um, colsum, square):
    """In place: ``u`` <- v / total (per row); returns max |change|; ``square``: um <- u * u."""
    n, c = v.shape
    change = 0.0
    colsum[:] = 0.0
    for i in range(n):
        t = total[i]
        vi, ui = v[i], u[i]
        for j in range(c):
            vi[j] = vi[j] / t
        for j in range(c):
            change = max(change, abs(vi[j] - ui[j]))
            ui[j] = vi[j]
        if square:
            wi = um[i]
            for j in range(c):
                w = vi[j] * vi[j]
                wi[j] = w
                colsum[j] += w
    return change


def _centres(X: np.ndarray, um: np.ndarray, colsum: np.ndarray | None = None) -> np.ndarray:
    if colsum is None:
        colsum = um.sum(axis=0)
    return (um.T @ X) / colsum[:, None]


SUM_BLOCK = 448
"""Samples per partial sum of a sparse centre update (OpenBLAS's SkylakeX ``SGEMM_DEFAULT_Q``)."""
SUM_UNROLL = 16
"""Rounding of the last two partial sums' split (its ``SGEMM_DEFAULT_UNROLL_M``)."""
_ABSORB_SUM = np.float32(2.0**-100)
SPARSE_SHARE = 0.75
"""Largest share of non-zero memberships at which an iteration visits only those (measured:
docs/perception.md; above it the BLAS product over every weight is faster)."""


def sum_bounds(n_samples: int) -> np.ndarray:
    """First sample of each partial sum of `sparse_centres`, then ``n_samples`` and a sentinel.

    The rule of OpenBLAS's level-3 driver: blocks of `SUM_BLOCK` samples while at least two
    remain, the rest in two halves rounded up to `SUM_UNROLL` (one block if it fits).
    """
    bounds, start = [0], 0
    while start < n_samples:
        size = n_samples - start
        if size >= 2 * SUM_BLOCK:
            size = SUM_BLOCK
        elif size > SUM_BLOCK:
            size = -(-(size // 2) // SUM_UNROLL) * SUM_UNROLL
        start += size
        bounds.append(start)
    bounds.append(np.iinfo(np.int64).max)
    return np.array(bounds, dtype=np.int64)


_AGREES: dict[tuple[int, int, int], bool] = {}


def blas_sums_as_sparse(n_samples: int, n_classes: int, n_features: int) -> bool:
    """Whether this BLAS, on one thread, sums float32 ``um^T X`` as `sparse_centres` does.

    Checked once per shape on random data with one weight in ten non-zero (a wrong block size
    changed 7-9% of such sums, a thread split or another kernel most of them). Where it does
    not, the centres come from the BLAS.
    """
    key = (n_samples, n_classes, n_features)
    if key not in _AGREES:
        rng = np.random.default_rng(0)
        X = rng.random((n_samples, n_features), dtype=np.float32) * np.float32(255)
        um = rng.random((n_samples, n_classes), dtype=np.float32)
        um[rng.random(um.shape) >= 0.1] = 0
        live = np.flatnonzero(um)
        v = um.reshape(-1)[live]
        acc, sums = np.empty((2, n_classes, n_features), dtype=np.float32)
        colsum = np.empty(n_classes, dtype=np.float32)
        bounds = sum_bounds(n_samples)
        bits = v.view(np.uint32)
        sparse_centres(X, live, v, bits, absorbed_floor(X), n_classes, bounds, acc, sums, colsum)
        with threadpool_limits(limits=1, user_api="blas"):
            dense = um.T @ X
        _AGREES[key] = bool(np.array_equal(dense, sums))
    return _AGREES[key]


def absorbed_floor(X: np.ndarray) -> np.float32:
    """Smallest magnitude of a sum that a subnormal weight times any of ``X`` cannot change.

    ``|w x| < 2^-126 max|X|``, and a float32 ``a`` of magnitude at least ``max|X| 2^-101`` has
    an ulp of more than twice that, so ``fma(w, x, a) == a``.
    """
    return np.float32(max(float(np.abs(X).max(initial=0.0)), 2.0**-25) * 2.0**-101)


@numba.njit(cache=True, nogil=True)
def sparse_centres(X, idx, vals, bits, absorbed, n_classes, bounds, acc, out, colsum):
    """In place: ``out`` <- ``um^T X`` and ``colsum`` <- ``um.sum(axis=0)`` from um's non-zeros.

    ``um`` is given by its non-zero entries in row-major order: flat indices ``idx`` (``i *
    n_classes + j``) and values ``vals``. Each element of ``out`` is summed over the samples in
    order with fused multiply-adds, in partial sums from 0 over the blocks between ``bounds``
    (`sum_bounds`) added up in turn: the order of OpenBLAS's single-thread ``sgemm`` on
    SkylakeX, so that a zero weight, which changes no such sum, is skipped. ``colsum`` is summed
    in sample order, as NumPy sums along the first axis of two or more columns (one column it
    sums pairwise). ``acc`` is scratch of ``out``'s shape.
    """
    f = X.shape[1]
    for j in range(n_classes):
        colsum[j] = 0
        for k in range(f):
            acc[j, k] = 0
            out[j, k] = 0
    block = 1
    i, start = 0, 0
    for t in range(vals.size):
        while idx[t] >= start + n_classes:
            i += 1
            start += n_classes
        j = idx[t] - start
        while i >= bounds[block]:
            _flush(acc, out)
            block += 1
        w = vals[t]
        aj = acc[j]
        if bits[t] & 0x7F800000 == 0:
            if bits[t] & 0x7FFFFF == 0:
                continue
            if _absorbs(aj, absorbed) and abs(colsum[j]) >= _ABSORB_SUM:
                continue
        colsum[j] += w
        xi = X[i]
        for k in range(f):
            aj[k] = fma(w, xi[k], aj[k])
    _flush(acc, out)


@numba.njit(cache=True, inline="always")
def _absorbs(a, floor):
    for k in range(a.size):
        if not abs(a[k]) >= floor:
            return False
    return True


@numba.njit(cache=True, inline="always")
def _flush(acc, out):
    for j in range(acc.shape[0]):
        for k in range(acc.shape[1]):
            out[j, k] += acc[j, k]
            acc[j, k] = 0


def _iterate(X, x_sq, u, m, tol, max_iter):
    """Alternate centres and memberships, updating ``u`` in place.

    Returns the last centres, the number of iterations and the objective (float64 sum).
    Gives the same numbers, bit for bit, as the plain NumPy sequence `_weights`, `_centres`,
    `_sq_distances`, `memberships` (with single-thread OpenBLAS on SkylakeX, whose sums
    `sparse_centres` follows); only the loops between the BLAS products and NumPy's ``power``
    and row sums are fused and compiled. For m != 2 ``power`` is taken of the non-zero
    memberships only, gathered into one contiguous array, and while at most `SPARSE_SHARE` of
    them are non-zero, the centres, objective and normalisation visit only those.
    """
    dtype = X.dtype.type
    n_classes = u.shape[1]
    um = _weights(u, m)
    powered = m != 2.0
    # m != 2: every iteration sums the column sums itself, before the centres.
    colsum = np.empty(n_classes, dtype=um.dtype) if powered else um.sum(axis=0)
    g = np.empty_like(u)
    exponent = 1.0 / (m - 1.0)
    consts = dtype(_EPS2), dtype(-2.0), dtype(0.0), dtype(_power_cutoff(m, X.dtype))
    consts = (*consts, _far_ratio(float(consts[3]), dtype))
    size = u.size if powered else 0
    few = SPARSE_SHARE * u.size
    idx, vals = np.empty(size, dtype=np.int64), np.empty(size, dtype=u.dtype)
    before = np.zeros(size, dtype=np.int64)
    n_before = 0
    if powered:
        nonzero = np.flatnonzero(u)
        n_before = nonzero.size
        before[:n_before] = nonzero
        live = np.flatnonzero(um)
        v = um.reshape(-1)[live]
    summed = (
        powered
        and n_classes > 1
        and X.dtype == np.float32
        and blas_sums_as_sparse(X.shape[0], n_classes, X.shape[1])
    )
    if summed:
        bounds = sum_bounds(X.shape[0])
        absorbed = absorbed_floor(X)
        acc, sums = np.empty((2, n_classes, X.shape[1]), dtype=X.dtype)
    n_iter, objective = 0, 0.0
    while n_iter < max_iter:
        n_iter += 1
        if summed and live.size <= few:
            bits = v.view(np.uint32)
            sparse_centres(X, live, v, bits, absorbed, n_classes, bounds, acc, sums, colsum)
            centres = sums / colsum[:, None]
        else:
            if powered:
                um.sum(axis=0, out=colsum)
            centres = _centres(X, um, colsum)
        np.matmul(X, centres.T, out=g)
        c_sq = np.einsum("ij,ij->i", centres, centres)
        earlier = before[:n_before]
        listed = powered and n_before <= few
        objective, k = _relative_inverse(
            g, x_sq, c_sq, um, *consts, idx, vals, powered, earlier, listed
        )
        if not powered:
            change = _normalise(g, g.sum(axis=1), u, um, colsum, True)
        else:
            live, v = idx[:k], vals[:k]
            _scatter(g, live, np.power(v, exponent, out=v), False)
            if max(k, n_before) <= few:
                change = _sparse_normalise(g, g.sum(axis=1), u, live, earlier)
                _gather(u, live, v)
                _rescatter(um, earlier, live, np.power(v, m, out=v))
            else:
                change = _normalise(g, g.sum(axis=1), u, um, colsum, False)
                _gather(u, live, v)
                _scatter(um, live, np.power(v, m, out=v), True)
            before[:k] = live
            n_before = k
        if change <= tol:
            break
    return centres, n_iter, float(objective)


class FuzzyCMeans(ClusterMixin, BaseEstimator):
    """Fuzzy C-Means (Bezdek): alternating optimisation of memberships and centres.

    Starting from a fuzzy partition ``u0`` each iteration computes the centres
    ``c_j = sum_i u_ij^m x_i / sum_i u_ij^m`` and then the memberships from the distances to
    them (scikit-fuzzy's order, so both give the same numbers from the same ``u0``). It stops
    when no membership changes by more than ``tol`` or after ``max_iter`` iterations.

    Parameters
    ----------
    n_classes : int, default=8
        Number of fuzzy classes: the paper's N.
    m : float or "auto", default="auto"
        Fuzzifier (> 1). ``"auto"`` takes :func:`fuzzifier` of the training data's size
        (Schwaemmle & Jensen 2010): 1.022 for 16,000 signatures of 128 sectors, where the
        customary m = 2 makes most centres collapse onto the data mean.
    tol : float, default=1e-4
        Largest change of any membership at which iteration stops.
    max_iter : int, default=30
        Most iterations. Near m = 1 the memberships are almost hard and, as in Lloyd's
        k-means, a few samples keep changing class for many iterations while ``J_m`` hardly
        moves (on the simulated lab, blue signatures, N = 50, m = 1.022: ``J_m`` is within
        0.2% of its converged value after 30 iterations).
    init : {"k-means++", "random"} or ndarray of shape (n_classes, n_features)
        Start: memberships from k-means++ centres, a random fuzzy partition (uniform numbers
        normalised per sample, as scikit-fuzzy does), or memberships from given centres.
    collapse_tol : float, default=0.1
        A centre closer to the data mean than ``collapse_tol`` times the RMS distance of the
        samples to that mean counts as collapsed; two or more collapsed centres raise a
        :class:`CentreCollapseWarning`.
    random_state : int, RandomState or None, default=None

    Attributes
    ----------
    cluster_centers_ : ndarray of shape (n_classes, n_features)
    labels_ : ndarray of shape (n_samples,)
        Class of highest membership of each training sample.
    m_ : float
        The fuzzifier used.
    n_iter_ : int
    n_collapsed_ : int
        Centres found collapsed onto the data mean.
    objective_ : float
        Final value of ``J_m = sum_ij u_ij^m d_ij^2`` (signature units squared), from the
        memberships before the last centre update, summed in float64.
    n_features_in_ : int
    """

    @staticmethod
    def suggest_params(trial: Trial) -> dict[str, Any]:
        """Parameters besides N suggested by an Optuna ``trial`` (see `perception.plugins`)."""
        return {
            "m": trial.suggest_float("m", 1.1, 3.0),
            "tol": trial.suggest_float("tol", 1e-6, 1e-2, log=True),
            "max_iter": trial.suggest_int("max_iter", 20, 300, log=True),
            "collapse_tol": trial.suggest_float("collapse_tol", 0.01, 0.5, log=True),
        }

    def __init__(
        self,
        n_classes: int = 8,
        m: float | str = "auto",
        tol: float = 1e-4,
        max_iter: int = 30,
        init="k-means++",
        collapse_tol: float = 0.1,
        random_state=None,
    ):
        self.n_classes = n_classes
        self.m = m
        self.tol = tol
        self.max_iter = max_iter
        self.init = init
        self.collapse_tol = collapse_tol
        self.random_state = random_state

    def _initial_memberships(self, X, x_sq, n_classes, m, rng) -> np.ndarray:
        name = type(self).__name__
        init = self.init
        if isinstance(init, str) and init == "random":
            u = rng.random_sample((X.shape[0], n_classes))
            return (u / u.sum(axis=1, keepdims=True)).astype(X.dtype)
        if isinstance(init, str) and init == "k-means++":
            centres, _ = kmeans_plusplus(X, n_classes, rng)
        elif isinstance(init, str):
            raise InputError(
                f"{name}: init must be 'k-means++', 'random' or an array, got {init!r}"
            )
        else:
            centres = np.asarray(init, dtype=X.dtype)
            if centres.shape != (n_classes, X.shape[1]) or not np.isfinite(centres).all():
                raise InputError(
                    f"{name}: init centres must be finite with shape "
                    f"({n_classes}, {X.shape[1]}), got {centres.shape}"
                )
        return memberships(_sq_distances(X, x_sq, centres), m)

    def fit(self, X, y=None):
        """Fit the fuzzy partition to the signatures ``X`` (n_samples, n_features).

        Returns
        -------
        self
        """
        name = type(self).__name__
        n_classes = check_n_classes(self.n_classes, name)
        if not (isinstance(self.m, str) and self.m == "auto"):
            m = check_positive(self.m, "m", name)
            if m <= 1.0:
                raise InputError(f"{name}: the fuzzifier m must be > 1, got {self.m!r}")
        tol = check_positive(self.tol, "tol", name, allow_zero=True)
        max_iter = check_int(self.max_iter, "max_iter", name)
        collapse_tol = check_positive(self.collapse_tol, "collapse_tol", name, allow_zero=True)
        X = check_signatures(self, X, reset=True)
        if isinstance(self.m, str):
            m = fuzzifier(X.shape[0], X.shape[1])
        check_enough_samples(X, n_classes, name)
        spread = self._spread(X)
        if spread == 0.0:
            raise InputError(
                f"{name}: all {X.shape[0]:,} training signatures are the same, so there is "
                "nothing to cluster (a covered camera, a blank scan?)"
            )
        if spread < MIN_SPREAD:
            raise InputError(
                f"{name}: the signatures lie within {spread:.3g} of their mean (RMS), below "
                f"{MIN_SPREAD:g}, where distances reach the floor of 2.2e-16 that memberships "
                "are clamped at; rescale the signatures"
            )
        rng = check_random_state(self.random_state)
        x_sq = np.einsum("ij,ij->i", X, X)
        u = self._initial_memberships(X, x_sq, n_classes, m, rng)
        try:
            centres, n_iter, objective = _iterate(X, x_sq, u, m, tol, max_iter)
        except ZeroDivisionError:
            raise InputError(
                f"{type(self).__name__}: every membership of a sample vanished (its distances "
                "to the centres are out of float range); rescale the signatures or the init"
            ) from None
        self.m_ = m
        self.cluster_centers_ = centres
        self.labels_ = u.argmax(axis=1).astype(np.intp)
        self.n_iter_ = n_iter
        self.objective_ = objective
        self.n_collapsed_ = self._count_collapsed(X, centres, collapse_tol, spread)
        if self.n_collapsed_ >= 2:
            warnings.warn(
                f"{name}: {self.n_collapsed_} of {n_classes} centres collapsed onto the data "
                f"mean (m={m}, {X.shape[1]} dimensions); their memberships are nearly equal, "
                "so the classes are not meaningful. Try a smaller m or fewer dimensions.",
                CentreCollapseWarning,
                stacklevel=2,
            )
        return self

    @staticmethod
    def _spread(X) -> float:
        """RMS distance of the samples to their mean."""
        return float(np.sqrt(((X - X.mean(axis=0)) ** 2).sum(axis=1).mean()))

    @staticmethod
    def _count_collapsed(X, centres, collapse_tol, spread) -> int:
        """Centres nearer the data mean than ``collapse_tol`` times the ``spread`` (`_spread`)."""
        if spread == 0.0:
            return 0
        mean = X.mean(axis=0)
        return int((np.linalg.norm(centres - mean, axis=1) < collapse_tol * spread).sum())

    def predict_proba(self, X) -> np.ndarray:
        """Memberships of each sample in each class, rows summing to 1 (n_samples, n_classes)."""
        check_is_fitted(self, "cluster_centers_")
        X = check_signatures(self, X, reset=False)
        x_sq = np.einsum("ij,ij->i", X, X)
        centres = self.cluster_centers_.astype(X.dtype, copy=False)
        return memberships(_sq_distances(X, x_sq, centres), float(self.m_))

    def predict(self, X) -> np.ndarray:
        """Class of highest membership of each sample (n_samples,)."""
        return self.predict_proba(X).argmax(axis=1).astype(np.intp)
