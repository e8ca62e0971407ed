"""Commands ``bench`` (class-space search, Table 2, report), ``search`` (Optuna) and ``results``."""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import json
import os
import sys
import warnings
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from lostmetric.atomic import check_dir_target, write_text
from lostmetric.benchmark.classspace import (
    DEFAULT_SEEDS,
    BenchmarkRun,
    MethodFailedWarning,
    run_benchmark,
    select_methods,
    split_list,
)
from lostmetric.benchmark.compare import compare_runs, parse_aliases
from lostmetric.benchmark.config import MAX_N, Settings, parse_n_grid
from lostmetric.benchmark.datasets import (
    SplitOptions,
    home,
    recorded_sensor,
    resolve_dataset,
    spec_kind,
)
from lostmetric.benchmark.execution import client_security, connect
from lostmetric.benchmark.search import check_storage, run_search
from lostmetric.benchmark.store import ResultStore, check_store
from lostmetric.cli import options
from lostmetric.cli.output import finite, print_json
from lostmetric.cli.source_cmds import read_options, signature_config
from lostmetric.errors import InputError, InputWarning, counted
from lostmetric.localisation import MODES, QUESTIONS
from lostmetric.report.outputs import OUTPUT_MARKERS, is_output_entry, write_outputs
from lostmetric.report.tables import (
    EXPORT_COLUMNS,
    export_columns,
    export_row,
    export_rows,
    format_table,
)


def _store_default() -> Path:
    return home() / "results.sqlite"


def _add_common(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "dataset",
        nargs="?",
        default="essex-lab",
        type=options.not_a_criterion,
        help="essex-lab (default, simulated, cached), sim:SCENE, carmen:NAME, a dataset folder, "
        "or one recording (Carmen log, bag, frame folder, run directory) to split",
    )
    p.add_argument(
        "--scheduler",
        metavar="tls://HOST:PORT",
        help="run on a Dask cluster (tls:// with the options below; tcp:// is unencrypted)",
    )
    for name, what in (
        ("--tls-ca-file", "certificate authority of the scheduler"),
        ("--tls-cert", "this client's certificate"),
        ("--tls-key", "this client's private key"),
    ):
        p.add_argument(
            name,
            type=options.input_file,
            metavar="PEM",
            help=f"{what} (default: Dask's distributed.comm.tls configuration)",
        )
    p.add_argument(
        "--jobs",
        type=options.count_up_to(options.MAX_JOBS),
        metavar="N",
        help="local processes (default: all cores)",
    )
    p.add_argument(
        "--store",
        type=options.output_file,
        metavar="FILE",
        help="results database (default: $LOSTMETRIC_HOME/results.sqlite)",
    )
    options.add_criteria(
        p,
        f"override Lost Criteria ({options.CRITERIA_NAMES}; paper section 6.2 values by "
        "default); one or more, e.g. --criteria omega=3 lambda=1; the dataset goes before "
        "--criteria or after --",
    )
    p.add_argument("--question", default="where-was-i", choices=QUESTIONS)
    p.add_argument("--mode", default="explore", choices=MODES, help=options.MODE_HELP)
    options.add_seed(p, "start", "the start locations", ("--eval-seed",))
    options.add_seed(p, "dataset", "a simulated dataset", ("--sim-seed",))
    options.add_max_states(p)
    p.add_argument(
        "--train-stride",
        type=options.count,
        default=1,
        metavar="K",
        help="fit on every K-th training signature (default 1: all of them)",
    )
    p.add_argument(
        "--pose",
        default="truth",
        choices=["truth", "odometry"],
        help="pose that places the classes on the maps: truth (default; the paper's premise of "
        "accurate odometry: a simulated run's drift-free pose, a run with one pose uses it) or "
        "odometry (the wheel odometry, with its drift)",
    )
    options.add_no_progress(p)
    options.add_json(p)
    g = p.add_argument_group("map scale and starts")
    options.add_map_scale(g, None, "spacing for laser data, robot for camera data")
    g.add_argument(
        "--growth-radius", type=options.positive, metavar="M", help="growth radius in metres"
    )
    g.add_argument(
        "--robot-area", type=options.positive, metavar="M2", help="area unit in square metres"
    )
    g.add_argument(
        "--start-fraction",
        type=options.fraction,
        default=0.1,
        help="share of locations used as starts (0.1)",
    )
    options.add_min_starts(g, 300, "test runs")
    g = p.add_argument_group("splitting a single recording (carmen:NAME, a log, a bag, ...)")
    options.add_split_options(g)
    options.add_annulus_options(p)
    options.add_align_option(p)
    options.add_source_options(p, pose=False)


