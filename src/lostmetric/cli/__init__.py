"""The ``lostmetric`` command line: a thin layer over the library.

Each command lives in a module of this package that defines ``register(subparsers)``;
``register`` adds a parser whose ``func(args) -> int`` does the work. Options are checked where
they are parsed, with the validators of :mod:`lostmetric.cli.options`.

Every expected failure (bad input, an unusable path, a refused option, running out of memory, a
worker process that dies) prints one line ``lostmetric CMD: error: PATH: WHERE: WHAT`` and exits
2; Ctrl-C exits 130 and SIGTERM 143, each
with a short message, after stopping local workers (also when a clean-up fails while the signal
unwinds). Only a genuine bug prints a traceback.
"""

from __future__ import annotations

import argparse
import concurrent.futures
import importlib
import re
import signal
import sys
import traceback
import warnings
from typing import Any

from lostmetric import __version__
from lostmetric.errors import InputError

EXIT_INPUT = 2
EXIT_INTERRUPT = 130
EXIT_TERMINATED = 128 + signal.SIGTERM
EXIT_BROKEN_PIPE = 128 + signal.SIGPIPE
BUG_REPORT = "this is a bug in lostmetric; please report it with the command line and the traceback"
OUT_OF_MEMORY = (
    "out of memory; fewer parallel jobs (--jobs of bench and search) need less, and so does a "
    "map with fewer areas per class (docs/errors.md, 'Memory')"
)
WORKER_DIED = (
    "a worker process died ({what}); the system may have run out of memory: fewer parallel "
    "jobs (--jobs) need less (docs/errors.md, 'Memory')"
)

COMMAND_MODULES = [
    "lostmetric.cli.metric_cmds",
    "lostmetric.cli.source_cmds",
    "lostmetric.cli.sim_cmds",
    "lostmetric.cli.bench_cmds",
    "lostmetric.cli.dataset_cmds",
]


