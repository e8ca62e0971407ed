"""How often the localising walks revisit an area, at each Table 2 method's best N.

The paper (section 3.2) counts a path's steps as "the number of perception areas in a
localisation path" and says they range "from one upwards to the number of perception areas in
the inference map". Our steps count every area entered, revisits included (docs/core.md,
Readings of the paper). This prints, for each method of a ``bench --out`` folder's
``table2.csv`` (refitted with its first seed), the localised walks that revisit an area, those
with more steps than their map has areas, and the RMSE when the same walks' steps are counted
as distinct areas instead: a measure of what the reading weighs, not a search of that reading.

Usage: ``.venv/bin/python benchmarks/revisits.py OUT_FOLDER [--dataset essex-lab]``
"""

from __future__ import annotations

import argparse
import csv
import sys
from pathlib import Path

import numpy as np

from lostmetric.benchmark.config import Configuration, Method, Settings
from lostmetric.benchmark.datasets import resolve_dataset
from lostmetric.benchmark.evaluate import fit_module, inference_maps, load_dataset, signatures_of
from lostmetric.criteria import LostCriteria, f_lost
from lostmetric.metric import evaluate_maps, rmse


def share(part: int, whole: int) -> str:
    return f"{part / max(1, whole):.1%}"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("out", type=Path, help="a bench --out folder (its table2.csv)")
    ap.add_argument("--dataset", default="essex-lab")
    args = ap.parse_args(argv)
    resolved = resolve_dataset(args.dataset)
    ds = load_dataset(resolved.path, resolved.fingerprint)
    settings = Settings()
    criteria = LostCriteria(**settings.criteria)
    rows = list(csv.DictReader((args.out / "table2.csv").open()))
    print("| method | N | localised walks | revisiting | steps > areas of map | RMSE | distinct |")
    print("| --- | ---: | ---: | ---: | ---: | ---: | ---: |")
    totals = np.zeros(3, int)
    for row in rows:
        method, n = Method(row["signature"], row["module"]), int(row["best_n"])
        seed = Configuration(method, n, 0).fit_seed(settings)
        module = fit_module(method, n, seed, signatures_of(ds.train, method.signature))
        maps, _ = inference_maps(module, ds.test, method.signature, settings)
        result = evaluate_maps(
            maps,
            criteria,
            settings.question,
            settings.mode,
            settings.start_fraction,
            settings.eval_seed,
            min_starts=settings.min_starts,
            threads=1,
        )
        walks = [p for p in result.paths if p.walk is not None]
        revisit = sum(len(set(p.walk)) < len(p.walk) for p in walks)
        beyond = sum(len(p.walk) > maps[p.map].n_areas for p in walks)
        distinct = np.array([len(set(p.walk)) if p.walk else np.nan for p in result.paths], float)
        again = rmse(f_lost(distinct, result.area, criteria))
        totals += (len(walks), revisit, beyond)
        print(
            f"| {method.label} | {n} | {len(walks)} | {revisit} ({share(revisit, len(walks))})"
            f" | {beyond} | {result.rmse:.4f} | {again:.4f} |"
        )
        sys.stdout.flush()
    print(
        f"| all | | {totals[0]} | {totals[1]} ({share(totals[1], totals[0])}) | {totals[2]} | | |"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
