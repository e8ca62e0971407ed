"""Compile the benchmark's numba code in the background while a dataset is simulated.

On a fresh machine every process that runs a configuration first compiles the localisation
search and the perception modules' kernels (about 27 s on the project's 2-core machine), and
numba caches them next to the sources. `start` compiles them once in a background process, so
that the benchmark's workers load the cache instead; `sim_dataset` starts it just before it
simulates a dataset, the one long wait on a first run, and waits for it (`finish`) after.
Nothing is computed for a result, so no number depends on it. ``LOSTMETRIC_WARMUP=0`` switches
it off. ``python -m lostmetric.benchmark.warmup`` compiles in the foreground; ``make install``
runs it, so that a first ``make bench`` finds the code compiled, as a compiled extension would
be built at install time.
"""

from __future__ import annotations

import atexit
import os
import subprocess
import sys
import time
import warnings
from pathlib import Path

import numpy as np

from lostmetric.inference_map import build_inference_map
from lostmetric.localisation import area_band, explore_paths
from lostmetric.metric import LostCriteria
from lostmetric.perception import FuzzyCMeans, GrowingCellStructures, KMeansModule, Leader

ENV = "LOSTMETRIC_WARMUP"
WAIT_SECONDS = 300.0
"""Longest wait in `finish` for a warm-up still compiling when the dataset is made (s)."""


def _walk(n: int, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """A smooth 2.5 cm-step walk in a 40 m box (metres) and 50 classes of a smooth field."""
    heading = np.cumsum(rng.normal(0.0, 0.05, n))
    raw = 20.0 + np.cumsum(0.025 * np.column_stack([np.cos(heading), np.sin(heading)]), axis=0)
    xy = 40.0 - np.abs(np.mod(raw, 80.0) - 40.0)
    value = np.sin(1.3 * xy[:, 0]) + np.cos(0.9 * xy[:, 1]) + 0.3 * rng.normal(0.0, 1.0, n)
    edges = np.quantile(value, np.linspace(0.0, 1.0, 51))
    return xy, np.clip(np.searchsorted(edges, value, side="right") - 1, 0, 49)


def warm_up() -> None:
    """Call each compiled stage once with the types the benchmark passes it."""
    rng = np.random.default_rng(0)
    graph = build_inference_map(*_walk(2000, rng)).graph
    band = area_band(LostCriteria())
    starts = list(range(0, graph.n_areas, 7))
    explore_paths(graph, starts, band=band, bound=False, threads=1)
    explore_paths(graph, starts, band=band, quick_states=0, threads=1)
    x = (rng.random((3000, 128)) * 255).astype(np.float32)
    for module in (
        FuzzyCMeans(n_classes=5, random_state=0),
        KMeansModule(n_classes=5, random_state=0),
        GrowingCellStructures(n_classes=5, random_state=0),
        Leader(n_classes=5, random_state=0),
    ):
        module.fit(x).predict(x[:10])
    # Five separate clusters: one membership in five non-zero, so FCM takes its sparse steps.
    x += (rng.integers(0, 5, (3000, 1)) * 5000.0).astype(np.float32)
    FuzzyCMeans(n_classes=5, random_state=0).fit(x)


def _child() -> None:
    warnings.simplefilter("ignore")
    warm_up()


def main() -> None:
    """``python -m lostmetric.benchmark.warmup``: compile now (``make install`` runs it)."""
    started = time.perf_counter()
    _child()
    print(f"lostmetric: numba's code compiled or loaded in {time.perf_counter() - started:.1f} s")


def start() -> subprocess.Popen | None:
    """Start `warm_up` in a fresh interpreter (none if ``LOSTMETRIC_WARMUP=0``).

    A new interpreter, not a fork or a spawn: nothing of the caller is copied or imported again
    (a spawned process would rerun an unguarded main script). Its output is discarded; if it
    fails, the workers compile as they would without it. It is killed if this process exits
    first.
    """
    if os.environ.get(ENV, "1") == "0":
        return None
    package_root = str(Path(__file__).resolve().parents[2])
    path = os.pathsep.join(p for p in (package_root, os.environ.get("PYTHONPATH")) if p)
    try:
        process = subprocess.Popen(
            [sys.executable, "-c", "from lostmetric.benchmark.warmup import _child; _child()"],
            env={**os.environ, "PYTHONPATH": path},
            stdin=subprocess.DEVNULL,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
        )
    except OSError:
        return None
    atexit.register(_stop, process)
    return process


def _stop(process: subprocess.Popen) -> None:
    if process.poll() is None:
        process.kill()
        process.wait()


def finish(process: subprocess.Popen | None) -> None:
    """Wait for a `start`-ed warm-up (at most `WAIT_SECONDS`; then it is stopped)."""
    if process is None:
        return
    try:
        process.wait(WAIT_SECONDS)
    except subprocess.TimeoutExpired:
        _stop(process)


if __name__ == "__main__":
    main()
