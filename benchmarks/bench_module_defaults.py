"""The measurements behind two module defaults on the simulated lab (docs/perception.md).

- Leader: leaders an uncapped pass makes with T = c x the median signature distance, per type;
- Fuzzy C-Means at the default fuzzifier: the objective J_m and class changes per iteration.

Usage: ``.venv/bin/python benchmarks/bench_module_defaults.py [--home LOSTMETRIC_HOME]``.
"""

from __future__ import annotations

import argparse
import os

import numpy as np


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--home", help="LOSTMETRIC_HOME of the cached essex-lab dataset")
    p.add_argument("--signature", default="blue", help="type for the FCM trace")
    p.add_argument("--n", type=int, default=50, help="classes for the FCM trace")
    args = p.parse_args()
    if args.home:
        os.environ["LOSTMETRIC_HOME"] = args.home
    from sklearn.cluster import kmeans_plusplus

    from lostmetric.benchmark.datasets import sim_dataset
    from lostmetric.perception import fcm
    from lostmetric.perception.leader import _leader_pass, median_distance
    from lostmetric.signatures import STORED_CAMERA_TYPES
    from lostmetric.sources.run import Dataset

    ds = Dataset.load(sim_dataset())
    print(f"load average {os.getloadavg()[0]:.1f}")
    print("leaders of an uncapped pass with T = c x median distance")
    for sig in STORED_CAMERA_TYPES:
        X = np.ascontiguousarray(ds.train[0].signatures[sig], dtype=np.float32)
        med = median_distance(X)
        counts = []
        for c in (0.3, 0.4, 0.5):
            rows = np.empty(len(X), dtype=np.intp)
            labels = np.empty(len(X), dtype=np.intp)
            counts.append(f"c={c}: {_leader_pass(X, (c * med) ** 2, len(X), rows, labels)[1]}")
        print(f"  {sig:12s} median {med:.4g}  " + "  ".join(counts))
    X = np.ascontiguousarray(ds.train[0].signatures[args.signature], dtype=np.float32)
    m = fcm.fuzzifier(*X.shape)
    print(
        f"FCM {args.signature}, N = {args.n}, m = {m:.4f}: iteration, J_m, samples changing class"
    )
    x_sq = np.einsum("ij,ij->i", X, X)
    centres, _ = kmeans_plusplus(X, args.n, random_state=np.random.RandomState(0))
    u = fcm.memberships(fcm._sq_distances(X, x_sq, centres), m)
    for it in range(1, 101):
        um = fcm._weights(u, m)
        d2 = fcm._sq_distances(X, x_sq, fcm._centres(X, um))
        objective = float(np.vdot(um, d2))
        new = fcm.memberships(d2, m)
        flips = int((new.argmax(1) != u.argmax(1)).sum())
        u = new
        if it in (1, 5, 10, 20, 30, 40, 50, 70, 100):
            print(f"  {it:3d}  {objective:.6g}  {flips}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
