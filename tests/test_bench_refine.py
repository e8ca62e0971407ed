"""Refinement of the class-space search, failures as results, map pose, and `compare`."""

from __future__ import annotations

import csv
import json
import sqlite3
import sys
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from lostmetric.benchmark.classspace import (
    MethodFailedWarning,
    grid_ratio,
    next_probe,
    run_benchmark,
)
from lostmetric.benchmark.compare import compare_pair, read_ranking
from lostmetric.benchmark.config import Method, Settings, make_params
from lostmetric.benchmark.datasets import describe
from lostmetric.benchmark.store import ResultStore
from lostmetric.cli import main
from lostmetric.errors import InputError

TESTS = str(Path(__file__).parent)
if TESTS not in sys.path:
    sys.path.insert(0, TESTS)

from bench_helpers import make_dataset, make_drifting_dataset  # noqa: E402


def search(f, grid, low=2, high=10_000):
    """Drive `next_probe` on a deterministic curve ``f``; return (best N, every N tried)."""
    means = {n: f(n) for n in grid}
    tried = set(grid)
    ratio = grid_ratio(grid)
    while (n := next_probe(means, tried, low, high, ratio)) is not None:
        assert n not in tried and low <= n <= high
        tried.add(n)
        means[n] = f(n)
    return min(means, key=lambda n: (means[n], n)), tried


def test_golden_refinement_finds_the_integer_minimum():
    best, tried = search(lambda n: (n - 37) ** 2, [4, 16, 64])
    assert best == 37 and {36, 38} <= tried
    assert len(tried) <= 3 + 12


def test_range_is_extended_until_the_curve_turns_up():
    best, tried = search(lambda n: abs(n - 300), [4, 16, 64], high=5000)
    assert best == 300 and max(tried) > 300
    best, tried = search(lambda n: -n, [4, 16, 64], high=90)  # still falling at the top
    assert best == 90 and max(tried) == 90
    best, _ = search(lambda n: n, [8, 16, 64], low=2)  # minimum below the grid
    assert best == 2


@settings(max_examples=60, deadline=None)
@given(st.integers(2, 2000), st.floats(0.1, 10.0))
def test_search_finds_the_minimum_of_any_convex_curve(target, scale):
    best, tried = search(lambda n: scale * abs(n - target) ** 1.5, [2, 6, 21, 68, 222, 400])
    assert best == target
    assert len(tried) <= 6 + 40


@pytest.fixture(scope="module")
def dataset(tmp_path_factory):
    return describe(make_dataset(tmp_path_factory.mktemp("refine") / "ds"))


def test_refined_best_n_leaves_the_grid_and_is_stored(dataset, tmp_path):
    methods = [Method("hue", "kmeans"), Method("intensity", "leader")]
    kw = dict(n_grid=[4, 16, 64], seeds=2, n_jobs=1)
    with ResultStore(tmp_path / "r.sqlite") as store:
        run = run_benchmark(dataset, methods, store, **kw)
        again = run_benchmark(dataset, methods, store, **kw)
        plain = run_benchmark(dataset, methods, store, refine=False, **kw)
    assert again.computed == 0 and again.skipped == len(run.results) > 3 * 2 + 3
    assert [m.row() for m in again.table] == [m.row() for m in run.table]
    assert len(plain.results) == 3 * 2 + 3
    stages = {d["stage"] for d in run.curves()}
    assert stages == {"grid", "refine"}
    for m in run.table:
        curve = {}
        for r in run.results:
            if (r.signature, r.module) == (m.signature, m.module):
                curve.setdefault(r.n, []).append(r.rmse)
        mean = {n: np.mean(v) for n, v in curve.items()}
        assert m.best_n == min(mean, key=lambda n: (mean[n], n))
        assert m.at_edge == (m.best_n in (min(mean), max(mean)))
        if not m.at_edge:  # single-class resolution around an interior minimum
            assert m.best_n - 1 in mean and m.best_n + 1 in mean
        assert 1 <= m.n_used <= m.best_n


