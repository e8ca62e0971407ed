"""The memory of the localisation bound (pair depths and bound tables) on the scaling recipe's maps.

Run: .venv/bin/python benchmarks/pair_memory.py [--maps 256000:0.3,256000:0:grow]

For each map (``locations:sigma`` of ``bench_localisation.recipe``, ``:grow`` for the
``--side-grows`` box), one process each, builds the map, then computes ``_pair_depths`` and
``_bound_arrays`` on two threads as ``explore_paths`` does, and prints the stored pairs, the
seconds, the process's peak resident memory before and after, and the bytes of the arrays kept.
"""

from __future__ import annotations

import argparse
import resource
import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent


def one(spec: str) -> None:
    from bench_localisation import recipe_map
    from lostmetric.localisation import _bound_arrays, _pair_depths

    imap, _, graph, order, class_ptr = recipe_map(spec)
    before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1e6
    indptr, indices = imap.graph.csr
    t = time.perf_counter()
    pairs = _pair_depths(indptr, indices, imap.graph.codes, class_ptr, order, 2)
    bound = _bound_arrays(pairs, graph, 2)
    seconds = time.perf_counter() - t
    after = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1e6
    kept = sum(a.nbytes for a in pairs[1:]) + sum(a.nbytes for a in bound[2:4])
    print(
        f"{spec}: {imap.n_areas:,} areas, {pairs[2].shape[0]:,} stored pairs, {seconds:.1f} s; "
        f"peak memory {before:.2f} GB before, {after:.2f} GB after; pair arrays kept "
        f"{kept / 1e9:.2f} GB ({kept / max(1, pairs[2].shape[0]):.0f} bytes a pair)",
        flush=True,
    )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--maps", default="256000:0.3,256000:0:grow")
    ap.add_argument("--one", help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.one:
        one(args.one)
        return
    for spec in args.maps.split(","):
        subprocess.run([sys.executable, __file__, "--one", spec], check=True)


if __name__ == "__main__":
    sys.path.insert(0, str(HERE))
    main()
