"""Tables as text: ``csv``, ``markdown`` or ``latex`` (Table 2, curves, exported results)."""

from __future__ import annotations

import csv
import io
import json
from collections.abc import Sequence
from typing import Any

from lostmetric.benchmark.store import ConfigResult
from lostmetric.errors import InputError

EXPORT_COLUMNS = (
    "dataset",
    "signature",
    "module",
    "params",
    "n",
    "seed",
    "random_state",
    "rmse",
    "localised_fraction",
    "mean_steps",
    "mean_area",
    "n_areas",
    "n_classes",
    "exhausted",
    "fit_seconds",
    "total_seconds",
    "error",
    "warnings",
    "fitted",
    "fingerprint",
    "settings",
    "key",
)
"""Columns of ``lostmetric results`` exports, in order. ``fingerprint`` names the dataset's
contents (its first 16 hex digits) and ``settings`` is every setting as JSON, so that rows of
two readings of one method (``--pose odometry``, say) can be told apart; ``random_state`` is
the module's fit seed (`Configuration.fit_seed`), which reproduces the fit by hand."""


def export_columns(spec: str | None) -> list[str]:
    """The export columns a comma-separated ``spec`` names, in its order (all of
    `EXPORT_COLUMNS` when ``None``); ``InputError`` naming an unknown or repeated one."""
    if spec is None:
        return list(EXPORT_COLUMNS)
    names = [c.strip() for c in spec.split(",")]
    for c in names:
        if c not in EXPORT_COLUMNS:
            raise InputError(
                f"--columns: no column {c!r}; the columns are {', '.join(EXPORT_COLUMNS)}"
            )
        if names.count(c) > 1:
            raise InputError(f"--columns: {c!r} is given twice")
    return names


def export_row(result: ConfigResult, columns: Sequence[str] = EXPORT_COLUMNS) -> dict[str, Any]:
    """Flat dictionary of a result's ``columns`` of `EXPORT_COLUMNS` (JSON text for params,
    fitted and settings)."""
    out = {c: getattr(result, c) for c in EXPORT_COLUMNS}
    out["params"] = json.dumps(result.params, sort_keys=True)
    out["warnings"] = "; ".join(result.warnings)
    out["fitted"] = json.dumps(result.fitted, sort_keys=True)
    out["fingerprint"] = result.fingerprint[:16]
    out["settings"] = json.dumps(result.settings, sort_keys=True)
    return {c: out[c] for c in columns}


def export_rows(
    results: Sequence[ConfigResult], fmt: str, columns: Sequence[str] = EXPORT_COLUMNS
) -> str:
    """Render results as ``csv``, ``markdown`` or ``latex`` text (one row per configuration)."""
    return format_table([export_row(r, columns) for r in results], list(columns), fmt)


def _cell(value: object) -> str:
    if isinstance(value, float):
        return f"{value:.6g}"
    return str(value)


_LATEX_SPECIALS = {
    "\\": r"\textbackslash{}",
    "&": r"\&",
    "%": r"\%",
    "$": r"\$",
    "#": r"\#",
    "_": r"\_",
    "{": r"\{",
    "}": r"\}",
    "~": r"\textasciitilde{}",
    "^": r"\textasciicircum{}",
}


def latex_escape(text: str) -> str:
    """Escape LaTeX special characters in ``text``."""
    return "".join(_LATEX_SPECIALS.get(ch, ch) for ch in text)


def _md_cell(text: str) -> str:
    """A Markdown table cell: ``|`` escaped, line breaks as ``<br>`` (a break would end the row)."""
    return "<br>".join(text.replace("|", "\\|").splitlines()) if text else text


def format_table(rows: Sequence[dict], columns: Sequence[str], fmt: str) -> str:
    """Render dictionaries as a ``csv``, ``markdown`` or ``latex`` table over ``columns``."""
    if fmt == "csv":
        buf = io.StringIO()
        writer = csv.DictWriter(buf, fieldnames=list(columns), lineterminator="\n")
        writer.writeheader()
        for row in rows:
            writer.writerow({c: row[c] for c in columns})
        return buf.getvalue()
    cells = [[_cell(row[c]) for c in columns] for row in rows]
    if fmt == "markdown":

        def md(values: Sequence[str]) -> str:
            return "| " + " | ".join(_md_cell(v) for v in values) + " |"

        lines = [md(columns), "| " + " | ".join("---" for _ in columns) + " |"]
        lines += [md(r) for r in cells]
        return "\n".join(lines) + "\n"
    if fmt == "latex":
        lines = [
            r"\begin{tabular}{" + "l" * len(columns) + "}",
            r"\hline",
            " & ".join(latex_escape(c) for c in columns) + r" \\",
            r"\hline",
        ]
        lines += [" & ".join(latex_escape(v) for v in r) + r" \\" for r in cells]
        lines += [r"\hline", r"\end{tabular}"]
        return "\n".join(lines) + "\n"
    raise InputError(f"unknown export format {fmt!r} (choose csv, markdown or latex)")
