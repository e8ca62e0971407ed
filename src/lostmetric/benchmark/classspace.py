"""The paper's benchmark (section 6, Figure 8, Table 2): a search of the class space per method.

For every method (signature type x perception module), every ``N`` of a grid and every seed, one
configuration is computed (see :func:`lostmetric.benchmark.evaluate.run_task`) unless the results
store already holds it. Table 2 then gives, per method, the ``N`` of lowest RMSE (mean over seeds)
with a bootstrap interval over localisation paths, and compares the best method with the
runner-up on the same (paired) paths.
"""

from __future__ import annotations

import math
import time
from collections import defaultdict
from collections.abc import Sequence
from dataclasses import dataclass, field, replace

import numpy as np

from lostmetric.benchmark.config import (
    BUILTIN_MODULES,
    DETERMINISTIC_MODULES,
    SIGNATURE_TYPES,
    Configuration,
    Method,
    Settings,
    geometric_grid,
    make_params,
)
from lostmetric.benchmark.datasets import ResolvedDataset
from lostmetric.benchmark.evaluate import Task, run_task
from lostmetric.benchmark.execution import run_tasks
from lostmetric.benchmark.stats import PairedComparison, bootstrap_rmse, paired_comparison
from lostmetric.benchmark.store import ConfigResult, ResultStore
from lostmetric.errors import InputError

DEFAULT_GRID = geometric_grid(2, 400, 20)
"""The default class-space grid: 20 geometric steps from 2 to 400 classes."""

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
    "skipped",
)
CURVE_COLUMNS = ("signature", "module", "n", "seed", "rmse")


@dataclass(frozen=True)
class MethodSummary:
    """One Table 2 cell: a method's lowest RMSE over the class space.

    Attributes
    ----------
    best_n : int
        Number of classes of the lowest mean RMSE (ties go to the smaller ``N``).
    rmse : float
        That RMSE, mean over seeds.
    ci_low, ci_high : float
        95% bootstrap interval over localisation paths.
    localised_fraction : float
        Fraction of localised paths at ``best_n`` (mean over seeds).
    keys : tuple of str
        Keys of the stored results at ``best_n`` (one per seed).
    skipped : int
        Configurations of the grid not run because ``N`` is at or above the training size.
    """

    signature: str
    module: str
    best_n: int
    rmse: float
    ci_low: float
    ci_high: float
    localised_fraction: float
    keys: tuple[str, ...]
    skipped: int = 0

    @property
    def label(self) -> str:
        return f"{self.signature}/{self.module}"

    def row(self) -> dict:
        return {c: getattr(self, c) for c in TABLE2_COLUMNS}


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

    @property
    def best(self) -> MethodSummary | None:
        return self.table[0] if self.table else None

    @property
    def runner_up(self) -> MethodSummary | None:
        return self.table[1] if len(self.table) > 1 else None

    def curves(self) -> list[dict]:
        """Every configuration's RMSE, ordered by method, ``N`` and seed."""
        rows = [
            {"signature": r.signature, "module": r.module, "n": r.n, "seed": r.seed, "rmse": r.rmse}
            for r in self.results
        ]
        return sorted(rows, key=lambda d: (d["signature"], d["module"], d["n"], d["seed"]))


def split_list(text: str | None) -> list[str] | None:
    """``"a,b"`` -> ``["a", "b"]``; ``None`` or empty -> ``None``."""
    if not text:
        return None
    return [p.strip() for p in text.split(",") if p.strip()]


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
    from lostmetric.perception.plugins import resolve_module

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
            sigs = [s for s in SIGNATURE_TYPES if s in have] or sorted(have)
        mods = list(modules) if modules else list(BUILTIN_MODULES)
        pairs = [(s, m) for s in sigs for m in mods]
    for sig, _ in pairs:
        if sig not in have:
            raise InputError(
                f"unknown signature type {sig!r} for this dataset (it has: {', '.join(have)})"
            )
    for mod in dict.fromkeys(m for _, m in pairs):
        try:
            resolve_module(mod)
        except InputError:
            raise
        except Exception as exc:
            raise InputError(f"unknown perception module {mod!r} ({exc})") from None
    return [Method(s, m, make_params(params.get(m))) for s, m in pairs]


