"""Print a `lostmetric bench --out` folder's Table 2 as the Markdown table of the README and docs.

Usage: python scripts/table2_markdown.py OUT_DIR

Cells are ``N (classes used): RMSE``, the best in bold, ``[k failed]`` where configurations of
the method failed; ``hue-circular`` fills the Hue column when a run has it instead of ``hue``.
The last line gives the dataset's fingerprint (``settings.json``), which seeds every stochastic
fit: tables of other fingerprints are not comparable cell for cell.
"""

from __future__ import annotations

import csv
import json
import sys
from pathlib import Path

MODULES = {"leader": "Leader", "kmeans": "K-Means", "gcs": "Growing Cell", "fcm": "Fuzzy C-Means"}
COLUMNS = ("red", "green", "blue", "hue", "saturation", "intensity")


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
    settings = Path(folder) / "settings.json"
    if settings.is_file():  # two tables of the same settings differ only if their data do
        fingerprint = json.loads(settings.read_text(encoding="utf-8")).get("dataset fingerprint")
        if fingerprint:
            print(f"Dataset fingerprint {fingerprint[:16]}.")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1]))
