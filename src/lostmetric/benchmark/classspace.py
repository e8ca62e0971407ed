"""The paper's benchmark (section 6, Figure 8, Table 2): a search of the class space per method.

For every method (signature type x perception module), every ``N`` of a coarse grid and every
seed, one configuration is computed (see :func:`lostmetric.benchmark.evaluate.run_task`) unless
the results store already holds it. Each method's curve is then refined around its minimum
(:func:`next_probe`: golden-section steps on the seed-mean RMSE down to single-class resolution,
and extension of the range while the minimum sits at an end). Table 2 gives, per method, the
``N`` of lowest RMSE (mean over seeds) with a bootstrap interval over localisation paths, the
classes the module really used, and its failed configurations, and compares the best method with
the runner-up on the same (paired) paths.
"""

from __future__ import annotations

import math
import os
import time
import warnings
from collections import defaultdict
from collections.abc import Sequence
from dataclasses import dataclass, field, replace

import numpy as np

from lostmetric.benchmark.config import (
    Configuration,
    Method,
    Settings,
    geometric_grid,
    make_params,
)
from lostmetric.benchmark.datasets import ResolvedDataset, resolve_dataset
from lostmetric.benchmark.evaluate import Task, run_task
from lostmetric.benchmark.execution import run_tasks
from lostmetric.benchmark.stats import PairedComparison, bootstrap_rmse, paired_comparison
from lostmetric.benchmark.store import ConfigResult, ResultStore
from lostmetric.errors import GrowthRadiusWarning, InputError, counted, is_integer
from lostmetric.inference_map import radius_mismatch, robot_radius
from lostmetric.localisation import exhausted_effect
from lostmetric.perception.plugins import (
    MODULES,
    is_deterministic,
    make_module,
    min_classes,
    resolve_module,
)
from lostmetric.signatures import PAPER_SIGNATURE_TYPES

DEFAULT_GRID = geometric_grid(2, 400, 10)
"""The default coarse class-space grid: 10 geometric steps from 2 to 400 classes."""

MIN_REFINE_N = 2
"""Smallest N the refinement tries (one class makes a map of one area per run)."""

GOLDEN = 0.381966
"""Golden-section fraction (2 - phi): where a probe goes inside the larger side of a bracket."""

DEFAULT_SEEDS = 3
"""Default seeds per ``N`` for stochastic modules."""

TABLE2_COLUMNS = (
    "signature",
    "module",
    "best_n",
    "rmse",
    "ci_low",
    "ci_high",
    "localised_fraction",
    "n_used",
    "at_edge",
    "failed",
    "first_failure",
    "skipped",
)
CURVE_COLUMNS = ("signature", "module", "n", "seed", "rmse", "n_used", "stage")


@dataclass(frozen=True)
class MethodSummary:
    """One Table 2 cell: a method's lowest RMSE over the class space.

    Attributes
    ----------
    best_n : int or None
        Number of classes of the lowest mean RMSE (ties go to the smaller ``N``); ``None`` when
        every configuration of the method failed.
    rmse : float
        That RMSE, mean over seeds (NaN when all failed).
    ci_low, ci_high : float
        95% bootstrap interval over localisation paths.
    localised_fraction : float
        Fraction of localised paths at ``best_n`` (mean over seeds).
    keys : tuple of str
        Keys of the stored results at ``best_n`` (one per seed).
    n_used : float
        Distinct classes the fitted module assigned on the test runs at ``best_n`` (mean over
        seeds): N is only the most classes a module may make.
    at_edge : bool
        ``best_n`` is the smallest or the largest ``N`` computed for the method, so the true
        minimum may lie outside the searched range.
    failed : int
        Configurations of the method that failed.
    first_failure : str
        The reason of the first failed configuration (smallest ``N``, then seed), or "".
    skipped : int
        Configurations not run because they are impossible: ``N`` at or above the training
        size, or below the smallest ``N`` the module accepts (its ``min_classes``).
    """

    signature: str
    module: str
    best_n: int | None
    rmse: float
    ci_low: float
    ci_high: float
    localised_fraction: float
    keys: tuple[str, ...]
    n_used: float = math.nan
    at_edge: bool = False
    failed: int = 0
    first_failure: str = ""
    skipped: int = 0

    @property
    def label(self) -> str:
        return f"{self.signature}/{self.module}"

    @property
    def ok(self) -> bool:
        """Whether any configuration of the method succeeded."""
        return self.best_n is not None

    def row(self) -> dict:
        row = {c: getattr(self, c) for c in TABLE2_COLUMNS}
        row["best_n"] = "" if self.best_n is None else self.best_n
        return row


