"""Measure how fast ``lostmetric bench`` and its local workers stop on SIGTERM, Ctrl-C and SIGKILL.

For each signal: start ``lostmetric bench --jobs 2`` on a small synthetic dataset with a module
that sleeps in ``fit`` (so the workers are busy), wait until the workers run, send the signal, and
print the exit status, the first stderr line, the seconds until the main process exited and until
every child process (workers and resource trackers) was gone.

Usage::

    .venv/bin/python benchmarks/bench_signals.py [--repeat 3]

Needs ``psutil``. Timings depend on the machine's load; the script prints the load average.
"""

from __future__ import annotations

import argparse
import os
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

TESTS = Path(__file__).resolve().parents[1] / "tests"


def one(sig: signal.Signals, work: Path, data: Path, k: int) -> dict:
    import psutil

    env = {
        **os.environ,
        "PYTHONPATH": os.pathsep.join([str(TESTS), os.environ.get("PYTHONPATH", "")]),
    }
    cmd = [sys.executable, "-m", "lostmetric", "bench", str(data), "--n-grid", "2,3,4,5,6,7,8,9"]
    cmd += ["--seeds", "1", "--jobs", "2", "--no-progress", "--signatures", "hue", "--modules"]
    cmd += ["bench_helpers:SlowKMeans", "--params", 'bench_helpers:SlowKMeans={"delay": 1.0}']
    cmd += ["--store", str(work / f"{sig.name}-{k}.sqlite")]
    err = (work / f"{sig.name}-{k}.err").open("w")
    proc = subprocess.Popen(cmd, env=env, stderr=err)
    me = psutil.Process(proc.pid)
    deadline = time.time() + 120
    while time.time() < deadline:
        kids = me.children(recursive=True)
        if sum("loky" in " ".join(c.cmdline()) for c in kids) >= 2:
            break
        time.sleep(0.1)
    time.sleep(1.5)
    kids = me.children(recursive=True)
    t0 = time.perf_counter()
    proc.send_signal(sig)
    code = proc.wait()
    t_main = time.perf_counter() - t0
    _, alive = psutil.wait_procs(kids, timeout=400)
    t_all = time.perf_counter() - t0
    err.close()
    first = (work / f"{sig.name}-{k}.err").read_text().strip().splitlines()[:1]
    return {"code": code, "line": first[0] if first else "", "main": t_main, "all": t_all,
            "left": len(alive)}  # fmt: skip


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()
    sys.path.insert(0, str(TESTS))
    from bench_helpers import make_dataset

    print(f"load average before: {os.getloadavg()[0]:.2f}, {os.cpu_count()} cores")
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        data = make_dataset(work / "ds")
        for sig in (signal.SIGTERM, signal.SIGINT, signal.SIGKILL):
            runs = [one(sig, work, data, k) for k in range(args.repeat)]
            worst_main = max(r["main"] for r in runs)
            worst_all = max(r["all"] for r in runs)
            print(
                f"{sig.name:8s} exit {sorted({r['code'] for r in runs})} "
                f"main gone <= {worst_main:.2f} s, all workers gone <= {worst_all:.2f} s, "
                f"left {sum(r['left'] for r in runs)}"
                + (f"; stderr: {runs[0]['line']!r}" if sig != signal.SIGKILL else "")
            )
    print(f"load average after: {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
