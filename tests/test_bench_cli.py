"""``lostmetric bench``, ``search`` and ``results`` through the real command line."""

from __future__ import annotations

import csv
import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from bench_helpers import fake_result, make_dataset
from lostmetric.benchmark.store import ResultStore
from lostmetric.cli import main
from lostmetric.errors import counted

TESTS = str(Path(__file__).resolve().parent)


@pytest.fixture(scope="module")
def data(tmp_path_factory):
    return make_dataset(tmp_path_factory.mktemp("cli") / "ds")


def _one_line_error(capsys, argv) -> str:
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and "Traceback" not in err
    return err


def test_bench_writes_outputs_and_rerun_skips(data, tmp_path, capsys):
    store, out = tmp_path / "r.sqlite", tmp_path / "out"
    argv = [
        "bench",
        str(data),
        "--n-grid",
        "3,6",
        "--no-refine",
        "--seeds",
        "2",
        "--modules",
        "kmeans,leader",
        "--signatures",
        "hue",
        "--store",
        str(store),
        "--out",
        str(out),
        "--jobs",
        "1",
    ]
    assert main(argv) == 0
    first = capsys.readouterr().out
    assert "6 configurations computed, 0 taken from the store" in first
    rows = list(csv.DictReader((out / "table2.csv").open()))
    assert {(r["signature"], r["module"]) for r in rows} == {("hue", "kmeans"), ("hue", "leader")}
    assert all(float(r["ci_low"]) <= float(r["rmse"]) <= float(r["ci_high"]) for r in rows)
    assert (out / "report.html").exists() and (out / "comparison.json").exists()
    settings = json.loads((out / "settings.json").read_text())
    assert settings["N grid"] == [3, 6] and settings["setting question"] == "where-was-i"
    import numpy
    import sklearn

    assert settings["version numpy"] == numpy.__version__
    assert settings["version scikit-learn"] == sklearn.__version__
    assert settings["results version"] >= 1
    # the readings the defaults make are written out, not only the parameters given
    full = settings["module parameters in full"]
    assert full["leader"] == {"threshold": None} and full["kmeans"]["n_init"] >= 1
    assert settings["signature params"] == {} and settings["signatures aligned"] is None  # none
    assert settings["growth radius used (m)"] == pytest.approx((0.0418 / math.pi) ** 0.5)
    table = (out / "table2.csv").read_text()
    assert main(argv) == 0
    assert "0 configurations computed, 6 taken from the store" in capsys.readouterr().out
    assert (out / "table2.csv").read_text() == table
    # the search budget reaches every configuration, and the exhausted paths are reported
    assert settings["setting max_states"] == 20_000
    assert settings["search budget exhausted"].startswith("no localisation path exhausted")
    assert main([*argv, "--max-states", "1", "--json", "--no-report"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["computed"] == 6 and doc["exhausted"]["paths"] > 0
    assert json.loads((out / "settings.json").read_text())["setting max_states"] == 1


def test_results_exports(data, tmp_path, capsys):
    store = tmp_path / "r.sqlite"
    assert (
        main(
            [
                "bench",
                str(data),
                "--n-grid",
                "4",
                "--no-refine",
                "--methods",
                "hue/kmeans",
                "--seeds",
                "1",
                "--store",
                str(store),
                "--jobs",
                "1",
            ]
        )
        == 0
    )
    capsys.readouterr()
    assert main(["results", "--store", str(store), "--format", "csv"]) == 0
    (row,) = list(csv.DictReader(capsys.readouterr().out.splitlines()))
    assert (row["signature"], row["module"], row["n"]) == ("hue", "kmeans", "4")
    assert main(["results", "--store", str(store)]) == 0
    assert capsys.readouterr().out.startswith("| dataset | signature |")
    tex = tmp_path / "t.tex"
    assert main(["results", "--store", str(store), "--format", "latex", "-o", str(tex)]) == 0
    assert r"\begin{tabular}" in tex.read_text()
    assert "wrote 1 result to" in capsys.readouterr().out
    for name, first in (("r.csv", "dataset,signature"), ("r.json", "["), ("r.md", "| dataset")):
        assert main(["results", "--store", str(store), "-o", str(tmp_path / name)]) == 0
        assert (tmp_path / name).read_text().startswith(first), name  # format from the suffix
    assert json.loads((tmp_path / "r.json").read_text())[0]["module"] == "kmeans"
    capsys.readouterr()
    assert main(["results", "--store", str(store), "--module", "fcm", "--format", "csv"]) == 0
    assert len(capsys.readouterr().out.splitlines()) == 1  # header only
    # a second reading of the same method: its rows say which settings made them
    again = ["--n-grid", "4", "--no-refine", "--methods", "hue/kmeans", "--seeds", "1"]
    argv = ["bench", str(data), *again, "--store", str(store), "--jobs", "1"]
    assert main([*argv, "--pose", "odometry"]) == 0
    capsys.readouterr()
    assert main(["results", "--store", str(store), "--format", "csv"]) == 0
    rows = list(csv.DictReader(capsys.readouterr().out.splitlines()))
    assert sorted(json.loads(r["settings"])["pose"] for r in rows) == ["odometry", "truth"]
    assert rows[0]["fingerprint"] == rows[1]["fingerprint"] and len(rows[0]["fingerprint"]) == 16


def test_results_that_match_no_row_say_so_and_list_what_is_stored(tmp_path, capsys):
    """An unknown --dataset printed an empty table and nothing else."""
    store = tmp_path / "r.sqlite"
    with ResultStore(store) as s:
        s.put(fake_result("a", dataset="lab"))
        s.put(fake_result("b", dataset="tiny-lab", module="leader"))
    assert main(["results", "--store", str(store), "--dataset", "lap", "--format", "csv"]) == 0
    out, err = capsys.readouterr()
    assert len(out.splitlines()) == 1  # the header: an empty export is still one
    assert err == (
        f"lostmetric results: warning: no result in {store} matches --dataset lap "
        "(its datasets: lab, tiny-lab)\n"
    )
    argv = ["results", "--store", str(store), "--dataset", "lab", "--module", "fcm", "--json"]
    assert main(argv) == 0
    out, err = capsys.readouterr()
    assert json.loads(out) == []
    assert "matches --dataset lab --module fcm (its datasets: lab, tiny-lab; its modules: " in err
    assert "kmeans, leader)" in err
    assert main(["results", "--store", str(store), "--dataset", "lab"]) == 0
    assert capsys.readouterr().err == ""


def test_results_columns_choose_and_order_the_export(tmp_path, capsys):
    store = tmp_path / "r.sqlite"
    with ResultStore(store) as s:
        s.put(fake_result("a", dataset="lab", n=5))
        s.put(fake_result("b", dataset="lab", module="leader", n=9))
    argv = ["results", "--store", str(store), "--columns", "module, n,rmse", "--format", "csv"]
    assert main(argv) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0] == "module,n,rmse" and len(lines) == 3
    assert main([*argv[:4], "module,n", "--json"]) == 0
    assert {tuple(r) for r in json.loads(capsys.readouterr().out)} == {("module", "n")}
    for spec, why in (
        ("module,nope", "no column 'nope'; the columns are dataset, "),
        ("n,n", "'n' is given twice"),
    ):
        assert main([*argv[:4], spec]) == 2
        assert f"lostmetric results: error: --columns: {why}" in capsys.readouterr().err


def test_clear_one_line_errors(data, tmp_path, capsys):
    store = str(tmp_path / "r.sqlite")
    err = _one_line_error(capsys, ["bench", str(tmp_path / "nowhere"), "--store", store])
    assert "unknown dataset" in err
    (tmp_path / "bad").mkdir()
    (tmp_path / "bad" / "dataset.json").write_text("{not json")
    assert "not valid JSON" in _one_line_error(capsys, ["bench", str(tmp_path / "bad")])
    err = _one_line_error(capsys, ["bench", str(data), "--modules", "nosuch", "--store", store])
    assert "nosuch" in err
    err = _one_line_error(capsys, ["bench", str(data), "--methods", "red/kmeans", "--store", store])
    assert "unknown signature type 'red'" in err
    err = _one_line_error(capsys, ["bench", str(data), "--n-grid", "x", "--store", store])
    assert "--n-grid" in err
    err = _one_line_error(
        capsys,
        [
            "bench",
            str(data),
            "--methods",
            "hue/kmeans",
            "--n-grid",
            "3",
            "--store",
            store,
            "--scheduler",
            "tcp://127.0.0.1:9",
        ],
    )
    assert "cannot reach Dask scheduler at tcp://127.0.0.1:9" in err
    assert "no results database" in _one_line_error(
        capsys, ["results", "--store", str(tmp_path / "none.sqlite")]
    )


def test_search_resumes(data, tmp_path, capsys):
    base = [
        "search",
        str(data),
        "--method",
        "hue/kmeans",
        "--n-range",
        "2:20",
        "--jobs",
        "1",
        "--store",
        str(tmp_path / "r.sqlite"),
        "--out",
        str(tmp_path / "s"),
    ]
    assert main([*base, "--trials", "4"]) == 0
    assert "4 trials (4 new, 0 failed)" in capsys.readouterr().out
    assert main([*base, "--trials", "6"]) == 0
    assert "6 trials (2 new, 0 failed)" in capsys.readouterr().out
    summary = json.loads((tmp_path / "s" / "search.json").read_text())
    assert summary["n_trials"] == 6 and summary["best"]
    assert all(b["exhausted"] == 0 for b in summary["best"])  # paths out of search budget
    front = [(b["rmse"], b["n_classes"]) for b in summary["best"]]
    for i, a in enumerate(front):  # a Pareto front: nobody dominates anybody
        assert not any(b[0] <= a[0] and b[1] <= a[1] and b != a for b in front[:i] + front[i + 1 :])
    assert (
        main(
            [
                *base,
                "--trials",
                "3",
                "--sampler",
                "tpe",
                "--objectives",
                "rmse",
                "--study-name",
                "tpe-study",
            ]
        )
        == 0
    )
    assert "tpe-study" in capsys.readouterr().out
    assert {k: summary[k] for k in ("sampler", "seed", "n_range", "batch", "method")} == {
        "sampler": "nsga2",
        "seed": 0,
        "n_range": [2, 20],
        "batch": 2,
        "method": "hue/kmeans",
    }
    for change in (["--sampler-seed", "7"], ["--n-range", "3:20"], ["--batch", "1"]):
        assert main([*base, "--trials", "6", *change]) == 2  # the last --n-range counts
        err = capsys.readouterr().err
        assert "was made with sampler nsga2, seed 0, N range 2:20 and batch 2" in err, err


@pytest.mark.slow
def test_killed_bench_process_resumes_with_same_table(data, tmp_path):
    """SIGKILL a real ``lostmetric bench`` mid-run; the rerun computes only what is missing.

    The bench runs the largest N first and the fits of N <= 6 wait while a gate file exists, so
    the kill comes after exactly the three configurations N = 9, 8, 7 are stored, however loaded
    the machine is."""
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([TESTS, os.environ.get("PYTHONPATH", "")])}
    gate = tmp_path / "gate"
    gate.touch()
    params = json.dumps({"hold_upto": 6, "gate": str(gate)})
    common = [
        "--n-grid",
        "2,3,4,5,6,7,8,9",
        "--no-refine",
        "--seeds",
        "1",
        "--jobs",
        "1",
        "--no-progress",
        "--modules",
        "bench_helpers:SlowKMeans",
        "--params",
        f"bench_helpers:SlowKMeans={params}",
        "--signatures",
        "hue",
    ]
    cmd = [sys.executable, "-m", "lostmetric", "bench", str(data), *common]
    killed_db = tmp_path / "killed.sqlite"
    proc = subprocess.Popen([*cmd, "--store", str(killed_db)], env=env)
    deadline = time.time() + 300
    stored = 0
    while time.time() < deadline and proc.poll() is None and stored < 3:
        time.sleep(0.2)
        if killed_db.exists():
            with ResultStore(killed_db) as s:
                stored = len(s)
    time.sleep(0.5)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    with ResultStore(killed_db) as s:
        partial = len(s)
    assert partial == 3
    gate.unlink()
    out = tmp_path / "o1"
    rerun = subprocess.run(
        [*cmd, "--store", str(killed_db), "--out", str(out), "--no-report"],
        env=env,
        capture_output=True,
        text=True,
        check=True,
    )
    assert f"{counted(8 - partial, 'configuration')} computed, {partial} taken" in rerun.stdout
    clean = tmp_path / "o2"
    subprocess.run(
        [*cmd, "--store", str(tmp_path / "clean.sqlite"), "--out", str(clean), "--no-report"],
        env=env,
        capture_output=True,
        check=True,
    )
    assert (out / "table2.csv").read_text() == (clean / "table2.csv").read_text()
    assert (out / "curves.csv").read_text() == (clean / "curves.csv").read_text()


