"""Map-scale readings and the fewest-starts rule of the benchmark."""

from __future__ import annotations

import csv
import json
import math

import numpy as np
import pytest

from bench_helpers import make_dataset
from lostmetric.benchmark.classspace import run_benchmark
from lostmetric.benchmark.config import (
    PIONEER_AREA_M2,
    SPACING_RADII,
    Configuration,
    Method,
    Settings,
    scaled_map,
)
from lostmetric.benchmark.evaluate import fit_module, load_dataset, map_pose, signatures_of
from lostmetric.cli import main
from lostmetric.errors import InputError
from lostmetric.inference_map import build_inference_map
from lostmetric.metric import choose_starts, evaluate_maps, start_counts


def test_scaled_map_readings():
    assert scaled_map("robot", 0.9) == (None, PIONEER_AREA_M2)
    assert scaled_map("robot", 0.9, 0.5, 0.1) == (0.5, 0.1)
    r, a = scaled_map("spacing", 0.9)
    assert r == pytest.approx(SPACING_RADII * 0.9) and a == pytest.approx(math.pi * r**2)
    assert scaled_map("spacing", 0.9, growth_radius=2.0) == (2.0, pytest.approx(4 * math.pi))
    assert scaled_map("spacing", 0.9, 2.0, 0.5) == (2.0, 0.5)
    # The paper's robot: radius sqrt(0.0418 / pi) = 0.115 m, so the reading keeps robot areas.
    r, a = scaled_map("spacing", math.sqrt(PIONEER_AREA_M2 / math.pi) / SPACING_RADII)
    assert a == pytest.approx(PIONEER_AREA_M2, rel=1e-5)
    with pytest.raises(InputError, match="map scale must be"):
        scaled_map("metres", 1.0)
    with pytest.raises(InputError, match="do not move"):
        scaled_map("spacing", float("nan"))
    with pytest.raises(InputError, match="growth radius must be a positive"):
        scaled_map("spacing", 1.0, growth_radius=-1.0)


def test_settings_record_the_reading():
    d = Settings(map_scale="spacing", growth_radius=2.7, robot_area=22.9).to_dict()
    assert d["map_scale"] == "spacing" and d["min_starts"] == 300 and d["growth_radius"] == 2.7


def test_choose_starts_at_least():
    rng = np.random.default_rng(0)
    assert choose_starts(50, 0.1, rng).size == 5
    assert choose_starts(50, 0.1, rng, at_least=20).size == 20
    assert choose_starts(50, 0.1, rng, at_least=80).size == 50  # every location, no more
    # With the same count, the same draws: the fraction alone decides for large maps.
    a = choose_starts(5000, 0.1, np.random.default_rng(3), at_least=300)
    b = choose_starts(5000, 0.1, np.random.default_rng(3))
    np.testing.assert_array_equal(a, b)


