"""Shared option validators of the command line: argparse ``type=`` functions.

Each validator turns the option's text into a value or raises ``argparse.ArgumentTypeError``,
which the parser prints on one line (``lostmetric CMD: error: argument --X: WHAT``) with exit
status 2, before any computation starts. Path validators only look at the file system; they
never create anything.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import os
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

from lostmetric.benchmark.config import MAP_SCALES, SPACING_RADII
from lostmetric.criteria import LostCriteria
from lostmetric.errors import InputError, plain_number_text
from lostmetric.localisation import MAX_BUDGET, MAX_STATES
from lostmetric.signatures import MAX_RANGE_LIMITS
from lostmetric.sources.run import check_name

MAX_SEED = 2**32 - 1
"""Largest seed: every RNG we pass seeds to (NumPy, scikit-learn, Optuna) accepts ``< 2**32``."""

FIGURE_SUFFIXES = (".png", ".svg", ".pdf")
"""Figure formats matplotlib writes for us; the file name's suffix picks one."""

MODE_HELP = (
    "explore: the localising walk with the fewest steps, then the best area score (default); "
    "explore-best: the localising walk with the highest f_lost; recorded: follow the robot's "
    "own path"
)


def _int(text: str) -> int:
    try:
        if not plain_number_text(text):
            raise ValueError(text)
        return int(text)
    except ValueError:
        shown = text if len(text) <= 40 else text[:37] + "..."
        raise argparse.ArgumentTypeError(f"not an integer: {shown!r}") from None


def number(text: str) -> float:
    """A finite float."""
    try:
        if not plain_number_text(text):
            raise ValueError(text)
        value = float(text)
    except ValueError:
        shown = text if len(text) <= 40 else text[:37] + "..."
        raise argparse.ArgumentTypeError(f"not a number: {shown!r}") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"not a finite number: {text!r}")
    return value


def seed(text: str) -> int:
    """A seed: an integer in [0, 2**32 - 1]."""
    value = _int(text)
    if not 0 <= value <= MAX_SEED:
        raise argparse.ArgumentTypeError(f"a seed must be in [0, {MAX_SEED}], got {value}")
    return value


def count(text: str) -> int:
    """An integer >= 1 (workers, trials, runs, steps, sectors...)."""
    value = _int(text)
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be an integer >= 1, got {value}")
    return value


def count_up_to(limit: int):
    """An integer in [1, ``limit``]: for counts that size memory or processes."""

    def parse(text: str) -> int:
        value = count(text)
        if value > limit:
            raise argparse.ArgumentTypeError(f"must be at most {limit}, got {value}")
        return value

    parse.__name__ = f"count_up_to_{limit}"
    return parse


def positive_up_to(limit: float):
    """A finite number in (0, ``limit``]."""

    def parse(text: str) -> float:
        value = positive(text)
        if value > limit:
            raise argparse.ArgumentTypeError(f"must be at most {limit:g}, got {value:g}")
        return value

    parse.__name__ = f"positive_up_to_{limit:g}"
    return parse


MAX_JOBS = 1024
"""Local worker processes at most."""

MAX_SEEDS = 1000
"""Seeds per N at most (the paper uses one run per N; we default to three)."""

MAX_ARMS = 100_000
"""Starmaze arms at most."""

MAX_DEMO_LOCATIONS = 1_000_000
"""Locations of the demo wander at most (it is drawn in a Python loop)."""

MAX_SECTORS = 65_536
"""Sectors per signature at most (the paper uses 128)."""

MAX_RUNS = 1000
"""Simulated test runs at most."""

MAX_MINUTES = 1440.0
"""Simulated wander length at most: one day (the paper's training wander is 60 min)."""


def count_or_zero(text: str) -> int:
    """An integer >= 0 (0 switches a feature off)."""
    value = _int(text)
    if value < 0:
        raise argparse.ArgumentTypeError(f"must be an integer >= 0, got {value}")
    return value


