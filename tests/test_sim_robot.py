"""The simulated robot: odometry from encoders, and the sonar wander in MuJoCo."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial import cKDTree

from lostmetric.sources.sim import (
    ROBOT_RADIUS,
    LabSimulator,
    OdometryNoise,
    RobotParams,
    SimConfig,
    load_scene,
)
from lostmetric.sources.sim.robot import corridor_clearance, integrate_odometry
from lostmetric.sources.sim.scene import obstacle_distance

P = RobotParams()
OFF = OdometryNoise.off()


def test_straight_line_odometry_is_exact():
    phi = np.linspace(0, 50, 101)
    enc = np.c_[phi, phi]
    pose = integrate_odometry(enc, (1.0, 2.0, math.pi / 2), P, OFF)
    assert pose[-1] == pytest.approx([1.0, 2.0 + 50 * P.wheel_radius, math.pi / 2])


@settings(max_examples=50, deadline=None)
@given(
    st.floats(-5.0, 5.0),
    st.floats(0.1, 5.0),
    st.integers(1, 40),
    st.floats(-math.pi, math.pi),
)
def test_constant_curvature_odometry_follows_the_exact_arc(curvature, length, n, theta0):
    # Wheel travel for arc length s and turn s * k: left s (1 - k b/2), right s (1 + k b/2).
    s = np.linspace(0, length, n + 1)
    half = P.wheel_base / 2
    enc = np.c_[s * (1 - curvature * half), s * (1 + curvature * half)] / P.wheel_radius
    pose = integrate_odometry(enc, (0.0, 0.0, theta0), P, OFF)
    th = theta0 + curvature * length
    if abs(curvature) < 1e-12:
        want = [length * math.cos(theta0), length * math.sin(theta0)]
    else:
        # (sin th - sin th0) / k and -(cos th - cos th0) / k without their cancellation at small k
        chord = 2.0 * math.sin(curvature * length / 2.0) / curvature
        mid = (th + theta0) / 2.0
        want = [chord * math.cos(mid), chord * math.sin(mid)]
    assert pose[-1, :2] == pytest.approx(want, abs=1e-9)
    assert pose[-1, 2] == pytest.approx(th)


def test_corridor_clearance_closed_form():
    r = ROBOT_RADIUS
    bearings = np.array([0.0, math.pi / 2, math.pi])
    assert corridor_clearance(np.array([0.5, 3.0, 3.0]), bearings, r) == pytest.approx(0.5)
    # An echo straight left never blocks a straight drive, however close.
    assert corridor_clearance(np.array([3.0, 0.01, 3.0]), bearings, r) == pytest.approx(3.0)
    # An echo at 30 degrees and centre distance d: met after d cos30 - sqrt(r^2 - (d sin30)^2).
    d = 0.2
    got = corridor_clearance(np.array([d - r]), np.array([math.radians(30)]), r)
    want = d * math.cos(math.radians(30)) - math.sqrt(r**2 - (d * 0.5) ** 2)
    assert got == pytest.approx(want)
    assert corridor_clearance(np.array([0.5]), np.array([0.0]), r, heading=math.pi) == math.inf


@pytest.fixture(scope="module")
def long_wander():
    """A 20-minute wander in essex-lab, physics only (no rendering)."""
    scene = load_scene("essex-lab")
    with LabSimulator(scene, tuple(scene.starts[0]), seed=7, render=False) as sim:
        record = sim.run(20 * 60 * 5)
    return scene, record


def _errors(record, noise: OdometryNoise, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    odom = integrate_odometry(
        record.encoders, tuple(record.all_truth[0]), P, replace(noise, seed=seed)
    )
    odom = odom[:: round(SimConfig().control_rate / SimConfig().frame_rate)][:-1]
    truth = record.all_truth
    dist = np.r_[0.0, np.cumsum(np.hypot(*np.diff(truth[:, :2], axis=0).T))]
    return dist, np.hypot(*(odom[:, :2] - truth[:, :2]).T)


def test_odometry_drift_is_near_zero_with_the_noise_off(long_wander):
    _, record = long_wander
    dist, err = _errors(record, OFF)
    assert dist[-1] > 100.0  # metres travelled in 20 minutes
    # Only MuJoCo's tiny wheel slip remains: under 0.5 % of the distance travelled.
    assert err.max() < 0.005 * dist[-1]
    assert err[: len(err) // 10].max() < 0.05


def test_odometry_drift_grows_with_distance(long_wander):
    _, record = long_wander
    noise = OdometryNoise()
    for seed in (0, 1, 2):
        dist, err = _errors(record, noise, seed)
        first = err[dist < dist[-1] / 10].mean()
        last = err[dist > 0.9 * dist[-1]].mean()
        assert last > 3 * first
    _, err_off = _errors(record, OFF)
    assert err.mean() > 2 * err_off.mean()
    worse = OdometryNoise(encoder_sigma=0.02, radius_error=(0.002, -0.002), base_error=0.005)
    _, err_worse = _errors(record, worse, 2)
    assert err_worse.mean() > 2 * err.mean()


def test_wander_never_enters_an_obstacle_and_covers_the_floor(long_wander):
    scene, record = long_wander
    xy = record.all_truth[:, :2]
    # Soft contacts may touch by a few millimetres, never more.
    assert obstacle_distance(scene, xy).min() > ROBOT_RADIUS - 0.005
    cell = 0.1
    x0, y0, x1, y1 = scene.bounds
    gx, gy = np.meshgrid(np.arange(x0 + cell / 2, x1, cell), np.arange(y0 + cell / 2, y1, cell))
    grid = np.c_[gx.ravel(), gy.ravel()]
    free = obstacle_distance(scene, grid) >= ROBOT_RADIUS
    visited = np.isfinite(cKDTree(xy).query(grid, distance_upper_bound=ROBOT_RADIUS)[0])
    coverage = (visited & free).sum() / free.sum()
    # Stated bound: a 20-minute wander passes within a robot radius of 80 % of the free
    # 10 cm cells (the centres a robot-sized disc can occupy).
    assert coverage >= 0.8


def test_wander_is_seeded():
    scene = load_scene("essex-lab")
    runs = []
    for seed in (3, 3, 4):
        with LabSimulator(scene, tuple(scene.starts[1]), seed=seed, render=False) as sim:
            runs.append(sim.run(300).all_truth)
    assert np.array_equal(runs[0], runs[1])
    assert not np.allclose(runs[0], runs[2])


def test_runs_in_chunks_equal_one_long_run():
    scene = load_scene("four-rooms")
    start = tuple(scene.starts[0])
    with LabSimulator(scene, start, seed=1, render=False) as sim:
        one = sim.run(200)
    with LabSimulator(scene, start, seed=1, render=False) as sim:
        parts = [sim.run(50) for _ in range(4)]
    assert np.array_equal(one.all_truth, np.concatenate([p.all_truth for p in parts]))


def test_wander_goes_through_the_doorways_of_the_repeated_rooms():
    from lostmetric.sources.sim import ideal_classes

    scene = load_scene("four-rooms")
    with LabSimulator(scene, tuple(scene.starts[0]), seed=2, render=False) as sim:
        record = sim.run(10 * 60 * 5)
    rooms = ideal_classes(scene, record.all_truth[:, :2])
    assert set(rooms.tolist()) == {0, 1, 2, 3}
    assert obstacle_distance(scene, record.all_truth[:, :2]).min() > ROBOT_RADIUS - 0.005
