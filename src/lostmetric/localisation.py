"""Localisation paths through an area graph (paper sections 3.2 and 4).

A robot lost in a Perception Area walks to neighbouring areas (revisits allowed) and sees the
class of each. A hypothesis is an area where a walk with the same class sequence could be now.

``where-was-i`` (the paper's choice)
    Localised after ``k`` areas when no walk from any *other* start area produces the same class
    sequence. Hypotheses are tracked as the set of current areas of all such walks; a hypothesis
    that reaches the robot's own current area can never be told apart from it again, so that
    walk is abandoned.
``where-am-i``
    Localised when every walk with that class sequence, from any start (the true one included),
    ends in the same area.

Steps ``x`` count the areas of the walk, the start included; the area ``y`` is the sum of the
sizes of the distinct areas visited, in robot-area units.

``explore`` mode searches breadth-first over states (current area, hypothesis set) for the
localising walk with the fewest steps; among equally short ones it takes the highest area score
(``f_area``), then the smaller area, then the first found. A state is not kept when an earlier
state at the same area has a subset of its hypotheses (a subset localises at least as soon); when
two walks reach the same state at the same step, the one with the better area score so far is
kept. A search that expands more than ``MAX_STATES`` states gives up and scores the start as lost,
flagged ``exhausted``. For where-was-i, a start whose search passes ``QUICK_STATES`` states is
searched again with a lower bound on the moves left (``bound=True``, see ``explore_paths``): the
same walks, fewer states; a start whose hypotheses need at least ``REFINE_DEPTH`` moves to be told
apart one at a time is first searched on a growing subset of its hypotheses, which proves most
lost starts lost and finds the fewest localising steps of the others cheaply. The search is
compiled with numba (``_explore_kernel``);
``explore_path_reference`` is its plain-Python twin and test oracle.
``recorded`` mode follows the robot's own onward path instead.
"""

from __future__ import annotations

import os
import threading
from collections.abc import Callable, Iterable, Sequence
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from typing import TypeVar

import numpy as np

from lostmetric import _explore_kernel as k
from lostmetric.arrays import unique_ints
from lostmetric.criteria import AreaBand, LostCriteria, f_steps
from lostmetric.errors import InputError, is_integer
from lostmetric.inference_map import AreaGraph, InferenceMap

QUESTIONS = ("where-was-i", "where-am-i")
MODES = ("explore", "recorded", "explore-best")
MAX_STATES = 20_000
"""The default search budget: states one start's explore search may expand before the start is
scored as lost and flagged ``exhausted`` (``max_states=`` of the searches and evaluations,
``--max-states`` on the command line, ``Settings.max_states`` in the benchmark)."""
MAX_BUDGET = 2**62
"""Largest search budget accepted (the compiled search counts states in 64-bit integers)."""
QUICK_STATES = 200
REFINE_STATES = MAX_STATES
"""States the subset searches of one start may expand before the plain bounded search takes over."""
REFINE_DEPTH = 9
"""Largest pair depth from which a start is searched on a subset of its hypotheses first. Measured
on the scaling recipe (docs/core.md, Localisation at scale): it pays on long walks and costs on
short ones; it never changes a walk."""
REFINE_JOIN = 8
"""Most followers of a round's walk that join the subset in the first round of that search (twice
as many each round after, the deepest first; 0: all at once). Joining all at once made the subset
nearly the whole class on the clean recipe maps' lost starts, so that each round cost about a
full search (docs/core.md, Localisation at scale); it never changes a walk."""
_EMPTY: frozenset[int] = frozenset()
CHUNKS_PER_THREAD = 32
"""Pieces of work per thread in a parallel search, so that a few hard starts do not leave a
thread idle (noisy 256,000-location recipe map, 2 threads: 17.2 s with 8, 16.5 s with 32, 16.4 s
with 128; `docs/core.md`)."""
SERIAL_WAVE = 4096
"""``_pair_rounds`` runs a round of fewer removed pairs than this in one call, not in threads."""
PROGRESS_PIECES = 64
"""With ``progress``, ``explore_paths`` searches its starts in at least this many pieces (as many
as there are starts, if fewer), so that progress is reported on one thread as well; the paths do
not depend on the pieces."""
_T = TypeVar("_T")
_R = TypeVar("_R")