class Parser(argparse.ArgumentParser):
    """An argument parser whose errors are one line: ``PROG: error: MESSAGE`` and exit 2."""

    def error(self, message: str) -> None:  # type: ignore[override]
        """Print ``message`` on one line and exit with status 2."""
        message = " ".join(message.split())
        self.exit(EXIT_INPUT, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


class Terminated(BaseException):
    """Raised in the main thread by SIGTERM, so that it unwinds like Ctrl-C."""


def _on_sigterm(signum: int, frame: Any) -> None:
    raise Terminated()


def os_error_text(exc: OSError) -> str:
    """``PATH: WHAT`` of an operating-system error (the path when it names one)."""
    what = exc.strerror or str(exc) or type(exc).__name__
    names = [str(n) for n in (exc.filename, exc.filename2) if n is not None]
    return ": ".join([names[0], what] if names else [what])


def stop_workers() -> None:
    """Stop the local worker processes that joblib's loky keeps for reuse, if any were started."""
    loky = sys.modules.get("joblib.externals.loky.reusable_executor")
    executor = getattr(loky, "_executor", None) if loky is not None else None
    if executor is not None:
        try:
            executor.shutdown(wait=False, kill_workers=True)
        except Exception:  # already broken or shut down: nothing left to stop
            pass


def build_parser() -> argparse.ArgumentParser:
    parser = Parser(
        prog="lostmetric",
        description="The Lost Metric benchmark for autonomous mobile robot maps.",
    )
    parser.add_argument("--version", action="version", version=f"lostmetric {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    for name in COMMAND_MODULES:
        importlib.import_module(name).register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Run the command line; return the exit status."""
    try:  # building the parser imports every command's libraries: a second or two
        parser = build_parser()
        args, extra = parser.parse_known_args(argv)
    except SystemExit as exc:
        return exc.code if isinstance(exc.code, int) else EXIT_INPUT
    except KeyboardInterrupt:
        print("lostmetric: interrupted", file=sys.stderr)
        return EXIT_INTERRUPT
    prog = f"lostmetric {args.command}"
    args.given, args.flags = _given(argv, args.command)
    if extra:
        shown = " ".join(extra)[:200]
        print(
            f"{prog}: error: unrecognized arguments: {shown} (see {prog} --help)", file=sys.stderr
        )
        return EXIT_INPUT

    def one_line_warning(
        message: Warning | str,
        category: type[Warning],
        filename: str,
        lineno: int,
        file: Any = None,
        line: str | None = None,
    ) -> None:
        print(f"{prog}: warning: {' '.join(str(message).split())}", file=sys.stderr)

    previous = None
    try:
        previous = signal.signal(signal.SIGTERM, _on_sigterm)
    except ValueError:  # not the main thread (an embedding application): leave SIGTERM alone
        pass
    try:
        with warnings.catch_warnings():
            warnings.showwarning = one_line_warning
            return _run(prog, args)
    finally:
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)


def _given(argv: list[str] | None, command: str) -> tuple[frozenset[str], dict[str, str]]:
    """The options (destinations) given on the command line, and each destination's flag.

    Parses ``argv`` again with every default suppressed, so that a command can tell an option
    given with its default value from one not given (`lostmetric.cli.options.refuse_unused`).
    """
    parser = build_parser()
    flags: dict[str, str] = {}
    subparsers = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    for name, sub in subparsers.choices.items():
        for action in sub._actions:
            action.default = argparse.SUPPRESS
            if action.option_strings and name == command:
                flags[action.dest] = max(action.option_strings, key=len)
    try:
        found, _ = parser.parse_known_args(argv)
    except (SystemExit, Exception):  # parsed once already; a custom action that needs its
        return frozenset(), flags  # default would fail here: then no option counts as given
    return frozenset(vars(found)) - {"command", "func"}, flags


def _quiet_stdout() -> None:
    """Point stdout at the null device, so that Python's final flush of a closed pipe is
    silent (the standard library's advice for SIGPIPE)."""
    import os

    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    except (OSError, ValueError, AttributeError):  # stdout replaced (pytest) or gone
        pass


def _worker_exit(exc: BaseException) -> str:
    """What a dead-worker error says of the worker: loky's exit codes, else its type."""
    try:
        text = " ".join(str(exc).split())
    except Exception:  # an exception whose message cannot be made
        text = ""
    found = re.search(r"exit codes of the workers are (\{[^}]*\})", text)
    return f"exit codes {found.group(1)}" if found else type(exc).__name__


def _run(prog: str, args: argparse.Namespace) -> int:
    try:
        return int(args.func(args) or 0)
    except KeyboardInterrupt:
        return _stopped(prog, "interrupted", EXIT_INTERRUPT)
    except Terminated:
        return _stopped(prog, "terminated", EXIT_TERMINATED)
    except Exception as exc:
        return _failed(prog, exc)


def _stopped(prog: str, what: str, code: int) -> int:
    stop_workers()
    print(f"{prog}: {what}", file=sys.stderr)
    return code


def _signal_behind(exc: BaseException) -> tuple[str, int] | None:
    """``(message, exit code)`` when ``exc`` was raised while Ctrl-C or SIGTERM unwound the
    command (an error of a clean-up, such as joblib stopping its workers), else None."""
    seen: set[int] = set()
    cause: BaseException | None = exc
    while cause is not None and id(cause) not in seen:
        seen.add(id(cause))
        if isinstance(cause, KeyboardInterrupt):
            return "interrupted", EXIT_INTERRUPT
        if isinstance(cause, Terminated):
            return "terminated", EXIT_TERMINATED
        cause = cause.__context__
    return None


def _failed(prog: str, exc: Exception) -> int:
    signalled = _signal_behind(exc)
    if signalled is not None:
        return _stopped(prog, *signalled)
    if isinstance(exc, InputError):
        print(f"{prog}: error: {' '.join(str(exc).split())}", file=sys.stderr)
        return EXIT_INPUT
    if isinstance(exc, BrokenPipeError):  # stdout closed early (| head): as if by SIGPIPE
        _quiet_stdout()
        return EXIT_BROKEN_PIPE
    if isinstance(exc, OSError):
        print(f"{prog}: error: {' '.join(os_error_text(exc).split())}", file=sys.stderr)
        return EXIT_INPUT
    if isinstance(exc, MemoryError):
        stop_workers()
        print(f"{prog}: error: {OUT_OF_MEMORY}", file=sys.stderr)
        return EXIT_INPUT
    distributed = sys.modules.get("distributed")
    killed = distributed is not None and isinstance(exc, distributed.KilledWorker)
    if isinstance(exc, concurrent.futures.BrokenExecutor) or killed:
        stop_workers()
        print(f"{prog}: error: {WORKER_DIED.format(what=_worker_exit(exc))}", file=sys.stderr)
        return EXIT_INPUT
    traceback.print_exception(exc)
    print(f"{prog}: {BUG_REPORT}", file=sys.stderr)
    return 1


if __name__ == "__main__":
    sys.exit(main())
