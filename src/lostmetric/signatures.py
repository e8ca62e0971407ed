"""Perception signatures (paper section 5, Figure 7).

Camera frames are filtered (Gaussian, then median; OpenCV), split into six channels and averaged
over ``n`` sectors of an annulus about the mirror centre (or over column bands of a row range of an
equirectangular panorama). Units of the six camera types:

- ``red``, ``green``, ``blue``, ``intensity``: pixel value units, [0, 255]; I = (R + G + B) / 3;
- ``saturation``: [0, 1], S = 1 - 3 min(R, G, B) / (R + G + B) (0 for black);
- ``hue``: degrees, [0, 360), the HSI hue angle atan2(sqrt(3) (G - B), 2R - G - B).
  By default (``hue_mean="arithmetic"``) a sector's hue is the paper's plain arithmetic mean
  of per-pixel angles (Figure 7; grey pixels count as 0 degrees). With ``hue_mean="circular"``
  it is the circular mean (mean of unit vectors, then its angle; grey pixels, whose hue is
  undefined, contribute nothing; an all-grey sector gets 0).
- ``hue-circular``: always the circular mean, stored beside ``hue`` (not one of the paper's
  six types) so that both readings can be benchmarked from one dataset.

Sector ``k`` of an annulus covers image angles ``[k, k + 1) * 360 / n`` degrees, measured from
the +x (column) axis towards +y (down the rows), for pixels whose centre lies at a distance
``r0 <= r < r1`` from the centre. A panorama's band ``k`` holds columns ``[k W / n, (k+1) W / n)``.

Laser scans give the ``range`` type (metres, `range_signatures`) and the heading-invariant
``range-sorted`` type (metres, `sorted_range_signatures`).
"""

from __future__ import annotations

import dataclasses
import functools
import math
import os
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import cv2
import numpy as np

from lostmetric.errors import InputError, is_finite_real, is_integer

PAPER_SIGNATURE_TYPES = ("red", "green", "blue", "hue", "saturation", "intensity")
"""The paper's six camera signature types (Table 2 columns)."""
STORED_CAMERA_TYPES = PAPER_SIGNATURE_TYPES + ("hue-circular",)
"""What `camera_signatures` returns: the six types and the circular-mean hue."""
LASER_TYPES = ("range", "range-sorted")
DEFAULT_MAX_RANGE = 30.0
"""Maximum range of the laser signatures, metres, for every log unless set: at least 98.6% of
the returns of each of the five shared Carmen logs are nearer (``docs/signatures.md``)."""
MAX_RANGE_LIMITS = (1e-3, 1e6)
"""The maximum ranges accepted, metres: signatures are float32, so a far smaller or larger scale
would underflow to 0 or overflow."""
SIGNATURE_TYPES = STORED_CAMERA_TYPES + LASER_TYPES
"""Every signature type: the stored camera types and the laser types."""
HUE_MEANS = ("circular", "arithmetic")
_SQRT3 = np.float32(np.sqrt(3.0))
_DEGREES = np.float32(180.0) / np.float32(np.pi)


