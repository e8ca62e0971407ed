"""A corpus of hostile inputs over every command and input format, built at test time.

Each case makes its inputs in a fresh folder, runs the command line in-process and asserts: exit
status 2, one line ``lostmetric CMD: error: ...`` naming the file (or the option) at fault, no
traceback, and nothing written, removed or changed in the folder (nor in ``LOSTMETRIC_HOME``).
"""

from __future__ import annotations

import gzip
import json
import os
import shutil
import sqlite3
import sys
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).parent))
from bench_helpers import make_dataset, make_run  # noqa: E402
from lostmetric.cli import main  # noqa: E402
from test_readers_folder import write_frames  # noqa: E402

Builder = Callable[[Path], tuple[list[str], str]]
CASES: dict[str, Builder] = {}


def case(name: str, argv: list[str], needle: str) -> None:
    """A case whose inputs are the base files only; ``{d}`` in an argument is the case folder."""

    def build(d: Path) -> tuple[list[str], str]:
        return [a.format(d=d) for a in argv], needle.format(d=d)

    assert name not in CASES, name
    CASES[name] = build


def builder(name: str):
    """Register ``fn(d) -> (argv, needle)`` that also writes hostile files into ``d``."""

    def wrap(fn: Builder) -> Builder:
        assert name not in CASES, name
        CASES[name] = fn
        return fn

    return wrap


# ----------------------------------------------------------------------- valid base inputs
def make_base(d: Path) -> None:
    """Valid inputs that the cases copy into their folder and then break."""
    from lostmetric.demo import demo_path
    from lostmetric.formats import write_path_csv

    t, xy, theta, labels = demo_path(300, 0)
    xy = xy + 1e-6 * np.arange(len(xy))[:, None]  # no repeated point: no warning line
    write_path_csv(d / "path.csv", t, xy, theta, labels)
    graph = {
        "unit": "robot-area",
        "areas": [{"id": "a", "class": 1, "size": 1.0}, {"id": "b", "class": 2, "size": 2.0}],
        "edges": [["a", "b"]],
    }
    (d / "graph.json").write_text(json.dumps(graph))
    make_run("run", 3, 60).save(d / "run")
    make_dataset(d / "ds")
    frames = np.random.default_rng(1).integers(0, 256, (4, 60, 80, 3), dtype=np.uint8)
    write_frames(d / "folder", frames)
    (d / "folder" / "poses.csv").write_text(
        "t,x,y,theta\n" + "".join(f"{0.1 * i},{i},{i},0\n" for i in range(4))
    )
    (d / "carmen.log").write_text("".join(flaser(i) for i in range(30)))
    scene = json.loads((RESOURCES / "starmaze.json").read_text())
    (d / "scene.json").write_text(json.dumps(scene))


RESOURCES = (
    Path(__file__).resolve().parents[1] / "src" / "lostmetric" / "sources" / "sim" / "scenes"
)


def flaser(i: int, n: int = 8, ranges: str | None = None, pose: str | None = None) -> str:
    r = (
        ranges
        if ranges is not None
        else " ".join(f"{1 + 0.1 * ((i + k) % 7):.2f}" for k in range(n))
    )
    p = pose if pose is not None else f"{0.1 * i} 0 0 {0.1 * i} 0 0"
    return f"FLASER {n} {r} {p} {i * 0.5:.3f} host {i * 0.5:.3f}\n"


def copy(d: Path, name: str) -> Path:
    src = BASE / name
    dst = d / name
    if src.is_dir():
        shutil.copytree(src, dst)
    else:
        shutil.copy2(src, dst)
    return dst


BASE: Path = Path("/nonexistent")


