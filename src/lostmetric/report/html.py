"""The benchmark report: a self-contained ``report.html`` with PNG and SVG figures beside it.

Every figure is embedded in the page as a base64 PNG, so the page opens offline with no other
file; the same figures are written to ``figures/*.png`` and ``figures/*.svg``. All text that comes
from datasets, settings or module names is HTML-escaped.
"""

from __future__ import annotations

import base64
import html
import json
import math
import platform
from collections import defaultdict
from collections.abc import Sequence
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from lostmetric import __version__
from lostmetric.atomic import write_text
from lostmetric.benchmark.config import RESULTS_VERSION
from lostmetric.benchmark.evaluate import load_dataset, map_pose
from lostmetric.criteria import PIONEER_AREA_M2, LostCriteria
from lostmetric.errors import counted
from lostmetric.inference_map import robot_radius
from lostmetric.perception.plugins import CLASS_COUNT_PARAMS, make_module
from lostmetric.report.figures import new_figure, plot_criteria, plot_inference_map, save_figure

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

    from lostmetric.benchmark.classspace import BenchmarkRun
    from lostmetric.benchmark.store import ConfigResult

_CSS = """
body{font-family:system-ui,sans-serif;margin:2em auto;max-width:1100px;color:#222;padding:0 1em}
table{border-collapse:collapse;margin:1em 0}td,th{border:1px solid #bbb;padding:.25em .6em}
th{background:#eee}td.num{text-align:right;font-variant-numeric:tabular-nums}
tr.best td{background:#e6f4e6;font-weight:bold}figure{margin:1.5em 0}
figcaption{font-size:.9em;color:#444}img{max-width:100%;height:auto}code{font-size:.9em}
"""


def _esc(value: Any) -> str:
    return html.escape(str(value), quote=True)


def _num(value: float, digits: int = 3) -> str:
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "&ndash;"
    return f"{value:.{digits}f}"


def save_png_svg(fig: Figure, out_dir: Path, stem: str) -> bytes:
    """Write ``fig`` as ``stem.png`` (110 dpi) and ``stem.svg`` in ``out_dir``; return the PNG
    bytes."""
    png = out_dir / f"{stem}.png"
    save_figure(fig, png, dpi=110)
    save_figure(fig, out_dir / f"{stem}.svg", dpi=None)
    return png.read_bytes()


def _figure(png: bytes, caption: str, stem: str) -> str:
    data = base64.b64encode(png).decode("ascii")
    return (
        f'<figure id="fig-{_esc(stem)}"><img alt="{_esc(caption)}" '
        f'src="data:image/png;base64,{data}"><figcaption>{_esc(caption)} '
        f"(<code>figures/{_esc(stem)}.png</code>, <code>.svg</code>)</figcaption></figure>"
    )


def plot_curves(results: Sequence[ConfigResult], best_label: str | None = None):
    """Figure 8: RMSE against ``N`` (log axis), one panel per module, one line per signature."""
    from matplotlib.ticker import NullFormatter, ScalarFormatter

    by_module: dict[str, dict[str, dict[int, list[float]]]] = defaultdict(
        lambda: defaultdict(lambda: defaultdict(list))
    )
    for r in results:
        if r.ok:
            by_module[r.module][r.signature][r.n].append(r.rmse)
    modules = sorted(by_module)
    cols = min(2, max(1, len(modules)))
    rows = math.ceil(len(modules) / cols) if modules else 1
    fig = new_figure(figsize=(5.5 * cols, 3.6 * rows))
    axes = fig.subplots(rows, cols, squeeze=False, sharey=True)
    for ax, module in zip(axes.flat, modules, strict=False):
        for sig, by_n in sorted(by_module[module].items()):
            ns = np.array(sorted(by_n))
            mean = np.array([np.mean(by_n[n]) for n in ns])
            lo = np.array([np.min(by_n[n]) for n in ns])
            hi = np.array([np.max(by_n[n]) for n in ns])
            width = 2.6 if f"{sig}/{module}" == best_label else 1.3
            (line,) = ax.plot(ns, mean, marker="o", ms=3, lw=width, label=sig)
            if (hi > lo).any():
                ax.fill_between(ns, lo, hi, color=line.get_color(), alpha=0.15, lw=0)
        ax.set_xscale("log")
        ax.xaxis.set_major_formatter(ScalarFormatter())
        ax.xaxis.set_minor_formatter(NullFormatter())
        ax.set_title(module)
        ax.set_xlabel("N (classes)")
        ax.set_ylabel("lost-metric RMSE")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=7)
    for ax in list(axes.flat)[len(modules) :]:
        ax.set_visible(False)
    fig.suptitle("Figure 8: searching the class space (mean over seeds, band = seed range)")
    fig.tight_layout()
    return fig


