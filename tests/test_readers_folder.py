"""Folder runs: frames/ with poses.csv or a TUM trajectory."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import pytest

from lostmetric.errors import InputError
from lostmetric.sources.common import match_nearest, read_frames
from lostmetric.sources.detect import open_run, source_kind
from lostmetric.sources.folder import read_folder


def write_frames(
    folder: Path, frames: np.ndarray, names: list[str] | None = None, ext: str = ".png"
) -> list[Path]:
    (folder / "frames").mkdir(parents=True, exist_ok=True)
    paths = []
    for i, f in enumerate(frames):
        p = folder / "frames" / (names[i] if names else f"{i:04d}{ext}")
        cv2.imwrite(str(p), cv2.cvtColor(f, cv2.COLOR_RGB2BGR))
        paths.append(p)
    return paths


def rand_frames(n: int = 4, h: int = 20, w: int = 30, seed: int = 0) -> np.ndarray:
    return np.random.default_rng(seed).integers(0, 256, (n, h, w, 3), dtype=np.uint8)


def test_poses_csv_in_file_order(tmp_path):
    frames = rand_frames()
    write_frames(tmp_path, frames)
    (tmp_path / "poses.csv").write_text(
        "t,x,y,theta\n0.0,0,0,0\n0.5,1,0,0.1\n1.0,2,0,0.2\n1.5,2,1,1.5\n"
    )
    run = read_folder(tmp_path)
    np.testing.assert_array_equal(run.frames, frames)
    np.testing.assert_allclose(run.odom[:, 2], [0, 0.1, 0.2, 1.5])
    assert run.path_length_m == pytest.approx(3.0) and run.duration_s == pytest.approx(1.5)
    assert source_kind(tmp_path) == "folder" and len(open_run(tmp_path)) == 4


def test_poses_csv_with_frame_column(tmp_path):
    frames = rand_frames(3)
    write_frames(tmp_path, frames, names=["c.png", "a.png", "b.png"])
    (tmp_path / "poses.csv").write_text("t,x,y,theta,frame\n0,0,0,0,b.png\n1,1,0,0,c.png\n")
    run = read_folder(tmp_path)
    np.testing.assert_array_equal(run.frames, frames[[2, 0]])


def test_a_frame_named_by_two_poses_is_refused(tmp_path):
    """Every row naming 0000.png gave a run of one image repeated (session 23's audit)."""
    write_frames(tmp_path, rand_frames(3))
    rows = "".join(f"{i},{i},0,0,0000.png\n" for i in range(3))
    (tmp_path / "poses.csv").write_text("t,x,y,theta,frame\n" + rows)
    with pytest.raises(InputError, match=r"'0000.png' is named again \(first by pose 0\)") as err:
        read_folder(tmp_path)
    assert err.value.where == "pose 1"


def test_tum_with_numeric_names(tmp_path):
    frames = rand_frames(3)
    write_frames(tmp_path, frames, names=["10.00.png", "10.50.png", "11.02.png"])
    yaw = np.array([0.3, -2.0, 3.0, 1.0])
    q = np.column_stack([np.zeros(4), np.zeros(4), np.sin(yaw / 2), np.cos(yaw / 2)])
    lines = ["# timestamp tx ty tz qx qy qz qw"]
    for i, (t, qq) in enumerate(zip([9.99, 10.51, 11.0, 20.0], q, strict=True)):
        lines.append(f"{t} {i} {2 * i} 0.5 " + " ".join(f"{v:.12f}" for v in qq))
    (tmp_path / "poses.txt").write_text("\n".join(lines) + "\n")
    run = read_folder(tmp_path, tolerance=0.05)
    np.testing.assert_allclose(run.t, [10.0, 10.5, 11.02])
    np.testing.assert_allclose(run.odom, [[0, 0, 0.3], [1, 2, -2.0], [2, 4, 3.0]], atol=1e-9)
    np.testing.assert_array_equal(run.frames, frames)


def test_tum_with_frames_csv_and_dropped_frames(tmp_path):
    frames = rand_frames(3)
    write_frames(tmp_path, frames)
    (tmp_path / "frames.csv").write_text("frame,t\n0000.png,1.0\n0001.png,2.0\n0002.png,9.0\n")
    (tmp_path / "traj.tum").write_text("1.01 0 0 0 0 0 0 1\n2.0 1 0 0 0 0 0 1\n")
    run = read_folder(tmp_path)
    assert len(run) == 2 and run.meta["source"]["dropped_frames"] == 1


def test_match_nearest():
    keep, idx = match_nearest(np.array([0.0, 1.0, 1.6, 5.0]), np.array([0.1, 1.5, 2.0]), 0.2)
    np.testing.assert_array_equal(keep, [0, 2])
    np.testing.assert_array_equal(idx, [0, 1])


def test_jpeg_frames(tmp_path):
    frames = np.full((2, 16, 16, 3), 128, np.uint8)
    write_frames(tmp_path, frames, ext=".jpg")
    (tmp_path / "poses.csv").write_text("t,x,y,theta\n0,0,0,0\n1,0,0,0\n")
    run = read_folder(tmp_path)
    assert np.abs(run.frames.astype(int) - 128).max() <= 2


# ------------------------------------------------------------------ bad input
def _good(tmp_path: Path, n: int = 3) -> Path:
    write_frames(tmp_path, rand_frames(n))
    rows = "".join(f"{i},{i},0,0\n" for i in range(n))
    (tmp_path / "poses.csv").write_text("t,x,y,theta\n" + rows)
    return tmp_path


@pytest.mark.parametrize("ext", [".png", ".jpg"])
def test_truncated_image(tmp_path, ext):
    paths = write_frames(tmp_path, rand_frames(3), ext=ext)
    data = paths[1].read_bytes()
    paths[1].write_bytes(data[: len(data) // 2])
    (tmp_path / "poses.csv").write_text("t,x,y,theta\n0,0,0,0\n1,0,0,0\n2,0,0,0\n")
    with pytest.raises(InputError, match=rf"0001{ext}: frame 1: truncated"):
        read_folder(tmp_path)


def test_frames_of_different_sizes(tmp_path):
    write_frames(tmp_path, rand_frames(2))
    cv2.imwrite(str(tmp_path / "frames" / "0002.png"), np.zeros((10, 10, 3), np.uint8))
    (tmp_path / "poses.csv").write_text("t,x,y,theta\n0,0,0,0\n1,0,0,0\n2,0,0,0\n")
    with pytest.raises(InputError, match=r"0002.png: frame 2: frame size 10x10 differs"):
        read_folder(tmp_path)


def test_nan_pose(tmp_path):
    _good(tmp_path)
    (tmp_path / "poses.csv").write_text("t,x,y,theta\n0,0,0,0\n1,nan,0,0\n2,0,0,0\n")
    with pytest.raises(InputError, match=r"poses.csv: line 3: x is not finite"):
        read_folder(tmp_path)


def test_timestamps_backwards(tmp_path):
    _good(tmp_path)
    (tmp_path / "poses.csv").write_text("t,x,y,theta\n0,0,0,0\n2,0,0,0\n1,0,0,0\n")
    with pytest.raises(InputError, match=r"poses.csv: line 4: timestamps go backwards"):
        read_folder(tmp_path)


def test_tum_never_overlapping(tmp_path):
    write_frames(tmp_path, rand_frames(2), names=["1.0.png", "2.0.png"])
    (tmp_path / "poses.txt").write_text("100 0 0 0 0 0 0 1\n101 0 0 0 0 0 0 1\n")
    with pytest.raises(InputError, match="poses.txt: .*never come within"):
        read_folder(tmp_path)


@pytest.mark.parametrize(
    ("content", "where", "message"),
    [
        ("1 2 3\n", "line 1", "8 fields"),
        ("0 0 0 0 0 0 0 1\n1 0 0 0 0 0 0 0\n", "line 2", "quaternion is zero"),
        ("0 0 0 0 0 0 0 1\n# c\n0 1 0 0 0 0 0 1\n", "line 3", "backwards"),
        ("0 a 0 0 0 0 0 1\n", "line 1", "x is not a number"),
    ],
)
def test_bad_tum(tmp_path, content, where, message):
    write_frames(tmp_path, rand_frames(1), names=["0.0.png"])
    (tmp_path / "poses.txt").write_text(content)
    with pytest.raises(InputError, match=rf"poses.txt: {where}: .*{message}"):
        read_folder(tmp_path)


def test_other_folder_errors(tmp_path):
    _good(tmp_path)
    (tmp_path / "poses.csv").write_text("t,x,y\n0,0,0\n")
    with pytest.raises(InputError, match="line 1: header"):
        read_folder(tmp_path)
    (tmp_path / "poses.csv").write_text("t,x,y,theta\n0,0,0,0\n")
    with pytest.raises(InputError, match="3 frames in frames/ but 1 poses"):
        read_folder(tmp_path)
    (tmp_path / "poses.csv").write_text("t,x,y,theta,frame\n0,0,0,0,zz.png\n")
    with pytest.raises(InputError, match="'zz.png' not in frames/"):
        read_folder(tmp_path)
    (tmp_path / "poses.csv").write_text("t,x,y,theta\n0,0,0\n")
    with pytest.raises(InputError, match="line 2: expected 4 fields"):
        read_folder(tmp_path)
    with pytest.raises(InputError, match="not a PNG or JPEG"):
        (tmp_path / "x.png").write_bytes(b"hello")
        read_frames([tmp_path / "x.png"])
    with pytest.raises(InputError, match="not found"):
        source_kind(tmp_path / "nope")
