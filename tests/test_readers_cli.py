"""The ``lostmetric signatures`` and ``lostmetric inspect`` commands."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import cv2
import numpy as np
import pytest

from lostmetric.cli import main
from lostmetric.signatures import STORED_CAMERA_TYPES, SignatureConfig, camera_signatures
from lostmetric.sources.run import Run

sys.path.insert(0, str(Path(__file__).parent))
from test_readers_bag import scene, write_bag  # noqa: E402
from test_readers_folder import write_frames  # noqa: E402

CARMEN = Path(__file__).resolve().parents[1] / ".." / "shared" / "data" / "carmen"


def frame_folder(tmp_path: Path, n: int = 5, h: int = 80, w: int = 100) -> tuple[Path, np.ndarray]:
    rng = np.random.default_rng(7)
    frames = rng.integers(0, 256, (n, h, w, 3), dtype=np.uint8)
    folder = tmp_path / "src"
    write_frames(folder, frames)
    rows = "".join(f"{i * 0.2},{i * 0.3},{i * 0.4},0\n" for i in range(n))
    (folder / "poses.csv").write_text("t,x,y,theta\n" + rows)
    return folder, frames


def test_signatures_of_a_folder(tmp_path, capsys):
    folder, frames = frame_folder(tmp_path)
    out = tmp_path / "out"
    code = main(
        [
            "signatures",
            str(folder),
            "-o",
            str(out),
            "--centre",
            "50,40",
            "--radii",
            "10,35",
            "--sectors",
            "32",
            "--gaussian",
            "3,0.8",
            "--median",
            "0",
        ]
    )
    assert code == 0 and "wrote" in capsys.readouterr().out
    with np.load(out / "signatures.npz", allow_pickle=False) as z:
        assert sorted(z.files) == sorted(STORED_CAMERA_TYPES)
        cfg = SignatureConfig(
            centre=(50, 40),
            radii=(10, 35),
            sectors=32,
            gaussian_ksize=3,
            gaussian_sigma=0.8,
            median_ksize=0,
        )
        expect = camera_signatures(frames, cfg)
        for key in STORED_CAMERA_TYPES:
            assert z[key].dtype == np.float32 and z[key].shape == (5, 32)
            np.testing.assert_array_equal(z[key], expect[key])
    run = Run.load(out)
    assert run.frames is None and run.meta["signature_params"] == cfg.to_dict()
    np.testing.assert_allclose(run.odom[:, 0], np.arange(5) * 0.3)


def test_signatures_panorama_and_keep_frames(tmp_path):
    folder, frames = frame_folder(tmp_path, w=128)
    out = tmp_path / "pano"
    assert (
        main(
            [
                "signatures",
                str(folder),
                "-o",
                str(out),
                "--panorama",
                "20,60",
                "--sectors",
                "64",
                "--frames",
            ]
        )
        == 0
    )
    run = Run.load(out)
    np.testing.assert_array_equal(run.frames, frames)
    assert run.signatures["red"].shape == (5, 64)


def test_annulus_outside_the_frame_leaves_nothing(tmp_path, capsys):
    folder, _ = frame_folder(tmp_path)
    out = tmp_path / "out"
    code = main(["signatures", str(folder), "-o", str(out), "--radii", "10,60"])
    err = capsys.readouterr().err
    assert code == 2
    assert err.startswith("lostmetric signatures: error: ") and "annulus outside the frame" in err
    assert str(folder) in err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["src"]


def test_signatures_of_a_carmen_log(tmp_path):
    log = CARMEN / "aces-corrected.log.gz"
    if not log.exists():
        pytest.skip("../shared/data/carmen is absent")
    out = tmp_path / "aces"
    assert (
        main(["signatures", str(log), "-o", str(out), "--sectors", "90", "--pose", "odometry"]) == 0
    )
    with np.load(out / "signatures.npz", allow_pickle=False) as z:
        assert z.files == ["range", "range-sorted"] and z["range"].shape == (440, 90)
        # 180 beams into 90 sectors: each sector is the mean of its returns among two beams
        # (aces writes 50 m for no return), clipped to the 30 m maximum range
        scans = np.load(out / "scans.npz", allow_pickle=False)["ranges"]
        pairs = scans.reshape(440, 90, 2).astype(np.float64)
        hit = pairs < 50.0
        mean = np.minimum(pairs, 30.0).sum(axis=2, where=hit) / np.maximum(hit.sum(axis=2), 1)
        np.testing.assert_allclose(z["range"], np.where(hit.any(axis=2), mean, 30.0), rtol=1e-5)
        assert (np.diff(z["range-sorted"], axis=1) >= 0).all()


def test_inspect_json_of_a_run(tmp_path, capsys):
    folder, _ = frame_folder(tmp_path)
    main(["signatures", str(folder), "-o", str(tmp_path / "r"), "--radii", "10,35"])
    capsys.readouterr()
    assert main(["inspect", str(tmp_path / "r"), "--json"]) == 0
    info = json.loads(capsys.readouterr().out)
    assert set(info) == {
        "kind",
        "frames",
        "duration_s",
        "path_length_m",
        "signature_types",
        "topics",
        "time_source",
        "time_repairs",
        "dropped_frames",
        "warnings",
    }
    assert info["kind"] == "camera" and info["frames"] == 5 and info["topics"] == []
    assert info["duration_s"] == pytest.approx(0.8)
    assert info["path_length_m"] == pytest.approx(4 * 0.5)  # steps of (0.3, 0.4)
    assert info["signature_types"] == sorted(STORED_CAMERA_TYPES)


def test_inspect_bag_lists_topics(tmp_path, capsys):
    frames, t_img, t_odom, poses = scene(3)
    bag = write_bag(tmp_path / "b", 2, frames, t_img, t_odom, poses)
    assert main(["inspect", str(bag), "--json"]) == 0
    info = json.loads(capsys.readouterr().out)
    assert info["frames"] == 3 and info["kind"] == "camera"
    assert {t["topic"] for t in info["topics"]} == {"/camera", "/odom"}
    # two image topics: no run can be picked, but the topics are listed
    bag2 = write_bag(tmp_path / "b2", 1, frames, t_img, t_odom, poses, compressed=True)
    _add_second_camera(bag2, tmp_path)
    assert main(["inspect", str(tmp_path / "two.bag")]) == 0
    text = capsys.readouterr().out
    assert "/camera" in text and "/camera2" in text and "--image-topic" in text
    assert main(["inspect", str(tmp_path / "two.bag"), "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["frames"] is None
    assert main(["inspect", str(tmp_path / "two.bag"), "--image-topic", "/camera2", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["frames"] == 3
    assert main(["inspect", str(tmp_path / "two.bag"), "--image-topic", "/nope"]) == 2
    assert "no topic '/nope'" in capsys.readouterr().err


def _add_second_camera(bag: Path, tmp_path: Path) -> None:
    """Copy every message of ``bag`` into two.bag, with the images also on /camera2."""
    from rosbags.highlevel import AnyReader
    from rosbags.rosbag1 import Writer
    from rosbags.typesys import Stores, get_typestore

    store = get_typestore(Stores.ROS1_NOETIC)
    with AnyReader([bag]) as r, Writer(tmp_path / "two.bag") as w:
        conns = {}
        for c in r.connections:
            conns[c.topic] = w.add_connection(c.topic, c.msgtype, typestore=store)
            if c.topic == "/camera":
                conns["/camera2"] = w.add_connection("/camera2", c.msgtype, typestore=store)
        for c, t, raw in r.messages():
            w.write(conns[c.topic], t, raw)
            if c.topic == "/camera":
                w.write(conns["/camera2"], t, raw)


def test_inspect_figure(tmp_path, capsys):
    folder, _ = frame_folder(tmp_path)
    png = tmp_path / "fig.png"
    assert main(["inspect", str(folder), "-o", str(png), "--radii", "10,35"]) == 0
    img = cv2.imread(str(png))
    assert img is not None and img.shape[1] > img.shape[0] > 200
    out = capsys.readouterr().out
    assert "frames: 5" in out and "path length: 2.000 m" in out


@pytest.mark.parametrize("ros", [1, 2])
def test_signatures_of_a_bag_and_of_a_run_directory(tmp_path, ros):
    frames, t_img, t_odom, poses = scene(4)
    bag = write_bag(tmp_path / "b", ros, frames, t_img, t_odom, poses)
    args = ["--centre", "16,12", "--radii", "3,11", "--sectors", "16"]
    assert main(["signatures", str(bag), "-o", str(tmp_path / "r1"), "--frames", *args]) == 0
    assert main(["signatures", str(tmp_path / "r1"), "-o", str(tmp_path / "r2"), *args]) == 0
    cfg = SignatureConfig(centre=(16, 12), radii=(3, 11), sectors=16)
    expect = camera_signatures(frames, cfg)
    for out in ("r1", "r2"):
        run = Run.load(tmp_path / out)
        np.testing.assert_allclose(run.odom, poses[::4], atol=1e-9)
        assert run.meta["source"]["reader"] == "bag"
        for key in STORED_CAMERA_TYPES:
            np.testing.assert_array_equal(run.signatures[key], expect[key])


def test_inspect_warns_about_a_run_of_136_years(tmp_path, capsys):
    from lostmetric.sources.run import Run

    n = 20
    t = np.r_[np.arange(n - 1.0), 136 * 365.25 * 86400]  # a wrapped clock, as in a real log
    Run("old", t, np.zeros((n, 3)), signatures={"range": np.ones((n, 4))}, kind="laser").save(
        tmp_path / "old"
    )
    assert main(["inspect", str(tmp_path / "old"), "--json"]) == 0
    info = json.loads(capsys.readouterr().out)
    assert info["warnings"] == ["the run lasts 49674 days: its timestamps are probably wrong"]
    assert main(["inspect", str(tmp_path / "old")]) == 0
    assert "warning: the run lasts 49674 days" in capsys.readouterr().out


def test_a_run_directory_benches_like_any_recording(tmp_path, capsys, monkeypatch):
    log = CARMEN / "orebro-corrected.log.gz"
    if not log.exists():
        pytest.skip("../shared/data/carmen is absent")
    monkeypatch.setenv("LOSTMETRIC_HOME", str(tmp_path / "home"))
    assert main(["signatures", str(log), "-o", str(tmp_path / "run")]) == 0
    argv = ["bench", str(tmp_path / "run"), "--modules", "leader", "--n-grid", "8", "--jobs", "1"]
    argv += ["--no-refine"]
    assert main([*argv, "--no-report", "--out", str(tmp_path / "out")]) == 0
    rows = (tmp_path / "out" / "table2.csv").read_text().splitlines()
    assert sorted(r.split(",")[:3] for r in rows[1:]) == [
        ["range", "leader", "8"],
        ["range-sorted", "leader", "8"],
    ]


def test_a_dataset_names_its_run_folders_for_a_figure_and_its_missing_frames(tmp_path, capsys):
    """`inspect DATASET -o` asked for bag topics; `signatures DATASET` of a camera dataset made
    without frames pointed nowhere (session 23's docs audit)."""
    from bench_helpers import make_dataset

    ds = make_dataset(tmp_path / "ds")
    assert main(["inspect", str(ds), "-o", str(tmp_path / "f.png")]) == 2
    err = capsys.readouterr().err
    assert "-o draws one run, and the dataset holds 4 runs" in err
    assert f"name one of its run folders ({ds / 'train-0'}, ...)" in err
    assert not (tmp_path / "f.png").exists()
    assert main(["inspect", str(ds / "train-0"), "-o", str(tmp_path / "f.png")]) == 0
    assert cv2.imread(str(tmp_path / "f.png")) is not None
    capsys.readouterr()
    assert main(["signatures", str(ds), "-o", str(tmp_path / "again")]) == 2
    err = capsys.readouterr().err
    assert "has no frames to compute signatures from" in err
    assert "simulate --save-frames" in err and not (tmp_path / "again").exists()
