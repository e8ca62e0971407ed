"""k-means++ seeding as scikit-learn draws it, with the distances that cannot matter skipped.

scikit-learn's ``kmeans_plusplus`` computes, for every new centre, the distances from its
``2 + int(ln N)`` candidates to all samples: on the default dataset that is 40% of a Fuzzy
C-Means fit and most of a K-Means fit at N = 400. Here a candidate's distance to a sample is
computed only when the triangle inequality allows it to be below the sample's distance to its
closest centre (Elkan 2003); elsewhere that closest distance is the result anyway. The random
draws, the local trials and the choices are scikit-learn's.

Each computed distance is scikit-learn's formula, ``-2 x.c + |c|^2 + |x|^2`` in float64 (float32
samples upcast, the result cast back, as scikit-learn does), with ``x.c`` summed over the
features in order with fused multiply-adds. That is how OpenBLAS's kernels sum the products for
the shapes scikit-learn uses, so the seeds are scikit-learn's bit for bit there (the tests check
it on integer-valued data, where every order gives the same sums, and the docs on the default
dataset); it does not depend on the BLAS. The first centre's distances are scikit-learn's own.
"""

from __future__ import annotations

import numba
import numpy as np
from numba import types
from numba.extending import intrinsic
from sklearn.metrics.pairwise import euclidean_distances
from sklearn.utils import check_random_state
from sklearn.utils.extmath import row_norms

_REL = 1e-5
_ABS = 4e-12


@intrinsic
def _fma(typingctx, a, b, c):
    """``a * b + c`` rounded once (LLVM's ``fma``, whatever the compiler's contraction)."""
    sig = types.float64(types.float64, types.float64, types.float64)

    def codegen(context, builder, signature, args):
        return builder.fma(*args)

    return sig, codegen


@numba.njit(cache=True, inline="always")
def _dots4(X, x, C, t0, t1, t2, t3):
    s0 = 0.0
    s1 = 0.0
    s2 = 0.0
    s3 = 0.0
    for k in range(X.shape[1]):
        xk = np.float64(X[x, k])
        s0 = _fma(C[t0, k], xk, s0)
        s1 = _fma(C[t1, k], xk, s1)
        s2 = _fma(C[t2, k], xk, s2)
        s3 = _fma(C[t3, k], xk, s3)
    return s0, s1, s2, s3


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
def candidate_distances(X, C, c_sq, x_sq, bound, assign, reach, closest, out):
    """Fill ``out[t, x]`` with ``min(closest[x], d(C[t], X[x])^2)`` as scikit-learn computes it.

    ``bound[a, t]`` is a lower bound of the distance from centre ``a`` to candidate ``t``,
    ``assign[x]`` the centre at ``closest[x]`` and ``reach[x]`` twice an upper bound of that
    distance: where ``bound[assign[x], t] >= reach[x]`` the candidate is at least as far, and
    ``closest[x]`` is written without computing. Returns the number of distances computed.
    """
    m = C.shape[0]
    ts = np.empty(m, dtype=np.int64)
    computed = 0
    for x in range(X.shape[0]):
        cx = closest[x]
        r = reach[x]
        a = assign[x]
        nt = 0
        for t in range(m):
            if bound[a, t] < r:
                ts[nt] = t
                nt += 1
            else:
                out[t, x] = cx
        computed += nt
        xx = x_sq[x]
        for j in range(0, nt, 4):
            t0 = ts[j]
            t1 = ts[j + 1] if j + 1 < nt else t0
            t2 = ts[j + 2] if j + 2 < nt else t0
            t3 = ts[j + 3] if j + 3 < nt else t0
            s0, s1, s2, s3 = _dots4(X, x, C, t0, t1, t2, t3)
            _put(out, t0, x, s0, c_sq[t0], xx, cx)
            if j + 1 < nt:
                _put(out, t1, x, s1, c_sq[t1], xx, cx)
            if j + 2 < nt:
                _put(out, t2, x, s2, c_sq[t2], xx, cx)
            if j + 3 < nt:
                _put(out, t3, x, s3, c_sq[t3], xx, cx)
    return computed


@numba.njit(cache=True, nogil=True)
def _reassign(before, after, assign, centre, reach, tol):
    for x in range(before.shape[0]):
        if after[x] < before[x]:
            assign[x] = centre
            reach[x] = 2.0 * np.sqrt(np.float64(after[x]) * (1.0 + _REL) + tol)


def kmeans_plusplus(
    X: np.ndarray, n_clusters: int, random_state=None, *, prune: bool = True
) -> tuple[np.ndarray, np.ndarray]:
    """k-means++ centres of the C-contiguous float32/float64 samples ``X`` (unit weights).

    The same draws from ``random_state`` as :func:`sklearn.cluster.kmeans_plusplus`.
    ``prune=False`` computes every candidate's distances (for tests: the result is the same).

    Returns
    -------
    centres : ndarray of shape (n_clusters, n_features), the dtype of ``X``
    indices : ndarray of shape (n_clusters,), the rows of ``X`` chosen
    """
    rng = check_random_state(random_state)
    n, f = X.shape
    trials = 2 + int(np.log(n_clusters))
    X64 = X if X.dtype == np.float64 else X.astype(np.float64)
    x_sq = row_norms(X64, squared=True)
    tol = _ABS * float(x_sq.max(initial=0.0))
    weights = np.ones(n, dtype=X.dtype)
    indices = np.full(n_clusters, -1, dtype=int)
    indices[0] = rng.choice(n, p=weights / weights.sum())
    first = euclidean_distances(X[indices[:1]], X, squared=True)
    potential = first @ weights
    closest = first[0]
    assign = np.zeros(n, dtype=np.int64)
    reach = 2.0 * np.sqrt(closest.astype(np.float64) * (1.0 + _REL) + tol)
    if not prune:
        reach[:] = np.inf
    for c in range(1, n_clusters):
        draws = rng.uniform(size=trials) * potential
        candidates = np.searchsorted(np.cumsum(weights * closest), draws)
        np.clip(candidates, None, n - 1, out=candidates)
        C = X64[candidates]
        c_sq = row_norms(C, squared=True)
        g = X64[indices[:c]] @ C.T
        g *= -2.0
        g += c_sq[None, :]
        g += x_sq[indices[:c], None]
        g -= tol
        np.maximum(g, 0.0, out=g)
        bound = np.sqrt(g)
        bound *= 1.0 - 1e-9
        dist = np.empty((trials, n), dtype=X.dtype)
        candidate_distances(X, C, c_sq, x_sq, bound, assign, reach, closest, dist)
        pots = dist @ weights.reshape(-1, 1)
        best = int(np.argmin(pots))
        potential = pots[best]
        if prune:
            _reassign(closest, dist[best], assign, c, reach, tol)
        closest = dist[best]
        indices[c] = candidates[best]
    return X[indices], indices