@contextlib.contextmanager
def _cluster(args: argparse.Namespace) -> Iterator[Any]:
    """A Dask client for ``--scheduler`` with the TLS options, or ``None`` (local processes)."""
    if not args.scheduler:
        yield None
        return

    security = client_security(args.tls_ca_file, args.tls_cert, args.tls_key)
    client = connect(args.scheduler, security=security)
    try:
        yield client
    finally:
        client.close()


def split_options(args: argparse.Namespace) -> SplitOptions:
    """How to split one recording, and read and sign it, from the command line."""
    return SplitOptions(
        args.train_fraction,
        args.test_runs,
        args.split,
        read_options=read_options(args),
        config=signature_config(args),
        max_range=args.max_range,
        align=args.align,
    )


def _settings(args: argparse.Namespace, dataset: Any) -> Settings:
    options.refuse_unsearched(args)
    criteria = options.lost_criteria(args.criteria)
    return Settings(
        criteria=dataclasses.asdict(criteria),
        question=args.question,
        mode=args.mode,
        eval_seed=args.start_seed,
        train_stride=args.train_stride,
        start_fraction=args.start_fraction,
        robot_area=args.robot_area,
        growth_radius=args.growth_radius,
        min_starts=args.min_starts,
        map_scale=args.map_scale,
        pose=args.pose,
        max_states=args.max_states,
    ).resolve(dataset.kind, dataset.spacing, dataset.path)


RECORDING_OPTIONS = (
    *options.READER_OPTIONS,
    *options.CAMERA_SAMPLING,
    *options.LASER_SAMPLING,
    "sectors",
    *options.SPLIT_OPTIONS,
)
"""The options of `bench` and `search` that make a dataset from one recording."""


def _refuse_unused_dataset_options(args: argparse.Namespace) -> None:
    """Refuse the dataset-making options that the dataset asked for would not use."""
    spec = args.dataset or "essex-lab"
    kind = spec_kind(spec)
    building = [d for d in RECORDING_OPTIONS if d != "pose"]  # --pose: the maps' pose here
    if kind == "dataset":
        options.refuse_unused(
            args,
            [*building, "dataset_seed"],
            f"{spec} is a dataset folder, used as it is (make it anew from its recording with "
            "these options; lostmetric signatures DATASET -o DIR recomputes a dataset that "
            "keeps its frames or scans, as simulate --save-frames makes)",
        )
        return
    if kind == "sim":
        options.refuse_unused(
            args,
            building,
            f"the simulated {spec} has the paper's sampling and splits, and always holds both hue "
            "means (--signatures hue-circular for the circular one); lostmetric simulate makes "
            "others",
        )
        return
    options.refuse_unused(args, ["dataset_seed"], f"{spec} is a recording, not a simulation")
    options.refuse_unused_source_options(args, kind, recorded_sensor(spec), spec, reader_pose=False)


def _dataset(args: argparse.Namespace) -> Any:
    _refuse_unused_dataset_options(args)
    dataset = resolve_dataset(args.dataset, seed=args.dataset_seed, split=split_options(args))
    for w in dataset.warnings:
        print(f"lostmetric {args.command}: warning: {w}", file=sys.stderr)
    return dataset


def _params(items: list[str]) -> dict[str, dict]:
    out: dict[str, dict] = {}
    for item in items:
        module, sep, text = item.partition("=")
        if not sep:
            raise InputError(
                f"--params {item!r} must be MODULE=JSON, e.g. kmeans='{{\"n_init\": 3}}'"
            )
        try:
            value = json.loads(text)
        except json.JSONDecodeError as exc:
            raise InputError(f"--params for {module}: not JSON ({exc})") from None
        if not isinstance(value, dict):
            raise InputError(f"--params for {module}: expected a JSON object")
        out[module] = value
    return out