def open_fraction(text: str) -> float:
    """A fraction in (0, 1): a share that must leave something on both sides."""
    value = number(text)
    if not 0 < value < 1:
        raise argparse.ArgumentTypeError(f"must be a fraction in (0, 1), got {value:g}")
    return value


def max_range(text: str) -> float:
    """A laser's maximum range in metres, within `MAX_RANGE_LIMITS`."""
    value = positive(text)
    lo, hi = MAX_RANGE_LIMITS
    if not lo <= value <= hi:
        raise argparse.ArgumentTypeError(f"must be from {lo:g} to {hi:g} metres, got {value:g}")
    return value


def fraction(text: str) -> float:
    """A fraction in (0, 1]."""
    value = number(text)
    if not 0 < value <= 1:
        raise argparse.ArgumentTypeError(f"must be a fraction in (0, 1], got {value:g}")
    return value


def theta(text: str) -> float:
    """The step tolerance theta of the Lost Criteria, in [0, 1] (paper: 0 gives none)."""
    value = number(text)
    if not 0 <= value <= 1:
        raise argparse.ArgumentTypeError(f"theta must be in [0, 1], got {value:g}")
    return value


def positive(text: str) -> float:
    """A finite number > 0: a length in metres, an area in m², a time in seconds or minutes."""
    value = number(text)
    if value <= 0:
        raise argparse.ArgumentTypeError(f"must be a finite number > 0, got {value:g}")
    return value


def non_negative(text: str) -> float:
    """A finite number >= 0."""
    value = number(text)
    if value < 0:
        raise argparse.ArgumentTypeError(f"must be a finite number >= 0, got {value:g}")
    return value


CRITERIA_HINT = "a dataset or path after --criteria needs -- before it, or goes before --criteria"
"""Told when a ``--criteria`` value is no ``NAME=VALUE`` (``nargs="+"`` took a positional)."""


def criterion(text: str) -> str:
    """``NAME=VALUE`` of a Lost Criteria override: a known name and a value it accepts."""
    if "=" not in text:
        raise argparse.ArgumentTypeError(
            f"criteria override {text!r} is not of the form NAME=VALUE ({CRITERIA_HINT})"
        )
    try:
        LostCriteria().with_overrides([text])
    except InputError as exc:
        if "must not exceed" not in exc.what:  # t_w > t_lambda may be fixed by a later override
            raise argparse.ArgumentTypeError(exc.what) from None
    return text


def looks_like_criterion(text: str) -> bool:
    """Whether ``text`` reads as a ``NAME=VALUE`` Lost Criteria override, not as a path."""
    name, sep, _ = text.partition("=")
    known = {f.name for f in dataclasses.fields(LostCriteria)} | set(LostCriteria.ALIASES)
    return bool(sep) and name.strip() in known and not Path(text).exists()


def not_a_criterion(text: str) -> str:
    """A dataset name or path that is not a misplaced ``NAME=VALUE`` criteria override."""
    if looks_like_criterion(text):
        raise argparse.ArgumentTypeError(
            f"{text!r} is a Lost Criteria override, not a dataset or path; write --criteria {text}"
        )
    return text


def pair(kind, check=None):
    """Two values ``A,B`` converted by ``kind`` and each checked by ``check`` (a validator)."""

    def parse(text: str) -> tuple:
        parts = text.split(",")
        if len(parts) != 2:
            raise argparse.ArgumentTypeError(f"expected two numbers A,B, got {text!r}")
        values = []
        for part in parts:
            try:
                value = kind(part)
            except (ValueError, OverflowError):
                raise argparse.ArgumentTypeError(
                    f"expected two numbers A,B, got {text!r}"
                ) from None
            if isinstance(value, float) and not math.isfinite(value):
                raise argparse.ArgumentTypeError(f"expected two finite numbers, got {text!r}")
            values.append(check(part) if check is not None else value)
        return tuple(values)

    return parse


