"""Where the localisation search's growth with the map comes from: its starts, grouped.

Run: .venv/bin/python benchmarks/profile_growth.py [--sizes 128000,256000] [--sigma 0.3]
[--side-grows]

For each size of the scaling recipe (``bench_localisation.recipe``; 2% of locations are starts,
seed 0; where-was-i, explore mode, default criteria; one thread), computes the pair depths and
bound tables, then searches each distinct start on its own (``explore_span`` with that one
start, compiled code warmed up first) and prints the times of the three, then, per group of
starts (fewest localising steps 2-8, 9 or more, proved lost, budget exhausted), their count,
seconds, ms per start and share of the search time. Then, from a copy of the package with a
counter patched into ``explore_one`` (numba's cache off, so it compiles first), the mean states
expanded per start and hypotheses per expanded state, per group, and the states expanded per
start by the moves their successors have left (the step limit less their layer), split between
searches whose limit is below the start's fewest steps and the others, and, per group and layer
of the expanded state (the start's own is layer 1), the hypotheses per start summed over the
states expanded, over those stepped (not read from the memo), over their successors that reach
the bound's tests, and over those of them with two or three moves left (which the exact move
tests read unless the pair bound drops them first).

The map line also gives the mean size of a start's class and the mean degree of the map's areas:
a search that steps each start's hypotheses over their neighbours at least once does at least
their product of work per path (the floor, see docs/core.md, "Localisation at scale").
``--side-grows`` profiles the maps of ``bench_localisation.py --side-grows`` (the recipe's density
at every size) instead.
"""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
RECORD = "LOSTMETRIC_PROFILE_GROWTH_RECORD"
LEFT = ("0", "1", "2", "3", "4", "5", "6-9", "10+")
LAYERS = 12
WORK = ("expanded", "stepped", "tested", "move-tested")


def patch(folder: Path) -> None:
    src = HERE.parent / "src" / "lostmetric"
    shutil.copytree(src, folder / "lostmetric", ignore=shutil.ignore_patterns("__pycache__"))
    path = folder / "lostmetric" / "_explore_kernel.py"
    text = path.read_text().replace("cache=True", "cache=False")
    old = "    ) = scratch\n    h0_bits, h0_lst, n0 = h0\n"
    new = (
        "    ) = scratch[:12]\n    left, work = scratch[12], scratch[13]\n"
        "    h0_bits, h0_lst, n0 = h0\n"
    )
    old2 = "            a = area[s]\n            if last and steps == limit:\n"
    new2 = (
        "            a = area[s]\n            left[limit, limit - steps] += 1\n"
        "            work[steps - 1, 0] += hlen[s]\n"
    )
    old3 = "            if missing:\n                _step("
    new3 = (
        "            if missing:\n                work[steps - 1, 1] += hlen[s]\n"
        "                _step("
    )
    old4 = (
        "                if best_s >= 0:\n                    continue\n"
        "                if use_bound and ("
    )
    new4 = (
        "                if best_s >= 0:\n                    continue\n"
        "                work[steps - 1, 2] += k\n"
        "                if limit - steps == 2 or limit - steps == 3:\n"
        "                    work[steps - 1, 3] += k\n"
        "                if use_bound and ("
    )
    for a, b in (
        (old, new),
        (old2, new2 + old2[len("            a = area[s]\n") :]),
        (old3, new3),
        (old4, new4),
    ):
        if text.count(a) != 1:
            raise SystemExit("profile_growth.py: the kernel changed; update its patch")
        text = text.replace(a, b)
    path.write_text(text)


