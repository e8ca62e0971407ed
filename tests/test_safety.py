"""Limits and guards behind the clean errors: validators, readers, geometry, stores, outputs."""

from __future__ import annotations

import argparse
import json
import math
import os
import sqlite3
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from lostmetric.atomic import atomic_dir, check_dir_target, sweep_stale
from lostmetric.cli import main, options
from lostmetric.errors import InputError
from lostmetric.inference_map import MAX_COORDINATE_M, build_inference_map, path_geometry
from lostmetric.jsonfile import MAX_JSON_DEPTH, parse_json
from lostmetric.metric import LostCriteria, step_limit
from lostmetric.sources.run import Run, check_name, check_npz

TESTS = str(Path(__file__).resolve().parent)


# ------------------------------------------------------------------------------ validators
@given(st.floats(allow_nan=True, allow_infinity=True))
def test_fraction_accepts_exactly_the_unit_interval(x):
    if math.isfinite(x) and 0 < x <= 1:
        assert options.fraction(repr(x)) == x
    else:
        with pytest.raises(argparse.ArgumentTypeError):
            options.fraction(repr(x))


@given(st.integers(min_value=-(2**70), max_value=2**70))
def test_seed_and_count_bounds(n):
    if 0 <= n <= options.MAX_SEED:
        assert options.seed(str(n)) == n
    else:
        with pytest.raises(argparse.ArgumentTypeError):
            options.seed(str(n))
    if n >= 1:
        assert options.count(str(n)) == n
    else:
        with pytest.raises(argparse.ArgumentTypeError):
            options.count(str(n))


@given(st.floats(allow_nan=True, allow_infinity=True))
def test_positive_and_theta(x):
    ok = math.isfinite(x)
    for fn, accept in ((options.positive, ok and x > 0), (options.theta, ok and 0 <= x <= 1)):
        if accept:
            assert fn(repr(x)) == x
        else:
            with pytest.raises(argparse.ArgumentTypeError):
                fn(repr(x))


def test_output_validators_create_nothing(tmp_path):
    (tmp_path / "file").write_text("x")
    for bad in ("file/x.png", "x.bmp", "x"):
        with pytest.raises(argparse.ArgumentTypeError):
            options.figure_file(str(tmp_path / bad))
    assert options.figure_file(str(tmp_path / "new" / "deeper" / "f.svg")).name == "f.svg"
    assert options.output_dir(str(tmp_path / "a" / "b")) == tmp_path / "a" / "b"
    with pytest.raises(argparse.ArgumentTypeError):
        options.output_dir(str(tmp_path / "file"))
    assert sorted(os.listdir(tmp_path)) == ["file"]


# ------------------------------------------------------------------------- Lost Criteria
@pytest.mark.parametrize("theta", [0.0, 0.5, 1.0])
def test_theta_in_unit_interval_is_accepted(theta):
    assert LostCriteria(theta=theta).theta == theta


@pytest.mark.parametrize("theta", [-0.1, 1.0001, 1.5])
def test_theta_outside_unit_interval_is_refused(theta):
    with pytest.raises(InputError, match="theta"):
        LostCriteria(theta=theta)


def test_step_limit():
    c = LostCriteria()
    assert step_limit(c) == c.max_steps() and step_limit(c, 3) == 3
    for bad in (0, -1, 1.5, True):
        with pytest.raises(InputError, match="step limit"):
            step_limit(c, bad)


# ---------------------------------------------------------------------------------- JSON
def test_json_depth_limit_is_exact():
    assert parse_json("[" * MAX_JSON_DEPTH + "]" * MAX_JSON_DEPTH) is not None
    with pytest.raises(InputError, match="nested"):
        parse_json("[" * (MAX_JSON_DEPTH + 1) + "]" * (MAX_JSON_DEPTH + 1))
    with pytest.raises(InputError, match="nested"):
        parse_json("[" * 200_000 + "]" * 200_000)


@pytest.mark.parametrize("text", ["NaN", "[Infinity]", "1e400", "9" * 5001])
def test_json_numbers_must_be_finite_and_bounded(text):
    with pytest.raises(InputError):
        parse_json(text, "x.json")


def test_json_bom_is_accepted():
    assert parse_json('\ufeff{"a": 1}') == {"a": 1}


# ---------------------------------------------------------------------------------- names
@pytest.mark.parametrize("name", ["..", ".", "a/b", "/abs", "a\\b", "", " x", "x\n", "a\0b"])
def test_run_names_must_be_plain(name):
    with pytest.raises(InputError, match="run name"):
        check_name(name)
    with pytest.raises(InputError):
        Run(name, [0.0], [[0, 0, 0]])