def _nearest_existing(path: Path) -> Path:
    path = Path(os.path.abspath(path))
    while not path.exists() and path != path.parent:
        path = path.parent
    return path


def _path_check(check: Callable[[str], Path]) -> Callable[[str], Path]:
    """``check`` with the file system's own refusals (a name too long, a loop) as option errors."""

    def parse(text: str) -> Path:
        try:
            return check(text)
        except OSError as exc:
            shown = text if len(text) <= 60 else text[:57] + "..."
            raise argparse.ArgumentTypeError(f"{shown}: {exc.strerror or exc}") from None

    parse.__name__ = check.__name__
    parse.__doc__ = check.__doc__
    return parse


def _writable_parent(path: Path) -> None:
    parent = Path(os.path.abspath(path)).parent
    base = _nearest_existing(parent)
    if not base.is_dir():
        raise argparse.ArgumentTypeError(f"{path}: {base} is not a folder")
    if not os.access(base, os.W_OK | os.X_OK):
        raise argparse.ArgumentTypeError(f"{path}: folder {base} is not writable")


@_path_check
def output_file(text: str) -> Path:
    """A file to write: not a folder, inside a folder that exists or can be made, writable."""
    if not text:
        raise argparse.ArgumentTypeError("empty file name")
    path = Path(text)
    if path.is_dir():
        raise argparse.ArgumentTypeError(f"{path}: is a folder, expected a file name")
    if path.exists() and not os.access(path, os.W_OK):
        raise argparse.ArgumentTypeError(f"{path}: file is not writable")
    _writable_parent(path)
    return path


@_path_check
def output_path(text: str) -> Path:
    """A file or folder to write, checked as one later: its nearest folder must be writable."""
    if not text:
        raise argparse.ArgumentTypeError("empty path")
    path = Path(text)
    if not path.exists():
        _writable_parent(path)
    return path


@_path_check
def output_dir(text: str) -> Path:
    """A folder to write into: an existing writable folder, or one that can be made."""
    if not text:
        raise argparse.ArgumentTypeError("empty folder name")
    path = Path(text)
    if path.exists():
        if not path.is_dir():
            raise argparse.ArgumentTypeError(f"{path}: exists and is not a folder")
        if not os.access(path, os.W_OK | os.X_OK):
            raise argparse.ArgumentTypeError(f"{path}: folder is not writable")
        return path
    _writable_parent(path)
    return path


@_path_check
def input_file(text: str) -> Path:
    """An existing regular file to read."""
    path = Path(text)
    if not path.is_file():
        what = "is a folder" if path.is_dir() else "no such file"
        raise argparse.ArgumentTypeError(f"{path}: {what}")
    return path


def _with_suffix(text: str, suffixes: tuple[str, ...], noun: str = "figure") -> Path:
    suffix = os.path.splitext(text)[1].lower()
    if suffix not in suffixes:
        raise argparse.ArgumentTypeError(
            f"{text}: unsupported {noun} type {suffix or '(none)'}; use {', '.join(suffixes)}"
        )
    return output_file(text)


def figure_file(text: str) -> Path:
    """A figure to write, named ``.png``, ``.svg`` or ``.pdf``."""
    return _with_suffix(text, FIGURE_SUFFIXES)


def png_file(text: str) -> Path:
    """A PNG image to write."""
    return _with_suffix(text, (".png",))


def plain_name(text: str) -> str:
    """A dataset or run name: a plain folder name (no separator, not ``.`` or ``..``)."""
    try:
        return check_name(text)
    except InputError as exc:
        raise argparse.ArgumentTypeError(exc.what.replace("a run name", "a name")) from None


# Shared option definitions: every command spells these options the same way.

CRITERIA_NAMES = "omega, lambda, t_w, t_lambda, theta, t_theta"


