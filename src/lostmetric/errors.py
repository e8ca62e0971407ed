"""Errors raised for bad user input."""

from __future__ import annotations

import os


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


class InputWarning(UserWarning):
    """Input that is accepted but probably not what was meant; the CLI prints it on one line."""
