"""CLI of the core: evaluate, evaluate-map, starmaze, plot-criteria, plot-map, demo."""

from __future__ import annotations

import argparse
import warnings
from collections.abc import Sequence
from typing import Any

import numpy as np

from lostmetric.arrays import median_spacing
from lostmetric.benchmark.config import SPACING_RADII, scaled_map
from lostmetric.benchmark.stats import bootstrap_rmse, paired_comparison
from lostmetric.cli import options
from lostmetric.cli.output import print_json, wrote
from lostmetric.criteria import PIONEER_AREA_M2, LostCriteria
from lostmetric.demo import demo_path, evaluate_demo
from lostmetric.errors import GrowthRadiusWarning, InputError, InputWarning, counted
from lostmetric.formats import (
    ClassifiedPath,
    area_graph_from_json,
    read_path_csv,
    starmaze_graph,
    write_path_csv,
)
from lostmetric.inference_map import build_inference_map
from lostmetric.jsonfile import read_json
from lostmetric.localisation import MAX_BUDGET, MODES, QUESTIONS, exhausted_effect
from lostmetric.metric import LostMetricResult, evaluate_graphs, evaluate_maps, start_counts
from lostmetric.progress import progress_bar
from lostmetric.report.paths import result_record
from lostmetric.sources.common import refuse_repeated


def add_metric_options(
    p: argparse.ArgumentParser,
    recorded: bool = True,
    refused: tuple[str, ...] = (),
    scaled: bool = False,
) -> None:
    """Options shared by the commands that score maps; those named in ``refused`` (``question``,
    ``robot_area``) are left out of ``--help``, and the command refuses them saying why.
    ``scaled``: the command has ``--map-scale``, which sets the robot area when it is not given
    (see `_add_robot_area`)."""

    text = "localisation question (paper section 4); default where-was-i"
    p.add_argument(
        "--question",
        choices=QUESTIONS,
        default="where-was-i",
        help=argparse.SUPPRESS if "question" in refused else text,
    )
    if "mode" not in refused:
        p.add_argument(
            "--mode",
            choices=MODES if recorded else [m for m in MODES if m != "recorded"],
            default="explore",
            help=options.MODE_HELP + ("" if recorded else " (an area graph has no recorded path)"),
        )
    _add_robot_area(p, hidden="robot_area" in refused, scaled=scaled)
    options.add_criteria(p)
    p.add_argument(
        "--max-steps",
        type=options.count_up_to(MAX_BUDGET),
        default=None,
        help="step limit (default: where f_steps falls below 1e-3)",
    )
    options.add_max_states(p)
    p.add_argument(
        "--threads",
        type=options.count,
        default=None,
        help="threads of the explore search (default: the CPUs this process may use); "
        "the results do not depend on it",
    )
    options.add_json(p)


def _add_robot_area(p: argparse.ArgumentParser, hidden: bool = False, scaled: bool = False) -> None:
    """``--robot-area``; with ``scaled`` its default is ``None``, the map scale's (`map_scale`)."""
    text = f"robot footprint in m² (one robot-area unit); default {PIONEER_AREA_M2:g}"
    if scaled:
        text += ", or pi R² with --map-scale spacing"
    p.add_argument(
        "--robot-area",
        type=options.positive,
        default=None if scaled else PIONEER_AREA_M2,
        metavar="M2",
        help=argparse.SUPPRESS if hidden else text,
    )


def _map_options(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--growth-radius",
        type=options.positive,
        default=None,
        metavar="M",
        help="largest growth of a location in metres (default: the robot radius, or "
        f"{SPACING_RADII:g} median location spacings with --map-scale spacing)",
    )
    options.add_map_scale(p, "robot", "robot; lostmetric bench's for laser data is spacing")
    p.add_argument(
        "--cell-size",
        type=options.positive,
        default=None,
        metavar="M",
        help="grid cell side in metres for --method grid (default R/50)",
    )
    p.add_argument(
        "--method",
        choices=("exact", "grid"),
        default="exact",
        help="inference-map geometry: exact Voronoi clipping, or a grid",
    )


