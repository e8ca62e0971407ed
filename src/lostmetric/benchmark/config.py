"""Benchmark configurations: settings, methods, configuration keys and derived seeds.

A *configuration* is one point of the search: a method (signature type, perception module),
the module's parameters, a number of classes ``N`` and a seed index. Its key is a SHA-256 hash of
that together with the dataset fingerprint, the run settings and `RESULTS_VERSION`, so a result
stored under a key is valid for exactly those inputs and that version of the code.
"""

from __future__ import annotations

import hashlib
import inspect
import json
import os
from collections.abc import Mapping
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from lostmetric.criteria import PIONEER_AREA_M2, LostCriteria
from lostmetric.errors import InputError, is_finite_real, is_integer
from lostmetric.localisation import MAX_STATES, check_question, search_budget
from lostmetric.perception.plugins import MODULES, resolve_module

POSES = ("truth", "odometry")
"""Map pose sources (see :class:`Settings`)."""

PAPER_CRITERIA = asdict(LostCriteria())
"""The paper's section 6.2 criteria (``LostCriteria``'s defaults); areas in robot-area units."""

RESULTS_VERSION = 2
"""Version of the results, part of every `config_key` (so of every results store row).

Bump it in any commit that changes what a configuration computes from the same dataset, settings,
method, ``N`` and seed (a module's fit, the inference map, localisation, scoring, the stored
fields): the stores then miss every old row and compute afresh instead of serving stale
numbers. It does not enter `Configuration.fit_seed`, so bumping it alone changes no number."""


def canonical_json(value: Any) -> str:
    """Serialise ``value`` as compact JSON with sorted keys (stable input for hashing)."""
    return json.dumps(value, sort_keys=True, separators=(",", ":"), default=_json_default)


def digest(value: Any) -> str:
    """Hex SHA-256 of ``value``'s `canonical_json`: keys, seeds and study names are made of it."""
    return hashlib.sha256(canonical_json(value).encode()).hexdigest()


def _json_default(value: Any) -> Any:
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    raise TypeError(f"not JSON serialisable: {type(value).__name__}")


def geometric_grid(low: int = 2, high: int = 400, count: int = 24) -> list[int]:
    """Return about ``count`` distinct integers spaced geometrically from ``low`` to ``high``.

    Parameters
    ----------
    low, high : int
        Smallest and largest number of classes, both included.
    count : int
        Number of values asked for; rounding may merge a few at the low end, in which case
        more points are taken so that at least ``min(count, high - low + 1)`` remain.
    """
    if low < 1 or high < low or count < 1:
        raise InputError(f"bad grid: low={low}, high={high}, count={count}")
    target = min(count, high - low + 1)
    k = target
    while True:
        grid = sorted({int(round(v)) for v in np.geomspace(low, high, k)})
        if len(grid) >= target:
            return grid
        k += 1


MAX_N = 10**6
"""Largest class count in a grid (far above any training set's size)."""

MAX_GRID_VALUES = 1000
"""Most values in a class-count grid."""


def parse_n_grid(text: str) -> list[int]:
    """Parse ``"2,5,10"`` (or ``"geom:LOW:HIGH:COUNT"``) into a sorted list of class counts."""
    text = text.strip()
    if text.startswith("geom:"):
        try:
            low, high, count = (int(p) for p in text[5:].split(":"))
        except ValueError:
            raise InputError(f"bad --n-grid {text!r}: expected geom:LOW:HIGH:COUNT") from None
        if high > MAX_N or count > MAX_GRID_VALUES:
            raise InputError(
                f"bad --n-grid {text!r}: at most {MAX_GRID_VALUES} values up to N={MAX_N}"
            )
        try:
            return geometric_grid(low, high, count)
        except InputError as exc:
            raise InputError(f"bad --n-grid {text!r}: {exc.what}") from None
    try:
        values = sorted({int(p) for p in text.split(",") if p.strip()})
    except ValueError:
        raise InputError(f"bad --n-grid {text!r}: expected integers such as 2,5,10") from None
    if not values or values[0] < 1:
        raise InputError(f"bad --n-grid {text!r}: class counts must be integers >= 1")
    if values[-1] > MAX_N or len(values) > MAX_GRID_VALUES:
        raise InputError(f"bad --n-grid {text!r}: at most {MAX_GRID_VALUES} values up to N={MAX_N}")
    return values


