"""`lostmetric.atomic`: what an atomic write leaves on disk (contents, modes, no leftovers),
which errors name the target rather than our temporary name, and what the sweep of a killed
run's leftovers removes, puts back or keeps."""

from __future__ import annotations

import errno
import os
import stat
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from lostmetric.atomic import atomic_dir, atomic_path, check_dir_target, sweep_stale, write_text
from lostmetric.errors import InputError


@pytest.fixture
def umask_022():
    old = os.umask(0o022)
    yield
    os.umask(old)


def _dead_pid() -> int:
    proc = subprocess.Popen([sys.executable, "-c", "pass"])
    proc.wait()
    return proc.pid


def _mode(path: Path) -> int:
    return stat.S_IMODE(path.stat().st_mode)


# ------------------------------------------------------------------------------ atomic_path
def test_write_text_leaves_the_text_under_the_target_name_only(tmp_path, umask_022):
    target = tmp_path / "out" / "a.txt"
    write_text(target, "ünïcode\n")
    assert target.read_bytes() == "ünïcode\n".encode()
    assert os.listdir(target.parent) == ["a.txt"]
    # mkstemp makes 0600 files; the result has the mode of a plain open(): 0666 less the umask
    assert _mode(target) == 0o644


def test_write_text_replaces_a_previous_file(tmp_path):
    target = tmp_path / "a.txt"
    target.write_text("old")
    write_text(target, "new")
    assert target.read_text() == "new"
    assert os.listdir(tmp_path) == ["a.txt"]


def test_writing_over_a_file_keeps_its_mode(tmp_path, umask_022):
    """As ``open(path, "w")`` does: results a user made private stay private."""
    target = tmp_path / "table2.csv"
    target.write_text("old")
    os.chmod(target, 0o600)
    write_text(target, "new")
    assert target.read_text() == "new" and _mode(target) == 0o600
    os.chmod(target, 0o640)
    with atomic_path(target) as tmp:
        np.save(tmp, np.arange(3))
    assert _mode(target) == 0o640


@pytest.fixture
def disk_events(monkeypatch):
    """The fsyncs (of the path each descriptor names) and renames (to their target), in order."""
    from lostmetric import atomic

    events = []
    real_fsync, real_replace = os.fsync, os.replace
    monkeypatch.setattr(
        os,
        "fsync",
        lambda fd: events.append(("fsync", os.readlink(f"/proc/self/fd/{fd}"))) or real_fsync(fd),
    )
    monkeypatch.setattr(
        atomic.os, "replace", lambda a, b: events.append(("replace", str(b))) or real_replace(a, b)
    )
    return events


def test_the_file_is_flushed_before_the_rename_and_the_folder_after(tmp_path, disk_events):
    events = disk_events
    target = tmp_path / "t.csv"
    write_text(target, "x")
    kinds = [e[0] for e in events]
    assert kinds == ["fsync", "replace", "fsync"]
    assert events[0][1].startswith(str(tmp_path / ".t.csv."))
    assert events[1][1] == str(target) and events[2][1] == str(tmp_path)


def test_a_folder_is_flushed_file_by_file_before_its_rename_and_its_parent_after(
    tmp_path, disk_events
):
    events = disk_events
    target = tmp_path / "ds"
    for generation in ("first", "second"):  # a new folder, then one replacing it
        events.clear()
        with atomic_dir(target, ("marker",)) as tmp:
            (tmp / "marker").write_text(generation)
            (tmp / "run").mkdir()
            (tmp / "run" / "poses.npz").write_bytes(b"p")
        last_replace = max(i for i, e in enumerate(events) if e[0] == "replace")
        before = {Path(e[1]).name for e in events[:last_replace] if e[0] == "fsync"}
        assert {"marker", "poses.npz", "run"} <= before
        assert events[last_replace + 1] == ("fsync", str(tmp_path))
        assert (target / "marker").read_text() == generation


