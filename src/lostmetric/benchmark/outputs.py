"""Write a benchmark run's files: ``table2.csv``, ``curves.csv``, JSON summaries and the report."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from lostmetric.atomic import atomic_dir, write_text
from lostmetric.benchmark.classspace import CURVE_COLUMNS, TABLE2_COLUMNS, BenchmarkRun
from lostmetric.benchmark.config import Configuration, Method
from lostmetric.benchmark.evaluate import fit_module, inference_maps, load_dataset, signatures_of
from lostmetric.benchmark.store import format_table


def _clean(value):
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def best_inference_map(run: BenchmarkRun):
    """Refit the best method at its best ``N`` (seed 0) and map the first test run (Figure 9)."""
    best = run.best
    if best is None:
        return None
    method = next(
        m for m in run.methods if (m.signature, m.module) == (best.signature, best.module)
    )
    config = Configuration(Method(method.signature, method.module, method.params), best.best_n, 0)
    ds = load_dataset(run.dataset.path, run.dataset.fingerprint)
    stride = max(1, int(run.settings.train_stride))
    train = [x[::stride] for x in signatures_of(ds.train, method.signature)]
    seed = config.fit_seed(run.dataset.fingerprint, run.settings)
    module = fit_module(method, best.best_n, seed, train)
    maps, _ = inference_maps(module, ds.test[:1], method.signature, run.settings)
    return maps[0]


def scene_plan(run: BenchmarkRun):
    """The plan view of the dataset's simulated scene, or ``None`` (real data, unknown scene)."""
    ds = load_dataset(run.dataset.path, run.dataset.fingerprint)
    scene = ds.meta.get("scene")
    if not scene:
        return None
    try:
        from lostmetric.sources.sim import load_scene

        obstacles = load_scene(scene).obstacles
        obstacles = obstacles() if callable(obstacles) else obstacles
        return [np.asarray(p, dtype=float) for p in obstacles]
    except Exception:  # no simulator, or an unknown scene: the path only
        return None


OUTPUT_MARKERS = ("table2.csv", "settings.json")
"""An existing ``--out`` folder is replaced only if empty or holding one of these (ours)."""


def write_outputs(run: BenchmarkRun, out: str | Path, report: bool = True) -> dict[str, Path]:
    """Write the output set into a temporary folder next to ``out``, then rename it into place.

    A kill leaves the previous set or the new one, never a mix (see `atomic_dir`). Returns
    output name -> final path.
    """
    out = Path(out)
    with atomic_dir(out, markers=OUTPUT_MARKERS) as tmp:
        paths = _write_set(run, tmp, report)
    return {name: out / path.relative_to(tmp) for name, path in paths.items()}


def _write_set(run: BenchmarkRun, out: str | Path, report: bool = True) -> dict[str, Path]:
    """Write ``table2.csv``, ``curves.csv``, ``comparison.json``, ``settings.json`` and the report.

    Returns
    -------
    dict
        Output name -> path.
    """
    from lostmetric.report.html import run_settings, write_report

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
