"""Perception signatures: closed forms, a naive reference, alignment and a real omni frame."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import cv2
import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp
from scipy.stats import circmean

from lostmetric.errors import InputError
from lostmetric.signatures import (
    PAPER_SIGNATURE_TYPES,
    SIGNATURE_TYPES,
    STORED_CAMERA_TYPES,
    SignatureConfig,
    _channels,
    align_signatures,
    annulus_mask,
    camera_signatures,
    range_signatures,
    sorted_range_signatures,
)
from references import plain_channels

NOFILTER = {"gaussian_ksize": 0, "median_ksize": 0}


def hsi_reference(rgb: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Textbook HSI (Gonzalez & Woods): arccos hue in degrees, saturation, intensity."""
    r, g, b = (rgb[..., i].astype(np.float64) for i in range(3))
    num = 0.5 * ((r - g) + (r - b))
    den = np.sqrt((r - g) ** 2 + (r - b) * (g - b))
    theta = np.degrees(np.arccos(np.clip(num / den, -1, 1)))
    hue = np.where(b <= g, theta, 360.0 - theta)
    total = r + g + b
    sat = 1.0 - 3.0 * np.minimum(np.minimum(r, g), b) / total
    return hue, sat, total / 3.0


def naive_signatures(frame: np.ndarray, cfg: SignatureConfig) -> dict[str, np.ndarray]:
    """One boolean mask per sector, per-pixel HSI by the arccos formula, scipy circmean."""
    h, w, _ = frame.shape
    cx, cy = cfg.centre if cfg.centre is not None else ((w - 1) / 2, (h - 1) / 2)
    ys, xs = np.mgrid[0:h, 0:w]
    r = np.hypot(xs - cx, ys - cy)
    ang = np.degrees(np.arctan2(ys - cy, xs - cx)) % 360.0
    hue, sat, inten = hsi_reference(frame)
    out = {k: np.zeros(cfg.sectors) for k in STORED_CAMERA_TYPES}
    width = 360.0 / cfg.sectors
    for k in range(cfg.sectors):
        m = (r >= cfg.radii[0]) & (r < cfg.radii[1]) & (ang >= k * width) & (ang < (k + 1) * width)
        for i, name in enumerate(("red", "green", "blue")):
            out[name][k] = frame[..., i][m].mean()
        out["saturation"][k] = sat[m].mean()
        out["intensity"][k] = inten[m].mean()
        out["hue"][k] = hue[m].mean()
        out["hue-circular"][k] = circmean(hue[m], high=360.0, low=0.0)
    return out


def off_sector_edges(shape: tuple[int, int], cfg: SignatureConfig, tol: float = 1e-9) -> bool:
    """No sampled pixel lies within ``tol`` degrees of a sector edge, where the reference's
    degrees and the module's radians may round to different sides (a tie, not an error)."""
    h, w = shape
    cx, cy = cfg.centre if cfg.centre is not None else ((w - 1) / 2, (h - 1) / 2)
    ys, xs = np.mgrid[0:h, 0:w]
    r = np.hypot(xs - cx, ys - cy)
    inside = (r >= cfg.radii[0]) & (r < cfg.radii[1])
    edges = np.degrees(np.arctan2(ys - cy, xs - cx))[inside] % 360.0 / (360.0 / cfg.sectors)
    return bool(np.all(np.abs(edges - np.round(edges)) > tol))


def chromatic_frame(rng: np.random.Generator, h: int, w: int) -> np.ndarray:
    """Random frame with no grey pixel (hue defined everywhere)."""
    f = rng.integers(0, 256, (h, w, 3), dtype=np.uint8)
    grey = (f[..., 0] == f[..., 1]) & (f[..., 1] == f[..., 2])
    f[grey, 0] = f[grey, 0] ^ 1
    return f


def test_channels_equal_the_plain_formula_bit_for_bit_for_every_8_bit_colour():
    g, b = (a.ravel() for a in np.mgrid[0:256, 0:256].astype(np.float32))
    order = np.random.default_rng(0).permutation(g.size)  # no element's place matters
    for red in range(256):
        f = np.stack([np.full(g.size, red, np.float32), g, b])[:, order]
        want = plain_channels(f)
        got = np.empty((8, f.shape[1]), dtype=np.float32)
        got[:3] = f
        _channels(got)
        assert np.array_equal(got.view(np.uint32), want.view(np.uint32)), red