def plot_table2(table) -> Any:
    """Table 2 as a figure: modules as rows, signature types as columns, ``N`` and RMSE."""
    sigs = list(dict.fromkeys(m.signature for m in sorted(table, key=lambda m: m.signature)))
    mods = list(dict.fromkeys(m.module for m in sorted(table, key=lambda m: m.module)))
    cell = {(m.module, m.signature): m for m in table}
    best = table[0] if table else None

    def cell_text(m) -> str:
        if m is None:
            return ""
        if not m.ok:
            return "failed"
        return f"N: {m.best_n} ({m.n_used:g})\nM: {m.rmse:.3f}"

    text = [[cell_text(cell.get((mod, sig))) for sig in sigs] for mod in mods]
    fig = new_figure(figsize=(1.4 + 1.3 * max(1, len(sigs)), 0.8 + 0.6 * max(1, len(mods))))
    ax = fig.subplots()
    ax.axis("off")
    if text:
        tab = ax.table(
            cellText=text, rowLabels=mods, colLabels=sigs, loc="center", cellLoc="center"
        )
        tab.scale(1, 2.2)
        tab.set_fontsize(9)
        if best is not None:
            i, j = mods.index(best.module), sigs.index(best.signature)
            tab[i + 1, j].set_facecolor("#cfe8cf")
    ax.set_title("Table 2: minimum RMSE per method (N classes (classes used), M = RMSE)")
    return fig


def plot_histograms(result: ConfigResult):
    """Histograms of localisation steps and areas (robot-area units) of one configuration."""
    fig = new_figure(figsize=(9, 3.2))
    a, b = fig.subplots(1, 2)
    steps = result.steps[np.isfinite(result.steps)]
    areas = result.areas[np.isfinite(result.areas)]
    lost = int(np.sum(~np.isfinite(result.steps)))
    if steps.size:
        a.hist(steps, bins=np.arange(0.5, steps.max() + 1.5), color="#4477aa")
    a.set_xlabel("localisation steps (perception areas)")
    a.set_ylabel("paths")
    a.set_title(f"steps ({counted(lost, 'path')} not localised)")
    if areas.size:
        b.hist(areas, bins=30, color="#cc6677")
    b.set_xlabel("localisation area (robot areas)")
    b.set_title("area")
    fig.suptitle(f"{result.signature}/{result.module}, N = {result.n}, seed {result.seed}")
    fig.tight_layout()
    return fig


def _report_axes(projection: str | None = None) -> Axes:
    """A new 7 x 5.5 inch figure's axes for Figures 4 and 9."""
    return new_figure(figsize=(7, 5.5)).add_subplot(projection=projection)


def _table2_html(run: BenchmarkRun) -> str:
    head = (
        "<tr><th>rank</th><th>signature</th><th>module</th><th>best N</th>"
        "<th>classes used</th><th>RMSE</th><th>95% CI</th><th>localised</th>"
        "<th>failed</th><th>first failure</th></tr>"
    )
    rows = []
    for i, m in enumerate(run.table):
        cls = ' class="best"' if i == 0 and m.ok else ""
        edge = " (at an end of the range)" if m.at_edge else ""
        if m.ok:
            cells = (
                f"<td class=num>{i + 1}</td><td>{_esc(m.signature)}</td>"
                f"<td>{_esc(m.module)}</td><td class=num>{m.best_n}{edge}</td>"
                f"<td class=num>{m.n_used:g}</td><td class=num>{_num(m.rmse)}</td>"
                f"<td class=num>{_num(m.ci_low)} &ndash; {_num(m.ci_high)}</td>"
                f"<td class=num>{_num(100 * m.localised_fraction, 1)}%</td>"
            )
        else:
            cells = (
                f"<td>&ndash;</td><td>{_esc(m.signature)}</td><td>{_esc(m.module)}</td>"
                "<td colspan=5><b>failed</b>: no configuration succeeded</td>"
            )
        rows.append(
            f"<tr{cls}>{cells}<td class=num>{m.failed}</td><td>{_esc(m.first_failure)}</td></tr>"
        )
    return f'<table id="table2">{head}{"".join(rows)}</table>'


