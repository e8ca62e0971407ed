"""The searches with and without the pair depths' stored pairs, alternating in one process.

Run: .venv/bin/python benchmarks/ab_stored_pairs.py [--sizes 64000,128000,256000] [--sigma 0.3]

For each size of the scaling recipe (``bench_localisation.recipe``; 2% of locations are starts,
seed 0; where-was-i, explore mode, default criteria; one thread), computes the pair depths once,
then searches each distinct start on its own (``explore_span`` with that one start) with the
stored pairs (``d`` 0 or above 2) and without them, in the order with, without, with, without.
Without them every pair reads as ``d`` 1 or 2 from the class masks: a weaker bound, still exact,
with no refinement (which needs a depth of ``REFINE_DEPTH``) and no start found lost without a
search. Prints, per run, the bound tables' and the searches' seconds and, per group of starts
(fewest steps 2-8, 9 or more, proved lost, exhausted), their count and ms per start, then the
number of starts whose status, steps or walk differ between the two where neither exhausted.
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np

from bench_localisation import GROUPS, group_of, recipe_search, span_settings
from lostmetric import _explore_kernel as k
from lostmetric.localisation import _bound_arrays, _pair_depths


def run(size: int, sigma: float) -> None:
    imap, starts, graph, order, class_ptr = recipe_search(size, sigma)
    indptr, indices = imap.graph.csr
    codes = imap.graph.codes
    t = time.perf_counter()
    pairs = _pair_depths(indptr, indices, codes, class_ptr, order, 1)
    print(
        f"{size:,} locations, sigma {sigma}: {starts.size:,} starts; pair depths "
        f"{time.perf_counter() - t:.2f} s, {pairs[2].shape[0]:,} stored pairs",
        flush=True,
    )
    none = (pairs[0], np.zeros_like(pairs[1]), pairs[2][:0].copy(), pairs[3][:0].copy())
    settings = span_settings()
    scratch = k.search_scratch(graph, (class_ptr.shape[0] - 1) ** 2)
    answers: dict[str, list] = {}
    for name, chosen_pairs in (("with", pairs), ("without", none)) * 2:
        t = time.perf_counter()
        bound = _bound_arrays(chosen_pairs, graph, 1)
        t_bound = time.perf_counter() - t
        k.explore_span(starts[:2], graph, *settings, chosen_pairs, bound, scratch, True)
        rows = np.zeros((4, 2))
        found = []
        for i in range(starts.size):
            t = time.perf_counter()
            out = k.explore_span(
                starts[i : i + 1], graph, *settings, chosen_pairs, bound, scratch, True
            )
            rows[group_of(int(out[1][0]), int(out[2][0]))] += (1, time.perf_counter() - t)
            found.append((int(out[1][0]), int(out[2][0]), tuple(out[4][: out[5][1]])))
        answers[name] = found
        cells = "  ".join(
            f"{label} {int(n):,}: {1e3 * sec / n:.3f} ms"
            for label, (n, sec) in zip(GROUPS, rows, strict=True)
            if n
        )
        print(
            f"  {name:7} stored pairs: tables {t_bound:.2f} s, searches {rows[:, 1].sum():.2f} s;"
            f" per start {cells}",
            flush=True,
        )
    differ = sum(
        1
        for a, b in zip(answers["with"], answers["without"], strict=True)
        if a[0] >= 0 and b[0] >= 0 and a != b
    )
    print(f"  starts that differ where neither exhausted: {differ}", flush=True)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", default="64000,128000,256000")
    ap.add_argument("--sigma", type=float, default=0.3)
    args = ap.parse_args()
    print(f"# load average {os.getloadavg()[0]:.2f}")
    for size in args.sizes.split(","):
        run(int(size), args.sigma)


if __name__ == "__main__":
    main()