def test_failures_and_warnings_are_results(dataset, tmp_path, capsys):
    fragile = Method("hue", "bench_helpers:FragileKMeans", make_params({"max_ok": 5}))
    broken = Method("intensity", "bench_helpers:FragileKMeans", make_params({"max_ok": 1}))
    with (
        ResultStore(":memory:") as store,
        pytest.warns(MethodFailedWarning, match="intensity/bench_helpers:FragileKMeans: every"),
    ):
        run = run_benchmark(
            dataset, [fragile, broken], store, n_grid=[3, 8], seeds=1, n_jobs=1, refine=False
        )
    ok, failed = run.table
    assert ok.ok and ok.best_n == 3 and ok.failed == 1
    assert ok.first_failure == "RuntimeError: cannot make 8 classes"
    assert not failed.ok and failed.failed == 2 and failed.best_n is None
    assert failed.row()["best_n"] == "" and failed.first_failure.startswith("RuntimeError")
    good = next(r for r in run.results if r.ok)
    assert good.warnings == ["UserWarning: fragile fit"]
    assert run.best.label == ok.label and run.runner_up is None and run.failed == 3

    argv = ["bench", str(dataset.path), "--methods", "intensity/bench_helpers:FragileKMeans"]
    argv += ["--params", 'bench_helpers:FragileKMeans={"max_ok": 1}', "--n-grid", "3,8"]
    argv += ["--seeds", "1", "--jobs", "1", "--no-refine", "--store", str(tmp_path / "f.sqlite")]
    assert main(argv) == 2
    captured = capsys.readouterr()
    assert "FAILED: all 2 configurations (RuntimeError: cannot make 3 classes)" in captured.out
    err = captured.err.strip()
    assert "\n" not in err and err.startswith("lostmetric bench: error: no configuration")
    assert "cannot make 3 classes" in err


def test_pose_setting_changes_the_maps_and_is_recorded(tmp_path, capsys):
    data = make_drifting_dataset(tmp_path / "drift")
    ds = describe(data)
    method = [Method("hue", "kmeans")]
    with ResultStore(tmp_path / "r.sqlite") as store:
        truth = run_benchmark(ds, method, store, n_grid=[6], seeds=1, n_jobs=1, refine=False)
        odom = run_benchmark(
            ds,
            method,
            store,
            n_grid=[6],
            seeds=1,
            n_jobs=1,
            refine=False,
            settings=Settings(pose="odometry"),
        )
    assert truth.results[0].key != odom.results[0].key
    assert truth.results[0].rmse != odom.results[0].rmse
    with pytest.raises(InputError, match="pose must be one of truth, odometry"):
        Settings(pose="gps")
    base = ["bench", str(data), "--methods", "hue/kmeans", "--n-grid", "6", "--seeds", "1"]
    base += ["--jobs", "1", "--no-refine", "--no-report", "--store", str(tmp_path / "c.sqlite")]
    for pose in ("truth", "odometry"):
        assert main([*base, "--pose", pose, "--out", str(tmp_path / pose)]) == 0
        saved = json.loads((tmp_path / pose / "settings.json").read_text())
        assert saved["setting pose"] == pose
        assert ("drift-free" in saved["maps built from"]) == (pose == "truth")
    capsys.readouterr()


def test_store_gains_the_new_columns(tmp_path):
    db = tmp_path / "old.sqlite"
    with ResultStore(db):
        pass
    conn = sqlite3.connect(db)
    conn.execute("ALTER TABLE results DROP COLUMN warnings")
    conn.execute("ALTER TABLE results DROP COLUMN fitted")
    conn.commit()
    conn.close()
    with ResultStore(db) as store:
        names = {r[1] for r in store._conn.execute("PRAGMA table_info(results)")}
    assert {"warnings", "fitted"} <= names


