"""k-means++ seeding as scikit-learn draws it, with the distances that cannot matter skipped.

scikit-learn's ``kmeans_plusplus`` computes, for every new centre, the distances from its
``2 + int(ln N)`` candidates to all samples: on the default dataset that is 40% of a Fuzzy
C-Means fit and most of a K-Means fit at N = 400. `pruned_kmeans_plusplus` computes a
candidate's distance to a sample only when the triangle inequality allows it to be below the
sample's distance to its closest centre (Elkan 2003); elsewhere that closest distance is the
result anyway. The random draws, the local trials and the choices are scikit-learn's.

Each computed distance is scikit-learn's formula, ``-2 x.c + |c|^2 + |x|^2`` in float64 (float32
samples upcast, the result cast back, as scikit-learn does), with ``x.c`` summed over the
features in order with fused multiply-adds. That is how OpenBLAS sums the products of the
1,024-row chunks scikit-learn uses on float32 data (but for small chunks, and beyond 384
features, where it splits the sum), and then every distance is scikit-learn's bit for bit.
`kmeans_plusplus`, which the modules call, takes the pruned path only for float32 data of at
least `MIN_SAMPLES` samples and at most `MAX_FEATURES` features, once `blas_agrees` has found this
machine's BLAS to sum as `chain_dots` does for that shape; otherwise it is scikit-learn's own
function. The first centre's distances are scikit-learn's own.
"""

from __future__ import annotations

import math

import numba
import numpy as np
from sklearn.cluster import kmeans_plusplus as sklearn_kmeans_plusplus
from sklearn.metrics.pairwise import euclidean_distances
from sklearn.utils import check_random_state
from sklearn.utils.extmath import row_norms

from lostmetric.perception._fused import fma

MIN_SAMPLES = 2048
MAX_FEATURES = 384
_REL = 1e-5
_ABS = 4e-12
_NORM_ROWS = 4096


@numba.njit(cache=True, inline="always")
def _dots8(X, C, xs, ts, j):
    x0, x1, x2, x3, x4, x5, x6, x7 = (
        xs[j],
        xs[j + 1],
        xs[j + 2],
        xs[j + 3],
        xs[j + 4],
        xs[j + 5],
        xs[j + 6],
        xs[j + 7],
    )
    t0, t1, t2, t3, t4, t5, t6, t7 = (
        ts[j],
        ts[j + 1],
        ts[j + 2],
        ts[j + 3],
        ts[j + 4],
        ts[j + 5],
        ts[j + 6],
        ts[j + 7],
    )
    s0 = s1 = s2 = s3 = s4 = s5 = s6 = s7 = 0.0
    for k in range(X.shape[1]):
        s0 = fma(C[t0, k], np.float64(X[x0, k]), s0)
        s1 = fma(C[t1, k], np.float64(X[x1, k]), s1)
        s2 = fma(C[t2, k], np.float64(X[x2, k]), s2)
        s3 = fma(C[t3, k], np.float64(X[x3, k]), s3)
        s4 = fma(C[t4, k], np.float64(X[x4, k]), s4)
        s5 = fma(C[t5, k], np.float64(X[x5, k]), s5)
        s6 = fma(C[t6, k], np.float64(X[x6, k]), s6)
        s7 = fma(C[t7, k], np.float64(X[x7, k]), s7)
    return s0, s1, s2, s3, s4, s5, s6, s7


@numba.njit(cache=True, inline="always")
def _put(out, t, x, dot, cc, xx, closest):
    d = -2.0 * dot
    d = d + cc
    d = d + xx
    out[t, x] = d
    d = out[t, x]
    if not d >= 0.0:
        d = 0.0
    out[t, x] = closest if closest <= d else d


