"""The Lost Metric benchmark (paper section 3.2, equation 4) of inference maps and area graphs.

The criteria and equations (1)-(3) live in ``lostmetric.criteria`` (re-exported here); this
module scores localisation paths and pools them per benchmark.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from lostmetric.criteria import PIONEER_AREA_M2, LostCriteria, f_area, f_lost, f_steps
from lostmetric.errors import InputError, is_integer, is_real
from lostmetric.inference_map import AreaGraph, InferenceMap
from lostmetric.localisation import (
    MAX_BUDGET,
    MAX_STATES,
    LocalisationPath,
    check_question,
    localisation_paths,
    search_budget,
    searched_paths,
)

__all__ = [
    "MAX_STATES",
    "PIONEER_AREA_M2",
    "LostCriteria",
    "LostMetricResult",
    "choose_starts",
    "evaluate_graphs",
    "evaluate_maps",
    "f_area",
    "f_lost",
    "f_steps",
    "rmse",
    "score_paths",
    "start_count",
    "start_counts",
    "step_limit",
]


def rmse(scores: ArrayLike) -> float:
    """Equation (4): the root mean square of ``1 - f_lost`` over all localisation paths.

    0 is the best case and 1 the worst. ``scores`` are ``f_lost`` values in [0, 1], NaN for a
    lost path (scored 0); an empty set of paths or a score outside [0, 1] raises ``InputError``.
    """
    try:
        s = np.asarray(scores, dtype=float).ravel()
    except (TypeError, ValueError):
        raise InputError(f"scores must be numbers in [0, 1], got {scores!r:.60}") from None
    if s.size == 0:
        raise InputError("no localisation paths to score")
    bad = np.flatnonzero(~np.isnan(s) & ((s < 0) | (s > 1)))
    if bad.size:
        raise InputError(
            f"scores must be f_lost values in [0, 1] (NaN for lost), got {s[bad[0]]:g} at "
            f"path {bad[0]}"
        )
    s = np.where(np.isnan(s), 0.0, s)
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
        Each with the index of its map (``LocalisationPath.map``).
    n_areas : int
        Perception areas over all maps.
    criteria : LostCriteria
    question, mode : str
    max_states : int or None
        The explore search's budget per start (``None``: recorded paths, which do not search).
    """

    rmse: float
    scores: np.ndarray
    steps: np.ndarray
    area: np.ndarray
    paths: list[LocalisationPath]
    n_areas: int
    criteria: LostCriteria
    question: str = "where-was-i"
    mode: str = "explore"
    max_states: int | None = MAX_STATES

    @property
    def exhausted(self) -> int:
        """Paths whose search ran out of budget (``max_states``) and count as lost."""
        return sum(p.exhausted for p in self.paths)

    @property
    def map_index(self) -> np.ndarray:
        """Which map each path belongs to (``LocalisationPath.map``)."""
        return np.array([p.map for p in self.paths], dtype=int)

    @property
    def n_paths(self) -> int:
        """Localisation paths scored (start locations over all maps)."""
        return len(self.scores)

    @property
    def localised(self) -> np.ndarray:
        return np.isfinite(self.steps)

    @property
    def localised_fraction(self) -> float:
        """Share of the paths that localised (0 when there are none)."""
        return float(np.mean(self.localised)) if self.n_paths else 0.0

    @property
    def mean_steps(self) -> float | None:
        """Mean steps of the localised paths (``None`` when none localised)."""
        return float(np.mean(self.steps[self.localised])) if self.localised.any() else None

    @property
    def mean_area(self) -> float | None:
        """Mean area of the localised paths, robot-area units (``None`` when none localised)."""
        return float(np.mean(self.area[self.localised])) if self.localised.any() else None

    def __repr__(self) -> str:
        return (
            f"LostMetricResult(rmse={self.rmse:.4f}, n_paths={self.n_paths}, "
            f"localised_fraction={self.localised_fraction:.3f}, n_areas={self.n_areas}, "
            f"exhausted={self.exhausted}, question={self.question!r}, mode={self.mode!r})"
        )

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
            "max_states": self.max_states,
            "exhausted": self.exhausted,
            "criteria": self.criteria.as_dict(),
        }


