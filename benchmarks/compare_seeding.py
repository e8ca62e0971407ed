"""Our k-means++ seeding against scikit-learn's, on every K-Means and FCM fit of a benchmark run.

Usage::

    .venv/bin/python benchmarks/compare_seeding.py STORE [--dataset essex-lab] [--limit K]

``STORE`` is the results store of a ``lostmetric bench`` run (for example the one
``bench_benchmark.py --keep DIR`` leaves in ``DIR``). For each of its ``kmeans`` and ``fcm``
configurations (signature, N, the ``random_state`` it was fitted with) this seeds the
configuration's training signatures both ways, on one BLAS thread: FCM seeds the signatures,
K-Means the signatures less their mean, as scikit-learn's ``KMeans`` does. It prints how many
seedings chose different samples (the claim is none) and the two total times.
"""

from __future__ import annotations

import argparse
import sqlite3
import time

import numpy as np
from sklearn.cluster import kmeans_plusplus as sklearn_kmeans_plusplus
from threadpoolctl import threadpool_limits

from lostmetric.benchmark.datasets import resolve_dataset
from lostmetric.benchmark.evaluate import load_dataset, signatures_of
from lostmetric.perception._seeding import kmeans_plusplus


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("store")
    p.add_argument("--dataset", default="essex-lab")
    p.add_argument("--limit", type=int, default=0, help="at most this many configurations")
    args = p.parse_args()
    with sqlite3.connect(f"file:{args.store}?mode=ro", uri=True) as con:
        rows = con.execute(
            "select signature, module, n, random_state from results "
            "where module in ('kmeans', 'fcm') and error is null "
            "order by signature, module, n, random_state"
        ).fetchall()
    if args.limit:
        rows = rows[: args.limit]
    train = load_dataset(resolve_dataset(args.dataset).path).train
    data: dict[tuple[str, str], np.ndarray] = {}
    ours_s = theirs_s = 0.0
    differ = []
    with threadpool_limits(1):
        kmeans_plusplus(np.random.default_rng(0).random((50, 3)), 3, 0)
        for signature, module, n, random_state in rows:
            key = (signature, module)
            if key not in data:
                X = np.concatenate(signatures_of(train, signature), axis=0)
                data[key] = X - X.mean(axis=0) if module == "kmeans" else X
            X = data[key]
            t = time.perf_counter()
            _, ours = kmeans_plusplus(X, n, np.random.RandomState(random_state))
            ours_s += time.perf_counter() - t
            t = time.perf_counter()
            _, theirs = sklearn_kmeans_plusplus(X, n, random_state=random_state)
            theirs_s += time.perf_counter() - t
            if not np.array_equal(ours, theirs):
                differ.append(f"{signature}/{module} N={n} random_state={random_state}")
    print(f"{len(rows)} seedings, {len(differ)} chose different samples")
    for line in differ:
        print("  differs:", line)
    print(f"ours {ours_s:.1f} s, scikit-learn {theirs_s:.1f} s ({theirs_s / ours_s:.2f}x)")


if __name__ == "__main__":
    main()
