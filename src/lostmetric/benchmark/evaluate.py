"""One configuration of the benchmark, as a self-contained task that any worker can run.

A :class:`Task` names the dataset by path and fingerprint, so a worker loads it once (per process)
and never receives the signatures over the wire.
"""

from __future__ import annotations

import time
import warnings
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from lostmetric.arrays import unique_ints
from lostmetric.benchmark.config import Configuration, Method, Settings
from lostmetric.benchmark.store import ConfigResult
from lostmetric.criteria import LostCriteria
from lostmetric.errors import GrowthRadiusWarning, InputError
from lostmetric.inference_map import PathGeometry, build_inference_map, path_geometry
from lostmetric.metric import evaluate_maps
from lostmetric.perception.plugins import make_module
from lostmetric.sources.run import Dataset, location_spacing

_DATASETS: dict[tuple[str, str], object] = {}


@dataclass(frozen=True)
class Task:
    """Everything a worker needs to compute one configuration."""

    dataset_path: str
    dataset_name: str
    fingerprint: str
    settings: Settings
    config: Configuration
    key: str = field(default="")

    @classmethod
    def make(
        cls,
        dataset_path: str | Path,
        dataset_name: str,
        fingerprint: str,
        settings: Settings,
        config: Configuration,
    ) -> Task:
        """Build a task, computing its configuration key."""
        return cls(
            str(dataset_path),
            dataset_name,
            fingerprint,
            settings,
            config,
            config.key(fingerprint, settings),
        )


def load_dataset(path: str | Path, fingerprint: str = ""):
    """Load a dataset directory once per process (cached by path and fingerprint)."""
    cache_key = (str(path), fingerprint)
    if cache_key not in _DATASETS:
        _DATASETS.clear()
        _DATASETS[cache_key] = Dataset.load(path)
    return _DATASETS[cache_key]


def signatures_of(runs, signature: str, source: str = "") -> list[np.ndarray]:
    """The ``signature`` arrays of ``runs``; a missing type raises ``InputError``."""
    out = []
    for run in runs:
        if signature not in run.signatures:
            have = ", ".join(sorted(run.signatures)) or "none"
            raise InputError(
                f"run {run.name!r} has no {signature!r} signatures (it has: {have})", source=source
            )
        out.append(np.asarray(run.signatures[signature], dtype=np.float32))
    return out


def fit_module(method: Method, n: int, random_state: int, train: list[np.ndarray]):
    """Make the method's perception module with ``n`` classes and fit it on ``train``."""
    module = make_module(
        method.module, n_classes=n, random_state=random_state, **method.params_dict
    )
    module.fit(np.concatenate(train, axis=0))
    return module


def checked_labels(labels: np.ndarray, n: int, who: str, run: str) -> np.ndarray:
    """A module's ``labels`` for the ``n`` signatures of test run ``run`` as int64;
    ``InputError`` naming ``who`` and the run unless they are one integer class a row."""
    if labels.shape != (n,):
        raise InputError(
            f"{who} gave labels of shape {labels.shape} for the {n} signatures of test run {run}"
        )
    if labels.dtype.kind == "O":  # Python objects: numbers, if they all are
        try:
            plain = np.asarray(labels.tolist())
        except (TypeError, ValueError):
            plain = labels
        if plain.dtype.kind in "iubf" and plain.shape == labels.shape:
            labels = plain
    if labels.dtype.kind in "iub":
        return labels.astype(np.int64, copy=False)
    if labels.dtype.kind != "f":
        raise InputError(
            f"{who} gave labels of type {labels.dtype} for test run {run}; "
            "it must give one integer class a row"
        )
    bad = ~np.isfinite(labels) | (labels != np.round(labels)) | (np.abs(labels) > 2.0**53)
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        why = (
            "beyond 2**53, a float cannot tell integer classes apart; give integers"
            if np.isfinite(labels[i]) and labels[i] == np.round(labels[i])
            else "it must give one integer class a row"
        )
        raise InputError(
            f"{who} gave the label {float(labels[i])!r} for signature {i} of test run {run}; " + why
        )
    return labels.astype(np.int64)