def _store_outside(store: str | Path, out: str | Path) -> None:
    """Refuse a results store inside ``--out``: the output folder is replaced as a whole."""
    if Path(os.path.abspath(store)).is_relative_to(os.path.abspath(out)):
        raise InputError(
            "the results store must not be inside the --out folder, which each run replaces "
            "as a whole; keep it beside it",
            store,
        )


def cmd_bench(args: argparse.Namespace) -> int:
    """Run the class-space benchmark and write Table 2, curves and the report."""
    options.refuse_idle_scale(args)
    check_store(args.store or _store_default())
    if args.out:
        check_dir_target(args.out, OUTPUT_MARKERS, is_output_entry)
        _store_outside(args.store or _store_default(), args.out)
    n_grid = parse_n_grid(args.n_grid)
    if args.seeds is None:
        args.seeds = DEFAULT_SEEDS
    dataset = _dataset(args)
    settings = _settings(args, dataset)
    methods = select_methods(
        dataset.signatures,
        signatures=split_list(args.signatures),
        modules=split_list(args.modules),
        methods=split_list(args.methods),
        params=_params(args.params),
    )
    with (
        _cluster(args) as cluster,
        ResultStore(args.store or _store_default()) as store,
        warnings.catch_warnings(),
    ):
        warnings.simplefilter("ignore", MethodFailedWarning)  # the table lists them
        run = run_benchmark(
            dataset,
            methods,
            store,
            n_grid=n_grid,
            seeds=args.seeds,
            settings=settings,
            scheduler=cluster,
            n_jobs=args.jobs,
            progress=options.show_progress(args),
            refine=not args.no_refine,
        )
    workers = counted(args.jobs, "process", "processes") if args.jobs else "all processes"
    run.options["scheduler"] = args.scheduler or f"local ({workers})"
    run.options["store"] = str(args.store or _store_default())
    if args.json:
        if not run.ranked:
            _no_success(run)
        paths = write_outputs(run, args.out, report=not args.no_report) if args.out else {}
        print_json(finite(_bench_record(run, [str(p) for p in paths.values()])))
        return 0
    if not run.ranked:
        _print_bench(run)
        _no_success(run)
    # the files first: a reader that closes stdout early (| head) must not cost them
    paths = write_outputs(run, args.out, report=not args.no_report) if args.out else {}
    _print_bench(run)
    c = run.comparison
    if c is not None and run.best is not None and run.runner_up is not None:
        verdict = "beats" if c.significant else "is not shown to beat"
        print(
            f"best {run.best.label} {verdict} runner-up {run.runner_up.label}: "
            f"difference {c.difference:.4f} [{c.ci_low:.4f}, {c.ci_high:.4f}], p={c.p_value:.3g}"
        )
    if paths:
        print(f"wrote {', '.join(str(p) for p in paths.values())}")
    return 0


def _no_success(run: BenchmarkRun) -> None:
    reasons = "; ".join(f"{m.label}: {m.first_failure}" for m in run.table[:4])
    raise InputError(f"no configuration succeeded ({reasons})")


def _print_bench(run: BenchmarkRun) -> None:
    print(
        f"{counted(run.computed, 'configuration')} computed, {run.skipped} taken from the store "
        f"({run.seconds:.1f} s); {run.failed} failed"
    )
    if run.impossible:
        ns = sorted({c.n for c in run.impossible})
        print(
            f"{counted(len(run.impossible), 'configuration')} skipped: {run.impossible_reason} "
            f"(N = {', '.join(map(str, ns))})"
        )
    print(run.exhausted_sentence())
    for i, m in enumerate(run.table):
        fails = f" failed={m.failed} ({m.first_failure})" if m.failed else ""
        if not m.ok:
            every = "the" if m.failed == 1 else "all"
            print(
                f"  -. {m.label:28s} FAILED: {every} {counted(m.failed, 'configuration')} "
                f"({m.first_failure})"
            )
            continue
        print(
            f"{i + 1:3d}. {m.label:28s} N={m.best_n:<4d} used={m.n_used:<5g} RMSE={m.rmse:.3f} "
            f"[{m.ci_low:.3f}, {m.ci_high:.3f}] localised={m.localised_fraction:.0%}"
            f"{' at-edge' if m.at_edge else ''}{fails}"
        )


