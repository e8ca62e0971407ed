"""The omnidirectional camera: mirror model, cube-map lookup table and rendered geometry."""

from __future__ import annotations

import math
from dataclasses import replace

import cv2
import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from lostmetric.errors import InputError
from lostmetric.sources.sim import FaultConfig, LabSimulator, MirrorModel, SimConfig
from lostmetric.sources.sim.camera import _FACES as FACES
from lostmetric.sources.sim.camera import Equirectangular, cube_lookup, faces_needed
from lostmetric.sources.sim.scene import scene_from_dict


@given(st.floats(-60.0, 30.0), st.floats(-math.pi, math.pi))
def test_mirror_model_round_trip(elev_deg, bearing):
    mirror = MirrorModel()
    e = math.radians(elev_deg)
    r = mirror.radius(e)
    assert mirror.r_inner - 1e-9 <= r <= mirror.r_outer + 1e-9
    assert mirror.elevation(r) == pytest.approx(e, abs=1e-12)
    u, v = mirror.pixel(bearing, e)
    assert math.hypot(u - mirror.centre[0], v - mirror.centre[1]) == pytest.approx(r)
    assert (
        math.atan2(-(u - mirror.centre[0]), -(v - mirror.centre[1]))
        == pytest.approx(bearing, abs=1e-9)
        or abs(abs(bearing) - math.pi) < 1e-9
    )


def test_faces_needed():
    assert faces_needed(-30, 30) == ["front", "left", "back", "right"]
    assert faces_needed(-60, 30) == ["front", "left", "back", "right", "down"]
    assert faces_needed(-60, 60)[-2:] == ["down", "up"]


@pytest.mark.parametrize("projection", [MirrorModel(), Equirectangular()])
def test_lookup_table_reproduces_every_rays_direction(projection):
    s = 128
    faces = faces_needed(projection.e_min, projection.e_max)
    # Each face pixel encodes its own column, row and face number.
    stack = np.zeros((len(faces) * s, s, 3), dtype=np.uint8)
    rows, cols = np.mgrid[0:s, 0:s]
    for k in range(len(faces)):
        stack[k * s : (k + 1) * s, :, 0] = cols
        stack[k * s : (k + 1) * s, :, 1] = rows
        stack[k * s : (k + 1) * s, :, 2] = 40 * k + 20
    map1, map2 = cube_lookup(projection, faces, s)
    out = cv2.remap(stack, map1, map2, cv2.INTER_NEAREST, borderMode=cv2.BORDER_CONSTANT)
    bearing, elevation, valid = projection.rays()
    sel = valid & np.all(out[..., :2] > 0, axis=-1) & np.all(out[..., :2] < s - 1, axis=-1)
    assert sel.mean() > 0.9 * valid.mean()
    k = (out[..., 2][sel].astype(int) - 20) // 40
    look = np.array([FACES[faces[i]][0] for i in k], dtype=float)
    x_ax = np.array([FACES[faces[i]][1] for i in k], dtype=float)
    y_ax = np.array([FACES[faces[i]][2] for i in k], dtype=float)
    uf = (out[..., 0][sel] + 0.5) / s * 2 - 1
    vf = 1 - (out[..., 1][sel] + 0.5) / s * 2
    d = look + uf[:, None] * x_ax + vf[:, None] * y_ax
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    ce = np.cos(elevation[sel])
    want = np.c_[ce * np.cos(bearing[sel]), ce * np.sin(bearing[sel]), np.sin(elevation[sel])]
    err = np.degrees(np.arccos(np.clip(np.sum(d * want, axis=1), -1, 1)))
    assert np.percentile(err, 99) < 90 / s  # within a face pixel (nearest-neighbour lookup)


# A grey room with one red panel on the east wall, centred on the x axis.
PANEL_ROOM = {
    "name": "panel-room",
    "bounds": [-1.5, -1.5, 1.5, 1.5],
    "floor_rgb": "grey",
    "wall_height": 0.8,
    "walls": [
        {"from": [-1.5, -1.5], "to": [1.5, -1.5], "rgb": "grey"},
        {"from": [1.5, -1.5], "to": [1.5, 1.5], "rgb": "grey"},
        {"from": [1.5, 1.5], "to": [-1.5, 1.5], "rgb": "grey"},
        {"from": [-1.5, 1.5], "to": [-1.5, -1.5], "rgb": "grey"},
    ],
    "boxes": [{"centre": [1.4, 0.0], "size": [0.1, 0.4, 0.8], "rgb": [1.0, 0.0, 0.0]}],
    "starts": [[0.0, 0.0, 0.0]],
}
QUIET = SimConfig(faults=FaultConfig.off())


def _render(heading: float, config: SimConfig = QUIET) -> np.ndarray:
    scene = scene_from_dict(PANEL_ROOM)
    with LabSimulator(scene, (0.0, 0.0, heading), seed=0, config=config) as sim:
        return sim.camera.render(sim.data).copy()


def _red(img: np.ndarray) -> np.ndarray:
    f = img.astype(int)
    return (f[..., 0] > 120) & (f[..., 1] < 60) & (f[..., 2] < 60)


