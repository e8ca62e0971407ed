"""Plain reference formulas that tests and benchmarks compare the fast code with, bit for bit.

Importable as ``references`` (pytest puts this folder on ``sys.path``; the benchmarks add it).
"""

from __future__ import annotations

import numpy as np


def plain_noise(frame: np.ndarray, noise: np.ndarray, dy: int, dx: int) -> None:
    """``frame = clip(frame + roll(noise, (dy, dx)), 0, 255)`` in place (int16 ``noise``)."""
    rolled = np.roll(noise, (dy, dx), axis=(0, 1))
    np.clip(frame + rolled, 0, 255, out=rolled)
    frame[...] = rolled


def plain_channels(f: np.ndarray) -> np.ndarray:
    """The channel formula as first written, with masked ufuncs, ``np.degrees`` and ``np.hypot``."""
    r, g, b = f
    out = np.empty((8, f.shape[1]), dtype=np.float32)
    total = r + g + b
    tmp = np.minimum(np.minimum(r, g), b) * -3.0
    np.divide(tmp, total, out=tmp, where=total > 0)
    tmp += 1.0
    tmp[total <= 0] = 0.0
    out[0:3], out[3], out[4] = f, tmp, total * np.float32(1.0 / 3.0)
    hx = r * 2.0 - g - b
    hy = (g - b) * np.float32(np.sqrt(3.0))
    deg = np.degrees(np.arctan2(hy, hx))
    deg[deg < 0] += 360.0
    norm = np.hypot(hx, hy)
    np.divide(hx, norm, out=hx, where=norm > 0)
    np.divide(hy, norm, out=hy, where=norm > 0)
    out[5], out[6], out[7] = hx, hy, deg
    return out
