"""Time Fuzzy C-Means fits of several git revisions of ``perception/fcm.py`` in one process.

Each revision's ``fcm.py`` is taken with ``git show REV:src/lostmetric/perception/fcm.py`` into a
temporary module; fits are interleaved (every N, every repeat, every revision in turn) on one
BLAS thread, on the cached dataset's ``blue`` training signatures, and the centres' hashes are
printed so that equal numbers can be checked at the same time.

Usage::

    .venv/bin/python benchmarks/bench_fcm_versions.py                    # d276be4 6f78de2 HEAD
    .venv/bin/python benchmarks/bench_fcm_versions.py --revs d276be4 HEAD --n 50 400 --repeats 2
"""

from __future__ import annotations

import argparse
import hashlib
import importlib.util
import os
import subprocess
import sys
import tempfile
import time
import warnings
from pathlib import Path

import numpy as np
from threadpoolctl import threadpool_limits

from lostmetric.benchmark.datasets import resolve_dataset
from lostmetric.sources.run import Dataset


def load_revision(rev: str, folder: Path):
    text = subprocess.run(
        ["git", "show", f"{rev}:src/lostmetric/perception/fcm.py"],
        check=True,
        capture_output=True,
        text=True,
    ).stdout
    path = folder / f"fcm_{rev.replace('/', '_')}.py"
    path.write_text(text)
    spec = importlib.util.spec_from_file_location(path.stem, path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--revs", nargs="+", default=["d276be4", "6f78de2", "HEAD"])
    p.add_argument("--n", nargs="+", type=int, default=[50, 400])
    p.add_argument("--repeats", type=int, default=2)
    p.add_argument("--signature", default="blue")
    p.add_argument("--dataset", default="essex-lab")
    args = p.parse_args()
    warnings.simplefilter("ignore")
    ds = Dataset.load(resolve_dataset(args.dataset).path, frames=False)
    X = np.concatenate([np.asarray(r.signatures[args.signature], np.float32) for r in ds.train])
    print(
        f"{X.shape[0]} x {X.shape[1]} float32 {args.signature}; "
        f"load average {os.getloadavg()[0]:.1f}"
    )
    with tempfile.TemporaryDirectory() as tmp:
        mods = {rev: load_revision(rev, Path(tmp)) for rev in args.revs}
        for mod in mods.values():
            mod.FuzzyCMeans(5, random_state=0, max_iter=2).fit(X)  # compile
        total: dict[tuple[str, int], float] = {}
        with threadpool_limits(1):
            for _ in range(args.repeats):
                for n in args.n:
                    for rev, mod in mods.items():
                        t0 = time.perf_counter()
                        fit = mod.FuzzyCMeans(n, random_state=0).fit(X)
                        dt = time.perf_counter() - t0
                        total[rev, n] = total.get((rev, n), 0.0) + dt
                        digest = hashlib.sha1(fit.cluster_centers_.tobytes()).hexdigest()[:12]
                        print(f"N={n} {rev}: {dt:.2f} s, centres {digest}", flush=True)
    for n in args.n:
        cells = ", ".join(f"{rev} {total[rev, n] / args.repeats:.2f} s" for rev in args.revs)
        print(f"N={n} mean fit: {cells}")
    print(f"load average at the end {os.getloadavg()[0]:.1f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