# ------------------------------------------------------------------------ options, all commands
CSV = "{base}/path.csv"
SIMPLE = {
    # evaluate: numbers the parser must refuse
    "evaluate-seed-negative": (["evaluate", CSV, "--seed", "-1"], "--seed"),
    "evaluate-seed-huge": (["evaluate", CSV, "--seed", str(2**40)], "--seed"),
    "evaluate-seed-text": (["evaluate", CSV, "--seed", "x"], "--seed"),
    "evaluate-seed-5001-digits": (["evaluate", CSV, "--seed", "9" * 5001], "--seed"),
    "evaluate-max-steps-0": (["evaluate", CSV, "--max-steps", "0"], "--max-steps"),
    "evaluate-max-steps-negative": (["evaluate", CSV, "--max-steps", "-1"], "--max-steps"),
    "evaluate-max-steps-float": (["evaluate", CSV, "--max-steps", "1.5"], "--max-steps"),
    "evaluate-max-steps-huge": (["evaluate", CSV, "--max-steps", "9" * 25], "--max-steps"),
    "starmaze-max-steps-huge": (["starmaze", "--max-steps", "9" * 25], "--max-steps"),
    "plot-criteria-name-too-long": (["plot-criteria", "-o", "{d}/" + "a" * 300 + ".png"], "-o"),
    "demo-name-too-long": (["demo", "-o", "{d}/" + "a" * 300 + ".csv"], "-o"),
    "demo-bad-criteria-writes-no-csv": (
        ["demo", "--locations", "50", "-o", "{d}/demo.csv", "--criteria", "t_w=5", "t_lambda=1"],
        "--criteria",
    ),
    "evaluate-robot-area-negative": (["evaluate", CSV, "--robot-area", "-1"], "--robot-area"),
    "evaluate-robot-area-zero": (["evaluate", CSV, "--robot-area", "0"], "--robot-area"),
    "evaluate-robot-area-nan": (["evaluate", CSV, "--robot-area", "nan"], "--robot-area"),
    "evaluate-robot-area-inf": (["evaluate", CSV, "--robot-area", "inf"], "--robot-area"),
    "evaluate-growth-radius-0": (["evaluate", CSV, "--growth-radius", "0"], "--growth-radius"),
    "evaluate-growth-radius-underflows": (
        ["evaluate", CSV, "--growth-radius", "1e-300"],
        "path.csv: growth radius 1e-300 m (from the robot area, or given) is below 1e-06 m",
    ),
    "evaluate-growth-radius-nan": (["evaluate", CSV, "--growth-radius", "nan"], "--growth-radius"),
    "evaluate-cell-size-negative": (["evaluate", CSV, "--cell-size", "-1"], "--cell-size"),
    "evaluate-cell-size-tiny": (
        ["evaluate", CSV, "--method", "grid", "--cell-size", "1e-7"],
        "path.csv",
    ),
    "evaluate-cell-size-over-radius": (
        ["evaluate", CSV, "--method", "grid", "--cell-size", "5"],
        "cell size 5 m is larger than the growth radius 0.115349 m",
    ),
    "evaluate-recorded-max-states": (
        ["evaluate", CSV, "--mode", "recorded", "--max-states", "1"],
        "--max-states has no effect here: --mode recorded follows the robot's own path",
    ),
    "evaluate-recorded-threads": (
        ["evaluate", CSV, "--mode", "recorded", "--threads", "2"],
        "--threads has no effect here",
    ),
    "evaluate-start-fraction-0": (["evaluate", CSV, "--start-fraction", "0"], "--start-fraction"),
    "evaluate-min-starts-negative": (["evaluate", CSV, "--min-starts", "-1"], "--min-starts"),
    "evaluate-min-starts-float": (["evaluate", CSV, "--min-starts", "1.5"], "--min-starts"),
    "evaluate-map-scale-unknown": (["evaluate", CSV, "--map-scale", "metres"], "--map-scale"),
    "plot-map-map-scale-unknown": (
        ["plot-map", CSV, "-o", "{d}/m.png", "--map-scale", "metres"],
        "--map-scale",
    ),
    "evaluate-start-fraction-1.5": (
        ["evaluate", CSV, "--start-fraction", "1.5"],
        "--start-fraction",
    ),
    "evaluate-start-fraction-nan": (
        ["evaluate", CSV, "--start-fraction", "nan"],
        "--start-fraction",
    ),
    "evaluate-theta-1.5": (["evaluate", CSV, "--criteria", "theta=1.5"], "theta"),
    "evaluate-theta-negative": (["evaluate", CSV, "--criteria", "theta=-0.1"], "theta"),
    "evaluate-t-theta-0": (["evaluate", CSV, "--criteria", "t_theta=0"], "t_theta"),
    "evaluate-omega-nan": (["evaluate", CSV, "--criteria", "omega=nan"], "omega"),
    "evaluate-lambda-text": (["evaluate", CSV, "--criteria", "lambda=x"], "lambda"),
    "evaluate-criterion-unknown": (["evaluate", CSV, "--criteria", "nonsense=1"], "nonsense"),
    "evaluate-criterion-no-equals": (["evaluate", CSV, "--criteria", "theta"], "theta"),
    "evaluate-tw-above-tlambda": (["evaluate", CSV, "--criteria", "t_w=5"], "t_w"),
    "evaluate-question-bogus": (["evaluate", CSV, "--question", "why"], "--question"),
    "evaluate-mode-bogus": (["evaluate", CSV, "--mode", "teleport"], "--mode"),
    "evaluate-method-bogus": (["evaluate", CSV, "--method", "magic"], "--method"),
    "evaluate-unknown-option": (["evaluate", CSV, "--frobnicate"], "--frobnicate"),
    "evaluate-no-path": (["evaluate"], "PATH.csv"),
    "evaluate-missing-file": (["evaluate", "{d}/nope.csv"], "{d}/nope.csv"),
    "evaluate-folder": (["evaluate", "{d}"], "{d}"),
    # evaluate-map
    "evaluate-map-robot-area-negative": (
        ["evaluate-map", "{base}/graph.json", "--robot-area", "-1"],
        "--robot-area",
    ),
    "evaluate-map-max-steps-0": (
        ["evaluate-map", "{base}/graph.json", "--max-steps", "0"],
        "--max-steps",
    ),
    "evaluate-map-missing": (["evaluate-map", "{d}/none.json"], "{d}/none.json"),
    "evaluate-map-folder": (["evaluate-map", "{d}"], "{d}"),
    # starmaze
    "starmaze-arms-0": (["starmaze", "--arms", "0"], "--arms"),
    "starmaze-arms-negative": (["starmaze", "--arms", "-3"], "--arms"),
    "starmaze-arms-text": (["starmaze", "--arms", "nine"], "--arms"),
    "starmaze-max-steps-0": (["starmaze", "--max-steps", "0"], "--max-steps"),
    "starmaze-theta-2": (["starmaze", "--criteria", "theta=2"], "theta"),
    # figures
    "plot-criteria-bmp": (["plot-criteria", "-o", "{d}/fig.bmp"], "{d}/fig.bmp"),
    "plot-criteria-no-suffix": (["plot-criteria", "-o", "{d}/fig"], "{d}/fig"),
    "plot-criteria-folder": (["plot-criteria", "-o", "{d}/sub.png/"], "{d}/sub.png"),
    "plot-criteria-under-file": (["plot-criteria", "-o", "{d}/f.txt/x.png"], "{d}/f.txt"),
    "plot-criteria-theta": (["plot-criteria", "-o", "{d}/x.png", "--criteria", "theta=3"], "theta"),
    "plot-map-xyz": (["plot-map", CSV, "-o", "{d}/map.xyz"], "{d}/map.xyz"),
    "plot-map-robot-area-0": (["plot-map", CSV, "-o", "{d}/m.png", "--robot-area", "0"], "--robot"),
    "plot-map-grid-tiny-cells": (
        ["plot-map", CSV, "-o", "{d}/m.png", "--method", "grid", "--cell-size", "1e-7"],
        "grid",
    ),
    "plot-map-missing-csv": (["plot-map", "{d}/no.csv", "-o", "{d}/m.png"], "{d}/no.csv"),
    # demo
    "demo-locations-0": (["demo", "--locations", "0"], "--locations"),
    "demo-locations-negative": (["demo", "--locations", "-5"], "--locations"),
    "demo-seed-negative": (["demo", "--seed", "-1"], "--seed"),
    "demo-save-under-file": (["demo", "--save", "{d}/f.txt/demo.csv"], "{d}/f.txt"),
    "demo-save-folder": (["demo", "--save", "{d}/sub.png"], "{d}/sub.png"),
    "demo-max-steps-negative": (["demo", "--max-steps", "-1"], "--max-steps"),
    # signatures and inspect: options
    "signatures-sectors-0": (
        ["signatures", "{base}/run", "-o", "{d}/o", "--sectors", "0"],
        "--sectors",
    ),
    "signatures-centre-nan": (
        ["signatures", "{base}/folder", "-o", "{d}/o", "--centre", "nan,nan"],
        "--centre",
    ),
    "signatures-centre-one": (
        ["signatures", "{base}/folder", "-o", "{d}/o", "--centre", "1"],
        "--centre",
    ),
    "signatures-radii-negative": (
        ["signatures", "{base}/folder", "-o", "{d}/o", "--radii", "-1,5"],
        "--radii",
    ),
    "signatures-gaussian-text": (
        ["signatures", "{base}/folder", "-o", "{d}/o", "--gaussian", "a,b"],
        "--gaussian",
    ),
    "signatures-median-even": (
        ["signatures", "{base}/folder", "-o", "{d}/o", "--median", "4"],
        "--median",
    ),
    "signatures-gaussian-even": (
        ["signatures", "{base}/folder", "-o", "{d}/o", "--gaussian", "4,1"],
        "--gaussian",
    ),
    "signatures-gaussian-sigma-0": (
        ["signatures", "{base}/folder", "-o", "{d}/o", "--gaussian", "3,0"],
        "--gaussian",
    ),
    "signatures-radii-equal": (
        ["signatures", "{base}/folder", "-o", "{d}/o", "--radii", "5,5"],
        "--radii",
    ),
    "signatures-panorama-inverted": (
        ["signatures", "{base}/folder", "-o", "{d}/o", "--panorama", "5,2"],
        "--panorama",
    ),
    "signatures-annulus-outside": (
        ["signatures", "{base}/folder", "-o", "{d}/o", "--centre", "1e300,1e300"],
        "folder",
    ),
    "signatures-median-negative": (
        ["signatures", "{base}/folder", "-o", "{d}/o", "--median", "-1"],
        "--median",
    ),
    "signatures-panorama-negative": (
        ["signatures", "{base}/folder", "-o", "{d}/o", "--panorama", "-1,5"],
        "--panorama",
    ),
    "signatures-tolerance-negative": (
        ["signatures", "{base}/folder", "-o", "{d}/o", "--tolerance", "-1"],
        "--tolerance",
    ),
    "signatures-tolerance-nan": (
        ["signatures", "{base}/folder", "-o", "{d}/o", "--tolerance", "nan"],
        "--tolerance",
    ),
    "signatures-max-range-0": (
        ["signatures", "{base}/carmen.log", "-o", "{d}/o", "--max-range", "0"],
        "--max-range",
    ),
    "signatures-max-range-underflows": (
        ["signatures", "{base}/carmen.log", "-o", "{d}/o", "--max-range", "1e-300"],
        "--max-range: must be from 0.001 to 1e+06 metres",
    ),
    "signatures-max-range-overflows": (
        ["signatures", "{base}/carmen.log", "-o", "{d}/o", "--max-range", "1e300"],
        "--max-range: must be from 0.001 to 1e+06 metres",
    ),
    "signatures-pose-bogus": (
        ["signatures", "{base}/carmen.log", "-o", "{d}/o", "--pose", "gps"],
        "--pose",
    ),
    "signatures-out-is-file": (["signatures", "{base}/run", "-o", "{d}/f.txt"], "{d}/f.txt"),
    "signatures-out-under-file": (["signatures", "{base}/run", "-o", "{d}/f.txt/o"], "{d}/f.txt"),
    "signatures-missing-source": (["signatures", "{d}/nothing", "-o", "{d}/o"], "{d}/nothing"),
    "signatures-unknown-source": (["signatures", "{d}/f.txt", "-o", "{d}/o"], "{d}/f.txt"),
    "signatures-empty-folder": (["signatures", "{d}/sub.png", "-o", "{d}/o"], "{d}/sub.png"),
    "inspect-output-xyz": (["inspect", "{base}/run", "-o", "{d}/x.xyz"], "{d}/x.xyz"),
    "inspect-output-svg": (["inspect", "{base}/run", "-o", "{d}/x.svg"], "{d}/x.svg"),
    "inspect-output-folder": (["inspect", "{base}/run", "-o", "{d}/sub.png"], "{d}/sub.png"),
    "inspect-sectors-negative": (["inspect", "{base}/run", "--sectors", "-4"], "--sectors"),
    "inspect-missing": (["inspect", "{d}/nothing.log"], "{d}/nothing.log"),
    # simulate
    "simulate-seed-negative": (["simulate", "--out", "{d}/o", "--seed", "-1"], "--seed"),
    "simulate-train-minutes-0": (["simulate", "--out", "{d}/o", "--train-minutes", "0"], "--train"),
    "simulate-train-minutes-nan": (
        ["simulate", "--out", "{d}/o", "--train-minutes", "nan"],
        "--train-minutes",
    ),
    "simulate-test-minutes-negative": (
        ["simulate", "--out", "{d}/o", "--test-minutes", "-1"],
        "--test-minutes",
    ),
    "simulate-test-runs-0": (["simulate", "--out", "{d}/o", "--test-runs", "0"], "--test-runs"),
    "simulate-out-is-file": (["simulate", "--out", "{d}/f.txt"], "{d}/f.txt"),
    "simulate-gallery-jpg": (["simulate", "--gallery", "{d}/g.jpg"], "{d}/g.jpg"),
    "simulate-bare-gallery-jpg": (["simulate", "--gallery", "-o", "{d}/g.jpg"], "{d}/g.jpg"),
    "simulate-bare-gallery-no-out": (["simulate", "--gallery"], "-o/--out PNG"),
    "simulate-dataset-seed-text": (["simulate", "-o", "{d}/o", "--dataset-seed", "x"], "--dataset"),
    "simulate-scene-missing": (["simulate", "--scene", "{d}/none.json", "--out", "{d}/o"], "none"),
    "simulate-out-foreign-folder": (["simulate", "--out", "{d}/mine"], "{d}/mine"),
    "simulate-projection-bogus": (["simulate", "--projection", "fisheye"], "--projection"),
    # bench
    "bench-jobs-0": (["bench", "{base}/ds", "--jobs", "0"], "--jobs"),
    "bench-jobs-negative": (["bench", "{base}/ds", "--jobs", "-2"], "--jobs"),
    "bench-seeds-0": (["bench", "{base}/ds", "--seeds", "0"], "--seeds"),
    "bench-eval-seed-negative": (["bench", "{base}/ds", "--eval-seed", "-1"], "--eval-seed"),
    "bench-sim-seed-negative": (["bench", "--sim-seed", "-1"], "--sim-seed"),
    "bench-start-seed-negative": (["bench", "{base}/ds", "--start-seed", "-1"], "--start-seed"),
    "bench-dataset-seed-huge": (["bench", "--dataset-seed", str(2**40)], "--dataset-seed"),
    "bench-criteria-then-dataset": (
        ["bench", "--criteria", "omega=3", "{base}/ds"],
        "needs -- before it",
    ),
    "bench-dataset-is-a-criterion": (["bench", "lambda=1"], "write --criteria lambda=1"),
    "bench-train-stride-0": (["bench", "{base}/ds", "--train-stride", "0"], "--train-stride"),
    "bench-n-grid-text": (
        ["bench", "{base}/ds", "--n-grid", "many", "--store", "{d}/s.db"],
        "many",
    ),
    "bench-n-grid-geom-bad": (
        ["bench", "{base}/ds", "--n-grid", "geom:2:x:5", "--store", "{d}/s.db"],
        "geom",
    ),
    "bench-out-is-file": (["bench", "{base}/ds", "--out", "{d}/f.txt"], "{d}/f.txt"),
    "bench-out-under-file": (["bench", "{base}/ds", "--out", "{d}/f.txt/o"], "{d}/f.txt"),
    "bench-out-foreign-folder": (
        ["bench", "{base}/ds", "--out", "{d}/mine", "--store", "{d}/s.db"],
        "{d}/mine",
    ),
    "bench-store-folder": (["bench", "{base}/ds", "--store", "{d}/sub.png"], "{d}/sub.png"),
    "bench-store-inside-out": (
        ["bench", "{base}/ds", "--out", "{d}/o", "--store", "{d}/o/s.db"],
        "{d}/o/s.db: the results store must not be inside the --out folder",
    ),
    "bench-store-under-file": (["bench", "{base}/ds", "--store", "{d}/f.txt/s.db"], "{d}/f.txt"),
    "bench-store-foreign-sqlite": (["bench", "{base}/ds", "--store", "{d}/app.db"], "{d}/app.db"),
    "bench-store-junk": (["bench", "{base}/ds", "--store", "{d}/f.txt"], "{d}/f.txt"),
    "bench-params-not-json": (
        ["bench", "{base}/ds", "--params", "kmeans={{x", "--store", "{d}/s.db"],
        "--params",
    ),
    "bench-params-no-equals": (
        ["bench", "{base}/ds", "--params", "kmeans", "--store", "{d}/s.db"],
        "--params",
    ),
    "bench-params-unknown-name": (
        ["bench", "{base}/ds", "--modules", "kmeans", "--params", 'kmeans={{"bogus": 1}}'],
        "KMeansModule has no parameter(s) ['bogus']",
    ),
    "bench-params-unused-module": (
        ["bench", "{base}/ds", "--modules", "kmeans", "--params", 'fcm={{"m": 2}}'],
        "parameters given for module(s) fcm, which this run does not use",
    ),
    "bench-params-list": (
        ["bench", "{base}/ds", "--params", "kmeans=[1]", "--store", "{d}/s.db"],
        "--params",
    ),
    "bench-theta": (
        ["bench", "{base}/ds", "--criterion", "theta=1.5", "--store", "{d}/s.db"],
        "theta",
    ),
    "bench-question-bogus": (["bench", "{base}/ds", "--question", "who"], "--question"),
    "bench-scheduler-bogus": (
        ["bench", "{base}/ds", "--scheduler", "udp://x:1", "--store", "{d}/s.db", "--jobs", "1"],
        "udp://x:1",
    ),
    "bench-scheduler-tls-no-ca": (
        ["bench", "{base}/ds", "--scheduler", "tls://127.0.0.1:1", "--store", "{d}/s.db"],
        "tls://127.0.0.1:1",
    ),
    "bench-tls-ca-missing": (
        ["bench", "{base}/ds", "--tls-ca-file", "{d}/ca.pem"],
        "{d}/ca.pem",
    ),
    "bench-unknown-dataset": (["bench", "{d}/nowhere", "--store", "{d}/s.db"], "nowhere"),
    "bench-unknown-module": (
        ["bench", "{base}/ds", "--modules", "nosuch", "--store", "{d}/s.db"],
        "nosuch",
    ),
    "bench-unknown-signature": (
        ["bench", "{base}/ds", "--signatures", "smell", "--store", "{d}/s.db"],
        "smell",
    ),
    "bench-dataset-is-file": (["bench", "{d}/f.txt", "--store", "{d}/s.db"], "{d}/f.txt"),
    # search
    "search-trials-0": (
        ["search", "{base}/ds", "--method", "hue/kmeans", "--trials", "0"],
        "--trials",
    ),
    "search-trials-negative": (
        ["search", "{base}/ds", "--method", "hue/kmeans", "--trials", "-1"],
        "--trials",
    ),
    "search-batch-0": (
        ["search", "{base}/ds", "--method", "hue/kmeans", "--batch", "0"],
        "--batch",
    ),
    "search-seed-negative": (
        ["search", "{base}/ds", "--method", "hue/kmeans", "--seed", "-1"],
        "--seed",
    ),
    "search-sampler-seed-negative": (
        ["search", "{base}/ds", "--method", "hue/kmeans", "--sampler-seed", "-1"],
        "--sampler-seed",
    ),
    "search-n-range-text": (
        [
            "search",
            "{base}/ds",
            "--method",
            "hue/kmeans",
            "--n-range",
            "a:b",
            "--store",
            "{d}/s.db",
        ],
        "--n-range",
    ),
    "search-out-is-file": (
        ["search", "{base}/ds", "--method", "hue/kmeans", "--out", "{d}/f.txt"],
        "{d}/f.txt",
    ),
    "search-storage-foreign": (
        ["search", "{base}/ds", "--method", "hue/kmeans", "--store", "{d}/s.db"]
        + ["--storage", "sqlite:///{d}/app.db", "--jobs", "1"],
        "{d}/app.db",
    ),
    "search-storage-under-file": (
        ["search", "{base}/ds", "--method", "hue/kmeans", "--store", "{d}/s.db"]
        + ["--storage", "sqlite:///{d}/f.txt/o.db", "--jobs", "1"],
        "{d}/f.txt",
    ),
    "search-storage-folder": (
        ["search", "{base}/ds", "--method", "hue/kmeans", "--store", "{d}/s.db"]
        + ["--storage", "sqlite:///{d}/sub.png", "--jobs", "1"],
        "{d}/sub.png",
    ),
    "search-storage-junk-url": (
        ["search", "{base}/ds", "--method", "hue/kmeans", "--store", "{d}/s.db"]
        + ["--storage", "nosuchdb://x", "--jobs", "1"],
        "nosuchdb://x",
    ),
    "search-sampler-bogus": (
        ["search", "{base}/ds", "--method", "hue/kmeans", "--sampler", "x"],
        "--sampler",
    ),
    "search-method-bogus": (
        ["search", "{base}/ds", "--method", "hue/nothing", "--store", "{d}/s.db"],
        "nothing",
    ),
    "search-store-foreign": (
        ["search", "{base}/ds", "--method", "hue/kmeans", "--store", "{d}/app.db"],
        "{d}/app.db",
    ),
    # results
    "results-store-missing": (["results", "--store", "{d}/none.db"], "{d}/none.db"),
    "results-store-empty": (["results", "--store", "{d}/empty.db"], "{d}/empty.db"),
    "results-store-foreign": (["results", "--store", "{d}/app.db"], "{d}/app.db"),
    "results-out-over-a-database": (
        ["results", "--store", "{d}/none.db", "-o", "{d}/app.db"],
        "{d}/app.db: is an SQLite database",
    ),
    "results-store-junk": (["results", "--store", "{d}/f.txt"], "{d}/f.txt"),
    "results-store-folder": (["results", "--store", "{d}/sub.png"], "{d}/sub.png"),
    "results-default-store-missing": (["results"], "results.sqlite"),
    "results-output-folder": (
        ["results", "--store", "{d}/none.db", "-o", "{d}/sub.png"],
        "{d}/sub.png",
    ),
    "results-output-under-file": (
        ["results", "--store", "{d}/none.db", "-o", "{d}/f.txt/r.md"],
        "{d}/f.txt",
    ),
    "results-output-is-the-store": (["results", "--store", "{d}/s.db", "-o", "{d}/s.db"], "s.db"),
    "signatures-output-is-the-source": (["signatures", "{d}/myrun", "-o", "{d}/myrun"], "myrun"),
    "results-format-bogus": (["results", "--format", "xlsx"], "--format"),
    # sizes that would exhaust memory, processes or time
    "evaluate-growth-radius-huge": (["evaluate", CSV, "--growth-radius", "1e300"], "path.csv"),
    "evaluate-robot-area-huge": (["evaluate", CSV, "--robot-area", "1e300"], "path.csv"),
    "plot-map-growth-radius-huge": (
        ["plot-map", CSV, "-o", "{d}/m.png", "--growth-radius", "1e300"],
        "path.csv",
    ),
    "evaluate-dev-zero": (["evaluate", "/dev/zero"], "/dev/zero"),
    "evaluate-map-dev-zero": (["evaluate-map", "/dev/zero"], "/dev/zero"),
    "starmaze-arms-huge": (["starmaze", "--arms", "1000000000"], "--arms"),
    "demo-locations-huge": (["demo", "--locations", "100000000"], "--locations"),
    "signatures-sectors-huge": (
        ["signatures", "{base}/run", "-o", "{d}/o", "--sectors", "100000000"],
        "--sectors",
    ),
    "bench-jobs-huge": (["bench", "{base}/ds", "--jobs", "100000"], "--jobs"),
    "bench-seeds-huge": (["bench", "{base}/ds", "--seeds", "100000"], "--seeds"),
    "bench-n-grid-geom-huge": (
        ["bench", "{base}/ds", "--n-grid", "geom:2:1000000000:1000000000", "--store", "{d}/s.db"],
        "--n-grid",
    ),
    "bench-n-grid-giant-int": (
        ["bench", "{base}/ds", "--n-grid", "2,99999999999999999999", "--store", "{d}/s.db"],
        "--n-grid",
    ),
    "bench-n-grid-geom-zero": (
        ["bench", "{base}/ds", "--n-grid", "geom:0:5:3", "--store", "{d}/s.db"],
        "--n-grid",
    ),
    "search-n-range-inverted": (
        [
            "search",
            "{base}/ds",
            "--method",
            "hue/kmeans",
            "--n-range",
            "9:2",
            "--store",
            "{d}/s.db",
        ],
        "--n-range",
    ),
    "search-n-range-huge": (
        ["search", "{base}/ds", "--method", "hue/kmeans", "--n-range", "2:10000000000000"]
        + ["--store", "{d}/s.db"],
        "--n-range",
    ),
    "search-batch-huge": (
        ["search", "{base}/ds", "--method", "hue/kmeans", "--batch", "100000"],
        "--batch",
    ),
    "simulate-test-runs-huge": (["simulate", "--out", "{d}/o", "--test-runs", "1000000"], "--test"),
    "simulate-train-minutes-huge": (
        ["simulate", "--out", "{d}/o", "--train-minutes", "1e9"],
        "--train-minutes",
    ),
    # options that would have no effect on the input given
    "bench-folder-sectors": (
        ["bench", "{base}/ds", "--sectors", "8"],
        "ds is a dataset folder, used as it is",
    ),
    "bench-folder-dataset-seed": (["bench", "{base}/ds", "--dataset-seed", "3"], "--dataset-seed"),
    "bench-sim-train-fraction": (
        ["bench", "essex-lab", "--train-fraction", "0.5", "--split", "time"],
        "--split, --train-fraction have no effect here: the simulated essex-lab",
    ),
    "bench-sim-hue-mean": (["bench", "--hue-mean", "circular"], "hue-circular"),
    "bench-laser-radii": (
        ["bench", "{base}/carmen.log", "--radii", "8,18"],
        "carmen.log is a laser recording",
    ),
    "bench-laser-no-align": (["bench", "{base}/carmen.log", "--no-align"], "--no-align"),
    "bench-recording-dataset-seed": (
        ["bench", "{base}/carmen.log", "--dataset-seed", "2"],
        "is a recording, not a simulation",
    ),
    "bench-folder-image-topic": (
        ["bench", "{base}/folder", "--image-topic", "/cam"],
        "folder is not read by a reader that takes them",
    ),
    "bench-camera-max-range": (["bench", "{base}/folder", "--max-range", "20"], "camera"),
    "search-folder-radii": (
        ["search", "{base}/ds", "--method", "hue/kmeans", "--radii", "8,18"],
        "--radii has no effect here",
    ),
    "dataset-laser-hue-mean": (
        ["dataset", "{base}/carmen.log", "-o", "{d}/o", "--hue-mean", "circular"],
        "laser recording",
    ),
    "dataset-train-test-split": (
        [
            "dataset",
            "--train",
            "{base}/folder",
            "--test",
            "{base}/folder",
            "-o",
            "{d}/o",
            "--test-runs",
            "2",
        ],
        "--test-runs has no effect here: --train and --test recordings are used as they are",
    ),
    "dataset-of-a-dataset": (
        ["dataset", "{base}/ds", "-o", "{d}/o"],
        "ds: is a dataset already, not a recording",
    ),
    "signatures-dataset-poses": (
        ["signatures", "{base}/ds", "-o", "{d}/o", "--poses", "p.csv"],
        "--poses has no effect here",
    ),
    "signatures-carmen-tolerance": (
        ["signatures", "{base}/carmen.log", "-o", "{d}/o", "--tolerance", "0.1"],
        "--tolerance has no effect here",
    ),
    "inspect-filters": (["inspect", "{base}/folder", "--median", "5"], "--median has no effect"),
    "inspect-radii-without-figure": (["inspect", "{base}/folder", "--radii", "5,9"], "no -o"),
    "starmaze-question": (["starmaze", "--question", "where-am-i"], "scores both questions"),
    "starmaze-robot-area": (["starmaze", "--robot-area", "5"], "robot-area units"),
    "evaluate-map-robot-area-of-robot-areas": (
        ["evaluate-map", "{base}/graph.json", "--robot-area", "0.5"],
        "--robot-area has no effect here",
    ),
    "evaluate-cell-size-without-grid": (
        ["evaluate", CSV, "--cell-size", "0.01"],
        "--cell-size has no effect here: the grid's cell is used by --method grid only",
    ),
    "plot-map-cell-size-without-grid": (
        ["plot-map", CSV, "-o", "{d}/m.png", "--cell-size", "0.01"],
        "--method grid only",
    ),
    # no command, unknown command
    "no-command": ([], "COMMAND"),
    "unknown-command": (["frobnicate"], "frobnicate"),
}
for _name, (_argv, _needle) in SIMPLE.items():
    case(_name, [a.replace("{base}", "{{base}}") for a in _argv], _needle)


