"""k-means++ seeding: scikit-learn's ``kmeans_plusplus`` against ours, on the default dataset.

Usage::

    .venv/bin/python benchmarks/bench_seeding.py [--signatures blue,hue,intensity]
        [--sizes 12,68,222,400] [--seeds 0,7]

For each signature type, N and seed, one BLAS thread: the seconds of scikit-learn's function and
of ``lostmetric.perception._seeding.kmeans_plusplus`` on the cached ``essex-lab`` training
signatures (made on first use), in alternation, whether they chose the same samples, and the
share of candidate distances the pruned search computed; then K-Means fits (``--fits``) by
scikit-learn's ``KMeans`` and by ``KMeansModule`` on the hue signatures.
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from sklearn.cluster import KMeans
from sklearn.cluster import kmeans_plusplus as sklearn_kmeans_plusplus
from threadpoolctl import threadpool_limits

from lostmetric.benchmark.datasets import resolve_dataset
from lostmetric.benchmark.evaluate import load_dataset, signatures_of
from lostmetric.perception import KMeansModule, _seeding


def counted(computed: list[int]):
    """Wrap the kernel so that each call adds the number of distances it computed."""
    kernel = _seeding.candidate_distances

    def wrapper(*args):
        q = kernel(*args)
        computed.append(q)
        return q

    _seeding.candidate_distances = wrapper


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--signatures", default="blue,hue,intensity")
    p.add_argument("--sizes", default="12,68,222,400")
    p.add_argument("--seeds", default="0,7")
    p.add_argument("--fits", default="68,400", help="N of the K-Means fits timed (empty: none)")
    args = p.parse_args()
    train = load_dataset(resolve_dataset("essex-lab").path).train
    computed: list[int] = []
    counted(computed)
    print("| signature | N | seed | scikit-learn s | ours s | speed-up | same | computed |")
    print("| --- | ---: | ---: | ---: | ---: | ---: | --- | ---: |")
    with threadpool_limits(1):
        _seeding.kmeans_plusplus(np.random.default_rng(0).random((3000, 8), np.float32), 3, 0)
        for signature in args.signatures.split(","):
            X = np.concatenate(signatures_of(train, signature), axis=0)
            for n in (int(s) for s in args.sizes.split(",")):
                for seed in (int(s) for s in args.seeds.split(",")):
                    t = time.perf_counter()
                    _, theirs = sklearn_kmeans_plusplus(X, n, random_state=seed)
                    t_theirs = time.perf_counter() - t
                    computed.clear()
                    t = time.perf_counter()
                    _, ours = _seeding.kmeans_plusplus(X, n, np.random.RandomState(seed))
                    t_ours = time.perf_counter() - t
                    trials = 2 + int(np.log(n))
                    share = sum(computed) / max(1, (n - 1) * trials * X.shape[0])
                    same = "yes" if np.array_equal(ours, theirs) else "**no**"
                    print(
                        f"| {signature} | {n} | {seed} | {t_theirs:.3f} | {t_ours:.3f} | "
                        f"{t_theirs / t_ours:.1f}x | {same} | {share:.1%} |",
                        flush=True,
                    )
        fits(train, [int(s) for s in args.fits.split(",") if s])


def fits(train, sizes: list[int]) -> None:
    """Time scikit-learn's KMeans and `KMeansModule` (seeded here) on the hue signatures."""
    X = np.concatenate(signatures_of(train, "hue"), axis=0)
    for n in sizes:
        t = time.perf_counter()
        theirs = KMeans(n_clusters=n, n_init=1, random_state=0).fit(X)
        t_theirs = time.perf_counter() - t
        t = time.perf_counter()
        ours = KMeansModule(n_classes=n, random_state=0).fit(X)
        t_ours = time.perf_counter() - t
        same = np.array_equal(theirs.labels_, ours.labels_) and np.array_equal(
            theirs.cluster_centers_, ours.cluster_centers_
        )
        print(
            f"hue K-Means fit, N = {n}: scikit-learn {t_theirs:.2f} s, KMeansModule "
            f"{t_ours:.2f} s, same labels and centres: {'yes' if same else 'NO'}"
        )


if __name__ == "__main__":
    main()