@dataclass(frozen=True)
class SignatureConfig:
    """How camera frames become signatures.

    Parameters
    ----------
    centre : (float, float) or None
        Annulus centre (cx, cy) in pixels (column, row); None means the frame centre
        ((W - 1) / 2, (H - 1) / 2).
    radii : (float, float)
        Inner and outer radius (r0, r1) in pixels, r0 < r1; the paper uses (90, 130).
    sectors : int
        Number of sectors n (the paper's 128).
    gaussian_ksize : int
        Odd Gaussian kernel size in pixels; 0 or 1 turns the Gaussian filter off.
    gaussian_sigma : float
        Gaussian standard deviation in pixels.
    median_ksize : int
        Odd median kernel size in pixels; 0 or 1 turns the median filter off.
    hue_mean : {"circular", "arithmetic"}
        How the ``hue`` type is averaged (see the module docstring); ``hue-circular`` is
        always the circular mean.
    panorama_rows : (int, int) or None
        For equirectangular panoramas: the row range [row0, row1) whose column bands are the
        sectors. When set, ``centre`` and ``radii`` are ignored.
    """

    centre: tuple[float, float] | None = None
    radii: tuple[float, float] = (90.0, 130.0)
    sectors: int = 128
    gaussian_ksize: int = 5
    gaussian_sigma: float = 1.0
    median_ksize: int = 3
    hue_mean: str = "arithmetic"
    panorama_rows: tuple[int, int] | None = None

    def __post_init__(self) -> None:
        def number(value, name, integer=False):
            ok = is_finite_real(value)
            if not ok or (integer and int(value) != value):
                what = "an integer" if integer else "a finite number"
                raise InputError(f"{name} must be {what}, got {value!r:.40}")
            return int(value) if integer else float(value)

        def pair(value, name, integer=False):
            try:
                a, b = value
            except (TypeError, ValueError):
                raise InputError(f"{name} must be a pair of numbers, got {value!r}") from None
            return number(a, name, integer), number(b, name, integer)

        if self.centre is not None:
            object.__setattr__(self, "centre", pair(self.centre, "centre"))
        object.__setattr__(self, "radii", pair(self.radii, "radii"))
        if self.panorama_rows is not None:
            object.__setattr__(
                self, "panorama_rows", pair(self.panorama_rows, "panorama_rows", True)
            )
        object.__setattr__(self, "sectors", number(self.sectors, "sectors", True))
        if self.sectors < 1:
            raise InputError(f"sectors must be a positive integer, got {self.sectors!r}")
        for name in ("gaussian_ksize", "median_ksize"):
            k = number(getattr(self, name), name, True)
            if k < 0 or (k > 1 and k % 2 == 0):
                raise InputError(f"{name} must be 0, 1 or an odd positive integer, got {k!r}")
            object.__setattr__(self, name, k)
        object.__setattr__(self, "gaussian_sigma", number(self.gaussian_sigma, "gaussian_sigma"))
        if self.gaussian_ksize > 1 and not self.gaussian_sigma > 0:
            raise InputError(f"gaussian_sigma must be > 0, got {self.gaussian_sigma!r}")
        if self.hue_mean not in HUE_MEANS:
            raise InputError(f"hue_mean must be one of {HUE_MEANS}, got {self.hue_mean!r}")
        if self.panorama_rows is not None:
            row0, row1 = self.panorama_rows
            if not 0 <= row0 < row1:
                raise InputError(f"panorama rows must satisfy 0 <= row0 < row1, got {row0}, {row1}")
        else:
            r0, r1 = self.radii
            if not 0 <= r0 < r1:
                raise InputError(f"radii must satisfy 0 <= r0 < r1, got {r0}, {r1}")

    def to_dict(self) -> dict:
        """JSON-serialisable parameters (for ``run.json``'s ``signature_params``)."""
        return {
            "centre": None if self.centre is None else [float(c) for c in self.centre],
            "radii": [float(r) for r in self.radii],
            "sectors": int(self.sectors),
            "gaussian_ksize": int(self.gaussian_ksize),
            "gaussian_sigma": float(self.gaussian_sigma),
            "median_ksize": int(self.median_ksize),
            "hue_mean": self.hue_mean,
            "panorama_rows": None if self.panorama_rows is None else list(self.panorama_rows),
        }

    @property
    def margin(self) -> int:
        """Pixels of context the filters need around the sampled region."""
        g = self.gaussian_ksize // 2 if self.gaussian_ksize > 1 else 0
        m = self.median_ksize // 2 if self.median_ksize > 1 else 0
        return g + m


@dataclass(frozen=True)
class _Lookup:
    """Precomputed sampling of one frame shape: a crop and a flat pixel -> sector map."""

    rows: slice
    cols: slice
    index: np.ndarray  # (P,) flat pixel index into the filtered crop, grouped by sector
    sector: np.ndarray  # (P,) sector of each sampled pixel (non-decreasing)
    counts: np.ndarray  # (sectors,) pixels per sector
    starts: np.ndarray  # (sectors,) first position of each sector in ``index``
    inner: tuple[slice, slice]  # the sampled region inside the filtered crop


def _centre(cfg: SignatureConfig, height: int, width: int) -> tuple[float, float]:
    if cfg.centre is None:
        return (width - 1) / 2.0, (height - 1) / 2.0
    return float(cfg.centre[0]), float(cfg.centre[1])


def check_sampling(cfg: SignatureConfig, height: int, width: int) -> None:
    """Raise the `InputError` that `camera_signatures` would for frames of ``height`` x
    ``width`` pixels: an annulus, or panorama rows, that do not fit the frame."""
    _lookup(cfg, int(height), int(width))


