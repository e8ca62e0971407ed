"""Commands ``signatures`` (compute and store perception signatures) and ``inspect``."""

from __future__ import annotations

import argparse
import json
import sys
import warnings
from pathlib import Path
from typing import Any

from lostmetric.cli import options
from lostmetric.cli.output import wrote
from lostmetric.errors import InputError, InputWarning, counted
from lostmetric.report.inspect_plot import save_inspect_figure
from lostmetric.signatures import SignatureConfig, sign_dataset, sign_run
from lostmetric.sources.detect import open_run, source_kind, source_path, source_sensor
from lostmetric.sources.run import Dataset, Run
from lostmetric.sources.summary import run_warnings, summarise_source

SOURCE_HELP = "carmen:NAME, a Carmen log, a bag, a frame folder, a run or a dataset folder"


_OPTION_OF = {
    "gaussian": "--gaussian",
    "median": "--median",
    "radii": "--radii",
    "panorama": "--panorama",
    "sectors": "--sectors",
    "centre": "--centre",
    "hue_mean": "--hue-mean",
}


def signature_config(args: argparse.Namespace) -> SignatureConfig:
    """The `SignatureConfig` of the sampling options; a refused value names its option."""
    k, sigma = args.gaussian
    if int(k) != k:
        raise InputError(f"--gaussian kernel size must be an integer, got {k}")
    try:
        return SignatureConfig(
            centre=args.centre,
            radii=args.radii,
            sectors=args.sectors,
            gaussian_ksize=int(k),
            gaussian_sigma=sigma,
            median_ksize=args.median,
            hue_mean=args.hue_mean,
            panorama_rows=args.panorama,
        )
    except InputError as exc:
        option = next((o for f, o in _OPTION_OF.items() if exc.what.startswith(f)), None)
        raise InputError(f"argument {option}: {exc.what}" if option else exc.what) from None


def read_options(args: argparse.Namespace) -> dict[str, Any]:
    """Keyword arguments of `open_run` from the source options."""
    pose = getattr(args, "pose", None)
    return {
        "image_topic": args.image_topic,
        "odom_topic": args.odom_topic,
        "poses": args.poses,
        "tolerance": args.tolerance,
        "pose": None if pose == "truth" else pose,
        "max_range": args.max_range,
        "sectors": args.sectors,
        "strict": args.strict_time or None,
    }


def _progress(show: bool = True) -> Any:
    from rich.console import Console
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

    console = Console(stderr=True)
    return Progress(
        TextColumn("{task.description}"),
        BarColumn(),
        MofNCompleteColumn(),
        TimeElapsedColumn(),
        console=console,
        transient=True,
        disable=not (show and console.is_terminal),
    )


def cmd_signatures(args: argparse.Namespace) -> int:
    """Compute a run's (or every run of a dataset's) signatures and write a run directory."""
    cfg = signature_config(args)
    path = source_path(args.run)
    if Path(args.out).resolve() == Path(path).resolve():
        raise InputError("-o names the source itself; write the run to another folder", path)
    kind = source_kind(path)
    if kind == "dataset":
        options.refuse_unused(
            args, options.READER_OPTIONS, f"{path} is a dataset, whose runs are read as they are"
        )
        ds = Dataset.load(path, frames=True)
        try:
            signed = sign_dataset(ds, cfg, args.max_range, frames=args.frames)
        except InputError as exc:
            raise InputError(exc.what, path, exc.where) from None
        signed.save(args.out)
        text = f": dataset of {counted(len(ds.runs), 'run')}"
        wrote(args, args.out, text=text, runs=len(ds.runs))
        return 0
    options.refuse_unused_source_options(args, kind, source_sensor(path), str(path))
    with _progress(not args.no_progress) as bar:
        reading = bar.add_task("reading", total=None)
        opts = read_options(args)
        opts["progress"] = lambda: bar.advance(reading)
        run = open_run(path, **opts)
        bar.update(reading, total=len(run), completed=len(run))
        task = bar.add_task("signatures", total=len(run))
        out = sign_run(
            run, cfg, args.max_range, progress=lambda k: bar.advance(task, k), source=str(path)
        )
        if not args.frames:
            out.frames = None
        out.save(args.out)
    _warn(out)
    types = sorted(out.signatures)
    wrote(
        args,
        args.out,
        text=f": {len(out)} frames, signature types {', '.join(types)}",
        frames=len(out),
        signature_types=types,
    )
    return 0


def _warn(run: Run) -> None:
    for w in run_warnings(run):
        warnings.warn(f"{run.name}: {w}", InputWarning, stacklevel=2)


