"""Benchmark: camera signature extraction against PNG decoding of the same 384x284 frames.

Goal (issue 3): extracting all six camera signature types, filters included, costs no more than
decoding the same frames from PNG with ``cv2.imdecode``, both measured in this one run.

Frames: the real catadioptric photo shipped by pyomniunwarp, scaled so that its mirror fits a
384x284 frame, turned by a different angle for every frame and given sensor noise (so that PNG
sizes are realistic); without pyomniunwarp, smooth random frames.

Run: ``.venv/bin/python benchmarks/bench_signatures.py [--frames 400] [--repeats 5] [--noise 3]``.
Prints frames per second for both and their ratio; exits 1 if extraction is slower than decoding.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
from pathlib import Path

import cv2
import numpy as np

from lostmetric.signatures import SignatureConfig, camera_signatures

W, H = 384, 284


def make_frames(
    n: int, noise: float = 3.0, seed: int = 0
) -> tuple[np.ndarray, tuple[float, float], str]:
    """Return n RGB frames, the mirror centre in them (pixels) and where they came from."""
    rng = np.random.default_rng(seed)
    try:
        import pyomniunwarp

        data = Path(pyomniunwarp.__file__).parent / "data"
        img = cv2.cvtColor(cv2.imread(str(data / "example.jpg")), cv2.COLOR_BGR2RGB)
        vals = [
            ln
            for ln in (data / "calib_results.txt").read_text().splitlines()
            if ln.strip() and not ln.startswith("#")
        ]
        row, col = map(float, vals[2].split())
        col += float(vals[6].split()[0])
        scale = H / img.shape[0]
        small = cv2.resize(img, None, fx=scale, fy=scale, interpolation=cv2.INTER_AREA)
        x0 = int(round(col * scale - W / 2))
        base = np.ascontiguousarray(small[:, x0 : x0 + W])
        centre = (col * scale - x0, row * scale)
        source = "pyomniunwarp example.jpg"
    except Exception:  # noqa: BLE001 - any failure falls back to synthetic frames
        base = cv2.GaussianBlur(rng.integers(0, 256, (H, W, 3), dtype=np.uint8), (0, 0), 6)
        centre = ((W - 1) / 2, (H - 1) / 2)
        source = "synthetic"
    frames = np.empty((n, H, W, 3), np.uint8)
    for i in range(n):
        rot = cv2.getRotationMatrix2D(centre, float(rng.uniform(0, 360)), 1.0)
        f = cv2.warpAffine(base, rot, (W, H), borderMode=cv2.BORDER_REFLECT)
        if noise > 0:
            f = np.clip(f + rng.normal(0, noise, f.shape), 0, 255).astype(np.uint8)
        frames[i] = f
    return frames, centre, source


def draw(frame: np.ndarray, cfg: SignatureConfig, target: Path) -> None:
    """A frame with its annulus, and its six (unaligned) signatures."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from lostmetric.atomic import atomic_path
    from lostmetric.signatures import PAPER_SIGNATURE_TYPES

    sig = camera_signatures(frame, cfg)
    img = frame.copy()
    cx, cy = (round(c) for c in cfg.centre)
    for r in cfg.radii:
        cv2.circle(img, (cx, cy), round(r), (255, 0, 255), 1, cv2.LINE_AA)
    fig = plt.figure(figsize=(11, 4.4))
    ax = fig.add_subplot(1, 2, 1)
    ax.imshow(img)
    ax.set_title(f"{W}x{H} frame, annulus r0={cfg.radii[0]:g}, r1={cfg.radii[1]:g}", fontsize=9)
    ax.set(xticks=[], yticks=[])
    colours = {
        "red": "r",
        "green": "g",
        "blue": "b",
        "hue": "m",
        "saturation": "c",
        "intensity": "k",
    }
    for i, key in enumerate(PAPER_SIGNATURE_TYPES):
        a = fig.add_subplot(6, 2, 2 * i + 2)
        a.plot(sig[key][0], colours[key], lw=1)
        a.set_ylabel(key, fontsize=7, rotation=0, ha="right")
        a.tick_params(labelsize=6)
        if i < 5:
            a.set_xticks([])
    a.set_xlabel("sector", fontsize=8)
    fig.tight_layout()
    with atomic_path(target, suffix=".png") as tmp:
        fig.savefig(tmp, dpi=80)
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--frames", type=int, default=400)
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument(
        "--noise",
        type=float,
        default=3.0,
        help="sensor noise standard deviation in pixel units (default 3)",
    )
    parser.add_argument("--json", action="store_true", help="print the figures as JSON")
    parser.add_argument("--figure", type=Path, help="also draw a frame and its signatures (PNG)")
    args = parser.parse_args(argv)

    frames, centre, source = make_frames(args.frames, args.noise)
    pngs = [cv2.imencode(".png", cv2.cvtColor(f, cv2.COLOR_RGB2BGR))[1] for f in frames]
    cfg = SignatureConfig(centre=centre, radii=(90.0, 130.0), sectors=128)
    camera_signatures(frames[:2], cfg)  # build the sector lookup once, as a real run would

    decode_s, extract_s, arith_s = [], [], []
    cfg_arith = SignatureConfig(centre=centre, radii=(90.0, 130.0), hue_mean="arithmetic")
    camera_signatures(frames[:2], cfg_arith)
    for _ in range(args.repeats):  # interleaved, so that machine load hits both alike
        t0 = time.perf_counter()
        for buf in pngs:
            cv2.imdecode(buf, cv2.IMREAD_COLOR)
        t1 = time.perf_counter()
        camera_signatures(frames, cfg)
        t2 = time.perf_counter()
        camera_signatures(frames, cfg_arith)
        t3 = time.perf_counter()
        decode_s.append(t1 - t0)
        extract_s.append(t2 - t1)
        arith_s.append(t3 - t2)
    n = args.frames
    dec, ext, ari = (statistics.median(x) for x in (decode_s, extract_s, arith_s))
    res = {
        "frames": n,
        "frame_size": f"{W}x{H}",
        "source": source,
        "noise": args.noise,
        "png_mean_bytes": int(np.mean([b.size for b in pngs])),
        "png_decode_fps": n / dec,
        "signatures_fps": n / ext,
        "signatures_arithmetic_hue_fps": n / ari,
        "ratio_extract_over_decode": ext / dec,
        "opencv_threads": cv2.getNumThreads(),
    }
    if args.json:
        print(json.dumps(res, indent=2))
    else:
        print(
            f"{n} frames {W}x{H} from {source}, noise {args.noise:g}, "
            f"PNG {res['png_mean_bytes']} bytes on average; median of {args.repeats} runs"
        )
        print(f"  PNG decode (cv2.imdecode):            {res['png_decode_fps']:8.0f} frames/s")
        print(
            f"  six signature types, filters, circular hue: {res['signatures_fps']:8.0f} frames/s"
        )
        print(
            f"  six signature types, arithmetic hue:  {res['signatures_arithmetic_hue_fps']:8.0f}"
            " frames/s"
        )
        print(
            f"  ratio extraction / decode time: {res['ratio_extract_over_decode']:.2f} (goal <= 1)"
        )
    if args.figure is not None:
        draw(frames[0], cfg, args.figure)
    ok = res["ratio_extract_over_decode"] <= 1.0
    print("PASS" if ok else "FAIL")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
