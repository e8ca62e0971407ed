"""Declarative scenes for the simulated lab: JSON in, validated `Scene`, plan view and MJCF out.

A scene file (``scenes/NAME.json``) is a JSON object with these keys (lengths in metres, angles
in degrees, colours as a palette name or ``[r, g, b]`` in 0..1):

``name``, ``description``
    Text.
``bounds``
    ``[x0, y0, x1, y1]``: the floor rectangle.
``floor_rgb``, ``wall_height``, ``wall_thickness``
    Defaults for the floor colour and for every wall.
``light``
    ``{"diffuse": 0..1, "ambient": 0..1, "height": m, "grid": [nx, ny]}``: a grid of ceiling
    lights without shadows sharing the total ``diffuse`` intensity, plus ambient light.
``walls``
    ``[{"from": [x, y], "to": [x, y], "rgb": ..., "height"?: m, "thickness"?: m}]``.
``boxes``
    ``[{"centre": [x, y], "size": [sx, sy, sz], "yaw"?: deg, "rgb": ...}]`` (full sizes).
``cylinders``
    ``[{"centre": [x, y], "radius": m, "height": m, "rgb": ...}]``.
``regions``
    ``[{"id": int, "name"?: str, "points": [[x, y], ...], "rgb"?: ...}]``: convex floor patches.
    A patch with a colour is painted on the floor; every patch defines the "ideal class" (true
    colour region) of the locations inside it, see `ideal_classes`.
``starts``
    ``[[x, y, heading_deg], ...]``: start poses; run k starts at ``starts[k % len(starts)]``.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.path import Path as MplPath

from lostmetric.errors import InputError, is_finite_real, is_integer
from lostmetric.jsonfile import parse_json, read_json

PALETTE: dict[str, tuple[float, float, float]] = {
    "red": (0.85, 0.12, 0.10),
    "green": (0.15, 0.65, 0.20),
    "blue": (0.12, 0.25, 0.85),
    "yellow": (0.95, 0.85, 0.10),
    "orange": (0.95, 0.50, 0.08),
    "purple": (0.50, 0.18, 0.65),
    "cyan": (0.10, 0.75, 0.80),
    "magenta": (0.85, 0.15, 0.60),
    "white": (0.92, 0.92, 0.90),
    "grey": (0.50, 0.50, 0.50),
    "lightgrey": (0.70, 0.70, 0.68),
    "brown": (0.45, 0.28, 0.12),
    "black": (0.08, 0.08, 0.08),
    "beige": (0.85, 0.78, 0.62),
}

BUILTIN_SCENES = ("essex-lab", "starmaze", "four-rooms")


@dataclass(frozen=True)
class Solid:
    """An obstacle: a vertical prism over a convex footprint polygon.

    Parameters
    ----------
    kind : {"wall", "box", "cylinder"}
        What it is.
    footprint : ndarray, shape (k, 2)
        Convex footprint polygon in metres, counter-clockwise.
    height : float
        Height in metres.
    rgb : tuple of float
        Colour, 0..1.
    centre : tuple of float
        Footprint centre (x, y) in metres.
    size : tuple of float
        Half sizes (box: hx, hy; cylinder: radius, radius).
    yaw : float
        Rotation about z in radians.
    """

    kind: str
    footprint: np.ndarray
    height: float
    rgb: tuple[float, float, float]
    centre: tuple[float, float]
    size: tuple[float, float]
    yaw: float


@dataclass(frozen=True)
class Region:
    """A convex floor region with an ideal-class id and an optional floor colour."""

    id: int
    name: str
    points: np.ndarray
    rgb: tuple[float, float, float] | None


@dataclass(frozen=True)
class Scene:
    """A validated scene; see the module docstring for the file format.

    Parameters
    ----------
    name : str
        Scene name.
    bounds : tuple of float
        Floor rectangle ``(x0, y0, x1, y1)`` in metres.
    solids : list of Solid
        Walls, boxes and cylinders.
    regions : list of Region
        Floor regions (ideal classes).
    starts : ndarray, shape (k, 3)
        Start poses x, y (metres), heading (radians).
    floor_rgb : tuple of float
        Floor colour.
    light : dict
        ``diffuse``, ``ambient``, ``height``, ``grid``.
    description : str
        Text.
    source : str
        Where the scene came from (file path or built-in name).
    """

    name: str
    bounds: tuple[float, float, float, float]
    solids: list[Solid]
    regions: list[Region]
    starts: np.ndarray
    floor_rgb: tuple[float, float, float]
    light: dict[str, Any]
    description: str = ""
    source: str = ""
    raw: dict[str, Any] = field(default_factory=dict, repr=False, compare=False)

    @property
    def obstacles(self) -> list[np.ndarray]:
        """Plan view: every obstacle's footprint polygon (k, 2) in metres."""
        return [s.footprint for s in self.solids]

    @property
    def floor_area(self) -> float:
        """Area of the floor rectangle in square metres."""
        x0, y0, x1, y1 = self.bounds
        return (x1 - x0) * (y1 - y0)


