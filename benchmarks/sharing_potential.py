"""How much of the search's first two layers starts of one class could share (issue 13's lever).

Usage::

    .venv/bin/python benchmarks/sharing_potential.py [--sizes 64000,128000,256000]
        [--sigmas 0.3,0]

On each map of the scaling recipe (``bench_localisation.recipe``; 2% of locations are starts,
seed 0, where-was-i), every start's walks of one and two moves are listed, as a plain breadth-first
search would expand them (no pruning). A state at layer k steps the hypothesis set it came with:
the start's class less the start at layer 1, and at layer 2 the set of layer 1. Stepped per start,
the work is the sum of those sets' sizes. Shared between the starts of one class, each distinct
(start class, class sequence) would be stepped once, from the set of the whole class along that
sequence, which holds every start's set and at most the areas only the start reaches. The script
prints both sums per layer and their ratio. Nothing of the search is changed or timed.
"""

from __future__ import annotations

import argparse

import numpy as np

from bench_localisation import recipe
from lostmetric.inference_map import build_inference_map
from lostmetric.metric import choose_starts


def potential(n: int, sigma: float) -> None:
    imap = build_inference_map(*recipe(n, sigma))
    g = imap.graph
    picked = choose_starts(imap.n_locations, 0.02, np.random.default_rng(0))
    starts = sorted(set(imap.location_area[picked].tolist()))
    codes, nbc, adj = g.codes.tolist(), g.neighbours_by_class, g.adjacency
    whole: dict[tuple[int, ...], frozenset[int]] = {}

    def shared(key: tuple[int, ...]) -> frozenset[int]:
        if key not in whole:
            prev = frozenset(g.areas_by_class[key[0]]) if len(key) == 2 else shared(key[:-1])
            found: set[int] = set()
            for h in prev:
                found |= nbc[h].get(key[-1], frozenset())
            whole[key] = frozenset(found)
        return whole[key]

    per_start = [0, 0]
    states = [0, 0]
    distinct: list[set[tuple[int, ...]]] = [set(), set()]
    for s in starts:
        c = codes[s]
        for b in adj[s]:
            one = (c, codes[b])
            states[0] += 1
            per_start[0] += len(g.areas_by_class[c]) - 1
            distinct[0].add(one)
            for b2 in adj[b]:
                states[1] += 1
                per_start[1] += len(shared(one))
                distinct[1].add((*one, codes[b2]))
    once = [
        sum(len(g.areas_by_class[k[0]]) for k in distinct[0]),
        sum(len(shared(k[:2])) for k in distinct[1]),
    ]
    print(f"{n:,} locations, sigma {sigma:g}: {len(starts):,} starts, {g.n_areas:,} areas")
    for k in range(2):
        print(
            f"  layer {k + 1}: {states[k]:,} states, {len(distinct[k]):,} distinct sequences; "
            f"hypotheses stepped per start {per_start[k]:,}, shared {once[k]:,}: "
            f"{per_start[k] / max(once[k], 1):.1f} times fewer"
        )


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--sizes", default="64000,128000,256000")
    p.add_argument("--sigmas", default="0.3,0")
    args = p.parse_args()
    for sigma in (float(s) for s in args.sigmas.split(",")):
        for n in (int(s) for s in args.sizes.split(",")):
            potential(n, sigma)


if __name__ == "__main__":
    main()