def test_type_names():
    assert PAPER_SIGNATURE_TYPES == ("red", "green", "blue", "hue", "saturation", "intensity")
    assert STORED_CAMERA_TYPES == PAPER_SIGNATURE_TYPES + ("hue-circular",)
    assert SIGNATURE_TYPES == STORED_CAMERA_TYPES + ("range", "range-sorted")


def test_uniform_colour_closed_form():
    frame = np.empty((284, 384, 3), np.uint8)
    frame[:] = (200, 100, 50)
    sig = camera_signatures(frame, SignatureConfig(centre=(192, 142), radii=(90, 130)))
    expected = {
        "red": 200.0,
        "green": 100.0,
        "blue": 50.0,
        "intensity": 350.0 / 3.0,
        "saturation": 1.0 - 150.0 / 350.0,
        "hue": np.degrees(np.arccos(125.0 / np.sqrt(17500.0))),  # 19.107 degrees
    }
    for key, value in expected.items():
        assert sig[key].dtype == np.float32 and sig[key].shape == (1, 128)
        np.testing.assert_allclose(sig[key], value, rtol=1e-5, err_msg=key)


def test_matches_naive_reference_on_random_frame():
    rng = np.random.default_rng(3)
    frame = chromatic_frame(rng, 120, 150)
    cfg = SignatureConfig(centre=(70.3, 61.8), radii=(20, 50), sectors=32, **NOFILTER)
    sig = camera_signatures(frame, cfg)
    ref = naive_signatures(frame, cfg)
    assert sorted(sig) == sorted(STORED_CAMERA_TYPES)
    for key in STORED_CAMERA_TYPES:
        if key == "hue-circular":
            diff = (sig[key][0] - ref[key] + 180.0) % 360.0 - 180.0
            np.testing.assert_allclose(diff, 0.0, atol=1e-3)
        else:
            np.testing.assert_allclose(sig[key][0], ref[key], rtol=1e-5, err_msg=key)


def test_filters_match_full_frame_opencv():
    """Filtering only the annulus crop gives what filtering the whole frame gives."""
    rng = np.random.default_rng(4)
    frames = rng.integers(0, 256, (3, 284, 384, 3), dtype=np.uint8)
    cfg = SignatureConfig(
        centre=(192, 142), radii=(90, 130), gaussian_ksize=7, gaussian_sigma=2.0, median_ksize=5
    )
    sig = camera_signatures(frames, cfg)
    filtered = np.stack([cv2.medianBlur(cv2.GaussianBlur(f, (7, 7), 2.0), 5) for f in frames])
    plain = camera_signatures(
        filtered, SignatureConfig(centre=(192, 142), radii=(90, 130), **NOFILTER)
    )
    for key in PAPER_SIGNATURE_TYPES:
        np.testing.assert_allclose(sig[key], plain[key], rtol=1e-6, err_msg=key)


def test_hue_circular_versus_arithmetic():
    """Pixels at 350 and 10 degrees: circular mean 0, the paper's arithmetic mean 180."""
    red_blue = (255, 0, 43)  # hue ~ 350
    red_green = (255, 43, 0)  # hue ~ 10
    frame = np.zeros((60, 60, 3), np.uint8)
    frame[:, ::2] = red_blue
    frame[:, 1::2] = red_green
    h_rb = hsi_reference(np.array([[red_blue]], np.uint8))[0].item()
    h_rg = hsi_reference(np.array([[red_green]], np.uint8))[0].item()
    assert h_rb == pytest.approx(360 - h_rg)
    base = dict(centre=(29.5, 29.5), radii=(5, 25), sectors=4, **NOFILTER)
    default = camera_signatures(frame, SignatureConfig(**base))
    arith = default["hue"]
    circ = default["hue-circular"]
    as_hue = camera_signatures(frame, SignatureConfig(hue_mean="circular", **base))["hue"]
    np.testing.assert_array_equal(as_hue, circ)
    mask = annulus_mask((60, 60), SignatureConfig(**base))
    hue_px = np.where(np.arange(60)[None, :] % 2 == 0, h_rb, h_rg) * np.ones((60, 1))
    expected = [hue_px[mask == k].mean() for k in range(4)]
    np.testing.assert_allclose(arith[0], expected, rtol=1e-5)
    assert np.all(np.abs(arith - 180.0) < 10.0)
    circ_dist = np.minimum(circ, 360 - circ)
    assert circ_dist.max() < 1.0


