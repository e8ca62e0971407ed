"""Inputs from session 23's bad-input audit: special files, strict numbers, tracebacks."""

from __future__ import annotations

import os
import sys
from pathlib import Path

import numpy as np
import pytest

from lostmetric.cli import main
from lostmetric.criteria import LostCriteria
from lostmetric.errors import InputError, parse_float
from lostmetric.sources.common import read_frames
from lostmetric.sources.run import Run

sys.path.insert(0, str(Path(__file__).parent))
from test_readers_folder import rand_frames, write_frames  # noqa: E402


@pytest.mark.parametrize("kind", ["fifo", "devzero"])
def test_a_frame_that_is_a_fifo_or_a_device_is_refused_naming_it(tmp_path, kind):
    """A FIFO frame hung the reader; a frame linked to /dev/zero ate all memory."""
    paths = write_frames(tmp_path, rand_frames(4))
    paths[2].unlink()
    if kind == "fifo":
        os.mkfifo(paths[2])
    else:
        paths[2].symlink_to("/dev/zero")
    with pytest.raises(InputError) as err:
        read_frames(paths)
    assert err.value.source == str(paths[2]) and err.value.where == "frame 2"
    assert "not a regular file" in err.value.what


def test_a_run_file_linked_to_a_device_is_refused(tmp_path):
    rng = np.random.default_rng(0)
    Run("r", np.arange(5.0), rng.normal(size=(5, 3)), signatures={"red": np.ones((5, 4))}).save(
        tmp_path / "r"
    )
    npz = tmp_path / "r" / "signatures.npz"
    npz.unlink()
    npz.symlink_to("/dev/zero")
    with pytest.raises(InputError, match="not a regular file") as err:
        Run.load(tmp_path / "r")
    assert err.value.source == str(npz)


def test_a_signature_of_no_sectors_is_refused():
    """It passed the checks and crashed the dataset's alignment (an FFT of 0 points)."""
    with pytest.raises(InputError, match=r"sectors >= 1, got \(5, 0\)"):
        Run("r", np.arange(5.0), np.zeros((5, 3)), signatures={"red": np.zeros((5, 0))})


@pytest.mark.parametrize("text", ["1_0", "٣", "１"])
def test_numbers_python_reads_but_a_file_or_option_should_not(text):
    """``float`` reads ``1_0`` as 10 and non-ASCII digits as digits."""
    with pytest.raises(InputError, match="is not a number"):
        parse_float(text, "x", "f.csv", 3)
    with pytest.raises(InputError, match="must be a number"):
        LostCriteria().with_overrides([f"omega={text}"])
    assert main(["starmaze", "--arms", text]) == 2
    assert parse_float("1e1", "x") == LostCriteria().with_overrides(["omega=10"]).omega == 10


def test_a_criterion_given_twice_is_refused_and_the_known_names_are_the_papers():
    with pytest.raises(InputError, match="criterion omega is given twice"):
        LostCriteria().with_overrides(["omega=5", "omega=6"])
    with pytest.raises(InputError, match="given twice"):
        LostCriteria().with_overrides({"lambda": 1, "lam": 2})
    with pytest.raises(InputError, match="known: lambda, omega, t_lambda, t_theta, t_w, theta"):
        LostCriteria().with_overrides(["lamda=1"])


def test_ctrl_c_while_the_commands_load_is_one_line(monkeypatch, capsys):
    """It printed a 60-line KeyboardInterrupt traceback in the first second or two."""
    import lostmetric.cli as cli

    def interrupted():
        raise KeyboardInterrupt

    monkeypatch.setattr(cli, "build_parser", interrupted)
    assert main(["evaluate", "x.csv"]) == 130
    assert capsys.readouterr().err == "lostmetric: interrupted\n"


def test_a_storage_url_without_its_database_driver_is_refused_up_front(monkeypatch):
    """Optuna raised a bare ImportError once the dataset had been made."""
    from sqlalchemy.engine import make_url

    from lostmetric.benchmark.search import check_storage

    dialect = make_url("postgresql://u@127.0.0.1:1/db").get_dialect()

    def missing(cls):
        raise ModuleNotFoundError("No module named 'psycopg'")

    monkeypatch.setattr(dialect, "import_dbapi", classmethod(missing))
    with pytest.raises(InputError, match="the postgresql database driver is not installed"):
        check_storage("postgresql://u@127.0.0.1:1/db")


def test_a_pose_beyond_the_coordinate_limit_is_refused_when_read_naming_the_source(tmp_path):
    """inspect, dataset and signatures took 1e300 m (a path length of 2e+300); bench refused
    it only later, in a test run."""
    from lostmetric.sources.detect import open_run

    with pytest.raises(InputError, match=r"pose \(1e\+300, 0\) lies beyond ±1e\+07 m") as err:
        Run("r", np.arange(3.0), [[0, 0, 0], [1e300, 0, 0], [1, 0, 0]])
    assert err.value.where == "frame 1"
    write_frames(tmp_path, rand_frames(3))
    (tmp_path / "poses.csv").write_text("t,x,y,theta\n0,0,0,0\n1,2e7,0,0\n2,1,0,0\n")
    with pytest.raises(InputError, match="lies beyond") as err:
        open_run(tmp_path)
    assert err.value.source == str(tmp_path) and err.value.where == "frame 1"
    Run("r", np.arange(2.0), [[1e7, -1e7, 0], [0, 0, 1e9]])  # at the limit; theta is free


def test_a_csv_field_over_the_csv_limit_names_its_line(tmp_path):
    from lostmetric.formats import read_path_csv

    p = tmp_path / "long.csv"
    p.write_text("t,x,y,theta,class\n0,0,0,0,1\n1,0.1,0,0," + "9" * 200_000 + "\n")
    with pytest.raises(InputError, match="field larger than field limit") as err:
        read_path_csv(p)
    assert err.value.where == "line 3"


def test_a_json_key_given_twice_is_refused(tmp_path):
    """Python keeps the last of a repeated key, which hid an edit of run.json gone wrong."""
    from lostmetric.jsonfile import parse_json

    assert parse_json('{"a": 1, "b": {"a": 2}}') == {"a": 1, "b": {"a": 2}}  # nested: fine
    with pytest.raises(InputError, match="key 'a' appears twice in one object"):
        parse_json('{"a": 1, "b": 2, "a": 3}', "f.json")


def test_one_path_file_given_twice_is_refused(tmp_path, capsys):
    p = tmp_path / "p.csv"
    p.write_text("t,x,y,theta,class\n" + "".join(f"{i},{i * 0.1},0,0,{i % 3}\n" for i in range(40)))
    assert main(["evaluate", str(p), str(tmp_path / "." / "p.csv")]) == 2
    assert "p.csv: is given twice" in capsys.readouterr().err


def test_a_16_bit_png_of_8_bit_values_is_refused_and_a_true_one_is_read(tmp_path):
    """It read as black: all-zero signatures without a word (session 23's audit)."""
    import cv2

    low = np.random.default_rng(0).integers(0, 256, (8, 10, 3)).astype(np.uint16)
    cv2.imwrite(str(tmp_path / "low.png"), low)
    with pytest.raises(InputError, match="16-bit PNG whose values all lie below 256") as err:
        read_frames([tmp_path / "low.png"])
    assert err.value.where == "frame 0"
    cv2.imwrite(str(tmp_path / "full.png"), low * 257)  # 0-255 spread over 0-65535
    np.testing.assert_array_equal(read_frames([tmp_path / "full.png"])[0], low[..., ::-1])
