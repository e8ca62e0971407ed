"""Compiling in the background while a dataset is simulated: what it covers and when it runs."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np

from lostmetric.benchmark import datasets, warmup
from lostmetric.perception._seeding import blas_agrees

TESTS = Path(__file__).parent

COMPILED = r"""
import json, sys, warnings
warnings.simplefilter("ignore")
sys.path.insert(0, {tests!r})
from numba.core.registry import CPUDispatcher
import lostmetric._explore_kernel, lostmetric.criteria
import lostmetric.perception._seeding, lostmetric.perception.fcm
import lostmetric.perception.gcs, lostmetric.perception.leader
{work}
out = {{}}
for mod in (lostmetric._explore_kernel, lostmetric.criteria, lostmetric.perception._seeding,
            lostmetric.perception.fcm, lostmetric.perception.gcs, lostmetric.perception.leader):
    for name, f in vars(mod).items():
        if isinstance(f, CPUDispatcher) and f.signatures:
            out[mod.__name__ + "." + name] = sorted(str(s) for s in f.signatures)
print(json.dumps(out))
"""

WARM = "from lostmetric.benchmark.warmup import warm_up; warm_up()"

BENCH = r"""
from bench_helpers import make_dataset
import tempfile, pathlib
from lostmetric.benchmark.classspace import run_benchmark, select_methods
from lostmetric.benchmark.datasets import describe
from lostmetric.benchmark.store import ResultStore
ds = describe(make_dataset(pathlib.Path(tempfile.mkdtemp()) / "ds"))
methods = select_methods(ds.signatures, signatures=["hue"])
with ResultStore(":memory:") as store:
    run_benchmark(ds, methods, store, n_grid=[3, 12], seeds=1, n_jobs=1, refine=False)
"""


def _compiled(work: str) -> dict[str, list[str]]:
    code = COMPILED.format(tests=str(TESTS), work=work)
    env = {k: v for k, v in os.environ.items() if k != warmup.ENV}
    done = subprocess.run(
        [sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=600
    )
    assert done.returncode == 0, done.stderr
    return json.loads(done.stdout.strip().splitlines()[-1])


def test_warm_up_compiles_what_a_benchmark_run_calls():
    warm = _compiled(WARM)
    bench = _compiled(BENCH)
    assert "lostmetric._explore_kernel.explore_span" in bench
    # The pruned k-means++ runs only where this BLAS sums as scikit-learn's distances do (it
    # does not with OpenBLAS's Haswell kernels on an AMD EPYC): warm-up's shape, 3,000 x 128.
    if blas_agrees(3000, 128, 2 + int(np.log(5))):
        assert "lostmetric.perception._seeding.candidate_distances" in warm
    for sparse_step in ("sparse_centres", "_sparse_normalise", "_rescatter"):
        assert f"lostmetric.perception.fcm.{sparse_step}" in warm  # the default dataset's path
    missing = {
        name: sorted(set(sigs) - set(warm.get(name, [])))
        for name, sigs in bench.items()
        if set(sigs) - set(warm.get(name, []))
    }
    assert not missing


def test_starts_only_when_a_dataset_is_simulated(tmp_path, monkeypatch):
    started, finished, made = [], [], []

    def make(scene, out, seed, **options):
        made.append(scene)
        out.mkdir(parents=True)
        (out / "dataset.json").write_text("{}")

    monkeypatch.setenv("LOSTMETRIC_HOME", str(tmp_path))
    monkeypatch.setattr(warmup, "start", lambda: started.append(len(made)) or "process")
    monkeypatch.setattr(warmup, "finish", lambda process: finished.append((process, len(made))))
    monkeypatch.setattr(datasets.sim, "make_dataset", make)
    datasets.sim_dataset("essex-lab", 0)
    datasets.sim_dataset("essex-lab", 0)
    assert made == ["essex-lab"]
    assert started == [0]
    assert finished == [("process", 1)]


def test_switched_off_by_the_environment(monkeypatch):
    monkeypatch.setenv(warmup.ENV, "0")
    assert warmup.start() is None
    warmup.finish(None)


def test_runs_warm_up_in_a_fresh_interpreter_and_waits_for_it(monkeypatch):
    monkeypatch.delenv(warmup.ENV, raising=False)
    process = warmup.start()
    assert process is not None
    warmup.finish(process)
    assert process.returncode == 0


def test_stops_a_warm_up_that_outlasts_the_wait(monkeypatch):
    monkeypatch.delenv(warmup.ENV, raising=False)
    monkeypatch.setattr(warmup, "WAIT_SECONDS", 0.01)
    process = warmup.start()
    warmup.finish(process)
    assert process.returncode is not None
    assert process.returncode < 0