def _figure_options(p: argparse.ArgumentParser, metavar: str) -> None:
    options.add_out(p, options.figure_file, "figure to write", metavar, ("--output",), True)
    options.add_json(p, 'print {"wrote": [FILE]} as JSON')


def warn_empty_areas(imap: Any, source: str) -> None:
    """Warn on one line when perception areas own no region: locations at the very point of a
    location of another class (repeated rows, or many locations at one point)."""
    empty = int(np.count_nonzero(imap.graph.sizes == 0))
    if empty:
        warnings.warn(
            f"{source}: {empty} of {imap.n_areas} perception areas have no region (their "
            "locations coincide with a location of another class)",
            InputWarning,
            stacklevel=2,
        )


def warn_one_area(n_areas: int, source: str) -> None:
    """Warn when a map has one perception area: every start is localised at once, so its
    RMSE of 0 says nothing of the map (a path that never moves, a classifier of one class)."""
    if n_areas == 1:
        warnings.warn(
            f"{source}: the map has one perception area, so every start is localised at once "
            "and scores 1 (a path that does not move, or one class throughout?)",
            InputWarning,
            stacklevel=2,
        )


def map_scale(
    args: argparse.Namespace, paths: Sequence[ClassifiedPath]
) -> tuple[float | None, float]:
    """The growth radius (metres; ``None``: the robot radius) and area unit (m²) of the maps of
    ``paths`` under ``--map-scale``, ``--growth-radius`` and ``--robot-area``, as `lostmetric
    bench` resolves them (`scaled_map`), the location spacing pooled over all the paths as over
    a dataset's test runs."""
    spacing = median_spacing([p.xy for p in paths])
    if args.map_scale == "spacing" and args.growth_radius is None and not np.isfinite(spacing):
        source = paths[0].source if len(paths) == 1 else None
        raise InputError(
            "--map-scale spacing: no path moves 1 mm or more between locations, so there is no "
            "location spacing to scale the map by (give --growth-radius)",
            source,
        )
    return scaled_map(args.map_scale, spacing, args.growth_radius, args.robot_area)


def _path_map(
    path: ClassifiedPath, args: argparse.Namespace, scale: tuple[float | None, float]
) -> Any:
    """The inference map of a path read from a CSV with the growth radius and area unit
    ``scale`` (`map_scale`) and the geometry options of ``args``; its errors and warnings name
    the file."""
    name = path.source
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", GrowthRadiusWarning)
        try:
            imap = build_inference_map(
                path.xy, path.labels, scale[0], scale[1], args.method, args.cell_size
            )
        except InputError as exc:
            raise InputError(exc.what, name, exc.where) from None
    for w in caught:
        if issubclass(w.category, GrowthRadiusWarning):
            warnings.warn(f"{name}: {w.message}", GrowthRadiusWarning, stacklevel=2)
        else:
            warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)
    warn_empty_areas(imap, name)
    return imap


def _criteria(args: argparse.Namespace) -> LostCriteria:
    return options.lost_criteria(args.criteria)


def _fmt(value: Any, digits: int = 4) -> str:
    if value is None:
        return "-"
    if isinstance(value, float):
        return f"{value:.{digits}f}"
    return str(value)


def print_summary(
    result: LostMetricResult, title: str, extra: dict[str, Any] | None = None
) -> None:
    """A readable table of a Lost Metric result."""
    from rich.console import Console
    from rich.table import Table

    budget = "" if result.max_states is None else f" ({result.max_states:,} states)"
    table = Table(title=title, show_header=True, header_style="bold")
    table.add_column("measure")
    table.add_column("value", justify="right")
    rows = {
        "Lost Metric RMSE (0 best, 1 worst)": result.rmse,
        "localisation paths": result.n_paths,
        "localised fraction": result.localised_fraction,
        "mean steps (localised)": result.mean_steps,
        "mean area, robot areas (localised)": result.mean_area,
        "perception areas": result.n_areas,
        f"search budget exhausted{budget}": result.exhausted,
        "question": result.question,
        "mode": result.mode,
    }
    rows.update(extra or {})
    for k, v in rows.items():
        table.add_row(k, _fmt(v))
    c = result.criteria
    table.caption = (
        f"criteria ω={c.omega:g} λ={c.lam:g} t_w={c.t_w:g} t_λ={c.t_lambda:g} "
        f"θ={c.theta:g} t_θ={c.t_theta:g}"
    )
    console = Console()
    console.print(table)
    if result.exhausted:
        kept = sum(p.exhausted and p.localised for p in result.paths)
        effect = (
            f": {result.exhausted - kept:,} count as lost, {kept:,} keep the best walk found so far"
            if kept
            else f" and {exhausted_effect(result.mode)}"
        )
        console.print(
            f"{counted(result.exhausted, 'localisation path')} exhausted the search budget"
            f"{effect}; a larger --max-states can lower the RMSE, never raise it"
        )


