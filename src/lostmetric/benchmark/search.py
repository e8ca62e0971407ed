"""Beyond the paper: an Optuna search over every parameter of a module and N.

The paper's future work (section 6.2) proposes a genetic-algorithm search over all classifier
parameters; the default sampler here is Optuna's NSGA-II, with TPE as an option. Trials are
evaluated in batches with the same engine as the class-space benchmark (local processes or a
Dask cluster) through Optuna's ask-and-tell interface, and every trial's configuration goes to
the results store, so a rerun of the same study (same name and storage) carries on where it
stopped and no finished configuration is computed again.
"""

from __future__ import annotations

import math
import sqlite3
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from lostmetric.benchmark.classspace import compute_missing
from lostmetric.benchmark.config import (
    Configuration,
    Method,
    Settings,
    digest,
    make_params,
)
from lostmetric.benchmark.datasets import ResolvedDataset
from lostmetric.benchmark.evaluate import Task, load_dataset, signatures_of
from lostmetric.benchmark.store import ConfigResult, ResultStore, readonly_uri
from lostmetric.errors import InputError
from lostmetric.perception.leader import median_distance
from lostmetric.perception.plugins import min_classes, scaled_params, suggest_params


def signature_scale(dataset: ResolvedDataset, signature: str, seed: int = 0) -> float:
    """Median Euclidean distance between training signatures (leader scale; see
    :func:`lostmetric.perception.leader.median_distance`). ``seed`` is not used."""
    ds = load_dataset(dataset.path, dataset.fingerprint)
    x = np.concatenate(signatures_of(ds.train, signature), axis=0)
    return median_distance(x) or 1.0


@dataclass
class SearchOutcome:
    """What a search produced: the study name, trial counts and the best trials.

    ``n_trials`` counts the study's finished trials, ``new_trials`` those this call finished
    and ``failed_trials`` those this call tried that failed (not counted in either).
    """

    study_name: str
    storage: str
    n_trials: int
    new_trials: int
    objectives: str
    best: list[dict] = field(default_factory=list)
    failed_trials: int = 0
    search: dict = field(default_factory=dict)
    method: str = ""

    def summary(self) -> dict:
        return {
            "study_name": self.study_name,
            "storage": self.storage,
            "n_trials": self.n_trials,
            "new_trials": self.new_trials,
            "failed_trials": self.failed_trials,
            "objectives": self.objectives,
            "method": self.method,
            **self.search,
            "best": self.best,
        }


DEFAULT_BATCH = 2
"""Trials a search asks at once unless told: fixed, not the worker count, since the trials a
seed gives depend on it."""


def _describe_search(attrs: dict) -> str:
    low, high = attrs["n_range"]
    return (
        f"sampler {attrs['sampler']}, seed {attrs['seed']}, N range {low}:{high} and batch "
        f"{attrs['batch']}"
    )