@dataclass
class LocalisationPath:
    """One localisation path.

    Attributes
    ----------
    start_area : int
        Index of the area the robot is lost in.
    walk : tuple of int, optional
        The areas visited, start first; ``None`` when the robot did not localise.
    steps : int, optional
        Localisation steps ``x``: the number of areas in the walk, start included.
    area : float, optional
        Localisation area ``y``: the sizes of the distinct areas visited, robot-area units.
    start_index : int, optional
        The start location's index in its path (maps built from a path).
    map : int
        Index of the map among those evaluated together.
    exhausted : bool
        The search budget ran out: before a localising walk was found (the path is lost, ``walk``
        is ``None``), or, in ``explore-best``, before the best walk was proved best (``walk`` is
        the best found).
    """

    start_area: int
    walk: tuple[int, ...] | None
    steps: int | None
    area: float | None
    start_index: int | None = None
    map: int = 0
    exhausted: bool = False

    @property
    def localised(self) -> bool:
        return self.walk is not None


def check_question(question: str, mode: str | None = None) -> None:
    """`InputError` unless ``question`` (and ``mode``, if given) is one the search answers."""
    if question not in QUESTIONS:
        raise InputError(f"unknown question {question!r}; use one of {', '.join(QUESTIONS)}")
    if mode is not None and mode not in MODES:
        raise InputError(f"unknown mode {mode!r}; use one of {', '.join(MODES)}")


def search_budget(max_states: object) -> int:
    """``max_states`` as an int; ``InputError`` unless it is an integer in [1, ``MAX_BUDGET``]."""
    if not is_integer(max_states) or not 1 <= int(max_states) <= MAX_BUDGET:
        raise InputError(
            f"the search budget must be an integer from 1 to {MAX_BUDGET} states, "
            f"got {max_states!r}"
        )
    return int(max_states)


def _step(graph: AreaGraph, hypotheses: frozenset[int], code: int) -> frozenset[int]:
    nbc = graph.neighbours_by_class
    if len(hypotheses) == 1:
        (h,) = hypotheses
        return nbc[h].get(code, _EMPTY)
    return _EMPTY.union(*[nbc[h].get(code, _EMPTY) for h in hypotheses])


def _initial(graph: AreaGraph, start: int, question: str) -> frozenset[int]:
    same = graph.areas_by_class[int(graph.codes[start])]
    return same - {start} if question == "where-was-i" else same


def _done(hypotheses: frozenset[int], current: int, question: str) -> bool | None:
    """True when localised, None when never localisable along this walk, else False."""
    if question == "where-was-i":
        if not hypotheses:
            return True
        return None if current in hypotheses else False
    return len(hypotheses) == 1


def area_band(criteria: LostCriteria) -> AreaBand:
    """The area band of a ``LostCriteria``: the area tie-break preference of the search."""
    return criteria.band()


def _band_score(y: float, band: AreaBand | None) -> float:
    return -y if band is None else band.score(y)


def exhausted_effect(mode: str) -> str:
    """What an exhausted search does to its path under ``mode``, in words."""
    if mode == "explore-best":
        return (
            "count as lost, or, where the fewest-steps walk was found, keep the best walk found "
            "so far"
        )
    return "count as lost"


def usable_threads(threads: int | None = None) -> int:
    """``threads`` (an integer >= 1), or the CPUs this process may use when ``None``."""
    if threads is not None:
        if not is_integer(threads) or threads < 1:
            raise InputError(f"threads must be an integer >= 1, got {threads!r}")
        return int(threads)
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # not on Linux
        return max(1, os.cpu_count() or 1)


def _n_chunks(n: int, threads: int) -> int:
    return 1 if threads == 1 else max(1, min(n, threads * CHUNKS_PER_THREAD))


def _in_threads(fn: Callable[[_T], _R], pieces: Sequence[_T], threads: int) -> list[_R]:
    """``fn`` of each piece, in order; in ``threads`` threads (the kernels release the GIL)."""
    if threads == 1 or len(pieces) < 2:
        return [fn(p) for p in pieces]
    with ThreadPoolExecutor(max_workers=min(threads, len(pieces))) as pool:
        futures = [pool.submit(fn, p) for p in pieces]
        try:
            return [f.result() for f in futures]
        except BaseException:
            for f in futures:
                f.cancel()
            raise


def _first(done: int, status, steps, area, walks, walk_ptr) -> tuple[np.ndarray, ...]:
    """The results of the first ``done`` starts of an ``explore_span``."""
    return status[:done], steps[:done], area[:done], walks, walk_ptr[: done + 1]