def test_grey_sector_hue_is_zero_and_black_is_unsaturated():
    frame = np.zeros((60, 60, 3), np.uint8)
    frame[:30] = 128
    sig = camera_signatures(frame, SignatureConfig(radii=(5, 25), sectors=8, **NOFILTER))
    np.testing.assert_array_equal(sig["hue"], 0.0)
    np.testing.assert_array_equal(sig["saturation"], 0.0)


def test_panorama_column_bands_roll_exactly():
    rng = np.random.default_rng(5)
    pano = rng.integers(0, 256, (40, 256, 3), dtype=np.uint8)
    cfg = SignatureConfig(panorama_rows=(10, 30), sectors=64, **NOFILTER)
    base = camera_signatures(pano, cfg)
    np.testing.assert_allclose(base["red"][0, 0], pano[10:30, 0:4, 0].mean(), rtol=1e-6)
    rolled = camera_signatures(np.roll(pano, 4 * 9, axis=1), cfg)
    for key in PAPER_SIGNATURE_TYPES:
        aligned, shifts = align_signatures(rolled[key], base[key][0])
        assert shifts[0] == (-9) % 64
        np.testing.assert_allclose(aligned[0], base[key][0], rtol=1e-6, err_msg=key)


def test_annulus_mask_sectors_cover_equal_arcs():
    cfg = SignatureConfig(centre=(192, 142), radii=(90, 130))
    mask = annulus_mask((284, 384), cfg)
    counts = np.bincount(mask[mask >= 0], minlength=128)
    area = np.pi * (130**2 - 90**2) / 128
    assert counts.min() > 0.9 * area and counts.max() < 1.1 * area
    assert mask[142, 192 + 100] == 0  # straight right of the centre: angle 0
    assert mask[142 + 100, 192] == 32  # straight down (rows grow): angle 90 degrees


@pytest.mark.parametrize(
    "kwargs",
    [
        {"centre": (100, 142), "radii": (90, 130)},
        {"centre": (192, 142), "radii": (90, 150)},
        {"centre": (192, 142), "radii": (90, 90.2), "sectors": 128},
        {"panorama_rows": (10, 400)},
    ],
)
def test_bad_annulus_names_the_source(kwargs):
    frame = np.zeros((284, 384, 3), np.uint8)
    with pytest.raises(InputError, match="run.bag"):
        camera_signatures(frame, SignatureConfig(**kwargs), source="run.bag")


@pytest.mark.parametrize(
    "kwargs",
    [
        {"radii": (130, 90)},
        {"sectors": 0},
        {"gaussian_ksize": 4},
        {"hue_mean": "median"},
        {"median_ksize": -3},
        {"panorama_rows": (5, 5)},
    ],
)
def test_bad_config(kwargs):
    with pytest.raises(InputError):
        SignatureConfig(**kwargs)


def test_bad_frames():
    with pytest.raises(InputError, match="uint8"):
        camera_signatures(np.zeros((2, 50, 50, 3), np.float32))
    with pytest.raises(InputError, match="RGB"):
        camera_signatures(np.zeros((2, 50, 50), np.uint8))


def brute_force_shift(a: np.ndarray, ref: np.ndarray) -> np.ndarray:
    d = np.array([[np.sum((np.roll(row, k) - ref) ** 2) for k in range(len(ref))] for row in a])
    return d


@settings(max_examples=40, deadline=None)
@given(
    hnp.arrays(
        np.float64,
        st.tuples(st.integers(1, 5), st.integers(2, 40)),
        elements=st.floats(-100, 100, width=32),
    ),
    st.data(),
)
def test_alignment_minimises_distance_like_brute_force(a, data):
    ref = data.draw(hnp.arrays(np.float64, a.shape[1], elements=st.floats(-100, 100, width=32)))
    aligned, shifts = align_signatures(a, ref)
    d = brute_force_shift(a, ref)
    best = d.min(axis=1)
    got = d[np.arange(len(a)), shifts]
    np.testing.assert_allclose(got, best, rtol=1e-6, atol=1e-3)
    for row, k, out in zip(a, shifts, aligned, strict=True):
        np.testing.assert_allclose(out, np.roll(row, k).astype(np.float32))


@settings(max_examples=30, deadline=None)
@given(st.integers(0, 127), st.integers(0, 2**32 - 1))
def test_alignment_undoes_a_shift(k, seed):
    ref = np.random.default_rng(seed).normal(size=128)
    aligned, shifts = align_signatures(np.roll(ref, k)[None], ref)
    assert shifts[0] == (-k) % 128
    np.testing.assert_allclose(aligned[0], ref.astype(np.float32))


