"""Shared option definitions: one spelling of criteria, seeds, outputs, JSON and progress on every
command; and the library functions the commands call."""

from __future__ import annotations

import argparse
import json
import sys
import warnings
from dataclasses import replace
from pathlib import Path

import matplotlib
import numpy as np
import pytest

from lostmetric.cli import build_parser, main
from lostmetric.demo import demo_path, evaluate_demo
from lostmetric.errors import InputError, InputWarning
from lostmetric.metric import LostCriteria
from lostmetric.report.inspect_plot import inspect_figure, save_inspect_figure
from lostmetric.report.paths import path_record, result_record
from lostmetric.signatures import (
    STORED_CAMERA_TYPES,
    SignatureConfig,
    align_signatures,
    run_signatures,
    sign_dataset,
    sign_run,
)
from lostmetric.sources.detect import open_run
from lostmetric.sources.run import Dataset

sys.path.insert(0, str(Path(__file__).parent))
from test_readers_folder import write_frames  # noqa: E402


def commands() -> dict[str, argparse.ArgumentParser]:
    parser = build_parser()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return dict(sub.choices)


def option(p: argparse.ArgumentParser, name: str) -> argparse.Action | None:
    return next((a for a in p._actions if name in a.option_strings), None)


def parse(*argv: str) -> argparse.Namespace:
    return build_parser().parse_args(list(argv))


def test_bench_criteria_takes_every_value():
    args = parse("bench", "--criteria", "omega=3", "lambda=1")
    assert args.dataset == "essex-lab" and args.criteria == ["omega=3", "lambda=1"]
    c = LostCriteria().with_overrides(args.criteria)
    assert (c.omega, c.lam) == (3.0, 1.0)
    assert parse("bench", "--criterion", "omega=3", "--criterion", "lambda=1").criteria == [
        "omega=3",
        "lambda=1",
    ]
    args = parse("bench", "--criteria", "omega=3", "lambda=1", "--", "my-data")
    assert args.dataset == "my-data" and args.criteria == ["omega=3", "lambda=1"]
    args = parse("bench", "my-data", "--criteria", "omega=3", "lambda=1")
    assert args.dataset == "my-data" and args.criteria == ["omega=3", "lambda=1"]


def test_criteria_and_datasets_are_not_mistaken(capsys):
    assert main(["bench", "--criteria", "omega=3", "my-data"]) == 2
    err = capsys.readouterr().err
    assert "'my-data' is not of the form NAME=VALUE" in err and "needs --" in err
    assert main(["bench", "omega=3"]) == 2
    assert "is a Lost Criteria override" in capsys.readouterr().err
    assert main(["evaluate", "lambda=1"]) == 2
    assert "write --criteria lambda=1" in capsys.readouterr().err


def test_criteria_have_one_definition_everywhere():
    seen = 0
    for name, p in commands().items():
        a = option(p, "--criteria")
        if a is None:
            continue
        seen += 1
        assert a.option_strings == ["--criteria", "--criterion"], name
        assert (a.nargs, a.dest) == ("+", "criteria"), name
    assert seen >= 6


def test_every_output_is_dash_o_out():
    expected = {"evaluate", "evaluate-map", "starmaze"}  # print only
    for name, p in commands().items():
        a = option(p, "--out")
        if name in expected:
            assert a is None, name
            continue
        assert a is not None and a.option_strings[:2] == ["-o", "--out"], name
        assert a.dest == "out", name