def _bound_arrays(pairs: tuple, search: tuple, threads: int) -> tuple:
    """``_explore_kernel.bound_arrays``, its three parts in threads."""
    if threads == 1:
        return k.bound_arrays(pairs, search)
    lists, two, three = _in_threads(
        lambda part: (
            k.bound_lists(pairs[1], pairs[2], pairs[3], search[6])
            if part == 0
            else k.move_table(search, pairs[0], part)
        ),
        [0, 2, 3],
        threads,
    )
    return (pairs[0], pairs[1], *lists, two, three)


def _pair_depths(indptr, indices, codes, class_ptr, class_areas, threads: int) -> tuple:
    """``_explore_kernel.pair_depths``, its second and fourth phases on ranges in threads and its
    fifth round by round (``_pair_rounds``); the same arrays."""
    if threads == 1:
        return k.pair_depths(indptr, indices, codes, class_ptr, class_areas)
    n = codes.shape[0]
    phase1 = k.pair_masks(indptr, indices, codes, class_ptr, class_areas)
    cuts = np.linspace(0, n, _n_chunks(n, threads) + 1).astype(np.int64)
    found = _in_threads(
        lambda r: k.pair_candidates(
            r[0], r[1], indptr, indices, codes, class_ptr, class_areas, phase1
        ),
        list(zip(cuts[:-1], cuts[1:], strict=True)),
        threads,
    )
    ptr = np.zeros(n + 1, dtype=np.int64)
    ptr[1:] = np.cumsum(np.concatenate([f[0] for f in found]))
    idx = np.concatenate([f[1] for f in found])
    owner, slot = k.pair_slots(ptr, idx, indptr)
    witnesses = np.zeros(slot[-1], dtype=np.int32)
    depth = np.zeros(idx.shape[0], dtype=np.int64)
    cuts = np.linspace(0, idx.shape[0], _n_chunks(idx.shape[0], threads) + 1).astype(np.int64)
    _in_threads(
        lambda r: k.pair_witnesses(
            r[0], r[1], indptr, indices, codes, ptr, idx, owner, slot, witnesses, depth
        ),
        list(zip(cuts[:-1], cuts[1:], strict=True)),
        threads,
    )
    _pair_rounds(indptr, indices, codes, ptr, idx, owner, slot, witnesses, depth, threads)
    return phase1[0], ptr, idx, depth


def _pair_rounds(indptr, indices, codes, ptr, idx, owner, slot, witnesses, depth, threads: int):
    """``_explore_kernel.pair_rounds`` round by round, each round's removed pairs in threads by
    the range of their area (a witness count is only changed by the removed pairs of one area),
    rounds of under ``SERIAL_WAVE`` pairs in one call; the depths are the same."""
    wave = np.flatnonzero(depth == 3).astype(np.int64)
    cuts = ptr[np.linspace(0, ptr.shape[0] - 1, _n_chunks(ptr.shape[0], threads) + 1).astype(int)]
    level = 3
    while wave.size:
        args = (level, indptr, indices, codes, ptr, idx, owner, slot, witnesses, depth)
        if wave.size < SERIAL_WAVE:
            found = [k.pair_round(wave, *args)]
        else:
            at = np.searchsorted(wave, cuts)
            pieces = [(wave[a:b], args) for a, b in zip(at[:-1], at[1:], strict=True) if b > a]
            found = _in_threads(lambda piece: k.pair_round(piece[0], *piece[1]), pieces, threads)
        wave = unique_ints(np.concatenate(found))
        level += 1


def explore_path(
    graph: AreaGraph,
    start: int,
    question: str = "where-was-i",
    max_steps: int = 75,
    band: AreaBand | None = None,
    max_states: int = MAX_STATES,
    bound: bool = True,
) -> LocalisationPath:
    """The explore-mode localisation path from one start area (compiled search).

    Parameters
    ----------
    graph : AreaGraph
    start : int
        Start area index.
    question : {"where-was-i", "where-am-i"}
    max_steps : int
        Step limit; no localisation within it means the robot is lost.
    band : AreaBand, optional
        The area band of the Lost Criteria (``criteria.band()``): equally short walks are
        ranked by ``f_area`` of their area. Without it the smaller area wins.
    max_states : int
        Search budget: states expanded before the start is declared lost (``exhausted``).
    bound : bool
        Drop states that cannot localise within the step limit (see ``explore_paths``).
    """
    return explore_paths(graph, [start], question, max_steps, band, max_states, bound)[0]


