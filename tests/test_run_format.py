"""The run and dataset on-disk format (version 1)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from lostmetric.errors import InputError
from lostmetric.signatures import (
    SIGNATURE_PARAM_KEYS,
    SignatureConfig,
    align_signatures,
    camera_signatures,
    laser_params,
    sign_run,
)
from lostmetric.sources.run import Dataset, Run


def make_run(name: str = "train-0", n: int = 6, seed: int = 0, frames: bool = True) -> Run:
    rng = np.random.default_rng(seed)
    t = np.cumsum(rng.uniform(0.1, 0.3, n))
    odom = np.column_stack([rng.normal(size=n), rng.normal(size=n), rng.uniform(-3, 3, n)])
    imgs = rng.integers(0, 256, (n, 40, 50, 3), dtype=np.uint8) if frames else None
    sig = {"intensity": rng.random((n, 16)).astype(np.float32)}
    return Run(
        name,
        t,
        odom,
        truth=odom + 0.1,
        signatures=sig,
        frames=imgs,
        meta={"source": {"reader": "test"}, "note": "x"},
    )


def test_run_round_trip(tmp_path):
    run = make_run()
    run.save(tmp_path / "r")
    back = Run.load(tmp_path / "r")
    np.testing.assert_array_equal(back.t, run.t)
    np.testing.assert_array_equal(back.odom, run.odom)
    np.testing.assert_array_equal(back.truth, run.truth)
    np.testing.assert_array_equal(back.frames, run.frames)  # PNG is lossless
    np.testing.assert_array_equal(back.signatures["intensity"], run.signatures["intensity"])
    assert back.meta == run.meta and back.kind == "camera" and back.name == "train-0"
    head = json.loads((tmp_path / "r" / "run.json").read_text())
    assert head["format"] == "lostmetric-run" and head["version"] == 1 and head["n_frames"] == 6
    assert head["source"] == {"reader": "test"}
    # Anyone can read the signatures with NumPy alone.
    with np.load(tmp_path / "r" / "signatures.npz", allow_pickle=False) as z:
        assert z["intensity"].dtype == np.float32 and z["intensity"].shape == (6, 16)
    assert sorted(p.name for p in (tmp_path / "r" / "frames").iterdir())[0] == "000000.png"


def test_laser_run_round_trip(tmp_path):
    scans = np.linspace(0.1, 5, 6 * 180, dtype=np.float32).reshape(6, 180)
    run = Run("laser", np.arange(6.0), np.zeros((6, 3)), scans=scans, kind="laser")
    back = Run.load(run.save(tmp_path / "l"))
    np.testing.assert_array_equal(back.scans, scans)
    assert back.frames is None and back.truth is None and back.kind == "laser"


def test_save_replaces_atomically_and_leaves_nothing_on_failure(tmp_path):
    run = make_run()
    run.save(tmp_path / "r")
    bad = make_run(seed=1)
    bad.meta["oops"] = object()  # not JSON
    with pytest.raises(InputError, match="JSON"):
        bad.save(tmp_path / "r")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["r"]  # no temporary left
    np.testing.assert_array_equal(Run.load(tmp_path / "r").t, run.t)  # old run intact


@pytest.mark.parametrize(
    ("change", "message", "where"),
    [
        ({"t": [0.0, 1.0, 0.5]}, "backwards", "frame 2"),
        ({"t": [0.0, np.nan, 2.0]}, "finite", "frame 1"),
        ({"odom": [[0, 0, 0], [np.nan, 0, 0], [0, 0, 0]]}, "odometry", "frame 1"),
        ({"odom": np.zeros((3, 2))}, "shape", None),
        ({"signatures": {"red": np.zeros((2, 8))}}, "red", None),
        ({"kind": "sonar"}, "kind", None),
        ({"frames": np.zeros((3, 4, 4, 3), np.float32)}, "uint8", None),
    ],
)
def test_validation(change, message, where):
    args = {"name": "r", "t": [0.0, 1.0, 2.0], "odom": np.zeros((3, 3))} | change
    with pytest.raises(InputError, match=message) as info:
        Run(**args)
    assert info.value.where == where


def test_load_errors_name_the_file(tmp_path):
    run = make_run(frames=False)
    path = run.save(tmp_path / "r")
    with np.load(path / "poses.npz") as z:
        t, odom = z["t"].copy(), z["odom"]
    t[3] = t[1]
    np.savez(path / "poses.npz", t=t, odom=odom)
    with pytest.raises(InputError, match=r"r: frame 3: timestamps"):
        Run.load(path)
    (path / "poses.npz").write_bytes(b"garbage")
    with pytest.raises(InputError, match="poses.npz"):
        Run.load(path)
    np.savez(path / "poses.npz", t=np.array([object()], dtype=object), odom=odom)
    with pytest.raises(InputError, match="poses.npz"):  # pickled arrays are refused
        Run.load(path)
    head = json.loads((path / "run.json").read_text())
    (path / "run.json").write_text(json.dumps(head | {"version": 99}))
    with pytest.raises(InputError, match="version 99"):
        Run.load(path)
    with pytest.raises(InputError, match="not found"):
        Run.load(tmp_path / "missing")


def test_dataset_round_trip_and_alignment(tmp_path):
    rng = np.random.default_rng(2)
    frames = rng.integers(0, 256, (4, 60, 60, 3), dtype=np.uint8)
    cfg = SignatureConfig(radii=(10, 28), sectors=16, gaussian_ksize=0, median_ksize=0)
    sig = camera_signatures(frames, cfg)
    runs = []
    for i, name in enumerate(["train-0", "test-0"]):
        shifted = {k: np.roll(v, 3 * i + 1, axis=1) for k, v in sig.items()}
        runs.append(Run(name, np.arange(4.0), np.zeros((4, 3)), signatures=shifted))
    ds = Dataset("lab", [runs[0]], [runs[1]], meta={"scene": "lab"})
    ds.save(tmp_path / "ds")
    back = Dataset.load(tmp_path / "ds")
    assert [r.name for r in back.train] == ["train-0"] and back.meta["scene"] == "lab"
    head = json.loads((tmp_path / "ds" / "dataset.json").read_text())
    assert head["train"] == ["train-0"] and head["test"] == ["test-0"] and head["scene"] == "lab"
    aligned = back.align()
    for key in sig:
        ref = runs[0].signatures[key][0]
        expect = align_signatures(runs[1].signatures[key], ref)[0]
        np.testing.assert_array_equal(aligned.test[0].signatures[key], expect)
        # the reference itself (first training signature) does not move
        np.testing.assert_array_equal(aligned.train[0].signatures[key][0], ref)
        # test run 0 was rolled by 4 rather than 1: after alignment its first row equals ref
        np.testing.assert_allclose(aligned.test[0].signatures[key][0], ref, rtol=1e-6)


def test_dataset_needs_unique_names_and_training():
    run = make_run(frames=False)
    with pytest.raises(InputError, match="unique"):
        Dataset("d", [run], [run])
    with pytest.raises(InputError, match="training"):
        Dataset("d", [], [run])


# ------------------------------------------------------------------ signature_params
def _laser_run(params: dict | None = None) -> Run:
    rng = np.random.default_rng(3)
    scans = rng.uniform(0.5, 40.0, (12, 90)).astype(np.float32)
    meta = {} if params is None else {"signature_params": params}
    return Run("laser", np.arange(12.0), np.zeros((12, 3)), scans=scans, kind="laser", meta=meta)


def test_signature_params_are_flat_and_round_trip(tmp_path):
    run = sign_run(_laser_run(laser_params(12.5, 128, 81.83)), SignatureConfig(sectors=16))
    assert sorted(run.signatures) == ["range", "range-sorted"]
    assert run.meta["signature_params"] == {"max_range": 12.5, "sectors": 16, "no_return": 81.83}
    back = Run.load(run.save(tmp_path / "l"))
    assert back.meta["signature_params"] == laser_params(12.5, 16, 81.83)
    head = json.loads((tmp_path / "l" / "run.json").read_text())
    assert head["signature_params"] == {"max_range": 12.5, "sectors": 16, "no_return": 81.83}
    assert sign_run(back).meta["signature_params"]["max_range"] == 12.5  # the run's own range
    cfg = SignatureConfig(radii=(5, 18), sectors=8, median_ksize=0)
    camera = sign_run(make_run(), cfg)
    assert camera.meta["signature_params"] == cfg.to_dict()  # replaced, not merged per type
    again = Run.load(camera.save(tmp_path / "c"))
    assert again.meta["signature_params"] == cfg.to_dict()
    assert tuple(again.meta["signature_params"]) == SIGNATURE_PARAM_KEYS["camera"]


def _head(tmp_path, run: Run, params) -> Path:
    path = run.save(tmp_path / run.name)
    head = json.loads((path / "run.json").read_text())
    (path / "run.json").write_text(json.dumps(head | {"signature_params": params}))
    return path


CAMERA_PARAMS = SignatureConfig().to_dict()


@pytest.mark.parametrize(
    ("laser", "params", "message"),
    [
        (True, {"range": laser_params(30, 128, None)} | {"range-sorted": {}}, "per signature"),
        (False, {"camera": CAMERA_PARAMS}, "one object per signature type"),
        (True, {"max_range": 30.0, "sectors": 128}, "missing no_return"),
        (True, laser_params(30, 128, None) | {"beams": 180}, "unexpected beams"),
        (True, laser_params(-1, 128, None), "max_range must be > 0"),
        (True, laser_params(30, 128, None) | {"sectors": True}, "sectors must be"),
        (True, laser_params(30, 128, None) | {"no_return": "none"}, "no_return must be"),
        (True, laser_params(30, 128, None) | {"max_range": 10**400}, "max_range must be"),
        (False, CAMERA_PARAMS | {"radii": [0, 10**400]}, "radii must be a finite number"),
        (True, CAMERA_PARAMS, "must hold max_range"),
        (False, laser_params(30, 128, None), "must hold centre"),
        (False, CAMERA_PARAMS | {"radii": [130, 90]}, "r0 < r1"),
        (False, CAMERA_PARAMS | {"gaussian_ksize": "5"}, "gaussian_ksize"),
        (False, [CAMERA_PARAMS], "an object"),
    ],
)
def test_wrong_signature_params_name_the_file(tmp_path, laser, params, message):
    path = _head(tmp_path, _laser_run() if laser else make_run(frames=False), params)
    with pytest.raises(InputError, match=message) as info:
        Run.load(path)
    assert info.value.source == str(path / "run.json")


def test_old_per_type_shape_is_refused_when_made_or_read(tmp_path):
    old = {k: laser_params(30, 128, None) for k in ("range", "range-sorted")}
    with pytest.raises(InputError, match="earlier lostmetric versions"):
        _laser_run(old)
    with pytest.raises(InputError, match="must hold max_range"):
        _laser_run().with_signatures({}, CAMERA_PARAMS)
    path = _head(tmp_path, _laser_run(), old)
    with pytest.raises(InputError, match="remake the run") as info:
        Run.load(path)
    assert "range, range-sorted" in info.value.what


def test_recording_cache_entry_follows_its_version(monkeypatch, tmp_path):
    from lostmetric.benchmark import datasets

    def fake_build(paths, out, name, split):
        Path(out).mkdir(parents=True)
        (Path(out) / "dataset.json").write_text("{}")

    monkeypatch.setattr(datasets, "build_dataset", fake_build)
    log = tmp_path / "lab.log"
    log.write_text("FLASER 0\n")
    first = datasets.recording_dataset(log)
    assert datasets.recording_dataset(log) == first
    monkeypatch.setattr(datasets, "RECORDING_CACHE_VERSION", datasets.RECORDING_CACHE_VERSION + 1)
    assert datasets.recording_dataset(log) != first
