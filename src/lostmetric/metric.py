"""The Lost Metric function (paper section 3.2, equations 1-3) and its RMSE benchmark (equation 4).

Equation (2) as printed has its two conditions swapped: read literally, every area above ``t_w``
would take the first branch. The text says that ``[t_w, t_lambda]`` is the ideal range, that
``omega`` sets the tolerance below ``t_w`` and ``lambda`` the tolerance above ``t_lambda``, so this
module implements::

    f_area(y) = exp(-omega * (t_w - y))        if y < t_w
    f_area(y) = exp(-lambda * (y - t_lambda))  if y > t_lambda
    f_area(y) = 1                              otherwise

Infinite or undefined (NaN) steps or areas score 0 (an unlocalised path).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike

from lostmetric.errors import InputError

if TYPE_CHECKING:
    from lostmetric.inference_map import AreaGraph
    from lostmetric.localisation import LocalisationPath

PIONEER_AREA_M2 = 0.0418
"""Footprint of the paper's Pioneer robot, 418 cm², in square metres."""


@dataclass(frozen=True)
class LostCriteria:
    """The Lost Metric criteria (paper section 3.2); defaults are the paper's benchmark values.

    Parameters
    ----------
    omega : float
        Tolerance of areas below ``t_w`` (larger is stricter), per robot-area unit.
    lam : float
        Tolerance of areas above ``t_lambda`` (larger is stricter), per robot-area unit.
    t_w : float
        Smallest ideal localisation area, in robot-area units.
    t_lambda : float
        Largest ideal localisation area, in robot-area units.
    theta : float
        Tolerance of steps beyond ``t_theta``, in [0, 1]; 0 gives none.
    t_theta : float
        Largest ideal number of localisation steps.
    """

    omega: float = 5.0
    lam: float = 0.5
    t_w: float = 0.5
    t_lambda: float = 1.5
    theta: float = 0.9
    t_theta: float = 10.0

    def __post_init__(self) -> None:
        for field in dataclasses.fields(self):
            value = getattr(self, field.name)
            if not isinstance(value, int | float) or not math.isfinite(value):
                raise InputError(f"criterion {field.name} must be a finite number, got {value!r}")
        if self.omega < 0 or self.lam < 0:
            raise InputError("criteria omega and lambda must be >= 0")
        if not 0 <= self.theta <= 1:
            raise InputError(
                f"criterion theta must be in [0, 1] (f_steps lies in [0, 1]), got {self.theta:g}"
            )
        if self.t_w > self.t_lambda:
            raise InputError(
                f"criterion t_w ({self.t_w}) must not exceed t_lambda ({self.t_lambda})"
            )
        if self.t_theta < 1:
            raise InputError("criterion t_theta must be >= 1")

    ALIASES = {
        "lambda": "lam",
        "t_l": "t_lambda",
        "tw": "t_w",
        "tl": "t_lambda",
        "tt": "t_theta",
    }

    @classmethod
    def paper_figure4(cls) -> LostCriteria:
        """The illustrative parameters of the paper's Figure 4."""
        return cls(omega=5.0, lam=0.5, t_w=1.0, t_lambda=10.0, theta=0.9, t_theta=10.0)

    def with_overrides(self, overrides: Mapping[str, Any] | Iterable[str]) -> LostCriteria:
        """Return a copy with ``name=value`` overrides (``lambda`` is accepted for ``lam``)."""
        items: list[tuple[str, Any]] = []
        if isinstance(overrides, Mapping):
            items = list(overrides.items())
        else:
            for text in overrides:
                name, sep, value = str(text).partition("=")
                if not sep:
                    raise InputError(f"criteria override {text!r} is not of the form name=value")
                items.append((name.strip(), value.strip()))
        names = {f.name for f in dataclasses.fields(self)}
        changes = {}
        for name, value in items:
            key = self.ALIASES.get(name, name)
            if key not in names:
                raise InputError(f"unknown criterion {name!r}; known: {', '.join(sorted(names))}")
            try:
                changes[key] = float(value)
            except (TypeError, ValueError):
                raise InputError(f"criterion {name} must be a number, got {value!r}") from None
        return dataclasses.replace(self, **changes)

    def as_dict(self) -> dict[str, float]:
        """The criteria under the paper's names (``lambda`` for ``lam``)."""
        d = dataclasses.asdict(self)
        d["lambda"] = d.pop("lam")
        return d

    def max_steps(self, floor: float = 1e-3, cap: int = 1000) -> int:
        """The largest step count with ``f_steps >= floor`` (``cap`` if it never falls)."""
        t = math.floor(self.t_theta)
        if self.theta == 0:
            return t
        if self.theta >= 1:
            return cap
        extra = math.floor(math.log(floor) / math.log(self.theta) + 1e-9)
        return int(min(cap, t + extra))


