"""Map building with ``arrays.unique_ints`` against NumPy's ``np.unique``, in one process.

Run: .venv/bin/python benchmarks/bench_unique.py [--sizes 5000,32000,256000] [--repeat 3]

For each size of the scaling recipe (``bench_localisation.recipe``, sigma 0.3), builds the
inference map with the area graph's edge lists deduplicated by ``np.unique`` and by
``unique_ints`` (the module's name rebound), alternating, and prints the best seconds of each
and whether the graphs are identical. Then the same for ``np.unique`` and ``unique_ints`` alone
on 1,000 to 1,000,000 random integers.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

from bench_localisation import recipe  # noqa: E402
from lostmetric.arrays import unique_ints  # noqa: E402
from lostmetric.inference_map import area_graph, build_inference_map  # noqa: E402


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", default="5000,32000,256000")
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    print(f"numpy {np.__version__}")
    variants = {"np.unique": np.unique, "unique_ints": unique_ints}
    for n in [int(v) for v in args.sizes.split(",")]:
        xy, labels = recipe(n, 0.3)
        best = dict.fromkeys(variants, np.inf)
        graphs = {}
        for _ in range(args.repeat):
            for name, fn in variants.items():
                area_graph.unique_ints = fn
                t = time.perf_counter()
                imap = build_inference_map(xy, labels)
                best[name] = min(best[name], time.perf_counter() - t)
                graphs[name] = imap.graph
        area_graph.unique_ints = unique_ints
        a, b = graphs.values()
        same = all(np.array_equal(x, y) for x, y in zip(a.csr, b.csr, strict=True))
        same = same and np.array_equal(a.edges, b.edges)
        times = ", ".join(f"{k} {v:.3f} s" for k, v in best.items())
        print(f"{n:,} locations, {a.n_areas:,} areas: map {times}; graphs identical: {same}")
    rng = np.random.default_rng(0)
    for m in (1_000, 10_000, 100_000, 1_000_000):
        values = rng.integers(0, 10 * m, m)
        out = {}
        for name, fn in variants.items():
            fn(values)
            t = time.perf_counter()
            for _ in range(args.repeat):
                fn(values)
            out[name] = (time.perf_counter() - t) / args.repeat
        print(f"{m:,} integers: " + ", ".join(f"{k} {1e3 * v:.3f} ms" for k, v in out.items()))


if __name__ == "__main__":
    main()
