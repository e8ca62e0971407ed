"""Dask execution: a real scheduler and two worker processes on loopback."""

from __future__ import annotations

import os
import signal
import time
from pathlib import Path

import numpy as np
import pytest

from bench_helpers import make_dataset
from lostmetric.benchmark.classspace import run_benchmark
from lostmetric.benchmark.config import Method, make_params
from lostmetric.benchmark.datasets import describe
from lostmetric.benchmark.execution import connect, run_tasks
from lostmetric.benchmark.store import ResultStore
from lostmetric.errors import InputError

distributed = pytest.importorskip("distributed")
TESTS = str(Path(__file__).resolve().parent)


@pytest.fixture(scope="module")
def cluster():
    old = os.environ.get("PYTHONPATH")
    os.environ["PYTHONPATH"] = os.pathsep.join(p for p in (TESTS, old) if p)
    try:
        with distributed.LocalCluster(
            n_workers=2,
            threads_per_worker=1,
            processes=True,
            host="127.0.0.1",
            dashboard_address=None,
            silence_logs=40,
        ) as c:
            yield c
    finally:
        if old is None:
            os.environ.pop("PYTHONPATH", None)
        else:
            os.environ["PYTHONPATH"] = old


@pytest.fixture(scope="module")
def dataset(tmp_path_factory):
    return describe(make_dataset(tmp_path_factory.mktemp("dask") / "ds"))


def _same(a, b):
    assert [(r.key, r.n, r.seed, r.rmse) for r in a.results] == [
        (r.key, r.n, r.seed, r.rmse) for r in b.results
    ]
    for x, y in zip(a.results, b.results, strict=True):
        np.testing.assert_array_equal(x.scores, y.scores)
    assert [m.row() for m in a.table] == [m.row() for m in b.table]


def test_dask_results_equal_local(cluster, dataset):
    methods = [Method("hue", "kmeans"), Method("intensity", "leader")]
    kw = dict(n_grid=[3, 7, 15], seeds=2, refine=False)
    with ResultStore(":memory:") as a, ResultStore(":memory:") as b:
        local = run_benchmark(dataset, methods, a, n_jobs=1, **kw)
        remote = run_benchmark(dataset, methods, b, scheduler=cluster.scheduler_address, **kw)
    assert remote.computed == local.computed == 9
    _same(local, remote)


def test_run_survives_a_killed_worker(cluster, dataset):
    method = Method("hue", "bench_helpers:SlowKMeans", make_params({"delay": 0.5}))
    grid = [2, 3, 4, 5, 6, 7, 8, 9, 10, 11]
    with ResultStore(":memory:") as ref_store:
        ref = run_benchmark(
            dataset, [method], ref_store, n_grid=grid, seeds=1, n_jobs=1, refine=False
        )
    client = distributed.Client(cluster.scheduler_address, set_as_default=False)
    try:
        pids = client.run(os.getpid)
        killed = []
        with ResultStore(":memory:") as store:
            put = store.put

            def put_and_kill(result):
                put(result)
                if not killed:
                    victim = sorted(pids.values())[0]
                    os.kill(victim, signal.SIGKILL)
                    killed.append(victim)

            store.put = put_and_kill
            run = run_benchmark(
                dataset,
                [method],
                store,
                n_grid=grid,
                seeds=1,
                scheduler=cluster.scheduler_address,
                refine=False,
            )
        assert killed
        deadline = time.time() + 60
        while len(client.scheduler_info()["workers"]) < 2 and time.time() < deadline:
            time.sleep(0.2)
        assert killed[0] not in client.run(os.getpid).values()
    finally:
        client.close()
    assert run.computed == len(grid)
    _same(ref, run)


def test_run_tasks_keeps_task_order(cluster):
    out = run_tasks(abs, [-3, 1, -2, 5], scheduler=cluster.scheduler_address)
    assert out == [3, 1, 2, 5]


def test_unreachable_scheduler_is_a_clear_error():
    start = time.time()
    with pytest.raises(InputError, match=r"cannot reach Dask scheduler at tcp://127\.0\.0\.1:9"):
        connect("tcp://127.0.0.1:9", timeout=2)
    assert time.time() - start < 30
    with pytest.raises(InputError, match="tcp://HOST:PORT"):
        connect("localhost:8786")


def test_search_on_dask_equals_local(cluster, dataset, tmp_path):
    from lostmetric.benchmark.search import run_search

    kw = dict(n_trials=4, n_range=(2, 30), batch=2, seed=3, objectives="rmse,classes")
    with ResultStore(":memory:") as a, ResultStore(":memory:") as b:
        local = run_search(dataset, Method("hue", "kmeans"), a, n_jobs=1, **kw)
        remote = run_search(
            dataset, Method("hue", "kmeans"), b, scheduler=cluster.scheduler_address, **kw
        )
    assert local.best == remote.best and local.n_trials == remote.n_trials == 4