# ------------------------------------------------------------------------------ path CSV files
PATH_CSV = {
    "row-longer-than-header": (
        "t,x,y,theta,class\n0,0,0,0,1\n0.1,0.1,0,0,1,7\n",
        "line 3: 6 fields",
    ),
    "empty": ("", "empty"),
    "header-only": ("t,x,y,theta,class\n", "empty"),
    "missing-column": ("t,x,y,class\n0,0,0,1\n", "theta"),
    "nan-x": ("t,x,y,theta,class\n0,nan,0,0,1\n", "line 2"),
    "inf-y": ("t,x,y,theta,class\n0,0,inf,0,1\n", "line 2"),
    "text-t": ("t,x,y,theta,class\nnow,0,0,0,1\n", "line 2"),
    "t-backwards": ("t,x,y,theta,class\n1,0,0,0,1\n0,1,1,0,1\n", "line 3"),
    "short-row": ("t,x,y,theta,class\n0,0,0\n", "line 2"),
    "empty-class": ("t,x,y,theta,class\n0,0,0,0, \n", "line 2"),
    "huge-coordinate": (
        "t,x,y,theta,class\n0,1e300,0,0,1\n1,0,1e300,0,2\n2,1,1,0,1\n",
        "line 2: location (1e+300, 0) lies beyond ±1e+07 m",
    ),
    "beyond-double": ("t,x,y,theta,class\n0,1e400,0,0,1\n", "line 2"),
    "5001-digits": ("t,x,y,theta,class\n0," + "9" * 5001 + ",0,0,1\n", "line 2"),
    "nul-bytes": ("t,x,y,theta,class\n0,0\x00,0,0,1\n", "path.csv"),
    "one-column-garbage": ("just some text\n", "missing column"),
    "stray-quote": (
        't,x,y,theta,class\n0,0,0,0,1\n1,1,1,0,"a\n2,2,2,0,1\n3,3,3,0,2\n',
        "line 3: a quoted field runs on to line 5",
    ),
    "column-twice": ("t,x,y,theta,class,x\n0,0,0,0,1,5\n", "line 1: column(s) x"),
    "underscore-number": ("t,x,y,theta,class\n0,1_0,0,0,1\n", "line 2: x is not a number"),
}
for _name, (_text, _needle) in PATH_CSV.items():

    def _build(d: Path, text=_text, needle=_needle) -> tuple[list[str], str]:
        (d / "path.csv").write_text(text, encoding="utf-8")
        return ["evaluate", str(d / "path.csv")], needle

    CASES[f"csv-{_name}"] = _build


