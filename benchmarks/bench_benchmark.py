"""Measure the benchmark's performance targets in one run and print them as ratios.

- the time to make the default dataset (``essex-lab``) from scratch, in a fresh
  ``LOSTMETRIC_HOME`` (target <= 100 s on 2 cores);
- the end-to-end time of ``lostmetric bench`` on that (now cached) dataset;
- the reference workload: scikit-learn ``KMeans(n_clusters=N, n_init=1, random_state=0)`` fitted
  for the 20 N of ``geom:2:400:20`` (the issue's "20 default N", the grid of then) on the
  dataset's ``blue`` training signatures (float32), in a fresh process with default threading
  (and on one thread), once before and once after the benchmark; the benchmark's wall time over
  their mean (target <= 30);
- the fraction of the benchmark's time not spent fitting classifiers (target <= 15%);
- unless ``--skip-dask``, the speed-up of a 2-worker over a 1-worker Dask cluster on the same work;
- with ``--compare-grid``, the wall time of the refined default search next to that of the
  earlier default, the plain 20-point grid (``--no-refine --n-grid geom:2:400:20``), in the
  same run (target: refined <= plain).

Usage::

    .venv/bin/python benchmarks/bench_benchmark.py                 # everything, from scratch
    .venv/bin/python benchmarks/bench_benchmark.py --home ~/.cache/lostmetric  # cached dataset
    .venv/bin/python benchmarks/bench_benchmark.py --quick         # a small subset, smoke run
    .venv/bin/python benchmarks/bench_benchmark.py --compare-grid --skip-dask \
        --bench-args="--signatures intensity --jobs 2"         # refined vs the 20-point grid

Without ``--home`` or ``--skip-dataset`` the dataset is made in a fresh folder inside the work
folder (the benchmark then uses it); ``--home DIR`` uses the dataset cached under ``DIR`` and
``--skip-dataset`` the one under ``LOSTMETRIC_HOME``. Results go to a fresh store, so nothing is
taken from an earlier run. The reference also runs on one thread, which is less sensitive to
other load. The load average is printed at the start and the end: the machine may be shared.
"""

from __future__ import annotations

import argparse
import json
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
REFERENCE = """
import json, sys, time
import numpy as np
from sklearn.cluster import KMeans
from threadpoolctl import threadpool_limits
from lostmetric.benchmark.config import geometric_grid
from lostmetric.benchmark.datasets import resolve_dataset
from lostmetric.sources.run import Dataset
ds = Dataset.load(resolve_dataset(sys.argv[1]).path, frames=False)
X = np.concatenate([np.asarray(r.signatures["blue"], dtype=np.float32) for r in ds.train])
threads = int(sys.argv[2]) or None
with threadpool_limits(threads):
    t0 = time.perf_counter()
    for n in geometric_grid(2, 400, 20):
        KMeans(n_clusters=n, n_init=1, random_state=0).fit(X)
print(json.dumps({"seconds": time.perf_counter() - t0, "shape": list(X.shape)}))
"""


def make_dataset_timed(dataset: str) -> float:
    """Seconds to make ``dataset`` (a simulated spec) in the current, empty LOSTMETRIC_HOME."""
    code = "import sys; from lostmetric.benchmark.datasets import resolve_dataset; "
    code += "resolve_dataset(sys.argv[1])"
    t0 = time.perf_counter()
    subprocess.run([sys.executable, "-c", code, dataset], check=True)
    return time.perf_counter() - t0


