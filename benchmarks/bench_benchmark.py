"""Measure the benchmark's performance targets in one run and print them as ratios.

- end-to-end time of ``lostmetric bench`` (dataset creation included on first use);
- the fraction of that time not spent fitting classifiers (target <= 30%);
- the speed-up of a 2-worker over a 1-worker Dask cluster on the same work (target >= 1.8x);
- with ``--compare-grid``, the wall time of the refined default search next to that of the
  earlier default, the plain 20-point grid (``--no-refine --n-grid geom:2:400:20``), in the
  same run (target: refined <= plain).

Usage::

    .venv/bin/python benchmarks/bench_benchmark.py            # the full default benchmark
    .venv/bin/python benchmarks/bench_benchmark.py --quick    # a small subset, for a smoke run
    .venv/bin/python benchmarks/bench_benchmark.py --compare-grid --skip-dask \
        --bench-args="--signatures intensity --jobs 2"         # refined vs the 20-point grid

``LOSTMETRIC_HOME`` (or ``--home``) chooses where the dataset is cached; results go to a fresh
temporary store so nothing is taken from an earlier run.
"""

from __future__ import annotations

import argparse
import os
import platform
import subprocess
import sys
import tempfile
import time
from pathlib import Path

QUICK = ["--n-grid", "4,16,64", "--seeds", "1", "--signatures", "intensity,hue"]
PLAIN_GRID = ["--no-refine", "--n-grid", "geom:2:400:20"]
DASK_METHODS = ["intensity/kmeans", "hue/kmeans", "intensity/fcm", "hue/fcm"]
DASK_GRID = [12, 24, 48, 96, 192]


def end_to_end(dataset: str, extra: list[str], work: Path, name: str = "results") -> dict:
    from lostmetric.benchmark.datasets import home
    from lostmetric.benchmark.execution import default_jobs
    from lostmetric.benchmark.store import ResultStore

    store = work / f"{name}.sqlite"
    cached = dataset != "essex-lab" or any(
        (home() / "datasets").glob("essex-lab-v*-seed0*/dataset.json")
    )
    cmd = [
        sys.executable,
        "-m",
        "lostmetric",
        "bench",
        dataset,
        "--store",
        str(store),
        "--out",
        str(work / f"out-{name}"),
        "--no-progress",
        *extra,
    ]
    t0 = time.perf_counter()
    subprocess.run(cmd, check=True)
    wall = time.perf_counter() - t0
    with ResultStore(store) as s:
        rows = s.query()
    fit = sum(r.fit_seconds for r in rows)
    task = sum(r.total_seconds for r in rows)
    jobs = default_jobs()
    return {
        "wall": wall,
        "cached": cached,
        "configs": len(rows),
        "fit": fit,
        "task": task,
        "jobs": jobs,
        "non_fit_fraction": 1 - fit / (wall * jobs),
        "non_fit_in_tasks": 1 - fit / task if task else float("nan"),
    }


def dask_speedup(dataset: str, work: Path) -> dict:
    from distributed import Client, LocalCluster

    from lostmetric.benchmark.classspace import run_benchmark, select_methods
    from lostmetric.benchmark.config import Configuration, Settings
    from lostmetric.benchmark.datasets import resolve_dataset
    from lostmetric.benchmark.evaluate import Task, load_dataset, run_task
    from lostmetric.benchmark.store import ResultStore

    ds = resolve_dataset(dataset)
    methods = select_methods(ds.signatures, methods=DASK_METHODS)
    warm = Task.make(ds.path, ds.name, ds.fingerprint, Settings(), Configuration(methods[-1], 3))
    times = {}
    for workers in (1, 2):
        with LocalCluster(
            n_workers=workers,
            threads_per_worker=1,
            processes=True,
            host="127.0.0.1",
            dashboard_address=None,
            silence_logs=40,
        ) as cluster:
            with Client(cluster, set_as_default=False) as client:
                client.run(load_dataset, str(ds.path), ds.fingerprint)
                client.run(run_task, warm)  # imports and JIT caches, on every worker
                with ResultStore(work / f"dask{workers}.sqlite") as store:
                    t0 = time.perf_counter()
                    run_benchmark(
                        ds,
                        methods,
                        store,
                        n_grid=DASK_GRID,
                        seeds=1,
                        scheduler=client,
                        refine=False,
                    )
                    times[workers] = time.perf_counter() - t0
    return {
        "t1": times[1],
        "t2": times[2],
        "speedup": times[1] / times[2],
        "configs": len(methods) * len(DASK_GRID),
    }


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--dataset", default="essex-lab")
    p.add_argument("--quick", action="store_true", help="a small subset instead of the default")
    p.add_argument("--home", help="LOSTMETRIC_HOME for the dataset cache")
    p.add_argument("--keep", type=Path, help="keep the results store and outputs in this folder")
    p.add_argument("--skip-e2e", action="store_true")
    p.add_argument("--skip-dask", action="store_true")
    p.add_argument(
        "--compare-grid",
        action="store_true",
        help="also time the plain 20-point grid (the earlier default) in the same run",
    )
    p.add_argument("--bench-args", default="", help="extra options for both bench runs")
    args = p.parse_args()
    extra = (QUICK if args.quick else []) + args.bench_args.split()
    if args.home:
        os.environ["LOSTMETRIC_HOME"] = args.home
    print(
        f"machine: {platform.platform()}, {os.cpu_count()} cores, "
        f"load average {os.getloadavg()[0]:.1f}"
    )
    with tempfile.TemporaryDirectory(prefix="lostmetric-bench-") as tmp:
        work = Path(tmp) if args.keep is None else args.keep
        work.mkdir(parents=True, exist_ok=True)
        if any(work.glob("*.sqlite")):
            p.error(f"{work} already holds results; give an empty folder to --keep")
        if not args.skip_e2e:
            e = end_to_end(args.dataset, extra, work)
            print(
                f"end_to_end_seconds: {e['wall']:.1f} ({e['configs']} configurations, "
                f"dataset {'cached' if e['cached'] else 'made on first use'}; target "
                f"{600 if e['cached'] else 900} s)"
            )
            print(f"fit_seconds_total: {e['fit']:.1f} over {e['jobs']} processes")
            print(
                f"non_fit_fraction: {e['non_fit_fraction']:.3f} of wall x processes "
                f"({e['non_fit_in_tasks']:.3f} inside the tasks); target <= 0.30"
            )
        if args.compare_grid:
            refined = e if not args.skip_e2e else end_to_end(args.dataset, extra, work)
            plain = end_to_end(args.dataset, [*extra, *PLAIN_GRID], work, "plain")
            print(
                f"refined_search_seconds: {refined['wall']:.1f} ({refined['configs']} "
                f"configurations); plain_20_point_grid_seconds: {plain['wall']:.1f} "
                f"({plain['configs']} configurations); ratio {refined['wall'] / plain['wall']:.2f}"
                f" (target <= 1; load average now {os.getloadavg()[0]:.1f})"
            )
        if not args.skip_dask:
            d = dask_speedup(args.dataset, work)
            print(
                f"dask_1_worker_seconds: {d['t1']:.1f}, dask_2_worker_seconds: {d['t2']:.1f} "
                f"({d['configs']} configurations)"
            )
            print(
                f"dask_speedup_2v1: {d['speedup']:.2f}; target >= 1.8 "
                f"(load average now {os.getloadavg()[0]:.1f})"
            )
    return 0


if __name__ == "__main__":
    sys.exit(main())