@dataclass
class BenchmarkRun:
    """Everything one benchmark produced (inputs, results, Table 2 and the comparison)."""

    dataset: ResolvedDataset
    settings: Settings
    methods: list[Method]
    n_grid: list[int]
    seeds: int
    results: list[ConfigResult]
    table: list[MethodSummary]
    comparison: PairedComparison | None
    computed: int = 0
    skipped: int = 0
    seconds: float = 0.0
    options: dict = field(default_factory=dict)
    impossible: list[Configuration] = field(default_factory=list)
    impossible_reason: str = ""
    refine: bool = True
    grid_keys: frozenset = frozenset()

    def __repr__(self) -> str:
        best = self.best
        top = "None" if best is None else f"{best.label!r} (N={best.best_n}, rmse={best.rmse:.4f})"
        return (
            f"BenchmarkRun(dataset={self.dataset.name!r}, {counted(len(self.methods), 'method')}, "
            f"{counted(len(self.results), 'result')} ({self.computed:,} computed, "
            f"{self.failed:,} failed), best={top})"
        )

    @property
    def ranked(self) -> list[MethodSummary]:
        """The methods with at least one successful configuration, best first."""
        return [m for m in self.table if m.ok]

    @property
    def best(self) -> MethodSummary | None:
        ranked = self.ranked
        return ranked[0] if ranked else None

    @property
    def runner_up(self) -> MethodSummary | None:
        ranked = self.ranked
        return ranked[1] if len(ranked) > 1 else None

    @property
    def failed(self) -> int:
        """Failed configurations over all methods."""
        return sum(m.failed for m in self.table)

    @property
    def exhausted(self) -> dict[str, int]:
        """Localisation paths that ran out of search budget (``Settings.max_states``), summed
        over the successful configurations: ``paths``, the ``configurations`` with any, and
        ``unknown``, the stored results from before the count was kept."""
        ok = [r for r in self.results if r.ok]
        known = [r.exhausted for r in ok if r.exhausted is not None]
        return {
            "paths": int(sum(known)),
            "configurations": sum(1 for e in known if e),
            "unknown": len(ok) - len(known),
        }

    def exhausted_sentence(self) -> str:
        """``exhausted`` in words, with the budget."""
        e = self.exhausted
        budget = f"the search budget ({self.settings.max_states:,} states a start)"
        if e["paths"]:
            paths = counted(e["paths"], "localisation path")
            text = (
                f"{paths} in {counted(e['configurations'], 'configuration')} "
                f"exhausted {budget} and {exhausted_effect(self.settings.mode)}; a larger "
                "--max-states can lower their RMSE, never raise it"
            )
        else:
            text = f"no localisation path exhausted {budget}"
        if e["unknown"]:
            text += f" ({e['unknown']:,} results stored before this was counted are not included)"
        return text

    def curves(self) -> list[dict]:
        """Every configuration's RMSE and classes used, ordered by method, ``N`` and seed.

        ``stage`` is ``grid`` for the coarse grid and ``refine`` for the refinement.
        """
        rows = [
            {
                "signature": r.signature,
                "module": r.module,
                "n": r.n,
                "seed": r.seed,
                "rmse": r.rmse,
                "n_used": r.n_classes if r.ok else "",
                "stage": "grid" if r.key in self.grid_keys else "refine",
            }
            for r in self.results
        ]
        return sorted(rows, key=lambda d: (d["signature"], d["module"], d["n"], d["seed"]))