@functools.lru_cache(maxsize=32)
def _lookup(cfg: SignatureConfig, height: int, width: int) -> _Lookup:
    n = cfg.sectors
    if cfg.panorama_rows is not None:
        r0, r1 = cfg.panorama_rows
        if r1 > height:
            raise InputError(f"panorama rows {r0}..{r1} lie outside a frame of {height} rows")
        if width < n:
            raise InputError(f"a frame {width} pixels wide cannot give {n} column bands")
        y0, y1, x0, x1 = r0, r1, 0, width
        ys, xs = np.mgrid[y0:y1, x0:x1]
        sector = (xs * n) // width
    else:
        cx, cy = _centre(cfg, height, width)
        ra, rb = cfg.radii
        if cx - rb < -0.5 or cy - rb < -0.5 or cx + rb > width - 0.5 or cy + rb > height - 0.5:
            raise InputError(
                f"annulus outside the frame: centre ({cx:g}, {cy:g}) with outer radius {rb:g} "
                f"does not fit a {width}x{height} frame"
            )
        y0, y1 = max(0, int(np.floor(cy - rb))), min(height, int(np.ceil(cy + rb)) + 1)
        x0, x1 = max(0, int(np.floor(cx - rb))), min(width, int(np.ceil(cx + rb)) + 1)
        ys, xs = np.mgrid[y0:y1, x0:x1]
        dx, dy = xs - cx, ys - cy
        r = np.hypot(dx, dy)
        inside = (r >= ra) & (r < rb)
        ang = np.mod(np.arctan2(dy, dx), 2 * np.pi)
        sector = np.minimum((ang * (n / (2 * np.pi))).astype(np.int64), n - 1)
        ys, xs, sector = ys[inside], xs[inside], sector[inside]
    ys, xs, sector = ys.ravel(), xs.ravel(), sector.ravel()
    counts = np.bincount(sector, minlength=n)
    if (counts == 0).any():
        raise InputError(
            f"{int((counts == 0).sum())} of {n} sectors hold no pixel: widen the annulus "
            "or use fewer sectors"
        )
    m = cfg.margin
    cy0, cy1 = max(0, y0 - m), min(height, y1 + m)
    cx0, cx1 = max(0, x0 - m), min(width, x1 + m)
    crop_w = cx1 - cx0
    index = (ys - cy0) * crop_w + (xs - cx0)
    order = np.lexsort((index, sector))
    return _Lookup(
        rows=slice(cy0, cy1),
        cols=slice(cx0, cx1),
        index=index[order].astype(np.intp),
        sector=sector[order].astype(np.intp),
        counts=counts.astype(np.float64),
        starts=np.concatenate([[0], np.cumsum(counts)[:-1]]).astype(np.intp),
        inner=(slice(y0 - cy0, y1 - cy0), slice(x0 - cx0, x1 - cx0)),
    )


def annulus_mask(shape: tuple[int, int], cfg: SignatureConfig) -> np.ndarray:
    """Sector index of every pixel of a ``shape`` (H, W) frame, -1 outside the sampled region."""
    h, w = shape
    lk = _lookup(cfg, h, w)
    out = np.full((h, w), -1, dtype=np.int32)
    crop = out[lk.rows, lk.cols].reshape(-1)
    crop[lk.index] = lk.sector
    out[lk.rows, lk.cols] = crop.reshape(lk.rows.stop - lk.rows.start, -1)
    return out


def _filter(crop: np.ndarray, cfg: SignatureConfig) -> np.ndarray:
    if cfg.gaussian_ksize > 1:
        k = int(cfg.gaussian_ksize)
        crop = cv2.GaussianBlur(crop, (k, k), cfg.gaussian_sigma)
    if cfg.median_ksize > 1:
        crop = cv2.medianBlur(crop, int(cfg.median_ksize))
    return crop


