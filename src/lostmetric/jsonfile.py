"""Reading JSON files that cannot crash the reader: a size limit, a depth limit, finite numbers.

Every JSON input (area graphs, ``run.json``, ``dataset.json``, scene files) is read with
:func:`read_json`, so a hostile file gives an `InputError` naming the file, never a
``RecursionError``, a ``MemoryError`` or a ``UnicodeDecodeError``.
"""

from __future__ import annotations

import json
import math
import os
import stat
from pathlib import Path
from typing import Any

from lostmetric.errors import InputError

MAX_JSON_BYTES = 64 * 2**20
"""Largest JSON file read, 64 MiB: far above any area graph, run or scene file we write."""

MAX_JSON_DEPTH = 64
"""Deepest nesting of arrays and objects accepted; our formats nest at most 5 levels."""


def _finite(text: str) -> float:
    value = float(text)
    if not math.isfinite(value):
        raise ValueError(f"number {text[:20]!r} is out of the double range")
    return value


def _no_constant(name: str) -> Any:
    raise ValueError(f"{name} is not a finite JSON number")


def _depth(doc: Any) -> int:
    deepest, stack = 0, [(doc, 1)]
    while stack:
        value, level = stack.pop()
        if isinstance(value, dict | list):
            deepest = max(deepest, level)
            if level > MAX_JSON_DEPTH:
                break
            items = value.values() if isinstance(value, dict) else value
            stack.extend((v, level + 1) for v in items if isinstance(v, dict | list))
    return deepest


def _unique_keys(pairs: list[tuple[str, Any]]) -> dict[str, Any]:
    """A JSON object whose keys are each given once; Python keeps the last of a repeated key,
    which hides an edit gone wrong."""
    doc = dict(pairs)
    if len(doc) < len(pairs):
        keys = [k for k, _ in pairs]
        twice = next(k for i, k in enumerate(keys) if k in keys[:i])
        raise ValueError(f"key {twice!r} appears twice in one object")
    return doc


def parse_json(text: str, source: str | os.PathLike | None = None) -> Any:
    """Parse JSON text: finite numbers only, each key once per object, nesting at most
    `MAX_JSON_DEPTH` deep.

    Raises
    ------
    InputError
        Naming ``source`` and, for syntax errors, the line and column.
    """
    if text.startswith("\ufeff"):
        text = text[1:]
    try:
        doc = json.loads(
            text,
            parse_float=_finite,
            parse_constant=_no_constant,
            object_pairs_hook=_unique_keys,
        )
    except json.JSONDecodeError as exc:
        raise InputError(
            f"not valid JSON ({exc.msg})", source, f"line {exc.lineno} column {exc.colno}"
        ) from None
    except RecursionError:
        raise InputError(f"JSON nested deeper than {MAX_JSON_DEPTH} levels", source) from None
    except ValueError as exc:  # NaN or Infinity, a huge float, an integer of > 4300 digits
        reason = str(exc).split(";")[0][:120]
        raise InputError(f"not valid JSON ({reason})", source) from None
    if _depth(doc) > MAX_JSON_DEPTH:
        raise InputError(f"JSON nested deeper than {MAX_JSON_DEPTH} levels", source)
    return doc


def require_regular_file(path: str | os.PathLike) -> Path:
    """``path`` if it is a regular file; a folder, device, FIFO or socket raises `InputError`
    (reading ``/dev/zero`` or a FIFO would never end)."""
    path = Path(path)
    try:
        st = path.stat()
    except FileNotFoundError:
        raise InputError("file not found", path) from None
    except OSError as exc:
        raise InputError(f"cannot read file ({exc.strerror or exc})", path) from None
    if stat.S_ISDIR(st.st_mode):
        raise InputError("is a folder, expected a file", path)
    if not stat.S_ISREG(st.st_mode):
        raise InputError("not a regular file (a device, FIFO or socket)", path)
    return path


def read_json(path: str | os.PathLike) -> Any:
    """Read and parse a UTF-8 JSON file (a leading byte-order mark is allowed).

    Raises
    ------
    InputError
        The file is missing, a folder, unreadable, larger than `MAX_JSON_BYTES`, not UTF-8, or
        not valid JSON.
    """
    path = require_regular_file(path)
    try:
        size = path.stat().st_size
        if size > MAX_JSON_BYTES:
            raise InputError(
                f"JSON file of {size} bytes is larger than the limit of {MAX_JSON_BYTES}", path
            )
        data = path.read_bytes()
    except FileNotFoundError:
        raise InputError("file not found", path) from None
    except OSError as exc:
        raise InputError(f"cannot read file ({exc.strerror or exc})", path) from None
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise InputError(f"not a UTF-8 text file (byte {exc.start})", path) from None
    return parse_json(text, path)


def require(
    doc: dict, key: str, kind: type | tuple[type, ...], source: Any, what: str, optional=False
) -> Any:
    """``doc[key]`` checked to be of ``kind`` (``bool`` is never an ``int``); else `InputError`.

    ``what`` describes the expected value in the message (for example "a list of run names").
    A missing key is an error unless ``optional`` (then ``None`` is returned).
    """
    if key not in doc:
        if optional:
            return None
        raise InputError(f"missing key {key!r}", source)
    value = doc[key]
    kinds = kind if isinstance(kind, tuple) else (kind,)
    if isinstance(value, bool) and bool not in kinds:
        ok = False
    else:
        ok = isinstance(value, kinds)
    if not ok:
        shown = json.dumps(value)[:60] if not isinstance(value, str) else repr(value[:60])
        raise InputError(f"{key} must be {what}, got {shown}", source, key)
    return value
