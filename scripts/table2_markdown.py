"""Print a `lostmetric bench --out` folder's Table 2 as the Markdown table of the README and docs.

Usage: python scripts/table2_markdown.py OUT_DIR

Cells are ``N (classes used): RMSE``, the best in bold, ``[k failed]`` where configurations of
the method failed; ``hue-circular`` fills the Hue column when a run has it instead of ``hue``.
Below the table it prints the facts the README quotes from it: the best method and the paired
comparison with the runner-up (``comparison.json``), the mean RMSE of each module over the
signature types and of each signature type over the modules (ranked), the range of the best N
of each module, and the share of FCM configurations up to N = 100 that use at least 90% of their
N classes (``curves.csv``). The last line gives the dataset's fingerprint (``settings.json``):
tables of another fingerprint were computed from other data (their fits drew the same seeds,
`Configuration.fit_seed`).
"""

from __future__ import annotations

import csv
import json
import sys
from pathlib import Path

MODULES = {"leader": "Leader", "kmeans": "K-Means", "gcs": "Growing Cell", "fcm": "Fuzzy C-Means"}
COLUMNS = ("red", "green", "blue", "hue", "saturation", "intensity")


def means(rows: list[dict], field: str, names: dict | None) -> str:
    """``name mean < name mean ...``: the mean RMSE of each value of ``field``, ascending."""
    groups: dict[str, list[float]] = {}
    for r in rows:
        key = "hue" if r[field] == "hue-circular" else r[field]
        groups.setdefault(key, []).append(float(r["rmse"]))
    ranked = sorted(groups, key=lambda k: sum(groups[k]) / len(groups[k]))
    return " < ".join(
        f"{(names or {}).get(k, k)} {sum(groups[k]) / len(groups[k]):.4f}" for k in ranked
    )


def main(folder: str) -> int:
    with open(Path(folder) / "table2.csv", newline="", encoding="utf-8") as fh:
        rows = [r for r in csv.DictReader(fh) if r["best_n"]]
    best = min(rows, key=lambda r: float(r["rmse"]))
    cells = {}
    for r in rows:
        sig = "hue" if r["signature"] == "hue-circular" else r["signature"]
        rmse = f"{float(r['rmse']):.3f}"
        if r is best:
            rmse = f"**{rmse}**"
        cell = f"{r['best_n']} ({float(r['n_used']):g}): {rmse}"
        if int(r.get("failed") or 0):
            cell += f" [{r['failed']} failed]"
        cells[(r["module"], sig)] = cell
    print("| module | " + " | ".join(c.capitalize() for c in COLUMNS) + " |")
    print("| --- " * (len(COLUMNS) + 1) + "|")
    for key, name in MODULES.items():
        print(f"| {name} | " + " | ".join(cells.get((key, c), "-") for c in COLUMNS) + " |")
    print(
        f"\nBest {best['signature']}/{best['module']} (N = {best['best_n']}, RMSE "
        f"{float(best['rmse']):.3f} [{float(best['ci_low']):.3f}, {float(best['ci_high']):.3f}])."
    )
    comparison = Path(folder) / "comparison.json"
    if comparison.is_file():
        c = json.loads(comparison.read_text(encoding="utf-8"))
        t = c.get("test") or {}
        if t:
            print(
                f"Runner-up {c['runner_up']} (RMSE {t['rmse_runner_up']:.3f}): difference "
                f"{t['difference']:.3f} [{t['ci_low']:.3f}, {t['ci_high']:.3f}], "
                f"p = {t['p_value']:.2f} on {t['n_paths']:,} shared paths."
            )
    print("Mean RMSE by module: " + means(rows, "module", MODULES) + ".")
    print("Mean RMSE by signature: " + means(rows, "signature", None) + ".")
    spans = []
    for key, name in MODULES.items():
        ns = [int(r["best_n"]) for r in rows if r["module"] == key]
        if ns:
            spans.append(f"{name} {min(ns)}-{max(ns)}")
    print(
        "Best N: " + ", ".join(spans) + "; at an end of the range: "
        f"{sum(r.get('at_edge') == 'True' for r in rows)}."
    )
    curves = Path(folder) / "curves.csv"
    if curves.is_file():
        with open(curves, newline="", encoding="utf-8") as fh:
            fcm = [r for r in csv.DictReader(fh) if r["module"] == "fcm" and int(r["n"]) <= 100]
        if fcm:
            full = sum(float(r["n_used"]) >= 0.9 * int(r["n"]) for r in fcm)
            print(f"FCM configurations with N <= 100 using >= 90% of N: {full} of {len(fcm)}.")
    settings = Path(folder) / "settings.json"
    if settings.is_file():
        fingerprint = json.loads(settings.read_text(encoding="utf-8")).get("dataset fingerprint")
        if fingerprint:
            print(f"Dataset fingerprint {fingerprint[:16]}.")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1]))