@pytest.mark.parametrize("heading_deg", [0.0, 90.0, -135.0, 30.0])
def test_red_wall_at_its_azimuth_and_turning_with_heading(heading_deg):
    mirror = QUIET.mirror
    img = _render(math.radians(heading_deg))
    assert img.shape == (284, 384, 3)
    v, u = np.mgrid[0:284, 0:384]
    du, dv = u - mirror.centre[0], v - mirror.centre[1]
    r = np.hypot(du, dv)
    ring = (r >= 90) & (r <= 130)
    red = _red(img) & ring
    assert red.sum() > 50
    bearing = np.arctan2(-du[red], -dv[red])
    seen = math.degrees(np.angle(np.mean(np.exp(1j * bearing))))
    want = -heading_deg  # the panel is due east (world bearing 0)
    assert abs((seen - want + 180) % 360 - 180) < 1.5
    # The panel subtends atan(0.2 / 1.35) either side of its centre.
    spread = np.degrees(np.ptp(np.unwrap(bearing - math.radians(want))))
    assert spread == pytest.approx(2 * math.degrees(math.atan(0.2 / 1.35)), abs=3.0)
    assert not (_red(img) & (r > mirror.r_outer + 1)).any()


def test_red_wall_in_the_signature_sector_the_signatures_module_expects():
    from lostmetric.signatures import camera_signatures

    img = _render(0.0)
    sig = camera_signatures(img, QUIET.signature_config())
    redness = sig["red"][0] - sig["green"][0]
    # Forward is image up: image angle 270 degrees from +x towards +y (rows).
    want = 270.0 / (360.0 / 128)
    got = float(np.argmax(redness)) + 0.5
    assert abs(got - want) <= 2


def test_equirectangular_panel_column():
    cfg = replace(QUIET, projection="equirect")
    for heading in (0.0, 60.0):
        img = _render(math.radians(heading), cfg)
        assert img.shape == (128, 512, 3)
        cols = np.flatnonzero(_red(img).any(axis=0))
        centre = np.mean(cols)
        bearing = math.radians(-heading)
        want = (math.pi - bearing) / (2 * math.pi) * 512 - 0.5
        assert abs(centre - want) < 2


@pytest.mark.parametrize("projection", ["annulus", "equirect"])
def test_windowed_remap_equals_a_remap_of_the_whole_image(projection):
    cfg = replace(QUIET, projection=projection)
    scene = scene_from_dict(PANEL_ROOM)
    with LabSimulator(scene, (0.0, 0.0, 0.4), seed=0, config=cfg) as sim:
        camera = sim.camera
        stack = np.random.default_rng(0).integers(0, 256, camera._stack.shape, dtype=np.uint8)
        stack = stack.reshape(-1, camera.face_size, 3)
        map1, map2 = cube_lookup(cfg.image, camera.faces, camera.face_size)
        want = cv2.remap(stack, map1, map2, cv2.INTER_LINEAR, borderMode=cv2.BORDER_CONSTANT)
        dirty = np.full(want.shape, 77, dtype=np.uint8)  # a reused buffer, faulted before
        assert np.array_equal(camera.remap(stack, dirty), want)
        assert np.array_equal(camera.remap(stack), want)
        with pytest.raises(InputError, match="uint8"):
            camera.remap(stack, np.zeros((10, 10, 3), dtype=np.uint8))
    if projection == "annulus":
        rows, cols = camera._window
        assert (rows.stop - rows.start) * (cols.stop - cols.start) < 0.7 * want[..., 0].size


def test_renders_are_deterministic():
    assert np.array_equal(_render(0.3), _render(0.3))


def test_lighting_constant_by_default_and_variable_as_an_option():
    scene = scene_from_dict(PANEL_ROOM)
    means = {}
    for lighting in ("constant", "variable"):
        cfg = replace(QUIET, lighting=lighting, lighting_amplitude=0.3, lighting_period=600.0)
        with LabSimulator(scene, (0.0, 0.0, 0.0), seed=0, config=cfg) as sim:
            frames = []
            for t in (0.0, 150.0, 450.0):  # sin = 0, +1, -1
                sim._set_light(t)
                frames.append(sim.camera.render(sim.data).astype(float).mean())
        means[lighting] = frames
    assert means["constant"][0] == means["constant"][1] == means["constant"][2]
    dim, bright, dark = means["variable"]
    assert bright > dim * 1.05 > dark * 1.1


def test_variable_lighting_runs_in_chunks_equal_one_run():
    scene = scene_from_dict(PANEL_ROOM)
    cfg = replace(QUIET, lighting="variable", lighting_period=2.0)

    def frames(chunks):
        out = []
        with LabSimulator(scene, (0.0, 0.0, 0.0), seed=0, config=cfg) as sim:
            for n in chunks:
                sim.run(n, lambda i, f: out.append(f.copy()))
        return np.stack(out)

    one = frames([6])
    assert np.array_equal(one, frames([3, 3]))
    assert len({float(f.mean()) for f in one}) == 6
