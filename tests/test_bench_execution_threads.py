"""Every backend runs a task with one BLAS and OpenMP thread, so its numbers do not depend on it."""

from __future__ import annotations

import warnings

import numpy as np
from threadpoolctl import threadpool_info, threadpool_limits

from lostmetric.benchmark.execution import run_tasks
from lostmetric.perception import CentreCollapseWarning, FuzzyCMeans


def most_threads(_task) -> int:
    return max(lib["num_threads"] for lib in threadpool_info())


def fcm_centres(seed: int) -> np.ndarray:
    """Dense memberships (the centres collapse, which is beside the point): BLAS sums them."""
    X = np.random.default_rng(seed).gamma(2.0, 30.0, size=(2000, 128)).astype(np.float32)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", CentreCollapseWarning)
        model = FuzzyCMeans(n_classes=40, m=1.3, max_iter=5, random_state=0).fit(X)
    return model.cluster_centers_


def test_tasks_run_on_one_thread_and_the_caller_keeps_its_own():
    with threadpool_limits(limits=2):
        before = most_threads(None)
        assert run_tasks(most_threads, [0, 1, 2], n_jobs=1) == [1, 1, 1]
        assert run_tasks(most_threads, [0, 1, 2], n_jobs=2) == [1, 1, 1]
        assert most_threads(None) == before


def test_a_blas_heavy_fit_gives_the_same_numbers_in_this_process_and_in_workers():
    with threadpool_limits(limits=2):
        here = run_tasks(fcm_centres, [0], n_jobs=1)[0]
    there = run_tasks(fcm_centres, [0, 1], n_jobs=2)[0]
    np.testing.assert_array_equal(here, there)
