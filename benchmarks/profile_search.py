"""Where one hard start's explore search spends its states (counters in a copy of the kernel).

Run: .venv/bin/python benchmarks/profile_search.py LOCATIONS SIGMA START_AREA LIMIT [--scan-twice]

Builds the scaling recipe's map (``bench_localisation.recipe``), copies the package to a
temporary folder with counters patched into ``_explore_kernel.explore_one`` (numba's cache off),
runs the bounded where-was-i search from ``START_AREA`` (an area index) with step limit
``LIMIT`` and the 20,000-state budget, twice (the first compiles), and prints its time, the
expanded states, the successors, the hypotheses stepped and made, the dominance checks, the
earlier states they walked, the successors pruned and the start's largest pair depth (the
bound's first step limit is one more). ``--scan-twice`` walks every dominance
chain (the states added since the last index, ``REINDEX_STATES``) a second time: the time it adds
is the chains' share. The counts of dominance checks and states walked are of the chains too.
"""

from __future__ import annotations

import argparse
import shutil
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

COUNTERS = (
    "successors",
    "hypotheses stepped (once per expanded state)",
    "hypotheses made",
    "dominance checks",
    "states walked",
    "pruned",
)


def patched_package(folder: Path, scan_twice: bool) -> None:
    src = Path(__file__).resolve().parents[1] / "src" / "lostmetric"
    shutil.copytree(src, folder / "lostmetric", ignore=shutil.ignore_patterns("__pycache__"))
    path = folder / "lostmetric" / "_explore_kernel.py"
    text = path.read_text().replace("cache=True", "cache=False")
    twice = (
        "                tt = head[b]\n"
        "                while tt >= 0:\n"
        "                    if hlen[tt] <= k and (fold[tt] & ~g) == 0 and _subset(\n"
        "                        pool, hoff[tt], hlen[tt], nw, h2\n"
        "                    ):\n"
        "                        break\n"
        "                    tt = nxt_same[tt]\n"
    )
    patches = [
        (" = scratch\n", " = scratch[:12]\n    stats = scratch[12]\n"),
        ("            _step(\n", "            stats[1] += hlen[s]\n            _step(\n"),
        (
            "                h2, lst, k, g = slot_bits[q], slot_lst[q], counts[q], folds[q]\n",
            "                h2, lst, k, g = slot_bits[q], slot_lst[q], counts[q], folds[q]\n"
            "                stats[0] += 1\n                stats[2] += k\n",
        ),
        (
            "                while t >= 0:\n",
            "                stats[3] += 1\n"
            + (twice if scan_twice else "")
            + "                while t >= 0:\n                    stats[4] += 1\n",
        ),
        (
            "                if pruned:\n                    continue\n",
            "                if pruned:\n                    stats[5] += 1\n"
            "                    continue\n",
        ),
    ]
    for old, new in patches:
        if text.count(old) < 1:
            raise SystemExit(f"the kernel changed: cannot patch {old.strip()!r}")
        text = text.replace(old, new, 1)
    path.write_text(text)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("locations", type=int)
    ap.add_argument("sigma", type=float)
    ap.add_argument("start", type=int)
    ap.add_argument("limit", type=int)
    ap.add_argument("--scan-twice", action="store_true")
    args = ap.parse_args()
    folder = Path(tempfile.mkdtemp(prefix="lostmetric-profile-"))
    try:
        patched_package(folder, args.scan_twice)
        sys.path.insert(0, str(folder))
        from bench_localisation import recipe
        from lostmetric import _explore_kernel as k
        from lostmetric.inference_map import build_inference_map
        from lostmetric.localisation import _class_order, area_band
        from lostmetric.metric import LostCriteria

        assert Path(k.__file__).is_relative_to(folder)
        g = build_inference_map(*recipe(args.locations, args.sigma)).graph
        band = area_band(LostCriteria()).as_array()
        areas, class_ptr = _class_order(g)
        graph = k.search_graph(*g.csr, g.codes, g.sizes, class_ptr, areas)
        pairs = k.pair_depths(*g.csr, g.codes, class_ptr, areas)
        bound = k.bound_arrays(pairs, graph)
        scratch = k.search_scratch(graph, len(class_ptr) ** 2)
        h0_bits, h0_lst = np.zeros_like(scratch[4][0]), np.empty_like(scratch[5][0])
        n0 = k.start_hypotheses(args.start, k.WHERE_WAS_I, graph, h0_bits, h0_lst)
        for _ in range(2):
            stats = np.zeros(len(COUNTERS), np.int64)
            counted = (*k.search_scratch(graph, len(class_ptr) ** 2), stats)
            t = time.perf_counter()
            status, steps, _, _, expanded, _, _ = k.explore_one(
                args.start,
                (h0_bits, h0_lst, n0),
                k.WHERE_WAS_I,
                args.limit,
                20_000,
                band,
                True,
                graph,
                bound,
                True,
                counted,
                k.new_memo((h0_bits, h0_lst, n0), graph[7][g.codes[args.start]]),
            )
            seconds = time.perf_counter() - t
        c = g.codes[args.start]
        depth = max(k._depth(args.start, areas[class_ptr[c] + q], *pairs) for q in h0_lst[:n0])
        print(f"{seconds * 1e3:.1f} ms, status {status}, steps {steps}, {expanded} expanded")
        print(f"  largest pair depth of the start: {depth} (0: never told apart)")
        for name, value in zip(COUNTERS, stats.tolist(), strict=True):
            print(f"  {name}: {value:,}")
    finally:
        shutil.rmtree(folder, ignore_errors=True)


if __name__ == "__main__":
    main()
