"""Where the localisation search's time goes: each kernel helper run twice, against once.

Run: .venv/bin/python benchmarks/profile_twice.py [--helpers base,_step,...] [--maps 128000:0.3,...]

For each helper named (``base``: none), copies the package into a temporary folder with numba's
cache off and ``_explore_kernel.HELPER`` replaced by a function that calls the original twice and
returns the second result (the helpers are deterministic and leave their scratch as they found
it, so the search is the same), then, in a new process on one thread, builds each map of the
scaling recipe (``bench_localisation.recipe``, 2% of locations as starts, seed 0, where-was-i,
default criteria), computes the pair depths and bound tables, and times ``explore_span`` over
all starts (best of 2, CPU seconds). A helper's time added over ``base`` estimates its cost;
helpers that stream memory are overstated (the sums can exceed the whole). ``SRC=DIR`` takes the
package from ``DIR`` instead of this checkout's ``src/lostmetric``.
"""

from __future__ import annotations

import argparse
import os
import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parent
HELPERS = "base,_step,_moves_exceed,_bound_exceeds,_subset,_load,_free_classes"

RUN = r"""
import sys, time
import numpy as np
sys.path.insert(0, sys.argv[1])
from bench_localisation import recipe_search, span_settings
from lostmetric import _explore_kernel as k
from lostmetric.localisation import _bound_arrays, _pair_depths
for spec in sys.argv[2:]:
    size, sigma = spec.split(":")
    imap, starts, graph, order, class_ptr = recipe_search(int(size), float(sigma))
    indptr, indices = imap.graph.csr
    pairs = _pair_depths(indptr, indices, imap.graph.codes, class_ptr, order, 1)
    bound = _bound_arrays(pairs, graph, 1)
    scratch = k.search_scratch(graph, (class_ptr.shape[0] - 1) ** 2)
    settings = span_settings()
    k.explore_span(starts[:2], graph, *settings, pairs, bound, scratch, True)
    best = np.inf
    for _ in range(2):
        t = time.process_time()
        out = k.explore_span(starts, graph, *settings, pairs, bound, scratch, True)
        best = min(best, time.process_time() - t)
    print(f"{spec} {best:.3f} s ({int((out[1] < 0).sum())} exhausted)", flush=True)
"""


def patch(src: Path, folder: Path, helper: str) -> None:
    shutil.copytree(src, folder / "lostmetric", ignore=shutil.ignore_patterns("__pycache__"))
    path = folder / "lostmetric" / "_explore_kernel.py"
    text = path.read_text().replace("cache=True", "cache=False")
    if helper != "base":
        m = re.search(rf"^def {helper}\((.*?)\):", text, re.M | re.S)
        if m is None:
            raise SystemExit(f"profile_twice.py: no helper {helper} in the kernel")
        names = ", ".join(
            a.split("=")[0].strip() for a in m.group(1).replace("\n", " ").split(",") if a.strip()
        )
        text = text.replace(f"def {helper}(", f"def {helper}_once(", 1)
        text += (
            f"\n\n@numba.njit(cache=False)\ndef {helper}({names}):\n"
            f"    {helper}_once({names})\n    return {helper}_once({names})\n"
        )
    path.write_text(text)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--helpers", default=HELPERS)
    ap.add_argument("--maps", default="128000:0.3,256000:0.3,64000:0")
    args = ap.parse_args()
    src = Path(os.environ.get("SRC", HERE.parent / "src" / "lostmetric"))
    print(f"# load average {os.getloadavg()[0]:.2f}", flush=True)
    for helper in args.helpers.split(","):
        with tempfile.TemporaryDirectory() as tmp:
            patch(src, Path(tmp), helper)
            env = dict(os.environ, PYTHONPATH=tmp, NUMBA_NUM_THREADS="1", OMP_NUM_THREADS="1")
            out = subprocess.run(
                [sys.executable, "-c", RUN, str(HERE), *args.maps.split(",")],
                env=env,
                capture_output=True,
                text=True,
            )
        if out.returncode:
            raise SystemExit(f"{helper}: {out.stderr[-2000:]}")
        print(f"{helper}: " + " | ".join(out.stdout.split("\n")[:-1]), flush=True)


if __name__ == "__main__":
    main()