def _bench_record(run: BenchmarkRun, wrote: list[str]) -> dict[str, Any]:
    """``bench --json``: counts, Table 2 rows best first, the comparison and the files written."""
    c = run.comparison
    return {
        "computed": run.computed,
        "from_store": run.skipped,
        "failed": run.failed,
        "seconds": run.seconds,
        "impossible": len(run.impossible),
        "impossible_reason": run.impossible_reason,
        "exhausted": run.exhausted,
        "table": [{"method": m.label, **m.row()} for m in run.table],
        "best": run.best.label if run.best else None,
        "runner_up": run.runner_up.label if run.runner_up else None,
        "comparison": None if c is None else dataclasses.asdict(c),
        "wrote": wrote,
    }


def cmd_search(args: argparse.Namespace) -> int:
    """Optuna search over all of a module's parameters and N."""
    options.refuse_idle_scale(args)
    check_store(args.store or _store_default())
    dataset = _dataset(args)
    settings = _settings(args, dataset)
    (method,) = select_methods(dataset.signatures, methods=[args.method])
    try:
        low, high = (int(v) for v in args.n_range.split(":"))
    except ValueError:
        raise InputError(f"--n-range {args.n_range!r} must be LOW:HIGH") from None

    if not 1 <= low <= high <= MAX_N:
        raise InputError(f"--n-range {args.n_range!r} must satisfy 1 <= LOW <= HIGH <= {MAX_N}")
    size = dataset.train_size(args.train_stride)
    if size and high >= size:
        high = max(low, size - 1)
        print(
            f"lostmetric search: note: N range capped at {high}: N at or above the {size} "
            "training signatures",
            file=sys.stderr,
        )
    folder = Path(args.out) if args.out else _store_default().parent
    storage = args.storage or f"sqlite:///{folder / 'optuna.sqlite'}"
    check_storage(storage)
    with _cluster(args) as cluster, ResultStore(args.store or _store_default()) as store:
        outcome = run_search(
            dataset,
            method,
            store,
            settings=settings,
            n_trials=args.trials,
            sampler=args.sampler,
            objectives=args.objectives,
            n_range=(low, high),
            storage=storage,
            study_name=args.study_name,
            seed=args.sampler_seed,
            batch=args.batch,
            scheduler=cluster,
            n_jobs=args.jobs,
            progress=options.show_progress(args),
        )
    wrote = []
    if args.out:
        wrote.append(str(Path(args.out) / "search.json"))
        write_text(wrote[0], json.dumps(outcome.summary(), indent=2) + "\n")
    if args.json:
        print_json(finite({**outcome.summary(), "wrote": wrote}))
        return 0
    print(
        f"study {outcome.study_name!r} in {storage}: {outcome.n_trials} trials "
        f"({outcome.new_trials} new, {outcome.failed_trials} failed)"
    )
    for t in outcome.best:
        print(f"  RMSE={t['rmse']:.4f} classes={t['n_classes']} N={t['n']} params={t['params']}")
    return 0


RESULT_SUFFIXES = {".csv": "csv", ".md": "markdown", ".tex": "latex", ".json": "json"}
"""The format of ``results -o FILE`` by FILE's suffix, when --format is not given."""


def _is_sqlite(path: Path) -> bool:
    """Whether ``path`` is a regular file that starts as an SQLite database does."""
    if not path.is_file():
        return False
    try:
        with open(path, "rb") as fh:
            return fh.read(16) == b"SQLite format 3\x00"
    except OSError:
        return False


def _nothing_matches(store: ResultStore, filters: dict[str, str | None]) -> None:
    """Warn that no stored row matches ``filters``, naming the values the store holds."""
    given = [k for k, v in filters.items() if v is not None]
    asked = " ".join(f"--{k} {filters[k]}" for k in given)
    held = (
        "; ".join(f"its {k}s: {', '.join(store.names(k))}" for k in given)
        if len(store)
        else "it holds none"
    )
    warnings.warn(f"no result in {store.path} matches {asked} ({held})", InputWarning, stacklevel=2)