def _class_order(graph: AreaGraph) -> tuple[np.ndarray, np.ndarray]:
    """The areas in class order (a stable sort of ``graph.codes``, int64) and where each class's
    areas start in it (``class_ptr``, one more entry than there are classes): the class lists of
    ``_explore_kernel``'s graph tuple and pair depths."""
    order = np.argsort(graph.codes, kind="stable").astype(np.int64)
    return order, np.searchsorted(graph.codes[order], np.arange(len(graph.class_values) + 1))


def explore_paths(
    graph: AreaGraph,
    starts: Iterable[int],
    question: str = "where-was-i",
    max_steps: int = 75,
    band: AreaBand | None = None,
    max_states: int = MAX_STATES,
    bound: bool = True,
    quick_states: int = QUICK_STATES,
    refine_states: int = REFINE_STATES,
    refine_depth: int = REFINE_DEPTH,
    refine_join: int = REFINE_JOIN,
    threads: int | None = None,
    progress: Callable[[int], None] | None = None,
) -> list[LocalisationPath]:
    """Explore-mode paths for many start areas; each distinct start is searched once.

    ``bound`` (where-was-i): a start whose search expands more than ``quick_states`` states is
    searched again under growing step limits, dropping states that cannot localise within the
    limit by the moves each hypothesis needs to be shaken off (``_explore_kernel.pair_depths``)
    or, with one or two moves left, by the classes all hypotheses can still follow. Once the pair
    depths exist, later starts skip the quick search. A start whose largest pair depth is at
    least ``refine_depth`` is first searched on a growing subset of its hypotheses
    (``_explore_kernel.explore_refined``, at most ``refine_states`` states; 0 turns it off), to
    which at most ``refine_join`` followers of each walk it finds are added in the first round,
    twice as many in each round after (0: all at once). The walks found are the same either way;
    fewer states are expanded, so fewer starts exhaust the budget.

    ``threads`` (default: the CPUs this process may use) compute the pair depths and search the
    starts that need them in parallel, each start independently: the paths do not depend on it.
    ``progress``, if given, is called with the number of ``starts`` (repeats counted) whose
    paths are done, each time a part of them is, from the searching thread.
    """
    check_question(question)
    max_states = search_budget(max_states)
    if isinstance(refine_join, bool) or not isinstance(refine_join, int | np.integer):
        raise InputError(f"refine_join must be an integer, not {refine_join!r}")
    if refine_join < 0:
        raise InputError(f"refine_join must be 0 (all at once) or more, not {refine_join}")
    q = k.WHERE_WAS_I if question == "where-was-i" else k.WHERE_AM_I
    n_threads = usable_threads(threads)
    indptr, indices = graph.csr
    codes = graph.codes
    band_arr = band.as_array() if band is not None else np.zeros(4)
    try:
        given = np.asarray(list(starts))
    except (TypeError, ValueError):
        raise InputError("start areas must be integer area indices") from None
    if given.size and (given.dtype.kind not in "iu" or given.ndim != 1):
        raise InputError(
            f"start areas must be a flat sequence of integer area indices, got {given.dtype} "
            f"of shape {given.shape}"
        )
    starts = given.astype(np.int64).reshape(-1)
    if starts.size and (starts.min() < 0 or starts.max() >= graph.n_areas):
        bad = starts[(starts < 0) | (starts >= graph.n_areas)][0]
        raise InputError(f"start area {bad} is not in the map")
    distinct, inverse, repeats = np.unique(starts, return_inverse=True, return_counts=True)
    weight = np.concatenate([[0], np.cumsum(repeats)])
    order, class_ptr = _class_order(graph)
    search = k.search_graph(indptr, indices, codes, graph.sizes, class_ptr, order)
    bounded = bool(bound) and q == k.WHERE_WAS_I
    settings = (
        q,
        int(max_steps),
        int(max_states),
        band_arr,
        band is not None,
        bounded,
        int(quick_states),
        int(refine_states),
        int(refine_depth),
        int(refine_join),
    )
    pairs, bounds = k.no_pairs()
    keys, have_pairs = 1, False
    local = threading.local()

    def span(piece: tuple[int, np.ndarray]) -> tuple[np.ndarray, ...]:
        first, chunk = piece
        if getattr(local, "keys", None) != keys:
            local.scratch, local.keys = k.search_scratch(search, keys), keys
        done, *out = k.explore_span(
            chunk, search, *settings, pairs, bounds, local.scratch, have_pairs
        )
        if progress is not None and done:
            progress(int(weight[first + done] - weight[first]))
        return _first(done, *out)

    # bounded: the plain searches first, in order, until a start needs the pair depths
    pieces = 1 if progress is None else PROGRESS_PIECES
    parts = []
    first = 0
    if bounded or distinct.size == 0:
        for chunk in np.array_split(distinct, max(1, min(pieces, distinct.size))):
            parts.append(span((first, chunk)))
            first += parts[-1][0].size
            if parts[-1][0].size < chunk.size:
                break
    rest = distinct[first:]
    if rest.size:
        if bounded:
            pairs = _pair_depths(indptr, indices, codes, class_ptr, order, n_threads)
            bounds = _bound_arrays(pairs, search, n_threads)
            keys, have_pairs = (class_ptr.shape[0] - 1) ** 2, True
        n_chunks = max(_n_chunks(rest.size, n_threads), min(pieces, rest.size))
        chunks = np.array_split(rest, n_chunks)
        offsets = first + np.concatenate([[0], np.cumsum([c.size for c in chunks])[:-1]])
        parts += _in_threads(span, list(zip(offsets.tolist(), chunks, strict=True)), n_threads)
    status = np.concatenate([p[0] for p in parts])
    steps = np.concatenate([p[1] for p in parts])
    area = np.concatenate([p[2] for p in parts])
    walks = np.concatenate([p[3][: p[4][-1]] for p in parts])
    walk_ptr = np.concatenate([[0], np.cumsum(np.concatenate([np.diff(p[4]) for p in parts]))])
    found: list[tuple[int, tuple[int, ...] | None, int | None, float | None, bool]] = []
    for i, s in enumerate(distinct.tolist()):
        if status[i] == 1:
            walk = tuple(walks[walk_ptr[i] : walk_ptr[i + 1]].tolist())
            found.append((s, walk, int(steps[i]), float(area[i]), False))
        else:
            found.append((s, None, None, None, bool(status[i] < 0)))
    return [
        LocalisationPath(s, w, x, y, exhausted=e)
        for s, w, x, y, e in (found[j] for j in inverse.tolist())
    ]


