"""Localisation at scale: the explore search on large maps with a fixed class count (issue 13).

Run: .venv/bin/python benchmarks/bench_localisation.py
Recipe: a smooth random walk (heading += N(0, 0.05) rad, a 2.5 cm step per location) from the
centre of a 40 m x 40 m box, reflected at its walls, ``numpy.random.default_rng(0)``; classes are
the 50 quantile bins of sin(1.3 x) + cos(0.9 y) + sigma N(0, 1); 2% of locations are starts
(seed 0, drawn as ``evaluate_maps`` draws them); where-was-i, explore mode, default Lost Criteria.
Prints the map building and the localisation times separately, the areas, ms per path, exhausted
and lost starts, the RMSE and the growth of ms per path for each doubling of the map, for each
thread count of ``--threads`` (default 1 and 2; the paths do not depend on it).
``--no-bound`` searches without the lower bound; ``--compare`` runs both and counts the starts
whose walks differ where neither search exhausted its budget.
``--side-grows`` keeps the recipe's density instead of its box: the box is 40 m wide at 32,000
locations and its area grows with the walk (a larger building rather than a longer recording of
one), which separates the classes' growth from the map's densification; ``--classes-grow`` makes the
class count grow with the walk from 50 at 32,000 locations, so that the classes keep their size.
``--max-states N`` sets the search budget per start (default 20,000, ``MAX_STATES``);
``--refine-join`` the followers that join the refinement's subset in its first round, one run
per value (default ``REFINE_JOIN``; 0: all at once, as before session 15; the paths do not depend
on it).
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np

from lostmetric import _explore_kernel as k
from lostmetric import localisation as loc
from lostmetric.inference_map import InferenceMap, build_inference_map
from lostmetric.localisation import MAX_STATES, REFINE_JOIN, area_band, explore_paths
from lostmetric.metric import LostCriteria, choose_starts, score_paths

SIDE = 40.0
STEP = 0.025
TURN = 0.05
N_CLASSES = 50
DENSE_AT = 32_000
"""``--side-grows`` and ``--classes-grow``: the map size with the recipe's 40 m box and 50
classes."""


def recipe(
    n: int, sigma: float, seed: int = 0, side: float = SIDE, n_classes: int = N_CLASSES
) -> tuple[np.ndarray, np.ndarray]:
    """Locations (metres) and classes of the issue's walk with ``n`` locations in a box ``side``
    metres wide, in ``n_classes`` classes (the issue's: 40 m and 50 classes)."""
    rng = np.random.default_rng(seed)
    heading = np.cumsum(rng.normal(0.0, TURN, n))
    raw = side / 2 + np.cumsum(STEP * np.column_stack([np.cos(heading), np.sin(heading)]), axis=0)
    xy = side - np.abs(np.mod(raw, 2 * side) - side)
    value = np.sin(1.3 * xy[:, 0]) + np.cos(0.9 * xy[:, 1]) + sigma * rng.normal(0.0, 1.0, n)
    edges = np.quantile(value, np.linspace(0.0, 1.0, n_classes + 1))
    return xy, np.clip(np.searchsorted(edges, value, side="right") - 1, 0, n_classes - 1)


GROUPS = ("steps 2-8", "steps >= 9", "proved lost", "exhausted")
"""The groups of starts of the profilers, by their fewest localising steps (``group_of``)."""


def group_of(status: int, steps: int) -> int:
    """The index in ``GROUPS`` of a start with the search's ``status`` and ``steps``."""
    if status < 0:
        return 3
    if status == 0:
        return 2
    return 0 if steps <= 8 else 1


def grown_side(n: int) -> float:
    """``--side-grows``: the box side (metres) that gives ``n`` locations the density of the
    recipe's 40 m box at 32,000."""
    return SIDE * (n / DENSE_AT) ** 0.5


def recipe_search(
    n: int, sigma: float, side: float = SIDE
) -> tuple[InferenceMap, np.ndarray, tuple, np.ndarray, np.ndarray]:
    """The recipe's map with ``n`` locations (in a box ``side`` metres wide) and what the
    kernel's profilers search on it.

    Returns ``(imap, starts, graph, order, class_ptr)``: the distinct start areas of 2% of the
    locations (seed 0, as ``evaluate_maps`` draws them), ``search_graph``'s graph and
    ``localisation._class_order``'s areas in class order and class starts.
    """
    imap = build_inference_map(*recipe(n, sigma, side=side))
    g = imap.graph
    chosen = choose_starts(imap.n_locations, 0.02, np.random.default_rng(0))
    starts = np.unique(imap.location_area[chosen]).astype(np.int64)
    order, class_ptr = loc._class_order(g)
    indptr, indices = g.csr
    graph = k.search_graph(indptr, indices, g.codes, g.sizes, class_ptr, order)
    return imap, starts, graph, order, class_ptr


def recipe_map(spec: str) -> tuple[InferenceMap, np.ndarray, tuple, np.ndarray, np.ndarray]:
    """``recipe_search`` of a map named ``locations:sigma``, or ``locations:sigma:grow`` for the
    ``--side-grows`` box."""
    parts = spec.split(":")
    n, sigma = int(parts[0]), float(parts[1])
    return recipe_search(n, sigma, grown_side(n) if parts[2:] == ["grow"] else SIDE)


def span_settings() -> tuple:
    """``explore_span``'s arguments between ``graph`` and ``pairs`` for where-was-i with the
    bound and the default criteria and constants, as ``explore_paths`` passes them."""
    criteria = LostCriteria()
    return (
        k.WHERE_WAS_I,
        criteria.max_steps(),
        MAX_STATES,
        area_band(criteria).as_array(),
        True,
        True,
        loc.QUICK_STATES,
        loc.REFINE_STATES,
        loc.REFINE_DEPTH,
        loc.REFINE_JOIN,
    )


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--sizes", default="32000,64000,128000,256000")
    ap.add_argument("--sigmas", default="0.3,0")
    ap.add_argument("--fraction", type=float, default=0.02)
    ap.add_argument("--threads", default="1,2", help="search thread counts, comma-separated")
    ap.add_argument("--no-bound", action="store_true", help="search without the lower bound")
    ap.add_argument(
        "--max-states",
        type=int,
        default=MAX_STATES,
        help=f"search budget per start (default {MAX_STATES})",
    )
    ap.add_argument(
        "--refine-join",
        default=str(REFINE_JOIN),
        help=f"followers joining the refinement in its first round, comma-separated "
        f"(default {REFINE_JOIN})",
    )
    ap.add_argument(
        "--compare", action="store_true", help="also search without the bound; compare the walks"
    )
    ap.add_argument(
        "--side-grows",
        action="store_true",
        help=f"a box {SIDE:g} m wide at {DENSE_AT:,} locations, its area growing with the walk "
        "(the recipe's density and mean degree at every size), instead of a fixed one",
    )
    ap.add_argument(
        "--classes-grow",
        action="store_true",
        help=f"{N_CLASSES} classes at {DENSE_AT:,} locations and more in proportion to the walk "
        "(classes of about the same size at every size), instead of a fixed count",
    )
    args = ap.parse_args()
    criteria = LostCriteria()

    def localise(imap, bound=not args.no_bound, threads=1, join=REFINE_JOIN):
        starts = choose_starts(imap.n_locations, args.fraction, np.random.default_rng(0))
        paths = explore_paths(
            imap.graph,
            imap.location_area[starts].tolist(),
            "where-was-i",
            criteria.max_steps(),
            area_band(criteria),
            args.max_states,
            bound=bound,
            refine_join=join,
            threads=threads,
        )
        return score_paths(paths, criteria, imap.n_areas, max_states=args.max_states)

    warm = build_inference_map(*recipe(2000, 0.3))
    for threads in (1, 2):  # compile, the pair depths included
        explore_paths(warm.graph, range(50), quick_states=0, threads=threads)
    print(f"load average at start: {os.getloadavg()[0]:.2f}")
    print(
        f"{'locations':>9} {'sigma':>5} {'areas':>7} {'map s':>7} {'threads':>7} {'join':>4} "
        f"{'paths':>6} "
        f"{'paths s':>8} "
        f"{'ms/path':>8} {'growth':>6} {'exhausted':>9} {'lost':>6} {'rmse':>6}"
    )
    for sigma in [float(s) for s in args.sigmas.split(",")]:
        previous: dict[tuple[int, int], float] = {}
        for n in [int(v) for v in args.sizes.split(",")]:
            side = grown_side(n) if args.side_grows else SIDE
            n_classes = round(N_CLASSES * n / DENSE_AT) if args.classes_grow else N_CLASSES
            xy, labels = recipe(n, sigma, side=side, n_classes=n_classes)
            t = time.perf_counter()
            imap = build_inference_map(xy, labels)
            t_map = time.perf_counter() - t
            runs = [
                (threads, join)
                for threads in [int(v) for v in args.threads.split(",")]
                for join in [int(v) for v in args.refine_join.split(",")]
            ]
            for threads, join in runs:
                t = time.perf_counter()
                result = localise(imap, threads=threads, join=join)
                t_loc = time.perf_counter() - t
                ms = 1e3 * t_loc / result.n_paths
                run = (threads, join)
                growth = f"{ms / previous[run]:.2f}" if run in previous else ""
                previous[run] = ms
                exhausted = result.exhausted
                lost = result.n_paths - int(result.localised.sum())
                print(
                    f"{n:>9} {sigma:>5} {imap.n_areas:>7} {t_map:>7.2f} {threads:>7} {join:>4} "
                    f"{result.n_paths:>6} {t_loc:>8.2f} {ms:>8.2f} {growth:>6} {exhausted:>9} "
                    f"{lost:>6} {result.rmse:>6.3f}",
                    flush=True,
                )
            if args.compare:
                t = time.perf_counter()
                plain = localise(imap, bound=False)
                t_plain = time.perf_counter() - t
                pairs = [
                    (p, q)
                    for p, q in zip(result.paths, plain.paths, strict=True)
                    if not (p.exhausted or q.exhausted)
                ]
                differ = sum(
                    (p.walk, p.steps, p.area) != (q.walk, q.steps, q.area) for p, q in pairs
                )
                print(
                    f"    without the bound: {t_plain:.2f} s, "
                    f"{sum(q.exhausted for q in plain.paths)} exhausted; "
                    f"{differ} of {len(pairs)} walks differ where neither exhausted",
                    flush=True,
                )
    print(f"load average at end: {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
