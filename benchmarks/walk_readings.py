"""Mean RMSE of explore and explore-best at each class count both computed, from one store.

Usage: .venv/bin/python benchmarks/walk_readings.py STORE.sqlite [SEED]

Reads the rows that `lostmetric bench --mode explore` and `--mode explore-best` wrote into the
same results store (the two modes fit the same modules) and prints, for every N that both
computed for all their methods at seed SEED (default 0), the mean RMSE of each mode, the largest
difference and the configurations with exhausted starts (docs/benchmark.md, "Which walk is
scored").
"""

from __future__ import annotations

import sqlite3
import sys
from collections import defaultdict


def main(store: str, seed: int = 0) -> None:
    con = sqlite3.connect(f"file:{store}?mode=ro", uri=True)
    rows = con.execute(
        "SELECT json_extract(settings, '$.mode'), signature, module, n, rmse, exhausted "
        "FROM results WHERE seed = ? AND rmse IS NOT NULL",
        (seed,),
    ).fetchall()
    by: dict[tuple, dict[str, tuple[float, int]]] = defaultdict(dict)
    for mode, sig, mod, n, rmse, exhausted in rows:
        by[(n, sig, mod)][mode] = (rmse, exhausted or 0)
    per_n: dict[int, list] = defaultdict(list)
    for (n, sig, mod), modes in by.items():
        if {"explore", "explore-best"} <= set(modes):
            per_n[n].append((sig, mod, modes["explore"], modes["explore-best"]))
    print("| N | methods | explore | explore-best | largest fall | exhausted (best) |")
    print("| ---: | ---: | ---: | ---: | --- | ---: |")
    for n in sorted(per_n):
        got = per_n[n]
        if len(got) < 20:
            continue
        a = sum(x[2][0] for x in got) / len(got)
        b = sum(x[3][0] for x in got) / len(got)
        worst = max(got, key=lambda x: x[2][0] - x[3][0])
        fall = f"{worst[2][0] - worst[3][0]:.3f} ({worst[0]}/{worst[1]})"
        ex = sum(x[3][1] for x in got)
        print(f"| {n} | {len(got)} | {a:.3f} | {b:.3f} | {fall} | {ex} |")


if __name__ == "__main__":
    main(sys.argv[1], int(sys.argv[2]) if len(sys.argv) > 2 else 0)
