"""The core CLI: JSON shapes, exit codes, and one-line errors for every bad input."""

import json
import math
import re

import numpy as np
import pytest

from lostmetric.cli import main
from lostmetric.demo import demo_path
from lostmetric.formats import write_path_csv


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


@pytest.fixture
def demo_csv(tmp_path):
    t, xy, theta, labels = demo_path(400, seed=1)
    path = tmp_path / "demo.csv"
    write_path_csv(path, t, xy, theta, labels)
    return path


def test_evaluate_json(capsys, demo_csv, tmp_path):
    copy = tmp_path / "copy.csv"
    copy.write_bytes(demo_csv.read_bytes())  # the same file twice is refused
    code, out, _ = run(capsys, "evaluate", str(demo_csv), str(copy), "--json", "--seed", "2")
    assert code == 0
    doc = json.loads(out)
    for key in (
        "rmse",
        "n_paths",
        "localised_fraction",
        "mean_steps",
        "mean_area",
        "n_areas",
        "criteria",
        "paths",
    ):
        assert key in doc
    assert doc["n_paths"] == 80  # 10% of 400, twice, pooled
    assert set(doc["paths"][0]) == {
        "map",
        "start_index",
        "start_area",
        "steps",
        "area",
        "score",
        "walk",
        "exhausted",
    }
    scores = [p["score"] for p in doc["paths"]]
    assert doc["rmse"] == pytest.approx(math.sqrt(sum((1 - s) ** 2 for s in scores) / 80))
    for p in doc["paths"]:
        if p["steps"] is None:
            assert p["area"] is None and p["score"] == 0


