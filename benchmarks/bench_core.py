"""Speed of the core: inference maps and localisation paths on noisy classified wanders.

Run: .venv/bin/python benchmarks/bench_core.py
Prints, for maps of 1,000 to 64,000 locations, the time to build the map and to compute the
localisation paths (10% of locations as starts), then the issue's ratio: the whole evaluation of
a 5,000-location map with about 1,000 areas against scikit-learn's KMeans fitting 16,000 x 128
random signatures into 50 clusters (n_init=1), measured in this same run.
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from sklearn.cluster import KMeans
from threadpoolctl import threadpool_limits

from lostmetric.demo import demo_path
from lostmetric.inference_map import build_inference_map
from lostmetric.metric import LostCriteria, evaluate_maps


def wander(n: int, seed: int = 0, n_classes: int = 50, noise: float = 0.18):
    """A noisy classified wander whose room grows with n (constant density)."""
    side = 2.0 * np.sqrt(n / 1000)
    _, xy, _, labels = demo_path(n, seed, n_classes=n_classes, side=side, noise=noise)
    return xy, labels


def best_of(fn, repeat: int) -> float:
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    return min(times)


def scaling(args: argparse.Namespace, criteria: LostCriteria, scaled: bool) -> None:
    """Map and localisation times over map sizes; classes fixed at 50, or grown with the map."""
    label = "classes = locations / 100" if scaled else "50 classes"
    print(f"\n{label}")
    print(
        f"{'locations':>9} {'classes':>7} {'areas':>6} {'paths':>6} {'map s':>8} "
        f"{'paths s':>8} {'us/path':>8} {'us/area':>8}"
    )
    for n in [int(v) for v in args.sizes.split(",")]:
        n_classes = max(10, n // 100) if scaled else 50
        xy, labels = wander(n, seed=n, n_classes=n_classes)
        t_map = best_of(lambda xy=xy, labels=labels: build_inference_map(xy, labels), args.repeat)
        imap = build_inference_map(xy, labels)
        t_loc = best_of(lambda imap=imap: evaluate_maps([imap], criteria), args.repeat)
        paths = max(1, round(0.1 * n))
        print(
            f"{n:>9} {n_classes:>7} {imap.n_areas:>6} {paths:>6} {t_map:>8.4f} {t_loc:>8.4f} "
            f"{1e6 * t_loc / paths:>8.1f} {1e6 * t_loc / imap.n_areas:>8.1f}"
        )


def steps_needed(criteria: LostCriteria, sizes=(8000, 64000)) -> None:
    """How many starts localise within 2 and 3 steps, every area a start, 50 classes."""
    from lostmetric.localisation import area_band, explore_paths

    print("\nevery area a start, 50 classes: starts localised within 2 and 3 steps")
    for n in sizes:
        xy, labels = wander(n, seed=n)
        graph = build_inference_map(xy, labels).graph
        starts = range(graph.n_areas)
        within = [
            sum(
                p.walk is not None
                for p in explore_paths(graph, starts, "where-was-i", k, area_band(criteria))
            )
            for k in (2, 3)
        ]
        print(
            f"{n:>9} locations {graph.n_areas:>6} areas: {within[0]:>5} within 2, "
            f"{within[1]:>5} within 3"
        )


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--sizes", default="1000,2000,4000,8000,16000,32000,64000")
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    criteria = LostCriteria()
    xy, labels = wander(500)
    evaluate_maps([build_inference_map(xy, labels)], criteria)  # compile and warm up

    for scaled in (False, True):
        scaling(args, criteria, scaled)
    steps_needed(criteria)

    xy, labels = wander(5000, seed=5000)
    imap = build_inference_map(xy, labels)

    def whole():
        evaluate_maps([build_inference_map(xy, labels)], criteria, start_fraction=0.1)

    t_eval = best_of(whole, args.repeat)
    signatures = np.random.default_rng(0).random((16000, 128), dtype=np.float32)
    t_km = best_of(lambda: KMeans(50, n_init=1, random_state=0).fit(signatures), args.repeat)
    with threadpool_limits(1):
        t_km1 = best_of(lambda: KMeans(50, n_init=1, random_state=0).fit(signatures), args.repeat)
    print()
    print(f"5,000 locations, {imap.n_areas} areas, 500 paths: whole evaluation {t_eval:.4f} s")
    print(f"KMeans(50, n_init=1) on 16,000 x 128: {t_km:.4f} s (1 thread: {t_km1:.4f} s)")
    print(
        f"ratio evaluation / KMeans = {t_eval / t_km:.3f} "
        f"(1 thread: {t_eval / t_km1:.3f}; goal <= 0.10)"
    )


if __name__ == "__main__":
    main()
