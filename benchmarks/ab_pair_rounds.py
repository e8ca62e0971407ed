"""The pair depths' last phase serial (``pair_rounds``) and in threads (``_pair_rounds``).

Run: .venv/bin/python benchmarks/ab_pair_rounds.py [--maps 64000:0,128000:0:grow] [--threads 2]
[--repeat 2]

For each map (``locations:sigma`` of ``bench_localisation.recipe``, ``:grow`` for the
``--side-grows`` box), computes the first four phases of ``_explore_kernel.pair_depths`` once,
then runs the fifth on copies of their witness counts and depths, serial and in threads,
alternating, and prints the seconds of each and whether the depths are identical.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

from bench_localisation import recipe_map  # noqa: E402
from lostmetric import _explore_kernel as k  # noqa: E402
from lostmetric import localisation as loc  # noqa: E402


def first_phases(indptr, indices, codes, class_ptr, order) -> tuple:
    n = np.int64(codes.shape[0])
    phase1 = k.pair_masks(indptr, indices, codes, class_ptr, order)
    counts, idx = k.pair_candidates(
        np.int64(0), n, indptr, indices, codes, class_ptr, order, phase1
    )
    ptr = np.zeros(n + 1, dtype=np.int64)
    ptr[1:] = np.cumsum(counts)
    owner, slot = k.pair_slots(ptr, idx, indptr)
    witnesses = np.zeros(slot[-1], dtype=np.int32)
    depth = np.zeros(idx.shape[0], dtype=np.int64)
    k.pair_witnesses(
        0, idx.shape[0], indptr, indices, codes, ptr, idx, owner, slot, witnesses, depth
    )
    return ptr, idx, owner, slot, witnesses, depth


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--maps", default="64000:0,128000:0.3,256000:0.3,128000:0:grow")
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--repeat", type=int, default=2)
    args = ap.parse_args()
    for spec in args.maps.split(","):
        imap, _, _, order, class_ptr = recipe_map(spec)
        indptr, indices = imap.graph.csr
        codes = imap.graph.codes
        ptr, idx, owner, slot, witnesses, depth = first_phases(
            indptr, indices, codes, class_ptr, order
        )
        seconds: dict[str, list[float]] = {"serial": [], "threads": []}
        result = {}
        for _ in range(args.repeat):
            for variant in seconds:
                w, d = witnesses.copy(), depth.copy()
                t = time.perf_counter()
                if variant == "serial":
                    k.pair_rounds(indptr, indices, codes, ptr, idx, owner, slot, w, d)
                else:
                    loc._pair_rounds(
                        indptr, indices, codes, ptr, idx, owner, slot, w, d, args.threads
                    )
                seconds[variant].append(time.perf_counter() - t)
                result[variant] = d
        same = np.array_equal(result["serial"], result["threads"])
        times = "; ".join(
            f"{v} " + " / ".join(f"{x:.2f}" for x in t) + " s" for v, t in seconds.items()
        )
        print(
            f"{spec}: {idx.shape[0]:,} stored pairs, {times}; depths identical: {same}", flush=True
        )


if __name__ == "__main__":
    main()