def split_list(text: str | None) -> list[str] | None:
    """``"a,b"`` -> ``["a", "b"]``; ``None`` or empty -> ``None``."""
    if not text:
        return None
    return [p.strip() for p in text.split(",") if p.strip()]


def check_signature(signature: str, available: Sequence[str]) -> None:
    """`InputError` unless the dataset has signatures of type ``signature``."""
    if signature not in available:
        raise InputError(
            f"unknown signature type {signature!r} for this dataset "
            f"(it has: {', '.join(available)})"
        )


def check_module(module: str, params: dict | None = None) -> None:
    """`InputError` unless ``module`` resolves and takes ``params`` (checked once, not per fit)."""
    try:
        resolve_module(module)
    except InputError:
        raise
    except Exception as exc:
        raise InputError(f"unknown perception module {module!r} ({exc})") from None
    if params:
        make_module(module, 2, **params)


def select_methods(
    available_signatures: Sequence[str],
    signatures: Sequence[str] | None = None,
    modules: Sequence[str] | None = None,
    methods: Sequence[str] | None = None,
    params: dict[str, dict] | None = None,
) -> list[Method]:
    """The methods to benchmark.

    Parameters
    ----------
    available_signatures : sequence of str
        Signature types present in the dataset.
    signatures, modules : sequence of str, optional
        Subsets; default the paper's camera types that the dataset has (or all it has, e.g.
        ``range`` for laser data) and the four built-in modules. A module may be a plug-in spec.
    methods : sequence of str, optional
        Explicit ``signature/module`` pairs; overrides ``signatures`` and ``modules``.
    params : dict, optional
        Fixed parameters per module name.
    """
    params = params or {}
    have = list(available_signatures)
    if methods:
        pairs = []
        for m in methods:
            sig, sep, mod = m.partition("/")
            if not sep or not sig or not mod:
                raise InputError(f"method {m!r} must be SIGNATURE/MODULE, e.g. intensity/kmeans")
            pairs.append((sig, mod))
    else:
        if signatures:
            sigs = list(signatures)
        else:
            sigs = [s for s in PAPER_SIGNATURE_TYPES if s in have] or sorted(have)
        mods = list(modules) if modules else list(MODULES)
        pairs = [(s, m) for s in sigs for m in mods]
    for sig, _ in pairs:
        check_signature(sig, have)
    used = list(dict.fromkeys(m for _, m in pairs))
    for mod in used:
        check_module(mod, params.get(mod))
    unused = [m for m in params if m not in used]
    if unused:
        raise InputError(
            f"parameters given for module(s) {', '.join(unused)}, which this run does not use "
            f"(its modules: {', '.join(used)})"
        )
    return [Method(s, m, make_params(params.get(m))) for s, m in pairs]


def plan(methods: Sequence[Method], n_grid: Sequence[int], seeds: int) -> list[Configuration]:
    """All configurations: every method x ``N`` x seed (one seed for deterministic modules)."""
    out = []
    for method in methods:
        k = 1 if is_deterministic(method.module) else max(1, int(seeds))
        out += [Configuration(method, int(n), s) for n in n_grid for s in range(k)]
    return out


def grid_ratio(n_grid: Sequence[int]) -> float:
    """The step by which the refinement extends a range: the grid's mean geometric step
    (at least 1.25)."""
    ns = sorted(set(int(n) for n in n_grid))
    if len(ns) < 2:
        return 2.0
    return max(1.25, (ns[-1] / ns[0]) ** (1.0 / (len(ns) - 1)))


