"""Command ``dataset``: a benchmark dataset (version-1 format) from one or more recordings."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from lostmetric.benchmark.datasets import build_dataset, describe, recorded_sensor
from lostmetric.cli import options
from lostmetric.cli.bench_cmds import split_options
from lostmetric.cli.output import print_json
from lostmetric.cli.source_cmds import SOURCE_HELP
from lostmetric.errors import InputError
from lostmetric.sources.detect import source_kind


def cmd_dataset(args: argparse.Namespace) -> int:
    """Read the recordings, compute their signatures, split or group them, write the dataset."""
    if args.source and (args.train or args.test):
        raise InputError("give one RECORDING to split, or --train A ... --test B ..., not both")
    if args.source:
        train, test = [args.source], []
    elif args.train and args.test:
        train, test = args.train, args.test
    else:
        raise InputError("give one RECORDING to split, or both --train and --test")
    if test:
        options.refuse_unused(
            args, options.SPLIT_OPTIONS, "--train and --test recordings are used as they are"
        )
    for source in [*train, *test]:
        kind = source_kind(source)
        if kind == "dataset":
            raise InputError("is a dataset already, not a recording", source)
        options.refuse_unused_source_options(args, kind, recorded_sensor(source), str(source))
    out = build_dataset(
        train,
        test,
        out=args.out,
        name=args.name,
        split=split_options(args),
    )
    ds = describe(out)
    for w in ds.warnings:
        print(f"lostmetric dataset: warning: {w}", file=sys.stderr)
    if args.json:
        print_json(
            {
                "wrote": [str(out)],
                "name": ds.name,
                "train_frames": ds.train_size(),
                "signature_types": list(ds.signatures),
                "warnings": list(ds.warnings),
            }
        )
        return 0
    print(
        f"wrote {out}: dataset {ds.name!r}, {ds.train_size()} training frames, "
        f"signature types {', '.join(ds.signatures)}"
    )
    return 0


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``dataset`` command."""
    p = subparsers.add_parser(
        "dataset",
        help="make a benchmark dataset from your own recording(s)",
        description="Make a version-1 dataset for `lostmetric bench`: split one recording into "
        "a training run and --test-runs test runs (by path length by default), or take "
        "--train and --test recordings as they are. Signatures are computed as by "
        "`lostmetric signatures`.",
    )
    p.add_argument("source", nargs="?", help=f"one recording to split: {SOURCE_HELP}")
    p.add_argument("--train", nargs="+", metavar="SOURCE", help="training recordings")
    p.add_argument("--test", nargs="+", metavar="SOURCE", help="test recordings, one run each")
    options.add_out(p, Path, "dataset folder to write", "DIR", required=True)
    options.add_json(
        p, 'print {"wrote": [DIR], "name", "train_frames", "signature_types", "warnings"}'
    )
    p.add_argument(
        "--name",
        type=options.plain_name,
        help="dataset name (default: the first recording's file name)",
    )
    g = p.add_argument_group("splitting a single recording")
    options.add_split_options(g)
    options.add_annulus_options(p)
    options.add_align_option(p)
    options.add_source_options(p)
    p.set_defaults(func=cmd_dataset)