def run(size: int, sigma: float, record: bool, side_grows: bool) -> None:
    from bench_localisation import GROUPS, SIDE, group_of, grown_side, recipe_search, span_settings
    from lostmetric import _explore_kernel as k
    from lostmetric.localisation import _bound_arrays, _pair_depths

    side = grown_side(size) if side_grows else SIDE
    imap, starts, graph, order, class_ptr = recipe_search(size, sigma, side)
    g = imap.graph
    indptr, indices = g.csr
    codes = g.codes
    t = time.perf_counter()
    pairs = _pair_depths(indptr, indices, codes, class_ptr, order, 1)
    t_pairs = time.perf_counter() - t
    t = time.perf_counter()
    bound = _bound_arrays(pairs, graph, 1)
    t_bound = time.perf_counter() - t
    scratch = k.search_scratch(graph, (class_ptr.shape[0] - 1) ** 2)
    settings = span_settings()
    max_steps = settings[1]
    left = np.zeros((max_steps + 2, max_steps + 2), dtype=np.int64)
    work = np.zeros((max_steps + 2, len(WORK)), dtype=np.int64)
    if record:
        scratch = (*scratch, left, work)
    k.explore_span(starts[:2], graph, *settings, pairs, bound, scratch, True)
    rows = np.zeros((4, 4))
    by_left = np.zeros((4, 2, len(LEFT)), dtype=np.int64)
    by_layer = np.zeros((4, LAYERS, len(WORK)), dtype=np.int64)
    for i in range(starts.size):
        left[:] = 0
        work[:] = 0
        t = time.perf_counter()
        out = k.explore_span(starts[i : i + 1], graph, *settings, pairs, bound, scratch, True)
        dt = time.perf_counter() - t
        group = group_of(int(out[1][0]), int(out[2][0]))
        rows[group] += (1, dt, left.sum(), work[:, 0].sum())
        by_layer[group, : LAYERS - 1] += work[1:LAYERS]
        by_layer[group, LAYERS - 1] += work[LAYERS:].sum(axis=0)
        answer = int(out[2][0]) if out[1][0] == 1 else left.shape[0]
        for limit, moves in zip(*np.nonzero(left), strict=True):
            bucket = int(moves) if moves < 6 else (6 if moves < 10 else 7)
            by_left[group, int(limit >= answer), bucket] += left[limit, moves]
    total = rows[:, 1].sum()
    class_size = np.bincount(codes)[codes[starts]].mean()
    degree = np.diff(indptr).mean()
    print(
        f"{size:,} locations, sigma {sigma}: {starts.size:,} starts, {g.n_areas:,} areas; a start's"
        f" class {class_size:.0f} areas, mean degree {degree:.2f},"
        f" product {class_size * degree:.0f}"
    )
    if not record:
        print(
            f"  pair depths {t_pairs:.2f} s ({pairs[2].shape[0]:,} stored pairs), bound tables "
            f"{t_bound:.2f} s, searches {total:.2f} s"
        )
    for name, (n, sec, states, hyp) in zip(GROUPS, rows, strict=True):
        if not n:
            continue
        if record:
            print(
                f"  {name:12} {int(n):5,} starts  {states / n:8.1f} states per start  "
                f"{hyp / max(states, 1):7.0f} hypotheses per state"
            )
        else:
            print(
                f"  {name:12} {int(n):5,} starts  {sec:7.2f} s  {1e3 * sec / n:8.3f} ms per start"
                f"  {sec / total:5.2f} of the time"
            )
    if record:
        print("  states expanded by moves left (limit - steps), in searches whose step limit is")
        print("  below the start's fewest steps (b) or at least that (a), per start (b / a); the")
        print("  states of starts that do not localise are all b")
        print("  " + f"{'group':12}" + "".join(f"{x:>14}" for x in LEFT))
        for name, g_rows, n in zip(GROUPS, by_left, rows[:, 0], strict=True):
            if not n:
                continue
            cells = "".join(f"{f'{b / n:.1f} / {a / n:.1f}':>14}" for b, a in g_rows.T)
            print(f"  {name:12}{cells}")
        print("  hypotheses per start by the expanded state's layer (" + ", ".join(WORK) + ")")
        for name, g_rows, n in zip(GROUPS, by_layer, rows[:, 0], strict=True):
            if not n:
                continue
            total_row = g_rows.sum(axis=0) / n
            print(f"  {name:12} all layers " + "".join(f"{x:12.0f}" for x in total_row))
            for layer in range(LAYERS):
                if g_rows[layer].any():
                    label = f"{layer + 1}" if layer < LAYERS - 1 else f"{LAYERS}+"
                    print(
                        f"  {'':12} layer {label:4}"
                        + "".join(f"{x / n:12.0f}" for x in g_rows[layer])
                    )
    sys.stdout.flush()


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", default="128000,256000")
    ap.add_argument("--sigma", type=float, default=0.3)
    ap.add_argument("--side-grows", action="store_true", help="the recipe's density at every size")
    args = ap.parse_args()
    sizes = [int(x) for x in args.sizes.split(",")]
    record = bool(os.environ.get(RECORD))
    if record:
        for size in sizes:
            run(size, args.sigma, True, args.side_grows)
        return
    print(f"# time (load average {os.getloadavg()[0]:.2f})")
    for size in sizes:
        run(size, args.sigma, False, args.side_grows)
    print("# counts (a patched copy of the kernel)", flush=True)
    with tempfile.TemporaryDirectory(prefix="lm-growth-") as folder:
        patch(Path(folder))
        path = os.pathsep.join([folder, str(HERE)])
        env = {**os.environ, RECORD: "1", "PYTHONPATH": path}
        cmd = [sys.executable, __file__, "--sizes", args.sizes, "--sigma", str(args.sigma)]
        cmd += ["--side-grows"] if args.side_grows else []
        subprocess.run(cmd, env=env, check=True)


if __name__ == "__main__":
    sys.path.insert(0, str(HERE))
    main()
