"""Growing Cell Structures (Fritzke 1993, ICSI TR-93-026) as a scikit-learn clusterer."""

from __future__ import annotations

import warnings
from collections.abc import Iterator
from dataclasses import dataclass
from itertools import combinations
from typing import TYPE_CHECKING, Any

import numba
import numpy as np
from sklearn.base import BaseEstimator, ClusterMixin
from sklearn.exceptions import ConvergenceWarning
from sklearn.utils import check_random_state

from lostmetric.errors import InputError
from lostmetric.perception._validation import (
    check_int,
    check_n_classes,
    check_positive,
    check_signatures,
    nearest_centre,
    warn_if_constant,
)

if TYPE_CHECKING:
    from optuna.trial import Trial


@numba.njit(cache=True, fastmath=True, nogil=True)
def _insert(W, adj, tau, n, alpha):  # pragma: no cover - compiled
    """Insert cell ``n`` between q (highest counter) and its farthest neighbour f."""
    q = 0
    for i in range(1, n):
        if tau[i] > tau[q]:
            q = i
    f = -1
    far = -1.0
    for j in range(n):
        if adj[q, j]:
            dist = 0.0
            for t in range(W.shape[1]):
                diff = W[q, t] - W[j, t]
                dist += diff * diff
            if dist > far:
                far = dist
                f = j
    r = n
    for t in range(W.shape[1]):
        W[r, t] = 0.5 * (W[q, t] + W[f, t])
    for j in range(n):
        if adj[q, j] and adj[f, j]:
            adj[r, j] = True
            adj[j, r] = True
    adj[r, q] = adj[q, r] = True
    adj[r, f] = adj[f, r] = True
    adj[q, f] = adj[f, q] = False
    n_r = 0
    for j in range(n):
        if adj[r, j]:
            n_r += 1
    share = alpha / n_r
    tau[r] = 0.0
    for j in range(n):
        if adj[r, j]:
            given = share * tau[j]
            tau[j] -= given
            tau[r] += given
    return q, f, r


@numba.njit(cache=True, fastmath=True, nogil=True)
def _run(
    X, order, pos, step, W, adj, tau, n, n_target, eps_b, eps_n, beta, lam, alpha, max_steps, out
):  # pragma: no cover - compiled
    """Adapt to ``X[order[pos:]]`` until one insertion is made, ``order`` ends or max_steps.

    Returns (pos, step, n, inserted) and writes (q, f, r) of an insertion into ``out``.
    """
    d = X.shape[1]
    keep = 1.0 - beta
    while pos < order.shape[0] and step < max_steps:
        x = X[order[pos]]
        pos += 1
        step += 1
        s = 0
        best = np.inf
        for i in range(n):
            dist = 0.0
            for t in range(d):
                diff = x[t] - W[i, t]
                dist += diff * diff
            if dist < best:
                best = dist
                s = i
        for t in range(d):
            W[s, t] += eps_b * (x[t] - W[s, t])
        for j in range(n):
            if adj[s, j]:
                for t in range(d):
                    W[j, t] += eps_n * (x[t] - W[j, t])
        tau[s] += 1.0
        for i in range(n):
            tau[i] *= keep
        if step % lam == 0 and n < n_target:
            q, f, r = _insert(W, adj, tau, n, alpha)
            out[0] = q
            out[1] = f
            out[2] = r
            return pos, step, n + 1, True
    return pos, step, n, False


def _in_simplex(adj: np.ndarray, cell: int, k: int) -> bool:
    """Whether ``cell`` belongs to a k-simplex: a clique of k+1 cells in ``adj``."""
    nbrs = np.flatnonzero(adj[cell])
    return any(adj[np.ix_(c, c)].sum() == k * (k - 1) for c in combinations(nbrs, k))


def _edge_in_simplex(adj: np.ndarray, i: int, j: int, k: int) -> bool:
    common = np.flatnonzero(adj[i] & adj[j])
    return any(adj[np.ix_(c, c)].sum() == (k - 1) * (k - 2) for c in combinations(common, k - 1))


def simplex_violations(adj: np.ndarray, k: int) -> list[int]:
    """Cells of the adjacency matrix ``adj`` that belong to no k-simplex."""
    return [i for i in range(adj.shape[0]) if not _in_simplex(adj, i, k)]


@dataclass(frozen=True)
class Insertion:
    """One insertion: new cell ``r`` between ``q`` (highest counter) and ``f``.

    ``adjacency`` and ``centres`` are copies of the network right after the insertion,
    ``common`` the common neighbours of q and f before it, ``n_cells`` the network size.
    """

    q: int
    f: int
    r: int
    common: tuple[int, ...]
    n_cells: int
    adjacency: np.ndarray
    centres: np.ndarray