def test_run_named_dotdot_cannot_write_into_the_parent(tmp_path):
    run = Run("ok", [0.0, 1.0], np.zeros((2, 3)))
    run.name = ".."
    with pytest.raises(InputError):
        run.validate()
    assert os.listdir(tmp_path) == []


# ------------------------------------------------------------------------------------ npz
def test_npz_header_larger_than_data_is_refused_before_allocating(tmp_path):
    import zipfile

    header = {"descr": "<f8", "fortran_order": False, "shape": (10**11, 128)}
    text = repr(header).encode("latin1")
    pad = 64 - (10 + len(text) + 1) % 64
    body = np.lib.format.magic(1, 0) + np.uint16(len(text) + pad + 1).tobytes()
    body += text + b" " * pad + b"\n" + b"\0" * 16
    with zipfile.ZipFile(tmp_path / "x.npz", "w") as zf:
        zf.writestr("t.npy", body)
    with pytest.raises(InputError, match="declares shape"):
        check_npz(tmp_path / "x.npz")


def test_npz_of_our_own_passes(tmp_path):
    np.savez(tmp_path / "ok.npz", a=np.zeros((5, 3)), b=np.arange(4))
    np.savez_compressed(tmp_path / "c.npz", a=np.zeros((500, 30)))
    check_npz(tmp_path / "ok.npz")
    check_npz(tmp_path / "c.npz")


# ------------------------------------------------------------------------------- geometry
def test_coordinates_beyond_the_bound_are_refused():
    xy = np.array([[0.0, 0.0], [1.0, 0.0], [2 * MAX_COORDINATE_M, 0.0]])
    with pytest.raises(InputError, match="beyond"):
        build_inference_map(xy, [1, 2, 1])
    near = np.array([[0.0, 0.0], [0.1, 0.0], [0.2, 0.0]]) + MAX_COORDINATE_M * 0.9
    far = build_inference_map(near, [1, 2, 1])
    home = build_inference_map(near - near[0], [1, 2, 1])
    np.testing.assert_allclose(far.graph.sizes, home.graph.sizes, rtol=1e-6)


@pytest.mark.filterwarnings("ignore::lostmetric.errors.GrowthRadiusWarning")  # sparse on purpose
def test_grid_refuses_too_many_cells_at_once():
    xy = np.array([[0.0, 0.0], [100_000.0, 0.0], [0.0, 100_000.0]])
    with pytest.raises(InputError, match="cells"):
        path_geometry(xy, method="grid")
    with pytest.raises(InputError, match="cells"):
        path_geometry(xy[:1] + [[0.0, 0.0]], method="grid", cell_size=1e-7)


def test_coincident_locations_warn_on_one_line(tmp_path, capsys):
    rows = "".join(f"{i},1.0,1.0,0,{i % 2}\n" for i in range(50))
    (tmp_path / "p.csv").write_text("t,x,y,theta,class\n" + rows)
    assert main(["evaluate", str(tmp_path / "p.csv"), "--json"]) == 0
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("lostmetric evaluate: warning: ")
    assert "p.csv: 25 of 26 perception areas have no region" in err[0]


def test_a_robot_area_in_square_centimetres_warns_naming_the_file(tmp_path, capsys):
    rows = "".join(f"{i},{i * 0.05:.2f},0,0,{i // 10}\n" for i in range(60))
    (tmp_path / "p.csv").write_text("t,x,y,theta,class\n" + rows)
    for command in (["evaluate"], ["plot-map", "-o", str(tmp_path / "m.png")]):
        assert main([*command, str(tmp_path / "p.csv"), "--robot-area", "418"]) == 0
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and err[0].startswith(f"lostmetric {command[0]}: warning: ")
        assert (
            f"{tmp_path / 'p.csv'}: growth radius 11.5349 m (from the robot area of 418 m²"
            in err[0]
        )
        assert "larger than the extent of the path (2.95 m)" in err[0]
    assert main(["evaluate", str(tmp_path / "p.csv")]) == 0
    assert capsys.readouterr().err == ""


def test_a_map_of_one_area_warns_that_its_rmse_of_0_says_nothing(tmp_path, capsys):
    rows = "".join(f"{i},1.0,1.0,0,3\n" for i in range(100))
    (tmp_path / "p.csv").write_text("t,x,y,theta,class\n" + rows)
    assert main(["evaluate", str(tmp_path / "p.csv"), "--json"]) == 0
    captured = capsys.readouterr()
    assert '"rmse": 0.0' in captured.out
    assert f"{tmp_path / 'p.csv'}: the map has one perception area" in captured.err
    (tmp_path / "g.json").write_text('{"areas": [{"id": 0, "class": 1, "size": 2}], "edges": []}')
    assert main(["evaluate-map", str(tmp_path / "g.json")]) == 0
    assert "g.json: the map has one perception area" in capsys.readouterr().err


