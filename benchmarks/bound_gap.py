"""How far the pair bound's first step limit falls short of a start's fewest localising steps.

Run: .venv/bin/python benchmarks/bound_gap.py [--maps 64000:0.3,128000:0.3,256000:0.3] [--trace N]

For each map (``bench_localisation.recipe_map``'s ``locations:sigma[:grow]``; 2% of locations
are starts, seed 0; where-was-i, explore mode, default criteria; one thread), computes the pair
depths and bound tables, searches each distinct start on its own (``explore_span`` with that one
start, timed) and, for each start that localises, its gap: the fewest steps less the first step
limit that ``explore_bounded`` would search, ``max(2, 1 + d)`` with ``d`` the start's largest
pair depth over its hypotheses. The bound drops a state only when some single hypothesis needs
more moves than are left, so the gap measures how much harder shaking off the whole set is than
shaking off its hardest member. For each start it also searches the answering limit (the
fewest steps) alone, with a fresh memo, and counts its states. Prints, per gap group, the
starts, their search seconds and the mean states of the answering limit. ``--trace N`` then
prints, for the ``N`` slowest starts that localise, the states of every step limit from the first
to the fewest steps, one by one, with the memo carried from limit to limit as
``explore_bounded`` carries it (its stride may skip some of them; a start whose largest pair
depth is at least ``REFINE_DEPTH`` is first searched by the refinement, which may decide it).
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from bench_localisation import recipe_map, span_settings
from lostmetric import _explore_kernel as k
from lostmetric.localisation import REFINE_DEPTH, _bound_arrays, _pair_depths

GAPS = ((0, 2), (3, 4), (5, 7), (8, 1000))


def limits(s, h0, depth, steps, memo, graph, bound, scratch, settings) -> tuple[list, tuple]:
    """The states expanded at each step limit from ``max(2, 1 + depth)`` to ``steps``."""
    _, _, max_states, band, use_band = settings[:5]
    memo = k.reset_memo(memo, h0, graph[7][graph[2][s]])
    out = []
    for limit in range(max(2, depth + 1), steps + 1):
        found = k.explore_one(
            s,
            h0,
            np.int64(k.WHERE_WAS_I),
            limit,
            max_states,
            band,
            use_band,
            graph,
            bound,
            np.bool_(True),
            scratch,
            memo,
        )
        memo = found[6]
        out.append(int(found[4]))
    return out, memo


def gaps(spec: str, trace: int) -> None:
    imap, starts, graph, order, class_ptr = recipe_map(spec)
    indptr, indices = imap.graph.csr
    pairs = _pair_depths(indptr, indices, imap.graph.codes, class_ptr, order, 1)
    bound = _bound_arrays(pairs, graph, 1)
    scratch = k.search_scratch(graph, (class_ptr.shape[0] - 1) ** 2)
    settings = span_settings()
    _, _, max_states, band, use_band = settings[:5]
    bits, lst = np.zeros_like(scratch[4][0]), np.empty_like(scratch[5][0])
    memo = k.new_memo((bits, lst, np.int64(0)), np.int64(1), np.bool_(True))
    k.explore_span(starts[:2], graph, *settings, pairs, bound, scratch, True)
    rows = []
    for i, s in enumerate(starts):
        t = time.perf_counter()
        out = k.explore_span(starts[i : i + 1], graph, *settings, pairs, bound, scratch, True)
        seconds = time.perf_counter() - t
        if out[1][0] != 1:
            continue
        steps = int(out[2][0])
        h0 = (bits, lst, k.start_hypotheses(s, k.WHERE_WAS_I, graph, bits, lst))
        depth = int(k._largest_depth(s, h0, graph, pairs)[0])
        memo = k.reset_memo(memo, h0, graph[7][graph[2][s]])
        found = k.explore_one(
            s,
            h0,
            np.int64(k.WHERE_WAS_I),
            steps,
            max_states,
            band,
            use_band,
            graph,
            bound,
            np.bool_(True),
            scratch,
            memo,
        )
        memo = found[6]
        rows.append((steps - max(2, depth + 1), seconds, found[4], s, depth, steps))
    r = np.array(rows, dtype=float)
    slowest = [rows[j] for j in np.argsort(-r[:, 1], kind="stable")[:trace]]
    print(
        f"{spec}: {len(r)} starts localise; gap median {np.median(r[:, 0]):.0f}, mean "
        f"{r[:, 0].mean():.2f}; searches {r[:, 1].sum():.2f} s"
    )
    for lo, hi in GAPS:
        m = (r[:, 0] >= lo) & (r[:, 0] <= hi)
        if m.any():
            print(
                f"  gap {lo}-{hi if hi < 1000 else 'more'}: {m.sum():5d} starts, "
                f"{r[m, 1].sum():6.2f} s of searches, answering limit {r[m, 2].mean():7.1f} "
                "states on average"
            )
    for _, seconds, _, s, depth, steps in slowest:
        h0 = (bits, lst, k.start_hypotheses(s, k.WHERE_WAS_I, graph, bits, lst))
        states, memo = limits(s, h0, depth, steps, memo, graph, bound, scratch, settings)
        share = states[-1] / max(1, sum(states))
        refined = " (refined first: these limits are the fallback)" if depth >= REFINE_DEPTH else ""
        print(
            f"  start {s}: {seconds * 1e3:.0f} ms, largest pair depth {depth}, {steps} steps; "
            f"states per limit {states} ({share:.0%} in the last){refined}"
        )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--maps", default="64000:0.3,128000:0.3,256000:0.3")
    ap.add_argument("--trace", type=int, default=0)
    args = ap.parse_args()
    for spec in args.maps.split(","):
        gaps(spec, args.trace)


if __name__ == "__main__":
    main()
