"""Map-scale readings and the fewest-starts rule of the benchmark."""

from __future__ import annotations

import math

import numpy as np
import pytest

from lostmetric.benchmark.config import PIONEER_AREA_M2, SPACING_RADII, Settings, scaled_map
from lostmetric.errors import InputError
from lostmetric.inference_map import build_inference_map
from lostmetric.metric import choose_starts, evaluate_maps


def test_scaled_map_readings():
    assert scaled_map("robot", 0.9) == (None, PIONEER_AREA_M2)
    assert scaled_map("robot", 0.9, 0.5, 0.1) == (0.5, 0.1)
    r, a = scaled_map("spacing", 0.9)
    assert r == pytest.approx(SPACING_RADII * 0.9) and a == pytest.approx(math.pi * r**2)
    assert scaled_map("spacing", 0.9, growth_radius=2.0) == (2.0, pytest.approx(4 * math.pi))
    assert scaled_map("spacing", 0.9, 2.0, 0.5) == (2.0, 0.5)
    # The paper's robot: radius sqrt(0.0418 / pi) = 0.115 m, so the reading keeps robot areas.
    r, a = scaled_map("spacing", math.sqrt(PIONEER_AREA_M2 / math.pi) / SPACING_RADII)
    assert a == pytest.approx(PIONEER_AREA_M2, rel=1e-5)
    with pytest.raises(InputError, match="map scale must be"):
        scaled_map("metres", 1.0)
    with pytest.raises(InputError, match="do not move"):
        scaled_map("spacing", float("nan"))
    with pytest.raises(InputError, match="growth radius must be a positive"):
        scaled_map("spacing", 1.0, growth_radius=-1.0)


def test_settings_record_the_reading():
    d = Settings(map_scale="spacing", growth_radius=2.7, robot_area=22.9).to_dict()
    assert d["map_scale"] == "spacing" and d["min_starts"] == 300 and d["growth_radius"] == 2.7


def test_choose_starts_at_least():
    rng = np.random.default_rng(0)
    assert choose_starts(50, 0.1, rng).size == 5
    assert choose_starts(50, 0.1, rng, at_least=20).size == 20
    assert choose_starts(50, 0.1, rng, at_least=80).size == 50  # every location, no more
    # With the same count, the same draws: the fraction alone decides for large maps.
    a = choose_starts(5000, 0.1, np.random.default_rng(3), at_least=300)
    b = choose_starts(5000, 0.1, np.random.default_rng(3))
    np.testing.assert_array_equal(a, b)


def test_min_starts_shared_out_over_maps():
    maps = []
    for n in (40, 80):
        x = np.linspace(0, n * 0.05, n)
        maps.append(build_inference_map(np.c_[x, 0 * x], (np.arange(n) // 7) % 3))
    few = evaluate_maps(maps, start_fraction=0.1, seed=0)
    assert few.scores.size == 4 + 8
    more = evaluate_maps(maps, start_fraction=0.1, seed=0, min_starts=60)
    assert more.scores.size == 20 + 40  # in proportion to the map sizes
    every = evaluate_maps(maps, start_fraction=0.1, seed=0, min_starts=300)
    assert every.scores.size == 120  # fewer locations than asked: all of them
