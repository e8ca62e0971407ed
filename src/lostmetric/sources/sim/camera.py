"""The omnidirectional camera: cube-face renders remapped through a mirror model.

Mirror model (an *equiangular* catadioptric camera with a single viewpoint): a ray leaving the
viewpoint at elevation ``e`` (radians, 0 = horizontal, positive up) and bearing ``b`` (radians in
the robot frame, 0 = forward, counter-clockwise) lands in the annulus image at radius

    r(e) = r_inner + (r_outer - r_inner) * (e - e_min) / (e_max - e_min)    (pixels)

from the image centre ``(cx, cy)``, at ``u = cx - r sin b``, ``v = cy - r cos b``: forward is
up in the image and the robot's left is image left (the view from above). Pixels with
``r < r_inner`` (the camera's own reflection) or ``r > r_outer`` (outside the mirror) are black.

Every output pixel's ray is looked up once in a cube map made of square 90° renders (the four
side faces, plus the down face when ``e_min`` is below -35.26° and the up face when ``e_max`` is
above it), giving a precomputed `cv2.remap` table. The equirectangular option uses the same
machinery with columns as bearing and rows as elevation.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np

from lostmetric.errors import InputError
from lostmetric.sources.sim._gl import missing_library_hint

# Each face: name, look axis L, right axis X, up axis Y, in the robot frame (x fwd, y left, z up).
_FACES = {
    "front": ((1, 0, 0), (0, -1, 0), (0, 0, 1)),
    "left": ((0, 1, 0), (1, 0, 0), (0, 0, 1)),
    "back": ((-1, 0, 0), (0, 1, 0), (0, 0, 1)),
    "right": ((0, -1, 0), (-1, 0, 0), (0, 0, 1)),
    "down": ((0, 0, -1), (0, -1, 0), (1, 0, 0)),
    "up": ((0, 0, 1), (0, -1, 0), (-1, 0, 0)),
}
_SIDE_LIMIT = math.atan(1 / math.sqrt(2))  # 35.26°: the highest elevation a side face always sees


@dataclass(frozen=True)
class MirrorModel:
    """An equiangular mirror seen as a ``width`` x ``height`` annulus image (see module docs).

    Parameters
    ----------
    width, height : int
        Output image size in pixels (the paper's frame grabber: 384 x 284).
    centre : tuple of float
        Annulus centre (cx, cy) in pixels.
    r_inner, r_outer : float
        Radii in pixels of the elevations ``e_min`` and ``e_max``.
    e_min, e_max : float
        Lowest and highest elevation seen, in degrees.
    """

    width: int = 384
    height: int = 284
    centre: tuple[float, float] = (191.5, 141.5)
    r_inner: float = 24.0
    r_outer: float = 130.0
    e_min: float = -60.0
    e_max: float = 30.0

    def radius(self, elevation: np.ndarray) -> np.ndarray:
        """Image radius in pixels of rays at ``elevation`` (radians)."""
        e0, e1 = math.radians(self.e_min), math.radians(self.e_max)
        return self.r_inner + (self.r_outer - self.r_inner) * (np.asarray(elevation) - e0) / (
            e1 - e0
        )

    def elevation(self, radius: np.ndarray) -> np.ndarray:
        """Elevation in radians seen at image ``radius`` (pixels)."""
        e0, e1 = math.radians(self.e_min), math.radians(self.e_max)
        return e0 + (np.asarray(radius) - self.r_inner) * (e1 - e0) / (self.r_outer - self.r_inner)

    def pixel(self, bearing: np.ndarray, elevation: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Image coordinates (u, v) in pixels of a ray (bearing, elevation in radians)."""
        r = self.radius(elevation)
        return self.centre[0] - r * np.sin(bearing), self.centre[1] - r * np.cos(bearing)

    def rays(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Per output pixel: bearing, elevation (radians) and a mask of pixels on the mirror."""
        v, u = np.mgrid[0 : self.height, 0 : self.width].astype(np.float64)
        dx, dy = u - self.centre[0], v - self.centre[1]
        r = np.hypot(dx, dy)
        bearing = np.arctan2(-dx, -dy)
        valid = (r >= self.r_inner) & (r <= self.r_outer)
        return bearing, self.elevation(r), valid


@dataclass(frozen=True)
class Equirectangular:
    """An equirectangular panorama: column = bearing, row = elevation.

    Column 0 looks backwards and bearings decrease to the right (forward is the middle column,
    the robot's right is right of it); row 0 is ``e_max``, the last row ``e_min`` (degrees).
    """

    width: int = 512
    height: int = 128
    e_min: float = -30.0
    e_max: float = 30.0

    def rays(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Per output pixel: bearing, elevation (radians) and an all-true mask."""
        v, u = np.mgrid[0 : self.height, 0 : self.width].astype(np.float64)
        bearing = np.pi - 2 * np.pi * (u + 0.5) / self.width
        e0, e1 = math.radians(self.e_min), math.radians(self.e_max)
        elevation = e1 - (e1 - e0) * (v + 0.5) / self.height
        return bearing, elevation, np.ones(bearing.shape, dtype=bool)


def faces_needed(e_min: float, e_max: float) -> list[str]:
    """Cube faces needed to cover elevations ``e_min``..``e_max`` (degrees)."""
    faces = ["front", "left", "back", "right"]
    if math.radians(e_min) < -_SIDE_LIMIT:
        faces.append("down")
    if math.radians(e_max) > _SIDE_LIMIT:
        faces.append("up")
    return faces


def face_xyaxes(name: str) -> str:
    """The MJCF ``xyaxes`` attribute of a cube face camera in the robot frame."""
    _, x, y = _FACES[name]
    return " ".join(str(c) for c in (*x, *y))


def cube_lookup(
    projection: MirrorModel | Equirectangular, faces: list[str], face_size: int
) -> tuple[np.ndarray, np.ndarray]:
    """The `cv2.remap` table from a vertical stack of cube faces to the output image.

    Parameters
    ----------
    projection : MirrorModel or Equirectangular
        Output image model.
    faces : list of str
        Face names in stacking order (face k occupies rows ``k*face_size`` onwards).
    face_size : int
        Side of each square face render in pixels.

    Returns
    -------
    map1, map2 : ndarray
        Fixed-point maps from `cv2.convertMaps` (CV_16SC2 and CV_16UC1) for `cv2.remap`;
        pixels off the mirror map outside the stack and read as black.
    """
    bearing, elevation, valid = projection.rays()
    ce = np.cos(elevation)
    d = np.stack([ce * np.cos(bearing), ce * np.sin(bearing), np.sin(elevation)], axis=-1)
    looks = np.array([_FACES[f][0] for f in faces], dtype=float)
    dots = d @ looks.T
    k = np.argmax(dots, axis=-1)
    lk = np.take_along_axis(dots, k[..., None], axis=-1)[..., 0]
    xs = np.array([_FACES[f][1] for f in faces], dtype=float)[k]
    ys = np.array([_FACES[f][2] for f in faces], dtype=float)[k]
    uf = np.sum(d * xs, axis=-1) / lk
    vf = np.sum(d * ys, axis=-1) / lk
    col = np.clip((uf + 1) / 2 * face_size - 0.5, 0, face_size - 1)
    row = np.clip((1 - vf) / 2 * face_size - 0.5, 0, face_size - 1) + k * face_size
    ok = valid & (lk > 0)
    map_x = np.where(ok, col, -10.0).astype(np.float32)
    map_y = np.where(ok, row, -10.0).astype(np.float32)
    return cv2.convertMaps(map_x, map_y, cv2.CV_16SC2)


def _mapped_window(map1: np.ndarray) -> tuple[slice, slice]:
    """The smallest (rows, columns) window holding every pixel that `cube_lookup` maps."""
    mapped = map1[..., 0] >= 0
    if not mapped.any():
        return slice(0, 0), slice(0, 0)
    rows, cols = np.flatnonzero(mapped.any(axis=1)), np.flatnonzero(mapped.any(axis=0))
    return slice(int(rows[0]), int(rows[-1]) + 1), slice(int(cols[0]), int(cols[-1]) + 1)


class CubeCamera:
    """Renders the cube faces with one reused `mujoco.Renderer` and remaps them.

    Parameters
    ----------
    model : mujoco.MjModel
        A model whose robot carries one camera per face, named ``omni_<face>``.
    projection : MirrorModel or Equirectangular
        Output image model.
    face_size : int
        Side of each face render in pixels.
    """

    def __init__(self, model, projection: MirrorModel | Equirectangular, face_size: int = 128):
        import mujoco

        self.projection = projection
        self.face_size = face_size
        e_min, e_max = projection.e_min, projection.e_max
        self.faces = faces_needed(e_min, e_max)
        self._cam_ids = []
        for f in self.faces:
            cid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_CAMERA, f"omni_{f}")
            if cid < 0:
                raise InputError(f"the model has no camera omni_{f}")
            self._cam_ids.append(cid)
        try:
            self._renderer = mujoco.Renderer(model, face_size, face_size)
        except Exception as exc:  # the GL back end raises several unrelated types
            raise InputError(f"{missing_library_hint()} ({type(exc).__name__}: {exc})") from exc
        self._option = mujoco.MjvOption()
        self._option.flags[mujoco.mjtVisFlag.mjVIS_RANGEFINDER] = 0
        self._stack = np.zeros((len(self.faces), face_size, face_size, 3), dtype=np.uint8)
        map1, map2 = cube_lookup(projection, self.faces, face_size)
        self._window = _mapped_window(map1)
        rows, cols = self._window
        self._map1 = np.ascontiguousarray(map1[rows, cols])
        self._map2 = np.ascontiguousarray(map2[rows, cols])
        self._shape = (projection.height, projection.width, 3)

    def render_faces(self, data) -> np.ndarray:
        """Render every face for the current state; returns the (faces*S, S, 3) uint8 stack."""
        for k, cid in enumerate(self._cam_ids):
            self._renderer.update_scene(data, camera=cid, scene_option=self._option)
            self._renderer.render(out=self._stack[k])
        return self._stack.reshape(-1, self.face_size, 3)

    def remap(self, stack: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
        """Remap a face stack into the output image (height, width, 3) uint8.

        Only the window of pixels that see the stack is remapped; the rest is set to black, as a
        remap of the whole image would leave it.
        """
        if out is None:
            out = np.zeros(self._shape, dtype=np.uint8)
        else:
            if out.shape != self._shape or out.dtype != np.uint8:
                raise InputError(
                    f"remap needs a uint8 {self._shape} image, got {out.dtype} {out.shape}"
                )
            rows, cols = self._window
            out[: rows.start] = 0
            out[rows.stop :] = 0
            out[rows, : cols.start] = 0
            out[rows, cols.stop :] = 0
        cv2.remap(
            stack,
            self._map1,
            self._map2,
            cv2.INTER_LINEAR,
            dst=out[self._window],
            borderMode=cv2.BORDER_CONSTANT,
            borderValue=(0, 0, 0),
        )
        return out

    def render(self, data, out: np.ndarray | None = None) -> np.ndarray:
        """Render one output frame for the current state of ``data``."""
        return self.remap(self.render_faces(data), out)

    def close(self) -> None:
        """Release the GL context (needed under OSMesa to exit cleanly)."""
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None

    def __enter__(self) -> CubeCamera:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