def lost_criteria(overrides: list[str], base: LostCriteria | None = None) -> LostCriteria:
    """``base`` (default: the paper's) with the ``--criteria`` overrides; errors name the option."""
    try:
        return (base or LostCriteria()).with_overrides(overrides)
    except InputError as exc:
        raise InputError(exc.what, where="argument --criteria") from None


def add_criteria(p: Any, help: str | None = None) -> None:
    """``--criteria NAME=VALUE ...`` (alias ``--criterion``): Lost Criteria overrides.

    Takes one or more values, and may be repeated; the values land in ``args.criteria`` (a list
    of str). A positional after it needs ``--`` before it (see `CRITERIA_HINT`).
    """
    p.add_argument(
        "--criteria",
        "--criterion",
        nargs="+",
        action="extend",
        type=criterion,
        default=[],
        dest="criteria",
        metavar="NAME=VALUE",
        help=help
        or f"override Lost Criteria ({CRITERIA_NAMES}); one or more, e.g. "
        "--criteria omega=3 lambda=1",
    )


def add_max_states(p: Any) -> None:
    """``--max-states``: the explore search's budget per start."""
    p.add_argument(
        "--max-states",
        type=count_up_to(MAX_BUDGET),
        default=MAX_STATES,
        metavar="N",
        help=f"search budget: states one start's explore search may expand before the start "
        f"counts as lost and is reported as exhausted (default {MAX_STATES})",
    )


def add_map_scale(p: Any, default: str | None, default_text: str) -> None:
    """``--map-scale robot|spacing``: which reading sets the maps' growth radius and area unit
    (`lostmetric.benchmark.config.scaled_map`); ``default_text`` says what ``default`` is."""
    p.add_argument(
        "--map-scale",
        choices=MAP_SCALES,
        default=default,
        help="robot: the Pioneer's area unit and radius; spacing: radius "
        f"{SPACING_RADII:g} median location spacings, area unit pi R^2 (default: {default_text}); "
        "--growth-radius and --robot-area override either",
    )


def add_min_starts(p: Any, default: int, what: str) -> None:
    """``--min-starts N``: the fewest starts over all of ``what``, shared out in proportion to
    their locations (`lostmetric.metric.start_counts`)."""
    p.add_argument(
        "--min-starts",
        type=count_or_zero,
        default=default,
        metavar="N",
        help=f"fewest starts over all {what}; all locations when they hold fewer ({default})",
    )


def add_seed(
    p: Any, name: str, what: str, aliases: tuple[str, ...] = (), default: int | None = 0
) -> None:
    """A seed option ``--NAME-seed`` named by what it seeds, with old spellings as aliases.

    Parameters
    ----------
    p : argparse.ArgumentParser or argument group
        Where to add the option.
    name : str
        ``start``, ``dataset`` or ``sampler``: the option is ``--start-seed`` etc. and its value
        lands in ``args.start_seed`` etc.
    what : str
        What it seeds, for the help text.
    aliases : tuple of str
        Older spellings that keep working, e.g. ``("--seed",)``.
    default : int or None
        The seed when the option is not given.
    """
    shown = "" if default is None else f" (default {default})"
    p.add_argument(
        f"--{name}-seed",
        *aliases,
        type=seed,
        default=default,
        dest=f"{name}_seed",
        metavar="SEED",
        help=f"seed of {what}{shown}",
    )


def add_out(
    p: Any,
    type: Callable[[str], Path],
    help: str,
    metavar: str = "PATH",
    aliases: tuple[str, ...] = (),
    required: bool = False,
) -> None:
    """``-o/--out PATH`` (value in ``args.out``), with older spellings as aliases."""
    p.add_argument(
        "-o",
        "--out",
        *aliases,
        type=type,
        dest="out",
        metavar=metavar,
        required=required,
        help=help,
    )


def add_json(p: Any, help: str = "print the result as JSON on stdout") -> None:
    """``--json``: print machine-readable JSON instead of the readable text."""
    p.add_argument("--json", action="store_true", help=help)


