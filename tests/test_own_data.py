"""docs/own-data.md, run as written: a ROS 2 bag (rosbags), frame folders and a Carmen log."""

from __future__ import annotations

import re
import shlex
import shutil
from pathlib import Path

import numpy as np
import pytest

from lostmetric.cli import main
from test_readers_bag import write_bag
from test_readers_folder import write_frames

ROOT = Path(__file__).resolve().parents[1]
DOC = ROOT / "docs" / "own-data.md"
ACES = ROOT / ".." / "shared" / "data" / "carmen" / "aces-corrected.log.gz"
WALLS = np.array([[220, 40, 40], [40, 200, 60], [50, 60, 230], [230, 220, 50]], float)


def loop_recording(n: int = 240, seed: int = 0, size: int = 40):
    """A robot circling a 4 m x 3 m room at 0.25 m/s, 5 Hz, seeing four coloured walls.

    Returns times (s), poses (x, y metres, yaw radians) and RGB frames (n, size, size, 3), whose
    sector at image angle a shows the wall in world direction yaw + a, darker further away.
    """
    rng = np.random.default_rng(seed)
    t = np.arange(n) * 0.2
    s = 0.05 * np.arange(n)
    ang = s / 1.6 + seed
    x, y = 2.0 + 1.4 * np.cos(ang), 1.5 + 0.9 * np.sin(ang)
    yaw = ang + np.pi / 2
    c = (size - 1) / 2
    yy, xx = np.mgrid[:size, :size]
    pix = np.arctan2(yy - c, xx - c)
    frames = np.empty((n, size, size, 3), np.uint8)
    for i in range(n):
        bearing = np.mod(pix + yaw[i], 2 * np.pi)
        dx, dy = np.cos(bearing), np.sin(bearing)
        with np.errstate(divide="ignore"):
            tx = np.where(dx > 0, (4.0 - x[i]) / dx, -x[i] / np.where(dx < 0, dx, -1))
            ty = np.where(dy > 0, (3.0 - y[i]) / dy, -y[i] / np.where(dy < 0, dy, -1))
        wall = np.where(tx < ty, np.where(dx > 0, 0, 2), np.where(dy > 0, 1, 3))
        dist = np.minimum(tx, ty)
        img = WALLS[wall] * (1.2 / (1 + 0.3 * dist))[..., None]
        img += rng.normal(0, 3, img.shape)
        frames[i] = np.clip(img, 0, 255).astype(np.uint8)
    return t, np.c_[x, y, yaw], frames


def write_folder(path: Path, seed: int, turned: bool = False) -> Path:
    """`loop_recording` as a frame folder; ``turned``: frames 150-199 are 0-49 turned 90 deg."""
    t, poses, frames = loop_recording(seed=seed)
    if turned:
        frames[150:200] = np.rot90(frames[0:50], k=1, axes=(1, 2))
    write_frames(path, frames)
    rows = "\n".join(
        f"{a:.3f},{p[0]:.6f},{p[1]:.6f},{p[2]:.6f}" for a, p in zip(t, poses, strict=True)
    )
    (path / "poses.csv").write_text("t,x,y,theta\n" + rows + "\n")
    return path


def blocks(need: str) -> list[list[str]]:
    """The ``lostmetric`` command lines of the doc's shell blocks marked ``# needs: NEED``."""
    out = []
    for body in re.findall(r"```sh\n(.*?)```", DOC.read_text(), flags=re.S):
        lines = body.strip().splitlines()
        if lines and lines[0] == f"# needs: {need}":
            out += [shlex.split(ln)[1:] for ln in lines[1:] if ln.startswith("lostmetric ")]
    return out


def run_doc(need: str, capsys) -> None:
    commands = blocks(need)
    assert commands, f"no '# needs: {need}' commands in {DOC}"
    for argv in commands:
        code = main(argv)
        out = capsys.readouterr()
        assert code == 0, f"lostmetric {' '.join(argv)} failed: {out.err}"


