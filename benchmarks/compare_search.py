"""Compare the explore search of two checkouts start by start, on the scaling recipe's maps.

Run each checkout's code on the same maps, then compare:

    git archive REV src | tar -x -C /tmp/old
    PYTHONPATH=/tmp/old/src .venv/bin/python benchmarks/compare_search.py dump /tmp/old.npz
    .venv/bin/python benchmarks/compare_search.py dump /tmp/new.npz
    .venv/bin/python benchmarks/compare_search.py compare /tmp/old.npz /tmp/new.npz

``dump`` runs ``explore_paths`` on each map of ``--maps`` (``locations:sigma:question:band``,
``band`` the default criteria's area band or ``none``) and saves, per start, the status, steps,
area and walk, printing the time and the exhausted and localised counts. ``compare`` prints, per
map, the exhausted starts of each and how many starts differ where neither exhausted.
``--threads`` sets the search threads of ``dump`` (a checkout from before 2026-12-15 has none).
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from bench_localisation import recipe
from lostmetric.inference_map import build_inference_map
from lostmetric.localisation import area_band, explore_paths
from lostmetric.metric import LostCriteria, choose_starts

MAPS = (
    "8000:0:where-was-i:band,8000:0.3:where-am-i:band,16000:0.3:where-was-i:none,"
    "32000:0.3:where-was-i:band,64000:0.3:where-was-i:band,128000:0.3:where-was-i:band,"
    "32000:0:where-was-i:band,64000:0:where-was-i:band"
)


def dump(out: str, maps: str, threads: int | None) -> None:
    criteria = LostCriteria()
    saved: dict[str, np.ndarray] = {}
    for spec in maps.split(","):
        n, sigma, question, band = spec.split(":")
        imap = build_inference_map(*recipe(int(n), float(sigma)))
        starts = imap.location_area[choose_starts(imap.n_locations, 0.02, np.random.default_rng(0))]
        t = time.perf_counter()
        paths = explore_paths(
            imap.graph,
            starts.tolist(),
            question,
            criteria.max_steps(),
            area_band(criteria) if band == "band" else None,
            **({} if threads is None else {"threads": threads}),
        )
        seconds = time.perf_counter() - t
        status = np.array([1 if p.walk else (-1 if p.exhausted else 0) for p in paths])
        saved[f"{spec}/status"] = status
        saved[f"{spec}/steps"] = np.array([p.steps or 0 for p in paths])
        saved[f"{spec}/area"] = np.array([p.area or 0.0 for p in paths])
        saved[f"{spec}/lengths"] = np.array([len(p.walk or ()) for p in paths])
        saved[f"{spec}/walks"] = np.array([a for p in paths for a in p.walk or ()], np.int64)
        print(
            f"{spec}: {seconds:.2f} s, {(status < 0).sum()} exhausted, "
            f"{(status > 0).sum()} of {len(status)} localised",
            flush=True,
        )
    np.savez(out, **saved)


def compare(a_path: str, b_path: str) -> None:
    a, b = np.load(a_path), np.load(b_path)
    maps = sorted({k.rsplit("/", 1)[0] for k in a.files} & {k.rsplit("/", 1)[0] for k in b.files})
    for spec in maps:
        sa, sb = a[f"{spec}/status"], b[f"{spec}/status"]
        both = (sa >= 0) & (sb >= 0)
        wa = np.split(a[f"{spec}/walks"], np.cumsum(a[f"{spec}/lengths"])[:-1])
        wb = np.split(b[f"{spec}/walks"], np.cumsum(b[f"{spec}/lengths"])[:-1])
        differ = [
            i
            for i in np.flatnonzero(both)
            if sa[i] != sb[i]
            or a[f"{spec}/steps"][i] != b[f"{spec}/steps"][i]
            or a[f"{spec}/area"][i] != b[f"{spec}/area"][i]
            or not np.array_equal(wa[i], wb[i])
        ]
        print(
            f"{spec}: exhausted {(sa < 0).sum()} and {(sb < 0).sum()}; of {both.sum()} starts "
            f"that neither exhausted, {len(differ)} differ"
        )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    sub = ap.add_subparsers(dest="command", required=True)
    d = sub.add_parser("dump")
    d.add_argument("out")
    d.add_argument("--maps", default=MAPS)
    d.add_argument("--threads", type=int, help="search threads (checkouts from 2026-12-15 on)")
    c = sub.add_parser("compare")
    c.add_argument("a")
    c.add_argument("b")
    args = ap.parse_args()
    if args.command == "dump":
        dump(args.out, args.maps, args.threads)
    else:
        compare(args.a, args.b)


if __name__ == "__main__":
    main()