def score_paths(
    paths: Sequence[LocalisationPath],
    criteria: LostCriteria,
    n_areas: int,
    question: str = "where-was-i",
    mode: str = "explore",
    max_states: int | None = MAX_STATES,
) -> LostMetricResult:
    """Score localisation paths with equation (3) and pool them with equation (4).

    Each path keeps the index of its map (``LocalisationPath.map``). ``max_states`` is the
    search budget the paths were found with, recorded in the result (``None`` for recorded
    paths).
    """
    steps = np.array([np.nan if p.steps is None else p.steps for p in paths], dtype=float)
    area = np.array([np.nan if p.area is None else p.area for p in paths], dtype=float)
    scores = f_lost(steps, area, criteria)
    return LostMetricResult(
        rmse(scores),
        scores,
        steps,
        area,
        list(paths),
        n_areas,
        criteria,
        question,
        mode,
        max_states,
    )


def _check_criteria(criteria: object) -> None:
    if not isinstance(criteria, LostCriteria):
        raise InputError(f"criteria must be a LostCriteria, got {type(criteria).__name__}")


def step_limit(criteria: LostCriteria, max_steps: int | None = None) -> int:
    """The localisation step limit: ``max_steps`` (an integer in [1, ``MAX_BUDGET``]) or the
    criteria's default."""
    if max_steps is None:
        return criteria.max_steps()
    try:
        value = int(max_steps)
    except (TypeError, ValueError, OverflowError):
        value = None
    if (
        value is None
        or isinstance(max_steps, bool)
        or value != max_steps
        or not 1 <= value <= MAX_BUDGET
    ):
        raise InputError(
            f"the step limit must be an integer from 1 to {MAX_BUDGET}, got {max_steps!r}"
        )
    return value


def evaluate_graphs(
    graphs: Sequence[AreaGraph],
    criteria: LostCriteria = LostCriteria(),
    question: str = "where-was-i",
    mode: str = "explore",
    starts: Sequence[Sequence[int]] | None = None,
    max_steps: int | None = None,
    threads: int | None = None,
    max_states: int = MAX_STATES,
    progress: Callable[[int], None] | None = None,
) -> LostMetricResult:
    """The Lost Metric of explicit area graphs, every area a start once unless ``starts`` is given.

    Parameters
    ----------
    graphs : sequence of AreaGraph
    criteria : LostCriteria
    question : {"where-was-i", "where-am-i"}
    mode : {"explore", "explore-best"}
        The fewest-steps walk or the walk with the highest ``f_lost``; area graphs have no
        recorded path.
    starts : sequence of sequences of int, optional
        Start area indices per graph.
    max_steps : int, optional
        Step limit; defaults to ``criteria.max_steps()``.
    threads : int, optional
        Threads of the explore search (default: the CPUs this process may use); the paths do not
        depend on it.
    max_states : int
        Search budget per start: a start whose search expands more states is lost and counted
        in ``LostMetricResult.exhausted``.
    progress : callable, optional
        Called with the number of starts whose paths are done, as parts of them are.
    """
    if mode not in ("explore", "explore-best"):
        check_question(question, mode)
        raise InputError(
            f"mode {mode!r} needs a recorded path; area graphs support 'explore' and "
            "'explore-best' only"
        )
    _check_criteria(criteria)
    _check_progress(progress)
    limit = step_limit(criteria, max_steps)
    budget = search_budget(max_states)
    graphs = _items(graphs, AreaGraph, "graphs", "evaluate_maps scores inference maps")
    if starts is not None:
        starts = list(starts)
        if len(starts) != len(graphs):
            raise InputError(
                f"starts must hold one sequence of start areas per graph: {len(graphs)} graphs, "
                f"{len(starts)} sequences"
            )
    paths: list[LocalisationPath] = []
    for g, graph in enumerate(graphs):
        start_areas = range(graph.n_areas) if starts is None else starts[g]
        found = searched_paths(
            graph,
            start_areas,
            mode,
            question,
            limit,
            criteria.band(),
            criteria,
            budget,
            threads,
            progress,
        )
        for p in found:
            p.map = g
        paths.extend(found)
    n_areas = sum(graph.n_areas for graph in graphs)
    return score_paths(paths, criteria, n_areas, question, mode, budget)


def _items(items: Any, kind: type, what: str, other: str) -> list:
    """``items`` as a list of ``kind``; `InputError` naming the first item that is not."""
    if isinstance(items, kind) or not hasattr(items, "__iter__"):
        raise InputError(
            f"{what} must be a sequence of {kind.__name__}, got {type(items).__name__}"
            + (" (pass [it])" if isinstance(items, kind) else "")
        )
    items = list(items)
    for i, item in enumerate(items):
        if not isinstance(item, kind):
            raise InputError(
                f"{what}[{i}] is a {type(item).__name__}, not an {kind.__name__} ({other})"
            )
    return items


def _check_progress(progress: object) -> None:
    if progress is not None and not callable(progress):
        raise InputError(f"progress must be a callable or None, got {type(progress).__name__}")