def _array(x: ArrayLike) -> np.ndarray:
    return np.asarray(x, dtype=float)


def f_steps(x: ArrayLike, criteria: LostCriteria = LostCriteria()) -> np.ndarray:
    """Equation (1): the Localisation Steps function.

    Parameters
    ----------
    x : array_like
        Localisation steps (areas in the path, start included); ``inf`` or NaN for unlocalised.
    criteria : LostCriteria

    Returns
    -------
    numpy.ndarray
        Values in [0, 1].
    """
    x = _array(x)
    with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
        beyond = np.power(criteria.theta, np.maximum(x - criteria.t_theta, 0.0))
    out = np.where(x > criteria.t_theta, beyond, 1.0)
    return np.where(np.isfinite(x), np.clip(out, 0.0, 1.0), 0.0)


def f_area(y: ArrayLike, criteria: LostCriteria = LostCriteria()) -> np.ndarray:
    """Equation (2), with its conditions in the order the text describes.

    Parameters
    ----------
    y : array_like
        Localisation area, in robot-area units; ``inf`` or NaN for unlocalised.
    criteria : LostCriteria

    Returns
    -------
    numpy.ndarray
        Values in [0, 1]: 1 inside ``[t_w, t_lambda]``, decaying with ``omega`` below and
        ``lambda`` above.
    """
    y = _array(y)
    with np.errstate(over="ignore", invalid="ignore"):
        below = np.exp(-criteria.omega * (criteria.t_w - y))
        above = np.exp(-criteria.lam * (y - criteria.t_lambda))
    out = np.where(y < criteria.t_w, below, np.where(y > criteria.t_lambda, above, 1.0))
    return np.where(np.isfinite(y), np.clip(out, 0.0, 1.0), 0.0)


def f_lost(x: ArrayLike, y: ArrayLike, criteria: LostCriteria = LostCriteria()) -> np.ndarray:
    """Equation (3): the Lost Metric of a localisation path, ``f_steps(x) * f_area(y)``."""
    return f_steps(x, criteria) * f_area(y, criteria)


def rmse(scores: ArrayLike) -> float:
    """Equation (4): the root mean square of ``1 - f_lost`` over all localisation paths.

    0 is the best case and 1 the worst. An empty set of paths raises ``InputError``.
    """
    s = _array(scores).ravel()
    if s.size == 0:
        raise InputError("no localisation paths to score")
    s = np.where(np.isfinite(s), s, 0.0)
    return float(np.sqrt(np.mean((1.0 - s) ** 2)))


@dataclass
class LostMetricResult:
    """The Lost Metric benchmark value of one or more maps, pooled over their localisation paths.

    Attributes
    ----------
    rmse : float
        Equation (4).
    scores : numpy.ndarray
        ``f_lost`` of each path (0 for a lost one).
    steps, area : numpy.ndarray
        Steps and area (robot-area units) per path, NaN for a lost one.
    paths : list of LocalisationPath
    map_index : numpy.ndarray
        Which map each path belongs to.
    n_areas : int
        Perception areas over all maps.
    criteria : LostCriteria
    """

    rmse: float
    scores: np.ndarray
    steps: np.ndarray
    area: np.ndarray
    paths: list[LocalisationPath]
    map_index: np.ndarray
    n_areas: int
    criteria: LostCriteria
    question: str = "where-was-i"
    mode: str = "explore"

    @property
    def n_paths(self) -> int:
        return len(self.scores)

    @property
    def localised(self) -> np.ndarray:
        return np.isfinite(self.steps)

    @property
    def localised_fraction(self) -> float:
        return float(np.mean(self.localised)) if self.n_paths else 0.0

    @property
    def mean_steps(self) -> float | None:
        return float(np.mean(self.steps[self.localised])) if self.localised.any() else None

    @property
    def mean_area(self) -> float | None:
        return float(np.mean(self.area[self.localised])) if self.localised.any() else None

    def summary(self) -> dict[str, Any]:
        """The JSON summary (no per-path list)."""
        return {
            "rmse": self.rmse,
            "n_paths": self.n_paths,
            "localised_fraction": self.localised_fraction,
            "mean_steps": self.mean_steps,
            "mean_area": self.mean_area,
            "n_areas": self.n_areas,
            "question": self.question,
            "mode": self.mode,
            "criteria": self.criteria.as_dict(),
        }


def score_paths(
    paths: Sequence[LocalisationPath],
    criteria: LostCriteria,
    n_areas: int,
    map_index: ArrayLike | None = None,
    question: str = "where-was-i",
    mode: str = "explore",
) -> LostMetricResult:
    """Score localisation paths with equation (3) and pool them with equation (4)."""
    steps = np.array([np.nan if p.steps is None else p.steps for p in paths], dtype=float)
    area = np.array([np.nan if p.area is None else p.area for p in paths], dtype=float)
    scores = f_lost(steps, area, criteria)
    idx = np.zeros(len(paths), dtype=int) if map_index is None else np.asarray(map_index, int)
    return LostMetricResult(
        rmse(scores), scores, steps, area, list(paths), idx, n_areas, criteria, question, mode
    )


