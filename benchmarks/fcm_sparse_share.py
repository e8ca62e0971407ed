"""At which share of non-zero memberships FCM's sparse steps stop paying: `fcm.SPARSE_SHARE`.

Usage::

    .venv/bin/python benchmarks/fcm_sparse_share.py [--signatures blue,saturation]
        [--sizes 2,4,7,12,21,36,65] [--shares 0.25,0.5,0.75,1.0] [--m auto,1.1,1.5] [--repeats 2]

For each signature type of the cached ``essex-lab`` training signatures (made on first use), each
fuzzifier m and each N, fits FCM (``random_state=0``, one BLAS thread, compiled code warmed up
first) once per share and repeat, the shares in turn, and prints the best time of each share and
whether every share gave the same centres bit for bit (the sparse steps change no number). The
last lines sum the best times per m and share.
"""

from __future__ import annotations

import argparse
import time
import warnings
from collections import defaultdict

from threadpoolctl import threadpool_limits

from lostmetric.benchmark.datasets import resolve_dataset
from lostmetric.benchmark.evaluate import load_dataset, signatures_of
from lostmetric.perception import FuzzyCMeans, fcm


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--signatures", default="blue,saturation")
    p.add_argument("--sizes", default="2,4,7,12,21,36,65")
    p.add_argument("--shares", default="0.25,0.5,0.75,1.0")
    p.add_argument("--m", default="auto,1.1,1.5")
    p.add_argument("--repeats", type=int, default=2)
    args = p.parse_args()
    warnings.simplefilter("ignore")
    train = load_dataset(resolve_dataset("essex-lab").path).train
    sizes = [int(s) for s in args.sizes.split(",")]
    shares = [float(s) for s in args.shares.split(",")]
    ms = [m if m == "auto" else float(m) for m in args.m.split(",")]
    totals: dict[tuple, float] = defaultdict(float)
    saved = fcm.SPARSE_SHARE
    with threadpool_limits(1, user_api="blas"):
        for sig in args.signatures.split(","):
            X = signatures_of(train, sig)[0]
            FuzzyCMeans(n_classes=5, random_state=0).fit(X[:3000])
            for m in ms:
                for n in sizes:
                    best = dict.fromkeys(shares, float("inf"))
                    centres = set()
                    for _ in range(args.repeats):
                        for share in shares:
                            fcm.SPARSE_SHARE = share
                            t = time.perf_counter()
                            model = FuzzyCMeans(n_classes=n, m=m, random_state=0).fit(X)
                            best[share] = min(best[share], time.perf_counter() - t)
                            centres.add(model.cluster_centers_.tobytes())
                    fcm.SPARSE_SHARE = saved
                    times = "  ".join(f"{s:g}: {best[s]:.2f} s" for s in shares)
                    same = "same centres" if len(centres) == 1 else "CENTRES DIFFER"
                    print(f"{sig} m={m} N={n}: {times}  ({same})", flush=True)
                    for s in shares:
                        totals[m, s] += best[s]
    for m in ms:
        row = "  ".join(f"{s:g}: {totals[m, s]:.2f} s" for s in shares)
        print(f"total m={m}: {row}")


if __name__ == "__main__":
    main()