def test_evaluate_gives_an_interval_and_a_paired_comparison(capsys, demo_csv, tmp_path):
    """The RMSE's bootstrap interval, and with --against the other classification's RMSE and
    the paired difference of the same start locations, as benchmark.stats computes them."""
    from lostmetric.benchmark.stats import bootstrap_rmse, paired_comparison

    t, xy, theta, labels = demo_path(400, seed=1)
    coarse = tmp_path / "coarse.csv"
    write_path_csv(coarse, t, xy, theta, [c // 3 for c in labels])
    code, out, _ = run(capsys, "evaluate", str(demo_csv), "--json", "--no-progress")
    alone = json.loads(out)
    scores = [p["score"] for p in alone["paths"]]
    assert alone["rmse_ci"] == list(bootstrap_rmse(np.asarray(scores)))
    assert alone["rmse_ci"][0] < alone["rmse"] < alone["rmse_ci"][1]
    argv = ["evaluate", str(demo_csv), "--against", str(coarse), "--json", "--no-progress"]
    code, out, _ = run(capsys, *argv)
    doc = json.loads(out)
    _, other, _ = run(capsys, "evaluate", str(coarse), "--json", "--no-progress")
    other = json.loads(other)
    pair = paired_comparison(np.asarray(scores), np.asarray([p["score"] for p in other["paths"]]))
    assert code == 0 and doc["rmse"] == alone["rmse"]
    assert doc["against"]["rmse"] == other["rmse"]
    assert doc["against"]["difference"] == pytest.approx(other["rmse"] - alone["rmse"])
    assert doc["against"]["difference_ci"] == [pair.ci_low, pair.ci_high]
    assert doc["against"]["p_value"] == pair.p_value and doc["against"]["n_paths"] == 40
    code, out, _ = run(capsys, "evaluate", str(demo_csv), "--against", str(coarse))
    assert code == 0 and f"against {coarse}: RMSE {other['rmse']:.4f}" in out


def test_exhausted_paths_are_reported_for_both_sets_and_split_under_explore_best(
    capsys, demo_csv, tmp_path
):
    t, xy, theta, labels = demo_path(400, seed=1)
    coarse = tmp_path / "coarse.csv"
    write_path_csv(coarse, t, xy, theta, [c // 3 for c in labels])
    common = ["--max-states", "3", "--no-progress"]
    _, out, _ = run(capsys, "evaluate", str(coarse), "--json", *common)
    alone = json.loads(out)["exhausted"]
    code, out, _ = run(capsys, "evaluate", str(demo_csv), "--against", str(coarse), *common)
    assert code == 0 and alone > 0
    assert f"; {alone:,} of its paths exhausted the search budget" in out
    _, out, _ = run(capsys, "evaluate", str(demo_csv), "--against", str(coarse), "--json", *common)
    assert json.loads(out)["against"]["exhausted"] == alone
    _, out, _ = run(capsys, "evaluate", str(demo_csv), "--mode", "explore-best", "--json", *common)
    paths = json.loads(out)["paths"]
    kept = sum(p["exhausted"] and p["walk"] is not None for p in paths)
    lost = sum(p["exhausted"] and p["walk"] is None for p in paths)
    assert kept > 0 and lost > 0
    _, out, _ = run(capsys, "evaluate", str(demo_csv), "--mode", "explore-best", *common)
    assert f"search budget: {lost:,} count as lost, {kept:,} keep the best walk found" in " ".join(
        out.split()
    )


@pytest.mark.parametrize(
    "against, match",
    [
        ("self", "demo.csv: is given twice: it would be compared with itself"),
        ("shorter", "short.csv: is not the path of .*demo.csv \\(399 locations against 400"),
        ("two", "--against gives 2 paths for 1: a paired comparison scores the same paths"),
    ],
)
def test_evaluate_against_refuses_what_is_not_paired(capsys, demo_csv, tmp_path, against, match):
    t, xy, theta, labels = demo_path(400, seed=1)
    short = tmp_path / "short.csv"
    write_path_csv(short, t[:-1], xy[:-1], theta[:-1], labels[:-1])
    other = tmp_path / "other.csv"
    write_path_csv(other, t, xy, theta, labels)
    files = {"self": [demo_csv], "shorter": [short], "two": [other, short]}[against]
    code, _, err = run(capsys, "evaluate", str(demo_csv), "--against", *map(str, files))
    assert code == 2 and re.search(match, err)


def test_evaluate_options_change_the_result(capsys, demo_csv):
    base = json.loads(run(capsys, "evaluate", str(demo_csv), "--json")[1])
    strict = json.loads(
        run(capsys, "evaluate", str(demo_csv), "--json", "--criteria", "theta=0", "t_theta=1")[1]
    )
    assert strict["criteria"]["theta"] == 0 and strict["rmse"] >= base["rmse"]
    am = json.loads(run(capsys, "evaluate", str(demo_csv), "--json", "--question", "where-am-i")[1])
    assert am["localised_fraction"] >= base["localised_fraction"]
    rec = json.loads(run(capsys, "evaluate", str(demo_csv), "--json", "--mode", "recorded")[1])
    assert rec["mode"] == "recorded"


def test_the_search_budget_option_reaches_every_scoring_command(capsys, demo_csv, tmp_path):
    base = json.loads(run(capsys, "evaluate", str(demo_csv), "--json")[1])
    tight = json.loads(run(capsys, "evaluate", str(demo_csv), "--json", "--max-states", "1")[1])
    assert (base["max_states"], base["exhausted"]) == (20_000, 0)
    assert tight["max_states"] == 1 and tight["exhausted"] > 0
    assert tight["rmse"] >= base["rmse"]
    demo = json.loads(run(capsys, "demo", "--json", "--max-states", "1")[1])
    maze = json.loads(run(capsys, "starmaze", "--json", "--max-states", "1")[1])
    assert demo["exhausted"] > 0 and demo["max_states"] == 1
    assert {q["max_states"] for q in maze["questions"].values()} == {1}
    code, out, _ = run(capsys, "evaluate", str(demo_csv), "--max-states", "1")
    assert code == 0 and "search budget exhausted (1 states)" in out
    hint = (
        f"{tight['exhausted']:,} localisation paths exhausted the search budget and count as lost"
    )
    assert hint in " ".join(out.split())
    _, out, _ = run(capsys, "evaluate", str(demo_csv))
    assert "exhausted the search budget" not in out
    code, out, _ = run(capsys, "evaluate", str(demo_csv), "--mode", "recorded")
    assert code == 0 and "search budget exhausted " in out and "states)" not in out
    code, _, err = run(capsys, "demo", "--max-states", "0")
    assert code == 2 and "--max-states: must be an integer >= 1" in err


def test_evaluate_table(capsys, demo_csv):
    code, out, _ = run(capsys, "evaluate", str(demo_csv))
    assert code == 0 and "Lost Metric RMSE" in out


def test_evaluate_map_json(capsys, tmp_path):
    doc = {
        "unit": "m2",
        "areas": [
            {"id": "c", "class": 0, "size": 0.0418},
            {"id": "x", "class": 1, "size": 0.0418},
            {"id": "y", "class": 1, "size": 0.0418},
        ],
        "edges": [["c", "x"], ["c", "y"]],
    }
    path = tmp_path / "map.json"
    path.write_text(json.dumps(doc))
    code, out, _ = run(capsys, "evaluate-map", str(path), "--json")
    assert code == 0
    res = json.loads(out)
    assert res["localised_fraction"] == pytest.approx(1 / 3)
    assert [p["start_area"] for p in res["paths"]] == ["c", "x", "y"]
    assert res["paths"][0] == {
        "start_area": "c",
        "steps": 1,
        "area": pytest.approx(1.0),
        "score": 1.0,
        "walk": ["c"],
        "exhausted": False,
    }
    assert [p["walk"] for p in res["paths"][1:]] == [None, None]


def test_starmaze(capsys):
    code, out, _ = run(capsys, "starmaze", "--json")
    assert code == 0
    doc = json.loads(out)["questions"]
    assert doc["where-was-i"]["localised_fraction"] == pytest.approx(0.1)
    assert doc["where-am-i"]["localised_fraction"] == pytest.approx(1.0)
    code, out, _ = run(capsys, "starmaze", "--arms", "4")
    assert code == 0 and "20% of starts" in out


def test_threads_option(capsys, demo_csv):
    # the search threads never change a result; a count below 1 is a one-line error
    outs = []
    for threads in ("1", "3"):
        code, out, _ = run(capsys, "evaluate", str(demo_csv), "--json", "--threads", threads)
        assert code == 0
        outs.append(json.loads(out))
    assert outs[0] == outs[1] and outs[0]["n_paths"] > 10
    code, _, err = run(capsys, "starmaze", "--threads", "0")
    assert code == 2 and "--threads" in err and ">= 1" in err


@pytest.mark.parametrize("suffix", [".png", ".svg"])
def test_plots(capsys, tmp_path, demo_csv, suffix):
    fig = tmp_path / f"crit{suffix}"
    assert run(capsys, "plot-criteria", "-o", str(fig), "--figure4")[0] == 0
    head = fig.read_bytes()[:8]
    assert head.startswith(b"\x89PNG") if suffix == ".png" else b"<" in head
    out = tmp_path / f"map{suffix}"
    assert run(capsys, "plot-map", str(demo_csv), "-o", str(out))[0] == 0
    assert out.stat().st_size > 1000
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]


BAD_CSV = {
    "missing-column": ("t,x,y,class\n0,0,0,1\n", "missing column"),
    "nan": ("t,x,y,theta,class\n0,0,0,0,1\n1,nan,0,0,1\n", "line 3: x is NaN"),
    "inf": ("t,x,y,theta,class\n0,0,inf,0,1\n", "line 2: y is NaN or infinite"),
    "empty": ("t,x,y,theta,class\n", "empty"),
    "no-header": ("", "empty"),
    "text": ("t,x,y,theta,class\n0,zero,0,0,1\n", "line 2: x is not a number"),
    "short-row": ("t,x,y,theta,class\n0,0,0\n", "line 2"),
    "backwards": ("t,x,y,theta,class\n1,0,0,0,1\n0,0,0,0,1\n", "line 3: t goes backwards"),
}


@pytest.mark.parametrize("case", sorted(BAD_CSV))
def test_evaluate_bad_csv(capsys, tmp_path, case):
    text, match = BAD_CSV[case]
    path = tmp_path / f"{case}.csv"
    path.write_text(text)
    code, out, err = run(capsys, "evaluate", str(path))
    assert code == 2
    assert str(path) in err and match in err
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err


def test_evaluate_missing_file(capsys, tmp_path):
    code, _, err = run(capsys, "evaluate", str(tmp_path / "nope.csv"))
    assert code == 2 and "nope.csv" in err


GOOD = {"id": "a", "class": 1, "size": 1.0}
BAD_MAPS = {
    "unparsable": ('{"areas": [', "not valid JSON"),
    "unknown-edge": (json.dumps({"areas": [GOOD], "edges": [["a", "zz"]]}), "unknown area id"),
    "negative": (json.dumps({"areas": [{**GOOD, "size": -1}]}), "must not be negative"),
    "duplicate": (json.dumps({"areas": [GOOD, GOOD]}), "duplicate area id"),
    "no-areas": (json.dumps({"areas": []}), "non-empty"),
    "bad-unit": (json.dumps({"unit": "acres", "areas": [GOOD]}), "unit"),
    "missing-size": (json.dumps({"areas": [{"id": "a", "class": 1}]}), "missing 'size'"),
    "self-edge": (json.dumps({"areas": [GOOD], "edges": [["a", "a"]]}), "neighbour itself"),
    "nan-size": ('{"areas": [{"id": "a", "class": 1, "size": NaN}]}', "finite"),
}


@pytest.mark.parametrize("case", sorted(BAD_MAPS))
def test_evaluate_map_bad_json(capsys, tmp_path, case):
    text, match = BAD_MAPS[case]
    path = tmp_path / f"{case}.json"
    path.write_text(text)
    code, _, err = run(capsys, "evaluate-map", str(path))
    assert code == 2
    assert str(path) in err and match in err
    assert len(err.strip().splitlines()) == 1


def test_bad_criteria_and_options(capsys, demo_csv):
    code, _, err = run(capsys, "evaluate", str(demo_csv), "--criteria", "nonsense=1")
    assert code == 2 and "unknown criterion" in err
    code, _, err = run(capsys, "evaluate", str(demo_csv), "--start-fraction", "0")
    assert code == 2 and "--start-fraction" in err and "(0, 1]" in err
    code, _, err = run(capsys, "plot-criteria", "-o", "fig.bmp")
    assert code == 2 and "unsupported figure type" in err


def _starved(args):
    return len(__import__("numpy").empty(2**62, dtype="uint8"))


def _worker_killed(args):
    from joblib import Parallel, delayed

    def die():
        import os
        import signal

        os.kill(os.getpid(), signal.SIGKILL)

    return sum(Parallel(n_jobs=2)(delayed(die)() for _ in range(2)))


def _dask_worker_killed(args):
    from types import SimpleNamespace

    from distributed import KilledWorker

    raise KilledWorker("fit-1", SimpleNamespace(address="tcp://127.0.0.1:1"), 3)


@pytest.mark.parametrize(
    "func, says",
    [
        (_starved, r"out of memory;"),
        (
            _worker_killed,
            r"a worker process died \(exit codes \{SIGKILL\(-9\)(, SIGKILL\(-9\))?\}\)",
        ),
        (_dask_worker_killed, r"a worker process died \(KilledWorker\)"),
    ],
)
def test_memory_and_dead_workers_get_one_line_not_a_bug_report(capsys, monkeypatch, func, says):
    from lostmetric.cli import metric_cmds

    monkeypatch.setattr(metric_cmds, "cmd_starmaze", func)
    code, out, err = run(capsys, "starmaze")
    assert code == 2 and out == ""
    lines = err.strip().splitlines()
    assert len(lines) == 1 and re.match(f"lostmetric starmaze: error: {says}", lines[0])
    assert "Traceback" not in err and "bug" not in err and "--jobs" in err


def _cleanup_fails_after(signal_error):
    """A command stopped by ``signal_error`` whose clean-up then raises, as joblib's may when it
    stops its workers: the error is raised while the signal unwinds."""

    def func(args):
        try:
            raise signal_error
        finally:
            raise RuntimeError("the pool broke while it was stopped")

    return func


@pytest.mark.parametrize(
    "stop, says, expected",
    [("terminated", "terminated", 143), ("interrupted", "interrupted", 130)],
)
def test_an_error_while_a_signal_unwinds_still_reports_the_signal(
    capsys, monkeypatch, stop, says, expected
):
    from lostmetric.cli import Terminated, metric_cmds

    signal_error = Terminated() if stop == "terminated" else KeyboardInterrupt()
    monkeypatch.setattr(metric_cmds, "cmd_starmaze", _cleanup_fails_after(signal_error))
    code, out, err = run(capsys, "starmaze")
    assert (code, out, err.strip()) == (expected, "", f"lostmetric starmaze: {says}")


def test_a_bug_raised_while_handling_another_error_is_still_a_bug(capsys, monkeypatch):
    from lostmetric.cli import metric_cmds

    def func(args):
        try:
            raise ValueError("first")
        finally:
            raise RuntimeError("second")

    monkeypatch.setattr(metric_cmds, "cmd_starmaze", func)
    code, _, err = run(capsys, "starmaze")
    assert code == 1 and "RuntimeError: second" in err and "ValueError: first" in err
    assert err.strip().endswith("please report it with the command line and the traceback")


@pytest.mark.parametrize(
    ("labels", "expected"),
    [
        (["1", "2", "-3"], [1, 2, -3]),
        (["1", "01", "2"], ["1", "01", "2"]),
        (["7", "+7"], ["7", "+7"]),
        (["a", "1"], ["a", "1"]),
    ],
)
def test_path_csv_labels_are_integers_only_when_each_is_written_one_way(tmp_path, labels, expected):
    from lostmetric.formats import read_path_csv

    rows = "".join(f"{i},{i},0,0,{c}\n" for i, c in enumerate(labels))
    (tmp_path / "p.csv").write_text("t,x,y,theta,class\n" + rows)
    got = read_path_csv(tmp_path / "p.csv").labels
    assert list(got) == expected
    assert len(set(got)) == len(set(labels))


def test_an_area_graph_without_edges_draws_a_warning(tmp_path, capsys):
    doc = {"areas": [{"id": "a", "class": 1, "size": 1}, {"id": "b", "class": 1, "size": 1}]}
    (tmp_path / "g.json").write_text(json.dumps(doc))
    assert main(["evaluate-map", str(tmp_path / "g.json"), "--json"]) == 0
    err = capsys.readouterr().err
    assert "warning:" in err and "no 'edges', so no area neighbours another" in err
    (tmp_path / "g.json").write_text(json.dumps({**doc, "edges": []}))
    assert main(["evaluate-map", str(tmp_path / "g.json"), "--json"]) == 0
    assert capsys.readouterr().err == ""


def test_demo_takes_its_robot_area(capsys):
    """``demo --robot-area`` was accepted and ignored; it now scales the map as in evaluate."""
    scores = []
    for extra in ([], ["--robot-area", "0.5"]):
        assert main(["demo", "--json", *extra]) == 0
        scores.append(json.loads(capsys.readouterr().out)["rmse"])
    assert scores[0] != pytest.approx(scores[1], abs=0.05)


def test_version_prints_the_package_version(capsys):
    from lostmetric import __version__

    code, out, err = run(capsys, "--version")
    assert (code, out, err) == (0, f"lostmetric {__version__}\n", "")


def test_demo_says_the_file_it_wrote(capsys, tmp_path):
    out = tmp_path / "demo.csv"
    code, text, _ = run(capsys, "demo", "--locations", "300", "-o", str(out))
    assert code == 0 and out.is_file()
    assert text.splitlines()[-1] == f"wrote {out}"
    code, text, _ = run(capsys, "demo", "--locations", "300", "-o", str(out), "--json")
    assert code == 0 and json.loads(text)["wrote"] == [str(out)]
    code, text, _ = run(capsys, "demo", "--locations", "300")
    assert "wrote" not in text
    assert "wrote" not in json.loads(run(capsys, "demo", "--locations", "300", "--json")[1])
