"""The demo wander: a synthetic classified path in a small room, and its Lost Metric.

Used by ``lostmetric demo``, the tests and the benchmarks. It sits at the metric layer: it
builds an inference map from the path and scores it.
"""

from __future__ import annotations

import numpy as np

from lostmetric.criteria import PIONEER_AREA_M2, LostCriteria
from lostmetric.inference_map import build_inference_map
from lostmetric.metric import MAX_STATES, LostMetricResult, evaluate_maps

DEMO_START_FRACTION = 0.1
"""Share of the demo wander's locations used as localisation starts."""


def demo_path(
    n: int = 3000, seed: int = 0, n_classes: int = 12, side: float = 2.0, noise: float = 0.1
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """A synthetic classified wander in a ``side`` × ``side`` m room, for demos and benchmarks.

    The robot wanders at about 0.3 m/s sampled at 5 Hz, bouncing off the walls; the class of a
    location is the colour of the nearest of ``n_classes`` random landmarks (so colours repeat
    across the room), flipped to a random class with probability ``noise``.

    Parameters
    ----------
    n : int
        Number of locations.
    seed : int
        Seed of the wander, the landmarks and the label noise.
    n_classes : int
        Number of landmark colours (perception classes).
    side : float
        Side of the square room in metres.
    noise : float
        Probability that a location's class is replaced by a random one.

    Returns
    -------
    t : numpy.ndarray
        Times in seconds, shape ``(n,)``.
    xy : numpy.ndarray
        Positions in metres, shape ``(n, 2)``.
    theta : numpy.ndarray
        Headings in radians in ``(-pi, pi]``, shape ``(n,)``.
    labels : numpy.ndarray
        Integer classes, shape ``(n,)``.
    """
    rng = np.random.default_rng(seed)
    dt, speed = 0.2, 0.3
    xy = np.empty((n, 2))
    theta = np.empty(n)
    p = np.array([side / 2, side / 2])
    heading = rng.uniform(-np.pi, np.pi)
    for i in range(n):
        heading += rng.normal(0, 0.35)
        step = speed * dt * np.array([np.cos(heading), np.sin(heading)])
        q = p + step
        for k in range(2):
            if not 0.12 <= q[k] <= side - 0.12:
                heading = np.pi - heading if k == 0 else -heading
                q = p
        p = q
        xy[i] = p
        theta[i] = heading
    landmarks = rng.uniform(0, side, (3 * n_classes, 2))
    colour = rng.integers(0, n_classes, len(landmarks))
    nearest = np.argmin(((xy[:, None, :] - landmarks[None]) ** 2).sum(-1), axis=1)
    labels = colour[nearest]
    flip = rng.random(n) < noise
    labels[flip] = rng.integers(0, n_classes, int(flip.sum()))
    return np.arange(n) * dt, xy, np.angle(np.exp(1j * theta)), labels


def evaluate_demo(
    xy: np.ndarray,
    labels: np.ndarray,
    criteria: LostCriteria | None = None,
    question: str = "where-was-i",
    mode: str = "explore",
    start_seed: int = 0,
    max_steps: int | None = None,
    threads: int | None = None,
    max_states: int = MAX_STATES,
    robot_area: float = PIONEER_AREA_M2,
) -> LostMetricResult:
    """The Lost Metric of a demo wander, as ``lostmetric demo`` reports it.

    Parameters
    ----------
    xy, labels : numpy.ndarray
        Positions in metres and classes, as returned by `demo_path`.
    criteria : LostCriteria, optional
        Default: the paper's values.
    question : str
        ``where-was-i`` or ``where-am-i``.
    mode : str
        ``explore`` or ``recorded``.
    start_seed : int
        Seed of the start locations (a `DEMO_START_FRACTION` share of the locations).
    max_steps : int, optional
        Step limit; default where ``f_steps`` falls below 1e-3.
    threads : int, optional
        Threads of the explore search (default: the CPUs this process may use).
    max_states : int
        Search budget per start (see `lostmetric.metric.evaluate_maps`).
    robot_area : float
        Robot footprint in square metres: the area unit and, through its radius, the growth
        radius (default the Pioneer's).

    Returns
    -------
    LostMetricResult
        The pooled result of the one map (exact geometry).
    """
    imap = build_inference_map(xy, labels, robot_area=robot_area)
    return evaluate_maps(
        [imap],
        LostCriteria() if criteria is None else criteria,
        question,
        mode,
        DEMO_START_FRACTION,
        start_seed,
        max_steps,
        threads=threads,
        max_states=max_states,
    )