def is_deterministic(module: str) -> bool:
    """Whether a module ignores its seed (built-in ``leader``; plug-ins that say so)."""
    if module in DETERMINISTIC_MODULES:
        return True
    try:
        from lostmetric.perception.plugins import resolve_module

        return bool(getattr(resolve_module(module), "deterministic", False))
    except Exception:
        return False


def plan(methods: Sequence[Method], n_grid: Sequence[int], seeds: int) -> list[Configuration]:
    """All configurations: every method x ``N`` x seed (one seed for deterministic modules)."""
    out = []
    for method in methods:
        k = 1 if is_deterministic(method.module) else max(1, int(seeds))
        out += [Configuration(method, int(n), s) for n in n_grid for s in range(k)]
    return out


def run_benchmark(
    dataset: ResolvedDataset,
    methods: Sequence[Method],
    store: ResultStore,
    n_grid: Sequence[int] = DEFAULT_GRID,
    seeds: int = DEFAULT_SEEDS,
    settings: Settings | None = None,
    scheduler=None,
    n_jobs: int | None = None,
    progress: bool = False,
    bootstrap_seed: int = 0,
) -> BenchmarkRun:
    """Run (or resume) the class-space search and summarise it as Table 2.

    Parameters
    ----------
    dataset : ResolvedDataset
    methods : sequence of Method
    store : ResultStore
        Finished configurations are read from it and new ones written to it as they finish.
    n_grid : sequence of int
        Numbers of classes to try.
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
    """
    settings = settings or Settings()
    start = time.perf_counter()
    configs = plan(methods, n_grid, seeds)
    size = dataset.train_size(settings.train_stride)
    impossible = [c for c in configs if size and c.n >= size]
    configs = [c for c in configs if not (size and c.n >= size)]
    tasks = [
        Task.make(dataset.path, dataset.name, dataset.fingerprint, settings, c) for c in configs
    ]
    done = store.done_keys(t.key for t in tasks)
    todo = compute_missing(tasks, store, scheduler, n_jobs, progress)
    found = store.get_many([t.key for t in tasks])
    results = [found[t.key] for t in tasks]
    table, comparison = summarise(results, bootstrap_seed)
    per_method = defaultdict(int)
    for c in impossible:
        per_method[c.method.label] += 1
    table = [replace(m, skipped=per_method[m.label]) for m in table]
    return BenchmarkRun(
        dataset=dataset,
        settings=settings,
        methods=list(methods),
        n_grid=[int(n) for n in n_grid],
        seeds=int(seeds),
        results=results,
        table=table,
        comparison=comparison,
        computed=len(todo),
        skipped=len(done),
        seconds=time.perf_counter() - start,
        impossible=impossible,
        impossible_reason=f"N at or above the {size} training signatures" if impossible else "",
    )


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
    """Table 2 (sorted best first) and the best-vs-runner-up paired comparison."""
    by_method: dict[tuple[str, str], dict[int, list[ConfigResult]]] = defaultdict(
        lambda: defaultdict(list)
    )
    for r in results:
        if r.ok:
            by_method[(r.signature, r.module)][r.n].append(r)
    table, best_scores = [], {}
    for (sig, mod), by_n in by_method.items():
        mean = {n: float(np.mean([r.rmse for r in rows])) for n, rows in by_n.items()}
        best_n = min(mean, key=lambda n: (mean[n], n))
        rows = by_n[best_n]
        matrix = _scores_matrix(rows)
        if matrix is None:
            low = high = math.nan
        else:
            low, high = bootstrap_rmse(matrix, seed=bootstrap_seed)
        best_scores[(sig, mod)] = matrix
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
            )
        )
    table.sort(key=lambda m: (m.rmse, m.signature, m.module))
    comparison = None
    if len(table) > 1:
        a = best_scores[(table[0].signature, table[0].module)]
        b = best_scores[(table[1].signature, table[1].module)]
        if a is not None and b is not None and a.shape[1] == b.shape[1]:
            comparison = paired_comparison(a, b, seed=bootstrap_seed)
    return table, comparison