@dataclass(frozen=True)
class Settings:
    """Everything besides the method that a result depends on.

    Parameters
    ----------
    criteria : dict
        ``LostCriteria`` keyword arguments (areas in robot-area units).
    question : str
        Localisation question, ``"where-was-i"`` (the paper's recommendation) or ``"where-am-i"``.
    mode : str
        Localisation path mode passed to ``evaluate_maps``.
    start_fraction : float
        Fraction of map locations used as path starts (the paper uses 0.1).
    eval_seed : int
        Seed of the start locations; the same for every method, so per-path scores are paired.
    robot_area : float or None
        Robot footprint, the area unit, in square metres; ``None``: the map scale's (the
        Pioneer's 0.0418 m^2 for ``robot``, pi R^2 for ``spacing``).
    growth_radius : float or None
        Inference-map growth radius in metres; ``None``: the map scale's (the core's
        sqrt(robot_area / pi) for ``robot``, `SPACING_RADII` location spacings for ``spacing``).
    train_stride : int
        Fit the modules on every ``train_stride``-th training signature (1: all of them).
        Consecutive frames at 5 Hz are nearly identical, so a stride trades little accuracy
        for a proportionally cheaper fit.
    min_starts : int
        Fewest path starts over all test maps (every location when they hold fewer), shared
        out in proportion to the maps' sizes; more than ``start_fraction`` gives only on small
        datasets. A reading of ours, so that small datasets are not scored on a handful of
        paths; the default dataset's 10% gives 1,505 paths (the paper used 1,500), where 300
        changes nothing.
    map_scale : {"robot", "spacing"} or None
        Which reading sets ``growth_radius`` and ``robot_area`` when they are ``None`` (see
        `scaled_map`); ``None``: ``spacing`` for laser datasets, ``robot`` for the others.
        `resolve` fills all three in from the dataset; `run_benchmark` and `lostmetric bench`
        store and key the resolved settings.
    pose : {"truth", "odometry"}
        Which pose of a test run places its classes on the inference map. ``truth`` (default)
        follows the paper's premise that the odometry "is used directly ... the data is
        sufficiently accurate": the simulator's drift-free pose (a Carmen log's corrected
        pose); a run that has only one pose uses it. ``odometry``: the wheel odometry, with
        its drift.
    max_states : int
        Search budget per localisation start (``lostmetric.localisation.MAX_STATES``): a start
        whose explore search expands more states counts as lost, and the result counts it in
        ``exhausted``. A reading of ours, not the paper's: a larger one can only decide more
        starts (localised or lost), never change a walk found.
    """

    criteria: dict = field(default_factory=lambda: dict(PAPER_CRITERIA))
    question: str = "where-was-i"
    mode: str = "explore"
    start_fraction: float = 0.1
    eval_seed: int = 0
    robot_area: float | None = None
    growth_radius: float | None = None
    train_stride: int = 1
    min_starts: int = 300
    map_scale: str | None = None
    pose: str = "truth"
    max_states: int = MAX_STATES

    def __post_init__(self) -> None:
        def put(name: str, value: Any) -> None:
            object.__setattr__(self, name, value)

        if not isinstance(self.criteria, Mapping):
            raise InputError(
                f"criteria must be a dict of LostCriteria values, got {self.criteria!r}"
            )
        put("criteria", asdict(LostCriteria.from_dict(self.criteria)))
        check_question(self.question, self.mode)
        if not is_finite_real(self.start_fraction) or not 0 < self.start_fraction <= 1:
            raise InputError(f"start_fraction must be in (0, 1], got {self.start_fraction!r}")
        for name in ("eval_seed", "min_starts", "train_stride"):
            value, low = getattr(self, name), 1 if name == "train_stride" else 0
            if not is_integer(value) or value < low:
                raise InputError(f"{name} must be an integer >= {low}, got {value!r}")
            put(name, int(value))
        for name, unit in (("robot_area", "m²"), ("growth_radius", "m")):
            value = getattr(self, name)
            if value is not None and not (is_finite_real(value) and value > 0):
                raise InputError(
                    f"{name} must be a positive number ({unit}) or None, got {value!r}"
                )
        if self.map_scale is not None and self.map_scale not in MAP_SCALES:
            raise InputError(
                f"map_scale must be one of {', '.join(MAP_SCALES)} or None, got {self.map_scale!r}"
            )
        if self.pose not in POSES:
            raise InputError(f"pose must be one of {', '.join(POSES)}, got {self.pose!r}")
        put("max_states", search_budget(self.max_states))  # a plain int

    def resolve(
        self, kind: str, spacing: float, source: str | os.PathLike | None = None
    ) -> Settings:
        """These settings with the map scale, growth radius and area unit of a dataset whose
        signatures are of ``kind`` (``"laser"`` or ``"camera"``) and whose test locations are
        ``spacing`` metres apart (median); values already set are kept, so resolving twice
        changes nothing. ``source`` (the dataset folder) is named by an error."""
        scale = self.map_scale or ("spacing" if kind == "laser" else "robot")
        radius, area = scaled_map(scale, spacing, self.growth_radius, self.robot_area, source)
        return replace(self, map_scale=scale, growth_radius=radius, robot_area=area)

    def to_dict(self) -> dict:
        """Plain-JSON form, used in keys and stored with every result (NumPy scalars as plain
        numbers, so that the store can write them)."""
        return json.loads(json.dumps(asdict(self), default=_json_default))