def step_limit(criteria: LostCriteria, max_steps: int | None = None) -> int:
    """The localisation step limit: ``max_steps`` (an integer >= 1) or the criteria's default."""
    if max_steps is None:
        return criteria.max_steps()
    if isinstance(max_steps, bool) or int(max_steps) != max_steps or max_steps < 1:
        raise InputError(f"the step limit must be an integer >= 1, got {max_steps!r}")
    return int(max_steps)


def evaluate_graphs(
    graphs: Sequence[AreaGraph],
    criteria: LostCriteria = LostCriteria(),
    question: str = "where-was-i",
    mode: str = "explore",
    starts: Sequence[Sequence[int]] | None = None,
    max_steps: int | None = None,
) -> LostMetricResult:
    """The Lost Metric of explicit area graphs, every area a start once unless ``starts`` is given.

    Parameters
    ----------
    graphs : sequence of AreaGraph
    criteria : LostCriteria
    question : {"where-was-i", "where-am-i"}
    mode : {"explore"}
        Area graphs have no recorded path, so only ``explore`` applies.
    starts : sequence of sequences of int, optional
        Start area indices per graph.
    max_steps : int, optional
        Step limit; defaults to ``criteria.max_steps()``.
    """
    from lostmetric.localisation import area_band, explore_paths

    if mode != "explore":
        raise InputError(f"mode {mode!r} needs a recorded path; area graphs support 'explore' only")
    limit = step_limit(criteria, max_steps)
    paths, index = [], []
    for g, graph in enumerate(graphs):
        start_areas = range(graph.n_areas) if starts is None else starts[g]
        found = explore_paths(
            graph, start_areas, question=question, max_steps=limit, band=area_band(criteria)
        )
        paths.extend(found)
        index.extend([g] * len(found))
    n_areas = sum(g.n_areas for g in graphs)
    return score_paths(paths, criteria, n_areas, index, question, mode)


def choose_starts(
    n_locations: int, fraction: float, rng: np.random.Generator, at_least: int = 1
) -> np.ndarray:
    """A seeded random ``fraction`` of location indices (at least ``at_least``, one), sorted."""
    if not 0 < fraction <= 1:
        raise InputError(f"start fraction must be in (0, 1], got {fraction}")
    k = min(n_locations, max(1, int(at_least), int(round(fraction * n_locations))))
    return np.sort(rng.choice(n_locations, size=k, replace=False))


def evaluate_maps(
    maps: Sequence[Any],
    criteria: LostCriteria = LostCriteria(),
    question: str = "where-was-i",
    mode: str = "explore",
    start_fraction: float = 0.1,
    seed: int | None = 0,
    max_steps: int | None = None,
    min_starts: int = 0,
) -> LostMetricResult:
    """The Lost Metric benchmark of inference maps (paper section 6.1), pooled over the maps.

    Parameters
    ----------
    maps : sequence of InferenceMap
        One map a test run.
    criteria : LostCriteria
    question : {"where-was-i", "where-am-i"}
        Paper section 4; ``where-was-i`` is the paper's choice.
    mode : {"explore", "recorded"}
        ``explore`` takes the shortest localising walk through neighbouring areas; ``recorded``
        follows the robot's own onward path.
    start_fraction : float
        Fraction of each map's locations used as start locations (the paper's 10%).
    seed : int, optional
        Seed of the start locations.
    max_steps : int, optional
        Step limit; defaults to the step count where ``f_steps`` falls below 1e-3.
    min_starts : int
        Fewest starts over all maps (all locations when they hold fewer), shared out in
        proportion to the maps' location counts.

    Returns
    -------
    LostMetricResult
    """
    from lostmetric.localisation import area_band, localisation_paths

    if len(maps) == 0:
        raise InputError("no maps to evaluate")
    rng = np.random.default_rng(seed)
    limit = step_limit(criteria, max_steps)
    paths, index = [], []
    total = sum(imap.n_locations for imap in maps)
    for m, imap in enumerate(maps):
        need = math.ceil(min_starts * imap.n_locations / total) if min_starts > 0 else 1
        starts = choose_starts(imap.n_locations, start_fraction, rng, need)
        found = localisation_paths(
            imap, starts, question=question, mode=mode, max_steps=limit, band=area_band(criteria)
        )
        for p in found:
            p.map = m
        paths.extend(found)
        index.extend([m] * len(found))
    n_areas = sum(imap.graph.n_areas for imap in maps)
    return score_paths(paths, criteria, n_areas, index, question, mode)