def test_csv_with_bom_reads_like_without(tmp_path, capsys):
    rows = "t,x,y,theta,class\n" + "".join(f"{i},{i * 0.1},0,0,{i % 3}\n" for i in range(40))
    (tmp_path / "a.csv").write_text(rows, encoding="utf-8")
    (tmp_path / "b.csv").write_text("\ufeff" + rows, encoding="utf-8")
    assert main(["evaluate", str(tmp_path / "a.csv"), "--json"]) == 0
    plain = capsys.readouterr().out.replace("a.csv", "X.csv")
    assert main(["evaluate", str(tmp_path / "b.csv"), "--json"]) == 0
    assert json.loads(capsys.readouterr().out.replace("b.csv", "X.csv")) == json.loads(plain)


# ------------------------------------------------------------------------ folders replaced
def test_atomic_dir_replaces_only_its_own_folders(tmp_path):
    (tmp_path / "file").write_text("x")
    (tmp_path / "foreign").mkdir()
    (tmp_path / "foreign" / "notes.txt").write_text("keep")
    for target in ("file", "foreign"):
        with pytest.raises(InputError):
            with atomic_dir(tmp_path / target, markers=("run.json",)):
                pass
    (tmp_path / "ours").mkdir()
    (tmp_path / "ours" / "run.json").write_text("{}")
    with atomic_dir(tmp_path / "ours", markers=("run.json",)) as tmp:
        (tmp / "new.txt").write_text("new")
    assert sorted(os.listdir(tmp_path)) == ["file", "foreign", "ours"]
    assert os.listdir(tmp_path / "ours") == ["new.txt"]
    check_dir_target(tmp_path / "missing")


def _dead_pid() -> int:
    proc = subprocess.Popen([sys.executable, "-c", "pass"])
    proc.wait()
    return proc.pid


def test_sweep_after_a_kill_between_the_renames(tmp_path):
    pid = _dead_pid()
    old = tmp_path / f".out.old-{pid}"
    old.mkdir()
    (old / "table2.csv").write_text("previous set")
    tmp = tmp_path / f".out.tmp-{pid}-abc"
    tmp.mkdir()
    (tmp / "table2.csv").write_text("half")
    alive = tmp_path / f".out.tmp-{os.getpid()}-xyz"
    alive.mkdir()
    sweep_stale(tmp_path / "out")
    assert (tmp_path / "out" / "table2.csv").read_text() == "previous set"
    assert sorted(os.listdir(tmp_path)) == sorted(["out", alive.name])


def test_bench_outputs_are_all_old_or_all_new(tmp_path, monkeypatch):
    from lostmetric.report import outputs

    out = tmp_path / "out"
    out.mkdir()
    (out / "table2.csv").write_text("old")
    (out / "settings.json").write_text("{}")

    def half_written(run, folder, report=True):
        (Path(folder) / "table2.csv").write_text("new")
        raise KeyboardInterrupt

    monkeypatch.setattr(outputs, "_write_set", half_written)
    with pytest.raises(KeyboardInterrupt):
        outputs.write_outputs(None, out)
    assert (out / "table2.csv").read_text() == "old"
    assert sorted(os.listdir(tmp_path)) == ["out"]


# ------------------------------------------------------------------------------- stores
def test_foreign_sqlite_is_left_byte_identical(tmp_path):
    from lostmetric.benchmark.store import ResultStore

    path = tmp_path / "app.db"
    conn = sqlite3.connect(path)
    conn.execute("CREATE TABLE meta (name TEXT, value TEXT)")
    conn.commit()
    conn.close()
    before = path.read_bytes()
    for readonly in (False, True):
        with pytest.raises(InputError, match="not a lostmetric results database"):
            ResultStore(path, readonly=readonly)
    assert path.read_bytes() == before and os.listdir(tmp_path) == ["app.db"]


def test_new_store_of_a_failed_run_is_removed(tmp_path):
    from lostmetric.benchmark.store import ResultStore

    with pytest.raises(RuntimeError):
        with ResultStore(tmp_path / "s.db"):
            raise RuntimeError("the benchmark failed")
    assert os.listdir(tmp_path) == []
    with ResultStore(tmp_path / "kept.db"):
        pass
    with pytest.raises(RuntimeError):
        with ResultStore(tmp_path / "kept.db"):
            raise RuntimeError
    assert os.listdir(tmp_path) == ["kept.db"]