def cmd_results(args: argparse.Namespace) -> int:
    """List stored results, or export them as CSV, Markdown or LaTeX."""
    path = args.store or _store_default()
    if args.out is not None and Path(args.out).resolve() == Path(path).resolve():
        raise InputError("-o names the results database itself; choose another file", path)
    if args.out is not None and _is_sqlite(Path(args.out)):
        raise InputError(
            "is an SQLite database; -o writes an export (.csv, .md, .tex, .json) and will not "
            "replace it",
            args.out,
        )
    columns = export_columns(args.columns)
    filters = {"dataset": args.dataset, "signature": args.signature, "module": args.module}
    with ResultStore(path, readonly=True) as store:
        rows = store.query(**filters)
        if not rows and any(v is not None for v in filters.values()):
            _nothing_matches(store, filters)
    if args.json and not args.out:
        print_json(finite([export_row(r, columns) for r in rows]))
        return 0
    fmt = args.format or (RESULT_SUFFIXES.get(Path(args.out).suffix.lower()) if args.out else None)
    if fmt == "json":
        text = json.dumps(finite([export_row(r, columns) for r in rows]), indent=2) + "\n"
    else:
        text = export_rows(rows, fmt or "markdown", columns)
    if args.out:
        write_text(args.out, text)
        if args.json:
            print_json({"wrote": [str(args.out)], "results": len(rows)})
        else:
            print(f"wrote {counted(len(rows), 'result')} to {args.out}")
    else:
        sys.stdout.write(text)
    return 0


