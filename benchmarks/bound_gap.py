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
``--subsets N`` prints, for the ``N`` starts with the largest gaps among those that localise
and are not refined first, the fewest steps (and the states of the limits it took) of the
subsets of their ``m`` hypotheses with the largest pair depths, for ``m`` = 1, 2, 4, ..., 128: a
lower bound of the start's fewest steps, which shows how tight a bound on such subsets is.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from bench_localisation import recipe_map, span_settings
from lostmetric import _explore_kernel as k
from lostmetric.localisation import REFINE_DEPTH, _bound_arrays, _pair_depths

GAPS = ((0, 2), (3, 4), (5, 7), (8, 1000))
SUBSETS = (1, 2, 4, 8, 16, 32, 64, 128)


def limits(s, h0, depth, steps, memo, graph, bound, scratch, settings) -> tuple[list, int, tuple]:
    """The states expanded at each step limit from ``max(2, 1 + depth)`` up to ``steps`` or the
    first limit that localises; returns them, that limit (0 if none) and the memo."""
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
        if found[0] == 1:
            return out, limit, memo
        if found[0] != 0 or not found[5]:
            break
    return out, 0, memo


def deepest(s, h0, m, pairs, graph, bits, lst) -> tuple[tuple, int]:
    """The ``m`` hypotheses of ``h0`` with the largest pair depths ``d(s, h)`` (the first in
    class order among equals) as a hypothesis set in ``bits`` and ``lst``, and their largest."""
    base = graph[4][graph[2][s]]
    n0 = int(h0[2])
    d = np.array([k._depth(s, graph[5][base + h0[1][q]], *pairs) for q in range(n0)])
    chosen = np.sort(h0[1][:n0][np.argsort(-d, kind="stable")[:m]])
    bits[:] = 0
    for q in chosen:
        bits[q >> 6] |= np.uint64(1) << np.uint64(q & 63)
    lst[: chosen.size] = chosen
    return (bits, lst, np.int64(chosen.size)), int(d.max())


def gaps(spec: str, trace: int, subsets: int) -> None:
    imap, starts, graph, order, class_ptr = recipe_map(spec)
    indptr, indices = imap.graph.csr
    pairs = _pair_depths(indptr, indices, imap.graph.codes, class_ptr, order, 1)
    bound = _bound_arrays(pairs, graph, 1)
    scratch = k.search_scratch(graph, (class_ptr.shape[0] - 1) ** 2)
    settings = span_settings()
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
        answering, _, memo = limits(s, h0, steps - 1, steps, memo, graph, bound, scratch, settings)
        rows.append((steps - max(2, depth + 1), seconds, answering[-1], s, depth, steps))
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
        states, _, memo = limits(s, h0, depth, steps, memo, graph, bound, scratch, settings)
        share = states[-1] / max(1, sum(states))
        refined = " (refined first: these limits are the fallback)" if depth >= REFINE_DEPTH else ""
        print(
            f"  start {s}: {seconds * 1e3:.0f} ms, largest pair depth {depth}, {steps} steps; "
            f"states per limit {states} ({share:.0%} in the last){refined}"
        )
    hard = sorted((r for r in rows if r[0] >= 5 and r[4] < REFINE_DEPTH), key=lambda r: -r[0])
    sub_bits, sub_lst = np.zeros_like(bits), np.empty_like(lst)
    for _, _, _, s, _, steps in hard[:subsets]:
        h0 = (bits, lst, k.start_hypotheses(s, k.WHERE_WAS_I, graph, bits, lst))
        found = []
        for m in SUBSETS:
            if m <= h0[2]:
                sub, most = deepest(s, h0, m, pairs, graph, sub_bits, sub_lst)
                states, fewest, memo = limits(
                    s, sub, most, steps, memo, graph, bound, scratch, settings
                )
                found.append(f"{m}: {fewest} ({sum(states)})")
        print(
            f"  start {s}, {steps} steps; fewest steps of its m deepest (states): "
            + ", ".join(found)
        )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--maps", default="64000:0.3,128000:0.3,256000:0.3")
    ap.add_argument("--trace", type=int, default=0)
    ap.add_argument("--subsets", type=int, default=0)
    args = ap.parse_args()
    for spec in args.maps.split(","):
        gaps(spec, args.trace, args.subsets)


if __name__ == "__main__":
    main()