def next_probe(
    means: dict[int, float], tried: set[int], low: int, high: int, ratio: float
) -> int | None:
    """The next ``N`` to compute for one method, or ``None`` when its minimum is resolved.

    Parameters
    ----------
    means : dict
        Seed-mean RMSE of every ``N`` with a successful configuration.
    tried : set of int
        Every ``N`` computed so far, failed ones included.
    low, high : int
        Feasible range of ``N`` (``high``: the number of training signatures).
    ratio : float
        Factor by which the range is extended past an end.

    Notes
    -----
    Let ``b`` be the ``N`` of lowest mean (ties to the smaller). While ``b`` is the largest
    ``N`` tried and below ``high``, the probe is ``ceil(b * ratio)`` (capped at ``high``);
    while it is the smallest and above ``low``, ``floor(b / ratio)``. Otherwise ``b`` is
    bracketed by its tried neighbours ``a < b < c``; the probe goes into the larger of
    ``(a, b)`` and ``(b, c)``, at the golden-section fraction 0.382 of it from ``b`` (at least
    one class away). The search ends when both neighbours are one class from ``b`` (or are
    failed configurations), so ``b`` is a local minimum at single-class resolution.
    """
    if not means:
        return None
    best = min(means, key=lambda n: (means[n], n))
    above = [n for n in tried if n > best]
    below = [n for n in tried if n < best]
    if not above and best < high:
        probe = min(high, max(best + 1, math.ceil(best * ratio)))
        if probe not in tried:
            return probe
    if not below and best > low:
        probe = max(low, min(best - 1, math.floor(best / ratio)))
        if probe not in tried:
            return probe
    left = best - max(below) if below else 0
    right = min(above) - best if above else 0
    if max(left, right) <= 1:
        return None
    if right >= left:
        probe = best + max(1, round(GOLDEN * right))
    else:
        probe = best - max(1, round(GOLDEN * left))
    return None if probe in tried else probe


def _check_run_arguments(n_grid, seeds, n_jobs, max_n, bootstrap_seed) -> None:
    """`InputError` unless `run_benchmark`'s counts are what it would use as given."""
    if isinstance(n_grid, str | bytes) or not isinstance(n_grid, Sequence | np.ndarray):
        raise InputError(f"n_grid must be a sequence of class counts, got {n_grid!r}")
    if len(n_grid) == 0 or not all(is_integer(n) and n >= 1 for n in n_grid):
        raise InputError(f"n_grid must hold integers >= 1, got {list(n_grid)!r:.80}")
    if not is_integer(seeds) or seeds < 1:
        raise InputError(f"seeds must be an integer >= 1, got {seeds!r}")
    for name, value in (("n_jobs", n_jobs), ("max_n", max_n)):
        if value is not None and (not is_integer(value) or value < 1):
            raise InputError(f"{name} must be an integer >= 1 or None, got {value!r}")
    if not is_integer(bootstrap_seed) or bootstrap_seed < 0:
        raise InputError(f"bootstrap_seed must be an integer >= 0, got {bootstrap_seed!r}")


class MethodFailedWarning(UserWarning):
    """Every configuration of a method failed, or none was possible (`run_benchmark`); the CLI
    lists them itself."""


def _check_methods(methods: object, signatures: Sequence[str]) -> list[Method]:
    """``methods`` as `Method` objects, each checked as `select_methods` checks names."""
    if isinstance(methods, str | Method) or not hasattr(methods, "__iter__"):
        raise InputError(f"methods must be a list of methods, got {methods!r:.60}")
    methods = list(methods)
    if not methods:
        raise InputError("no methods to benchmark")
    for m in methods:
        if not isinstance(m, Method | str):
            raise InputError(
                f"a method must be a Method or a 'SIGNATURE/MODULE' name, got {type(m).__name__}"
            )
    names = [m for m in methods if isinstance(m, str)]
    picked = iter(select_methods(signatures, methods=names) if names else [])
    chosen = [m if isinstance(m, Method) else next(picked) for m in methods]
    for m in dict.fromkeys(m for m in methods if isinstance(m, Method)):  # names: checked above
        check_signature(m.signature, signatures)
        check_module(m.module, m.params_dict)
    return chosen


