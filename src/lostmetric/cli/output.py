"""What the commands print on stdout: JSON for ``--json``, or a line of text."""

from __future__ import annotations

import argparse
import json
import math
import os
from typing import Any


def print_json(doc: Any) -> None:
    """Print ``doc`` as indented JSON (no NaN or infinity: those are refused)."""
    print(json.dumps(doc, indent=2, allow_nan=False))


def wrote(
    args: argparse.Namespace, *paths: str | os.PathLike, text: str = "", **extra: Any
) -> None:
    """Report written files: ``{"wrote": [...], **extra}`` with ``--json``, else one line.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed command line; its ``json`` attribute (default false) picks the form.
    *paths : str or os.PathLike
        The files or folders written.
    text : str
        What follows the paths on the line, e.g. ``": 120 frames"``.
    **extra
        More JSON fields.
    """
    if getattr(args, "json", False):
        print_json({"wrote": [str(p) for p in paths], **extra})
    else:
        print(f"wrote {', '.join(str(p) for p in paths)}{text}")


def finite(doc: Any) -> Any:
    """``doc`` with every NaN or infinite float replaced by ``None`` (JSON has neither)."""
    if isinstance(doc, float):
        return doc if math.isfinite(doc) else None
    if isinstance(doc, dict):
        return {k: finite(v) for k, v in doc.items()}
    if isinstance(doc, list | tuple):
        return [finite(v) for v in doc]
    return doc