@builder("csv-not-utf8")
def _(d):
    (d / "path.csv").write_bytes(b"t,x,y,theta,class\n0,0,0,0,\xff\xfe\n")
    return ["evaluate", str(d / "path.csv")], "UTF-8 text file (byte 26 (0xff), line 2)"


@builder("csv-binary")
def _(d):
    (d / "path.csv").write_bytes(bytes(range(256)) * 4)
    return ["plot-map", str(d / "path.csv"), "-o", str(d / "m.png")], "path.csv"


@builder("csv-bom-missing-column")
def _(d):
    (d / "path.csv").write_text("\ufefft,x,y,class\n0,0,0,1\n", encoding="utf-8")
    return ["evaluate", str(d / "path.csv")], "theta"


# --------------------------------------------------------------------------- area-graph JSON
GRAPH = {
    "misspelt-edges": (
        '{"areas": [{"id": "a", "class": 1, "size": 1}, {"id": "b", "class": 2, "size": 1}], '
        '"edgse": [["a", "b"]]}',
        "unknown key 'edgse': an area graph has unit, areas and edges",
    ),
    "area-unknown-key": (
        '{"areas": [{"id": "a", "class": 1, "size": 1, "szie": 2}], "edges": []}',
        "areas[0]: unknown key 'szie'",
    ),
    "size-401-digits": (
        '{"areas": [{"id": "a", "class": 1, "size": 1' + "0" * 400 + "}]}",
        "areas[0]: size must be a finite number, got a number of 401 digits",
    ),
    "sizes-add-up-beyond-float": (
        json.dumps(
            {
                "areas": [{"id": k, "class": k % 2, "size": 1e308} for k in range(4)],
                "edges": [[0, 1], [1, 2], [2, 3]],
            }
        ),
        "areas[1]: the sizes add up to more than the largest float",
    ),
    "deep-nesting": ("[" * 100_000 + "]" * 100_000, "nested"),
    "deep-70": ('{"areas": ' + "[" * 70 + "]" * 70 + "}", "nested"),
    "5001-digit-int": ('{"areas": [{"id": "a", "class": 1, "size": ' + "9" * 5001 + "}]}", "JSON"),
    "size-beyond-double": ('{"areas": [{"id": "a", "class": 1, "size": 1e400}]}', "double"),
    "nan-token": ('{"areas": [{"id": "a", "class": 1, "size": NaN}]}', "NaN"),
    "infinity-token": ('{"areas": [{"id": "a", "class": 1, "size": -Infinity}]}', "Infinity"),
    "top-level-list": ("[1, 2]", "top level"),
    "top-level-string": ('"graph"', "top level"),
    "unit-bogus": ('{"unit": "acre", "areas": [{"id": "a", "class": 1, "size": 1}]}', "unit"),
    "areas-empty": ('{"areas": []}', "areas"),
    "areas-object": ('{"areas": {"a": 1}}', "areas"),
    "area-not-object": ('{"areas": [3]}', "areas[0]"),
    "area-missing-size": ('{"areas": [{"id": "a", "class": 1}]}', "size"),
    "area-id-bool": ('{"areas": [{"id": true, "class": 1, "size": 1}]}', "id"),
    "area-id-list": ('{"areas": [{"id": [1], "class": 1, "size": 1}]}', "id"),
    "area-class-null": ('{"areas": [{"id": "a", "class": null, "size": 1}]}', "class"),
    "area-duplicate-id": (
        '{"areas": [{"id": "a", "class": 1, "size": 1}, {"id": "a", "class": 2, "size": 1}]}',
        "duplicate",
    ),
    "size-negative": ('{"areas": [{"id": "a", "class": 1, "size": -1}]}', "negative"),
    "size-string": ('{"areas": [{"id": "a", "class": 1, "size": "big"}]}', "size"),
    "size-bool": ('{"areas": [{"id": "a", "class": 1, "size": true}]}', "size"),
    "edges-not-list": ('{"areas": [{"id": "a", "class": 1, "size": 1}], "edges": 5}', "edges"),
    "edge-unknown-id": (
        '{"areas": [{"id": "a", "class": 1, "size": 1}], "edges": [["a", "z"]]}',
        "unknown area",
    ),
    "edge-self": (
        '{"areas": [{"id": "a", "class": 1, "size": 1}], "edges": [["a", "a"]]}',
        "itself",
    ),
    "edge-triple": (
        '{"areas": [{"id": "a", "class": 1, "size": 1}], "edges": [["a", "a", "a"]]}',
        "pair",
    ),
    "edge-id-bool": (
        '{"areas": [{"id": 1, "class": 1, "size": 1}], "edges": [[true, 1]]}',
        "edges",
    ),
    "truncated": ('{"areas": [{"id": "a",', "line 1"),
    "empty-file": ("", "JSON"),
    "trailing-garbage": ('{"areas": []} x', "JSON"),
}
for _name, (_text, _needle) in GRAPH.items():

    def _build(d: Path, text=_text, needle=_needle) -> tuple[list[str], str]:
        (d / "graph.json").write_text(text, encoding="utf-8")
        return ["evaluate-map", str(d / "graph.json")], needle

    CASES[f"graph-{_name}"] = _build