def _check_settings(settings: object) -> Settings:
    if settings is None:
        return Settings()
    if not isinstance(settings, Settings):
        raise InputError(
            f"settings must be a lostmetric Settings, got {type(settings).__name__} "
            "(Settings(**values) makes one from a dict)"
        )
    return settings


def _check_dataset(dataset: object) -> ResolvedDataset:
    if isinstance(dataset, ResolvedDataset):
        return dataset
    if isinstance(dataset, str | os.PathLike):
        return resolve_dataset(os.fspath(dataset))
    hint = " (save it with Dataset.save and give its folder)" if hasattr(dataset, "save") else ""
    raise InputError(
        "dataset must be a dataset folder, a spec such as essex-lab or carmen:intel, or a "
        f"ResolvedDataset, got {type(dataset).__name__}{hint}"
    )


def run_benchmark(
    dataset: ResolvedDataset | str | os.PathLike,
    methods: Sequence[Method | str],
    store: ResultStore | None = None,
    n_grid: Sequence[int] = DEFAULT_GRID,
    seeds: int = DEFAULT_SEEDS,
    settings: Settings | None = None,
    scheduler=None,
    n_jobs: int | None = None,
    progress: bool = False,
    bootstrap_seed: int = 0,
    refine: bool = True,
    max_n: int | None = None,
) -> BenchmarkRun:
    """Run (or resume) the class-space search and summarise it as Table 2.

    Parameters
    ----------
    dataset : ResolvedDataset, str or os.PathLike
        A resolved dataset, or a spec or directory for :func:`resolve_dataset`.
    methods : sequence of Method or str
        Methods, or ``"SIGNATURE/MODULE"`` names (module parameters at their defaults).
    store : ResultStore, optional
        Finished configurations are read from it and new ones written to it as they finish;
        default a new in-memory store (``ResultStore(":memory:")``), gone after the run.
    n_grid : sequence of int
        Numbers of classes of the coarse grid.
    seeds : int
        Seeds per ``N`` for stochastic modules.
    settings : Settings, optional
        Criteria and localisation settings; default the paper's.
    scheduler : str or distributed.Client, optional
        Dask scheduler address; default local processes.
    n_jobs : int, optional
        Local processes (default all cores).
    progress : bool
        Show a progress bar.
    bootstrap_seed : int
        Seed of the bootstrap intervals and the paired test.
    refine : bool
        Refine each method's curve around its minimum after the grid (:func:`next_probe`),
        in rounds of one probe per method, every probe with all of the method's seeds.
    max_n : int, optional
        Largest ``N`` the refinement may try; default the number of training signatures the
        modules are fitted on.
    """
    _check_run_arguments(n_grid, seeds, n_jobs, max_n, bootstrap_seed)
    settings = _check_settings(settings)
    start = time.perf_counter()
    dataset = _check_dataset(dataset)
    settings = settings.resolve(dataset.kind, dataset.spacing, dataset.path)
    chosen = _check_methods(methods, dataset.signatures)
    _warn_radius_mismatch(dataset, settings)
    store = ResultStore(":memory:") if store is None else store
    size = dataset.train_size(settings.train_stride)
    impossible: list[Configuration] = []
    by_key: dict[str, Task] = {}

    lowest = {m: min_classes(m.module) for m in chosen}
    reasons: set[str] = set()

    def why_impossible(c: Configuration) -> str | None:
        if size and c.n >= size:
            return f"N at or above the {size} training signatures"
        if c.n < lowest[c.method]:
            return f"N below the {lowest[c.method]} classes {c.method.module} starts from"
        return None

    def tasks_of(configs: Sequence[Configuration]) -> list[Task]:
        tasks = []
        for c in configs:
            reason = why_impossible(c)
            if reason is None:
                tasks.append(
                    Task.make(dataset.path, dataset.name, dataset.fingerprint, settings, c)
                )
            else:
                impossible.append(c)
                reasons.add(reason)
        return tasks

    grid_tasks = tasks_of(plan(chosen, n_grid, seeds))
    skipped = len(store.done_keys(t.key for t in grid_tasks))
    computed = len(compute_missing(grid_tasks, store, scheduler, n_jobs, progress))
    by_key.update((t.key, t) for t in grid_tasks)
    found = store.get_many(list(by_key))
    if refine:
        high = int(max_n) if max_n is not None else max(1, size - 1)
        ratio = grid_ratio(n_grid)
        while True:
            probes = []
            for method in chosen:
                rows = [found[t.key] for t in by_key.values() if t.config.method == method]
                low = max(MIN_REFINE_N, lowest[method])
                n = next_probe(*_curve(rows), low=low, high=high, ratio=ratio)
                if n is not None:
                    probes += plan([method], [n], seeds)
            if not probes:
                break
            new = tasks_of(probes)
            skipped += len(store.done_keys(t.key for t in new))
            computed += len(compute_missing(new, store, scheduler, n_jobs, progress, "refinement"))
            by_key.update((t.key, t) for t in new)
            found.update(store.get_many([t.key for t in new]))
    results = [found[k] for k in by_key]
    table, comparison = summarise(results, bootstrap_seed)
    per_method: defaultdict[str, int] = defaultdict(int)
    for c in impossible:
        per_method[c.method.label] += 1
    table = [replace(m, skipped=per_method[m.label]) for m in table]
    for m in table:
        if m.failed and m.best_n is None:
            warnings.warn(
                f"{m.label}: every one of its {counted(m.failed, 'configuration')} failed; the "
                f"first: {m.first_failure}",
                MethodFailedWarning,
                stacklevel=2,
            )
    scored = {m.label for m in table}
    for method in chosen:
        if method.label not in scored:
            warnings.warn(
                f"{method.label}: no N of the grid is possible ({'; '.join(sorted(reasons))}), "
                "so it is not in the table",
                MethodFailedWarning,
                stacklevel=2,
            )
    return BenchmarkRun(
        dataset=dataset,
        settings=settings,
        methods=chosen,
        n_grid=[int(n) for n in n_grid],
        seeds=int(seeds),
        results=results,
        table=table,
        comparison=comparison,
        computed=computed,
        skipped=skipped,
        seconds=time.perf_counter() - start,
        impossible=impossible,
        impossible_reason="; ".join(sorted(reasons)),
        refine=refine,
        grid_keys=frozenset(t.key for t in grid_tasks),
    )


