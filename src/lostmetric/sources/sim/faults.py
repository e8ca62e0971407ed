"""The paper's image faults: Gaussian noise, salt-and-pepper, dropped frames, interference bands.

Each fault has its own rate (the probability that it strikes a frame) and its own seed, so that
switching one fault on or off does not change where the others strike.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from lostmetric.errors import InputError


@dataclass(frozen=True)
class FaultConfig:
    """Rates, strengths and seeds of the image faults (rates are per-frame probabilities).

    Parameters
    ----------
    gaussian_rate, gaussian_sigma, gaussian_seed
        Frames with additive Gaussian noise, its standard deviation in 8-bit grey levels.
    salt_pepper_rate, salt_pepper_amount, salt_pepper_seed
        Frames with salt-and-pepper noise and the fraction of their pixels set to 0 or 255.
    drop_rate, drop_seed
        Frames the frame grabber loses (no frame, no pose, no signature).
    band_rate, band_strength, band_seed
        Frames crossed by one to three horizontal interference bands (a striped colour cast of
        up to ``band_strength`` grey levels, 3 to 16 rows high).
    """

    gaussian_rate: float = 1.0
    gaussian_sigma: float = 6.0
    gaussian_seed: int = 1
    salt_pepper_rate: float = 0.3
    salt_pepper_amount: float = 0.004
    salt_pepper_seed: int = 2
    drop_rate: float = 0.11
    drop_seed: int = 3
    band_rate: float = 0.05
    band_strength: float = 90.0
    band_seed: int = 4

    def __post_init__(self) -> None:
        for name in (
            "gaussian_rate",
            "salt_pepper_rate",
            "drop_rate",
            "band_rate",
            "salt_pepper_amount",
        ):
            value = getattr(self, name)
            if not 0.0 <= value <= 1.0:
                raise InputError(f"fault {name} must lie in 0..1, got {value}")
        for name in ("gaussian_sigma", "band_strength"):
            if getattr(self, name) < 0:
                raise InputError(f"fault {name} must not be negative")

    @classmethod
    def off(cls) -> FaultConfig:
        """No faults at all."""
        return cls(0.0, 0.0, 1, 0.0, 0.0, 2, 0.0, 3, 0.0, 0.0, 4)


def _add_rolled(frame: np.ndarray, noise: np.ndarray, dy: int, dx: int) -> None:
    """``frame = clip(frame + roll(noise, (dy, dx)), 0, 255)`` in place, without the rolled copy.

    ``noise`` is (2, H, W, C) uint8: its positive part and then its negative part, clipped to
    255 (which does not change the clipped sum). Each element has one of them zero, so a
    saturating add of the first and a saturating subtraction of the second is the clipped sum.
    The roll moves four blocks; each is added to its block of ``frame``.
    """
    h, w = noise.shape[1:3]
    for rows, from_rows in ((slice(0, dy), slice(h - dy, h)), (slice(dy, h), slice(0, h - dy))):
        for cols, from_cols in (
            (slice(0, dx), slice(w - dx, w)),
            (slice(dx, w), slice(0, w - dx)),
        ):
            block = frame[rows, cols]
            if block.size:
                cv2.add(block, noise[0, from_rows, from_cols], dst=block)
                cv2.subtract(block, noise[1, from_rows, from_cols], dst=block)


def split_noise(noise: np.ndarray) -> np.ndarray:
    """Integer ``noise`` as the (2, ...) uint8 positive and negative parts `_add_rolled` takes."""
    return np.stack([np.clip(noise, 0, 255), np.clip(-noise, 0, 255)]).astype(np.uint8)


class FaultInjector:
    """Applies a `FaultConfig` to a stream of frames, deterministically for a run seed.

    Parameters
    ----------
    config : FaultConfig
    run_seed : int
        Seed of the run; each fault's generator is seeded by (its own seed, run seed).
    """

    _POOL = 16

    def __init__(self, config: FaultConfig, run_seed: int = 0):
        self.config = config
        self.run_seed = run_seed
        c = config
        self._g = np.random.default_rng([c.gaussian_seed, run_seed, 11])
        self._s = np.random.default_rng([c.salt_pepper_seed, run_seed, 12])
        self._d = np.random.default_rng([c.drop_seed, run_seed, 13])
        self._b = np.random.default_rng([c.band_seed, run_seed, 14])
        self._pool: np.ndarray | None = None

    def dropped(self) -> bool:
        """Draw whether the next frame is dropped (call once per frame, before `apply`)."""
        return bool(self._d.random() < self.config.drop_rate)

    def apply(self, frame: np.ndarray) -> np.ndarray:
        """Apply the faults to one uint8 (H, W, 3) frame in place and return it."""
        if frame.dtype != np.uint8 or frame.ndim != 3 or frame.shape[2] != 3:
            raise InputError(
                f"faults apply to uint8 (H, W, 3) frames, got {frame.dtype} {frame.shape}"
            )
        if not frame.flags.c_contiguous:  # OpenCV writes in place only into a plain layout
            work = np.ascontiguousarray(frame)
            frame[...] = self.apply(work)
            return frame
        c = self.config
        h, w, _ = frame.shape
        if self._g.random() < c.gaussian_rate and c.gaussian_sigma > 0:
            if self._pool is None or self._pool.shape[2:] != frame.shape:
                # A pool of noise fields, rolled by a random offset per frame: cheap and seeded.
                pool = self._g.normal(0.0, c.gaussian_sigma, (self._POOL, *frame.shape))
                self._pool = split_noise(np.round(pool).astype(np.int16)).swapaxes(0, 1)
            k, dy, dx = self._g.integers(0, (self._POOL, h, w))
            _add_rolled(frame, self._pool[k], int(dy), int(dx))
        if self._s.random() < c.salt_pepper_rate and c.salt_pepper_amount > 0:
            n = self._s.binomial(h * w, c.salt_pepper_amount)
            idx = self._s.integers(0, h * w, n)
            flat = frame.reshape(-1, 3)
            flat[idx] = np.where(self._s.random(n) < 0.5, 0, 255)[:, None].astype(np.uint8)
        if self._b.random() < c.band_rate and c.band_strength > 0:
            for _ in range(int(self._b.integers(1, 4))):
                height = int(self._b.integers(3, 17))
                top = int(self._b.integers(0, max(1, h - height)))
                colour = self._b.uniform(-1.0, 1.0, 3) * c.band_strength
                period = self._b.uniform(4.0, 24.0)
                stripes = 0.5 + 0.5 * np.sin(
                    2 * np.pi * np.arange(w) / period + self._b.uniform(0, 6.3)
                )
                cast = stripes[:, None] * colour[None, :]
                band = frame[top : top + height].astype(np.float32) + cast[None]
                frame[top : top + height] = np.clip(band, 0, 255).astype(np.uint8)
        return frame