def make_sampler(name: str, seed: int, n_trials: int):
    """Optuna sampler: ``nsga2`` (genetic, the default) or ``tpe``."""
    import optuna

    if name == "nsga2":
        return optuna.samplers.NSGAIISampler(
            seed=seed, population_size=max(4, min(20, n_trials // 3))
        )
    if name == "tpe":
        return optuna.samplers.TPESampler(seed=seed, multivariate=True)
    raise InputError(f"unknown sampler {name!r} (choose nsga2 or tpe)")


def run_search(
    dataset: ResolvedDataset,
    method: Method,
    store: ResultStore,
    settings: Settings | None = None,
    n_trials: int = 40,
    sampler: str = "nsga2",
    objectives: str = "rmse,classes",
    n_range: tuple[int, int] = (2, 400),
    storage: str | None = None,
    study_name: str | None = None,
    seed: int = 0,
    batch: int | None = None,
    scheduler=None,
    n_jobs: int | None = None,
    progress: bool = False,
) -> SearchOutcome:
    """Run (or resume) an Optuna study over ``method``'s parameters and N.

    Parameters
    ----------
    dataset : ResolvedDataset
    method : Method
        Signature type and module; its fixed params are ignored (all are searched).
    store : ResultStore
        Every trial's configuration is stored (and reused) here.
    settings : Settings, optional
    n_trials : int
        Total trials the study should have (finished ones count).
    sampler : {"nsga2", "tpe"}
    objectives : {"rmse", "rmse,classes"}
        Minimise the RMSE, or the RMSE and the number of classes the module produced.
    n_range : (int, int)
        Range of N (log-uniform integer).
    storage : str, optional
        Optuna storage URL, e.g. ``sqlite:///study.sqlite``; ``None`` keeps it in memory.
    study_name : str, optional
        Default ``search-{dataset fingerprint[:12]}-{signature}-{module}-{objectives}``.
    seed : int
        Sampler seed.
    batch : int, optional
        Trials asked and evaluated together (default `DEFAULT_BATCH`, whatever the workers, so
        that a seed gives the same trials on any machine and backend).
    scheduler, n_jobs, progress
        As for :func:`lostmetric.benchmark.execution.run_tasks`.
    """
    import optuna
    from optuna.trial import TrialState

    settings = (settings or Settings()).resolve(dataset.kind, dataset.spacing, dataset.path)
    if objectives not in ("rmse", "rmse,classes"):
        raise InputError(f"unknown objectives {objectives!r} (rmse or rmse,classes)")
    low, high = n_range
    low = max(low, min_classes(method.module))
    if not 1 <= low <= high:
        raise InputError(f"bad N range {n_range}")
    two = objectives == "rmse,classes"
    settings_id = digest(settings.to_dict())[:8]
    name = study_name or (
        f"search-{dataset.fingerprint[:12]}-{settings_id}-{method.signature}-{method.module}-"
        f"{objectives.replace(',', '-')}"
    )
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    if storage:
        check_storage(storage)
    if storage and storage.startswith("sqlite:///"):
        Path(storage[len("sqlite:///") :]).parent.mkdir(parents=True, exist_ok=True)
    from sqlalchemy.exc import SQLAlchemyError

    try:
        study = optuna.create_study(
            study_name=name,
            storage=storage,
            load_if_exists=True,
            sampler=make_sampler(sampler, seed, n_trials),
            directions=["minimize", "minimize"] if two else ["minimize"],
        )
    except (ValueError, SQLAlchemyError, ImportError) as exc:  # ImportError: no DB driver
        reason = " ".join(str(exc).split())[:200]
        raise InputError(f"cannot open the Optuna study {name!r} ({reason})", storage) from None
    batch = DEFAULT_BATCH if batch is None else max(1, int(batch))
    asked = {"sampler": sampler, "seed": int(seed), "n_range": [low, high], "batch": batch}
    made = study.user_attrs.get("lostmetric_search")
    if made is None:
        study.set_user_attr("lostmetric_search", asked)
    elif made != asked:
        raise InputError(
            f"the Optuna study {name!r} was made with {_describe_search(made)}, not "
            f"{_describe_search(asked)}; give another study name (--study-name) or storage to "
            "search with those",
            storage,
        )
    for stale in study.get_trials(deepcopy=False, states=(TrialState.RUNNING,)):
        study.enqueue_trial(stale.params, skip_if_exists=False)
        study.tell(stale.number, state=TrialState.FAIL)
    scaled = scaled_params(method.module)
    scale = signature_scale(dataset, method.signature) if scaled else 1.0

    def finished() -> int:
        states = (TrialState.COMPLETE, TrialState.PRUNED)
        return len(study.get_trials(deepcopy=False, states=states))

    new = failed = 0
    first_error = None
    while finished() < n_trials and failed < n_trials:
        k = min(batch, n_trials - finished())
        trials, tasks = [], []
        for _ in range(k):
            trial = study.ask()
            n = trial.suggest_int("n_classes", low, high, log=True)
            params = suggest_params(method.module, trial)
            for p in scaled:
                params[p] = params[p] * scale
            m = Method(method.signature, method.module, make_params(params))
            task = Task.make(
                dataset.path, dataset.name, dataset.fingerprint, settings, Configuration(m, n, 0)
            )
            trials.append(trial)
            tasks.append(task)
        compute_missing(tasks, store, scheduler, n_jobs, progress, description="trials")
        for trial, task in zip(trials, tasks, strict=True):
            result = store.get(task.key)
            if _tell(study, trial, result, two):
                new += 1
            else:
                failed += 1
                first_error = first_error or (result and result.error) or "no result"
    if finished() == 0:
        raise InputError(f"all {failed} trials failed; the first: {first_error}")
    return SearchOutcome(
        study_name=name,
        storage=storage or "memory",
        n_trials=finished(),
        new_trials=new,
        failed_trials=failed,
        objectives=objectives,
        best=[_describe(t) for t in _best(study, two)],
        search=asked,
        method=method.label,
    )


def check_storage(storage: str) -> None:
    """Refuse (`InputError`), before any work, an Optuna storage URL that cannot be used."""
    from sqlalchemy.engine import make_url
    from sqlalchemy.exc import ArgumentError, NoSuchModuleError

    try:
        dialect = make_url(storage).get_dialect()
    except (ArgumentError, NoSuchModuleError, ValueError, ImportError) as exc:
        reason = " ".join(str(exc).split())[:160]
        raise InputError(f"not a usable Optuna storage URL ({reason})", storage) from None
    try:
        dialect.import_dbapi()
    except ImportError as exc:
        raise InputError(
            f"the {dialect.name} database driver is not installed ({exc}); install it, or use "
            "sqlite:///FILE",
            storage,
        ) from None
    if storage.startswith("sqlite:///"):
        check_optuna_sqlite(Path(storage[len("sqlite:///") :]))


def check_optuna_sqlite(path: Path) -> None:
    """Refuse, untouched, an existing SQLite file that is not an Optuna storage."""
    if path.is_dir():
        raise InputError("is a folder, expected an Optuna SQLite file", path)
    if not path.exists():
        base = path.parent
        while not base.exists() and base != base.parent:
            base = base.parent
        if not base.is_dir():
            raise InputError(f"cannot create the Optuna storage: {base} is not a folder", path)
        return
    if path.stat().st_size == 0:
        return
    try:
        conn = sqlite3.connect(readonly_uri(path), uri=True)
        try:
            rows = conn.execute("SELECT name FROM sqlite_master WHERE type='table'").fetchall()
        finally:
            conn.close()
    except sqlite3.Error as exc:
        raise InputError(f"not an Optuna storage ({exc})", path) from None
    if "studies" not in {r[0] for r in rows}:
        raise InputError("not an Optuna storage (no studies table); left untouched", path)


def _tell(study, trial, result: ConfigResult | None, two: bool) -> bool:
    """Report a trial's result to the study; ``False`` if it failed (or has none)."""
    from optuna.trial import TrialState

    if result is None:
        study.tell(trial, state=TrialState.FAIL)
        return False
    trial.set_user_attr("key", result.key)
    trial.set_user_attr("n_classes_found", int(result.n_classes))
    trial.set_user_attr("params", result.params)
    trial.set_user_attr("exhausted", result.exhausted)
    if not result.ok or not math.isfinite(result.rmse):
        trial.set_user_attr("error", result.error or "no result")
        study.tell(trial, state=TrialState.FAIL)
        return False
    values = [result.rmse, float(result.n_classes)] if two else result.rmse
    study.tell(trial, values)
    return True


def _best(study, two: bool) -> list:
    try:
        trials = study.best_trials if two else [study.best_trial]
    except ValueError:
        return []
    return sorted(trials, key=lambda t: t.values)


def _describe(trial) -> dict:
    return {
        "number": trial.number,
        "rmse": trial.values[0],
        "n_classes": int(trial.user_attrs.get("n_classes_found", 0)),
        "n": trial.params.get("n_classes"),
        "params": trial.user_attrs.get("params", {}),
        "key": trial.user_attrs.get("key"),
        "exhausted": trial.user_attrs.get("exhausted"),
    }