def test_alignment_shape_errors():
    with pytest.raises(InputError):
        align_signatures(np.zeros((3, 8)), np.zeros(7))


def test_range_signatures_closed_form():
    r = np.array([[1.0, 3.0, 2.0, 4.0, 5.0, 7.0, 6.0, 8.0]])
    np.testing.assert_allclose(range_signatures(r, 10.0, sectors=8), r)
    np.testing.assert_allclose(range_signatures(r, 10.0, sectors=4), [[2, 3, 6, 7]])
    # 3 beams over 2 sectors: the middle beam is split half and half.
    np.testing.assert_allclose(
        range_signatures(np.array([1.0, 2.0, 4.0]), 10.0, sectors=2),
        [[(1 + 0.5 * 2) / 1.5, (0.5 * 2 + 4) / 1.5]],
        rtol=1e-6,
    )
    # Fewer beams than sectors: each sector takes the beam it falls in.
    np.testing.assert_allclose(
        range_signatures(np.array([1.0, 2.0]), 10.0, sectors=4), [[1, 1, 2, 2]]
    )


def test_range_signatures_invalid_readings():
    r = np.array([[np.nan, 2.0, 0.0, -1.0, 50.0, np.inf, np.nan, 0.0]])
    out = range_signatures(r, 10.0, sectors=4)
    # NaN / <= 0 ignored; >= max range and +inf count as max range; empty band -> max range.
    np.testing.assert_allclose(out, [[2.0, 10.0, 10.0, 10.0]])
    assert out.dtype == np.float32
    with pytest.raises(InputError):
        range_signatures(r, -1.0)
    with pytest.raises(InputError):
        range_signatures(np.zeros((2, 0)), 10.0)


# ------------------------------------------------------------------ a real catadioptric frame
def _omni_example() -> tuple[np.ndarray, tuple[float, float]]:
    if importlib.util.find_spec("pyomniunwarp") is None:
        pytest.skip("pyomniunwarp is not installed")
    import pyomniunwarp

    data = Path(pyomniunwarp.__file__).parent / "data"
    img = cv2.imread(str(data / "example.jpg"))
    if img is None:
        pytest.skip("pyomniunwarp example image missing")
    lines = [ln.strip() for ln in (data / "calib_results.txt").read_text().splitlines()]
    values = [ln for ln in lines if ln and not ln.startswith("#")]
    # OCamCalib stores: ss, invpol, centre (row, column), affine, size (h, w), ROI radii,
    # left/right cropped pixels: the centre is in the cropped image's coordinates.
    row, col = map(float, values[2].split())
    left = float(values[6].split()[0])
    return cv2.cvtColor(img, cv2.COLOR_BGR2RGB), (col + left, row)


# Stated tolerances after rotating by k sectors (bilinear warp) and aligning: R, G, B, I within
# 1 pixel unit, S within 0.005; hue (degrees) rms within 2 and max within 15 for the circular mean
# (near-grey sectors have an ill-defined mean hue), max within 3 for the arithmetic mean.
TOLERANCE = {"red": 1.0, "green": 1.0, "blue": 1.0, "intensity": 1.0, "saturation": 0.005}


@pytest.mark.parametrize("hue_mean", ["circular", "arithmetic"])
@pytest.mark.parametrize("k", [1, 5, 37, 100])
def test_rotation_about_mirror_centre_is_undone_by_alignment(k, hue_mean):
    frame, centre = _omni_example()
    cfg = SignatureConfig(centre=centre, radii=(250, 500), hue_mean=hue_mean)
    base = camera_signatures(frame, cfg)
    rot = cv2.getRotationMatrix2D(centre, 360.0 * k / cfg.sectors, 1.0)
    turned = cv2.warpAffine(frame, rot, (frame.shape[1], frame.shape[0]), flags=cv2.INTER_LINEAR)
    sig = camera_signatures(turned, cfg)
    for key in PAPER_SIGNATURE_TYPES:
        aligned, shifts = align_signatures(sig[key], base[key][0])
        # cv2 turns counter-clockwise on screen, so sector angles (rows down) fall by k sectors.
        assert shifts[0] == k, key
        err = aligned[0] - base[key][0]
        if key == "hue":
            err = np.abs((err + 180.0) % 360.0 - 180.0)
            if hue_mean == "circular":
                assert np.sqrt(np.mean(err**2)) < 2.0 and err.max() < 15.0, err.max()
            else:
                assert err.max() < 3.0, err.max()
        else:
            assert np.abs(err).max() < TOLERANCE[key], (key, np.abs(err).max())
        assert np.abs(err).max() > 0  # the warp really resampled the frame