def add_no_progress(p: Any) -> None:
    """``--no-progress``: no progress bar (also none when stderr is not a terminal)."""
    p.add_argument(
        "--no-progress",
        action="store_true",
        help="no progress bar (none either when stderr is not a terminal)",
    )


def show_progress(args: argparse.Namespace) -> bool:
    """Whether to draw progress: not ``--no-progress``, and stderr is a terminal."""
    return not getattr(args, "no_progress", False) and sys.stderr.isatty()


def add_source_options(p: argparse.ArgumentParser, pose: bool = True) -> None:
    """The "reading the source" group: bag topics, pose files, time tolerance, laser range."""
    g = p.add_argument_group("reading the source")
    g.add_argument("--image-topic", help="bag: image topic (default: the only one)")
    g.add_argument("--odom-topic", help="bag: odometry topic (default: the only one)")
    g.add_argument("--poses", type=Path, help="folder: pose file (default poses.csv / TUM)")
    g.add_argument(
        "--tolerance",
        type=positive,
        default=None,
        help="bag, TUM folder: largest frame-to-pose time gap in seconds (0.05)",
    )
    if pose:
        g.add_argument(
            "--pose",
            choices=("corrected", "odometry"),
            default=None,
            help="Carmen log: which FLASER pose is the odometry (corrected)",
        )
    g.add_argument(
        "--max-range",
        type=max_range,
        default=None,
        help="laser: maximum range of the signatures in metres (default 30)",
    )
    g.add_argument(
        "--strict-time",
        action="store_true",
        help="Carmen log: fail on timestamps that do not increase",
    )


def add_annulus_options(p: argparse.ArgumentParser) -> None:
    """The "sampling" group of camera signatures (paper section 5): annulus, filters, hue."""
    g = p.add_argument_group("sampling (paper section 5)")
    g.add_argument(
        "--centre",
        type=pair(float),
        metavar="CX,CY",
        help="annulus centre in pixels (default: frame centre)",
    )
    g.add_argument(
        "--radii",
        type=pair(float, non_negative),
        metavar="R0,R1",
        default=(90.0, 130.0),
        help="annulus radii in pixels (default 90,130)",
    )
    g.add_argument(
        "--sectors",
        type=count_up_to(MAX_SECTORS),
        default=128,
        help="sectors per signature (128)",
    )
    g.add_argument(
        "--panorama",
        type=pair(int, count_or_zero),
        metavar="ROW0,ROW1",
        help="equirectangular panorama: column bands over rows [ROW0, ROW1)",
    )
    g.add_argument(
        "--gaussian",
        type=pair(float, non_negative),
        metavar="K,SIGMA",
        default=(5, 1.0),
        help="Gaussian filter kernel size and sigma in pixels (5,1); K 0 turns it off",
    )
    g.add_argument(
        "--median",
        type=count_or_zero,
        metavar="K",
        default=3,
        help="median filter kernel size (3); 0 turns it off",
    )
    add_hue_mean(g)


def add_hue_mean(p: Any) -> None:
    """``--hue-mean arithmetic|circular``: how the hue type averages a sector."""
    p.add_argument(
        "--hue-mean",
        choices=("arithmetic", "circular"),
        default="arithmetic",
        help="how the hue type averages a sector: arithmetic (the paper's Figure 7, default) "
        "or circular; hue-circular is always written as well",
    )


def add_align_option(g: Any) -> None:
    """``--no-align``: keep a camera recording's signatures as computed."""
    g.add_argument(
        "--no-align",
        dest="align",
        action="store_false",
        help="camera recordings: keep the signatures as computed, not cyclically shifted to the "
        "first training signature of each type (paper section 5, the default)",
    )


def add_split_options(g: Any) -> None:
    """How one recording is split into a training run and test runs."""
    g.add_argument("--split", choices=["length", "time", "index"], default="length")
    g.add_argument("--train-fraction", type=open_fraction, default=0.4, help="training share (0.4)")
    g.add_argument(
        "--test-runs",
        type=count_up_to(MAX_RUNS),
        default=3,
        help="test runs the rest is cut into (3)",
    )


