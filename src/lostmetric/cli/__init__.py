"""The ``lostmetric`` command line: a thin layer over the library.

Each command lives in a module of this package that defines ``register(subparsers)``;
``register`` adds a parser whose ``func(args) -> int`` does the work.
"""

from __future__ import annotations

import argparse
import importlib
import sys

from lostmetric.errors import InputError

COMMAND_MODULES = [
    "lostmetric.cli.metric_cmds",
    "lostmetric.cli.source_cmds",
    "lostmetric.cli.sim_cmds",
    "lostmetric.cli.bench_cmds",
    "lostmetric.cli.dataset_cmds",
]


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="lostmetric",
        description="The Lost Metric benchmark for autonomous mobile robot maps.",
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    for name in COMMAND_MODULES:
        try:
            module = importlib.import_module(name)
        except ModuleNotFoundError as exc:
            if exc.name == name:
                continue
            raise
        module.register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except InputError as exc:
        print(f"lostmetric {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except BrokenPipeError:
        sys.stderr.close()
        return 0
    except KeyboardInterrupt:
        print(f"lostmetric {args.command}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