def _refuse_cell_size(args: argparse.Namespace) -> None:
    if args.method != "grid":
        options.refuse_unused(args, ["cell_size"], "the grid's cell is used by --method grid only")


def _evaluate_paths(
    paths: list[ClassifiedPath], args: argparse.Namespace, criteria: LostCriteria
) -> tuple[LostMetricResult, list]:
    """The pooled Lost Metric of classified ``paths`` under ``args``' options, and their maps."""
    scale = map_scale(args, paths)
    maps = []
    for path in paths:
        maps.append(_path_map(path, args, scale))
        warn_one_area(maps[-1].n_areas, path.source)
    sizes = [m.n_locations for m in maps]
    total = sum(start_counts(sizes, args.start_fraction, args.min_starts))
    with progress_bar("localising", total, options.show_progress(args), "starts") as advance:
        result = evaluate_maps(
            maps,
            criteria,
            args.question,
            args.mode,
            args.start_fraction,
            args.start_seed,
            args.max_steps,
            min_starts=args.min_starts,
            threads=args.threads,
            max_states=args.max_states,
            progress=advance,
        )
    return result, maps


def _same_places(given: list[ClassifiedPath], against: list[ClassifiedPath]) -> None:
    """``InputError`` unless ``against`` are the ``given`` paths, location for location."""
    if len(given) != len(against):
        raise InputError(
            f"--against gives {counted(len(against), 'path')} for {len(given)}: a paired "
            "comparison scores the same paths classified two ways, one file for each"
        )
    for a, b in zip(given, against, strict=True):
        if a.xy.shape != b.xy.shape or not np.array_equal(a.xy, b.xy):
            raise InputError(
                f"is not the path of {a.source} ({len(b.xy):,} locations against "
                f"{len(a.xy):,}, or other x, y): a paired comparison scores the same path "
                "classified two ways",
                b.source,
            )


def cmd_evaluate(args: argparse.Namespace) -> int:
    _refuse_cell_size(args)
    options.refuse_unsearched(args)
    options.refuse_idle_scale(args)
    criteria = _criteria(args)
    refuse_repeated(args.paths, "its paths would count twice")
    if args.against:
        refuse_repeated(args.against, "its paths would count twice")
        refuse_repeated([*args.paths, *args.against], "it would be compared with itself")
    paths = [read_path_csv(name) for name in args.paths]
    other_paths = [read_path_csv(name) for name in args.against or ()]
    if args.against:
        _same_places(paths, other_paths)
    result, maps = _evaluate_paths(paths, args, criteria)
    low, high = bootstrap_rmse(np.asarray(result.scores))
    geometry = {
        "map_scale": args.map_scale,
        "growth_radius": maps[0].growth_radius,
        "robot_area": maps[0].robot_area,
        "min_starts": args.min_starts,
        "rmse_ci": [low, high],
    }
    against: dict[str, Any] | None = None
    if args.against:
        other, _ = _evaluate_paths(other_paths, args, criteria)
        pair = paired_comparison(np.asarray(result.scores), np.asarray(other.scores))
        against = {
            "paths": list(args.against),
            "rmse": other.rmse,
            "exhausted": other.exhausted,
            "rmse_ci": list(bootstrap_rmse(np.asarray(other.scores))),
            "difference": pair.difference,
            "difference_ci": [pair.ci_low, pair.ci_high],
            "p_value": pair.p_value,
            "n_paths": pair.n_paths,
        }
    if args.json:
        record = result_record(result, list(args.paths), True) | geometry
        print_json(record if against is None else record | {"against": against})
        return 0
    extra = {
        "RMSE 95% interval (bootstrap)": f"[{low:.4f}, {high:.4f}]",
        "map scale": args.map_scale,
        "growth radius, m": geometry["growth_radius"],
        "area unit, m²": geometry["robot_area"],
    }
    print_summary(result, f"Lost Metric of {counted(len(maps), 'map')}", extra)
    if args.against:
        lo, hi = pair.ci_low, pair.ci_high
        print(
            f"against {', '.join(args.against)}: RMSE {other.rmse:.4f}; its RMSE minus this "
            f"one's {pair.difference:+.4f} [{lo:+.4f}, {hi:+.4f}] (95%, paired bootstrap over "
            f"the {pair.n_paths:,} paths), p = {pair.p_value:.3g}"
            + (
                f"; {other.exhausted:,} of its paths exhausted the search budget"
                if other.exhausted
                else ""
            )
        )
    return 0