MAP_SCALES = ("robot", "spacing")
SPACING_RADII = 3.0
"""Growth radius of the ``spacing`` reading, in median location spacings: the paper's robot
radius (0.115 m) over the median spacing of the simulated 5 Hz lab (0.0374 m) is 3.07."""


def scaled_map(
    scale: str,
    spacing: float,
    growth_radius: float | None = None,
    robot_area: float | None = None,
    source: str | os.PathLike | None = None,
) -> tuple[float | None, float]:
    """The growth radius (metres) and area unit (square metres) of a map-scale reading.

    ``robot``: the paper's: the Pioneer's 0.0418 m^2 and the core's default radius
    sqrt(area / pi). ``spacing``: for sparsely sampled logs, a radius of `SPACING_RADII` median
    location spacings (``spacing``, metres) and an area unit of pi R^2, so that a map holds as
    many locations per robot area as the paper's. Values given explicitly win. ``source`` (the
    dataset) is named when its test runs do not move.
    """
    if scale not in MAP_SCALES:
        raise InputError(f"map scale must be one of {', '.join(MAP_SCALES)}, got {scale!r}")
    for name, v in (("growth radius", growth_radius), ("robot area", robot_area)):
        if v is not None and not (np.isfinite(v) and v > 0):
            raise InputError(f"{name} must be a positive number, got {v}")
    if scale == "robot":
        return growth_radius, PIONEER_AREA_M2 if robot_area is None else float(robot_area)
    if growth_radius is None:
        if not (np.isfinite(spacing) and spacing > 0):
            raise InputError(
                "the test runs do not move: no location spacing to scale the map by", source
            )
        growth_radius = round(SPACING_RADII * float(spacing), 6)
    if robot_area is None:
        robot_area = round(float(np.pi * growth_radius**2), 9)
    return float(growth_radius), float(robot_area)