def test_min_starts_shared_out_over_maps():
    maps = []
    for n in (40, 80):
        x = np.linspace(0, n * 0.05, n)
        maps.append(build_inference_map(np.c_[x, 0 * x], (np.arange(n) // 7) % 3))
    few = evaluate_maps(maps, start_fraction=0.1, seed=0)
    assert few.scores.size == 4 + 8
    more = evaluate_maps(maps, start_fraction=0.1, seed=0, min_starts=60)
    assert more.scores.size == 20 + 40  # in proportion to the map sizes
    every = evaluate_maps(maps, start_fraction=0.1, seed=0, min_starts=300)
    assert every.scores.size == 120  # fewer locations than asked: all of them
    assert start_counts([40, 80], 0.1, 60) == [20, 40] and start_counts([40, 80], 0.1) == [4, 8]
    assert start_counts([40, 80], 0.1, 10**400) == [40, 80]  # no float overflow
    assert start_counts([3, 4], 0.1, 5) == [3, 3]  # 15/7 and 20/7 rounded up


def _write_exact_csv(path, t, xy, theta, labels):
    """A path CSV with every float as Python writes it back exactly (`write_path_csv` rounds to
    micrometres, which moves an RMSE in its ninth digit)."""
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["t", "x", "y", "theta", "class"])
        for row in zip(t, xy[:, 0], xy[:, 1], theta, labels, strict=True):
            w.writerow([repr(float(v)) for v in row[:4]] + [int(row[4])])


def test_evaluate_reproduces_a_bench_configuration_of_laser_data(tmp_path, capsys):
    """A bench configuration's classified test runs, exported as path CSVs, score the bench's
    RMSE and paths exactly with evaluate --map-scale spacing --min-starts 300."""
    dataset = make_dataset(tmp_path / "ds", kind="laser")
    method = Method("hue", "kmeans")
    run = run_benchmark(dataset, [method], n_grid=[6], seeds=1, n_jobs=1, refine=False)
    settings, bench = run.settings, run.results[0]
    assert settings.map_scale == "spacing"  # the bench's default for laser data
    ds = load_dataset(dataset)
    seed = Configuration(method, bench.n, bench.seed).fit_seed(settings)
    module = fit_module(method, bench.n, seed, signatures_of(ds.train, "hue"))
    names = []
    for r in ds.test:
        xy, _ = map_pose(r, settings.pose)
        names.append(str(tmp_path / f"{r.name}.csv"))
        _write_exact_csv(names[-1], r.t, xy, r.odom[:, 2], module.predict(r.signatures["hue"]))
    common = [*names, "--json", "--no-progress", "--start-seed", str(settings.eval_seed)]

    assert main(["evaluate", *common, "--map-scale", "spacing", "--min-starts", "300"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["rmse"] == bench.rmse and doc["n_paths"] == bench.scores.size > 3 * 24
    np.testing.assert_array_equal([p["score"] for p in doc["paths"]], np.nan_to_num(bench.scores))
    assert (doc["growth_radius"], doc["robot_area"]) == (
        settings.growth_radius,
        settings.robot_area,
    )
    assert doc["map_scale"] == "spacing" and doc["min_starts"] == 300

    # The defaults are unchanged: the Pioneer's radius and area, 10% of each map's locations.
    assert main(["evaluate", *common]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["n_paths"] == 3 * 24 and doc["rmse"] != bench.rmse
    assert doc["robot_area"] == PIONEER_AREA_M2 and doc["map_scale"] == "robot"
    assert doc["growth_radius"] == pytest.approx(math.sqrt(PIONEER_AREA_M2 / math.pi))


def test_evaluate_map_scale_with_an_explicit_radius_or_area(tmp_path, capsys):
    """As in bench, a given --growth-radius or --robot-area wins over the map scale's, and the
    spacing reading's area unit follows the radius given."""
    x = np.linspace(0.0, 4.0, 81)  # 0.05 m apart
    path = tmp_path / "p.csv"
    _write_exact_csv(path, x, np.c_[x, 0 * x], 0 * x, (np.arange(81) // 9) % 4)

    def geometry(*extra):
        assert main(["evaluate", str(path), "--json", "--no-progress", *extra]) == 0
        doc = json.loads(capsys.readouterr().out)
        return doc["growth_radius"], doc["robot_area"]

    assert geometry("--map-scale", "spacing") == (0.15, round(math.pi * 0.15**2, 9))
    radius = ("--growth-radius", "0.4")
    assert geometry("--map-scale", "spacing", *radius) == (0.4, round(math.pi * 0.16, 9))
    assert geometry("--map-scale", "spacing", "--robot-area", "0.1") == (0.15, 0.1)
    assert geometry("--map-scale", "robot", *radius) == (0.4, PIONEER_AREA_M2)


@pytest.mark.parametrize("command", ["evaluate", "plot-map"])
def test_spacing_scale_of_a_path_that_does_not_move(tmp_path, capsys, command):
    path = tmp_path / "still.csv"
    _write_exact_csv(path, np.arange(5.0), np.zeros((5, 2)), np.zeros(5), [0, 1, 0, 1, 0])
    argv = [command, str(path), "--map-scale", "spacing"]
    if command == "plot-map":
        argv += ["-o", str(tmp_path / "m.png")]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert f"{path}: --map-scale spacing: no path moves 1 mm or more" in err
    assert "(give --growth-radius)" in err


def test_a_dataset_whose_test_runs_do_not_move_is_named(tmp_path, capsys):
    """The spacing reading's error named no dataset, from bench and from run_benchmark."""
    from bench_helpers import make_run
    from lostmetric.benchmark.classspace import run_benchmark
    from lostmetric.cli import main
    from lostmetric.sources.run import Dataset, Run

    still = [
        Run(f"test-{i}", r.t, np.zeros_like(r.odom), signatures=r.signatures)
        for i, r in enumerate([make_run("x", 1), make_run("y", 2)])
    ]
    path = tmp_path / "still-ds"
    Dataset("still", [make_run("train-0", 0, 480)], still, {}).save(path)
    argv = ["bench", str(path), "--map-scale", "spacing", "--store", str(tmp_path / "s.db")]
    assert main([*argv, "--methods", "hue/kmeans", "--n-grid", "4"]) == 2
    assert capsys.readouterr().err == (
        f"lostmetric bench: error: {path}: the test runs do not move: no location spacing to "
        "scale the map by\n"
    )
    with pytest.raises(InputError, match=f"^{path}: the test runs do not move"):
        run_benchmark(path, ["hue/kmeans"], settings=Settings(map_scale="spacing"), n_grid=[4])


@pytest.mark.parametrize("command", ["evaluate", "plot-map", "bench", "search"])
def test_a_map_scale_that_sets_nothing_is_refused(command, tmp_path, capsys):
    """With both --growth-radius and --robot-area given, --map-scale would do nothing."""
    argv = [command, str(tmp_path / "none.csv"), "--map-scale", "spacing"]
    argv += ["--growth-radius", "0.2", "--robot-area", "0.1"]
    argv += {"plot-map": ["-o", str(tmp_path / "m.png")], "search": ["--method", "hue/kmeans"]}.get(
        command, []
    )
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert (
        f"lostmetric {command}: error: --map-scale has no effect here: --growth-radius and" in err
    )
