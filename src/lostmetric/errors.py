"""Errors raised for bad user input."""

from __future__ import annotations

import math
import os
from numbers import Integral, Real
from typing import TypeGuard


class InputError(ValueError):
    """Bad input: names the source (file), where in it (line, frame, field) and what is wrong.

    The CLI prints ``str(error)`` as one line and exits with status 2.
    """

    def __init__(
        self, what: str, source: str | os.PathLike | None = None, where: str | None = None
    ):
        self.what = what
        self.source = None if source is None else os.fspath(source)
        self.where = where
        parts = [p for p in (self.source, where, what) if p]
        super().__init__(": ".join(parts))


def plain_number_text(text: str) -> bool:
    """Whether ``text`` may be handed to ``float`` or ``int``: ASCII and no ``_``, which Python
    reads (``1_0`` as 10, Arabic-Indic digits as digits) and a CSV or an option should not."""
    return text.isascii() and "_" not in text


def parse_float(
    text: str,
    name: str,
    source: str | os.PathLike | None = None,
    line: int | None = None,
    nonfinite: str = "is NaN or infinite",
) -> float:
    """A finite float from ``text`` (a field of a text file), else `InputError`.

    Parameters
    ----------
    text : str
        The field.
    name : str
        What the field holds (a column name), for the message.
    source : str or os.PathLike, optional
        The file, for the message.
    line : int, optional
        The 1-based line, for the message.
    nonfinite : str
        What the message says of NaN or an infinity.
    """
    where = None if line is None else f"line {line}"
    try:
        if not plain_number_text(text):
            raise ValueError(text)
        value = float(text)
    except ValueError:
        raise InputError(f"{name} is not a number ({text!r})", source, where) from None
    if not math.isfinite(value):
        raise InputError(f"{name} {nonfinite} ({text!r})", source, where)
    return value


def is_integer(value: object) -> TypeGuard[int]:
    """Whether ``value`` is an integer argument: any ``numbers.Integral`` (NumPy's too) but a
    ``bool``. Typed as a guard for ``int``, which NumPy integers stand in for."""
    return isinstance(value, Integral) and not isinstance(value, bool)


def is_real(value: object) -> TypeGuard[float]:
    """Whether ``value`` is a number argument: any ``numbers.Real`` (NumPy's too) but a ``bool``."""
    return isinstance(value, Real) and not isinstance(value, bool)


def is_finite_real(value: object) -> TypeGuard[float]:
    """Whether ``value`` is a finite `is_real` number; an integer beyond the float range is not."""
    if not is_real(value):
        return False
    try:
        return math.isfinite(value)
    except OverflowError:
        return False


def counted(n: int, noun: str, plural: str | None = None) -> str:
    """``n`` and ``noun`` for a message: ``1 configuration``, ``1,062 configurations``."""
    return f"{n:,} {noun if n == 1 else plural or noun + 's'}"


class InputWarning(UserWarning):
    """Input that is accepted but probably not what was meant; the CLI prints it on one line."""


class GrowthRadiusWarning(InputWarning):
    """A growth radius larger than a path's whole extent (often a robot area in cm², not m²)."""
