"""Class-count grids, keys and seeds, map-scale readings."""

from __future__ import annotations

import pytest

from lostmetric.benchmark.config import (
    MAX_GRID_VALUES,
    MAX_N,
    Configuration,
    Method,
    Settings,
    config_key,
    derive_seed,
    geometric_grid,
    make_params,
    parse_n_grid,
    scaled_map,
)
from lostmetric.errors import InputError


@pytest.mark.parametrize(
    "low, high, count, expected",
    [
        (2, 32, 5, [2, 4, 8, 16, 32]),  # powers of two: geomspace gives 7.999999999999999
        (3, 300, 3, [3, 30, 300]),  # and 29.999999999999996: rounded, not truncated
        (1, 10, 10, list(range(1, 11))),  # every integer of the range
        (5, 5, 3, [5]),
        (1, 4, 10, [1, 2, 3, 4]),  # fewer integers than asked: all of them
    ],
)
@pytest.mark.timeout(60)  # a wrong stopping rule loops for ever on (1, 10, 10)
def test_geometric_grid_closed_forms(low, high, count, expected):
    assert geometric_grid(low, high, count) == expected


def test_geometric_grid_has_at_least_the_values_asked():
    for low, high, count in ((2, 400, 24), (1, 50, 30), (2, 20, 19), (7, 9, 3)):
        grid = geometric_grid(low, high, count)
        assert len(grid) >= min(count, high - low + 1)
        assert grid[0] == low and grid[-1] == high and grid == sorted(set(grid))


def test_parse_n_grid_limits():
    assert parse_n_grid(f"2,{MAX_N}") == [2, MAX_N]
    assert parse_n_grid("7,3,5") == [3, 5, 7]
    with pytest.raises(InputError):
        parse_n_grid(f"2,{MAX_N + 1}")
    with pytest.raises(InputError, match="at most"):
        parse_n_grid(",".join(str(i) for i in range(1, MAX_GRID_VALUES + 2)))
    assert len(parse_n_grid(",".join(str(i) for i in range(1, MAX_GRID_VALUES + 1)))) == (
        MAX_GRID_VALUES
    )
    for bad in ("0,5", "-1,5", "0"):
        with pytest.raises(InputError, match=">= 1"):
            parse_n_grid(bad)


def test_derive_seed_is_below_two_to_the_31():
    """Keys whose first 16 hex digits are large give seeds in [0, 2**31)."""
    for key in ("f" * 64, "8" + "0" * 63, "ffffffff80000000" + "0" * 48):
        assert 0 <= derive_seed(key) < 2**31
    assert derive_seed("ffffffffffffffff" + "0" * 48) == (2**64 - 1) % 2**31


def test_make_params_freezes_in_a_canonical_order():
    a = Method("hue", "gcs", make_params({"a": 1, "b": 2}))
    b = Method("hue", "gcs", make_params({"b": 2, "a": 1}))
    assert a == b and hash(a) == hash(b) and a.params == (("a", 1), ("b", 2))


def test_key_ignores_the_order_of_the_criteria_given():
    base = Settings()
    flipped = Settings(criteria=dict(reversed(list(base.criteria.items()))))
    m = Method("hue", "kmeans")
    assert config_key("fp", flipped, m, 5, 0) == config_key("fp", base, m, 5, 0)
    assert Configuration(m, 5, 0).fit_seed(flipped) == Configuration(m, 5, 0).fit_seed(base)


def test_scaled_map_refuses_a_zero_radius_or_area():
    for kw in ({"growth_radius": 0.0}, {"robot_area": 0.0}, {"growth_radius": -1.0}):
        for scale in ("robot", "spacing"):
            with pytest.raises(InputError, match="positive"):
                scaled_map(scale, 0.1, **kw)


def test_spacing_reading_grows_with_the_spacing():
    r1, a1 = scaled_map("spacing", 0.01)
    r2, a2 = scaled_map("spacing", 0.04)
    assert r2 == pytest.approx(4 * r1) and a2 == pytest.approx(16 * a1)


def test_settings_refuse_an_unknown_pose():
    with pytest.raises(InputError, match="pose"):
        Settings(pose="gps")
