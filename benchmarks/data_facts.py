"""Print two facts of the data that docs/benchmark.md quotes.

- the odometry drift of the default dataset's test wanders: the distance (metres) between each
  location's odometry pose and the simulator's drift-free pose, its median and 90th percentile;
- the median spacing (metres) of consecutive test locations of each Carmen log given, as the
  benchmark splits it (`location_spacing`), next to that of the default dataset;
- each log's no-return value (`meta["source"]["no_return_m"]`) and the share of its returns (the
  readings below it) nearer than `DEFAULT_MAX_RANGE` (30 m).

Usage::

    .venv/bin/python benchmarks/data_facts.py [--logs ../shared/data/carmen/*.log.gz]

The datasets are made, or read from the cache, under ``LOSTMETRIC_HOME``.
"""

from __future__ import annotations

import argparse
import glob

import numpy as np

from lostmetric import open_run
from lostmetric.benchmark.datasets import location_spacing, resolve_dataset
from lostmetric.signatures import DEFAULT_MAX_RANGE
from lostmetric.sources.run import Dataset


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    logs = sorted(glob.glob("../shared/data/carmen/*.log.gz"))
    ap.add_argument("--logs", nargs="*", default=logs)
    args = ap.parse_args()
    ds = Dataset.load(resolve_dataset("essex-lab").path)
    print("odometry drift of the default test wanders (m):")
    for run in ds.test:
        err = np.hypot(*(np.asarray(run.odom)[:, :2] - np.asarray(run.truth)[:, :2]).T)
        print(
            f"  {run.name}: {len(run):,} locations, median {np.median(err):.3f}, "
            f"90th percentile {np.percentile(err, 90):.3f}"
        )
    print("median spacing of the test locations (m):")
    print(f"  essex-lab: {location_spacing(ds.test):.4f}")
    for log in args.logs:
        print(f"  {log}: {resolve_dataset(log).spacing:.2f}")
    print(f"no-return value and returns nearer than {DEFAULT_MAX_RANGE:g} m:")
    for log in args.logs:
        run = open_run(log)
        scans = np.asarray(run.scans)
        no_return = run.meta["source"].get("no_return_m")
        returns = scans[scans < no_return] if no_return else scans.ravel()
        print(
            f"  {log}: no return {no_return if no_return is None else f'{no_return:.3f} m'}, "
            f"{(returns < DEFAULT_MAX_RANGE).mean():.1%} of {returns.size:,} returns"
        )


if __name__ == "__main__":
    main()