# ----------------------------------------------------------------------------- loading


def _shown(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= 40 else text[:37] + "..."


def _number(value: Any, what: str, src: str, positive: bool = False) -> float:
    """A finite number; ``positive`` ones are lengths in metres, at most `MAX_SCENE_EXTENT_M`."""
    if not is_finite_real(value):
        raise InputError(f"{what} must be a finite number, got {_shown(value)}", source=src)
    if positive and value <= 0:
        raise InputError(f"{what} must be positive, got {_shown(value)}", source=src)
    if positive and value > MAX_SCENE_EXTENT_M:
        raise InputError(
            f"{what} must be at most {MAX_SCENE_EXTENT_M:g} m, got {_shown(value)}", src
        )
    return float(value)


def _fraction(value: Any, what: str, src: str) -> float:
    out = _number(value, what, src)
    if not 0.0 <= out <= 1.0:
        raise InputError(f"{what} must lie in 0..1, got {_shown(value)}", source=src)
    return out


MAX_SCENE_EXTENT_M = 1000.0
"""Scene coordinates are refused beyond ±1000 m: a lab, or a building, fits well inside."""

MAX_LIGHT_GRID = 16
"""At most 16 × 16 ceiling lights (MuJoCo renders every light each frame)."""


def _list(data: dict, key: str, src: str, default: Any = ()) -> list:
    value = data.get(key, list(default))
    if not isinstance(value, list):
        raise InputError(f"{key} must be a list, got {type(value).__name__}", source=src)
    return value


def _vec(value: Any, n: int, what: str, src: str) -> tuple[float, ...]:
    if not isinstance(value, list | tuple) or len(value) != n:
        raise InputError(f"{what} must be a list of {n} numbers, got {_shown(value)}", source=src)
    out = tuple(_number(v, what, src) for v in value)
    if any(abs(v) > MAX_SCENE_EXTENT_M for v in out):
        raise InputError(f"{what} lies beyond ±{MAX_SCENE_EXTENT_M:g} m, got {_shown(value)}", src)
    return out


def _colour(value: Any, what: str, src: str) -> tuple[float, float, float]:
    if isinstance(value, str):
        if value not in PALETTE:
            raise InputError(
                f"{what}: unknown colour {value!r} (known: {', '.join(sorted(PALETTE))})",
                source=src,
            )
        return PALETTE[value]
    rgb = _vec(value, 3, what, src)
    if not all(0.0 <= c <= 1.0 for c in rgb):
        raise InputError(f"{what} components must lie in 0..1, got {_shown(value)}", source=src)
    return rgb  # type: ignore[return-value]


def _rect(cx: float, cy: float, hx: float, hy: float, yaw: float) -> np.ndarray:
    c, s = math.cos(yaw), math.sin(yaw)
    corners = np.array([[-hx, -hy], [hx, -hy], [hx, hy], [-hx, hy]])
    rot = np.array([[c, -s], [s, c]])
    return corners @ rot.T + (cx, cy)


def _convex_ccw(points: np.ndarray, what: str, src: str) -> np.ndarray:
    if points.ndim != 2 or points.shape[0] < 3 or points.shape[1] != 2:
        raise InputError(f"{what} needs at least 3 [x, y] points", source=src)
    area = 0.5 * np.sum(
        points[:, 0] * np.roll(points[:, 1], -1) - np.roll(points[:, 0], -1) * points[:, 1]
    )
    if abs(area) < 1e-9:
        raise InputError(f"{what} has zero area", source=src)
    if area < 0:
        points = points[::-1]
    edges = np.roll(points, -1, axis=0) - points
    cross = edges[:, 0] * np.roll(edges[:, 1], -1) - edges[:, 1] * np.roll(edges[:, 0], -1)
    if np.any(cross < -1e-9):
        raise InputError(f"{what} must be convex", source=src)
    return points.copy()


def scene_from_dict(data: dict[str, Any], source: str = "scene") -> Scene:
    """Validate a scene description (the parsed JSON) and build a `Scene`.

    Raises
    ------
    InputError
        On a missing key, a bad number, colour or polygon, naming the element.
    """
    if not isinstance(data, dict):
        raise InputError("a scene must be a JSON object", source=source)
    src = source
    for key in ("name", "bounds", "walls"):
        if key not in data:
            raise InputError(f"missing key {key!r}", source=src)
    if not isinstance(data["name"], str) or not isinstance(data.get("description", ""), str):
        raise InputError("name and description must be strings", source=src)
    x0, y0, x1, y1 = _vec(data["bounds"], 4, "bounds", src)
    if not (x1 > x0 and y1 > y0):
        raise InputError("bounds must be [x0, y0, x1, y1] with x1 > x0 and y1 > y0", source=src)
    wall_h = _number(data.get("wall_height", 0.8), "wall_height", src, positive=True)
    wall_t = _number(data.get("wall_thickness", 0.05), "wall_thickness", src, positive=True)
    solids: list[Solid] = []
    for i, w in enumerate(_list(data, "walls", src)):
        what = f"walls[{i}]"
        if not isinstance(w, dict) or "from" not in w or "to" not in w:
            raise InputError(f"{what} needs 'from' and 'to'", source=src)
        ax, ay = _vec(w["from"], 2, f"{what}.from", src)
        bx, by = _vec(w["to"], 2, f"{what}.to", src)
        length = math.hypot(bx - ax, by - ay)
        if length <= 0:
            raise InputError(f"{what} has zero length", source=src)
        thick = _number(w.get("thickness", wall_t), f"{what}.thickness", src, positive=True)
        height = _number(w.get("height", wall_h), f"{what}.height", src, positive=True)
        yaw = math.atan2(by - ay, bx - ax)
        cx, cy = (ax + bx) / 2, (ay + by) / 2
        hx, hy = length / 2 + thick / 2, thick / 2
        rgb = _colour(w.get("rgb", "white"), f"{what}.rgb", src)
        solids.append(
            Solid("wall", _rect(cx, cy, hx, hy, yaw), height, rgb, (cx, cy), (hx, hy), yaw)
        )
    for i, b in enumerate(_list(data, "boxes", src)):
        what = f"boxes[{i}]"
        if not isinstance(b, dict) or "centre" not in b or "size" not in b:
            raise InputError(f"{what} needs 'centre' and 'size'", source=src)
        cx, cy = _vec(b["centre"], 2, f"{what}.centre", src)
        sx, sy, sz = _vec(b["size"], 3, f"{what}.size", src)
        if min(sx, sy, sz) <= 0:
            raise InputError(f"{what}.size must be positive", source=src)
        yaw = math.radians(_number(b.get("yaw", 0.0), f"{what}.yaw", src))
        rgb = _colour(b.get("rgb", "grey"), f"{what}.rgb", src)
        fp = _rect(cx, cy, sx / 2, sy / 2, yaw)
        solids.append(Solid("box", fp, sz, rgb, (cx, cy), (sx / 2, sy / 2), yaw))
    for i, c in enumerate(_list(data, "cylinders", src)):
        what = f"cylinders[{i}]"
        if not isinstance(c, dict) or "centre" not in c or "radius" not in c:
            raise InputError(f"{what} needs 'centre' and 'radius'", source=src)
        cx, cy = _vec(c["centre"], 2, f"{what}.centre", src)
        r = _number(c["radius"], f"{what}.radius", src, positive=True)
        h = _number(c.get("height", wall_h), f"{what}.height", src, positive=True)
        rgb = _colour(c.get("rgb", "grey"), f"{what}.rgb", src)
        ang = np.linspace(0, 2 * np.pi, 24, endpoint=False)
        fp = np.c_[cx + r * np.cos(ang), cy + r * np.sin(ang)]
        solids.append(Solid("cylinder", fp, h, rgb, (cx, cy), (r, r), 0.0))
    regions: list[Region] = []
    for i, r in enumerate(_list(data, "regions", src)):
        what = f"regions[{i}]"
        if not isinstance(r, dict) or "id" not in r or "points" not in r:
            raise InputError(f"{what} needs 'id' and 'points'", source=src)
        if isinstance(r["id"], bool) or not isinstance(r["id"], int) or r["id"] < 0:
            raise InputError(f"{what}.id must be a non-negative integer", source=src)
        if not isinstance(r["points"], list):
            raise InputError(f"{what}.points must be a list of [x, y] points", source=src)
        pts = np.array([_vec(p, 2, f"{what}.points", src) for p in r["points"]], dtype=float)
        pts = _convex_ccw(pts, what, src)
        colour = _colour(r["rgb"], f"{what}.rgb", src) if r.get("rgb") is not None else None
        regions.append(Region(int(r["id"]), str(r.get("name", f"region-{r['id']}")), pts, colour))
    starts = []
    for i, s in enumerate(_list(data, "starts", src, [[(x0 + x1) / 2, (y0 + y1) / 2, 0.0]])):
        sx, sy, sh = _vec(s, 3, f"starts[{i}]", src)
        if not (x0 < sx < x1 and y0 < sy < y1):
            raise InputError(f"starts[{i}] lies outside the bounds", source=src)
        starts.append((sx, sy, math.radians(sh)))
    light = data.get("light", {})
    if not isinstance(light, dict):
        raise InputError("light must be an object", source=src)
    grid = light.get("grid", [2, 2])
    if not (
        isinstance(grid, list)
        and len(grid) == 2
        and all(is_integer(g) and 1 <= g <= MAX_LIGHT_GRID for g in grid)
    ):
        raise InputError(
            f"light.grid must be two integers in 1..{MAX_LIGHT_GRID}, got {_shown(grid)}", src
        )
    light_out: dict[str, Any] = {
        "diffuse": _fraction(light.get("diffuse", 0.6), "light.diffuse", src),
        "ambient": _fraction(light.get("ambient", 0.35), "light.ambient", src),
        "height": _number(light.get("height", 2.5), "light.height", src, positive=True),
        "grid": [int(g) for g in grid],
    }
    scene = Scene(
        name=str(data["name"]),
        bounds=(x0, y0, x1, y1),
        solids=solids,
        regions=regions,
        starts=np.array(starts, dtype=float),
        floor_rgb=_colour(data.get("floor_rgb", "lightgrey"), "floor_rgb", src),
        light=light_out,
        description=str(data.get("description", "")),
        source=src,
        raw=data,
    )
    bad = np.flatnonzero(~free_mask(scene, scene.starts[:, :2], clearance=0.12))
    if bad.size:
        raise InputError(f"starts[{bad[0]}] is too close to an obstacle (needs 0.12 m)", source=src)
    return scene


def load_scene(scene: str | os.PathLike | Scene) -> Scene:
    """Load a built-in scene by name (see `BUILTIN_SCENES`) or a scene JSON file by path."""
    if isinstance(scene, Scene):
        return scene
    text_name = os.fspath(scene)
    if text_name in BUILTIN_SCENES:
        res = (
            resources.files("lostmetric.sources.sim")
            .joinpath("scenes")
            .joinpath(f"{text_name}.json")
        )
        src = f"built-in scene {text_name}"
        data = parse_json(res.read_text(encoding="utf-8"), src)
    else:
        path = Path(text_name)
        if not path.is_file():
            raise InputError(
                f"no such scene file (built-in scenes: {', '.join(BUILTIN_SCENES)})", source=path
            )
        src, data = str(path), read_json(path)
    return scene_from_dict(data, source=src)


# ----------------------------------------------------------------------------- geometry


def _segment_distance(xy: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    ab = b - a
    t = np.clip(((xy - a) @ ab) / max(float(ab @ ab), 1e-300), 0.0, 1.0)
    return np.hypot(*(xy - (a + t[:, None] * ab)).T)


def obstacle_distance(scene: Scene, xy: np.ndarray) -> np.ndarray:
    """Distance in metres from each point to the nearest obstacle (0 inside one) or bounds edge.

    Parameters
    ----------
    scene : Scene
    xy : array_like, shape (n, 2)
        Points in metres.
    """
    xy = np.atleast_2d(np.asarray(xy, dtype=float))
    x0, y0, x1, y1 = scene.bounds
    dist = np.minimum.reduce([xy[:, 0] - x0, x1 - xy[:, 0], xy[:, 1] - y0, y1 - xy[:, 1]])
    dist = np.maximum(dist, 0.0)
    for poly in scene.obstacles:
        inside = MplPath(poly).contains_points(xy)
        d = np.min(
            [_segment_distance(xy, poly[k], poly[(k + 1) % len(poly)]) for k in range(len(poly))],
            axis=0,
        )
        dist = np.minimum(dist, np.where(inside, 0.0, d))
    return dist


def free_mask(scene: Scene, xy: np.ndarray, clearance: float) -> np.ndarray:
    """True where a disc of radius ``clearance`` (metres) centred at ``xy`` touches no obstacle."""
    return obstacle_distance(scene, xy) >= clearance


def ideal_classes(scene: str | os.PathLike | Scene, xy: np.ndarray) -> np.ndarray:
    """The true colour-region id of each location (the scene's ``regions``), -1 outside them all.

    Parameters
    ----------
    scene : str, path or Scene
        Built-in scene name, scene file or loaded scene.
    xy : array_like, shape (n, 2)
        Locations in metres.

    Returns
    -------
    ndarray of int64, shape (n,)
        Region id per location; the first listed region containing a point wins.
    """
    scene = load_scene(scene)
    xy = np.atleast_2d(np.asarray(xy, dtype=float))
    out = np.full(xy.shape[0], -1, dtype=np.int64)
    for region in reversed(scene.regions):
        out[MplPath(region.points).contains_points(xy, radius=1e-9)] = region.id
    return out