def test_editing_a_plug_in_file_computes_its_results_anew(data, tmp_path):
    """The key of a plug-in's configuration covers its class's source file: after an edit the
    store no longer serves the old code's results; an unchanged file is served again."""
    plugin = tmp_path / "my_plugin.py"
    code = (
        "from sklearn.cluster import KMeans\n\n\n"
        "class Mine(KMeans):\n"
        "    def predict(self, X):\n"
        "        return super().predict(X){}\n"
    )
    plugin.write_text(code.format(""))
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(tmp_path), TESTS])}
    cmd = [
        sys.executable,
        "-m",
        "lostmetric",
        "bench",
        str(data),
        "--methods",
        "hue/my_plugin:Mine",
    ]
    cmd += ["--n-grid", "6", "--no-refine", "--seeds", "1", "--jobs", "1", "--no-progress"]
    cmd += ["--no-report", "--store", str(tmp_path / "s.db"), "--out"]

    def bench(out: str) -> str:
        done = subprocess.run([*cmd, str(tmp_path / out)], env=env, capture_output=True, text=True)
        assert done.returncode == 0, done.stderr
        return done.stdout

    assert "1 configuration computed, 0 taken" in bench("a")
    assert "0 configurations computed, 1 taken" in bench("b")
    plugin.write_text(code.format(" % 2"))
    assert "1 configuration computed, 0 taken" in bench("c")
    used = [next(csv.DictReader((tmp_path / out / "table2.csv").open()))["n_used"] for out in "abc"]
    assert used == ["6.0", "6.0", "2.0"]  # the edited module uses 2 classes