def cmd_compare(args: argparse.Namespace) -> int:
    """Kendall's tau between the Table 2 rankings of several ``bench --out`` folders."""
    if len(args.folders) < 2:
        raise InputError("give at least two bench --out folders to compare")
    rankings, pairs = compare_runs(args.folders, parse_aliases(args.alias))
    rows = [
        {
            "a": p["a"],
            "b": p["b"],
            "methods": p["methods"],
            "tau": "" if p["tau"] is None else round(p["tau"], 3),
            "p_value": "" if p["p_value"] is None else float(f"{p['p_value']:.3g}"),
            "best_a": p.get("best_a", ""),
            "best_b": p.get("best_b", ""),
            "moved_most": ", ".join(
                f"{m['method']} {m['rank_a']}->{m['rank_b']}" for m in p["moved"]
            ),
        }
        for p in pairs
    ]
    columns = ("a", "b", "methods", "tau", "p_value", "best_a", "best_b", "moved_most")
    if args.out:  # the files first: a reader that closes stdout early must not cost them
        from lostmetric.report.compare import plot_rankings
        from lostmetric.report.html import save_png_svg

        out = Path(args.out)
        names = ("compare.csv", "compare.json", "compare.png", "compare.svg")
        for name in names:
            if (out / name).is_dir():
                raise InputError("is a folder; will not replace it with a file", out / name)
        figure = plot_rankings(rankings)
        write_text(out / "compare.csv", format_table(rows, columns, "csv"))
        write_text(out / "compare.json", json.dumps(pairs, indent=2) + "\n")
        save_png_svg(figure, out, "compare")
    if args.json:
        print(json.dumps(pairs, indent=2))
    else:
        sys.stdout.write(format_table(rows, columns, "markdown"))
        if args.out:
            print(f"wrote {', '.join(str(out / n) for n in names)}")
    return 0


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``bench``, ``search`` and ``results`` commands."""
    p = subparsers.add_parser(
        "bench",
        help="the paper's benchmark: class-space search per method, Table 2 and the report",
        description="Search the class space N of every method (signature type x perception "
        "module), write Table 2, every configuration's RMSE and a self-contained report.",
    )
    _add_common(p)
    options.add_out(
        p, options.output_dir, "write table2.csv, curves.csv, report.html and figures/ here", "DIR"
    )
    p.add_argument(
        "--n-grid",
        default="geom:2:400:10",
        help="coarse grid of class counts, e.g. 2,5,10, or geom:LOW:HIGH:COUNT "
        "(default geom:2:400:10)",
    )
    p.add_argument(
        "--no-refine",
        action="store_true",
        help="the plain grid: do not refine each method's minimum to single-class resolution "
        "nor extend the range while the minimum sits at an end",
    )
    p.add_argument(
        "--seeds",
        type=options.count_up_to(options.MAX_SEEDS),
        default=None,
        help="seeds per N for stochastic modules (default 3)",
    )
    p.add_argument("--methods", help="SIGNATURE/MODULE pairs, comma-separated")
    p.add_argument("--modules", help="modules (built-in names, package.module:Class, plug-ins)")
    p.add_argument("--signatures", help="signature types, comma-separated")
    p.add_argument(
        "--params",
        action="append",
        default=[],
        metavar="MODULE=JSON",
        help="fixed parameters of a module, e.g. gcs='{\"lam\": 100}'",
    )
    p.add_argument(
        "--no-report",
        action="store_true",
        help="no report.html and figures: table2.csv, curves.csv, comparison.json and "
        "settings.json only",
    )
    p.set_defaults(func=cmd_bench)

    s = subparsers.add_parser(
        "search",
        help="Optuna search over all of a module's parameters and N (NSGA-II or TPE)",
        description="Beyond the paper: search every parameter of one method's module and N. "
        "The study is stored in SQLite and resumes when rerun with the same name.",
    )
    _add_common(s)
    s.add_argument("--method", required=True, help="SIGNATURE/MODULE, e.g. intensity/kmeans")
    s.add_argument("--trials", type=options.count, default=40, help="total trials in the study")
    s.add_argument("--sampler", choices=["nsga2", "tpe"], default="nsga2")
    s.add_argument(
        "--objectives",
        choices=["rmse", "rmse,classes"],
        default="rmse,classes",
        metavar="{rmse | rmse,classes}",
        help="minimise RMSE only, or RMSE and the number of classes (default rmse,classes)",
    )
    s.add_argument("--n-range", default="2:400", help="range of N, LOW:HIGH")
    s.add_argument("--storage", help="Optuna storage URL (default sqlite in --out or the home)")
    s.add_argument("--study-name", help="study name (default from dataset and method)")
    options.add_seed(s, "sampler", "the Optuna sampler", ("--seed",))
    s.add_argument(
        "--batch",
        type=options.count_up_to(options.MAX_JOBS),
        help="trials asked and evaluated together (default 2, whatever the workers: a seed's "
        "trials depend on it)",
    )
    options.add_out(s, options.output_dir, "write search.json here", "DIR")
    s.set_defaults(func=cmd_search)

    c = subparsers.add_parser(
        "compare",
        help="Kendall's tau between the Table 2 rankings of several bench --out folders",
        description="Beyond the paper: for each pair of benchmark runs, Kendall's tau between "
        "their Table 2 rankings (over the methods both have) and the methods that moved most.",
    )
    c.add_argument("folders", nargs="+", type=Path, metavar="OUT", help="bench --out folders")
    c.add_argument(
        "--alias",
        action="append",
        default=[],
        metavar="SIG=SIG",
        help="treat a signature type as another, e.g. hue-circular=hue",
    )
    options.add_json(c)
    options.add_out(c, options.output_dir, "write compare.csv, .json, .png here", "DIR")
    c.set_defaults(func=cmd_compare)

    r = subparsers.add_parser("results", help="list or export stored benchmark results")
    r.add_argument(
        "--store",
        type=Path,
        metavar="FILE",
        help="results database (default: $LOSTMETRIC_HOME/results.sqlite)",
    )
    r.add_argument(
        "--format",
        choices=["markdown", "csv", "latex", "json"],
        help="export format (default: from the -o file's suffix .csv .md .tex .json, else "
        "markdown)",
    )
    options.add_out(r, options.output_file, "write to a file", "FILE", ("--output",))
    options.add_json(r, "print the results as a JSON list of rows")
    r.add_argument("--dataset", help="only this dataset name")
    r.add_argument("--signature", help="only this signature type")
    r.add_argument("--module", help="only this module")
    r.add_argument(
        "--columns",
        metavar="COL,COL,...",
        help="only these columns, in this order, e.g. signature,module,n,seed,rmse (default all: "
        + ",".join(EXPORT_COLUMNS)
        + ")",
    )
    r.set_defaults(func=cmd_results)