def cmd_evaluate_map(args: argparse.Namespace) -> int:
    doc = read_json(args.map)
    if not isinstance(doc, dict) or doc.get("unit", "robot-area") == "robot-area":
        why = f"{args.map}'s sizes are in robot-area units (unit m2 would convert them)"
        options.refuse_unused(args, ["robot_area"], why)
    graph = area_graph_from_json(doc, str(args.map), args.robot_area)
    warn_one_area(graph.n_areas, str(args.map))
    with progress_bar(
        "localising", graph.n_areas, options.show_progress(args), "starts"
    ) as advance:
        result = evaluate_graphs(
            [graph],
            _criteria(args),
            args.question,
            args.mode,
            max_steps=args.max_steps,
            threads=args.threads,
            max_states=args.max_states,
            progress=advance,
        )
    if args.json:
        print_json(result_record(result, None, False, [graph.ids]))
    else:
        print_summary(result, f"Lost Metric of {args.map}")
    return 0


def cmd_starmaze(args: argparse.Namespace) -> int:
    options.refuse_unused(args, ["question"], "the Starmaze table scores both questions")
    options.refuse_unused(args, ["robot_area"], "the Starmaze's sizes are in robot-area units")
    graph = starmaze_graph(args.arms)
    criteria = _criteria(args)
    results = {
        q: evaluate_graphs(
            [graph],
            criteria,
            q,
            max_steps=args.max_steps,
            threads=args.threads,
            max_states=args.max_states,
        )
        for q in QUESTIONS
    }
    if args.json:
        print_json(
            {
                "arms": args.arms,
                "n_areas": graph.n_areas,
                "questions": {
                    q: result_record(r, None, False, [graph.ids]) for q, r in results.items()
                },
            }
        )
        return 0
    from rich.console import Console
    from rich.table import Table

    table = Table(title=f"The Starmaze (paper Figure 5): a centre and {args.arms} arms")
    for col in ("question", "localised from", "RMSE", "mean steps"):
        table.add_column(col, justify="right" if col != "question" else "left")
    for q, r in results.items():
        table.add_row(
            q,
            f"{100 * r.localised_fraction:.0f}% of starts",
            f"{r.rmse:.4f}",
            _fmt(r.mean_steps, 2),
        )
    Console().print(table)
    return 0


def cmd_plot_criteria(args: argparse.Namespace) -> int:
    from lostmetric.report.figures import plot_criteria, save_figure

    criteria = LostCriteria.paper_figure4() if args.figure4 else LostCriteria()
    criteria = options.lost_criteria(args.criteria, criteria)
    ax = plot_criteria(criteria)
    save_figure(ax.figure, args.out)
    wrote(args, args.out)
    return 0


def cmd_plot_map(args: argparse.Namespace) -> int:
    from lostmetric.report.figures import plot_inference_map, save_figure

    _refuse_cell_size(args)
    options.refuse_idle_scale(args)
    path = read_path_csv(args.path)
    ax = plot_inference_map(_path_map(path, args, map_scale(args, [path])))
    save_figure(ax.figure, args.out)
    wrote(args, args.out)
    return 0


