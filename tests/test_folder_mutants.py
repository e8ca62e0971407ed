"""`read_folder`: which pose file is chosen, how frames are ordered and matched to poses, what
the source metadata records, and the exact place named by each refusal."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

from lostmetric.errors import InputError
from lostmetric.sources.folder import read_folder

sys.path.insert(0, str(Path(__file__).parent))
from test_readers_folder import rand_frames, write_frames  # noqa: E402


def _refusal(folder: Path, **kw) -> str:
    with pytest.raises(InputError) as info:
        read_folder(folder, **kw)
    return str(info.value)


# ---------------------------------------------------------------------------- poses.csv
def test_comments_blank_lines_and_spaces_in_poses_csv(tmp_path):
    write_frames(tmp_path, rand_frames(2))
    (tmp_path / "poses.csv").write_text(
        " t , x , y , theta \n# a comment\n\n0, 1, 2, 0.5\n  # indented comment\n1, 3, 4, 0.25\n"
    )
    run = read_folder(tmp_path)
    np.testing.assert_array_equal(run.t, [0.0, 1.0])
    np.testing.assert_array_equal(run.odom, [[1, 2, 0.5], [3, 4, 0.25]])


def test_a_row_longer_than_the_header_is_refused(tmp_path):
    write_frames(tmp_path, rand_frames(2))
    (tmp_path / "poses.csv").write_text("t,x,y,theta\n0,0,0,0\n1,0,0,0,9\n")
    assert _refusal(tmp_path) == f"{tmp_path / 'poses.csv'}: line 3: expected 4 fields, got 5"


def test_a_pose_file_without_rows_is_refused(tmp_path):
    write_frames(tmp_path, rand_frames(1))
    (tmp_path / "poses.csv").write_text("t,x,y,theta\n# nothing yet\n")
    assert _refusal(tmp_path) == f"{tmp_path / 'poses.csv'}: no poses"


def test_the_frame_column_orders_the_frames_and_names_a_missing_one(tmp_path):
    frames = rand_frames(3)
    write_frames(tmp_path, frames, names=["a.png", "b.png", "c.png"])
    (tmp_path / "poses.csv").write_text("t,x,y,theta,frame\n0,0,0,0,c.png\n1,1,0,0,a.png\n")
    run = read_folder(tmp_path)
    np.testing.assert_array_equal(run.frames, frames[[2, 0]])
    assert run.meta["source"]["frame_files"] == ["c.png", "a.png"]
    (tmp_path / "poses.csv").write_text("t,x,y,theta,frame\n0,0,0,0,a.png\n1,1,0,0,zz.png\n")
    assert _refusal(tmp_path) == (
        f"{tmp_path / 'poses.csv'}: pose 1: frame file 'zz.png' not in frames/"
    )


def test_frames_with_upper_case_suffixes_are_frames(tmp_path):
    frames = rand_frames(2)
    write_frames(tmp_path, frames, names=["0.PNG", "1.JPG"])
    (tmp_path / "POSES.CSV").write_text("t,x,y,theta\n0,0,0,0\n1,1,0,0\n")
    run = read_folder(tmp_path, poses=tmp_path / "POSES.CSV")
    assert run.meta["source"]["frame_files"] == ["0.PNG", "1.JPG"]
    np.testing.assert_array_equal(run.frames[0], frames[0])


def test_without_loading_the_frames_are_only_listed(tmp_path):
    write_frames(tmp_path, rand_frames(2))
    (tmp_path / "poses.csv").write_text("t,x,y,theta\n0,0,0,0\n1,1,0,0\n")
    run = read_folder(tmp_path, load_frames=False)
    assert run.frames is None
    assert run.meta["source"]["frame_files"] == ["0000.png", "0001.png"]


def test_poses_csv_is_chosen_before_poses_txt(tmp_path):
    write_frames(tmp_path, rand_frames(2), names=["1.0.png", "2.0.png"])
    (tmp_path / "poses.csv").write_text("t,x,y,theta\n0,5,0,0\n1,6,0,0\n")
    (tmp_path / "poses.txt").write_text("1.0 7 0 0 0 0 0 1\n2.0 8 0 0 0 0 0 1\n")
    run = read_folder(tmp_path)
    assert run.meta["source"]["poses"] == "poses.csv"
    np.testing.assert_array_equal(run.odom[:, 0], [5, 6])


# --------------------------------------------------------------------------------- TUM
def _tum(rows) -> str:
    return "".join(f"{t} {x} 0 0 0 0 0 1\n" for t, x in rows)


def test_frames_are_put_in_time_order_not_name_order(tmp_path):
    """By name "10.0.png" sorts before "9.5.png"."""
    frames = rand_frames(3)
    write_frames(tmp_path, frames, names=["9.5.png", "10.0.png", "11.5.png"])
    (tmp_path / "poses.txt").write_text(_tum([(9.5, 1), (10.0, 2), (11.5, 3)]))
    run = read_folder(tmp_path)
    np.testing.assert_array_equal(run.t, [9.5, 10.0, 11.5])
    np.testing.assert_array_equal(run.odom[:, 0], [1, 2, 3])
    np.testing.assert_array_equal(run.frames, frames)
    assert run.meta["source"]["frame_files"] == ["9.5.png", "10.0.png", "11.5.png"]


def test_a_tum_file_may_separate_fields_by_commas(tmp_path):
    write_frames(tmp_path, rand_frames(1), names=["1.0.png"])
    (tmp_path / "poses.txt").write_text("1.0, 4, 5, 0, 0, 0, 0, 1\n")
    np.testing.assert_array_equal(read_folder(tmp_path).odom, [[4, 5, 0]])


def test_two_frames_with_one_timestamp_name_the_second(tmp_path):
    write_frames(tmp_path, rand_frames(3), names=["1.0.png", "1.00.png", "2.0.png"])
    (tmp_path / "poses.txt").write_text(_tum([(1.0, 0), (2.0, 1)]))
    assert _refusal(tmp_path) == f"{tmp_path / 'frames' / '1.00.png'}: two frames share a timestamp"


def test_frames_csv_names_a_frame_without_a_time_and_a_short_row(tmp_path):
    write_frames(tmp_path, rand_frames(2))
    (tmp_path / "traj.tum").write_text(_tum([(1.0, 0), (2.0, 1)]))
    table = tmp_path / "frames.csv"
    table.write_text("frame,t\n0000.png,1.0\n")
    assert _refusal(tmp_path) == f"{table}: no timestamp for frame '0001.png'"
    table.write_text("t,frame\n1.0,0000.png\n2.0\n")
    assert _refusal(tmp_path) == f"{table}: line 3: expected 2 fields"


def test_dropped_frames_are_counted(tmp_path):
    names = ["1.0.png", "2.0.png", "3.0.png", "9.0.png", "10.0.png"]
    write_frames(tmp_path, rand_frames(5), names=names)
    (tmp_path / "poses.txt").write_text(_tum([(1.02, 0), (3.0, 1)]))
    run = read_folder(tmp_path, tolerance=0.05)
    assert run.meta["source"]["dropped_frames"] == 3
    assert run.meta["source"]["frame_files"] == ["1.0.png", "3.0.png"]
    np.testing.assert_array_equal(run.t, [1.0, 3.0])