@dataclass(frozen=True)
class Method:
    """A benchmark method: a signature type and a perception module spec with its parameters.

    ``module`` may be given as a class that is importable by its path; it is kept as that path
    (``"package.module:Class"``), the form worker processes import and results stores record,
    or as its name for a built-in module's class (``KMeansModule`` is ``"kmeans"``).
    """

    signature: str
    module: str
    params: tuple = ()

    def __post_init__(self) -> None:
        if isinstance(self.module, type) and "<locals>" not in self.module.__qualname__:
            named = [name for name, cls in MODULES.items() if cls is self.module]
            spec = named[0] if named else f"{self.module.__module__}:{self.module.__qualname__}"
            object.__setattr__(self, "module", spec)
        for name in ("signature", "module"):
            value = getattr(self, name)
            if not isinstance(value, str):
                hint = (
                    f": give its import path, such as 'package.module:{value.__name__}'"
                    if isinstance(value, type)
                    else ""
                )
                raise InputError(f"a method's {name} must be a name, got {value!r:.60}{hint}")
        if isinstance(self.params, Mapping):
            object.__setattr__(self, "params", make_params(dict(self.params)))
        try:
            canonical_json(dict(self.params))
            hash(self.params)
        except (TypeError, ValueError):
            raise InputError(
                "a method's params must be a dict of JSON values, tuples for sequences, got "
                f"{self.params!r:.80}"
            ) from None

    @property
    def params_dict(self) -> dict:
        """The module parameters as a dictionary."""
        return dict(self.params)

    @property
    def label(self) -> str:
        """Short display name, ``signature/module``."""
        return f"{self.signature}/{self.module}"


def make_params(params: dict | None) -> tuple:
    """Freeze a parameter dictionary into a hashable, sorted tuple of pairs."""
    return tuple(sorted((params or {}).items()))


@dataclass(frozen=True)
class Configuration:
    """One point of the search: method, number of classes ``n`` and seed index ``seed``."""

    method: Method
    n: int
    seed: int = 0

    def key(self, fingerprint: str, settings: Settings) -> str:
        """SHA-256 hex key of (dataset fingerprint, settings, method, params, n, seed)."""
        return config_key(fingerprint, settings, self.method, self.n, self.seed)

    def fit_seed(self, settings: Settings) -> int:
        """The module's ``random_state``: derived from what the fit is, not from the data.

        The method, its parameters, ``n``, the seed index and ``train_stride`` enter. The map and
        scoring settings (pose, map scale, starts, criteria, question, mode) do not, so every
        reading of one dataset scores the same fitted modules and their differences are the
        readings'. Nor does the dataset: a dataset that differs in one byte (made on another
        machine, say) is fitted from the same random draws, so its numbers differ only as much
        as its data make them, and two datasets are compared with common random numbers.
        """
        payload = {
            "signature": self.method.signature,
            "module": self.method.module,
            "params": self.method.params_dict,
            "n": int(self.n),
            "seed": int(self.seed),
            "train_stride": int(settings.train_stride),
        }
        return derive_seed(digest(payload))


def config_key(fingerprint: str, settings: Settings, method: Method, n: int, seed: int) -> str:
    """Return the hex SHA-256 key identifying one configuration's result.

    It covers the dataset ``fingerprint``, every setting, the method and its parameters, ``n``,
    the seed index and `RESULTS_VERSION`; for a plug-in module also `module_source`, so that a
    store does not serve the results of a plug-in's earlier code.
    """
    payload: dict[str, Any] = {
        "results_version": RESULTS_VERSION,
        "dataset": fingerprint,
        "settings": settings.to_dict(),
        "signature": method.signature,
        "module": method.module,
        "params": method.params_dict,
        "n": int(n),
        "seed": int(seed),
    }
    if method.module not in MODULES:
        payload["module_source"] = module_source(method.module)
    return digest(payload)


def module_source(spec: str) -> str:
    """The SHA-256 of the file that defines a plug-in module's class, as it is now: its source,
    or its compiled file when it ships without one; for a class with no file (a notebook's, a
    ``python -c`` script's), of its source text where Python has it, else "". Part of its
    configurations' keys. Edits to other files that the class uses are not seen
    (docs/perception.md)."""
    cls = resolve_module(spec)
    try:
        path = inspect.getsourcefile(cls) or inspect.getfile(cls)
    except (OSError, TypeError):  # a class without a file
        path = None
    if path and Path(path).is_file():
        return hashlib.sha256(Path(path).read_bytes()).hexdigest()
    try:
        return hashlib.sha256(inspect.getsource(cls).encode()).hexdigest()
    except (OSError, TypeError):
        return ""


def derive_seed(key: str) -> int:
    """A module ``random_state`` in ``[0, 2**31)`` derived from a configuration key.

    The same key gives the same seed on every backend and machine.
    """
    return int(key[:16], 16) % (2**31)