@builder("graph-not-utf8")
def _(d):
    (d / "graph.json").write_bytes(b'{"areas": [{"id": "\xff", "class": 1, "size": 1}]}')
    return ["evaluate-map", str(d / "graph.json")], "UTF-8"


@builder("graph-too-large")
def _(d):
    import lostmetric.jsonfile

    (d / "graph.json").write_text(" " * 2000 + "{}")
    MONKEY.setattr(lostmetric.jsonfile, "MAX_JSON_BYTES", 1000)
    return ["evaluate-map", str(d / "graph.json")], "larger than"


# ------------------------------------------------------------------------ run directories
def _run_json(d: Path, **changes) -> Path:
    run = copy(d, "run")
    head = json.loads((run / "run.json").read_text())
    head.update(changes)
    (run / "run.json").write_text(json.dumps(head))
    return run


RUN_JSON = {
    "name-int": {"name": 5},
    "name-dotdot": {"name": ".."},
    "name-slash": {"name": "a/b"},
    "kind-bogus": {"kind": "sonar"},
    "kind-list": {"kind": ["camera"]},
    "n-frames-string": {"n_frames": "60"},
    "n-frames-wrong": {"n_frames": 61},
    "n-frames-bool": {"n_frames": True},
    "meta-list": {"meta": [1, 2]},
    "signature-params-list": {"signature_params": [1]},
    "signature-params-per-type": {"signature_params": {"camera": {"sectors": 128}}},
    "signature-params-partial": {"signature_params": {"sectors": 128}},
    "source-int": {"source": 3},
    "format-wrong": {"format": "something-else"},
    "version-2": {"version": 2},
    "version-string": {"version": "1"},
}
for _name, _changes in RUN_JSON.items():
    for _cmd in ("inspect", "signatures"):

        def _build(d: Path, changes=_changes, cmd=_cmd) -> tuple[list[str], str]:
            run = _run_json(d, **changes)
            extra = ["-o", str(d / "out")] if cmd == "signatures" else []
            return [cmd, str(run), *extra], str(run)

        CASES[f"run-json-{_name}-{_cmd}"] = _build


@builder("run-json-not-json")
def _(d):
    run = copy(d, "run")
    (run / "run.json").write_text("{nope")
    return ["inspect", str(run)], "run.json"


@builder("run-json-deep")
def _(d):
    run = copy(d, "run")
    (run / "run.json").write_text('{"meta": ' + "[" * 5000 + "]" * 5000 + "}")
    return ["inspect", str(run)], "run.json"


@builder("run-json-5001-digits")
def _(d):
    run = _run_json(d)
    text = (run / "run.json").read_text().replace('"n_frames": 60', '"n_frames": ' + "1" * 5001)
    (run / "run.json").write_text(text)
    return ["inspect", str(run)], "run.json"


@builder("run-json-not-utf8")
def _(d):
    run = copy(d, "run")
    (run / "run.json").write_bytes(b'{"name": "\xff"}')
    return ["inspect", str(run)], "run.json"


@builder("run-json-is-folder")
def _(d):
    run = copy(d, "run")
    (run / "run.json").unlink()
    (run / "run.json").mkdir()
    return ["inspect", str(run)], str(run)


@builder("run-json-top-list")
def _(d):
    run = copy(d, "run")
    (run / "run.json").write_text("[]")
    return ["inspect", str(run)], "run.json"


def _npz_bytes(arrays: dict[str, np.ndarray]) -> bytes:
    import io

    buf = io.BytesIO()
    np.savez(buf, **arrays)
    return buf.getvalue()


def _lying_npz(path: Path, member: str, shape: tuple[int, ...]) -> None:
    """An npz whose member's header declares ``shape`` but holds a few bytes."""
    import zipfile

    header = {"descr": "<f8", "fortran_order": False, "shape": shape}
    buf = np.lib.format.magic(1, 0)
    text = repr(header).encode("latin1")
    pad = 64 - (len(buf) + 2 + len(text) + 1) % 64
    body = buf + np.uint16(len(text) + pad + 1).tobytes() + text + b" " * pad + b"\n"
    with zipfile.ZipFile(path, "w") as zf:
        zf.writestr(f"{member}.npy", body + b"\0" * 64)


NPZ_FILES = ("poses.npz", "signatures.npz")


@builder("npz-poses-text-timestamps")
def _(d):
    run = copy(d, "run")
    with np.load(run / "poses.npz") as data:
        arrays = {k: data[k] for k in data.files}
    arrays["t"] = arrays["t"].astype(str)
    np.savez(run / "poses.npz", **arrays)
    return ["inspect", str(run)], "poses.npz: array 't' holds <U"


@builder("npz-signatures-complex")
def _(d):
    run = copy(d, "run")
    with np.load(run / "signatures.npz") as data:
        arrays = {k: data[k].astype(np.complex64) for k in data.files}
    np.savez(run / "signatures.npz", **arrays)
    return ["inspect", str(run)], "holds complex64 values, expected real numbers"


@builder("npz-poses-huge-shape")
def _(d):
    run = copy(d, "run")
    _lying_npz(run / "poses.npz", "t", (100_000_000_000, 128))
    return ["inspect", str(run)], "poses.npz"


@builder("npz-signatures-huge-shape")
def _(d):
    run = copy(d, "run")
    _lying_npz(run / "signatures.npz", "hue", (60, 10**12))
    return ["signatures", str(run), "-o", str(d / "o")], "signatures.npz"


@builder("npz-poses-junk")
def _(d):
    run = copy(d, "run")
    (run / "poses.npz").write_bytes(b"PK\x03\x04 not really a zip")
    return ["inspect", str(run)], "poses.npz"


@builder("npz-poses-empty")
def _(d):
    run = copy(d, "run")
    (run / "poses.npz").write_bytes(b"")
    return ["inspect", str(run)], "poses.npz"


@builder("npz-poses-missing")
def _(d):
    run = copy(d, "run")
    (run / "poses.npz").unlink()
    return ["inspect", str(run)], "poses.npz"


@builder("npz-poses-no-t")
def _(d):
    run = copy(d, "run")
    (run / "poses.npz").write_bytes(_npz_bytes({"odom": np.zeros((60, 3))}))
    return ["inspect", str(run)], "poses.npz"