def test_a_closed_stdout_costs_no_output_file(data, tmp_path):
    """``lostmetric bench ... | head`` closes stdout early: the files are written first, and the
    exit status is that of SIGPIPE (128 + 13), not 0 as if all were well."""
    out = tmp_path / "out"
    cmd = [sys.executable, "-m", "lostmetric", "bench", str(data), "--n-grid", "3", "--no-refine"]
    cmd += ["--methods", "hue/leader", "--store", str(tmp_path / "s.db"), "--out", str(out)]
    proc = subprocess.Popen(
        [*cmd, "--jobs", "1", "--no-report"], stdout=subprocess.PIPE, stderr=subprocess.PIPE
    )
    proc.stdout.close()  # long before the command prints: it imports for a second or more
    err = proc.stderr.read().decode()
    assert proc.wait(timeout=300) == 141, err
    assert (out / "table2.csv").is_file() and (out / "settings.json").is_file()
    assert "Traceback" not in err and "Exception ignored" not in err


def test_pose_odometry_says_when_the_odometry_is_the_true_pose(tmp_path, capsys):
    """The shared Carmen logs' odometry is their corrected pose: --pose odometry changes
    nothing there, and settings.json must not claim a drifting odometry."""
    from dataclasses import replace

    from bench_helpers import make_run
    from lostmetric.sources.run import Dataset

    runs = [make_run("train-0", 0, 480), *(make_run(f"test-{i}", i + 1) for i in range(2))]
    runs = [replace(r, truth=r.odom.copy()) for r in runs]
    Dataset("same-pose", runs[:1], runs[1:], {}).save(tmp_path / "ds")
    sentences = []
    for pose in ("truth", "odometry"):
        out = tmp_path / pose
        argv = ["bench", str(tmp_path / "ds"), "--n-grid", "3", "--no-refine", "--jobs", "1"]
        argv += ["--methods", "hue/leader", "--store", str(tmp_path / "s.db"), "--out", str(out)]
        assert main([*argv, "--pose", pose, "--no-report"]) == 0
        sentences.append(json.loads((out / "settings.json").read_text())["maps built from"])
    capsys.readouterr()
    assert "drift-free" in sentences[0]
    assert (
        sentences[1].startswith("--pose odometry asked for")
        and "those of --pose truth" in (sentences[1])
    )
    assert (tmp_path / "truth" / "table2.csv").read_text() == (
        tmp_path / "odometry" / "table2.csv"
    ).read_text()
