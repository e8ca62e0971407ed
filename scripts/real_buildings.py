"""Table 2 of the real Carmen buildings, and a comparison of map-scale readings.

Runs ``lostmetric bench carmen:NAME`` for every building and every reading asked for, with its own
results store, and prints Markdown tables: the best method per building (N, RMSE, interval, paths),
whether the best method's interval lies below the worst method's, and for how many of the four
modules the curve's minimum lies inside the searched range (below the largest feasible N).

    python scripts/real_buildings.py --out out/real            # the defaults, five buildings
    python scripts/real_buildings.py --readings robot,spacing,r2m --seeds 1 --out out/readings
"""

from __future__ import annotations

import argparse
import csv
import json
import subprocess
import sys
from collections import defaultdict
from pathlib import Path

BUILDINGS = ("aces", "freiburg-101", "intel", "orebro", "seattle")
READINGS = {
    "robot": ["--map-scale", "robot"],
    "spacing": ["--map-scale", "spacing"],
    "r2m": ["--map-scale", "spacing", "--growth-radius", "2"],
}


def bench(building: str, reading: str, out: Path, args) -> Path:
    target = out / reading / building
    cmd = [
        str(Path(sys.executable).parent / "lostmetric"),
        "bench",
        f"carmen:{building}",
        "--out",
        str(target),
        "--store",
        str(out / "results.sqlite"),
        "--jobs",
        str(args.jobs),
        "--no-report",
        "--no-progress",
        *READINGS[reading],
    ]
    if args.seeds:
        cmd += ["--seeds", str(args.seeds)]
    print("$", " ".join(cmd[1:]), file=sys.stderr, flush=True)
    subprocess.run(cmd, check=True, stdout=sys.stderr)
    return target


def summary(target: Path) -> dict:
    with open(target / "table2.csv", newline="") as fh:
        table = list(csv.DictReader(fh))
    curves = defaultdict(dict)
    with open(target / "curves.csv", newline="") as fh:
        for r in csv.DictReader(fh):
            if r["rmse"] not in ("", "nan"):
                curves[(r["signature"], r["module"])].setdefault(int(r["n"]), []).append(
                    float(r["rmse"])
                )
    comparison = json.loads((target / "comparison.json").read_text())
    settings = json.loads((target / "settings.json").read_text())
    best, worst = table[0], table[-1]
    inside = {}
    for (sig, mod), by_n in curves.items():
        mean = {n: sum(v) / len(v) for n, v in by_n.items()}
        arg = min(mean, key=lambda n: (mean[n], n))
        inside[(sig, mod)] = arg < max(mean)
    best_sig = best["signature"]
    modules_inside = sum(
        inside.get((best_sig, m), False) for m in ("leader", "kmeans", "gcs", "fcm")
    )
    test = comparison.get("test") or {}
    return {
        "best": f"{best['signature']}/{best['module']}",
        "n": int(best["best_n"]),
        "rmse": float(best["rmse"]),
        "ci": (float(best["ci_low"]), float(best["ci_high"])),
        "worst": f"{worst['signature']}/{worst['module']}",
        "worst_rmse": float(worst["rmse"]),
        "worst_ci": (float(worst["ci_low"]), float(worst["ci_high"])),
        "separated": float(best["ci_high"]) < float(worst["ci_low"]),
        "paths": test.get("n_paths"),
        "inside": modules_inside,
        "inside_all": sum(inside.values()),
        "methods": len(inside),
        "beats_runner_up": test.get("significant"),
        "radius": settings.get("setting growth_radius"),
        "area": settings.get("setting robot_area"),
        "skipped": settings.get("skipped as impossible"),
    }


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--buildings", default=",".join(BUILDINGS))
    ap.add_argument("--readings", default="spacing", help=f"comma-separated: {', '.join(READINGS)}")
    ap.add_argument("--seeds", type=int, help="seeds per N (default: bench's default, 3)")
    ap.add_argument("--jobs", type=int, default=1)
    ap.add_argument("--out", type=Path, default=Path("out/real"))
    args = ap.parse_args()
    for reading in args.readings.split(","):
        rows = []
        for b in args.buildings.split(","):
            rows.append((b, summary(bench(b, reading, args.out, args))))
        print(f"\n### reading `{reading}`\n")
        print(
            "| building | R (m) | best method | N | RMSE [95% CI] | paths | worst method, RMSE "
            "[95% CI] | best below worst | minimum inside (modules of best type / all methods) "
            "| beats runner-up |"
        )
        print("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |")
        for b, s in rows:
            radius = "0.115" if s["radius"] is None else f"{s['radius']:.3g}"
            print(
                f"| {b} | {radius} | {s['best']} | {s['n']} | {s['rmse']:.3f} "
                f"[{s['ci'][0]:.3f}, {s['ci'][1]:.3f}] | {s['paths']} | {s['worst']}, "
                f"{s['worst_rmse']:.3f} [{s['worst_ci'][0]:.3f}, {s['worst_ci'][1]:.3f}] | "
                f"{'yes' if s['separated'] else 'no'} | {s['inside']}/4, "
                f"{s['inside_all']}/{s['methods']} | {'yes' if s['beats_runner_up'] else 'no'} |"
            )
        sys.stdout.flush()
    return 0


if __name__ == "__main__":
    sys.exit(main())