def _warn_radius_mismatch(dataset: ResolvedDataset, settings: Settings) -> None:
    """Warn once, here, for the first test run whose extent is under the growth radius, or for
    a radius of hundreds of the test runs' location spacings (the configurations' own map
    builds do not repeat it)."""
    area = settings.robot_area
    if area is None:  # resolved settings always have one
        return
    radius = robot_radius(area) if settings.growth_radius is None else settings.growth_radius
    checks = [(extent, math.nan, f"test run {name}") for name, extent in dataset.test_extents]
    for extent, spacing, where in [*checks, (0.0, dataset.spacing, "the test runs")]:
        message = radius_mismatch(
            radius, extent, spacing, area, settings.growth_radius is None, where
        )
        if message:
            warnings.warn(message, GrowthRadiusWarning, stacklevel=3)
            return


def _curve(rows: Sequence[ConfigResult]) -> tuple[dict[int, float], set[int]]:
    """Seed-mean RMSE per ``N`` of the successful configurations, and every ``N`` tried."""
    ok: dict[int, list[float]] = defaultdict(list)
    for r in rows:
        if r.ok:
            ok[r.n].append(r.rmse)
    return {n: float(np.mean(v)) for n, v in ok.items()}, {r.n for r in rows}


def compute_missing(
    tasks: Sequence[Task],
    store: ResultStore,
    scheduler=None,
    n_jobs: int | None = None,
    progress: bool = False,
    description: str = "configurations",
) -> list[Task]:
    """Compute the tasks not in ``store`` (largest ``N`` first), storing each as it finishes.

    Returns
    -------
    list of Task
        The tasks that were computed.
    """
    todo = list({t.key: t for t in tasks if t.key not in store}.values())
    todo.sort(key=lambda t: -t.config.n)
    run_tasks(
        run_task,
        todo,
        keys=[t.key for t in todo],
        on_result=store.put,
        scheduler=scheduler,
        n_jobs=n_jobs,
        progress=progress,
        description=description,
    )
    return todo