def _channels(out: np.ndarray) -> None:
    """Per-pixel channel values into ``out`` (8, N) float32, whose rows 0-2 hold R, G, B.

    Rows of ``out``: R, G, B, S, I, cos H, sin H, H in degrees. Each step is the plain
    formula's float32 operation, written without masked ufuncs (slow in NumPy) and with
    ``hypot`` taken in float64 (`_hypot`); `tests/test_signatures.py` checks every 8-bit colour
    against the plain formula bit for bit.
    """
    r, g, b = out[0], out[1], out[2]
    total, tmp = out[4], out[3]
    np.add(r, g, out=total)
    total += b
    np.minimum(r, g, out=tmp)
    np.minimum(tmp, b, out=tmp)
    tmp *= -3.0
    black = total <= 0
    with np.errstate(divide="ignore", invalid="ignore"):
        np.divide(tmp, total, out=tmp)
    tmp += 1.0
    tmp[black] = 0.0
    total *= np.float32(1.0 / 3.0)
    hx, hy, deg = out[5], out[6], out[7]
    np.multiply(r, 2.0, out=hx)
    hx -= g
    hx -= b
    np.subtract(g, b, out=hy)
    hy *= _SQRT3
    np.arctan2(hy, hx, out=deg)
    deg *= _DEGREES  # what np.degrees does in float32
    deg += (deg < 0) * np.float32(360.0)  # never -0 here, so + 0.0 changes nothing
    norm = _hypot(hx, hy)
    norm += norm == 0  # hx = hy = 0 there: 0 / 1 leaves them 0
    np.divide(hx, norm, out=hx)
    np.divide(hy, norm, out=hy)


