"""Compare the Table 2 rankings of several benchmark runs (beyond the paper).

Each run is a ``lostmetric bench --out`` folder; its ``table2.csv`` ranks the methods by RMSE.
For each pair of runs, Kendall's tau (scipy, tau-b) between the RMSEs of the methods both runs
computed measures how far the ranking, and so the paper's conclusions, depend on the reading.
"""

from __future__ import annotations

import csv
import itertools
import math
import warnings
from dataclasses import dataclass
from pathlib import Path

from lostmetric.errors import InputError, InputWarning


@dataclass(frozen=True)
class Ranking:
    """One run's Table 2: RMSE and best N per method label (``signature/module``)."""

    name: str
    rmse: dict[str, float]
    best_n: dict[str, int]

    def rank(self, labels) -> dict[str, int]:
        """Rank (1 = best) of each of ``labels`` among themselves, ties by label."""
        order = sorted(labels, key=lambda k: (self.rmse[k], k))
        return {k: i + 1 for i, k in enumerate(order)}


def parse_aliases(items) -> dict[str, str]:
    """``["hue-circular=hue"]`` -> ``{"hue-circular": "hue"}`` (signature renames)."""
    out = {}
    for item in items or []:
        a, sep, b = item.partition("=")
        if not sep or not a.strip() or not b.strip():
            raise InputError(f"--alias {item!r} must be SIGNATURE=SIGNATURE, e.g. hue-circular=hue")
        out[a.strip()] = b.strip()
    return out


def read_ranking(folder: str | Path, aliases: dict[str, str] | None = None) -> Ranking:
    """Read ``folder/table2.csv``; methods that only failed are left out."""
    folder = Path(folder)
    path = folder / "table2.csv"
    if not path.is_file():
        raise InputError("no table2.csv (not a `lostmetric bench --out` folder)", source=folder)
    aliases = aliases or {}
    rmse, best_n = {}, {}
    try:
        with open(path, newline="", encoding="utf-8-sig") as fh:
            reader = csv.DictReader(fh)
            missing = {"signature", "module", "rmse", "best_n"} - set(reader.fieldnames or [])
            if missing:
                raise InputError(f"missing columns {sorted(missing)}", source=path, where="header")
            seen: dict[str, int] = {}
            for row in reader:
                line = reader.line_num
                if None in row.values() or None in row:
                    raise InputError(
                        f"expected {len(reader.fieldnames or [])} fields", path, f"line {line}"
                    )
                label = f"{aliases.get(row['signature'], row['signature'])}/{row['module']}"
                if label in seen:
                    raise InputError(
                        f"method {label} is also on line {seen[label]}", path, f"line {line}"
                    )
                seen[label] = line
                if not row["best_n"]:
                    continue
                try:
                    value, n = float(row["rmse"]), int(row["best_n"])
                except (TypeError, ValueError):
                    raise InputError(
                        "rmse or best_n is not a number", path, f"line {line}"
                    ) from None
                if not math.isfinite(value):
                    continue
                if not 0 <= value <= 1 or n < 1:
                    raise InputError(
                        f"rmse must be in [0, 1] and best_n at least 1, got {value:g} and {n}",
                        path,
                        f"line {line}",
                    )
                rmse[label], best_n[label] = value, n
            if not seen:
                raise InputError("no methods (a header only)", path)
    except UnicodeDecodeError:
        raise InputError("not UTF-8 text", source=path) from None
    except csv.Error as exc:
        raise InputError(f"not a CSV table ({exc})", source=path) from None
    return Ranking(folder.name, rmse, best_n)


def compare_pair(a: Ranking, b: Ranking, top: int = 3) -> dict:
    """Kendall's tau between two rankings over their common methods, and who moved most."""
    from scipy.stats import kendalltau

    common = sorted(set(a.rmse) & set(b.rmse))
    out = {"a": a.name, "b": b.name, "methods": len(common)}
    if len(common) < 2:
        return {**out, "tau": None, "p_value": None, "moved": []}
    res = kendalltau([a.rmse[k] for k in common], [b.rmse[k] for k in common])
    ra, rb = a.rank(common), b.rank(common)
    moved = sorted(common, key=lambda k: (-abs(ra[k] - rb[k]), k))[:top]
    return {
        **out,
        "tau": None if math.isnan(res.statistic) else float(res.statistic),
        "p_value": None if math.isnan(res.pvalue) else float(res.pvalue),
        "best_a": min(common, key=lambda k: (a.rmse[k], k)),
        "best_b": min(common, key=lambda k: (b.rmse[k], k)),
        "moved": [{"method": k, "rank_a": ra[k], "rank_b": rb[k]} for k in moved],
    }


def compare_runs(folders, aliases: dict[str, str] | None = None) -> tuple[list[Ranking], list]:
    """Read every folder and compare every pair (in the order given).

    A pair that shares no method draws an `InputWarning` naming both folders and their
    methods, and so does one that shares a single method (no tau); when no pair shares one,
    that is an `InputError`.
    """
    rankings = [read_ranking(f, aliases) for f in folders]
    names = [r.name for r in rankings]
    if len(set(names)) != len(names):
        rankings = [
            Ranking(str(Path(f)), r.rmse, r.best_n) for f, r in zip(folders, rankings, strict=True)
        ]
    pairs = [compare_pair(a, b) for a, b in itertools.combinations(rankings, 2)]
    named = list(zip(folders, rankings, strict=True))
    apart = [
        _nothing_shared(a, b, ra, rb)
        for ((a, ra), (b, rb)), p in zip(itertools.combinations(named, 2), pairs, strict=True)
        if p["methods"] == 0
    ]
    if pairs and len(apart) == len(pairs):
        raise InputError(f"{'; '.join(apart)}: nothing to compare")
    for text in apart:
        warnings.warn(f"{text}: their row is empty", InputWarning, stacklevel=2)
    for ((a, ra), (b, rb)), p in zip(itertools.combinations(named, 2), pairs, strict=True):
        if p["methods"] == 1:
            (only,) = set(ra.rmse) & set(rb.rmse)
            warnings.warn(
                f"{a} and {b} share one method only ({only}): Kendall's tau needs two, so their "
                "row has none",
                InputWarning,
                stacklevel=2,
            )
    return rankings, pairs


def _nothing_shared(a: str | Path, b: str | Path, ra: Ranking, rb: Ranking) -> str:
    """Folders ``a`` and ``b``, which share no method, named with their methods."""

    def methods(r: Ranking) -> str:
        return ", ".join(sorted(r.rmse)) or "no method that succeeded"

    def modules(r: Ranking) -> set[str]:
        return {m.split("/", 1)[1] for m in r.rmse}

    renamable = modules(ra) & modules(rb)  # renaming a signature could make these match
    hint = " (--alias SIG=SIG renames a signature)" if renamable else ""
    return (
        f"{a} and {b} have no method in common{hint}: {a} has {methods(ra)}, {b} has {methods(rb)}"
    )