@builder("npz-poses-object")
def _(d):
    run = copy(d, "run")
    (run / "poses.npz").write_bytes(
        _npz_bytes({"t": np.array([{"a": 1}] * 60, dtype=object), "odom": np.zeros((60, 3))})
    )
    return ["inspect", str(run)], "poses.npz"


@builder("npz-t-backwards")
def _(d):
    run = copy(d, "run")
    t = np.arange(60.0)[::-1]
    (run / "poses.npz").write_bytes(_npz_bytes({"t": t, "odom": np.zeros((60, 3))}))
    return ["inspect", str(run)], str(run)


@builder("npz-odom-shape")
def _(d):
    run = copy(d, "run")
    (run / "poses.npz").write_bytes(_npz_bytes({"t": np.arange(60.0), "odom": np.zeros((60, 2))}))
    return ["inspect", str(run)], str(run)


@builder("npz-odom-nan")
def _(d):
    run = copy(d, "run")
    odom = np.zeros((60, 3))
    odom[7, 1] = np.nan
    (run / "poses.npz").write_bytes(_npz_bytes({"t": np.arange(60.0), "odom": odom}))
    return ["inspect", str(run)], str(run)


@builder("npz-signature-rows")
def _(d):
    run = copy(d, "run")
    (run / "signatures.npz").write_bytes(_npz_bytes({"hue": np.zeros((59, 12), np.float32)}))
    return ["inspect", str(run)], str(run)


@builder("npz-signature-inf")
def _(d):
    run = copy(d, "run")
    sig = np.zeros((60, 12), np.float32)
    sig[3, 3] = np.inf
    (run / "signatures.npz").write_bytes(_npz_bytes({"hue": sig}))
    return ["inspect", str(run)], str(run)


@builder("npz-scans-junk")
def _(d):
    run = copy(d, "run")
    (run / "scans.npz").write_bytes(b"\x00" * 100)
    return ["inspect", str(run)], "scans.npz"


@builder("npz-deflate-bomb-claim")
def _(d):
    import zipfile

    run = copy(d, "run")
    with zipfile.ZipFile(run / "poses.npz", "w", zipfile.ZIP_DEFLATED) as zf:
        zf.writestr("t.npy", b"\0" * 5_000_000)
    return ["inspect", str(run)], "poses.npz"


# ------------------------------------------------------------------------- dataset folders
def _dataset_json(d: Path, **changes) -> Path:
    ds = copy(d, "ds")
    head = json.loads((ds / "dataset.json").read_text())
    head.update(changes)
    (ds / "dataset.json").write_text(json.dumps(head))
    return ds


DATASET_JSON = {
    "train-string": {"train": "train-0"},
    "train-int": {"train": 3},
    "train-empty": {"train": []},
    "test-object": {"test": {"a": 1}},
    "test-name-int": {"test": [1]},
    "meta-list": {"meta": [1]},
    "name-list": {"name": ["x"]},
    "scene-int": {"scene": 5},
    "run-name-parent": {"test": ["../../x"]},
    "run-name-absolute": {"test": ["/etc"]},
    "run-name-dotdot": {"train": [".."]},
    "run-name-dot": {"train": ["."]},
    "run-name-missing-run": {"test": ["test-9"]},
    "run-name-duplicate": {"test": ["train-0"]},
    "no-test-runs": {"test": []},
    "format-wrong": {"format": "lostmetric-run"},
    "version-0": {"version": 0},
}
for _name, _changes in DATASET_JSON.items():

    def _build(d: Path, changes=_changes) -> tuple[list[str], str]:
        ds = _dataset_json(d, **changes)
        return ["bench", str(ds), "--store", str(d / "s.db"), "--jobs", "1"], str(ds)

    CASES[f"dataset-json-{_name}"] = _build


@builder("dataset-json-missing")
def _(d):
    ds = copy(d, "ds")
    (ds / "dataset.json").unlink()
    return ["bench", str(ds), "--store", str(d / "s.db")], str(ds)


@builder("dataset-json-deep")
def _(d):
    ds = copy(d, "ds")
    (ds / "dataset.json").write_text("[" * 3000 + "]" * 3000)
    return ["bench", str(ds), "--store", str(d / "s.db")], "dataset.json"


@builder("dataset-json-not-utf8")
def _(d):
    ds = copy(d, "ds")
    (ds / "dataset.json").write_bytes(b"\xfe\xff\x00{")
    return ["bench", str(ds), "--store", str(d / "s.db")], "dataset.json"


@builder("dataset-json-5001-digits")
def _(d):
    ds = copy(d, "ds")
    text = (ds / "dataset.json").read_text().replace('"version": 1', '"version": ' + "1" * 5001)
    (ds / "dataset.json").write_text(text)
    return ["bench", str(ds), "--store", str(d / "s.db")], "dataset.json"


@builder("dataset-run-npz-lies")
def _(d):
    ds = copy(d, "ds")
    _lying_npz(ds / "test-1" / "signatures.npz", "hue", (240, 10**11))
    return ["bench", str(ds), "--store", str(d / "s.db")], "signatures.npz"


@builder("dataset-run-json-folder")
def _(d):
    ds = copy(d, "ds")
    (ds / "test-0" / "run.json").unlink()
    (ds / "test-0" / "run.json").mkdir()
    return ["bench", str(ds), "--store", str(d / "s.db")], "run.json"


@builder("dataset-no-common-signature")
def _(d):
    ds = copy(d, "ds")
    sig = np.zeros((240, 12), np.float32)
    (ds / "test-0" / "signatures.npz").write_bytes(_npz_bytes({"red": sig}))
    return ["bench", str(ds), "--store", str(d / "s.db")], str(ds)


@builder("dataset-sectors-mismatch")
def _(d):
    ds = copy(d, "ds")
    sig = np.zeros((240, 7), np.float32)
    (ds / "test-1" / "signatures.npz").write_bytes(_npz_bytes({"hue": sig, "intensity": sig}))
    return ["bench", str(ds), "--store", str(d / "s.db")], str(ds / "test-1")


@builder("dataset-empty-run")
def _(d):
    from lostmetric.sources.run import Run

    ds = copy(d, "ds")
    shutil.rmtree(ds / "test-2")
    sigs = {k: np.zeros((0, 12), np.float32) for k in ("hue", "intensity")}
    Run("test-2", np.zeros(0), np.zeros((0, 3)), signatures=sigs).save(ds / "test-2")
    return ["bench", str(ds), "--store", str(d / "s.db")], str(ds / "test-2")


@builder("laser-run-no-valid-scan")
def _(d):
    from lostmetric.sources.run import Run

    scans = np.full((5, 8), np.nan, np.float32)
    run = Run("laser", np.arange(5.0), np.zeros((5, 3)), scans=scans, kind="laser")
    run.save(d / "laser")
    return ["signatures", str(d / "laser"), "-o", str(d / "o")], str(d / "laser")


@builder("dataset-search-bad-run-name")
def _(d):
    ds = _dataset_json(d, test=["../ds/test-0"])
    return ["search", str(ds), "--method", "hue/kmeans", "--store", str(d / "s.db")], str(ds)


# ------------------------------------------------------------------------------ scene files
SCENES = {
    "not-json": ("{walls", "line 1"),
    "top-list": ("[]", "object"),
    "missing-bounds": ('{"name": "x", "walls": []}', "bounds"),
    "bounds-huge": ('{"name": "x", "bounds": [0, 0, 1e300, 1], "walls": []}', "bounds"),
    "bounds-inverted": ('{"name": "x", "bounds": [5, 5, 0, 0], "walls": []}', "bounds"),
    "bounds-short": ('{"name": "x", "bounds": [0, 0, 5], "walls": []}', "bounds"),
    "walls-int": ('{"name": "x", "bounds": [0, 0, 5, 5], "walls": 7}', "walls"),
    "walls-object": ('{"name": "x", "bounds": [0, 0, 5, 5], "walls": {"a": 1}}', "walls"),
    "wall-no-to": (
        '{"name": "x", "bounds": [0, 0, 5, 5], "walls": [{"from": [0, 0]}]}',
        "walls[0]",
    ),
    "name-int": ('{"name": 5, "bounds": [0, 0, 5, 5], "walls": []}', "name"),
    "light-list": ('{"name": "x", "bounds": [0, 0, 5, 5], "walls": [], "light": [1]}', "light"),
    "light-grid-huge": (
        '{"name": "x", "bounds": [0, 0, 5, 5], "walls": [], "light": {"grid": [100000, 100000]}}',
        "grid",
    ),
    "box-negative": (
        '{"name": "x", "bounds": [0, 0, 5, 5], "walls": [], '
        '"boxes": [{"centre": [1, 1], "size": [-1, 1, 1]}]}',
        "boxes[0]",
    ),
    "colour-unknown": (
        '{"name": "x", "bounds": [0, 0, 5, 5], "walls": [], "floor_rgb": "octarine"}',
        "octarine",
    ),
    "region-points-int": (
        '{"name": "x", "bounds": [0, 0, 5, 5], "walls": [], "regions": [{"id": 0, "points": 4}]}',
        "regions[0]",
    ),
    "start-outside": (
        '{"name": "x", "bounds": [0, 0, 5, 5], "walls": [], "starts": [[9, 9, 0]]}',
        "starts[0]",
    ),
    "deep": ("[" * 50_000 + "]" * 50_000, "nested"),
    "nan": ('{"name": "x", "bounds": [0, 0, NaN, 5], "walls": []}', "NaN"),
    "int-400-digits": (
        '{"name": "x", "bounds": [0, 0, ' + "9" * 400 + ', 5], "walls": []}',
        "bounds must be a finite number",
    ),
    "wall-height-huge": (
        '{"name": "x", "bounds": [0, 0, 5, 5], "walls": [], "wall_height": 1e300}',
        "wall_height must be at most 1000 m",
    ),
    "wall-thickness-huge": (
        '{"name": "x", "bounds": [0, 0, 5, 5], '
        '"walls": [{"from": [1, 1], "to": [2, 1], "thickness": 1e300}]}',
        "walls[0].thickness must be at most",
    ),
    "light-grid-fraction": (
        '{"name": "x", "bounds": [0, 0, 5, 5], "walls": [], "light": {"grid": [2.5, 2]}}',
        "light.grid must be two integers",
    ),
    "light-diffuse-negative": (
        '{"name": "x", "bounds": [0, 0, 5, 5], "walls": [], "light": {"diffuse": -3}}',
        "light.diffuse must lie in 0..1",
    ),
}
for _name, (_text, _needle) in SCENES.items():

    def _build(d: Path, text=_text, needle=_needle) -> tuple[list[str], str]:
        (d / "scene.json").write_text(text)
        return ["simulate", "--scene", str(d / "scene.json"), "--gallery", str(d / "g.png")], needle

    CASES[f"scene-{_name}"] = _build


