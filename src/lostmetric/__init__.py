"""lostmetric: the Lost Metric benchmark for autonomous mobile robot maps.

The package follows the paper's pipeline, in data-flow order:
``sources`` (robot runs) -> ``signatures`` -> ``perception`` (classifiers) ->
``inference_map`` -> ``localisation`` -> ``metric`` -> ``benchmark`` -> ``report``.

The pipeline's main names are importable from here (loaded on first use, so that
``import lostmetric`` stays light):

- `open_run`, `Dataset`: a robot run from any supported format, a train/test dataset;
- `camera_signatures`: perception signatures of camera frames;
- `make_module`: a perception module (classifier) by name, with N classes;
- `build_inference_map`: a run's inference map from its classes and positions (metres);
- `evaluate_maps`, `LostCriteria`: localisation paths on maps, scored by the Lost Metric;
- `run_benchmark`: the class-space search over methods, summarised as Table 2.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

from lostmetric.errors import InputError

if TYPE_CHECKING:
    from lostmetric.benchmark.classspace import run_benchmark
    from lostmetric.criteria import LostCriteria
    from lostmetric.inference_map import build_inference_map
    from lostmetric.metric import evaluate_maps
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
    "evaluate_maps": "lostmetric.metric",
    "LostCriteria": "lostmetric.criteria",
    "run_benchmark": "lostmetric.benchmark.classspace",
}
"""Where each public name is defined: imported on first access."""

__all__ = [
    "Dataset",
    "InputError",
    "LostCriteria",
    "__version__",
    "build_inference_map",
    "camera_signatures",
    "evaluate_maps",
    "make_module",
    "open_run",
    "run_benchmark",
]


def __getattr__(name: str) -> Any:
    """Import a public name of `_LAZY` from its module on first access (PEP 562)."""
    if name not in _LAZY:
        raise AttributeError(f"module 'lostmetric' has no attribute {name!r}")
    value = getattr(importlib.import_module(_LAZY[name]), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