def _comparison_html(run: BenchmarkRun) -> str:
    c, best, second = run.comparison, run.best, run.runner_up
    if best is None:
        return "<p>No results.</p>"
    if second is None or c is None:
        return f"<p>Best method: <b>{_esc(best.label)}</b> (no runner-up to compare).</p>"
    verdict = "really beats" if c.significant else "is <b>not</b> shown to beat"
    return (
        f'<p id="comparison">Best method: <b>{_esc(best.label)}</b> (N = {best.best_n}, '
        f"RMSE {_num(c.rmse_a)}). It {verdict} the runner-up <b>{_esc(second.label)}</b> "
        f"(N = {second.best_n}, RMSE {_num(c.rmse_b)}) on the same {c.n_paths} paths: "
        f"RMSE difference {_num(c.difference, 4)}, paired-bootstrap 95% CI "
        f"[{_num(c.ci_low, 4)}, {_num(c.ci_high, 4)}], sign-flip test p = {c.p_value:.4g}.</p>"
    )


def _skipped_html(run: BenchmarkRun) -> str:
    if not run.impossible:
        return ""
    ns = ", ".join(str(n) for n in sorted({c.n for c in run.impossible}))
    return (
        f'<p id="skipped">{counted(len(run.impossible), "configuration")} skipped: '
        f"{_esc(run.impossible_reason)} (N = {ns}); counted per method in the "
        "<code>skipped</code> column of <code>table2.csv</code>.</p>"
    )


def _settings_html(settings: dict) -> str:
    rows = "".join(
        f"<tr><th>{_esc(k)}</th><td><code>{_esc(v if isinstance(v, str) else json.dumps(v))}"
        f"</code></td></tr>"
        for k, v in settings.items()
    )
    return f'<table id="settings">{rows}</table>'


def map_pose_sentence(run: BenchmarkRun) -> str:
    """One sentence naming the pose that placed the classes on the inference maps."""
    ds = load_dataset(run.dataset.path, run.dataset.fingerprint)
    used = sorted({map_pose(r, run.settings.pose)[1] for r in ds.test})
    if used == ["truth"]:
        return (
            "The maps are built from each test run's drift-free (true or corrected) pose, the "
            "paper's premise of accurate odometry; --pose odometry builds them from the "
            "drifting wheel odometry."
        )
    if run.settings.pose == "odometry":
        if all(r.truth is not None and np.array_equal(r.odom, r.truth) for r in ds.test):
            return (
                "--pose odometry asked for each test run's odometry, but it equals the run's "
                "drift-free (corrected) pose here, so the maps are those of --pose truth."
            )
        return "The maps are built from each test run's wheel odometry, drift included."
    return "The maps are built from the only pose the test runs have, their odometry."


def run_settings(run: BenchmarkRun) -> dict:
    """Every setting of a benchmark run, as plain JSON values."""
    return {
        "dataset": run.dataset.name,
        "dataset spec": run.dataset.spec,
        "dataset path": str(run.dataset.path),
        "dataset fingerprint": run.dataset.fingerprint,
        "dataset kind": run.dataset.kind,
        **{f"setting {k}": v for k, v in run.settings.to_dict().items()},
        "methods": [m.label for m in run.methods],
        "module params": {m.label: m.params_dict for m in run.methods if m.params},
        "module parameters in full": {
            module + (f" {json.dumps(dict(params))}" if params else ""): module_parameters(
                module, params
            )
            for module, params in sorted({(m.module, m.params) for m in run.methods})
        },
        **dataset_readings(run),
        "growth radius used (m)": run.settings.growth_radius
        if run.settings.growth_radius is not None
        else robot_radius(run.settings.robot_area or PIONEER_AREA_M2),
        "maps built from": map_pose_sentence(run),
        "N grid": run.n_grid,
        "refinement": "golden-section to single-class resolution, range extended at the ends"
        if run.refine
        else "off (plain grid)",
        "seeds (stochastic modules)": run.seeds,
        "configurations": len(run.results),
        "computed this run": run.computed,
        "taken from the store": run.skipped,
        "skipped as impossible": len(run.impossible),
        "search budget exhausted": run.exhausted_sentence(),
        "dataset warnings": list(run.dataset.warnings),
        "wall time (s)": round(run.seconds, 2),
        **run.options,
        "lostmetric": __version__,
        "results version": RESULTS_VERSION,
        "python": platform.python_version(),
        **{f"version {k}": v for k, v in _library_versions().items()},
        "machine": platform.platform(),
    }