def test_new_files_follow_the_umask_in_force(tmp_path):
    old = os.umask(0o027)
    try:
        write_text(tmp_path / "a.txt", "x")
        assert os.umask(0o027) == 0o027  # reading the umask left it as it was
    finally:
        os.umask(old)
    assert _mode(tmp_path / "a.txt") == 0o640


def test_a_failed_write_leaves_the_target_and_no_temporary_file(tmp_path):
    target = tmp_path / "a.txt"
    target.write_text("old")
    with pytest.raises(RuntimeError, match="half way"):
        with atomic_path(target) as tmp:
            tmp.write_text("half")
            raise RuntimeError("half way")
    assert target.read_text() == "old"
    assert os.listdir(tmp_path) == ["a.txt"]


def test_an_os_error_names_the_target_not_the_temporary_file(tmp_path):
    target = tmp_path / "a.csv"
    with pytest.raises(OSError) as info:
        with atomic_path(target) as tmp:
            raise OSError(errno.ENOSPC, "No space left", str(tmp), None, str(tmp) + "x")
    assert info.value.filename == str(target)
    assert info.value.filename2 == str(target)
    assert os.listdir(tmp_path) == []


def test_an_os_error_about_another_file_is_left_as_it_is(tmp_path):
    other = str(tmp_path / "elsewhere.txt")
    with pytest.raises(OSError) as info:
        with atomic_path(tmp_path / "a.csv"):
            raise OSError(errno.EACCES, "Permission denied", other)
    assert info.value.filename == other


def test_the_temporary_file_keeps_the_targets_extension(tmp_path):
    """np.save appends .npy to a name without it: the temporary name must end in .npy."""
    target = tmp_path / "x.npy"
    with atomic_path(target) as tmp:
        assert tmp.suffix == ".npy" and tmp.name.startswith(".x.npy.")
        np.save(tmp, np.arange(3))
    np.testing.assert_array_equal(np.load(target), [0, 1, 2])
    assert os.listdir(tmp_path) == ["x.npy"]
    with atomic_path(tmp_path / "y", suffix=".png") as tmp:
        assert tmp.suffix == ".png"


# ------------------------------------------------------------------------------- atomic_dir
def test_atomic_dir_replaces_our_folder_and_leaves_no_old_copy(tmp_path, umask_022):
    out = tmp_path / "out"
    out.mkdir()
    (out / "run.json").write_text("old")
    with atomic_dir(out, markers=("run.json",)) as tmp:
        (tmp / "run.json").write_text("new")
    assert (out / "run.json").read_text() == "new"
    assert os.listdir(tmp_path) == ["out"]
    # mkdtemp makes 0700 folders; the result has the mode of a plain mkdir: 0777 less the umask
    assert _mode(out) == 0o755