@numba.njit(cache=True, nogil=True)
def candidate_distances(X, C, c_sq, x_sq, bound, assign, reach, closest, out, xs, ts):
    """Fill ``out[t, x]`` with ``min(closest[x], d(C[t], X[x])^2)`` as scikit-learn computes it.

    ``bound[a, t]`` is a lower bound of the distance from centre ``a`` to candidate ``t``,
    ``assign[x]`` the centre at ``closest[x]`` and ``reach[x]`` twice an upper bound of that
    distance: where ``bound[assign[x], t] >= reach[x]`` the candidate is at least as far, and
    ``closest[x]`` is written without computing. The other pairs are queued in ``xs`` and
    ``ts`` (scratch of at least ``n * m + 8``) and summed eight at a time. Returns their number.
    """
    m = C.shape[0]
    q = 0
    for x in range(X.shape[0]):
        r = reach[x]
        a = assign[x]
        for t in range(m):
            if bound[a, t] < r:
                xs[q] = x
                ts[q] = t
                q += 1
            else:
                out[t, x] = closest[x]
    for j in range(q, q + 8):
        xs[j] = xs[0] if q else 0
        ts[j] = ts[0] if q else 0
    for j in range(0, q, 8):
        sums = _dots8(X, C, xs, ts, j)
        for i in range(min(8, q - j)):
            x = xs[j + i]
            t = ts[j + i]
            _put(out, t, x, sums[i], c_sq[t], x_sq[x], closest[x])
    return q


@numba.njit(cache=True, nogil=True)
def _reassign(before, after, assign, centre, reach, tol):
    for x in range(before.shape[0]):
        if after[x] < before[x]:
            assign[x] = centre
            reach[x] = 2.0 * np.sqrt(np.float64(after[x]) * (1.0 + _REL) + tol)


@numba.njit(cache=True, nogil=True)
def chain_dots(C, X, out):
    """``out[i, j]``: ``C[i] . X[j]`` summed over the features in order with fused multiply-adds."""
    for i in range(C.shape[0]):
        for j in range(X.shape[0]):
            s = 0.0
            for k in range(X.shape[1]):
                s = fma(C[i, k], np.float64(X[j, k]), s)
            out[i, j] = s


def sklearn_chunk(n_candidates: int, n_samples: int, n_features: int) -> int:
    """Rows of the float64 chunks in which scikit-learn's float32 distances upcast the samples.

    The rule of ``sklearn.metrics.pairwise._euclidean_distances_upcast`` (dense data): memory of
    about a tenth of the inputs and the result, at least 10 MiB in 8-byte words.
    """
    maxmem = max(
        ((n_candidates + n_samples) * n_features + n_candidates * n_samples) / 10, 10 * 2**17
    )
    tmp = 2.0 * n_features
    return max(int((-tmp + math.sqrt(tmp**2 + 4 * maxmem)) / 2), 1)


_AGREES: dict[tuple[int, int, int], bool] = {}


def blas_agrees(n_samples: int, n_features: int, trials: int) -> bool:
    """Whether this BLAS sums the products of scikit-learn's distances as `chain_dots` does.

    Checked once per shape, on random float32 data in scikit-learn's chunks for that shape (one
    full chunk and the last: the others are the same product): a BLAS orders each sum by the
    shape and the position alone, and another order changes the last bits of about half the
    float64 sums of random data.
    """
    key = (n_samples, n_features, trials)
    if key not in _AGREES:
        step = sklearn_chunk(trials, n_samples, n_features)
        sizes = [min(step, n_samples)] + ([n_samples % step] if n_samples > step else [])
        sizes = [size for size in sizes if size]
        rng = np.random.default_rng(0)
        Y = rng.random((sum(sizes), n_features), dtype=np.float32) * np.float32(255)
        C = Y[rng.choice(len(Y), min(trials, len(Y)), replace=False)].astype(np.float64)
        ours = np.empty((len(C), len(Y)))
        chain_dots(C, Y, ours)
        bounds = np.cumsum([0, *sizes])
        _AGREES[key] = all(
            np.array_equal(C @ Y[lo:hi].astype(np.float64).T, ours[:, lo:hi])
            for lo, hi in zip(bounds[:-1], bounds[1:], strict=True)
        )
    return _AGREES[key]