def _hypot(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """``np.hypot`` of finite float32 ``x`` and ``y`` as glibc's ``hypotf`` computes it.

    That is the float64 square root of the float64 sum of squares (exact for float32 values),
    rounded to float32. NumPy calls ``hypotf`` element by element; this runs vectorised. The
    test of `_channels` finds it equal to ``np.hypot`` for every input the signatures can
    produce.
    """
    x64 = x.astype(np.float64)
    y64 = y.astype(np.float64)
    x64 *= x64
    y64 *= y64
    x64 += y64
    np.sqrt(x64, out=x64)
    return x64.astype(np.float32)


def _check_frames(frames: np.ndarray, source: str | None) -> np.ndarray:
    given = np.asarray(frames)
    frames = given[None] if given.ndim == 3 else given
    if frames.ndim != 4 or frames.shape[3] != 3:
        raise InputError(f"frames must be RGB (n, H, W, 3) or (H, W, 3), got {given.shape}", source)
    if frames.dtype != np.uint8:
        raise InputError(f"frames must be uint8, got {frames.dtype}", source)
    return frames


def camera_signatures(
    frames: np.ndarray,
    cfg: SignatureConfig | None = None,
    *,
    source: str | None = None,
    chunk: int = 8,
) -> dict[str, np.ndarray]:
    """Compute the six camera signature types and ``hue-circular`` of RGB frames (not aligned).

    Parameters
    ----------
    frames : ndarray, uint8, shape (n, H, W, 3) or (H, W, 3)
        RGB frames.
    cfg : SignatureConfig, optional
        Sampling and filter parameters; the default is the paper's set-up centred on the frame.
    source : str, optional
        File named in errors.
    chunk : int
        Frames processed at once (at most 8, so that the work stays in the CPU cache).

    Returns
    -------
    dict of str to ndarray, float32, shape (n, sectors)
        One array per type in `STORED_CAMERA_TYPES` (units in the module docstring).
    """
    cfg = SignatureConfig() if cfg is None else cfg
    if not isinstance(cfg, SignatureConfig):
        raise InputError(f"cfg must be a SignatureConfig, got {type(cfg).__name__}")
    if not is_integer(chunk) or chunk < 1:
        raise InputError(f"chunk must be an integer >= 1, got {chunk!r}")
    frames = _check_frames(frames, source)
    n, h, w, _ = frames.shape
    try:
        lk = _lookup(cfg, h, w)
    except InputError as exc:
        raise InputError(exc.what, source=source, where=exc.where) from exc
    s = cfg.sectors
    n_ch = 8
    out = np.empty((n, n_ch, s), dtype=np.float64)
    p = lk.index.size
    chunk = max(1, min(int(chunk), 8))
    px = np.empty((chunk, p, 3), dtype=np.uint8)
    vals = np.empty((n_ch, chunk * p), dtype=np.float32)
    for start in range(0, n, chunk):
        block = frames[start : start + chunk]
        m = block.shape[0]
        for j, frame in enumerate(block):
            crop = _filter(np.ascontiguousarray(frame[lk.rows, lk.cols]), cfg)
            np.take(crop.reshape(-1, 3), lk.index, axis=0, out=px[j])
        np.copyto(vals[:3, : m * p], px[:m].reshape(-1, 3).T)
        _channels(vals[:, : m * p])
        # Pixels are ordered by sector: one reduceat sums every (channel, frame, sector) cell.
        sums = np.add.reduceat(vals[:, : m * p].reshape(n_ch, m, p), lk.starts, axis=2)
        out[start : start + m] = sums.transpose(1, 0, 2)
    out /= lk.counts
    res: dict[str, np.ndarray] = {
        "red": out[:, 0],
        "green": out[:, 1],
        "blue": out[:, 2],
        "saturation": out[:, 3],
        "intensity": out[:, 4],
    }
    circular = np.mod(np.degrees(np.arctan2(out[:, 6], out[:, 5])), 360.0).astype(np.float32)
    circular[circular >= 360.0] = 0.0
    res["hue-circular"] = circular
    res["hue"] = circular if cfg.hue_mean == "circular" else out[:, 7]
    return {k: np.ascontiguousarray(res[k], dtype=np.float32) for k in STORED_CAMERA_TYPES}


def align_signatures(
    signatures: np.ndarray, reference: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Cyclically shift each signature to be nearest, in Euclidean distance, to a reference.

    All shifts are scored at once by FFT circular cross-correlation:
    ``|roll(a, k) - r|^2 = |a|^2 + |r|^2 - 2 corr[k]`` with ``corr[k] = sum_i a[i - k] r[i]``.
    Ties go to the smallest shift.

    Parameters
    ----------
    signatures : ndarray, shape (n, s) or (s,)
        Signatures to align.
    reference : ndarray, shape (s,)
        Reference vector.

    Returns
    -------
    aligned : ndarray, float32, shape (n, s)
        ``aligned[i] = np.roll(signatures[i], shifts[i])``.
    shifts : ndarray, int, shape (n,)
        Shift in sectors, in [0, s).
    """
    a = np.asarray(signatures, dtype=np.float64)
    if a.ndim == 1:
        a = a[None]
    ref = np.asarray(reference, dtype=np.float64)
    if a.ndim != 2 or ref.ndim != 1 or ref.shape[0] != a.shape[1]:
        raise InputError(
            f"signatures (n, s) and reference (s,) do not match: {a.shape} and {ref.shape}"
        )
    s = a.shape[1]
    if a.shape[0] == 0:
        return a.astype(np.float32), np.zeros(0, dtype=np.int64)
    corr = np.fft.irfft(np.conj(np.fft.rfft(a, axis=1)) * np.fft.rfft(ref)[None], n=s, axis=1)
    # Round away FFT noise so that exact ties resolve to the smallest shift.
    scale = max(float(np.abs(corr).max()), 1e-300)
    corr = np.round(corr / scale, 9)
    shifts = np.argmax(corr, axis=1).astype(np.int64)
    idx = (np.arange(s)[None, :] - shifts[:, None]) % s
    aligned = np.take_along_axis(a, idx, axis=1)
    return aligned.astype(np.float32), shifts


@functools.lru_cache(maxsize=16)
def _band_weights(beams: int, sectors: int) -> np.ndarray:
    """(sectors, beams) overlap of beam cells with equal sector bands, in beam units."""
    edges = np.arange(sectors + 1) * (beams / sectors)
    lo = np.maximum(edges[:-1, None], np.arange(beams)[None, :])
    hi = np.minimum(edges[1:, None], np.arange(1, beams + 1)[None, :])
    return np.clip(hi - lo, 0.0, None)


def _laser_readings(
    ranges: np.ndarray, max_range: float, sectors: int, no_return: float | None
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Checked (n, beams) ranges, their returns clipped to ``max_range``, and masks.

    Returns the clipped readings (0 where not a return), the return mask and the no-return mask.
    """
    r = np.asarray(ranges, dtype=np.float64)
    if r.ndim == 1:
        r = r[None]
    if r.ndim != 2 or r.shape[1] == 0:
        raise InputError(f"ranges must have shape (n, beams), got {r.shape}")
    lo, hi = MAX_RANGE_LIMITS
    if not (np.isfinite(max_range) and lo <= max_range <= hi):
        raise InputError(f"max_range must be from {lo:g} to {hi:g} metres, got {max_range!r}")
    if int(sectors) != sectors or sectors < 1:
        raise InputError(f"sectors must be a positive integer, got {sectors!r}")
    limit = max_range if no_return is None else float(no_return)
    with np.errstate(invalid="ignore"):
        missing = np.isposinf(r) | (np.isfinite(r) & (r >= limit))
        hit = np.isfinite(r) & (r > 0) & ~missing
    clean = np.where(hit, np.minimum(np.where(hit, r, 0.0), max_range), 0.0)
    return clean, hit, missing


def range_signatures(
    ranges: np.ndarray, max_range: float, sectors: int = 128, no_return: float | None = None
) -> np.ndarray:
    """Resample laser scans to ``sectors`` equal bands (the ``range`` signature type).

    Each band's value is the mean of the returns it covers, each beam weighted by its overlap
    with the band (so any beam count works, more or fewer beams than sectors). Readings that are
    NaN or ``<= 0`` are invalid and no-returns (``+inf``, and readings ``>= no_return``) carry no
    range: both are left out of the means. Returns beyond ``max_range`` count as ``max_range``.
    A band with no return at all gets ``max_range`` (nothing seen within the maximum range).

    Parameters
    ----------
    ranges : ndarray, shape (n, beams) or (beams,)
        Ranges in metres, beams in scan order.
    max_range : float
        Maximum range of the signature in metres.
    sectors : int
        Number of bands.
    no_return : float, optional
        Reading (metres) at or above which the laser saw nothing; default ``max_range``.

    Returns
    -------
    ndarray, float32, shape (n, sectors)
        Metres, in (0, max_range].
    """
    clean, hit, _ = _laser_readings(ranges, max_range, sectors, no_return)
    wts = _band_weights(clean.shape[1], int(sectors))
    num = clean @ wts.T
    den = hit.astype(np.float64) @ wts.T
    with np.errstate(divide="ignore", invalid="ignore"):
        out = np.where(den > 0, num / den, max_range)
    return out.astype(np.float32)


def sorted_range_signatures(
    ranges: np.ndarray, max_range: float, sectors: int = 128, no_return: float | None = None
) -> np.ndarray:
    """The ``range-sorted`` type: each scan's ranges sorted, as ``sectors`` quantiles (metres).

    Element ``k`` is the ``(k + 0.5) / sectors`` quantile (linear interpolation) of the scan's
    readings, returns clipped to ``max_range`` and no-returns counted as ``max_range``; invalid
    readings (NaN, ``<= 0``) are left out, and a scan with none valid gets ``max_range``. It does
    not depend on the order of the beams, so a place looks the same whatever the robot's
    heading; the Euclidean distance of two such signatures is the 2-Wasserstein distance of their
    range distributions.

    Parameters
    ----------
    ranges, max_range, sectors, no_return
        As in `range_signatures`.

    Returns
    -------
    ndarray, float32, shape (n, sectors)
        Non-decreasing along each row, in (0, max_range].
    """
    clean, hit, missing = _laser_readings(ranges, max_range, sectors, no_return)
    vals = np.where(hit, clean, np.where(missing, max_range, np.nan))
    vals = np.sort(vals, axis=1)  # NaN last
    m = (hit | missing).sum(axis=1)
    pos = (np.arange(sectors) + 0.5)[None, :] / sectors * m[:, None] - 0.5
    pos = np.clip(pos, 0.0, np.maximum(m - 1, 0)[:, None])
    lo = np.floor(pos).astype(np.intp)
    hi = np.minimum(lo + 1, np.maximum(m - 1, 0)[:, None])
    frac = pos - lo
    a = np.take_along_axis(vals, lo, axis=1)
    b = np.take_along_axis(vals, hi, axis=1)
    out = a + (b - a) * frac
    out[m == 0] = max_range
    return out.astype(np.float32)


def laser_params(max_range: float, sectors: int, no_return: float | None) -> dict:
    """A laser run's ``signature_params``: how `laser_signatures` made both its types.

    ``max_range`` in metres; ``no_return`` the range (metres) that meant no return, or None.
    """
    return {"max_range": float(max_range), "sectors": int(sectors), "no_return": no_return}


SIGNATURE_PARAM_KEYS = {
    "camera": tuple(f.name for f in dataclasses.fields(SignatureConfig)),
    "laser": ("max_range", "sectors", "no_return"),
}
"""The keys of ``run.json``'s ``signature_params`` by run kind.

``signature_params`` holds the flat parameters of the one way a run's signatures were made:
``SignatureConfig.to_dict()`` for a camera run, `laser_params` for a laser run, or ``{}`` when
they were not made by lostmetric. `check_signature_params` checks that shape."""


def _number(value: Any) -> bool:
    if isinstance(value, bool) or not isinstance(value, int | float):
        return False
    try:
        return math.isfinite(float(value))
    except OverflowError:
        return False


def check_signature_params(params: Any, kind: str, source: str | os.PathLike | None = None) -> dict:
    """``params`` if it is the ``signature_params`` of a run of ``kind``; else `InputError`.

    Parameters
    ----------
    params : object
        A camera run's ``SignatureConfig.to_dict()``, a laser run's `laser_params` (``max_range``
        metres > 0, ``sectors`` a positive integer, ``no_return`` metres or None), or ``{}``.
    kind : {"camera", "laser"}
        The run's sensor kind.
    source : path-like, optional
        What errors name (the ``run.json`` read).

    Raises
    ------
    InputError
        Naming ``source`` for another shape, among them the per-signature-type objects
        (``{"camera": {...}}``, ``{"range": {...}, "range-sorted": {...}}``) of earlier versions.
    """
    if not isinstance(params, dict):
        raise InputError(f"signature_params must be an object, got {type(params).__name__}", source)
    if not params:
        return params
    keys = SIGNATURE_PARAM_KEYS.get(kind)
    if keys is None:
        raise InputError(
            f"run kind must be one of {tuple(SIGNATURE_PARAM_KEYS)}, got {kind!r}", source
        )
    if set(params) <= set(SIGNATURE_TYPES) | {"camera"}:
        raise InputError(
            f"signature_params holds one object per signature type ({', '.join(params)}), the "
            "shape of earlier lostmetric versions; it is now the flat parameters of how the "
            "signatures were made: remake the run or dataset (lostmetric signatures, "
            "lostmetric dataset, or delete the cached dataset)",
            source,
        )
    missing = [k for k in keys if k not in params]
    extra = [k for k in params if k not in keys]
    if missing or extra:
        parts = ([f"missing {', '.join(missing)}"] if missing else []) + (
            [f"unexpected {', '.join(map(str, extra))}"] if extra else []
        )
        raise InputError(
            f"signature_params of a {kind} run must hold {', '.join(keys)}: {'; '.join(parts)}",
            source,
        )
    if kind == "camera":
        try:
            SignatureConfig(**params)
        except InputError as exc:
            raise InputError(f"signature_params: {exc.what}", source) from None
        except (TypeError, ValueError, OverflowError) as exc:
            raise InputError(f"signature_params: {exc}", source) from None
        return params
    max_range, sectors, no_return = (params[k] for k in keys)
    if not _number(max_range) or max_range <= 0:
        raise InputError(
            f"signature_params max_range must be > 0 metres, got {max_range!r}", source
        )
    if isinstance(sectors, bool) or not isinstance(sectors, int) or sectors < 1:
        raise InputError(
            f"signature_params sectors must be a positive integer, got {sectors!r}", source
        )
    if no_return is not None and not _number(no_return):
        raise InputError(
            f"signature_params no_return must be a number of metres or null, got {no_return!r}",
            source,
        )
    return params


def laser_signatures(
    ranges: np.ndarray,
    max_range: float,
    sectors: int = 128,
    no_return: float | None = None,
    source: str | os.PathLike | None = None,
) -> dict[str, np.ndarray]:
    """Both laser signature types, ``range`` and ``range-sorted`` (see their functions).

    Scans with no finite positive reading at all raise `InputError` naming ``source``.
    """
    if not (np.isfinite(ranges) & (ranges > 0)).any():
        raise InputError("no laser reading is a finite positive range", source)
    return {
        "range": range_signatures(ranges, max_range, sectors, no_return),
        "range-sorted": sorted_range_signatures(ranges, max_range, sectors, no_return),
    }


def sign_run(
    run,
    cfg: SignatureConfig | None = None,
    max_range: float | None = None,
    progress=None,
    source: str | None = None,
):
    """A copy of a run with the signatures of its kind computed from its frames or scans.

    Parameters
    ----------
    run : lostmetric.sources.run.Run
        A camera run with frames, or a laser run with scans.
    cfg : SignatureConfig, optional
        Camera sampling; for laser runs only ``cfg.sectors`` is used.
    max_range : float, optional
        Laser: maximum range in metres; default the run's own, else `DEFAULT_MAX_RANGE`.
    progress : callable, optional
        Called with the number of frames done after each block.
    source : str, optional
        What errors name; default the run's source file name.
    """
    cfg = SignatureConfig() if cfg is None else cfg
    source = source or str(run.meta.get("source", {}).get("path", run.name))
    if run.kind == "laser":
        if run.scans is None:
            raise InputError(f"laser run {run.name!r} has no scans", source)
        params = run.meta.get("signature_params") or {}
        mr = max_range or params.get("max_range") or DEFAULT_MAX_RANGE
        nr = params.get("no_return")
        sigs = laser_signatures(run.scans, mr, cfg.sectors, no_return=nr, source=source)
        return run.with_signatures(sigs, laser_params(mr, cfg.sectors, nr))
    if run.frames is None or len(run.frames) == 0:
        raise InputError(
            f"camera run {run.name!r} has no frames to compute signatures from (a dataset "
            "keeps them only when made by simulate --save-frames: make it anew from its "
            "recording instead)",
            source,
        )
    parts: list[dict[str, np.ndarray]] = []
    step = 64
    for i in range(0, len(run), step):
        parts.append(camera_signatures(run.frames[i : i + step], cfg, source=source))
        if progress is not None:
            progress(len(parts[-1]["red"]))
    sigs = {k: np.concatenate([p[k] for p in parts]) for k in parts[0]}
    return run.with_signatures(sigs, cfg.to_dict())


def run_signatures(
    run: Any,
    types: Sequence[str] | None = None,
    cfg: SignatureConfig | None = None,
    max_range: float | None = None,
    progress: Callable[[int], object] | None = None,
    source: str | None = None,
) -> dict[str, np.ndarray]:
    """The signatures of a run, by type, as `sign_run` computes them (blocks, laser range).

    Parameters
    ----------
    run : lostmetric.sources.run.Run
        A camera run with frames, or a laser run with scans.
    types : sequence of str, optional
        The types to return; default every type of the run's kind (`STORED_CAMERA_TYPES` or
        `LASER_TYPES`).
    cfg : SignatureConfig, optional
        Camera sampling; for laser runs only ``cfg.sectors`` is used.
    max_range : float, optional
        Laser: maximum range in metres; default the run's own, else `DEFAULT_MAX_RANGE`.
    progress : callable, optional
        Called with the number of frames done after each block.
    source : str, optional
        What errors name; default the run's source file name.

    Returns
    -------
    dict of str to numpy.ndarray
        One float32 ``(frames, sectors)`` array per type.
    """
    sigs = sign_run(run, cfg, max_range, progress, source).signatures
    wanted = list(sigs) if types is None else list(types)
    unknown = [t for t in wanted if t not in sigs]
    if unknown:
        raise InputError(
            f"a {run.kind} run has no signature type {', '.join(map(repr, unknown))}; "
            f"known: {', '.join(sigs)}",
            source or str(run.meta.get("source", {}).get("path", run.name)),
        )
    return {t: sigs[t] for t in wanted}


def sign_dataset(
    dataset: Any,
    cfg: SignatureConfig | None = None,
    max_range: float | None = None,
    frames: bool = False,
) -> Any:
    """A copy of a dataset with every run's signatures computed by `sign_run`.

    Parameters
    ----------
    dataset : lostmetric.sources.run.Dataset
        Its runs need their frames (camera) or scans (laser).
    cfg : SignatureConfig, optional
        Camera sampling; for laser runs only ``cfg.sectors`` is used.
    max_range : float, optional
        Laser: maximum range in metres; default each run's own, else `DEFAULT_MAX_RANGE`.
    frames : bool
        Keep the frames in the copy (default: drop them, as a signatures-only dataset).

    Returns
    -------
    lostmetric.sources.run.Dataset
        The same name, runs and metadata, with the new signatures; cyclically aligned again
        (`Dataset.align`) when the dataset's ``meta["aligned"]`` says it was.
    """

    def sign(run: Any) -> Any:
        try:
            out = sign_run(run, cfg, max_range)
        except InputError as exc:
            where = f"run {run.name}" + (f", {exc.where}" if exc.where else "")
            raise InputError(exc.what, where=where) from None
        return out if frames else dataclasses.replace(out, frames=None)

    out = dataclasses.replace(
        dataset, train=[sign(r) for r in dataset.train], test=[sign(r) for r in dataset.test]
    )
    return out.align() if dataset.meta.get("aligned") else out
