"""Time the explore search on the hardest starts of two scaling-recipe maps (issue 13).

Run: .venv/bin/python benchmarks/bench_hard_starts.py [--map clean|noisy|both]

``clean``: 29 of the slowest starts of the clean 64,000-location map (σ = 0), ``noisy``: nine of
the 256,000-location map with σ = 0.3 (``bench_localisation.recipe``), where-was-i with the
default criteria. Prints the search time (the noisy one includes the map's pair depths) and each
start's steps (-1 exhausted, 0 lost). For comparing two versions of the kernel in one run:
``PYTHONPATH=OTHER/src`` runs another checkout's code (see ``compare_search.py``).
"""

from __future__ import annotations

import argparse
import time

from bench_localisation import recipe
from lostmetric.inference_map import build_inference_map
from lostmetric.localisation import area_band, explore_paths
from lostmetric.metric import LostCriteria

HARD = {
    "clean": (
        64_000,
        0.0,
        [
            6426,
            8241,
            6404,
            6413,
            3789,
            4554,
            9090,
            9096,
            9792,
            3782,
            6267,
            3231,
            6698,
            9883,
            9884,
            3926,
            6275,
            3248,
            12502,
            6711,
            13242,
            9814,
            6406,
            6338,
            6655,
            9790,
            9809,
            11401,
            12833,
        ],
    ),
    "noisy": (
        256_000,
        0.3,
        [159068, 168237, 43703, 43700, 60078, 120567, 174488, 150598, 103357],
    ),
}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--map", choices=["clean", "noisy", "both"], default="both")
    args = ap.parse_args()
    criteria = LostCriteria()
    for name in ("clean", "noisy") if args.map == "both" else (args.map,):
        n, sigma, starts = HARD[name]
        graph = build_inference_map(*recipe(n, sigma)).graph
        explore_paths(graph, starts[:1], "where-was-i", 75, area_band(criteria), max_states=10)
        t = time.perf_counter()
        paths = explore_paths(graph, starts, "where-was-i", 75, area_band(criteria))
        seconds = time.perf_counter() - t
        steps = [p.steps if p.walk else (-1 if p.exhausted else 0) for p in paths]
        print(f"{name}: {len(starts)} starts of {n:,} locations, {seconds:.2f} s; steps {steps}")


if __name__ == "__main__":
    main()