def kmeans_plusplus(X: np.ndarray, n_clusters: int, random_state=None):
    """k-means++ centres and their rows: :func:`sklearn.cluster.kmeans_plusplus`'s, for less.

    `pruned_kmeans_plusplus` where it gives scikit-learn's seeds (see the module), else
    scikit-learn's function (``X`` C-contiguous float32/float64, unit weights).
    """
    n, f = X.shape
    trials = 2 + int(np.log(n_clusters))
    if (
        X.dtype == np.float32
        and n >= MIN_SAMPLES
        and f <= MAX_FEATURES
        and blas_agrees(n, f, trials)
    ):
        return pruned_kmeans_plusplus(X, n_clusters, random_state)
    return sklearn_kmeans_plusplus(X, n_clusters, random_state=random_state)


def pruned_kmeans_plusplus(
    X: np.ndarray, n_clusters: int, random_state=None, *, prune: bool = True
) -> tuple[np.ndarray, np.ndarray]:
    """k-means++ centres of the C-contiguous float32/float64 samples ``X`` (unit weights).

    The same draws from ``random_state`` as :func:`sklearn.cluster.kmeans_plusplus`, the
    distances as the module says. ``prune=False`` computes every candidate's distances (for
    tests: the result is the same).

    Returns
    -------
    centres : ndarray of shape (n_clusters, n_features), the dtype of ``X``
    indices : ndarray of shape (n_clusters,), the rows of ``X`` chosen
    """
    rng = check_random_state(random_state)
    n, f = X.shape
    trials = 2 + int(np.log(n_clusters))
    x_sq = np.empty(n)
    for lo in range(0, n, _NORM_ROWS):
        x_sq[lo : lo + _NORM_ROWS] = row_norms(
            X[lo : lo + _NORM_ROWS].astype(np.float64), squared=True
        )
    tol = _ABS * float(x_sq.max(initial=0.0))
    weights = np.ones(n, dtype=X.dtype)
    indices = np.full(n_clusters, -1, dtype=int)
    indices[0] = rng.choice(n, p=weights / weights.sum())
    first = euclidean_distances(X[indices[:1]], X, squared=True)
    potential = first @ weights
    closest = first[0]
    assign = np.zeros(n, dtype=np.int64)
    reach = np.empty(n)
    _reassign(np.full(n, np.inf, dtype=X.dtype), closest, assign, 0, reach, tol)
    chosen = np.empty((n_clusters, f))
    chosen[0] = X[indices[0]]
    chosen_sq = np.empty(n_clusters)
    chosen_sq[0] = x_sq[indices[0]]
    xs = np.empty(n * trials + 8, dtype=np.int64)
    ts = np.empty(n * trials + 8, dtype=np.int64)
    if not prune:
        reach[:] = np.inf
    for c in range(1, n_clusters):
        draws = rng.uniform(size=trials) * potential
        candidates = np.searchsorted(np.cumsum(weights * closest), draws)
        np.clip(candidates, None, n - 1, out=candidates)
        C = X[candidates].astype(np.float64)
        c_sq = row_norms(C, squared=True)
        g = chosen[:c] @ C.T
        g *= -2.0
        g += c_sq[None, :]
        g += chosen_sq[:c, None]
        g -= tol
        np.maximum(g, 0.0, out=g)
        bound = np.sqrt(g)
        bound *= 1.0 - 1e-9
        dist = np.empty((trials, n), dtype=X.dtype)
        candidate_distances(X, C, c_sq, x_sq, bound, assign, reach, closest, dist, xs, ts)
        pots = dist @ weights.reshape(-1, 1)
        best = int(np.argmin(pots))
        potential = pots[best]
        if prune:
            _reassign(closest, dist[best], assign, c, reach, tol)
        closest = dist[best]
        indices[c] = candidates[best]
        chosen[c] = X[indices[c]]
        chosen_sq[c] = x_sq[indices[c]]
    return X[indices], indices
