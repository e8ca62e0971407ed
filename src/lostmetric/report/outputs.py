"""Write a benchmark run's files: ``table2.csv``, ``curves.csv``, JSON summaries and the report."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from lostmetric.atomic import atomic_dir, write_text
from lostmetric.benchmark.classspace import CURVE_COLUMNS, TABLE2_COLUMNS, BenchmarkRun
from lostmetric.benchmark.evaluate import build_maps, load_dataset
from lostmetric.errors import InputError
from lostmetric.inference_map import InferenceMap
from lostmetric.report.html import run_settings, write_report
from lostmetric.report.tables import format_table
from lostmetric.sources.sim.scene import load_scene


def _clean(value: object) -> object:
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def best_inference_map(run: BenchmarkRun) -> InferenceMap | None:
    """The best configuration's inference map of the first test run (Figure 9), or ``None``.

    Built from the classes that configuration's fitted module predicted (stored with its
    result as ``map_labels``: the lowest seed at the best ``N``), so nothing is refitted.
    ``None`` when no method succeeded or the result holds no labels (stored by an older
    version, or non-integer classes).
    """
    best = run.best
    if best is None or not best.keys:
        return None
    result = next(r for r in run.results if r.key == best.keys[0])
    if result.map_labels is None:
        return None
    ds = load_dataset(run.dataset.path, run.dataset.fingerprint)
    return build_maps(ds.test[:1], [result.map_labels], run.settings)[0]


def scene_plan(run: BenchmarkRun) -> list[np.ndarray] | None:
    """The obstacles (polygons, metres) of the dataset's simulated scene, or ``None`` for real
    data; an unknown scene (an `InputError` of `load_scene`) also gives ``None``."""
    ds = load_dataset(run.dataset.path, run.dataset.fingerprint)
    scene = ds.meta.get("scene")
    if not scene:
        return None
    try:
        obstacles = load_scene(scene).obstacles
    except InputError:
        return None
    return [np.asarray(p, dtype=float) for p in obstacles]


OUTPUT_MARKERS = ("table2.csv", "settings.json")
"""An existing ``--out`` folder is replaced only if empty or holding one of these (ours)."""
OUTPUT_ENTRIES = frozenset(
    {"table2.csv", "curves.csv", "comparison.json", "settings.json", "report.html", "figures"}
)
"""What ``bench --out`` writes; a folder that holds anything else is not replaced."""


def is_output_entry(entry: Path) -> bool:
    """Whether ``entry`` is one ``bench --out`` writes (`OUTPUT_ENTRIES`)."""
    return entry.name in OUTPUT_ENTRIES


def write_outputs(run: BenchmarkRun, out: str | Path, report: bool = True) -> dict[str, Path]:
    """Write the output set into a temporary folder next to ``out``, then rename it into place.

    A kill leaves the previous set or the new one, never a mix (see `atomic_dir`). Returns
    output name -> final path.
    """
    out = Path(out)
    with atomic_dir(out, markers=OUTPUT_MARKERS, ours=is_output_entry) as tmp:
        paths = _write_set(run, tmp, report)
    return {name: out / path.relative_to(tmp) for name, path in paths.items()}


def _write_set(run: BenchmarkRun, out: str | Path, report: bool = True) -> dict[str, Path]:
    """Write ``table2.csv``, ``curves.csv``, ``comparison.json``, ``settings.json`` and the report.

    Returns
    -------
    dict
        Output name -> path.
    """
    out = Path(out)
    paths = {
        "table2": out / "table2.csv",
        "curves": out / "curves.csv",
        "comparison": out / "comparison.json",
        "settings": out / "settings.json",
    }
    write_text(paths["table2"], format_table([m.row() for m in run.table], TABLE2_COLUMNS, "csv"))
    write_text(paths["curves"], format_table(run.curves(), CURVE_COLUMNS, "csv"))
    c = run.comparison
    comparison = {
        "best": run.best.label if run.best else None,
        "runner_up": run.runner_up.label if run.runner_up else None,
        "test": None
        if c is None
        else {
            "rmse_best": c.rmse_a,
            "rmse_runner_up": c.rmse_b,
            "difference": c.difference,
            "ci_low": c.ci_low,
            "ci_high": c.ci_high,
            "p_value": c.p_value,
            "n_paths": c.n_paths,
            "significant": c.significant,
            "method": "paired bootstrap of the RMSE difference over shared start locations; "
            "sign-flip permutation test of per-path squared-error differences",
        },
    }
    write_text(paths["comparison"], json.dumps(comparison, indent=2, default=_clean) + "\n")
    settings = {k: _clean(v) for k, v in run_settings(run).items()}
    write_text(paths["settings"], json.dumps(settings, indent=2) + "\n")
    if report:
        imap = best_inference_map(run)
        paths["report"] = write_report(run, out, imap=imap, plan=scene_plan(run))
    return paths