@pytest.fixture
def workdir(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("LOSTMETRIC_HOME", str(tmp_path / "home"))
    return tmp_path


def test_tutorial_on_a_ros2_bag(workdir, capsys):
    t, poses, frames = loop_recording()
    write_bag(workdir / "my-robot-bag", 2, frames, t, t, poses)
    run_doc("bag", capsys)
    two = (workdir / "my-robot-bench" / "table2.csv").read_text()
    assert two == (workdir / "my-robot-direct" / "table2.csv").read_text()
    assert len(two.splitlines()) == 1 + 24  # 6 camera types x 4 modules
    assert (workdir / "my-robot-bench" / "report.html").is_file()


def test_tutorial_on_frame_folders(workdir, capsys):
    write_folder(workdir / "my-run", 0)
    write_folder(workdir / "my-run-2", 1)
    run_doc("folder", capsys)
    two = (workdir / "my-run-bench" / "table2.csv").read_text()
    assert two == (workdir / "my-run-direct" / "table2.csv").read_text()
    settings = __import__("json").loads((workdir / "my-run-bench" / "settings.json").read_text())
    assert settings["signatures aligned"] is True
    assert settings["signature params"]["sectors"] == 32
    assert settings["signature params"]["radii"] == [8.0, 18.0]
    assert main(["inspect", "two-runs-ds", "--json"]) == 0
    info = __import__("json").loads(capsys.readouterr().out)
    assert [(r["name"], r["part"], r["frames"]) for r in info["runs"]] == [
        ("train-0", "train", 240),
        ("test-0", "test", 240),
    ]


def test_tutorial_on_a_carmen_log(workdir, capsys):
    if not ACES.exists():
        pytest.skip("../shared/data/carmen is absent")
    shutil.copy(ACES, workdir / "my-building.log.gz")
    run_doc("carmen", capsys)
    two = (workdir / "my-building-bench" / "table2.csv").read_text()
    assert two == (workdir / "my-building-direct" / "table2.csv").read_text()
    rows = two.splitlines()
    assert len(rows) == 1 + 4 and {r.split(",")[0] for r in rows[1:]} == {"range", "range-sorted"}


def test_tutorial_on_features_of_your_own(workdir, capsys):
    """The Python block writes a run of 64-dimensional features; dataset and bench take it,
    and the features come through unshifted."""
    import csv

    import numpy as np

    t, poses, _ = loop_recording()
    rows = "\n".join(f"{a},{p[0]},{p[1]},{p[2]}" for a, p in zip(t, poses, strict=True))
    (workdir / "poses.csv").write_text("t,x,y,theta\n" + rows + "\n")
    rng = np.random.default_rng(0)
    features = np.sin(poses[:, :1] * rng.uniform(1, 9, 64)) + rng.normal(0, 0.01, (len(t), 64))
    np.save(workdir / "features.npy", features.astype(np.float32))
    (code,) = re.findall(r"```python\n(.*?)```", DOC.read_text(), flags=re.S)
    exec(compile(code, str(DOC), "exec"), {})
    run_doc("features", capsys)
    from lostmetric.sources.run import Dataset

    ds = Dataset.load(workdir / "my-features-ds")
    kept = np.concatenate([r.signatures["mynet"] for r in ds.runs])
    assert np.array_equal(kept, features.astype(np.float32)[: len(kept)])
    with open(workdir / "my-features-bench" / "table2.csv") as f:
        table = list(csv.DictReader(f))
    assert [r["signature"] for r in table] == ["mynet"] * 4 and all(r["rmse"] for r in table)


def test_a_test_recording_equal_to_a_training_one_is_warned_about(workdir, capsys):
    import shutil as _shutil

    a = write_folder(workdir / "a", 0)
    b = write_folder(workdir / "b", 1)
    _shutil.copytree(a, workdir / "a-copy")
    argv = ["dataset", "--train", str(a), "--test", str(b), "--radii", "8,18", "--json", "-o"]
    assert main([*argv[:4], str(workdir / "a-copy"), *argv[4:], "same"]) == 0
    same = __import__("json").loads(capsys.readouterr().out)["warnings"]
    assert any("holds the same data as training recording" in w for w in same), same
    assert main([*argv, "apart"]) == 0
    apart = __import__("json").loads(capsys.readouterr().out)["warnings"]
    assert not any("same data" in w for w in apart), apart


@pytest.mark.parametrize(
    ("parts", "twice"),
    [
        (["--train", "a", "--test", "b", "./b"], "./b"),  # test-0 and test-1 were one run
        (["--train", "a", "--test", "a"], "a"),
        (["--train", "a", "a", "--test", "b"], "a"),
    ],
)
def test_a_recording_given_twice_is_refused_naming_it(workdir, capsys, parts, twice):
    write_folder(workdir / "a", 0)
    write_folder(workdir / "b", 1)
    assert main(["dataset", *parts, "--radii", "8,18", "-o", "twice"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("lostmetric dataset: error: ") and err.count("\n") == 1
    assert f"error: {twice}: is given twice: each recording makes one run" in err
    assert not (workdir / "twice").exists()


def test_build_dataset_refuses_a_recording_given_twice_too(workdir):
    from lostmetric.benchmark.datasets import build_dataset
    from lostmetric.errors import InputError

    write_folder(workdir / "a", 0)
    write_folder(workdir / "b", 1)
    with pytest.raises(InputError, match=r"^\./b: is given twice: each recording makes one run"):
        build_dataset(["a"], ["b", "./b"], out=workdir / "twice")
    assert not (workdir / "twice").exists()


def test_camera_recordings_are_cyclically_aligned_as_paper_section_5_says(workdir, capsys):
    """A training view seen again turned by 90 degrees gets the same aligned signature."""
    from lostmetric.signatures import align_signatures
    from lostmetric.sources.run import Dataset

    write_folder(workdir / "turned", 0, turned=True)
    common = ["--radii", "8,18", "--sectors", "32", "--split", "index", "--test-runs", "1"]
    assert main(["dataset", "turned", "--out", "on", *common]) == 0
    assert main(["dataset", "turned", "--out", "off", "--no-align", *common]) == 0
    capsys.readouterr()
    on, off = Dataset.load(workdir / "on"), Dataset.load(workdir / "off")
    assert on.meta["aligned"] is True and off.meta["aligned"] is False
    for kind in ("red", "green", "blue", "intensity"):
        raw = [r.signatures[kind] for r in (off.train[0], off.test[0])]
        got = [r.signatures[kind] for r in (on.train[0], on.test[0])]
        for a, b in zip(raw, got, strict=True):  # each row shifted to the first training one
            np.testing.assert_array_equal(b, align_signatures(a, raw[0][0])[0])
        seen, again = got[0][:50], got[1][150 - 96 : 200 - 96]
        np.testing.assert_allclose(again, seen, atol=0.5)  # the turn undone
        assert np.abs(raw[1][150 - 96 : 200 - 96] - raw[0][:50]).max() > 20  # and it mattered


def test_a_run_directory_of_signatures_is_used_as_it_is(workdir, capsys):
    """`lostmetric signatures` writes no frames by default; `dataset` then keeps its signatures
    (before, it tried to compute them again and failed for want of frames)."""
    from lostmetric.sources.run import Dataset, Run

    write_folder(workdir / "my-run", 0)
    assert (
        main(["signatures", "my-run", "-o", "sig-run", "--radii", "8,18", "--sectors", "32"]) == 0
    )
    argv = ["dataset", "sig-run", "--out", "ds", "--split", "index", "--no-align"]
    assert main(argv) == 0
    run, ds = Run.load(workdir / "sig-run"), Dataset.load(workdir / "ds")
    joined = np.concatenate([r.signatures["blue"] for r in ds.runs])
    np.testing.assert_array_equal(joined, run.signatures["blue"])
    assert main(["dataset", "sig-run", "--out", "ds2", "--sectors", "64"]) == 2
    assert "--sectors has no effect here: sig-run holds signatures" in capsys.readouterr().err