@pytest.mark.parametrize(
    "argv, dest, value",
    [
        (["plot-criteria", "--output", "f.png"], "out", Path("f.png")),
        (["demo", "--save", "d.csv"], "out", Path("d.csv")),
        (["results", "--output", "r.md"], "out", Path("r.md")),
        (["signatures", "x", "--output", "o"], "out", Path("o")),
        (["inspect", "x", "--output", "i.png"], "out", Path("i.png")),
        (["simulate", "--gallery", "g.png"], "gallery", Path("g.png")),
        (["evaluate", "a.csv", "--seed", "4"], "start_seed", 4),
        (["evaluate", "a.csv", "--start-seed", "4"], "start_seed", 4),
        (["demo", "--seed", "5"], "dataset_seed", 5),
        (["simulate", "--seed", "6"], "dataset_seed", 6),
        (["search", "--method", "hue/kmeans", "--seed", "7"], "sampler_seed", 7),
        (["search", "--method", "hue/kmeans", "--sampler-seed", "7"], "sampler_seed", 7),
        (["bench", "--eval-seed", "8"], "start_seed", 8),
        (["bench", "--sim-seed", "9"], "dataset_seed", 9),
        (["bench", "--dataset-seed", "9"], "dataset_seed", 9),
    ],
)
def test_old_spellings_are_aliases(tmp_path, monkeypatch, argv, dest, value):
    monkeypatch.chdir(tmp_path)
    assert getattr(parse(*argv), dest) == value


def test_demo_start_seed_defaults_to_the_dataset_seed(capsys):
    assert main(["demo", "--locations", "300", "--seed", "3", "--json"]) == 0
    a = json.loads(capsys.readouterr().out)
    argv = ["demo", "--locations", "300", "--dataset-seed", "3", "--start-seed", "3", "--json"]
    assert main(argv) == 0
    assert json.loads(capsys.readouterr().out) == a


def test_every_command_has_json():
    for name, p in commands().items():
        assert option(p, "--json") is not None, name


def test_progress_commands_have_no_progress():
    for name in ("bench", "search", "simulate", "signatures"):
        assert option(commands()[name], "--no-progress") is not None, name


def test_simulate_draws_no_progress_when_stderr_is_not_a_terminal(tmp_path, monkeypatch, capsys):
    import lostmetric.sources.sim as sim

    calls = []

    def fake(scene, out, **kwargs):
        calls.append(kwargs["progress"])
        return Path(out)

    monkeypatch.setattr(sim, "make_dataset", fake)
    monkeypatch.setattr(sys.stderr, "isatty", lambda: False, raising=False)
    assert main(["simulate", "-o", str(tmp_path / "a")]) == 0
    monkeypatch.setattr(sys.stderr, "isatty", lambda: True, raising=False)
    assert main(["simulate", "-o", str(tmp_path / "b")]) == 0
    assert main(["simulate", "-o", str(tmp_path / "c"), "--no-progress"]) == 0
    assert calls == [False, True, False]
    capsys.readouterr()
    assert main(["simulate", "-o", str(tmp_path / "d"), "--json"]) == 0
    assert json.loads(capsys.readouterr().out) == {"wrote": [str(tmp_path / "d")]}


def test_simulate_bare_gallery_takes_out(tmp_path, monkeypatch, capsys):
    import lostmetric.sources.sim as sim

    monkeypatch.setattr(sim, "gallery", lambda target, scene, seed, config: Path(target))
    assert main(["simulate", "--gallery", "-o", str(tmp_path / "g.png")]) == 0
    assert capsys.readouterr().out == f"wrote {tmp_path / 'g.png'}\n"
    assert main(["simulate", "--gallery", "-o", str(tmp_path / "g.jpg")]) == 2
    assert "g.jpg" in capsys.readouterr().err
    assert main(["simulate", "--gallery"]) == 2
    assert "give -o/--out PNG" in capsys.readouterr().err


def test_plot_json(tmp_path, capsys):
    fig = tmp_path / "f.png"
    assert main(["plot-criteria", "-o", str(fig), "--json"]) == 0
    assert json.loads(capsys.readouterr().out) == {"wrote": [str(fig)]}