def map_pose(run, pose: str) -> tuple[np.ndarray, str]:
    """The x, y (metres) that place a run's classes on its map, and which pose they are.

    ``pose="truth"`` takes the run's drift-free (or corrected) pose when it has one, else its
    only pose, the odometry; ``pose="odometry"`` always takes the odometry.
    """
    if pose == "truth" and run.truth is not None:
        return np.asarray(run.truth)[:, :2], "truth"
    return np.asarray(run.odom)[:, :2], "odometry"


def inference_maps(module, runs, signature: str, settings: Settings) -> tuple[list, list]:
    """Classify each test run and build its inference map from its map pose x, y (metres)."""
    labels = [np.asarray(module.predict(x)) for x in signatures_of(runs, signature)]
    return build_maps(runs, labels, settings), labels


def build_maps(runs, labels: list[np.ndarray], settings: Settings) -> list:
    """The inference map of each run from its classes and map pose x, y (metres); settings not
    yet resolved (`Settings.resolve`) take the map scale of these runs.

    A growth radius over a run's extent is not warned about here: `run_benchmark` warns once
    for the whole benchmark, where this runs for every configuration.
    """
    if runs and (settings.map_scale is None or settings.robot_area is None):
        settings = settings.resolve(runs[0].kind, location_spacing(runs))
    maps = []
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", GrowthRadiusWarning)
        for run, lab in zip(runs, labels, strict=True):
            xy, used = map_pose(run, settings.pose)
            try:
                geometry = _geometry(run, used, xy, settings.growth_radius, settings.robot_area)
                maps.append(build_inference_map(xy, lab, geometry=geometry))
            except InputError as exc:
                where = f"test run {run.name} ({used})"
                raise InputError(exc.what, exc.source, where) from None
    return maps


_GEOMETRY_CACHE: dict[tuple, PathGeometry] = {}


def _geometry(run, pose: str, xy: np.ndarray, growth_radius, robot_area) -> PathGeometry:
    """The class-independent geometry of a test run's map, computed once per process."""
    key = (id(run), pose, growth_radius, robot_area)
    hit = _GEOMETRY_CACHE.get(key)
    if hit is None or not np.array_equal(hit.xy, xy):
        if len(_GEOMETRY_CACHE) > 32:
            _GEOMETRY_CACHE.clear()
        hit = path_geometry(xy, growth_radius, robot_area)
        _GEOMETRY_CACHE[key] = hit
    return hit