# ------------------------------------------------------------ options that would do nothing
READER_OPTIONS = {
    "image_topic": ("bag",),
    "odom_topic": ("bag",),
    "poses": ("folder",),
    "tolerance": ("bag", "folder"),
    "strict_time": ("carmen",),
    "pose": ("carmen",),
}
"""The reader options, each with the source kinds (`lostmetric.sources.detect.source_kind`)
whose reader takes it. ``pose`` here is the Carmen reader's ``--pose corrected|odometry``."""

CAMERA_SAMPLING = ("centre", "radii", "panorama", "gaussian", "median", "hue_mean", "align")
"""The options that make camera signatures from frames (``--no-align`` is ``align``)."""

LASER_SAMPLING = ("max_range",)
"""The options that make laser signatures from scans."""

SPLIT_OPTIONS = ("split", "train_fraction", "test_runs")
"""The options that split one recording into a training run and test runs."""


def refuse_unused(args: argparse.Namespace, dests: Any, why: str) -> None:
    """Refuse the options among ``dests`` that were given on the command line: they would have
    no effect, ``why`` says why. Options left at their defaults are not given."""
    given: frozenset[str] = getattr(args, "given", frozenset())
    flags = getattr(args, "flags", {})
    hit = [flags.get(d, "--" + d.replace("_", "-")) for d in dests if d in given]
    if hit:
        verb = "has" if len(hit) == 1 else "have"
        raise InputError(f"{', '.join(hit)} {verb} no effect here: {why}")


def refuse_idle_scale(args: argparse.Namespace) -> None:
    """Refuse ``--map-scale`` given with both ``--growth-radius`` and ``--robot-area``, which
    set all that it would."""
    given: frozenset[str] = getattr(args, "given", frozenset())
    if {"growth_radius", "robot_area"} <= given:
        refuse_unused(args, ["map_scale"], "--growth-radius and --robot-area set all it would")


def refuse_unsearched(args: argparse.Namespace) -> None:
    """Refuse the explore search's options (``--max-states``, ``--threads``) under ``--mode
    recorded``, which follows the robot's own path and searches nothing."""
    if getattr(args, "mode", "explore") == "recorded":
        refuse_unused(
            args,
            ["max_states", "threads"],
            "--mode recorded follows the robot's own path and does not search",
        )


def refuse_unused_readers(
    args: argparse.Namespace, kind: str, name: str, reader_pose: bool = True
) -> None:
    """Refuse the `READER_OPTIONS` that the reader of a source of ``kind`` does not take."""
    readers = [
        d
        for d, kinds in READER_OPTIONS.items()
        if kind not in kinds and (reader_pose or d != "pose")
    ]
    refuse_unused(args, readers, f"{name} is not read by a reader that takes them")


def refuse_unused_source_options(
    args: argparse.Namespace, kind: str, sensor: str | None, name: str, reader_pose: bool = True
) -> None:
    """Refuse the reading and sampling options that a source of ``kind`` (``run``,
    ``folder``, ``bag``, ``carmen``) and ``sensor`` (``camera``, ``laser``, or ``None`` when
    its signatures are used as they are) would not use; ``name`` names the source."""
    refuse_unused_readers(args, kind, name, reader_pose)
    if sensor is None:
        refuse_unused(
            args,
            (*(d for d in CAMERA_SAMPLING if d != "align"), *LASER_SAMPLING, "sectors"),
            f"{name} holds signatures and no frames or scans, so its signatures are used as "
            "they are",
        )
    elif sensor == "laser":
        refuse_unused(args, CAMERA_SAMPLING, f"{name} is a laser recording")
    else:
        refuse_unused(args, LASER_SAMPLING, f"{name} is a camera recording")
