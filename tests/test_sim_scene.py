"""Scenes of the simulated lab: file format, plan view, ideal classes and MJCF."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from lostmetric.errors import InputError
from lostmetric.sources.sim import BUILTIN_SCENES, ROBOT_AREA, ideal_classes, load_scene
from lostmetric.sources.sim.mjcf import scene_mjcf
from lostmetric.sources.sim.scene import obstacle_distance, scene_from_dict
from lostmetric.sources.sim.scene_gen import rooms_dict, starmaze_dict

ROOM = {
    "name": "room",
    "bounds": [-1.0, -1.0, 1.0, 1.0],
    "walls": [
        {"from": [-1, -1], "to": [1, -1], "rgb": "red"},
        {"from": [1, -1], "to": [1, 1], "rgb": [0.1, 0.2, 0.3]},
    ],
    "boxes": [{"centre": [0.5, 0.5], "size": [0.2, 0.4, 0.5], "rgb": "blue"}],
    "starts": [[0.0, 0.0, 90.0]],
}


def test_robot_footprint_is_the_papers_robot_area():
    assert ROBOT_AREA == pytest.approx(0.0418, rel=2e-3)


@pytest.mark.parametrize("name", BUILTIN_SCENES)
def test_builtin_scenes_load_and_compile(name):
    import mujoco

    scene = load_scene(name)
    model = mujoco.MjModel.from_xml_string(scene_mjcf(scene, tuple(scene.starts[0])))
    n_geoms = 1 + len(scene.solids) + sum(r.rgb is not None for r in scene.regions)
    robot_geoms = 6  # chassis, ballast, two casters, two wheels
    assert model.ngeom == n_geoms + robot_geoms
    assert len(scene.starts) >= 4
    assert all(len(p) >= 3 for p in scene.obstacles)


def test_essex_lab_is_about_four_square_metres_with_repeated_colours():
    scene = load_scene("essex-lab")
    assert 3.5 <= scene.floor_area <= 5.0
    colours = [s.rgb for s in scene.solids]
    assert len(set(colours)) < len(colours)


@pytest.mark.parametrize(
    ("name", "make"), [("starmaze", starmaze_dict), ("four-rooms", rooms_dict)]
)
def test_generated_scene_files_match_their_generators(name, make):
    scene = load_scene(name)
    assert scene.raw == json.loads(json.dumps(make()))


def test_starmaze_ideal_classes_centre_and_nine_arms():
    scene = load_scene("starmaze")
    arms = [r for r in scene.regions if r.id == 1]
    assert len(arms) == 9
    assert [r.id for r in scene.regions].count(0) == 1
    step = 2 * math.pi / 9
    base = 0.3 / math.sin(step / 2) * math.cos(step / 2)  # arms 0.6 m wide, 1.2 m long
    a = np.arange(9) * step
    in_arms = np.c_[(base + 0.6) * np.cos(a), (base + 0.6) * np.sin(a)]
    between = np.c_[1.6 * np.cos(a + step / 2), 1.6 * np.sin(a + step / 2)]
    labels = ideal_classes(scene, np.vstack([[0.0, 0.0], in_arms, between]))
    assert labels[0] == 0
    assert np.all(labels[1:10] == 1)
    assert np.all(labels[10:] == -1)


def test_obstacle_distance_closed_form():
    scene = scene_from_dict(ROOM)
    # Box spans x 0.4..0.6, y 0.3..0.7; east wall inner face at x = 0.975.
    pts = np.array([[0.0, 0.5], [0.5, 0.0], [0.5, 0.5], [0.2, 0.9]])
    got = obstacle_distance(scene, pts)
    assert got[0] == pytest.approx(0.4)
    assert got[1] == pytest.approx(0.3)
    assert got[2] == 0.0
    assert got[3] == pytest.approx(0.1)  # the bounds edge y = 1


def test_colours_and_starts_are_parsed():
    scene = scene_from_dict(ROOM)
    assert scene.solids[1].rgb == (0.1, 0.2, 0.3)
    assert scene.starts[0] == pytest.approx([0.0, 0.0, math.pi / 2])


@pytest.mark.parametrize(
    ("patch", "message"),
    [
        ({"walls": [{"from": [0, 0], "to": [0, 0]}]}, r"walls\[0\] has zero length"),
        ({"boxes": [{"centre": [0, 0], "size": [1, 1, 1], "rgb": "mauve"}]}, "unknown colour"),
        ({"regions": [{"id": 0, "points": [[0, 0], [1, 0], [0.2, 0.2], [0, 1]]}]}, "convex"),
        ({"starts": [[0.5, 0.5, 0]]}, "too close to an obstacle"),
        ({"bounds": [0, 0, -1, 1]}, "bounds must be"),
        ({"walls": [{"from": [0, "x"], "to": [1, 1]}]}, "finite number"),
    ],
)
def test_bad_scenes_raise_input_error(patch, message):
    with pytest.raises(InputError, match=message):
        scene_from_dict({**ROOM, **patch}, source="bad.json")


def test_bad_json_names_file_and_line(tmp_path):
    path = tmp_path / "scene.json"
    path.write_text('{\n "name": "x",\n "bounds": [0, 0, 1 1]\n}\n')
    with pytest.raises(InputError) as err:
        load_scene(path)
    assert err.value.source == str(path)
    assert err.value.where == "line 3 column 21"


def test_unknown_scene_name():
    with pytest.raises(InputError, match="built-in scenes"):
        load_scene("no-such-scene")
