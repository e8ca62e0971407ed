"""Where a Fuzzy C-Means fit's time goes, on the default dataset's training signatures.

Usage::

    .venv/bin/python benchmarks/profile_fcm.py [--signature blue] [--sizes 50,68,150,400]

For each N, one fit (default parameters, ``random_state=0``, one BLAS thread, compiled code
warmed up first) of the cached ``essex-lab`` training signatures (made on first use), with the
module's own steps timed by wrapping them: the start (k-means++ centres, scikit-learn's
``kmeans_plusplus``, also shown on its own, and the first memberships), the centre updates
(``um^T X``, by the BLAS or, over the non-zero weights only, by ``sparse_centres``), the
distances and relative inverses, the scatters and gathers of the non-zero memberships, the
normalisation (dense or sparse), and the rest of the loop (``X c^T``, the powers and the row and
column sums). Also printed: the share of memberships that are non-zero (above the power cutoff)
per iteration, which bounds what a sparse centre update could save.
"""

from __future__ import annotations

import argparse
import functools
import time
import warnings

import numpy as np
from threadpoolctl import threadpool_limits

from lostmetric.benchmark.datasets import resolve_dataset
from lostmetric.benchmark.evaluate import load_dataset, signatures_of
from lostmetric.perception import fcm

STEPS = {
    "_centres": "centres",
    "sparse_centres": "sparse centres",
    "_relative_inverse": "distances",
    "_scatter": "scatter",
    "_rescatter": "rescatter",
    "_gather": "gather",
    "_normalise": "normalise",
    "_sparse_normalise": "sparse normalise",
}


def instrument(times: dict[str, float], live: list[int]) -> None:
    """Wrap the module's steps so that each call adds its time to ``times``."""

    def timed(fn, name):
        @functools.wraps(fn)
        def wrapper(*args, **kwargs):
            t = time.perf_counter()
            out = fn(*args, **kwargs)
            times[name] += time.perf_counter() - t
            if name == "distances":
                live.append(out[1])
            return out

        return wrapper

    for attr, name in STEPS.items():
        setattr(fcm, attr, timed(getattr(fcm, attr), name))
    fcm.kmeans_plusplus = timed(fcm.kmeans_plusplus, "k-means++")
    cls = fcm.FuzzyCMeans
    cls._initial_memberships = timed(cls._initial_memberships, "start")


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--signature", default="blue")
    p.add_argument("--sizes", default="50,68,150,400")
    args = p.parse_args()
    warnings.simplefilter("ignore")
    path = resolve_dataset("essex-lab").path
    X = signatures_of(load_dataset(path).train, args.signature)[0]
    print(f"{args.signature} training signatures: {X.shape[0]:,} x {X.shape[1]} {X.dtype}")
    with threadpool_limits(1):
        fcm.FuzzyCMeans(n_classes=3, random_state=0).fit(X[:300])
        fcm.FuzzyCMeans(n_classes=50, random_state=0, max_iter=2).fit(X[:3000])
        times: dict[str, float] = {}
        live: list[int] = []
        instrument(times, live)
        for n in (int(s) for s in args.sizes.split(",")):
            times.update(dict.fromkeys([*STEPS.values(), "start", "k-means++"], 0.0))
            live.clear()
            t = time.perf_counter()
            model = fcm.FuzzyCMeans(n_classes=n, random_state=0).fit(X)
            total = time.perf_counter() - t
            loop = total - times["start"]
            rest = loop - sum(times[s] for s in STEPS.values())
            share = np.mean(live) / (X.shape[0] * n)
            parts = ", ".join(f"{k} {v:.2f}" for k, v in times.items())
            print(
                f"N={n}: fit {total:.2f} s ({model.n_iter_} iterations, {share:.1%} of memberships"
                f" non-zero): {parts}, rest of the loop {rest:.2f} s"
            )


if __name__ == "__main__":
    main()