def run_task(task: Task) -> ConfigResult:
    """Compute one configuration: fit, classify the test runs, build maps, score the paths.

    Returns
    -------
    ConfigResult
        With the RMSE pooled over all test runs' localisation paths.
    """
    start = time.perf_counter()
    dataset = load_dataset(task.dataset_path, task.fingerprint)
    cfg, settings = task.config, task.settings
    random_state = task.config.fit_seed(task.settings)
    stride = max(1, int(settings.train_stride))
    train = [
        x[::stride] for x in signatures_of(dataset.train, cfg.method.signature, task.dataset_path)
    ]
    test = signatures_of(dataset.test, cfg.method.signature, task.dataset_path)
    t0 = time.perf_counter()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            module = fit_module(cfg.method, cfg.n, random_state, train)
            fit_seconds = time.perf_counter() - t0
            labels = [np.asarray(module.predict(x)) for x in test]
            labels = [
                checked_labels(lab, len(x), f"{cfg.method.module}.predict", run.name)
                for run, x, lab in zip(dataset.test, test, labels, strict=True)
            ]
            used = unique_ints(np.concatenate(labels)).size if labels else 0
            if used > cfg.n:
                raise InputError(
                    f"{cfg.method.module} made {used} classes with N = {cfg.n}; a module may "
                    "make at most N"
                )
        except Exception as exc:  # a module's fit or predict: a failed configuration
            seconds = time.perf_counter() - start
            return _failed(task, random_state, failure_reason(exc), seconds, _messages(caught))
    maps = build_maps(dataset.test, labels, settings)
    res = evaluate_maps(
        maps,
        criteria=LostCriteria(**settings.criteria),
        question=settings.question,
        mode=settings.mode,
        start_fraction=settings.start_fraction,
        seed=settings.eval_seed,
        min_starts=settings.min_starts,
        threads=1,
        max_states=settings.max_states,
    )
    return ConfigResult(
        key=task.key,
        dataset=task.dataset_name,
        fingerprint=task.fingerprint,
        settings=settings.to_dict(),
        signature=cfg.method.signature,
        module=cfg.method.module,
        params=cfg.method.params_dict,
        n=cfg.n,
        seed=cfg.seed,
        random_state=random_state,
        rmse=float(res.rmse),
        localised_fraction=float(res.localised_fraction),
        mean_steps=_nan_if_none(res.mean_steps),
        mean_area=_nan_if_none(res.mean_area),
        n_areas=float(res.n_areas) / max(1, len(maps)),
        n_classes=int(used),
        scores=np.asarray(res.scores, dtype=float),
        steps=np.asarray(res.steps, dtype=float),
        areas=np.asarray(res.area, dtype=float),
        fit_seconds=fit_seconds,
        total_seconds=time.perf_counter() - start,
        created=time.time(),
        warnings=_messages(caught),
        fitted=fitted_summary(module),
        map_labels=labels[0] if labels else None,
        exhausted=res.exhausted,
    )


FITTED_ATTRIBUTES = ("threshold_", "n_leaders_", "m_", "n_collapsed_", "n_iter_")
"""Fitted module attributes stored with each result when the module has them."""


def fitted_summary(module) -> dict:
    """What the fitted module chose: its centres (classes produced) and a few attributes."""
    out: dict = {}
    centres = getattr(module, "cluster_centers_", None)
    if centres is not None:
        out["n_centres"] = int(np.shape(centres)[0])
    for name in FITTED_ATTRIBUTES:
        value = getattr(module, name, None)
        if isinstance(value, int | float | np.integer | np.floating):
            out[name.rstrip("_")] = value.item() if isinstance(value, np.generic) else value
    return out


def failure_reason(exc: BaseException) -> str:
    """One line saying why a configuration failed: the error's message, with its type
    unless it is an :class:`InputError`."""
    text = str(exc).strip().splitlines()[0] if str(exc).strip() else ""
    if isinstance(exc, InputError):
        return text or "invalid input"
    return f"{type(exc).__name__}: {text}" if text else type(exc).__name__


def _messages(caught) -> list[str]:
    """Distinct warning messages, in order, each as ``Category: first line``."""
    out: list[str] = []
    for w in caught:
        line = f"{w.category.__name__}: {str(w.message).strip().splitlines()[0]}"
        if line not in out:
            out.append(line)
    return out


def _failed(
    task: Task, random_state: int, error: str, seconds: float, messages: list[str] | None = None
) -> ConfigResult:
    cfg = task.config
    nan = float("nan")
    return ConfigResult(
        key=task.key,
        dataset=task.dataset_name,
        fingerprint=task.fingerprint,
        settings=task.settings.to_dict(),
        signature=cfg.method.signature,
        module=cfg.method.module,
        params=cfg.method.params_dict,
        n=cfg.n,
        seed=cfg.seed,
        random_state=random_state,
        rmse=nan,
        localised_fraction=nan,
        mean_steps=nan,
        mean_area=nan,
        n_areas=nan,
        n_classes=0,
        scores=np.zeros(0),
        total_seconds=seconds,
        created=time.time(),
        error=error,
        warnings=list(messages or []),
    )


def _nan_if_none(value) -> float:
    return float("nan") if value is None else float(value)