def _scores_matrix(rows: Sequence[ConfigResult]) -> np.ndarray | None:
    lengths = {r.scores.size for r in rows}
    if len(lengths) != 1:
        return None
    return np.stack([r.scores for r in sorted(rows, key=lambda r: r.seed)])


def summarise(
    results: Sequence[ConfigResult], bootstrap_seed: int = 0
) -> tuple[list[MethodSummary], PairedComparison | None]:
    """Table 2 (sorted best first, methods that only failed last) and the best-vs-runner-up
    paired comparison."""
    by_method: dict[tuple[str, str], dict[int, list[ConfigResult]]] = defaultdict(
        lambda: defaultdict(list)
    )
    failures: dict[tuple[str, str], list[ConfigResult]] = defaultdict(list)
    for r in results:
        if r.ok:
            by_method[(r.signature, r.module)][r.n].append(r)
        else:
            failures[(r.signature, r.module)].append(r)
    table, best_scores = [], {}
    for method in dict.fromkeys([*by_method, *failures]):
        sig, mod = method
        failed = sorted(failures.get(method, []), key=lambda r: (r.n, r.seed))
        n_failed, first_failure = len(failed), (failed[0].error or "") if failed else ""
        by_n = by_method.get(method)
        if not by_n:
            nan = math.nan
            table.append(
                MethodSummary(
                    sig,
                    mod,
                    None,
                    nan,
                    nan,
                    nan,
                    nan,
                    (),
                    failed=n_failed,
                    first_failure=first_failure,
                )
            )
            continue
        mean = {n: float(np.mean([r.rmse for r in rows])) for n, rows in by_n.items()}
        best_n = min(mean, key=lambda n: (mean[n], n))
        rows = by_n[best_n]
        matrix = _scores_matrix(rows)
        if matrix is None:
            low = high = math.nan
        else:
            low, high = bootstrap_rmse(matrix, seed=bootstrap_seed)
        best_scores[method] = matrix
        table.append(
            MethodSummary(
                signature=sig,
                module=mod,
                best_n=int(best_n),
                rmse=mean[best_n],
                ci_low=low,
                ci_high=high,
                localised_fraction=float(np.mean([r.localised_fraction for r in rows])),
                keys=tuple(r.key for r in sorted(rows, key=lambda r: r.seed)),
                n_used=round(float(np.mean([r.n_classes for r in rows])), 1),
                at_edge=best_n in (min(by_n), max(by_n)),
                failed=n_failed,
                first_failure=first_failure,
            )
        )
    table.sort(key=lambda m: (not m.ok, m.rmse if m.ok else 0.0, m.signature, m.module))
    ranked = [m for m in table if m.ok]
    comparison = None
    if len(ranked) > 1:
        a = best_scores[(ranked[0].signature, ranked[0].module)]
        b = best_scores[(ranked[1].signature, ranked[1].module)]
        if a is not None and b is not None and a.shape[1] == b.shape[1]:
            comparison = paired_comparison(a, b, seed=bootstrap_seed)
    return table, comparison