def explore_path_reference(
    graph: AreaGraph,
    start: int,
    question: str = "where-was-i",
    max_steps: int = 75,
    band: AreaBand | None = None,
    max_states: int = MAX_STATES,
) -> LocalisationPath:
    """Plain-Python twin of the compiled search, kept as its specification and test oracle."""
    check_question(question)
    sizes = graph.sizes.tolist()
    codes = graph.codes.tolist()
    h0 = _initial(graph, start, question)
    if max_steps < 1:
        return LocalisationPath(start, None, None, None)
    if _done(h0, start, question):
        return LocalisationPath(start, (start,), 1, sizes[start])
    # state: [area, hypotheses, visited, y, parent, layer]
    states = [[start, h0, frozenset((start,)), sizes[start], -1, 1]]
    at_area: dict[int, list[int]] = {start: [0]}
    lo, hi = 0, 1
    expanded = 0
    for steps in range(2, max_steps + 1):
        best = None
        for s in range(lo, hi):
            expanded += 1
            if expanded > max_states:
                return LocalisationPath(start, None, None, None, exhausted=True)
            a, hyp, visited, y = states[s][:4]
            for b in graph.adjacency[a]:
                h2 = _step(graph, hyp, codes[b])
                y2 = y if b in visited else y + sizes[b]
                verdict = _done(h2, b, question)
                if verdict:
                    sc = _band_score(y2, band)
                    if best is None or sc > best[0] or (sc == best[0] and y2 < best[1]):
                        best = (sc, y2, s, b)
                    continue
                if verdict is None or best is not None:
                    continue
                pruned = False
                for t in at_area.get(b, ()):
                    if states[t][1] <= h2:
                        if states[t][5] == steps and states[t][1] == h2:
                            st, sc = _band_score(states[t][3], band), _band_score(y2, band)
                            if sc > st or (sc == st and y2 < states[t][3]):
                                states[t][2:5] = [visited | {b}, y2, s]
                        pruned = True
                        break
                if not pruned:
                    at_area.setdefault(b, []).append(len(states))
                    states.append([b, h2, visited | {b}, y2, s, steps])
        if best is not None:
            walk = [best[3]]
            s = best[2]
            while s >= 0:
                walk.append(states[s][0])
                s = states[s][4]
            return LocalisationPath(start, tuple(reversed(walk)), steps, best[1])
        if len(states) == hi:
            break
        lo, hi = hi, len(states)
    return LocalisationPath(start, None, None, None)