@builder("scene-not-utf8")
def _(d):
    (d / "scene.json").write_bytes(b'{"name": "\xff\xfe"}')
    return ["simulate", "--scene", str(d / "scene.json"), "--out", str(d / "o")], "UTF-8"


@builder("scene-is-folder")
def _(d):
    (d / "scene.json").mkdir()
    return ["simulate", "--scene", str(d / "scene.json"), "--out", str(d / "o")], "scene.json"


# ------------------------------------------------------------------------------ Carmen logs
CARMEN_LOGS = {
    "flaser-0": ("FLASER 0 0 0 0 0 0 0 1.0 host 1.0\n", "line 1"),
    "flaser-range-beyond-float32": (
        flaser(0, ranges="1 2 3 1e300 5 6 7 8"),
        "line 1: FLASER range",
    ),
    "line-too-long": (flaser(0) + "PARAM x " + "9" * 4_000_000 + "\n", "line 2: line is longer"),
    "flaser-no-count": ("FLASER\n", "line 1"),
    "flaser-count-text": ("FLASER many 1 2 3\n", "line 1"),
    "flaser-count-wrong": (flaser(0).replace("FLASER 8", "FLASER 9"), "line 1"),
    "flaser-count-huge": ("FLASER 99999999999999 1 2\n", "line 1"),
    "flaser-range-text": (flaser(0, ranges="a b c d e f g h"), "line 1"),
    "flaser-pose-nan": (flaser(0) + flaser(1, pose="nan 0 0 0 0 0"), "line 2"),
    "flaser-beams-change": (flaser(0) + flaser(1, n=9), "line 2"),
    "no-finite-reading": (
        "".join(flaser(i, ranges=" ".join(["nan"] * 8)) for i in range(30)),
        "range",
    ),
    "no-positive-reading": (
        "".join(flaser(i, ranges=" ".join(["0"] * 8)) for i in range(30)),
        "range",
    ),
    "no-flaser": ("PARAM robot_name x\nODOM 0 0 0 0 0 0 0 h 0\n", "FLASER"),
    "empty": ("", "FLASER"),
    "odom-short": (flaser(0) + "ODOM 1 2\n", "line 2"),
    "odom-text": (flaser(0) + "ODOM a b c d e f g h i\n", "line 2"),
}
for _name, (_text, _needle) in CARMEN_LOGS.items():
    for _cmd in ("inspect", "signatures"):

        def _build(d: Path, text=_text, needle=_needle, cmd=_cmd) -> tuple[list[str], str]:
            log = d / "bad.log"
            log.write_text(text)
            extra = ["-o", str(d / "out")] if cmd == "signatures" else []
            return [cmd, str(log), *extra], f"{log}: {needle}" if "line" in needle else f"{log}: "

        CASES[f"carmen-{_name}-{_cmd}"] = _build


