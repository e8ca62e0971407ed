"""Lost Metric results as JSON-ready dicts: one record per localisation path, and the result."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from lostmetric.localisation import LocalisationPath
from lostmetric.metric import LostMetricResult


def path_record(
    path: LocalisationPath,
    score: float,
    map_name: Any = None,
    start_area: Any = None,
    with_map: bool = True,
    ids: Sequence[Any] | None = None,
) -> dict[str, Any]:
    """One localisation path as a dict, as ``--json`` prints it.

    Parameters
    ----------
    path : LocalisationPath
        The path.
    score : float
        Its Lost Metric score ``f_lost`` in [0, 1]; recorded as 0.0 when it is not localised.
    map_name : optional
        What ``"map"`` says; default the path's map index.
    start_area : optional
        What ``"start_area"`` says (e.g. the area's id in a graph file); default its index.
    with_map : bool
        Include ``"map"`` and ``"start_index"`` (the start location's row in its map).
    ids : sequence, optional
        The map's area ids by area index, for ``"walk"``; default the indices.

    Returns
    -------
    dict
        ``map``, ``start_index`` (with ``with_map``), ``start_area``, ``steps`` (areas in the
        walk), ``area`` (robot-area units), ``score``, ``walk`` (the areas visited, start first;
        ``None`` when not localised) and ``exhausted`` (the search ran out of budget).
    """
    row: dict[str, Any] = {}
    if with_map:
        row["map"] = path.map if map_name is None else map_name
        row["start_index"] = path.start_index
    row["start_area"] = path.start_area if start_area is None else start_area
    row["steps"] = path.steps
    row["area"] = path.area
    row["score"] = score if path.localised else 0.0
    walk = path.walk
    row["walk"] = None if walk is None else [a if ids is None else ids[a] for a in walk]
    row["exhausted"] = path.exhausted
    return row


def result_record(
    result: LostMetricResult,
    names: Sequence[str] | None = None,
    with_map: bool = True,
    graph_ids: Sequence[Sequence[Any]] | None = None,
) -> dict[str, Any]:
    """A Lost Metric result as a dict: its summary, the exhausted count and every path.

    Parameters
    ----------
    result : LostMetricResult
        The result.
    names : sequence of str, optional
        Names of the maps (e.g. their files), by map index; default the indices.
    with_map : bool
        Give each path its map and start location (see `path_record`).
    graph_ids : sequence of sequences, optional
        Area ids of each map's graph, by map index then area index: ``start_area`` then names the
        id instead of the index.

    Returns
    -------
    dict
        `LostMetricResult.summary` (with ``exhausted``, the paths that ran out of search budget)
        and ``paths`` (a list of `path_record` dicts).
    """
    doc = result.summary()
    doc["paths"] = [
        path_record(
            p,
            score,
            names[p.map] if names else None,
            graph_ids[p.map][p.start_area] if graph_ids is not None else None,
            with_map,
            graph_ids[p.map] if graph_ids is not None else None,
        )
        for p, score in zip(result.paths, result.scores.tolist(), strict=True)
    ]
    return doc
