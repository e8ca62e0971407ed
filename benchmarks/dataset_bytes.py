"""Print SHA-256 digests of a short simulated dataset, stage by stage, to compare two machines.

The default dataset is made on each machine and not downloaded, so two machines agree on Table 2
only if they simulate the same bytes. This makes a short `essex-lab` dataset (seed 0) with its
frames and prints one digest per stage: poses (MuJoCo's physics and the odometry model), frames
(the rendering and the image faults), each signature type (OpenCV's filters and colour
conversions, the sector means, the alignment), then the dataset fingerprint. The first stage
whose digest differs between two machines is where they part.

Usage::

    .venv/bin/python benchmarks/dataset_bytes.py [--train-minutes 0.5] [--test-minutes 0.25]

The printed digests of one machine are in docs/benchmark.md ("Seeds that do not hash the data").
"""

from __future__ import annotations

import argparse
import hashlib
import platform
import tempfile
from importlib import metadata
from pathlib import Path

import numpy as np


def array_digest(arrays: list[np.ndarray]) -> str:
    """SHA-256 (first 16 hex digits) of arrays' dtypes, shapes and bytes, in order."""
    h = hashlib.sha256()
    for a in arrays:
        a = np.ascontiguousarray(a)
        h.update(f"{a.dtype.str}{a.shape}".encode())
        h.update(a.tobytes())
    return h.hexdigest()[:16]


def cpu_model() -> str:
    """The CPU's model name from /proc/cpuinfo, or the platform's processor string."""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--train-minutes", type=float, default=0.5)
    ap.add_argument("--test-minutes", type=float, default=0.25)
    args = ap.parse_args()
    from lostmetric.benchmark.datasets import fingerprint
    from lostmetric.sources.run import Dataset
    from lostmetric.sources.sim.simulate import make_dataset

    print(f"machine: {cpu_model()}, {platform.machine()}, Python {platform.python_version()}")
    names = ("numpy", "opencv-python-headless", "mujoco")
    print(", ".join(f"{n} {metadata.version(n)}" for n in names))
    with tempfile.TemporaryDirectory() as tmp:
        out = make_dataset(
            "essex-lab",
            Path(tmp) / "ds",
            seed=0,
            train_minutes=args.train_minutes,
            test_minutes=args.test_minutes,
            test_runs=1,
            save_frames=True,
            progress=False,
            n_jobs=1,
        )
        ds = Dataset.load(out, frames=True)
        for run in ds.runs:
            print(f"{run.name}: {len(run)} frames")
            poses = [np.asarray(run.truth), np.asarray(run.odom)]
            print(f"  poses       {array_digest(poses)}")
            print(f"  frames      {array_digest([run.frames])}")
            for kind in sorted(run.signatures):
                print(f"  {kind:<11} {array_digest([run.signatures[kind]])}")
        print(f"fingerprint {fingerprint(out)[:16]}")


if __name__ == "__main__":
    main()