def test_config_accepts_lists_and_numpy_numbers():
    a = SignatureConfig(centre=[np.float64(10), 12], radii=[3, 8], sectors=8)
    b = SignatureConfig(centre=(10.0, 12.0), radii=(3.0, 8.0), sectors=8)
    assert a == b and hash(a) == hash(b)
    frame = np.random.default_rng(0).integers(0, 256, (30, 30, 3), dtype=np.uint8)
    np.testing.assert_array_equal(
        camera_signatures(frame, a)["red"], camera_signatures(frame, b)["red"]
    )
    with pytest.raises(InputError, match="pair"):
        SignatureConfig(centre=(1, 2, 3))


@settings(max_examples=25, deadline=None)
@given(
    st.integers(24, 64),
    st.integers(24, 64),
    st.floats(0.3, 0.7),
    st.floats(0.3, 0.7),
    st.floats(0.0, 0.5),
    st.integers(1, 8),
    st.integers(0, 2**32 - 1),
)
def test_property_matches_naive_reference(h, w, fx, fy, inner, sectors, seed):
    cx, cy = fx * (w - 1), fy * (h - 1)
    r1 = min(cx, cy, w - 1 - cx, h - 1 - cy)
    r0 = inner * r1
    assume(r1 - r0 >= 3)
    frame = chromatic_frame(np.random.default_rng(seed), h, w)
    cfg = SignatureConfig(centre=(cx, cy), radii=(r0, r1), sectors=sectors, **NOFILTER)
    try:
        sig = camera_signatures(frame, cfg)
    except InputError:
        assume(False)
    assume(off_sector_edges((h, w), cfg))
    ref = naive_signatures(frame, cfg)
    for key in ("red", "green", "blue", "saturation", "intensity"):
        np.testing.assert_allclose(sig[key][0], ref[key], rtol=1e-5, atol=1e-4, err_msg=key)
    diff = (sig["hue"][0] - ref["hue"] + 180.0) % 360.0 - 180.0
    np.testing.assert_allclose(diff, 0.0, atol=0.05)


def test_a_pixel_a_hair_below_a_sector_edge_stays_below_it():
    # Hypothesis found it: centre (28.6, 8.4) in floating point; pixel (row 6, column 31) lies at
    # dx = 2.3999999999999986, dy = -2.4000000000000004, a hair under 315 degrees, which
    # np.degrees rounds to 315.0 exactly (the next sector of 8).
    cfg = SignatureConfig(centre=(0.65 * 44, 0.3 * 28), radii=(0.0, 8.4), sectors=8, **NOFILTER)
    assert annulus_mask((29, 45), cfg)[6, 31] == 6
    assert not off_sector_edges((29, 45), cfg)


def test_range_signatures_leave_no_returns_out():
    # Two beams a sector: a return and a no-return give the return, not their mean.
    r = np.array([[2.0, np.inf, 3.0, 81.83, 81.83, 81.83, 40.0, 1.0]])
    out = range_signatures(r, 30.0, sectors=4, no_return=81.83)
    np.testing.assert_allclose(out, [[2.0, 3.0, 30.0, (30.0 + 1.0) / 2]])


def test_sorted_range_signatures_closed_form():
    r = np.array([[4.0, 1.0, 3.0, 2.0], [np.nan, 5.0, np.inf, 0.0]])
    out = sorted_range_signatures(r, 10.0, sectors=4)
    np.testing.assert_allclose(out[0], [1, 2, 3, 4])
    # two valid readings, 5 and a no-return (10): quantiles 1/8, 3/8, 5/8, 7/8 of [5, 10]
    np.testing.assert_allclose(out[1], [5.0, 6.25, 8.75, 10.0])
    np.testing.assert_allclose(sorted_range_signatures(r[:1], 10.0, sectors=2), [[1.5, 3.5]])
    assert (sorted_range_signatures(np.full((1, 5), np.nan), 10.0, 3) == 10.0).all()


@given(
    hnp.arrays(np.float64, st.integers(1, 60), elements=st.floats(0.01, 100.0)),
    st.integers(1, 40),
    st.randoms(use_true_random=False),
)
@settings(max_examples=60, deadline=None)
def test_sorted_range_signature_ignores_heading(scan, sectors, rnd):
    perm = list(range(scan.size))
    rnd.shuffle(perm)
    a = sorted_range_signatures(scan, 30.0, sectors, no_return=80.0)
    np.testing.assert_array_equal(a, sorted_range_signatures(scan[perm], 30.0, sectors, 80.0))
    np.testing.assert_array_equal(a, sorted_range_signatures(scan[::-1], 30.0, sectors, 80.0))
    assert (np.diff(a, axis=1) >= 0).all() and a.min() > 0 and a.max() <= 30.0