def cmd_demo(args: argparse.Namespace) -> int:
    start_seed = args.dataset_seed if args.start_seed is None else args.start_seed
    criteria = _criteria(args)
    t, xy, theta, labels = demo_path(args.locations, args.dataset_seed)
    result = evaluate_demo(
        xy,
        labels,
        criteria,
        args.question,
        args.mode,
        start_seed,
        args.max_steps,
        args.threads,
        args.max_states,
        args.robot_area,
    )
    if args.out:
        write_path_csv(args.out, t, xy, theta, labels)
    if args.json:
        record = result_record(result, ["demo"], True)
        print_json(record | {"wrote": [str(args.out)]} if args.out else record)
        return 0
    print_summary(
        result,
        f"Demo: a {args.locations}-location wander in a 2 m × 2 m room (seed {args.dataset_seed})",
    )
    if args.out:
        wrote(args, args.out)
    return 0


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "evaluate",
        help="score classified paths (CSV) with the Lost Metric",
        description="Build an inference map from each classified path "
        "(CSV columns t,x,y,theta,class) and score them, pooled.",
    )
    p.add_argument("paths", nargs="+", type=options.not_a_criterion, metavar="PATH.csv")
    add_metric_options(p, scaled=True)
    _map_options(p)
    p.add_argument(
        "--start-fraction",
        type=options.fraction,
        default=0.1,
        help="fraction of each map's locations used as starts (default 0.1)",
    )
    options.add_min_starts(p, 0, "paths, shared out in proportion to their locations")
    options.add_seed(p, "start", "the start locations", ("--seed",))
    p.add_argument(
        "--against",
        nargs="+",
        type=options.not_a_criterion,
        metavar="OTHER.csv",
        help="the same paths classified another way, one file each, in the same order: print "
        "their RMSE and the paired difference with its 95%% interval and p-value",
    )
    options.add_no_progress(p)
    p.set_defaults(func=cmd_evaluate)

    p = sub.add_parser(
        "evaluate-map",
        help="score an explicit area graph (JSON)",
        description="Score an area graph {unit, areas, edges}; every area is a start once.",
    )
    p.add_argument("map", metavar="MAP.json")
    add_metric_options(p, recorded=False)
    options.add_no_progress(p)
    p.set_defaults(func=cmd_evaluate_map)

    p = sub.add_parser("starmaze", help="the paper's Starmaze under both questions")
    p.add_argument(
        "--arms",
        type=options.count_up_to(options.MAX_ARMS),
        default=9,
        help="arms of the Starmaze (default 9, the paper's)",
    )
    add_metric_options(p, recorded=False, refused=("question", "robot_area", "mode"))
    p.set_defaults(func=cmd_starmaze)

    p = sub.add_parser("plot-criteria", help="draw the Lost Metric surface (paper Figure 4)")
    _figure_options(p, "FIG.png|.svg|.pdf")
    p.add_argument(
        "--figure4",
        action="store_true",
        help="the paper's illustrative Figure 4 parameters (t_w=1, t_lambda=10)",
    )
    options.add_criteria(p)
    p.set_defaults(func=cmd_plot_criteria)

    p = sub.add_parser("plot-map", help="draw the inference map of a classified path")
    p.add_argument("path", metavar="PATH.csv")
    _figure_options(p, "MAP.png|.svg|.pdf")
    _add_robot_area(p, scaled=True)
    _map_options(p)
    p.set_defaults(func=cmd_plot_map)

    p = sub.add_parser("demo", help="evaluate a synthetic classified wander")
    p.add_argument(
        "--locations",
        type=options.count_up_to(options.MAX_DEMO_LOCATIONS),
        default=3000,
        help="locations of the synthetic wander (default 3000)",
    )
    options.add_seed(p, "dataset", "the wander and its classes", ("--seed",))
    options.add_seed(p, "start", "the start locations (default: the dataset seed)", default=None)
    options.add_out(
        p, options.output_file, "also write the demo path (CSV)", "PATH.csv", ("--save",)
    )
    add_metric_options(p)
    p.set_defaults(func=cmd_demo)