def test_demo_library_matches_the_command(capsys):
    t, xy, theta, labels = demo_path(400, seed=2)
    assert xy.shape == (400, 2) and t[1] == pytest.approx(0.2)
    assert np.all(np.abs(theta) <= np.pi) and labels.min() >= 0
    result = evaluate_demo(xy, labels, start_seed=2)
    assert main(["demo", "--locations", "400", "--seed", "2", "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc == result_record(result, ["demo"], True)
    assert doc["rmse"] == result.rmse and len(doc["paths"]) == result.n_paths


def test_path_record():
    _, xy, _, labels = demo_path(300, seed=0)
    result = evaluate_demo(xy, labels)
    p = result.paths[0]
    row = path_record(p, 0.5, "m")
    fields = ["start_area", "steps", "area", "score", "walk", "exhausted"]
    assert list(row) == ["map", "start_index", *fields]
    assert row["map"] == "m" and row["score"] == (0.5 if p.localised else 0.0)
    assert list(path_record(p, 0.5, with_map=False)) == fields
    assert path_record(p, 0.5, start_area="A")["start_area"] == "A"
    walked = next(q for q in result.paths if q.localised and q.steps > 1)
    ids = [f"a{i}" for i in range(max(walked.walk) + 1)]
    assert path_record(walked, 1.0)["walk"] == list(walked.walk)
    assert path_record(walked, 1.0, ids=ids)["walk"] == [f"a{i}" for i in walked.walk]
    assert path_record(walked, 1.0)["exhausted"] is False
    doc = result_record(result)
    assert doc["paths"][0]["map"] == 0 and doc["exhausted"] >= 0


@pytest.fixture
def camera_run(tmp_path):
    rng = np.random.default_rng(3)
    frames = rng.integers(0, 256, (70, 40, 50, 3), dtype=np.uint8)
    folder = tmp_path / "src"
    write_frames(folder, frames)
    rows = "".join(f"{i * 0.2},{i * 0.01},{i * 0.02},0\n" for i in range(len(frames)))
    (folder / "poses.csv").write_text("t,x,y,theta\n" + rows)
    return open_run(folder)


def test_run_signatures_and_sign_dataset(camera_run):
    cfg = SignatureConfig(radii=(5, 15), sectors=8)
    done = []
    sigs = run_signatures(camera_run, ["hue", "red"], cfg, progress=done.append)
    assert list(sigs) == ["hue", "red"] and done == [64, 6]
    full = sign_run(camera_run, cfg)
    np.testing.assert_array_equal(sigs["hue"], full.signatures["hue"])
    assert set(run_signatures(camera_run, cfg=cfg)) == set(STORED_CAMERA_TYPES)
    with pytest.raises(Exception, match="no signature type 'range'"):
        run_signatures(camera_run, ["range"], cfg)
    ds = Dataset("d", [replace(camera_run, name="a")], [replace(camera_run, name="b")])
    signed = sign_dataset(ds, cfg)
    assert [r.name for r in signed.runs] == ["a", "b"] and signed.name == "d"
    assert all(r.frames is None for r in signed.runs)
    np.testing.assert_array_equal(signed.test[0].signatures["hue"], full.signatures["hue"])
    assert sign_dataset(ds, cfg, frames=True).train[0].frames is not None
    bad = Dataset(
        "d", [replace(camera_run, name="a")], [replace(camera_run, name="b", frames=None)]
    )
    with pytest.raises(InputError) as err:
        sign_dataset(bad, cfg)
    assert err.value.where.startswith("run b")
    aligned = sign_dataset(Dataset("d", ds.train, ds.test, {"aligned": True}), cfg)
    assert aligned.meta["aligned"] is True
    ref = full.signatures["hue"][0]  # the first training signature
    np.testing.assert_array_equal(
        aligned.test[0].signatures["hue"], align_signatures(full.signatures["hue"], ref)[0]
    )
    assert not np.array_equal(aligned.test[0].signatures["hue"], full.signatures["hue"])


def test_inspect_figure_keeps_the_backend(camera_run, tmp_path):
    backend = matplotlib.get_backend()
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # an annulus that fits draws no warning
        fig = inspect_figure(camera_run, SignatureConfig(radii=(5, 15), sectors=8))
    assert len(fig.axes) == 2 and fig.axes[0].get_title().endswith(": path")
    with pytest.warns(InputWarning, match="annulus outside the frame.*would refuse it"):
        save_inspect_figure(camera_run, tmp_path / "i.png")  # the default 90-130 px annulus
    assert (tmp_path / "i.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert matplotlib.get_backend() == backend


def test_bench_search_and_results_json(tmp_path, capsys):
    from bench_helpers import make_dataset

    data = make_dataset(tmp_path / "ds")
    store = tmp_path / "r.sqlite"
    argv = ["bench", str(data), "--n-grid", "3,6", "--no-refine", "--seeds", "1"]
    argv += ["--methods", "hue/kmeans,hue/leader", "--store", str(store), "--jobs", "1"]
    assert main([*argv, "--json", "-o", str(tmp_path / "out"), "--no-report"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["computed"] == 4 and doc["failed"] == 0
    assert {r["method"] for r in doc["table"]} == {"hue/kmeans", "hue/leader"}
    assert doc["best"] == doc["table"][0]["method"] and doc["comparison"] is not None
    assert str(tmp_path / "out" / "table2.csv") in doc["wrote"]
    assert doc["from_store"] == 0 and "skipped" not in doc  # skipped: impossible, per row
    assert main(argv) == 0
    assert "0 configurations computed, 4 taken from the store" in capsys.readouterr().out
    assert main([*argv, "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["from_store"] == 4
    assert main(["results", "--store", str(store), "--json"]) == 0
    rows = json.loads(capsys.readouterr().out)
    assert len(rows) == 4 and {r["module"] for r in rows} == {"kmeans", "leader"}
    md = tmp_path / "r.md"
    assert main(["results", "--store", str(store), "--json", "-o", str(md)]) == 0
    assert json.loads(capsys.readouterr().out) == {"wrote": [str(md)], "results": 4}


def test_signatures_and_dataset_json(camera_run, tmp_path, capsys):
    folder = tmp_path / "src"
    sampling = ["--radii", "5,15", "--sectors", "8"]
    out = tmp_path / "run"
    assert main(["signatures", str(folder), "-o", str(out), "--json", *sampling]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc == {
        "wrote": [str(out)],
        "frames": 70,
        "signature_types": sorted(doc["signature_types"]),
    }
    assert set(doc["signature_types"]) == set(STORED_CAMERA_TYPES)
    ds = tmp_path / "ds"
    argv = ["dataset", str(folder), "-o", str(ds), "--test-runs", "2", "--json", *sampling]
    assert main(argv) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["wrote"] == [str(ds)] and doc["train_frames"] > 0
    assert set(doc["signature_types"]) == set(STORED_CAMERA_TYPES)


def test_summarise_source_is_what_inspect_prints(camera_run, tmp_path, capsys):
    from lostmetric.sources.summary import LONG_RUN_S, run_warnings, summarise_source

    folder = tmp_path / "src"
    info, run = summarise_source(folder)
    assert run is not None and len(run) == 70
    assert info["frames"] == 70 and info["warnings"] == run_warnings(run) == []
    assert main(["inspect", str(folder), "--json"]) == 0
    assert json.loads(capsys.readouterr().out) == info
    slow = replace(camera_run, t=camera_run.t * (2 * LONG_RUN_S / camera_run.duration_s))
    assert "timestamps are probably wrong" in run_warnings(slow)[-1]


def test_progress_bar_draws_nothing_when_stderr_is_not_a_terminal(capfd):
    """Library callers too (e.g. the dataset a first `bench` simulates): no bar in a log file."""
    from lostmetric.progress import progress_bar

    with progress_bar("work", 3) as advance:
        for _ in range(3):
            advance()
    assert capfd.readouterr().err == ""