def choose_starts(
    n_locations: int, fraction: float, rng: np.random.Generator, at_least: int = 1
) -> np.ndarray:
    """A seeded random ``fraction`` of location indices (at least ``at_least``, one), sorted."""
    k = start_count(n_locations, fraction, at_least)
    return np.sort(rng.choice(n_locations, size=k, replace=False))


def start_count(n_locations: int, fraction: float, at_least: int = 1) -> int:
    """How many start locations ``choose_starts`` draws."""
    if not 0 < fraction <= 1:
        raise InputError(f"start fraction must be in (0, 1], got {fraction}")
    return min(n_locations, max(1, int(at_least), int(round(fraction * n_locations))))


def start_counts(sizes: Sequence[int], fraction: float, min_starts: int = 0) -> list[int]:
    """How many start locations `evaluate_maps` draws from each of maps of ``sizes`` locations:
    ``fraction`` of each, and at least ``min_starts`` over all of them, shared out in proportion
    to the sizes (every location when they hold fewer)."""
    total = sum(sizes)
    shares = [-(-min_starts * n // total) if min_starts > 0 else 1 for n in sizes]
    return [start_count(n, fraction, k) for n, k in zip(sizes, shares, strict=True)]


def evaluate_maps(
    maps: Sequence[InferenceMap],
    criteria: LostCriteria = LostCriteria(),
    question: str = "where-was-i",
    mode: str = "explore",
    start_fraction: float = 0.1,
    seed: int | None = 0,
    max_steps: int | None = None,
    min_starts: int = 0,
    threads: int | None = None,
    max_states: int = MAX_STATES,
    progress: Callable[[int], None] | None = None,
) -> LostMetricResult:
    """The Lost Metric benchmark of inference maps (paper section 6.1), pooled over the maps.

    Parameters
    ----------
    maps : sequence of InferenceMap
        One map a test run.
    criteria : LostCriteria
    question : {"where-was-i", "where-am-i"}
        Paper section 4; ``where-was-i`` is the paper's choice.
    mode : {"explore", "recorded", "explore-best"}
        ``explore`` takes the shortest localising walk through neighbouring areas (the one with
        the best area score among them); ``recorded`` follows the robot's own onward path;
        ``explore-best`` takes the localising walk with the highest ``f_lost`` (our other
        reading, docs/core.md).
    start_fraction : float
        Fraction of each map's locations used as start locations (the paper's 10%).
    seed : int, optional
        Seed of the start locations.
    max_steps : int, optional
        Step limit; defaults to the step count where ``f_steps`` falls below 1e-3.
    min_starts : int
        Fewest starts over all maps (all locations when they hold fewer), shared out in
        proportion to the maps' location counts.
    threads : int, optional
        Threads of the explore search (default: the CPUs this process may use); the paths do not
        depend on it.
    max_states : int
        Search budget per explore-mode start: a start whose search expands more states is lost
        and counted in ``LostMetricResult.exhausted``.
    progress : callable, optional
        Called with the number of start locations whose paths are done, as parts of them are;
        they number `start_counts` of the maps' location counts.

    Returns
    -------
    LostMetricResult
    """
    maps = _items(maps, InferenceMap, "maps", "evaluate_graphs scores area graphs")
    if len(maps) == 0:
        raise InputError("no maps to evaluate")
    _check_criteria(criteria)
    _check_progress(progress)
    if seed is not None and (not is_integer(seed) or seed < 0):
        raise InputError(f"seed must be a non-negative integer or None, got {seed!r}")
    if not is_real(start_fraction):
        raise InputError(f"start fraction must be a number in (0, 1], got {start_fraction!r}")
    if not is_integer(min_starts) or min_starts < 0:
        raise InputError(f"min_starts must be an integer >= 0, got {min_starts!r}")
    rng = np.random.default_rng(seed)
    limit = step_limit(criteria, max_steps)
    budget = search_budget(max_states)
    paths: list[LocalisationPath] = []
    counts = start_counts([imap.n_locations for imap in maps], start_fraction, min_starts)
    for m, imap in enumerate(maps):
        starts = choose_starts(imap.n_locations, start_fraction, rng, counts[m])
        found = localisation_paths(
            imap,
            starts,
            question=question,
            mode=mode,
            max_steps=limit,
            band=criteria.band(),
            threads=threads,
            max_states=budget,
            progress=progress,
            criteria=criteria,
        )
        for p in found:
            p.map = m
        paths.extend(found)
    n_areas = sum(imap.graph.n_areas for imap in maps)
    recorded = mode == "recorded"
    return score_paths(paths, criteria, n_areas, question, mode, None if recorded else budget)