def test_results_listing_writes_nothing(tmp_path, capsys):
    from lostmetric.benchmark.store import ResultStore

    with ResultStore(tmp_path / "s.db"):
        pass
    before = [(p.name, p.stat().st_mtime_ns) for p in tmp_path.iterdir()]
    assert main(["results", "--store", str(tmp_path / "s.db"), "--format", "csv"]) == 0
    assert capsys.readouterr().out.startswith("dataset,")
    assert [(p.name, p.stat().st_mtime_ns) for p in tmp_path.iterdir()] == before


# ------------------------------------------------------------------------------- signals
def _bench_process(tmp_path: Path, store: str):
    sys.path.insert(0, TESTS)
    from bench_helpers import make_dataset

    data = make_dataset(tmp_path / "ds")
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([TESTS, os.environ.get("PYTHONPATH", "")])}
    cmd = [sys.executable, "-m", "lostmetric", "bench", str(data), "--n-grid", "2,3,4,5,6,7,8,9"]
    cmd += ["--seeds", "1", "--jobs", "2", "--no-progress", "--signatures", "hue", "--modules"]
    cmd += ["bench_helpers:SlowKMeans", "--params", 'bench_helpers:SlowKMeans={"delay": 1.0}']
    cmd += ["--store", str(tmp_path / store)]
    return subprocess.Popen(cmd, env=env, stderr=subprocess.PIPE, text=True)


def _workers(pid: int, deadline: float) -> list:
    psutil = pytest.importorskip("psutil")
    me = psutil.Process(pid)
    while time.time() < deadline:
        kids = me.children(recursive=True)
        if sum("loky" in " ".join(_cmdline(k)) for k in kids) >= 2:
            return kids
        time.sleep(0.2)
    pytest.fail("no workers started")


def _cmdline(process) -> list[str]:
    """A child's command line, or none if it ended (or is a zombie) since it was listed."""
    psutil = pytest.importorskip("psutil")
    try:
        return process.cmdline()
    except (psutil.NoSuchProcess, psutil.ZombieProcess):
        return []


@pytest.mark.parametrize("other", [False, True])
def test_a_worker_whose_main_process_is_gone_exits_at_start(other):
    """The initializer keeps a worker of a living parent and ends one whose parent died first."""
    parent = "os.getppid() + 1" if other else "os.getppid()"
    code = "import os; from lostmetric.benchmark.execution import watch_parent; "
    code += f"watch_parent({parent}); print('serving')"
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert (done.returncode, done.stdout.strip()) == ((1, "") if other else (0, "serving"))


@pytest.mark.parametrize("sig", ["SIGTERM", "SIGKILL"])
def test_signals_stop_the_workers(tmp_path, sig):
    """SIGTERM: one line and exit 143; SIGKILL: the workers notice and exit (liveness only)."""
    import signal

    psutil = pytest.importorskip("psutil")
    proc = _bench_process(tmp_path, f"{sig}.sqlite")
    kids = _workers(proc.pid, time.time() + 120)
    proc.send_signal(getattr(signal, sig))
    code = proc.wait(timeout=60)
    _, alive = psutil.wait_procs(kids, timeout=60)
    err = proc.stderr.read() if sig == "SIGTERM" else ""
    proc.stderr.close()
    assert alive == []
    if sig == "SIGTERM":
        assert code == 143, err[-3000:]
        assert err.strip() == "lostmetric bench: terminated"


# --------------------------------------------------------------- every option is validated
FREE_TEXT = {
    # names and lists checked by the command against what exists (one-line errors there)
    "--alias",
    "--train",
    "--test",
    "--image-topic",
    "--odom-topic",
    "--scene",
    "--scheduler",
    "--n-grid",
    "--methods",
    "--modules",
    "--signatures",
    "--params",
    "--method",
    "--n-range",
    "--storage",
    "--study-name",
    "--dataset",
    "--signature",
    "--module",
    "--columns",
}


def test_every_option_is_validated_where_it_is_parsed():
    """Options take a validator of lostmetric.cli.options, choices, or are names checked later;
    never a bare int or float (which would let -1, 0, nan or inf through)."""
    from lostmetric.cli import build_parser

    parser = build_parser()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    unchecked = []
    for command, p in sub.choices.items():
        for action in p._actions:
            if not action.option_strings or action.nargs == 0 or action.choices is not None:
                continue
            if isinstance(action, argparse._HelpAction):
                continue
            module = getattr(action.type, "__module__", None)
            if module == "lostmetric.cli.options" or action.type is Path:
                continue
            if action.type is None and set(action.option_strings) & FREE_TEXT:
                continue
            unchecked.append((command, action.option_strings, action.type))
    assert unchecked == []
