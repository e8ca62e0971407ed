"""Time numba's compilation of lostmetric's compiled code: cold (an empty cache) and warm.

A fresh machine compiles on the first run: ``make bench``'s two worker processes each compile the
localisation search before their first configuration. This script runs the same first calls in
a fresh process with an empty ``NUMBA_CACHE_DIR`` (a temporary folder, so the project's own
cache is not touched), then again in a second process that loads that cache:

    .venv/bin/python benchmarks/bench_compile.py

Each line is one stage's first call: the inference map, the plain search, the pair depths and
bound tables, the bounded search, and one fit of each compiled perception module (FCM, GCS,
Leader).
"""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
import time

STAGES = r"""
import time
import warnings
warnings.simplefilter("ignore")
t0 = time.perf_counter()
import numpy as np
from bench_localisation import recipe
from lostmetric.inference_map import build_inference_map
from lostmetric.localisation import area_band, explore_paths
from lostmetric.metric import LostCriteria
from lostmetric.perception import FuzzyCMeans, GrowingCellStructures, Leader
last = time.perf_counter()
print(f"import: {last - t0:.1f} s", flush=True)
def lap(name):
    global last
    now = time.perf_counter()
    print(f"{name}: {now - last:.1f} s", flush=True)
    last = now
imap = build_inference_map(*recipe(2000, 0.3))
lap("inference map (2,000 locations)")
graph, band = imap.graph, area_band(LostCriteria())
starts = range(0, graph.n_areas, 7)
explore_paths(graph, starts, band=band, bound=False)
lap("plain search")
explore_paths(graph, starts, band=band, quick_states=0)
lap("pair depths, bound tables and bounded search")
x = np.random.default_rng(0).normal(size=(300, 128)).astype(np.float32)
for module in (
    FuzzyCMeans(n_classes=5, random_state=0),
    GrowingCellStructures(n_classes=5, random_state=0),
    Leader(n_classes=5, random_state=0),
):
    module.fit(x)
    lap(f"{type(module).__name__} fit")
print(f"total: {time.perf_counter() - t0:.1f} s", flush=True)
"""


def main() -> None:
    here = os.path.dirname(os.path.abspath(__file__))
    with tempfile.TemporaryDirectory(prefix="lm-numba-") as cache:
        path = os.pathsep.join(p for p in (here, os.environ.get("PYTHONPATH")) if p)
        env = {**os.environ, "NUMBA_CACHE_DIR": cache, "PYTHONPATH": path}
        for label in ("cold (empty numba cache)", "warm (the cache just written)"):
            print(f"# {label}", flush=True)
            t = time.perf_counter()
            subprocess.run([sys.executable, "-c", STAGES], env=env, check=True)
            print(f"process: {time.perf_counter() - t:.1f} s", flush=True)


if __name__ == "__main__":
    main()