BEST_TIE = 1e-12
"""Scores, and areas, closer than this are equal in ``explore-best``'s choice of walk (sums of
the same areas in another order differ in the last bits)."""


def _may_beat(score: float, x: int, y: float, best: tuple[float, int, float]) -> bool:
    """Whether a walk scored ``score`` with ``x`` steps and area ``y`` ranks above ``best``
    (score, steps, area): the higher score, then fewer steps, then the smaller area. With
    upper bounds for ``score`` and lower ones for ``x`` and ``y``: whether one could."""
    if score > best[0] + BEST_TIE:
        return True
    if score < best[0] - BEST_TIE:
        return False
    return x < best[1] or (x == best[1] and y < best[2] - BEST_TIE)


def explore_best_path(
    graph: AreaGraph,
    start: int,
    criteria: LostCriteria,
    question: str = "where-was-i",
    max_steps: int = 75,
    max_states: int = MAX_STATES,
    incumbent: LocalisationPath | None = None,
) -> LocalisationPath:
    """The localising walk from ``start`` with the highest ``f_lost`` (mode ``explore-best``).

    Among the walks that localise at their last area (and not before) within ``max_steps``, the
    highest ``f_lost = f_steps(x) f_area(y)`` wins, then the fewer steps, then the smaller
    area, then the first found breadth-first. Exact: a state is dropped only when its best
    completion cannot rank above the best walk found (``f_steps`` of one more step times the
    best ``f_area`` of an area at least its own), or when an earlier state at its area has a
    subset of its hypotheses and of its visited areas and an area of at least ``t_w`` (from
    there ``f_area`` only falls as the area grows, so that state's walks rank at least as high),
    or the same hypotheses and visited areas.

    Parameters
    ----------
    graph : AreaGraph
    start : int
        Start area index.
    criteria : LostCriteria
        The criteria the walk is scored by.
    question : {"where-was-i", "where-am-i"}
    max_steps : int
        Step limit.
    max_states : int
        Search budget (states expanded). A start that needs more keeps the best walk found so
        far, at least ``incumbent``, flagged ``exhausted``; with none found it is lost.
    incumbent : LocalisationPath, optional
        A localising walk of this start already known (the fewest-steps one of
        ``explore_paths``): the search starts from its score and returns it unless a walk ranks
        above it.
    """
    check_question(question)
    if not isinstance(criteria, LostCriteria):
        raise InputError(f"explore-best needs LostCriteria, got {type(criteria).__name__}")
    if not is_integer(start) or not 0 <= int(start) < graph.n_areas:
        raise InputError(f"start area {start!r} is not in the map")
    start = int(start)
    max_states = search_budget(max_states)
    sizes = graph.sizes.tolist()
    codes = graph.codes.tolist()
    band = criteria.band()
    t_w = band.t_w
    limit = int(max_steps)
    steps_score = f_steps(np.arange(limit + 2, dtype=float), criteria).tolist()

    def area_bound(y: float) -> float:
        return 1.0 if y <= band.t_lambda else band.score(y)

    h0 = _initial(graph, start, question)
    if limit < 1:
        return LocalisationPath(start, None, None, None)
    if _done(h0, start, question):
        return LocalisationPath(start, (start,), 1, sizes[start])
    best: tuple[float, int, float] | None = None
    best_walk: tuple[int, ...] | None = incumbent.walk if incumbent is not None else None
    if incumbent is not None and incumbent.walk is not None:
        if incumbent.steps is None or incumbent.area is None or incumbent.walk[0] != start:
            raise InputError(f"the incumbent is not a localised path from start area {start}")
        best = (
            steps_score[incumbent.steps] * band.score(incumbent.area),
            incumbent.steps,
            incumbent.area,
        )
    best_at: tuple[int, int] | None = None
    # state: (area, hypotheses, visited, y, parent)
    states = [(start, h0, frozenset((start,)), float(sizes[start]), -1)]
    at_area: dict[int, list[int]] = {start: [0]} if sizes[start] >= t_w else {}
    seen = {(start, h0, states[0][2])}
    layer = [0]
    expanded = 0
    exhausted = False
    for steps in range(2, limit + 1):
        if best is not None and not _may_beat(steps_score[steps], steps, 0.0, best):
            break
        nxt: list[int] = []
        for s in layer:
            a, hyp, visited, y, _ = states[s]
            if best is not None and not _may_beat(
                steps_score[steps] * area_bound(y), steps, y, best
            ):
                continue
            expanded += 1
            if expanded > max_states:
                exhausted = True
                break
            for b in graph.adjacency[a]:
                h2 = _step(graph, hyp, codes[b])
                new = b not in visited
                y2 = y + sizes[b] if new else y
                verdict = _done(h2, b, question)
                if verdict:
                    f = steps_score[steps] * band.score(y2)
                    if best is None or _may_beat(f, steps, y2, best):
                        best, best_at = (f, steps, y2), (s, b)
                    continue
                if verdict is None:
                    continue
                if best is not None and not _may_beat(
                    steps_score[steps + 1] * area_bound(y2), steps + 1, y2, best
                ):
                    continue
                v2 = visited | {b} if new else visited
                if (b, h2, v2) in seen or any(
                    states[t][1] <= h2 and states[t][2] <= v2 for t in at_area.get(b, ())
                ):
                    continue
                seen.add((b, h2, v2))
                if y2 >= t_w:
                    at_area.setdefault(b, []).append(len(states))
                nxt.append(len(states))
                states.append((b, h2, v2, y2, s))
        if exhausted or not nxt:
            break
        layer = nxt
    if best_at is not None:
        s, b = best_at
        walk = [b]
        while s >= 0:
            walk.append(states[s][0])
            s = states[s][4]
        best_walk = tuple(reversed(walk))
    if best is None or best_walk is None:
        return LocalisationPath(start, None, None, None, exhausted=exhausted)
    return LocalisationPath(start, best_walk, best[1], best[2], exhausted=exhausted)


