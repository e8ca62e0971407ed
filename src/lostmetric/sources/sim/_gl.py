"""Choose MuJoCo's headless OpenGL back end before ``mujoco`` is first imported."""

from __future__ import annotations

import ctypes.util
import os

_BACKENDS = {"egl": "EGL", "osmesa": "OSMesa"}


RENDER_THREADS = "0"
"""``LP_NUM_THREADS`` unless set: Mesa's software rasteriser (llvmpipe) draws in the calling
thread. Its own threads cost more than they gain on the camera's 128 x 128 faces (the default
dataset: 93-94 s instead of 99-103 s on 2 cores, the same bytes; docs/simulation.md), and the
runs are parallel processes already."""


def choose_backend() -> str:
    """Set ``MUJOCO_GL`` (and, for EGL or OSMesa, ``PYOPENGL_PLATFORM``) unless already set.

    EGL is preferred (Mesa's software rasteriser works through it without a display); OSMesa is
    the fallback when no EGL library is found. ``LP_NUM_THREADS`` is set to `RENDER_THREADS`
    unless already set. Returns the back end in use.
    """
    os.environ.setdefault("LP_NUM_THREADS", RENDER_THREADS)
    chosen = os.environ.get("MUJOCO_GL")
    if not chosen:
        chosen = "egl"
        if ctypes.util.find_library("EGL") is None and ctypes.util.find_library("OSMesa"):
            chosen = "osmesa"
        os.environ["MUJOCO_GL"] = chosen
    if chosen in _BACKENDS:
        os.environ.setdefault("PYOPENGL_PLATFORM", chosen)
    return chosen


def missing_library_hint() -> str:
    """A one-line hint on the system libraries headless rendering needs."""
    return (
        f"MuJoCo could not open a headless OpenGL context (MUJOCO_GL={os.environ.get('MUJOCO_GL')})"
        "; install Mesa's libegl1 and libgl1 (or libosmesa6 and set MUJOCO_GL=osmesa), e.g. with "
        "scripts/sysdeps.sh"
    )