def search_compiled() -> str:
    """Whether numba's cache holds the search for this process's sources (``make install``)."""
    code = (
        "import lostmetric._explore_kernel as k; "
        "print(len(k.explore_span._cache._cache_file._load_index()))"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    if done.returncode != 0:  # numba's private cache API moved: say so rather than guess
        return "unknown"
    return "compiled" if int(done.stdout.strip() or 0) else "not compiled (compiles during the run)"


def reference(dataset: str, threads: int = 0) -> dict:
    """The reference workload in a fresh process (``threads`` 0: default threading)."""
    out = subprocess.run(
        [sys.executable, "-c", REFERENCE, dataset, str(threads)],
        check=True,
        capture_output=True,
        text=True,
    )
    return json.loads(out.stdout.strip().splitlines()[-1])


def references(dataset: str) -> dict:
    """The reference with default threading and on one thread (robust on a busy machine)."""
    default, one = reference(dataset), reference(dataset, 1)
    return {"default": default["seconds"], "one": one["seconds"], "shape": one["shape"]}


def end_to_end(dataset: str, extra: list[str], work: Path, name: str = "results") -> dict:
    from lostmetric.benchmark.execution import default_jobs
    from lostmetric.benchmark.store import ResultStore

    store = work / f"{name}.sqlite"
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
    p.add_argument("--home", help="LOSTMETRIC_HOME of a cached dataset (implies --skip-dataset)")
    p.add_argument("--keep", type=Path, help="keep the results store and outputs in this folder")
    p.add_argument(
        "--skip-dataset", action="store_true", help="use the dataset cached in LOSTMETRIC_HOME"
    )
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
    print(
        f"machine: {platform.platform()}, {os.cpu_count()} cores; "
        f"load average at the start {os.getloadavg()[0]:.2f} (1 min), "
        f"{os.getloadavg()[1]:.2f} (5 min)",
        flush=True,
    )
    with tempfile.TemporaryDirectory(prefix="lostmetric-bench-") as tmp:
        work = Path(tmp) if args.keep is None else args.keep
        work.mkdir(parents=True, exist_ok=True)
        if any(work.glob("*.sqlite")):
            p.error(f"{work} already holds results; give an empty folder to --keep")
        if args.skip_dataset or args.home:
            if args.home:
                os.environ["LOSTMETRIC_HOME"] = args.home
            print("dataset_seconds: skipped (cached dataset)", flush=True)
        else:
            os.environ["LOSTMETRIC_HOME"] = str(work / "home")
            compiled = search_compiled()
            made = make_dataset_timed(args.dataset)
            print(
                f"dataset_seconds: {made:.1f} (made from scratch, numba's code {compiled}; "
                "target <= 100 s)",
                flush=True,
            )
        ref = [references(args.dataset)]
        rows, cols = ref[0]["shape"]
        print(
            f"reference_seconds (before): {ref[0]['default']:.2f} default threads, "
            f"{ref[0]['one']:.2f} one thread (KMeans n_init=1, random_state=0, over the 20 "
            f"default N on {rows} x {cols} float32 blue training signatures, fresh process)",
            flush=True,
        )
        if not args.skip_e2e:
            e = end_to_end(args.dataset, extra, work)
            ref.append(references(args.dataset))
            print(
                f"reference_seconds (after): {ref[1]['default']:.2f} default threads, "
                f"{ref[1]['one']:.2f} one thread"
            )
            mean = {k: sum(r[k] for r in ref) / len(ref) for k in ("default", "one")}
            print(
                f"end_to_end_seconds: {e['wall']:.1f} ({e['configs']} configurations, "
                f"dataset cached)"
            )
            print(
                f"ratio_to_reference: {e['wall'] / mean['default']:.1f} (wall / mean reference "
                f"{mean['default']:.2f} s, default threads); target <= 30"
            )
            print(
                f"ratio_to_reference_one_thread: {e['wall'] / mean['one']:.1f} (wall / mean "
                f"one-thread reference {mean['one']:.2f} s)"
            )
            print(f"fit_seconds_total: {e['fit']:.1f} over {e['jobs']} processes")
            print(
                f"non_fit_fraction: {e['non_fit_fraction']:.3f} of wall x processes "
                f"({e['non_fit_in_tasks']:.3f} inside the tasks); target <= 0.15"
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
            print(f"dask_speedup_2v1: {d['speedup']:.2f}; target >= 1.8")
    print(f"load average at the end {os.getloadavg()[0]:.2f} (1 min)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