# Boundary cases a mutation audit (session 20) found untested.
def test_alignment_ties_go_to_the_smallest_shift():
    """A signature of period 32 over 128 sectors matches its reference at four shifts (7, 39,
    71, 103); the docstring's smallest one must win, whatever the FFT's rounding noise."""
    base = np.random.default_rng(4).random(32)
    sig = np.tile(base, 4)
    ref = np.roll(sig, 7)
    aligned, shifts = align_signatures(sig, ref)
    assert shifts.tolist() == [7]
    np.testing.assert_allclose(aligned[0], ref, atol=1e-6)
    assert align_signatures(np.ones(16), np.ones(16))[1].tolist() == [0]  # all shifts tie
    # period 3 over 126 sectors against a random reference: the FFT's noise alone picks one
    # period past the smallest shift for these seeds (3, 5 and 4)
    for seed, smallest in ((5, 0), (23, 2), (35, 1)):
        rng = np.random.default_rng(seed)
        sig, ref = np.tile(rng.random(3), 42), rng.random(126)
        assert align_signatures(sig, ref)[1].tolist() == [smallest]


def test_the_inner_radius_is_inside_the_annulus():
    """r0 <= r < r1 (docs/signatures.md): a pixel exactly r0 from the centre is sampled, one
    exactly r1 away is not."""
    cfg = SignatureConfig(radii=(3.0, 4.0), sectors=4, gaussian_ksize=0, median_ksize=0)
    frame = np.zeros((1, 21, 21, 3), np.uint8)
    frame[0, 10, 13] = 255  # 3 px right of the centre (10, 10): sector 0
    assert camera_signatures(frame, cfg)["red"][0, 0] > 0
    frame[0, 10, 13] = 0
    frame[0, 10, 14] = 255  # 4 px: outside
    assert camera_signatures(frame, cfg)["red"][0].max() == 0


@pytest.mark.parametrize("field", ["radii", "panorama_rows"])
def test_an_empty_annulus_or_band_is_refused(field):
    with pytest.raises(InputError, match="must satisfy 0 <= "):
        SignatureConfig(**{field: (5, 5)})


def test_panorama_bands_hold_the_columns_whose_left_edge_falls_in_them():
    """Six columns in four bands: column c is in band floor(4 c / 6), so the bands hold columns
    {0, 1}, {2}, {3, 4}, {5} and their means are 5, 20, 35, 50."""
    cfg = SignatureConfig(panorama_rows=(0, 2), sectors=4, gaussian_ksize=0, median_ksize=0)
    frame = np.zeros((1, 4, 6, 3), np.uint8)
    frame[0, :, :, 0] = np.arange(6) * 10
    np.testing.assert_array_equal(camera_signatures(frame, cfg)["red"], [[5, 20, 35, 50]])


def test_a_pixel_a_hair_above_the_centre_row_stays_in_the_last_sector():
    """A pixel straight right of a centre a hair below its row lies at angle -4e-16 rad, which
    the modulo takes to 2 pi exactly: it belongs to the last sector, not to a sector n."""
    cy = np.nextafter(3.0, 4.0)
    assert np.mod(np.arctan2(3.0 - cy, 2.0), 2 * np.pi) == 2 * np.pi
    cfg = SignatureConfig(centre=(3.0, cy), radii=(0.0, 3.0), sectors=4, **NOFILTER)
    mask = annulus_mask((7, 7), cfg)
    assert mask[3, 4] == mask[3, 5] == 3
    assert mask.max() == 3


def test_circular_hue_a_hair_below_360_degrees_is_0():
    """The circular mean of a red sector with one pixel a hair towards magenta is -1e-5 degrees:
    modulo 360 in float32 that is 360.0, outside [0, 360); it is stored as 0."""
    frame = np.zeros((1, 161, 161, 3), np.uint8)
    frame[..., 0] = 255
    frame[0, 80, 120] = (255, 0, 1)
    cfg = SignatureConfig(centre=(80, 80), radii=(0, 80), sectors=1, **NOFILTER)
    hue = camera_signatures(frame, cfg)["hue-circular"]
    assert hue.dtype == np.float32
    assert hue[0, 0] == 0.0