def explore_best_paths(
    graph: AreaGraph,
    starts: Iterable[int],
    criteria: LostCriteria,
    question: str = "where-was-i",
    max_steps: int = 75,
    max_states: int = MAX_STATES,
    threads: int | None = None,
    progress: Callable[[int], None] | None = None,
) -> list[LocalisationPath]:
    """``explore-best`` paths for many start areas: the localising walk with the highest
    ``f_lost`` of each (``explore_best_path``), each distinct start searched once.

    The fewest-steps walks of ``explore_paths`` (compiled, in ``threads``) come first; a start
    whose fewest-steps walk has more than one area is then searched for a walk that ranks above
    it (plain Python, one thread): a higher score, or as high with fewer steps or less area. A
    start that localises in no walk, or whose first search exhausts the budget, is lost as in
    ``explore_paths``; one whose second search exhausts it keeps the best walk found, flagged
    ``exhausted``. ``progress`` is called with the number of ``starts`` (repeats counted) whose
    paths are done.
    """
    check_question(question)
    if not isinstance(criteria, LostCriteria):
        raise InputError(f"explore-best needs LostCriteria, got {type(criteria).__name__}")
    max_states = search_budget(max_states)
    fewest = explore_paths(
        graph, starts, question, max_steps, criteria.band(), max_states, threads=threads
    )
    best: dict[int, LocalisationPath] = {}
    for i, path in enumerate(fewest):
        s = path.start_area
        if s not in best:
            if path.steps is None or path.area is None or path.steps == 1:
                best[s] = path
            else:
                best[s] = explore_best_path(
                    graph, s, criteria, question, max_steps, max_states, incumbent=path
                )
        if progress is not None and (i + 1) % 64 == 0:
            progress(64)
    if progress is not None and len(fewest) % 64:
        progress(len(fewest) % 64)
    return [
        LocalisationPath(s, b.walk, b.steps, b.area, exhausted=b.exhausted)
        for s, b in ((p.start_area, best[p.start_area]) for p in fewest)
    ]