def test_atomic_dir_that_fails_leaves_the_old_folder_and_no_temporary_one(tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    (out / "run.json").write_text("old")
    with pytest.raises(KeyboardInterrupt):
        with atomic_dir(out, markers=("run.json",)) as tmp:
            (tmp / "run.json").write_text("half")
            raise KeyboardInterrupt
    assert os.listdir(tmp_path) == ["out"]
    assert (out / "run.json").read_text() == "old"


def test_a_symlink_to_a_folder_is_never_replaced(tmp_path):
    real = tmp_path / "real"
    real.mkdir()
    (tmp_path / "link").symlink_to(real, target_is_directory=True)
    with pytest.raises(InputError, match="link: exists and is not a folder"):
        check_dir_target(tmp_path / "link")


def test_any_one_marker_makes_a_folder_ours(tmp_path):
    (tmp_path / "out").mkdir()
    (tmp_path / "out" / "table2.csv").write_text("x")
    check_dir_target(tmp_path / "out", markers=("settings.json", "table2.csv"))
    with pytest.raises(InputError, match="holds no output of ours"):
        check_dir_target(tmp_path / "out")


# ------------------------------------------------------------------------------- sweep_stale
def test_an_old_copy_is_removed_when_the_new_folder_is_in_place(tmp_path):
    pid = _dead_pid()
    (tmp_path / "out").mkdir()
    (tmp_path / "out" / "table2.csv").write_text("new set")
    old = tmp_path / f".out.old-{pid}"
    old.mkdir()
    (old / "table2.csv").write_text("previous set")
    sweep_stale(tmp_path / "out")
    assert os.listdir(tmp_path) == ["out"]
    assert (tmp_path / "out" / "table2.csv").read_text() == "new set"


def test_a_dead_runs_temporary_folder_is_removed(tmp_path):
    tmp = tmp_path / f".out.tmp-{_dead_pid()}-abc"
    tmp.mkdir()
    (tmp / "half.csv").write_text("half")
    sweep_stale(tmp_path / "out")
    assert os.listdir(tmp_path) == []


def test_leftovers_of_running_processes_and_foreign_names_are_kept(tmp_path, monkeypatch):
    dead = _dead_pid()
    keep = [
        f".out.tmp-{os.getpid()}-abc",  # a run still going (this one)
        f".out.backup-{dead}",  # not a name of ours
        f".out.tmp-x{dead}-abc",  # no pid
        f".outer.tmp-{dead}-abc",  # another target's
    ]
    for name in keep:
        (tmp_path / name).mkdir()
    sweep_stale(tmp_path / "out")
    assert sorted(os.listdir(tmp_path)) == sorted(keep)

    # a pid we may not signal belongs to a live process (of another user)
    def denied(pid, sig):
        raise PermissionError(errno.EPERM, "Operation not permitted")

    monkeypatch.setattr(os, "kill", denied)
    other = tmp_path / f".out.tmp-{dead}-zzz"
    other.mkdir()
    sweep_stale(tmp_path / "out")
    assert other.is_dir()


def test_a_marked_folder_holding_files_of_someone_else_is_not_replaced(tmp_path):
    """`dataset -o DS` and `bench -o OUT` deleted NOTES.txt, a store, a folder of analyses put
    in an output folder of ours (session 23's audit)."""
    from lostmetric.report.outputs import is_output_entry
    from lostmetric.sources.run import Run, is_dataset_entry

    out = tmp_path / "out"
    out.mkdir()
    for name in ("table2.csv", "settings.json", "report.html"):
        (out / name).write_text("x")
    (out / "figures").mkdir()
    check_dir_target(out, ("table2.csv",), is_output_entry)  # only ours: replaceable
    (out / "NOTES.txt").write_text("mine")
    (out / "st.sqlite").write_text("")
    with pytest.raises(InputError, match=r"holds 'NOTES.txt' and 1 more, which lostmetric"):
        check_dir_target(out, ("table2.csv",), is_output_entry)
    check_dir_target(out, ("table2.csv",))  # without the test, as before

    rng = np.random.default_rng(0)
    run = Run("r", np.arange(4.0), rng.normal(size=(4, 3)), signatures={"red": np.ones((4, 2))})
    run.save(tmp_path / "ds" / "train-0")
    (tmp_path / "ds" / "dataset.json").write_text("{}")
    check_dir_target(tmp_path / "ds", ("dataset.json",), is_dataset_entry)
    (tmp_path / "ds" / "train-0" / "a.py").write_text("print(1)")
    with pytest.raises(InputError, match="holds 'train-0'"):
        check_dir_target(tmp_path / "ds", ("dataset.json",), is_dataset_entry)
    with pytest.raises(InputError, match="holds 'a.py'"):
        run.save(tmp_path / "ds" / "train-0")
    assert (tmp_path / "ds" / "train-0" / "a.py").read_text() == "print(1)"


def test_a_write_error_that_names_no_file_names_the_target(tmp_path):
    """A full disk said 'No space left on device' and no path (session 23's audit)."""
    target = tmp_path / "t.csv"
    with pytest.raises(OSError) as err, atomic_path(target):
        raise OSError(errno.ENOSPC, "No space left on device")
    assert err.value.filename == str(target)
    with pytest.raises(OSError) as err, atomic_dir(tmp_path / "d"):
        raise OSError(errno.ENOSPC, "No space left on device")
    assert err.value.filename == str(tmp_path / "d")
