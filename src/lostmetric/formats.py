"""File formats of the core: classified paths (CSV) and explicit area graphs (JSON).

Classified path, CSV with a header row, one location a row in path order::

    t,x,y,theta,class
    0.0,0.00,0.00,0.0,3

``t`` in seconds (non-decreasing), ``x`` and ``y`` in metres, ``theta`` in radians, ``class`` an
integer or a string. Other columns are ignored.

Area graph, JSON::

    {"unit": "robot-area" | "m2",
     "areas": [{"id": "a", "class": 1, "size": 0.8}, ...],
     "edges": [["a", "b"], ...]}
"""

from __future__ import annotations

import csv
import math
import os
import warnings
from dataclasses import dataclass
from typing import Any

import numpy as np

from lostmetric.atomic import atomic_path
from lostmetric.criteria import PIONEER_AREA_M2
from lostmetric.errors import InputError, InputWarning, parse_float
from lostmetric.inference_map import MAX_COORDINATE_M, AreaGraph
from lostmetric.jsonfile import read_json, require_regular_file

PATH_COLUMNS = ("t", "x", "y", "theta", "class")


@dataclass
class ClassifiedPath:
    """A robot path with a perception class at each location.

    Attributes
    ----------
    t : numpy.ndarray
        Seconds.
    xy : numpy.ndarray of shape (n, 2)
        Metres.
    theta : numpy.ndarray
        Radians.
    labels : list
        Class of each location.
    source : str
    """

    t: np.ndarray
    xy: np.ndarray
    theta: np.ndarray
    labels: list[Any]
    source: str = ""


def _canonical_int(text: str) -> bool:
    """Whether ``text`` is an integer written one way only (``7``, ``-7``; not ``07``, ``+7``,
    ``7_0``): such labels are read as integers, so no two texts become one class."""
    try:
        return str(int(text)) == text
    except ValueError:
        return False


def _first_bad_byte(source: str) -> str:
    """Where the first byte that is not UTF-8 lies in ``source``: its offset and line."""
    with open(source, "rb") as fh:
        data = fh.read()
    try:
        data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        at = exc.start + (3 if data.startswith(b"\xef\xbb\xbf") else 0)
        line = data.count(b"\n", 0, at) + 1
        return f"byte {at} (0x{data[at]:02x}), line {line}"
    return "it changed while being read"


def read_path_csv(path: str | os.PathLike) -> ClassifiedPath:
    """Read a classified path; bad input raises ``InputError`` naming the file and line."""
    source = os.fspath(path)
    require_regular_file(source)
    try:
        handle = open(source, newline="", encoding="utf-8-sig")
    except OSError as exc:
        raise InputError(f"cannot read file ({exc.strerror})", source) from None
    with handle:
        try:
            reader = csv.reader(handle)
            header = next(reader, None)
            if header is None:
                raise InputError("the file is empty (expected a header t,x,y,theta,class)", source)
            names = [h.strip().lower() for h in header]
            missing = [c for c in PATH_COLUMNS if c not in names]
            if missing:
                raise InputError(
                    f"missing column(s) {', '.join(missing)} in the header "
                    f"(expected {','.join(PATH_COLUMNS)})",
                    source,
                    "line 1",
                )
            twice = [c for c in PATH_COLUMNS if names.count(c) > 1]
            if twice:
                raise InputError(
                    f"column(s) {', '.join(twice)} appear more than once in the header",
                    source,
                    "line 1",
                )
            col = {c: names.index(c) for c in PATH_COLUMNS}
            t, x, y, th = [], [], [], []
            labels: list[Any] = []
            ended = reader.line_num
            for row in reader:
                line, begun, ended = reader.line_num, ended + 1, reader.line_num
                if line > begun and any("\n" in v or "\r" in v for v in row):
                    raise InputError(
                        f"a quoted field runs on to line {line} (a stray '\"'?)",
                        source,
                        f"line {begun}",
                    )
                if not row or all(not v.strip() for v in row):
                    continue
                if len(row) < len(names) or any(v.strip() for v in row[len(names) :]):
                    raise InputError(
                        f"{len(row)} fields, expected {len(names)}", source, f"line {line}"
                    )
                t.append(parse_float(row[col["t"]], "t", source, line))
                x.append(parse_float(row[col["x"]], "x", source, line))
                y.append(parse_float(row[col["y"]], "y", source, line))
                if max(abs(x[-1]), abs(y[-1])) > MAX_COORDINATE_M:
                    raise InputError(
                        f"location ({x[-1]:g}, {y[-1]:g}) lies beyond ±{MAX_COORDINATE_M:g} m",
                        source,
                        f"line {line}",
                    )
                th.append(parse_float(row[col["theta"]], "theta", source, line))
                label = row[col["class"]].strip()
                if not label:
                    raise InputError("class is empty", source, f"line {line}")
                labels.append(label)
                if len(t) > 1 and t[-1] < t[-2]:
                    raise InputError(
                        f"t goes backwards ({t[-1]} after {t[-2]})", source, f"line {line}"
                    )
        except UnicodeDecodeError:
            raise InputError(f"not a UTF-8 text file ({_first_bad_byte(source)})", source) from None
        except csv.Error as exc:
            where = f"line {reader.line_num}" if reader.line_num else None
            raise InputError(f"malformed CSV ({exc})", source, where) from None
    if not t:
        raise InputError("the path is empty (a header but no rows)", source)
    if all(_canonical_int(v) for v in labels):
        labels = [int(v) for v in labels]
    return ClassifiedPath(np.array(t), np.column_stack([x, y]), np.array(th), labels, source)