def _table(folder: Path, rows) -> Path:
    folder.mkdir(parents=True)
    with open(folder / "table2.csv", "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["signature", "module", "best_n", "rmse"])
        w.writerows(rows)
    return folder


def test_compare_kendall_tau_closed_form(tmp_path, capsys):
    base = [("red", "kmeans", 10, 0.1), ("blue", "kmeans", 12, 0.2), ("hue", "fcm", 9, 0.3)]
    base.append(("green", "gcs", 30, 0.4))
    a = _table(tmp_path / "a", base)
    swapped = [base[1][:3] + (0.1,), base[0][:3] + (0.2,), *base[2:]]
    b = _table(tmp_path / "b", swapped)
    rev = [r[:3] + (1.0 - r[3],) for r in base]
    c = _table(tmp_path / "c", [*rev, ("sat", "leader", "", "")])
    circ = [r if r[0] != "hue" else ("hue-circular", *r[1:]) for r in base]
    d = _table(tmp_path / "d", circ)
    ra, rb, rc = (read_ranking(f) for f in (a, b, c))
    assert compare_pair(ra, ra)["tau"] == pytest.approx(1.0)
    one_swap = compare_pair(ra, rb)
    assert one_swap["tau"] == pytest.approx(4 / 6)  # 5 concordant, 1 discordant pair
    assert {m["method"] for m in one_swap["moved"][:2]} == {"red/kmeans", "blue/kmeans"}
    assert compare_pair(ra, rc)["tau"] == pytest.approx(-1.0) and len(rc.rmse) == 4
    assert compare_pair(ra, read_ranking(d))["methods"] == 3
    assert compare_pair(ra, read_ranking(d, {"hue-circular": "hue"}))["tau"] == 1.0
    out = tmp_path / "cmp"
    assert main(["compare", str(a), str(b), str(d), "--alias", "hue-circular=hue", "--json"]) == 0
    pairs = json.loads(capsys.readouterr().out)
    assert [p["tau"] for p in pairs] == pytest.approx([4 / 6, 1.0, 4 / 6])
    assert main(["compare", str(a), str(b), "--out", str(out)]) == 0
    assert "| a | b |" in capsys.readouterr().out
    assert (out / "compare.png").read_bytes()[:4] == b"\x89PNG" and (out / "compare.csv").exists()
    assert main(["compare", str(a), str(tmp_path / "none")]) == 2
    assert "no table2.csv" in capsys.readouterr().err


def test_compare_of_folders_with_no_method_in_common_says_so(tmp_path, capsys):
    """It printed a row of empty cells and exited 0."""
    a = _table(tmp_path / "a", [("red", "kmeans", 10, 0.1), ("blue", "kmeans", 12, 0.2)])
    b = _table(tmp_path / "b", [("hue-circular", "fcm", 9, 0.3)])
    c = _table(tmp_path / "c", [("red", "kmeans", 8, 0.3), ("hue", "fcm", 9, 0.2)])
    assert main(["compare", str(a), str(b)]) == 2
    out, err = capsys.readouterr()
    assert out == ""
    assert err == (
        f"lostmetric compare: error: {a} and {b} have no method in common: {a} has blue/kmeans, "
        f"red/kmeans, {b} has hue-circular/fcm: nothing to compare\n"
    )
    # the hint only where renaming a signature could make methods match: a module in common
    d = _table(tmp_path / "d", [("hue-circular", "kmeans", 9, 0.3)])
    assert main(["compare", str(a), str(d)]) == 2
    assert "have no method in common (--alias SIG=SIG renames a signature): " in (
        capsys.readouterr().err
    )
    assert main(["compare", str(a), str(b), str(c), "--alias", "hue-circular=hue"]) == 0
    out, err = capsys.readouterr()
    assert err == (
        f"lostmetric compare: warning: {a} and {b} have no method in common: {a} has "
        f"blue/kmeans, red/kmeans, {b} has hue/fcm: their row is empty\n"
        f"lostmetric compare: warning: {a} and {c} share one method only (red/kmeans): Kendall's "
        "tau needs two, so their row has none\n"
        f"lostmetric compare: warning: {b} and {c} share one method only (hue/fcm): Kendall's "
        "tau needs two, so their row has none\n"
    )
    assert len(out.splitlines()) == 2 + 3  # header, rule, three pairs
