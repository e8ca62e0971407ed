"""What a source holds: the summary that ``lostmetric inspect`` prints, and a run's warnings."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

from lostmetric.errors import InputError
from lostmetric.sources.detect import open_run, source_kind, source_path
from lostmetric.sources.run import Dataset, Run

LONG_RUN_S = 7 * 24 * 3600.0
"""A run longer than a week (in seconds) gets a warning: its clock is likely wrong."""


def run_warnings(run: Run) -> list[str]:
    """The reader's warnings about a run, and one for a run longer than `LONG_RUN_S`."""
    out = list(run.meta.get("source", {}).get("warnings", []))
    if run.duration_s > LONG_RUN_S:
        out.append(
            f"the run lasts {run.duration_s / 86400:.0f} days: its timestamps are probably wrong"
        )
    return out


def summarise_source(
    path: str | os.PathLike, **read_options: Any
) -> tuple[dict[str, Any], Run | None]:
    """What a source holds, as ``lostmetric inspect --json`` prints it, and its run.

    Parameters
    ----------
    path : str or os.PathLike
        A run directory, frame folder, bag, Carmen log (or ``carmen:NAME``) or dataset folder.
    **read_options
        Passed to `lostmetric.sources.detect.open_run` (``image_topic``, ``odom_topic``,
        ``poses``, ``tolerance``, ``pose``, ``max_range``, ``sectors``, ``strict``).

    Returns
    -------
    info : dict
        ``kind``, ``frames``, ``duration_s`` (seconds), ``path_length_m`` (metres),
        ``signature_types``, ``topics`` (of a bag), ``time_source``, ``time_repairs``,
        ``dropped_frames`` and ``warnings``; a dataset gives ``name``, ``run_kind`` and ``runs``
        instead of the clock fields.
    run : Run or None
        The run read, or None for a dataset, or a bag with several image or odometry topics
        and none named.
    """
    path = source_path(path)
    kind = source_kind(path)
    topics: list[dict[str, Any]] = []
    run = None
    if kind == "dataset":
        return _summarise_dataset(path), None
    if kind == "bag":
        from lostmetric.sources.bag import bag_topics

        topics = [{"topic": t.topic, "type": t.msgtype, "count": t.count} for t in bag_topics(path)]
        try:
            run = open_run(path, **read_options)
        except InputError as exc:
            named = read_options.get("image_topic") or read_options.get("odom_topic")
            if named or "name one" not in exc.what:
                raise
    else:
        run = open_run(path, **read_options)
    src = run.meta.get("source", {}) if run is not None else {}
    info = {
        "kind": run.kind if run is not None else "bag",
        "frames": len(run) if run is not None else None,
        "duration_s": run.duration_s if run is not None else None,
        "path_length_m": run.path_length_m if run is not None else None,
        "signature_types": sorted(run.signatures) if run is not None else [],
        "topics": topics,
        "time_source": src.get("time_source"),
        "time_repairs": int(src.get("time_repairs", 0)),
        "dropped_frames": int(src.get("dropped_frames", 0)),
        "warnings": run_warnings(run) if run is not None else [],
    }
    return info, run


def _summarise_dataset(path: Path) -> dict[str, Any]:
    ds = Dataset.load(path)
    runs = [
        {
            "name": r.name,
            "part": "train" if i < len(ds.train) else "test",
            "frames": len(r),
            "duration_s": r.duration_s,
            "path_length_m": r.path_length_m,
        }
        for i, r in enumerate(ds.runs)
    ]
    warnings = [w for r in ds.runs for w in run_warnings(r)]
    return {
        "kind": "dataset",
        "name": ds.name,
        "run_kind": ds.train[0].kind,
        "frames": sum(len(r) for r in ds.runs),
        "duration_s": None,
        "path_length_m": sum(r.path_length_m for r in ds.runs),
        "signature_types": sorted(set.intersection(*(set(r.signatures) for r in ds.runs))),
        "topics": [],
        "runs": runs,
        "warnings": list(dict.fromkeys(warnings)),
    }
