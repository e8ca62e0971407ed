"""The Lost Criteria and the Lost Metric function (paper section 3.2, equations 1-3).

Equation (2) as printed has its two conditions swapped: read literally, every area above ``t_w``
would take the first branch. The text says that ``[t_w, t_lambda]`` is the ideal range, that
``omega`` sets the tolerance below ``t_w`` and ``lambda`` the tolerance above ``t_lambda``, so this
module implements::

    f_area(y) = exp(-omega * (t_w - y))        if y < t_w
    f_area(y) = exp(-lambda * (y - t_lambda))  if y > t_lambda
    f_area(y) = 1                              otherwise

Infinite or undefined (NaN) steps or areas score 0 (an unlocalised path). ``area_score`` is the
same formula for one finite area; the localisation search ranks walks by it (the compiled search
compiles this very function). The module depends on nothing of lostmetric but its errors.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from lostmetric.errors import InputError, is_finite_real, plain_number_text

PIONEER_AREA_M2 = 0.0418
"""Footprint of the paper's Pioneer robot, 418 cm², in square metres: one robot-area unit."""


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
            if not is_finite_real(value):
                raise InputError(f"criterion {field.name} must be a finite number, got {value!r}")
            if not isinstance(value, int | float):
                object.__setattr__(self, field.name, float(value))
        if self.omega < 0 or self.lam < 0:
            raise InputError("criteria omega and lambda must be >= 0")
        if self.t_w < 0:
            raise InputError(f"criterion t_w must be >= 0 (areas are), got {self.t_w:g}")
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
                known = sorted("lambda" if n == "lam" else n for n in names)
                raise InputError(f"unknown criterion {name!r}; known: {', '.join(known)}")
            if key in changes:
                raise InputError(f"criterion {name} is given twice")
            try:
                if isinstance(value, str) and not plain_number_text(value):
                    raise ValueError(value)
                changes[key] = float(value)
            except (TypeError, ValueError):
                raise InputError(f"criterion {name} must be a number, got {value!r}") from None
        return dataclasses.replace(self, **changes)

    def band(self) -> AreaBand:
        """The area band of these criteria (the localisation search's tie-break preference)."""
        return AreaBand(float(self.omega), float(self.t_w), float(self.lam), float(self.t_lambda))

    @classmethod
    def from_dict(cls, values: Mapping[str, Any]) -> LostCriteria:
        """The criteria of ``values``, under the paper's names or the fields' (``lambda`` or
        ``lam``); the paper's values for those not given. Reads `as_dict` back."""
        return cls().with_overrides(values)

    def as_dict(self) -> dict[str, float]:
        """The criteria under the paper's names (``lambda`` for ``lam``); `from_dict` reads
        them back (``LostCriteria(**d)`` does not, as ``lambda`` is Python's keyword)."""
        d = dataclasses.asdict(self)
        d["lambda"] = d.pop("lam")
        return d

    def max_steps(self, floor: float = 1e-3, cap: int = 1000) -> int:
        """The largest step count with ``f_steps >= floor`` (``cap`` if it never falls).

        ``f_steps(x) = theta ** (x - t_theta)`` above ``t_theta``, so the limit is
        ``floor(t_theta + log(floor) / log(theta))``; 1e-9 of slack in that sum keeps a step
        whose ``f_steps`` equals ``floor`` but for the last bit of rounding."""
        if self.theta == 0:
            return math.floor(self.t_theta)
        if self.theta >= 1:
            return cap
        reach = self.t_theta + math.log(floor) / math.log(self.theta)
        return int(min(cap, math.floor(reach + 1e-9)))


def _array(x: ArrayLike, what: str) -> np.ndarray:
    """``x`` as floats; `InputError` for a negative count of steps or area."""
    try:
        out = np.asarray(x, dtype=float)
    except (TypeError, ValueError):
        raise InputError(f"{what} must be numbers, got {x!r:.60}") from None
    if np.any(out < 0):
        raise InputError(
            f"{what} must be >= 0 (NaN or inf for unlocalised), got {np.nanmin(out):g}"
        )
    return out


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
    x = _array(x, "localisation steps")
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
    y = _array(y, "localisation areas")
    with np.errstate(over="ignore", invalid="ignore"):
        below = np.exp(-criteria.omega * (criteria.t_w - y))
        above = np.exp(-criteria.lam * (y - criteria.t_lambda))
    out = np.where(y < criteria.t_w, below, np.where(y > criteria.t_lambda, above, 1.0))
    return np.where(np.isfinite(y), np.clip(out, 0.0, 1.0), 0.0)


def f_lost(x: ArrayLike, y: ArrayLike, criteria: LostCriteria = LostCriteria()) -> np.ndarray:
    """Equation (3): the Lost Metric of a localisation path, ``f_steps(x) * f_area(y)``;
    ``x`` and ``y`` broadcast against each other (one path each, or a grid)."""
    steps, area = f_steps(x, criteria), f_area(y, criteria)
    try:
        return steps * area
    except ValueError:
        raise InputError(
            f"steps of shape {steps.shape} and areas of shape {area.shape} do not pair up"
        ) from None


@dataclass(frozen=True)
class AreaBand:
    """The area part of the Lost Criteria: the ideal band and the tolerances around it.

    Parameters
    ----------
    omega : float
        Tolerance of areas below ``t_w``, per robot-area unit.
    t_w : float
        Smallest ideal area, robot-area units.
    lam : float
        Tolerance of areas above ``t_lambda``, per robot-area unit.
    t_lambda : float
        Largest ideal area, robot-area units.
    """

    omega: float
    t_w: float
    lam: float
    t_lambda: float

    def as_array(self) -> np.ndarray:
        """``[omega, t_w, lambda, t_lambda]`` as float64, the compiled search's form."""
        return np.array([self.omega, self.t_w, self.lam, self.t_lambda], dtype=float)

    def score(self, y: float) -> float:
        """``f_area`` of one finite area ``y`` (robot-area units), see ``area_score``."""
        return area_score(y, self.omega, self.t_w, self.lam, self.t_lambda)


def area_score(y: float, omega: float, t_w: float, lam: float, t_lambda: float) -> float:
    """Equation (2) for one finite area ``y`` (robot-area units), in [0, 1].

    Plain scalar arithmetic, so that numba can compile this same function for the search.
    """
    if y < t_w:
        return math.exp(-omega * (t_w - y))
    if y > t_lambda:
        return math.exp(-lam * (y - t_lambda))
    return 1.0