def write_path_csv(path: str | os.PathLike, t: Any, xy: Any, theta: Any, labels: Any) -> None:
    """Write a classified path atomically."""
    with atomic_path(path) as tmp, open(tmp, "w", newline="", encoding="utf-8") as fh:
        w = csv.writer(fh)
        w.writerow(PATH_COLUMNS)
        for ti, (xi, yi), hi, c in zip(t, np.asarray(xy), theta, labels, strict=True):
            w.writerow([f"{ti:.6f}", f"{xi:.6f}", f"{yi:.6f}", f"{hi:.6f}", c])


GRAPH_KEYS = frozenset({"unit", "areas", "edges"})
"""The keys of an area-graph JSON document; any other is refused (a misspelt ``edges`` would
otherwise give a map without neighbours)."""

AREA_KEYS = frozenset({"id", "class", "size"})
"""The keys of one area of an area-graph document."""


def read_area_graph(path: str | os.PathLike, robot_area: float = PIONEER_AREA_M2) -> AreaGraph:
    """Read an explicit area graph (JSON); sizes in ``m2`` are converted to robot-area units."""
    source = os.fspath(path)
    return area_graph_from_json(read_json(source), source, robot_area)


def area_graph_from_json(
    doc: Any, source: str = "<json>", robot_area: float = PIONEER_AREA_M2
) -> AreaGraph:
    """Validate and convert a parsed area-graph document."""
    if not isinstance(doc, dict):
        raise InputError("the top level must be an object with unit, areas and edges", source)
    unknown = sorted(set(doc) - GRAPH_KEYS, key=str)
    if unknown:
        raise InputError(
            f"unknown key {str(unknown[0])[:40]!r}: an area graph has unit, areas and edges",
            source,
        )
    unit = doc.get("unit", "robot-area")
    if unit not in ("robot-area", "m2"):
        raise InputError(f"unit must be 'robot-area' or 'm2', got {unit!r}", source, "unit")
    areas = doc.get("areas")
    if not isinstance(areas, list) or not areas:
        raise InputError("'areas' must be a non-empty list", source, "areas")
    ids: list[Any] = []
    index: dict[Any, int] = {}
    classes, sizes = [], []
    total = 0.0
    for i, area in enumerate(areas):
        where = f"areas[{i}]"
        if not isinstance(area, dict):
            raise InputError("an area must be an object with id, class and size", source, where)
        for key in ("id", "class", "size"):
            if key not in area:
                raise InputError(f"missing {key!r}", source, where)
        extra = sorted(set(area) - AREA_KEYS, key=str)
        if extra:
            raise InputError(
                f"unknown key {str(extra[0])[:40]!r}: an area has id, class and size", source, where
            )
        aid = area["id"]
        if not isinstance(aid, str | int) or isinstance(aid, bool):
            raise InputError(f"id must be a string or an integer, got {aid!r}", source, where)
        if aid in index:
            raise InputError(f"duplicate area id {aid!r}", source, where)
        cls = area["class"]
        if not isinstance(cls, str | int) or isinstance(cls, bool):
            raise InputError(f"class must be a string or an integer, got {cls!r}", source, where)
        size = area["size"]
        try:
            value = float(size) if isinstance(size, int | float) else math.nan
        except OverflowError:
            value = math.inf
        if isinstance(size, bool) or not math.isfinite(value):
            shown = repr(size) if len(repr(size)) <= 40 else f"a number of {len(str(size))} digits"
            raise InputError(f"size must be a finite number, got {shown}", source, where)
        if value < 0:
            raise InputError(f"size must not be negative, got {size}", source, where)
        value = value / robot_area if unit == "m2" else value
        total += value
        if not math.isfinite(total):
            raise InputError(
                "the sizes add up to more than the largest float"
                + (f" (in robot areas of {robot_area:g} m2)" if unit == "m2" else ""),
                source,
                where,
            )
        index[aid] = i
        ids.append(aid)
        classes.append(cls)
        sizes.append(value)
    if "edges" not in doc and len(areas) > 1:
        warnings.warn(
            f"{source}: no 'edges', so no area neighbours another (give \"edges\": [] to say so)",
            InputWarning,
            stacklevel=3,
        )
    edges = doc.get("edges", [])
    if not isinstance(edges, list):
        raise InputError("'edges' must be a list of [id, id] pairs", source, "edges")
    pairs = []
    for k, edge in enumerate(edges):
        where = f"edges[{k}]"
        if not isinstance(edge, list) or len(edge) != 2:
            raise InputError("an edge must be a pair [id, id]", source, where)
        for end in edge:
            if isinstance(end, bool) or not isinstance(end, str | int) or end not in index:
                raise InputError(f"unknown area id {end!r}", source, where)
        if edge[0] == edge[1]:
            raise InputError(f"an area cannot neighbour itself ({edge[0]!r})", source, where)
        pairs.append((index[edge[0]], index[edge[1]]))
    return AreaGraph(classes, sizes, np.array(pairs, dtype=np.int64).reshape(-1, 2), ids)


def starmaze_graph(arms: int = 9, centre_size: float = 1.0, arm_size: float = 1.0) -> AreaGraph:
    """The paper's Starmaze (Figure 5): a centre of one class, ``arms`` arms of another.

    Sizes are in robot-area units.
    """
    if arms < 1:
        raise InputError(f"the Starmaze needs at least one arm, got {arms}")
    classes = ["centre"] + ["arm"] * arms
    ids = ["centre"] + [f"arm{i + 1}" for i in range(arms)]
    edges = [(0, i) for i in range(1, arms + 1)]
    return AreaGraph(classes, [centre_size] + [arm_size] * arms, edges, ids)
