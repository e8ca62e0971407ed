"""The simulated dataset: protocol, determinism, CLI and image faults."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from lostmetric.cli import main
from lostmetric.errors import InputError
from lostmetric.signatures import STORED_CAMERA_TYPES, camera_signatures
from lostmetric.sources.run import Dataset
from lostmetric.sources.sim import FaultConfig, SimConfig, make_dataset
from lostmetric.sources.sim.faults import FaultInjector, _add_rolled, split_noise
from references import plain_noise

TINY = {"train_minutes": 0.4, "test_minutes": 0.2, "test_runs": 2, "progress": False}


@pytest.fixture(scope="module")
def tiny(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("sim") / "a"
    return make_dataset("essex-lab", out, seed=5, **TINY)


def _load_all(path: Path) -> dict:
    out = {"dataset.json": (path / "dataset.json").read_text()}
    for run in sorted(p for p in path.iterdir() if p.is_dir()):
        out[f"{run.name}/run.json"] = (run / "run.json").read_text()
        for name in ("poses.npz", "signatures.npz"):
            with np.load(run / name, allow_pickle=False) as data:
                for key in data.files:
                    out[f"{run.name}/{name}/{key}"] = data[key]
    return out


def test_protocol_shape(tiny):
    ds = Dataset.load(tiny)
    assert [r.name for r in ds.train] == ["train-0"]
    assert [r.name for r in ds.test] == ["test-0", "test-1"]
    periods = {"train-0": 120, "test-0": 60, "test-1": 60}
    for run in ds.runs:
        n = len(run)
        dropped = run.meta["source"]["dropped_frames"]
        assert n + dropped == periods[run.name]
        assert set(run.signatures) == set(STORED_CAMERA_TYPES)
        assert all(v.shape == (n, 128) for v in run.signatures.values())
        assert np.all(np.diff(run.t) > 0)
        assert np.all(np.isclose(run.t * 5, np.round(run.t * 5)))  # on the 5 Hz clock
        assert run.truth.shape == run.odom.shape == (n, 3)
    starts = [tuple(r.truth[0, :2].round(3)) for r in ds.runs]
    assert len(set(starts)) == 3  # different start places
    # Aligned to the first training signature: it is its own reference.
    sig0 = ds.train[0].signatures["intensity"][0]
    raw = ds.train[0].meta["source"]
    assert raw["scene"] == "essex-lab"
    assert ds.meta["aligned"] is True
    assert np.isfinite(sig0).all()


def test_alignment_reference_is_the_first_training_signature(tiny):
    from lostmetric.signatures import align_signatures

    ds = Dataset.load(tiny)
    for kind in STORED_CAMERA_TYPES:
        ref = ds.train[0].signatures[kind][0]
        for run in ds.runs:
            again, shifts = align_signatures(run.signatures[kind], ref)
            assert np.array_equal(again, run.signatures[kind])
            assert np.all(shifts == 0)


def test_same_seed_same_bytes_other_seed_other_data(tiny, tmp_path):
    again = make_dataset("essex-lab", tmp_path / "b", seed=5, **TINY)
    files = sorted(p.relative_to(tiny) for p in tiny.rglob("*") if p.is_file())
    assert files == sorted(p.relative_to(again) for p in again.rglob("*") if p.is_file())
    assert len(files) == 1 + 3 * 3
    for rel in files:
        assert (tiny / rel).read_bytes() == (again / rel).read_bytes(), rel
    a = _load_all(tiny)
    other = _load_all(make_dataset("essex-lab", tmp_path / "c", seed=6, **TINY))
    assert not np.array_equal(
        a["train-0/poses.npz/truth"][5:], other["train-0/poses.npz/truth"][5:]
    )


@pytest.mark.parametrize("jobs", [1, 2])
def test_same_bytes_for_any_number_of_workers(tiny, tmp_path, jobs):
    again = make_dataset("essex-lab", tmp_path / "w", seed=5, n_jobs=jobs, **TINY)
    files = sorted(p.relative_to(tiny) for p in tiny.rglob("*") if p.is_file())
    assert len(files) == 1 + 3 * 3
    for rel in files:
        assert (tiny / rel).read_bytes() == (again / rel).read_bytes(), (jobs, rel)


def test_cli_writes_a_dataset_with_frames(tmp_path):
    out = tmp_path / "ds"
    code = main(
        [
            "simulate",
            "--scene",
            "four-rooms",
            "--out",
            str(out),
            "--seed",
            "2",
            "--train-minutes",
            "0.1",
            "--test-minutes",
            "0.1",
            "--test-runs",
            "1",
            "--save-frames",
            "--jobs",
            "2",
            "--no-progress",
        ]
    )
    assert code == 0
    head = json.loads((out / "dataset.json").read_text())
    assert head["scene"] == "four-rooms" and head["test"] == ["test-0"]
    ds = Dataset.load(out, frames=True)
    run = ds.train[0]
    assert run.frames.shape == (len(run), 284, 384, 3)
    # The stored signatures are those of the stored frames (up to the alignment shift).
    cfg = SimConfig().signature_config()
    sig = camera_signatures(run.frames, cfg)["red"]
    stored = run.signatures["red"]
    for i in range(len(run)):
        assert any(np.allclose(np.roll(sig[i], k), stored[i], atol=1e-3) for k in range(128))


def test_cli_gallery(tmp_path):
    png = tmp_path / "g.png"
    assert main(["simulate", "--gallery", str(png), "--scene", "starmaze"]) == 0
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--test-runs", "-1"], "--test-runs"),
        (["--train-minutes", "0"], "--train-minutes: must be a finite number > 0"),
        (["--scene", "atlantis"], "built-in scenes"),
        (["--test-minutes", "0.001"], "at least two frames"),
    ],
)
def test_cli_bad_input_exits_2(tmp_path, capsys, args, message):
    assert main(["simulate", "--out", str(tmp_path / "x"), "--no-progress", *args]) == 2
    err = capsys.readouterr().err
    assert err.startswith("lostmetric simulate: error:") and message in err
    assert not (tmp_path / "x").exists()


def test_cli_needs_out_or_gallery(capsys):
    assert main(["simulate"]) == 2
    assert "--out" in capsys.readouterr().err


# ----------------------------------------------------------------------------- faults


def _stream(config: FaultConfig, n: int = 400, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    inj = FaultInjector(config, run_seed=seed)
    drops, frames = [], []
    for _ in range(n):
        drops.append(inj.dropped())
        frames.append(inj.apply(np.full((40, 60, 3), 128, np.uint8)))
    return np.array(drops), np.stack(frames)


def test_each_fault_at_its_rate():
    off = FaultConfig.off()
    drops, frames = _stream(FaultConfig(), n=2000)
    assert abs(drops.mean() - 0.11) < 4 * np.sqrt(0.11 * 0.89 / 2000)
    cfg = FaultConfig(**{**off.__dict__, "gaussian_rate": 1.0, "gaussian_sigma": 6.0})
    _, frames = _stream(cfg, n=50)
    assert frames.astype(float).std() == pytest.approx(6.0, rel=0.05)
    cfg = FaultConfig(**{**off.__dict__, "salt_pepper_rate": 0.5, "salt_pepper_amount": 0.01})
    _, frames = _stream(cfg, n=400)
    hit = (frames != 128).any(axis=(1, 2, 3))
    assert abs(hit.mean() - 0.5) < 0.1
    flipped = (frames[hit] != 128).all(axis=-1).mean()
    assert flipped == pytest.approx(0.01, rel=0.2)
    assert set(np.unique(frames[hit])) <= {0, 128, 255}
    cfg = FaultConfig(**{**off.__dict__, "band_rate": 0.2, "band_strength": 90.0})
    _, frames = _stream(cfg, n=400)
    banded = (frames != 128).any(axis=(2, 3))  # (frames, rows)
    assert abs(banded.any(axis=1).mean() - 0.2) < 0.07
    assert banded[banded.any(axis=1)].sum(axis=1).min() >= 3  # whole rows, at least 3
    drops, frames = _stream(off, n=100)
    assert not drops.any() and (frames == 128).all()


def test_faults_have_independent_seeds():
    base = FaultConfig()
    other = FaultConfig(**{**base.__dict__, "gaussian_seed": 99, "salt_pepper_rate": 0.9})
    d1, f1 = _stream(base, n=200)
    d2, f2 = _stream(other, n=200)
    assert np.array_equal(d1, d2)  # the drops do not move when other faults change
    assert not np.array_equal(f1, f2)
    d3, _ = _stream(base, n=200, seed=1)
    assert not np.array_equal(d1, d3)


@settings(max_examples=60, deadline=None)
@given(
    st.integers(1, 9),
    st.integers(1, 11),
    st.data(),
)
def test_noise_is_added_as_a_clipped_roll(h, w, data):
    rng = np.random.default_rng(data.draw(st.integers(0, 2**32 - 1)))
    frame = rng.integers(0, 256, (h, w, 3), dtype=np.uint8)
    noise = rng.integers(-300, 300, (h, w, 3)).astype(np.int16)
    dy, dx = data.draw(st.integers(0, h - 1)), data.draw(st.integers(0, w - 1))
    want = frame.copy()
    plain_noise(want, noise, dy, dx)
    _add_rolled(frame, split_noise(noise), dy, dx)
    assert np.array_equal(frame, want)


def test_faults_on_a_strided_frame_equal_those_on_a_plain_one():
    base = np.random.default_rng(0).integers(0, 256, (40, 60, 3), dtype=np.uint8)
    wide = np.zeros((40, 120, 3), dtype=np.uint8)
    wide[:, ::2] = base
    strided = wide[:, ::2]
    plain = base.copy()
    FaultInjector(FaultConfig(), run_seed=3).apply(plain)
    FaultInjector(FaultConfig(), run_seed=3).apply(strided)
    assert np.array_equal(strided, plain)
    assert not (wide[:, 1::2]).any()
    with pytest.raises(InputError, match="uint8"):
        FaultInjector(FaultConfig()).apply(base.astype(np.int16))
    with pytest.raises(InputError, match=r"\(H, W, 3\)"):
        FaultInjector(FaultConfig()).apply(np.zeros((40, 60, 4), dtype=np.uint8))


def test_bad_fault_rate():
    with pytest.raises(InputError, match="drop_rate"):
        FaultConfig(drop_rate=1.5)


def _in_subprocess(code: str, **env: str) -> str:
    full = {k: v for k, v in os.environ.items() if k != "LP_NUM_THREADS"} | env
    done = subprocess.run(
        [sys.executable, "-c", code], env=full, capture_output=True, text=True, timeout=300
    )
    assert done.returncode == 0, done.stderr
    return done.stdout.strip()


def test_software_rasteriser_draws_in_the_calling_thread_unless_told():
    code = "import os, lostmetric.sources.sim; print(os.environ['LP_NUM_THREADS'])"
    assert _in_subprocess(code) == "0"
    assert _in_subprocess(code, LP_NUM_THREADS="3") == "3"


def test_same_bytes_for_any_number_of_render_threads(tmp_path):
    outs = []
    for threads in ("0", "3"):
        out = tmp_path / f"lp{threads}"
        code = (
            "from lostmetric.sources.sim import make_dataset; "
            f"make_dataset('essex-lab', {str(out)!r}, seed=5, n_jobs=1, **{TINY!r})"
        )
        _in_subprocess(code, LP_NUM_THREADS=threads)
        outs.append(out)
    files = sorted(p.relative_to(outs[0]) for p in outs[0].rglob("*") if p.is_file())
    assert len(files) == 1 + 3 * 3
    for rel in files:
        assert (outs[0] / rel).read_bytes() == (outs[1] / rel).read_bytes(), rel


def test_the_progress_drain_ends_quietly_when_its_manager_dies():
    """SIGTERM to the process group kills the multiprocessing manager behind the progress queue
    first; its queue then raises EOFError, which printed a 20-line thread traceback."""
    import queue
    import threading

    from lostmetric.sources.sim.simulate import drain

    class DeadManagerQueue:
        def __init__(self) -> None:
            self.items = [3, 4]

        def get(self, timeout: float) -> int:
            if self.items:
                return self.items.pop(0)
            raise EOFError

        def empty(self) -> bool:
            return False

    seen: list[int] = []
    drain(DeadManagerQueue(), threading.Event(), seen.append)  # returns, does not raise
    assert seen == [3, 4]
    live, stop = queue.Queue(), threading.Event()
    for k in (1, 2):
        live.put(k)
    stop.set()
    drain(live, stop, seen.append)  # a stopped drain still empties its queue
    assert seen == [3, 4, 1, 2]
