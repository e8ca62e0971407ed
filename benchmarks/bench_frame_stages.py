"""Benchmark: the per-frame stages of a simulated run, each against its plain formula.

Three stages of every kept frame have a faster form that gives the same bytes:

- the Gaussian noise fault: ``clip(frame + roll(noise), 0, 255)`` (a rolled copy, an int16 sum
  and a clip) against four saturating OpenCV adds and subtractions on the unrolled blocks;
- the remap into the annulus image: the whole 384 x 284 image against the window of pixels that
  see the cube faces;
- the signature channels: masked NumPy ufuncs, ``np.degrees`` and ``np.hypot`` against the same
  float32 operations unmasked, with ``hypot`` in float64.

Frames are rendered by a short run of the default lab (``--minutes``), so the pixels are the
dataset's own. Each stage is timed on one OpenCV thread, best of ``--repeats``, in this one run,
and the outputs are compared bit for bit.

Run: ``.venv/bin/python benchmarks/bench_frame_stages.py [--minutes 1] [--repeats 5]``.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import cv2
import numpy as np

from lostmetric.signatures import SignatureConfig, _channels, _lookup
from lostmetric.sources.sim.camera import cube_lookup
from lostmetric.sources.sim.faults import _add_rolled, split_noise
from lostmetric.sources.sim.scene import load_scene
from lostmetric.sources.sim.simulate import LabSimulator, SimConfig, iter_run_specs

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from references import plain_channels, plain_noise  # noqa: E402


def best_ms(fn, n_frames: int, repeats: int) -> float:
    """Best of ``repeats`` runs of ``fn`` in CPU milliseconds per frame."""
    times = []
    for _ in range(repeats):
        t = time.process_time()
        fn()
        times.append((time.process_time() - t) / n_frames * 1e3)
    return min(times)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--minutes", type=float, default=1.0)
    ap.add_argument("--repeats", type=int, default=5)
    args = ap.parse_args()
    cv2.setNumThreads(1)
    cfg = SimConfig()
    scene = load_scene("essex-lab")
    _, _, start, seed = next(iter(iter_run_specs(scene, 0, 1.0, 1.0, 0)))
    with LabSimulator(scene, start, seed, cfg) as sim:
        stacks = []
        for _ in range(int(args.minutes * 60 * cfg.frame_rate)):
            stacks.append(sim.camera.render_faces(sim.data).copy())
            sim.run(1)
        camera = sim.camera
        full_maps = cube_lookup(cfg.image, camera.faces, camera.face_size)
        frames = np.stack([camera.remap(s) for s in stacks])
    n = len(frames)
    rows = []

    def stage(name: str, plain, now, frames_timed: int, same: bool) -> None:
        rows.append((name, *(best_ms(f, frames_timed, args.repeats) for f in (plain, now)), same))

    # The remap.
    out = np.empty_like(frames[0])

    def remap_whole():
        for s in stacks:
            cv2.remap(s, *full_maps, cv2.INTER_LINEAR, dst=out, borderMode=cv2.BORDER_CONSTANT)

    def remap_window():
        for s in stacks:
            camera.remap(s, out)

    same = all(
        np.array_equal(camera.remap(s), cv2.remap(s, *full_maps, cv2.INTER_LINEAR, borderMode=0))
        for s in stacks[:20]
    )
    stage("remap", remap_whole, remap_window, n, same)

    # The Gaussian noise fault.
    rng = np.random.default_rng(0)
    noise = np.round(rng.normal(0.0, cfg.faults.gaussian_sigma, frames.shape[1:])).astype(np.int16)
    parts = split_noise(noise)
    shifts = rng.integers(0, frames.shape[1:3], (n, 2))
    work = frames.copy()

    def noise_plain():
        for f, (dy, dx) in zip(work, shifts, strict=True):
            plain_noise(f, noise, dy, dx)

    def noise_blocks():
        for f, (dy, dx) in zip(work, shifts, strict=True):
            _add_rolled(f, parts, int(dy), int(dx))

    a, b = frames[:20].copy(), frames[:20].copy()
    for i in range(20):
        plain_noise(a[i], noise, *shifts[i])
        _add_rolled(b[i], parts, int(shifts[i, 0]), int(shifts[i, 1]))
    stage("noise fault", noise_plain, noise_blocks, n, np.array_equal(a, b))

    # The signature channels, on the annulus pixels of 8 frames at a time.
    scfg: SignatureConfig = cfg.signature_config()
    lk = _lookup(scfg, *frames.shape[1:3])
    chunks = []
    for i in range(0, n - 7, 8):
        px = np.stack([f[lk.rows, lk.cols].reshape(-1, 3)[lk.index] for f in frames[i : i + 8]])
        chunks.append(np.ascontiguousarray(px.reshape(-1, 3).T).astype(np.float32))
    vals = np.empty((8, chunks[0].shape[1]), dtype=np.float32)

    def channels_plain():
        for c in chunks:
            plain_channels(c)

    def channels_now():
        for c in chunks:
            vals[:3] = c
            _channels(vals)

    vals[:3] = chunks[0]
    _channels(vals)
    same = np.array_equal(vals.view(np.uint32), plain_channels(chunks[0]).view(np.uint32))
    stage("signature channels", channels_plain, channels_now, 8 * len(chunks), same)

    print(
        f"{n} frames of the default lab, one OpenCV thread, CPU ms a frame (best of {args.repeats})"
    )
    print(f"{'stage':<20} {'plain':>8} {'now':>8} {'ratio':>6}  same bytes")
    for name, plain, now, same in rows:
        print(f"{name:<20} {plain:8.3f} {now:8.3f} {plain / now:6.2f}  {same}")
    total_plain = sum(r[1] for r in rows)
    total_now = sum(r[2] for r in rows)
    print(f"{'all three':<20} {total_plain:8.3f} {total_now:8.3f} {total_plain / total_now:6.2f}")


if __name__ == "__main__":
    main()