class GrowingCellStructures(ClusterMixin, BaseEstimator):
    """Growing Cell Structures (Fritzke 1993): an adaptive complex of k-simplices.

    The network starts as one k-simplex of k+1 cells placed on random samples. For each
    input (samples drawn in a fresh random order every epoch) the best-matching cell moves
    by ``eps_b`` and its direct neighbours by ``eps_n`` toward the input, the winner's
    signal counter grows by 1 and all counters decay by the factor (1 - ``beta``). Every
    ``lam`` inputs a cell r is inserted midway between q, the cell with the highest counter,
    and f, the neighbour of q farthest from it; r is connected to q, f and every common
    neighbour of q and f, and the edge q-f is removed. Counters are redistributed by
    Fritzke's rule with the Voronoi-volume ratio replaced by a constant: each neighbour c
    of r gives r the fraction ``alpha / |N_r|`` of its counter (total count is conserved).
    Growth stops at ``n_classes`` cells; adaptation then goes on without insertions until at
    least ``min_epochs`` passes over the data have been presented in all.

    Parameters
    ----------
    n_classes : int, default=8
        Final number of cells: the paper's N.
    k : int, default=2
        Dimension of the simplices.
    eps_b, eps_n : float, default=0.06, 0.002
        Adaptation rates of the winner and of its neighbours (fractions of the distance).
    lam : int, default=200
        Inputs between insertions (lambda).
    alpha : float, default=1.0
        Fraction of the neighbours' counters handed to a new cell, split over its
        neighbours.
    beta : float, default=0.0005
        Counter decay each input.
    removal_threshold : float or None, default=None
        If set, after every insertion remove cells whose estimated probability density
        (relative signal frequency over the volume estimate ``mean edge length ** k``)
        is below ``removal_threshold`` times the mean density, then edges and cells left
        outside any k-simplex. Growth is then capped at ``5 * lam * n_classes`` inputs.
    min_epochs : float, default=1.0
        Fewest passes over the data (inputs presented / n_samples) before fitting ends.
    random_state : int, RandomState or None, default=None
        Seeds the initial cells and the input order.

    Attributes
    ----------
    cluster_centers_ : ndarray of shape (n_cells, n_features)
        Reference vectors of the cells.
    adjacency_ : ndarray of shape (n_cells, n_cells), bool
        Symmetric neighbourhood (edge) matrix.
    edges_ : ndarray of shape (n_edges, 2)
        Edges as sorted cell pairs (i < j).
    counters_ : ndarray of shape (n_cells,)
        Signal counters at the end.
    labels_ : ndarray of shape (n_samples,)
        Nearest cell of each training sample.
    n_inputs_ : int
        Inputs presented.
    n_features_in_ : int
    """

    min_classes = 3
    """Smallest N: growth starts from a k+1 = 3 cell simplex."""

    @staticmethod
    def suggest_params(trial: Trial) -> dict[str, Any]:
        """Parameters besides N suggested by an Optuna ``trial`` (see `perception.plugins`)."""
        return {
            "eps_b": trial.suggest_float("eps_b", 0.005, 0.3, log=True),
            "eps_n": trial.suggest_float("eps_n", 1e-4, 0.05, log=True),
            "lam": trial.suggest_int("lam", 20, 1000, log=True),
            "alpha": trial.suggest_float("alpha", 0.1, 1.0),
            "beta": trial.suggest_float("beta", 1e-5, 1e-2, log=True),
        }

    def __init__(
        self,
        n_classes: int = 8,
        k: int = 2,
        eps_b: float = 0.06,
        eps_n: float = 0.002,
        lam: int = 200,
        alpha: float = 1.0,
        beta: float = 0.0005,
        removal_threshold: float | None = None,
        min_epochs: float = 1.0,
        random_state=None,
    ):
        self.n_classes = n_classes
        self.k = k
        self.eps_b = eps_b
        self.eps_n = eps_n
        self.lam = lam
        self.alpha = alpha
        self.beta = beta
        self.removal_threshold = removal_threshold
        self.min_epochs = min_epochs
        self.random_state = random_state

    def _checked_params(self) -> dict:
        name = type(self).__name__
        k = check_int(self.k, "k", name)
        lam = check_int(self.lam, "lam", name)
        n_classes = check_n_classes(self.n_classes, name)
        if n_classes < k + 1:
            raise InputError(
                f"{name}: n_classes={n_classes} is below the k+1={k + 1} cells of the "
                "initial simplex"
            )
        thr = self.removal_threshold
        return {
            "n_classes": n_classes,
            "k": int(k),
            "lam": int(lam),
            "eps_b": check_positive(self.eps_b, "eps_b", name, upper=1.0),
            "eps_n": check_positive(self.eps_n, "eps_n", name, allow_zero=True, upper=1.0),
            "alpha": check_positive(self.alpha, "alpha", name, allow_zero=True, upper=1.0),
            "beta": check_positive(self.beta, "beta", name, allow_zero=True, upper=1.0),
            "min_epochs": check_positive(self.min_epochs, "min_epochs", name, allow_zero=True),
            "removal": None if thr is None else check_positive(thr, "removal_threshold", name),
        }

    def fit(self, X, y=None):
        """Grow the network on the signatures ``X`` (n_samples, n_features).

        Returns
        -------
        self
        """
        for _ in self.iter_insertions(X):
            pass
        return self

    def iter_insertions(self, X) -> Iterator[Insertion]:
        """Fit like :meth:`fit`, yielding an :class:`Insertion` after every insertion.

        The estimator's fitted attributes are set when the generator is exhausted. This is
        the hook the tests use to check the network's invariants step by step.
        """
        p = self._checked_params()
        k = p["k"]
        X = check_signatures(self, X, reset=True, min_samples=k + 1)
        warn_if_constant(X, type(self).__name__)
        rng = check_random_state(self.random_state)
        n_samples, n_features = X.shape
        cap = p["n_classes"]
        W = np.zeros((cap, n_features), dtype=X.dtype)
        W[: k + 1] = X[rng.choice(n_samples, k + 1, replace=False)]
        adj = np.zeros((cap, cap), dtype=np.bool_)
        adj[: k + 1, : k + 1] = ~np.eye(k + 1, dtype=np.bool_)
        tau = np.zeros(cap)
        n, step, pos = k + 1, 0, n_samples
        order = np.empty(0, dtype=np.intp)
        min_steps = int(np.ceil(p["min_epochs"] * n_samples))
        grow_steps = p["lam"] * (cap - n) if p["removal"] is None else 5 * p["lam"] * cap
        max_steps = max(grow_steps, min_steps)
        out = np.zeros(3, dtype=np.intp)
        while step < (max_steps if n < cap else min_steps):
            if pos >= order.shape[0]:
                order = rng.permutation(n_samples)
                pos = 0
            pos, step, n, inserted = _run(
                X,
                order,
                pos,
                step,
                W,
                adj,
                tau,
                n,
                cap,
                p["eps_b"],
                p["eps_n"],
                p["beta"],
                p["lam"],
                p["alpha"],
                max_steps if n < cap else min_steps,
                out,
            )
            if not inserted:
                continue
            q, f, r = (int(v) for v in out)
            common = tuple(int(c) for c in np.flatnonzero(adj[r, :n]) if c not in (q, f))
            yield Insertion(q, f, r, common, n, adj[:n, :n].copy(), W[:n].copy())
            if p["removal"] is not None:
                n = self._remove_low_density(W, adj, tau, n, k, p["removal"])
        if n < cap:
            warnings.warn(
                f"{type(self).__name__}: stopped at {n} of {cap} cells after {step} inputs",
                ConvergenceWarning,
                stacklevel=2,
            )
        self.cluster_centers_ = W[:n].copy()
        self.adjacency_ = adj[:n, :n].copy()
        self.edges_ = np.argwhere(np.triu(self.adjacency_))
        self.counters_ = tau[:n].copy()
        self.n_inputs_ = int(step)
        self.labels_ = nearest_centre(self, X)

    @staticmethod
    def _remove_low_density(W, adj, tau, n, k, threshold) -> int:
        """Remove low-density cells in place; return the new number of cells."""
        sub = adj[:n, :n]
        lengths = np.array([np.linalg.norm(W[:n][sub[i]] - W[i], axis=1).mean() for i in range(n)])
        freq = tau[:n] / max(tau[:n].sum(), np.finfo(float).tiny)
        with np.errstate(divide="ignore", over="ignore"):
            log_density = np.log(np.maximum(freq, np.finfo(float).tiny)) - k * np.log(
                np.maximum(lengths, np.finfo(float).tiny)
            )
        density = np.exp(log_density - log_density.max())
        keep = density >= threshold * density.mean()
        if keep.sum() < k + 1:
            return n
        sub = sub.copy()
        sub[~keep] = False
        sub[:, ~keep] = False
        while True:
            for i, j in np.argwhere(np.triu(sub)):
                if not _edge_in_simplex(sub, i, j, k):
                    sub[i, j] = sub[j, i] = False
            alive = keep & np.array([_in_simplex(sub, i, k) for i in range(n)])
            if alive.sum() < k + 1:
                return n
            if np.array_equal(alive, keep):
                break
            keep = alive
            sub[~keep] = False
            sub[:, ~keep] = False
        idx = np.flatnonzero(keep)
        m = idx.size
        W[:m] = W[idx]
        tau[:m] = tau[idx]
        tau[m:] = 0.0
        compact = sub[np.ix_(idx, idx)]
        adj[:] = False
        adj[:m, :m] = compact
        return m

    def predict(self, X) -> np.ndarray:
        """Nearest cell of each sample (n_samples,)."""
        return nearest_centre(self, X)