def module_parameters(module: str, params: tuple = ()) -> dict:
    """Every constructor parameter of a module as the benchmark builds it, defaults included
    (N and the seed, which each configuration sets, left out); values JSON cannot hold as text."""
    estimator = make_module(module, 2, **dict(params))
    out = {}
    for name, value in sorted(estimator.get_params(deep=False).items()):
        if name in CLASS_COUNT_PARAMS or name == "random_state":
            continue
        try:
            json.dumps(value, allow_nan=False)
        except (TypeError, ValueError):
            value = repr(value)
        out[name] = value
    return out


def dataset_readings(run: BenchmarkRun) -> dict:
    """How the dataset's signatures were made: the first training run's signature parameters
    and whether the camera signatures are cyclically aligned (``None``: not recorded)."""
    ds = load_dataset(run.dataset.path, run.dataset.fingerprint)
    return {
        "signature params": ds.train[0].meta.get("signature_params", {}),
        "signatures aligned": ds.meta.get("aligned"),
    }


RESULT_LIBRARIES = ("numpy", "scipy", "scikit-learn", "numba", "opencv-python-headless", "mujoco")
"""The installed libraries whose version can change a result, recorded with every run."""


def _library_versions() -> dict[str, str]:
    out = {}
    for name in RESULT_LIBRARIES:
        try:
            out[name] = version(name)
        except PackageNotFoundError:
            out[name] = "not installed"
    return out


def write_report(
    run: BenchmarkRun,
    out: str | Path,
    imap=None,
    plan=None,
    criteria=None,
) -> Path:
    """Write ``out/report.html`` and ``out/figures/*.png|svg`` for a benchmark run.

    Parameters
    ----------
    run : BenchmarkRun
    out : path-like
        Output folder.
    imap : InferenceMap, optional
        The best method's inference map of one test run (Figure 9).
    plan : optional
        The scene's plan view, passed to ``plot_inference_map``; ``None`` for real data.
    criteria : LostCriteria, optional
        Criteria for Figure 4; default those of ``run.settings``.
    """
    out = Path(out)
    figdir = out / "figures"
    parts = []
    best = run.best
    by_key = {r.key: r for r in run.results}
    parts.append(
        _figure(
            save_png_svg(plot_table2(run.table), figdir, "table2"),
            "Table 2: minimum RMSE per method",
            "table2",
        )
    )
    parts.append(
        _figure(
            save_png_svg(plot_curves(run.results, best.label if best else None), figdir, "figure8"),
            "Figure 8: RMSE against the number of classes N for every method",
            "figure8",
        )
    )
    if imap is not None and best is not None:
        ax = plot_inference_map(imap, ax=_report_axes(), plan=plan)
        caption = (
            f"Figure 9: inference map of {best.label}, N = {best.best_n} "
            f"(first test run{', over the scene plan' if plan is not None else ''})"
        )
        parts.append(_figure(save_png_svg(ax.figure, figdir, "figure9"), caption, "figure9"))
    if criteria is None:
        criteria = LostCriteria(**run.settings.criteria)
    ax = plot_criteria(criteria, ax=_report_axes(projection="3d"))
    parts.append(
        _figure(
            save_png_svg(ax.figure, figdir, "figure4"),
            "Figure 4: the Lost Metric function of the criteria",
            "figure4",
        )
    )
    if best is not None and best.keys:
        fig = plot_histograms(by_key[best.keys[0]])
        parts.append(
            _figure(
                save_png_svg(fig, figdir, "histograms"),
                f"Localisation steps and areas of {best.label}",
                "histograms",
            )
        )
    title = f"Lost Metric benchmark: {run.dataset.name}"
    page = f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8">
<meta name="viewport" content="width=device-width, initial-scale=1">
<title>{_esc(title)}</title><style>{_CSS}</style></head>
<body>
<h1>{_esc(title)}</h1>
<h2>Table 2</h2>
<p id="pose">{_esc(map_pose_sentence(run))}</p>
{_comparison_html(run)}
{_table2_html(run)}
<p>Intervals: 95% bootstrap over localisation paths. Classes used: distinct classes the fitted
module assigned on the test runs (N is the most it may make). {counted(run.failed, "configuration")}
failed. Files: <code>table2.csv</code>, <code>curves.csv</code>.</p>
{_skipped_html(run)}
<h2>Figures</h2>
{"".join(parts)}
<h2>Settings</h2>
{_settings_html(run_settings(run))}
</body></html>
"""
    target = out / "report.html"
    write_text(target, page)
    return target
