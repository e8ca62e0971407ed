"""The step limits of each start that exhausts the search budget, on the scaling recipe's maps.

Run: .venv/bin/python benchmarks/trace_exhausted.py [--maps 256000:0.3,256000:0] [--plain-states N]

For each map (``locations:sigma`` of ``bench_localisation.recipe``; 2% of locations are starts,
seed 0; where-was-i, explore mode, default criteria), searches every start as
``explore_paths`` does (two threads for the pair depths and tables, one for the searches), then
traces each exhausted start again through the plain-Python twins (``py_func``) of
``explore_refined`` and ``explore_bounded``, with the compiled ``explore_one``. It prints the
limits searched on the whole hypothesis set with the states each expanded, then searches alone,
with the default budget, each limit that the doubling stride skipped just before the one that
exhausted, stopping at the first that localises or exhausts. With ``--plain-states N`` it also
runs the plain search (no bound, limit the step limit) with a budget of ``N`` states, which tells
a start that is lost from one that needs more states. With ``--force-refine N`` it also runs the
refinement (compiled) on each exhausted start whatever its largest pair depth, with rounds of at
most ``N`` states in all (``REFINE_STATES`` by default is 20,000), and prints what it decides.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from bench_localisation import recipe_search, span_settings
from lostmetric import _explore_kernel as k
from lostmetric import localisation as loc
from lostmetric.localisation import _bound_arrays, _pair_depths


def fresh_memo(h0, graph, start):
    return k.reset_memo(k.new_memo(h0, np.int64(1), np.bool_(True)), h0, graph[7][graph[2][start]])


def trace(size: int, sigma: float, plain_states: int, force_refine: int) -> None:
    imap, starts, graph, order, class_ptr = recipe_search(size, sigma)
    indptr, indices = imap.graph.csr
    pairs = _pair_depths(indptr, indices, imap.graph.codes, class_ptr, order, 2)
    bound = _bound_arrays(pairs, graph, 2)
    scratch = k.search_scratch(graph, (class_ptr.shape[0] - 1) ** 2)
    settings = span_settings()
    limit, budget, band = settings[1], settings[2], settings[3]
    out = k.explore_span(starts, graph, *settings, pairs, bound, scratch, True)
    exhausted = starts[out[1] < 0]
    print(
        f"{size:,} locations, sigma {sigma}: {exhausted.size} of {starts.size:,} starts exhausted"
    )
    compiled_one, compiled_bounded = k.explore_one, k.explore_bounded
    searches: list[tuple[int, int, int, int]] = []

    def recording_one(*args):
        result = compiled_one(*args)
        searches.append((int(args[3]), int(args[1][2]), int(result[4]), int(result[0])))
        return result

    h0_bits = np.zeros_like(scratch[4][0])
    h0_lst = np.empty_like(scratch[5][0])
    decided = 0
    refine_seconds = 0.0

    def refined(run, s, h0, largest, allowance, min_depth, memo):
        return run(
            s, h0, largest, limit, budget, band, True, graph, bound, pairs, scratch, allowance,
            min_depth, loc.REFINE_JOIN, memo,
        )  # fmt: skip

    def alone(s, h0, lim, states, use_bound):
        return compiled_one(
            s, h0, np.int64(k.WHERE_WAS_I), lim, states, band, True, graph, bound,
            np.bool_(use_bound), scratch, fresh_memo(h0, graph, s),
        )  # fmt: skip

    for s in exhausted:
        h0 = (h0_bits, h0_lst, k.start_hypotheses(s, k.WHERE_WAS_I, graph, h0_bits, h0_lst))
        largest = k._largest_depth(s, h0, graph, pairs)
        searches.clear()
        k.explore_one, k.explore_bounded = recording_one, compiled_bounded.py_func
        try:
            memo = fresh_memo(h0, graph, s)
            done, status, _, _, _, lower, memo = refined(
                k.explore_refined.py_func, s, h0, largest, loc.REFINE_STATES, loc.REFINE_DEPTH, memo
            )
            if not done:
                status, *_ = k.explore_bounded(
                    s, h0, largest[0], limit, budget, band, True, graph, bound, scratch, lower,
                    memo,
                )  # fmt: skip
        finally:
            k.explore_one, k.explore_bounded = compiled_one, compiled_bounded
        if status != -1:
            raise SystemExit(f"trace_exhausted.py: start {s} was not exhausted when traced")
        whole = [(lim, states, st) for lim, n, states, st in searches if n == h0[2]]
        skipped = []
        if len(whole) >= 2 and whole[-1][2] == -1 and whole[-2][2] == 0:
            for lim in range(whole[-2][0] + 1, whole[-1][0]):
                r = alone(s, h0, lim, budget, True)
                skipped.append(
                    f"{lim}: status {int(r[0])}, {int(r[1])} steps, {int(r[4]):,} states"
                )
                if r[0] != 0:
                    decided += int(r[0] == 1)
                    break
        line = f"  start {s}: largest pair depth {largest[0]}; limits (states) "
        line += ", ".join(f"{lim} ({states:,})" for lim, states, _ in whole)
        if skipped:
            line += "; skipped limits: " + "; ".join(skipped)
        if plain_states:
            r = alone(s, h0, limit, plain_states, False)
            line += f"; plain search: status {int(r[0])}, {int(r[1])} steps, {int(r[4]):,} states"
        if force_refine:
            t = time.perf_counter()
            done, status, steps, *_ = refined(
                k.explore_refined, s, h0, largest, force_refine, 0, fresh_memo(h0, graph, s)
            )
            refine_seconds += time.perf_counter() - t
            verdict = f"status {int(status)}, {int(steps)} steps" if done else "undecided"
            line += f"; refinement forced: {verdict}"
        print(line, flush=True)
    print(f"  {decided} of {exhausted.size} localise at a skipped limit")
    if force_refine:
        print(f"  the forced refinement took {refine_seconds:.1f} s in all")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--maps", default="256000:0.3,256000:0")
    ap.add_argument("--plain-states", type=int, default=0)
    ap.add_argument("--force-refine", type=int, default=0)
    args = ap.parse_args()
    for spec in args.maps.split(","):
        size, sigma = spec.split(":")
        trace(int(size), float(sigma), args.plain_states, args.force_refine)


if __name__ == "__main__":
    main()