@builder("carmen-gzip-corrupt")
def _(d):
    data = gzip.compress(("".join(flaser(i) for i in range(30))).encode())
    (d / "bad.log.gz").write_bytes(data[: len(data) // 2])
    return ["inspect", str(d / "bad.log.gz")], str(d / "bad.log.gz")


@builder("carmen-gzip-garbage")
def _(d):
    (d / "bad.log.gz").write_bytes(b"\x1f\x8b" + b"\x00" * 50)
    return ["signatures", str(d / "bad.log.gz"), "-o", str(d / "o")], str(d / "bad.log.gz")


@builder("carmen-binary")
def _(d):
    (d / "bad.log").write_bytes(bytes(range(256)) * 8)
    return ["inspect", str(d / "bad.log")], str(d / "bad.log")


# --------------------------------------------------------------------------- frame folders
def _folder(d: Path, poses: str | bytes | None = None) -> Path:
    folder = copy(d, "folder")
    if isinstance(poses, bytes):
        (folder / "poses.csv").write_bytes(poses)
    elif poses is not None:
        (folder / "poses.csv").write_text(poses)
    return folder


FOLDER_POSES = {
    "missing-columns": ("t,x,y\n0,0,0\n", "poses.csv"),
    "backwards": ("t,x,y,theta\n1,0,0,0\n0.5,1,1,0\n0.7,2,2,0\n0.9,3,3,0\n", "poses.csv"),
    "nan": ("t,x,y,theta\n0,nan,0,0\n0.1,1,1,0\n0.2,2,2,0\n0.3,3,3,0\n", "poses.csv"),
    "short-row": ("t,x,y,theta\n0,0\n", "poses.csv"),
    "empty": ("", "poses.csv"),
    "header-only": ("t,x,y,theta\n", "poses.csv"),
    "bom-missing-column": ("\ufefft,x,y\n0,0,0\n", "poses.csv"),
}
for _name, (_text, _needle) in FOLDER_POSES.items():

    def _build(d: Path, text=_text, needle=_needle) -> tuple[list[str], str]:
        folder = _folder(d, text)
        return ["signatures", str(folder), "-o", str(d / "o")], str(folder / needle)

    CASES[f"folder-poses-{_name}"] = _build


@builder("folder-poses-not-utf8")
def _(d):
    folder = _folder(d, b"t,x,y,theta\n0,0,0,\xff\n")
    return ["inspect", str(folder)], str(folder / "poses.csv")


@builder("folder-poses-is-folder")
def _(d):
    folder = _folder(d)
    (folder / "poses.csv").unlink()
    (folder / "poses.csv").mkdir()
    return ["inspect", str(folder)], str(folder / "poses.csv")


@builder("folder-no-frames")
def _(d):
    folder = _folder(d)
    for f in (folder / "frames").iterdir():
        f.unlink()
    return ["inspect", str(folder)], str(folder / "frames")


def _tum_folder(d: Path, frames_csv: bytes) -> list[str]:
    folder = _folder(d)
    (folder / "poses.csv").unlink()
    (folder / "poses.txt").write_text("".join(f"{0.1 * i} {i} 0 0 0 0 0 1\n" for i in range(4)))
    (folder / "frames.csv").write_bytes(frames_csv)
    return ["inspect", str(folder), "--poses", str(folder / "poses.txt")]


@builder("folder-frames-csv-short-row")
def _(d):
    return _tum_folder(d, b"frame,t\n0000.png\n"), str(d / "folder" / "frames.csv")


@builder("folder-frames-csv-not-utf8")
def _(d):
    return _tum_folder(d, b"frame,t\n\xff,1\n"), str(d / "folder" / "frames.csv")


@builder("folder-frames-csv-no-header")
def _(d):
    return _tum_folder(d, b""), str(d / "folder" / "frames.csv")


@builder("folder-frames-csv-missing-frame")
def _(d):
    return _tum_folder(d, b"frame,t\n0000.png,0\n"), str(d / "folder" / "frames.csv")


@builder("folder-corrupt-png")
def _(d):
    folder = _folder(d)
    (folder / "frames" / "0001.png").write_bytes(b"\x89PNG\r\n\x1a\n garbage")
    return ["signatures", str(folder), "-o", str(d / "o")], "0001.png"


@builder("folder-frames-exceed-memory")
def _(d):
    from lostmetric.sources import common as folder_module

    folder = _folder(d)
    MONKEY.setattr(folder_module, "memory_limit", lambda: 1000)
    return ["inspect", str(folder)], str(folder / "frames")


@builder("folder-tum-zero-quaternion")
def _(d):
    folder = _folder(d)
    (folder / "poses.csv").unlink()
    (folder / "poses.txt").write_text("".join(f"{0.1 * i} {i} 0 0 0 0 0 0\n" for i in range(4)))
    return ["inspect", str(folder), "--poses", str(folder / "poses.txt")], "poses.txt"


@builder("evaluate-fifo")
def _(d):
    os.mkfifo(d / "pipe.csv")
    return ["evaluate", str(d / "pipe.csv")], str(d / "pipe.csv")


@builder("evaluate-map-fifo")
def _(d):
    os.mkfifo(d / "pipe.json")
    return ["evaluate-map", str(d / "pipe.json")], str(d / "pipe.json")


@builder("carmen-fifo")
def _(d):
    os.mkfifo(d / "pipe.log")
    return ["inspect", str(d / "pipe.log")], str(d / "pipe.log")


@builder("folder-poses-fifo")
def _(d):
    folder = _folder(d)
    (folder / "poses.csv").unlink()
    os.mkfifo(folder / "poses.csv")
    return ["inspect", str(folder)], str(folder / "poses.csv")


@builder("scene-fifo")
def _(d):
    os.mkfifo(d / "scene.json")
    return ["simulate", "--scene", str(d / "scene.json"), "--gallery", str(d / "g.png")], "scene"


# ------------------------------------------------------------------------------------ bags
@builder("bag-ros1-junk")
def _(d):
    (d / "x.bag").write_bytes(b"#ROSBAG V2.0\n" + b"\x00" * 100)
    return ["inspect", str(d / "x.bag")], str(d / "x.bag")


@builder("bag-ros1-empty")
def _(d):
    (d / "x.bag").write_bytes(b"")
    return ["signatures", str(d / "x.bag"), "-o", str(d / "o")], str(d / "x.bag")


@builder("bag-ros2-bad-metadata")
def _(d):
    (d / "b2").mkdir()
    (d / "b2" / "metadata.yaml").write_text("rosbag2_bagfile_information: [unclosed\n")
    return ["inspect", str(d / "b2")], str(d / "b2")


@builder("bag-ros2-metadata-no-db")
def _(d):
    (d / "b2").mkdir()
    (d / "b2" / "metadata.yaml").write_text(
        "rosbag2_bagfile_information:\n  version: 5\n  storage_identifier: sqlite3\n"
        "  relative_file_paths: [b2_0.db3]\n  duration: {nanoseconds: 0}\n"
        "  starting_time: {nanoseconds_since_epoch: 0}\n  message_count: 0\n"
        "  topics_with_message_count: []\n  compression_format: ''\n  compression_mode: ''\n"
    )
    return ["inspect", str(d / "b2")], str(d / "b2")


# ------------------------------------------------------------------------- the corpus test
def _listing(root: Path) -> list[tuple[str, int, int]]:
    out = []
    for p in sorted(root.rglob("*")):
        st = p.lstat()
        out.append((str(p.relative_to(root)), st.st_size if p.is_file() else -1, st.st_mtime_ns))
    return out


MONKEY: pytest.MonkeyPatch


@pytest.fixture(scope="module")
def base(tmp_path_factory):
    global BASE
    BASE = tmp_path_factory.mktemp("base")
    make_base(BASE)
    return BASE


def _decoys(d: Path) -> None:
    """Files that some cases point at: a regular file, an empty folder, a foreign database."""
    (d / "f.txt").write_text("not a folder, not a database\n")
    (d / "sub.png").mkdir()
    (d / "mine").mkdir()
    (d / "mine" / "thesis.tex").write_text("precious\n")
    conn = sqlite3.connect(d / "app.db")
    conn.execute("CREATE TABLE accounts (id INTEGER, name TEXT)")
    conn.execute("INSERT INTO accounts VALUES (1, 'x')")
    conn.commit()
    conn.close()
    (d / "empty.db").write_bytes(b"")
    from lostmetric.benchmark.store import ResultStore

    with ResultStore(d / "s.db"):
        pass
    shutil.copytree(BASE / "run", d / "myrun")


def test_corpus_is_large_and_broad(base, tmp_path, monkeypatch):
    global MONKEY
    MONKEY = monkeypatch
    commands = set()
    for i, build in enumerate(CASES.values()):
        d = tmp_path / str(i)
        d.mkdir()
        argv, _ = build(d)
        commands.add(argv[0] if argv else "")
    assert len(CASES) >= 150
    assert {"evaluate", "evaluate-map", "starmaze", "plot-criteria", "plot-map", "demo"} <= commands
    assert {"signatures", "inspect", "simulate", "bench", "search", "results"} <= commands


# ------------------------------------------------- compare, dataset and the map-scale options
def _table2(d: Path, name: str, data: bytes) -> Path:
    (d / name).mkdir()
    (d / name / "table2.csv").write_bytes(data)
    return d / name


_GOOD_TABLE = b"signature,module,best_n,rmse\nred,kmeans,5,0.3\nblue,kmeans,7,0.2\n"


@builder("compare-missing-folder")
def _(d):
    return ["compare", str(d / "nope"), str(d / "nope2")], str(d / "nope")


@builder("compare-folder-without-table")
def _(d):
    (d / "empty").mkdir()
    return ["compare", str(d / "empty"), str(_table2(d, "a", _GOOD_TABLE))], str(d / "empty")


_HEAD = b"signature,module,best_n,rmse\n"
COMPARE_TABLES = {
    "not-utf8": (b"\xff\xfe\x00garbage", "not UTF-8"),
    "missing-columns": (b"signature,module\nred,kmeans\n", "missing columns"),
    "bad-number": (_HEAD + b"red,kmeans,five,0.3\n", "line 2"),
    "method-twice": (_GOOD_TABLE + b"red,kmeans,9,0.1\n", "line 4: method red/kmeans"),
    "short-row": (_HEAD + b"\n\nred,kmeans,0.3\n", "line 4: expected 4 fields"),
    "rmse-out-of-range": (_HEAD + b"red,kmeans,5,-5\n", "rmse must be in [0, 1]"),
    "header-only": (_HEAD, "a header only"),
}
for _name, (_data, _needle) in COMPARE_TABLES.items():

    def _build(d: Path, data=_data, needle=_needle) -> tuple[list[str], str]:
        bad = _table2(d, "bad", data)
        return ["compare", str(_table2(d, "a", _GOOD_TABLE)), str(bad)], needle

    CASES[f"compare-table-{_name}"] = _build


@builder("compare-out-holds-a-folder-of-its-name")
def _(d):
    a = _table2(d, "a", _GOOD_TABLE)
    (d / "o" / "compare.png").mkdir(parents=True)
    return ["compare", str(a), str(a), "--out", str(d / "o")], "compare.png: is a folder"


@builder("compare-out-under-a-file")
def _(d):
    a = _table2(d, "a", _GOOD_TABLE)
    (d / "file").write_text("x")
    return ["compare", str(a), str(a), "--out", str(d / "file" / "x")], str(d / "file")


@builder("compare-no-method-in-common")
def _(d):
    a = _table2(d, "a", _GOOD_TABLE)
    b = _table2(d, "b", _HEAD + b"hue,fcm,5,0.3\n")
    return ["compare", str(a), str(b), "--out", str(d / "o")], "have no method in common"


case("compare-one-folder", ["compare", "{d}"], "at least two")
case("dataset-missing-source", ["dataset", "{d}/nope.log", "--out", "{d}/o"], "nope.log")
case("dataset-unknown-file", ["dataset", "{{base}}/graph.json", "--out", "{d}/o"], "graph.json")
case(
    "dataset-train-fraction-one",
    ["dataset", "{{base}}/carmen.log", "--out", "{d}/o", "--train-fraction", "1"],
    "argument --train-fraction: must be a fraction in (0, 1)",
)
case(
    "dataset-test-runs-zero",
    ["dataset", "{{base}}/carmen.log", "--out", "{d}/o", "--test-runs", "0"],
    "--test-runs",
)
case(
    "dataset-split-unknown",
    ["dataset", "{{base}}/carmen.log", "--out", "{d}/o", "--split", "fast"],
    "--split",
)
case(
    "dataset-too-many-parts",
    ["dataset", "{{base}}/carmen.log", "--out", "{d}/o", "--test-runs", "500"],
    "carmen.log",
)
case("bench-pose-unknown", ["bench", "{{base}}/ds", "--pose", "gps"], "--pose")
case("bench-min-starts-negative", ["bench", "{{base}}/ds", "--min-starts", "-1"], "--min-starts")
case(
    "bench-start-fraction-above-one",
    ["bench", "{{base}}/ds", "--start-fraction", "1.5"],
    "--start-fraction",
)
case(
    "bench-growth-radius-nan", ["bench", "{{base}}/ds", "--growth-radius", "nan"], "--growth-radius"
)
case("bench-robot-area-negative", ["bench", "{{base}}/ds", "--robot-area", "-1"], "--robot-area")
case("bench-map-scale-unknown", ["bench", "{{base}}/ds", "--map-scale", "huge"], "--map-scale")


COMMANDS = {
    "evaluate",
    "evaluate-map",
    "starmaze",
    "plot-criteria",
    "plot-map",
    "demo",
    "signatures",
    "inspect",
    "simulate",
    "bench",
    "search",
    "results",
    "compare",
    "dataset",
}


# The test comes last, so that it sees every case registered above.
@pytest.mark.parametrize("name", sorted(CASES))
def test_hostile_input(name, base, tmp_path, monkeypatch, capsys):
    global MONKEY
    MONKEY = monkeypatch
    d = tmp_path / "case"
    d.mkdir()
    _decoys(d)
    home = tmp_path / "home"
    home.mkdir()
    monkeypatch.setenv("LOSTMETRIC_HOME", str(home))
    monkeypatch.chdir(d)
    argv, needle = CASES[name](d)
    argv = [a.replace("{base}", str(base)) for a in argv]
    before, base_before = _listing(tmp_path), _listing(base)
    code = main(argv)
    err = capsys.readouterr().err
    lines = err.strip().splitlines()
    command = argv[0] if argv and not argv[0].startswith("-") else ""
    assert code == 2, f"exit {code}: {err}"
    assert "Traceback" not in err, err
    assert len(lines) == 1, err
    prefix = f"lostmetric {command}: error: " if command in COMMANDS else "lostmetric: error: "
    assert lines[0].startswith(prefix), err
    assert needle in lines[0], f"{needle!r} not in {lines[0]!r}"
    assert _listing(tmp_path) == before, "files were written, changed or removed"
    assert _listing(base) == base_before