def searched_paths(
    graph: AreaGraph,
    starts: Iterable[int],
    mode: str,
    question: str = "where-was-i",
    max_steps: int = 75,
    band: AreaBand | None = None,
    criteria: LostCriteria | None = None,
    max_states: int = MAX_STATES,
    threads: int | None = None,
    progress: Callable[[int], None] | None = None,
) -> list[LocalisationPath]:
    """The paths of a searching ``mode`` from ``starts``: ``explore`` (``explore_paths``, the
    area ``band`` breaking ties) or ``explore-best`` (``explore_best_paths``, by ``criteria``)."""
    if mode == "explore-best":
        if criteria is None:
            raise InputError("mode 'explore-best' needs the criteria its walks are scored by")
        return explore_best_paths(
            graph, starts, criteria, question, max_steps, max_states, threads, progress
        )
    if mode != "explore":
        check_question(question, mode)
        raise InputError(f"mode {mode!r} does not search")
    return explore_paths(
        graph, starts, question, max_steps, band, max_states, threads=threads, progress=progress
    )


def recorded_path(
    graph: AreaGraph,
    onward: Sequence[int],
    question: str = "where-was-i",
    max_steps: int = 75,
    begin: int = 0,
) -> LocalisationPath:
    """Follow a recorded sequence of areas from ``onward[begin]`` until localised.

    Consecutive repeats of an area are one step. If the sequence ends first, or the robot's own
    walk merges with a hypothesis (``where-was-i``), or the step limit passes, it is lost.
    """
    check_question(question)
    codes = graph.codes
    start = int(onward[begin])
    hyp = _initial(graph, start, question)
    walk = [start]
    visited = {start}
    nxt_at = begin + 1
    while True:
        verdict = _done(hyp, walk[-1], question)
        if verdict:
            area = float(graph.sizes[sorted(visited)].sum())
            return LocalisationPath(start, tuple(walk), len(walk), area)
        if verdict is None or len(walk) >= max_steps:
            break
        while nxt_at < len(onward) and int(onward[nxt_at]) == walk[-1]:
            nxt_at += 1
        if nxt_at >= len(onward):
            break
        nxt = int(onward[nxt_at])
        walk.append(nxt)
        visited.add(nxt)
        hyp = _step(graph, hyp, int(codes[nxt]))
    return LocalisationPath(start, None, None, None)


def localisation_paths(
    imap: InferenceMap,
    start_locations: Iterable[int],
    question: str = "where-was-i",
    mode: str = "explore",
    max_steps: int = 75,
    band: AreaBand | None = None,
    threads: int | None = None,
    max_states: int = MAX_STATES,
    progress: Callable[[int], None] | None = None,
    criteria: LostCriteria | None = None,
) -> list[LocalisationPath]:
    """Localisation paths from start locations of an inference map.

    Parameters
    ----------
    imap : InferenceMap
    start_locations : iterable of int
        Location indices along the map's path.
    question : {"where-was-i", "where-am-i"}
    mode : {"explore", "recorded", "explore-best"}
        The fewest-steps walk (``explore_paths``), the robot's own onward path
        (``recorded_path``) or the walk with the highest ``f_lost`` (``explore_best_paths``).
    max_steps : int
    band : AreaBand, optional
        Area tie-break preference (``criteria.band()``), explore mode.
    threads : int, optional
        Threads of the explore search (``explore_paths``).
    max_states : int
        Search budget of each explore-mode start (``MAX_STATES``); recorded paths do not search.
    progress : callable, optional
        Called with the number of start locations whose paths are done, as parts of them are
        (``explore_paths``); recorded paths report all at once.
    criteria : LostCriteria, optional
        The criteria the walks are scored by; needed by ``explore-best``.
    """
    check_question(question, mode)
    starts = np.asarray(list(start_locations), dtype=np.int64)
    if starts.size and (starts.min() < 0 or starts.max() >= imap.n_locations):
        raise InputError("a start location index is outside the path")
    areas = imap.location_area
    if mode != "recorded":
        paths = searched_paths(
            imap.graph,
            areas[starts].tolist(),
            mode,
            question,
            max_steps,
            band,
            criteria,
            max_states,
            threads,
            progress,
        )
    else:
        seq, where = _collapsed(areas)
        paths = [
            recorded_path(imap.graph, seq, question, max_steps, int(where[i]))
            for i in starts.tolist()
        ]
        if progress is not None and paths:
            progress(len(paths))
    for p, i in zip(paths, starts.tolist(), strict=True):
        p.start_index = i
    return paths


def _collapsed(areas: np.ndarray) -> tuple[list[int], np.ndarray]:
    """The path's area sequence with consecutive repeats removed, and each location's position."""
    change = np.ones(len(areas), dtype=bool)
    change[1:] = areas[1:] != areas[:-1]
    return areas[change].tolist(), np.cumsum(change) - 1