def cmd_inspect(args: argparse.Namespace) -> int:
    """Print what a source holds."""
    path = args.run
    kind = source_kind(path)
    if kind != "dataset":
        options.refuse_unused_readers(args, kind, str(path))
    drawn = "the figure draws the annulus and its sectors; the filters and hue are not drawn"
    options.refuse_unused(args, ("gaussian", "median", "hue_mean"), drawn)
    if args.out is None:
        options.refuse_unused(args, ("centre", "radii", "panorama", "sectors"), "no -o figure")
    info, run = summarise_source(path, **read_options(args))
    if args.out is not None:
        if info["kind"] == "dataset":
            names = [r["name"] for r in info["runs"]]
            raise InputError(
                f"-o draws one run, and the dataset holds {counted(len(names), 'run')}: name "
                f"one of its run folders ({Path(path) / names[0]}, ...)",
                path,
            )
        if run is None:
            raise InputError("no run could be read (name --image-topic and --odom-topic)", path)
        save_inspect_figure(run, args.out, signature_config(args))
    if args.json:
        print(json.dumps(info))
        return 0
    out = sys.stdout
    print(f"{path}: {info['kind']}", file=out)
    if info["kind"] == "dataset":
        print(f"  name: {info['name']} ({info['run_kind']})", file=out)
        for r in info["runs"]:
            print(
                f"  {r['part']:5s} {r['name']}: {r['frames']} frames, {r['duration_s']:.1f} s, "
                f"{r['path_length_m']:.1f} m",
                file=out,
            )
        print(f"  signature types: {', '.join(info['signature_types']) or 'none'}", file=out)
    if run is not None:
        print(f"  frames: {info['frames']}", file=out)
        print(f"  duration: {info['duration_s']:.3f} s", file=out)
        print(f"  path length: {info['path_length_m']:.3f} m", file=out)
        if info["time_source"]:
            print(
                f"  clock: {info['time_source']} ({info['time_repairs']} timestamps repaired)",
                file=out,
            )
        if len(run):
            lo, hi = run.odom[:, :2].min(axis=0), run.odom[:, :2].max(axis=0)
            print(
                f"  poses: x {lo[0]:.3f}..{hi[0]:.3f} m, y {lo[1]:.3f}..{hi[1]:.3f} m"
                f"{', with ground truth' if run.truth is not None else ''}",
                file=out,
            )
        if run.frames is not None and len(run.frames):
            print(f"  frame size: {run.frames.shape[2]}x{run.frames.shape[1]}", file=out)
        if run.scans is not None:
            print(f"  beams per scan: {run.scans.shape[1]}", file=out)
        print(f"  signature types: {', '.join(info['signature_types']) or 'none'}", file=out)
    for w in info["warnings"]:
        print(f"  warning: {w}", file=out)
    if info["topics"]:
        print("  topics:", file=out)
        for t in info["topics"]:
            print(f"    {t['topic']}  {t['type']}  ({counted(t['count'], 'message')})", file=out)
        if run is None:
            print("  name --image-topic and --odom-topic to read a run", file=out)
    if args.out is not None:
        print(f"  wrote {args.out}", file=out)
    return 0


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``signatures`` and ``inspect`` commands."""
    p = subparsers.add_parser(
        "signatures",
        help="compute perception signatures of a run, bag, frame folder or Carmen log",
        description="Compute perception signatures (paper section 5) and write a run directory "
        "whose signatures.npz holds one float32 (frames, sectors) array per type.",
    )
    p.add_argument("run", help=SOURCE_HELP)
    options.add_out(
        p, options.output_dir, "run directory to write", "DIR", ("--output",), required=True
    )
    p.add_argument("--frames", action="store_true", help="also store the frames (PNG)")
    options.add_json(p, 'print {"wrote": [DIR], "frames", "signature_types"} as JSON')
    options.add_no_progress(p)
    options.add_annulus_options(p)
    options.add_source_options(p)
    p.set_defaults(func=cmd_signatures)

    q = subparsers.add_parser(
        "inspect",
        help="show frames, duration, path length, poses, topics and signature types",
        description="Show what a run directory, frame folder, bag or Carmen log holds.",
    )
    q.add_argument("run", help=SOURCE_HELP)
    options.add_json(
        q,
        'print {"kind", "frames", "duration_s", "path_length_m", "signature_types", '
        '"topics", "time_source", "time_repairs", "dropped_frames", "warnings"}',
    )
    options.add_out(
        q,
        options.png_file,
        "write a PNG of the path and a sample frame with the annulus",
        "PNG",
        ("--output",),
    )
    options.add_annulus_options(q)
    options.add_source_options(q)
    q.set_defaults(func=cmd_inspect)
