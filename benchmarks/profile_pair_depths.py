"""The pair depths' phases, timed one by one on the scaling recipe's maps (one thread).

Run: .venv/bin/python benchmarks/profile_pair_depths.py [--maps 32000:0,64000:0,128000:0.3]

For each map (``locations:sigma`` of ``bench_localisation.recipe``), runs the five phases of
``_explore_kernel.pair_depths`` in order on all areas and prints their seconds (best of two, the
code compiled first), the stored pairs and the share of the serial last phase, ``pair_rounds``.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from bench_localisation import recipe
from lostmetric import _explore_kernel as k
from lostmetric.inference_map import build_inference_map
from lostmetric.localisation import _class_order

PHASES = ("masks", "candidates", "slots", "witnesses", "rounds")


def phases(indptr, indices, codes, class_ptr, order) -> tuple[dict[str, float], int]:
    seconds = {}
    t = time.perf_counter()
    phase1 = k.pair_masks(indptr, indices, codes, class_ptr, order)
    seconds["masks"] = time.perf_counter() - t
    t = time.perf_counter()
    n = np.int64(codes.shape[0])
    counts, idx = k.pair_candidates(
        np.int64(0), n, indptr, indices, codes, class_ptr, order, phase1
    )
    seconds["candidates"] = time.perf_counter() - t
    ptr = np.zeros(codes.shape[0] + 1, dtype=np.int64)
    ptr[1:] = np.cumsum(counts)
    t = time.perf_counter()
    owner, slot = k.pair_slots(ptr, idx, indptr)
    seconds["slots"] = time.perf_counter() - t
    witnesses = np.zeros(slot[-1], dtype=np.int32)
    depth = np.zeros(idx.shape[0], dtype=np.int64)
    t = time.perf_counter()
    k.pair_witnesses(
        0, idx.shape[0], indptr, indices, codes, ptr, idx, owner, slot, witnesses, depth
    )
    seconds["witnesses"] = time.perf_counter() - t
    t = time.perf_counter()
    k.pair_rounds(indptr, indices, codes, ptr, idx, owner, slot, witnesses, depth)
    seconds["rounds"] = time.perf_counter() - t
    return seconds, int(idx.shape[0])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--maps", default="32000:0,64000:0,128000:0,128000:0.3,256000:0.3")
    args = ap.parse_args()
    warm = build_inference_map(*recipe(2000, 0.3)).graph
    for spec in ["warm", *args.maps.split(",")]:
        g = warm if spec == "warm" else build_inference_map(*recipe(*_spec(spec))).graph
        indptr, indices = g.csr
        order, class_ptr = _class_order(g)
        runs = [phases(indptr, indices, g.codes, class_ptr, order) for _ in range(2)]
        if spec == "warm":
            continue
        best = {p: min(r[0][p] for r in runs) for p in PHASES}
        total = sum(best.values())
        cells = "  ".join(f"{p} {best[p]:.3f}" for p in PHASES)
        print(
            f"{spec}: {runs[0][1]:,} stored pairs; {cells}; total {total:.2f} s, "
            f"rounds {best['rounds'] / total:.0%}",
            flush=True,
        )


def _spec(spec: str) -> tuple[int, float]:
    n, sigma = spec.split(":")
    return int(n), float(sigma)


if __name__ == "__main__":
    main()
