"""lostmetric: the Lost Metric benchmark for autonomous mobile robot maps.

The package follows the paper's pipeline, in data-flow order:
``sources`` (robot runs) -> ``signatures`` -> ``perception`` (classifiers) ->
``inference_map`` -> ``localisation`` -> ``metric`` -> ``benchmark`` -> ``report``.

The pipeline's main names are importable from here (loaded on first use, so that
``import lostmetric`` stays light):

- `open_run`, `Dataset`: a robot run from any supported format, a train/test dataset;
- `camera_signatures`: perception signatures of camera frames;
- `make_module`: a perception module (classifier) by name, with N classes;
- `build_inference_map`: a run's `InferenceMap` (its `PerceptionArea` list and `AreaGraph`)
  from its classes and positions (metres);
- `evaluate_maps`, `evaluate_graphs`, `LostCriteria`: `LocalisationPath` walks on maps or on
  area graphs of any model, scored by the Lost Metric (a `LostMetricResult`);
- `run_benchmark`, `Settings`, `Method`, `ResultStore`: the class-space search over methods,
  summarised as Table 2.

The stages themselves (``lostmetric.inference_map`` and so on) load on first access too.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

from lostmetric.errors import InputError

if TYPE_CHECKING:
    from lostmetric.benchmark.classspace import run_benchmark
    from lostmetric.benchmark.config import Method, Settings
    from lostmetric.benchmark.store import ResultStore
    from lostmetric.criteria import LostCriteria
    from lostmetric.inference_map import (
        AreaGraph,
        InferenceMap,
        PerceptionArea,
        build_inference_map,
    )
    from lostmetric.localisation import LocalisationPath
    from lostmetric.metric import LostMetricResult, evaluate_graphs, evaluate_maps
    from lostmetric.perception.plugins import make_module
    from lostmetric.signatures import camera_signatures
    from lostmetric.sources.detect import open_run
    from lostmetric.sources.run import Dataset

__version__ = "0.1.0"

_LAZY = {
    "open_run": "lostmetric.sources.detect",
    "Dataset": "lostmetric.sources.run",
    "camera_signatures": "lostmetric.signatures",
    "make_module": "lostmetric.perception.plugins",
    "build_inference_map": "lostmetric.inference_map",
    "InferenceMap": "lostmetric.inference_map",
    "PerceptionArea": "lostmetric.inference_map",
    "AreaGraph": "lostmetric.inference_map",
    "LocalisationPath": "lostmetric.localisation",
    "evaluate_maps": "lostmetric.metric",
    "evaluate_graphs": "lostmetric.metric",
    "LostMetricResult": "lostmetric.metric",
    "LostCriteria": "lostmetric.criteria",
    "run_benchmark": "lostmetric.benchmark.classspace",
    "Settings": "lostmetric.benchmark.config",
    "Method": "lostmetric.benchmark.config",
    "ResultStore": "lostmetric.benchmark.store",
}
"""Where each public name is defined: imported on first access."""

STAGES = (
    "sources",
    "signatures",
    "perception",
    "inference_map",
    "localisation",
    "metric",
    "benchmark",
    "report",
    "criteria",
)
"""The pipeline's stage modules, in data-flow order (``criteria`` is the metric's equations)."""

__all__ = [
    "AreaGraph",
    "Dataset",
    "InferenceMap",
    "InputError",
    "LocalisationPath",
    "LostCriteria",
    "LostMetricResult",
    "Method",
    "PerceptionArea",
    "ResultStore",
    "Settings",
    "__version__",
    "build_inference_map",
    "camera_signatures",
    "evaluate_graphs",
    "evaluate_maps",
    "make_module",
    "open_run",
    "run_benchmark",
]


def __getattr__(name: str) -> Any:
    """Import a public name of `_LAZY`, or a stage of `STAGES`, on first access (PEP 562)."""
    if name in STAGES:
        return importlib.import_module(f"lostmetric.{name}")
    if name not in _LAZY:
        raise AttributeError(f"module 'lostmetric' has no attribute {name!r}")
    value = getattr(importlib.import_module(_LAZY[name]), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
