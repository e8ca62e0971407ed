"""Open a run from any supported source: a run directory, a frame folder, a bag or a Carmen log.

Every command spells a source the same way: a path, or ``carmen:NAME`` for a building of the
download registry (fetched once, see `lostmetric.sources.registry`).
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

from lostmetric.errors import InputError
from lostmetric.jsonfile import read_json
from lostmetric.sources.bag import is_bag, read_bag
from lostmetric.sources.carmen import read_carmen
from lostmetric.sources.folder import read_folder
from lostmetric.sources.registry import fetch_carmen
from lostmetric.sources.run import Run


def source_path(spec: str | os.PathLike) -> Path:
    """The local path of a source: ``carmen:NAME`` is downloaded once, anything else is a path."""
    if not isinstance(spec, str | os.PathLike) or not str(spec):
        raise InputError(f"a source must be a non-empty path or carmen:NAME, got {spec!r}")
    text = str(spec)
    if text.startswith("carmen:"):
        return fetch_carmen(text.split(":", 1)[1])
    return Path(text).expanduser()


def source_kind(path: str | os.PathLike) -> str:
    """Which reader a path needs: ``run``, ``folder``, ``bag``, ``carmen`` or ``dataset``."""
    path = source_path(path)
    if not path.exists():
        raise InputError("file not found", path)
    if path.is_dir():
        if (path / "run.json").is_file():
            return "run"
        if (path / "dataset.json").is_file():
            return "dataset"
        if is_bag(path):
            return "bag"
        if (path / "frames").is_dir():
            return "folder"
        raise InputError("not a run directory, dataset, ROS 2 bag or folder with frames/", path)
    if is_bag(path):
        return "bag"
    if path.name.endswith((".log", ".log.gz", ".clf", ".clf.gz")):
        return "carmen"
    raise InputError(
        "unknown source: expected a run directory, frame folder, .bag, "
        "ROS 2 bag folder or Carmen .log/.log.gz",
        path,
    )


def source_sensor(path: str | os.PathLike) -> str:
    """``camera`` or ``laser``: the sensor of a recording (``run.json``'s kind for a run)."""
    kind = source_kind(path)
    if kind == "carmen":
        return "laser"
    if kind == "run":
        head = read_json(source_path(path) / "run.json")
        return "laser" if isinstance(head, dict) and head.get("kind") == "laser" else "camera"
    return "camera"


def holds_only_signatures(path: str | os.PathLike) -> bool:
    """Whether ``path`` is a run directory with signatures but neither frames nor scans."""
    if source_kind(path) != "run":
        return False
    run = source_path(path)
    data = (run / "frames").is_dir() or (run / "scans.npz").is_file()
    return not data and (run / "signatures.npz").is_file()


READER_KEYWORDS = {
    "bag": ("image_topic", "odom_topic", "tolerance", "name", "progress"),
    "folder": ("poses", "tolerance", "name", "progress"),
    "carmen": ("pose", "max_range", "sectors", "strict", "name"),
    "run": ("frames",),
}
"""The keyword arguments that `open_run` passes to the reader of each source kind."""

OPEN_RUN_OPTIONS = tuple(dict.fromkeys(k for keys in READER_KEYWORDS.values() for k in keys))
"""Every option of `open_run`'s readers."""


def open_run(path: str | os.PathLike, **options: Any) -> Run:
    """Read a run with the reader its path needs (see `source_kind`).

    Parameters
    ----------
    path : path-like
        The source (a path, or ``carmen:NAME``).
    **options
        Passed to the reader; options that the reader does not take are ignored, so that a
        command line can offer all of them. Bag: ``image_topic``, ``odom_topic``,
        ``tolerance``. Folder: ``poses``, ``tolerance``. Carmen: ``pose``, ``max_range``,
        ``sectors``, ``strict``. Run directory: ``frames``. All: ``progress``, ``name``. A name
        that no reader takes (a typo) is an `InputError`.
    """
    unknown = sorted(set(options) - set(OPEN_RUN_OPTIONS))
    if unknown:
        raise InputError(
            f"open_run has no option {', '.join(map(repr, unknown))}; it takes "
            f"{', '.join(OPEN_RUN_OPTIONS)}"
        )
    path = source_path(path)
    kind = source_kind(path)
    if kind == "dataset":
        raise InputError("a dataset holds several runs: name one of its run folders", path)
    if kind == "run":
        return Run.load(path, frames=options.get("frames", True))
    try:
        if kind == "bag":
            return read_bag(path, **_pick(options, READER_KEYWORDS["bag"]))
        if kind == "folder":
            return read_folder(path, **_pick(options, READER_KEYWORDS["folder"]))
        return read_carmen(path, **_pick(options, READER_KEYWORDS["carmen"]))
    except InputError as exc:  # the run's own checks (its poses) name no file: the source's
        if exc.source is not None:
            raise
        raise InputError(exc.what, path, exc.where) from None


def _pick(options: dict[str, Any], keys: tuple[str, ...]) -> dict[str, Any]:
    return {k: v for k, v in options.items() if k in keys and v is not None}
