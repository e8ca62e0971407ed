"""The results store: one SQLite row per finished configuration, keyed by its hash.

SQLite (standard library ``sqlite3``) in WAL mode. Results are only ever inserted once their
computation has finished, in a single transaction each, so a run killed at any point leaves every
finished configuration stored and nothing half-written; a rerun skips what is stored.
"""

from __future__ import annotations

import json
import os
import sqlite3
import time
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from lostmetric.errors import InputError, counted

SCHEMA_VERSION = 1

_COLUMNS = {
    "key": "TEXT PRIMARY KEY",
    "dataset": "TEXT NOT NULL",
    "fingerprint": "TEXT NOT NULL",
    "settings": "TEXT NOT NULL",
    "signature": "TEXT NOT NULL",
    "module": "TEXT NOT NULL",
    "params": "TEXT NOT NULL",
    "n": "INTEGER NOT NULL",
    "seed": "INTEGER NOT NULL",
    "random_state": "INTEGER NOT NULL",
    "rmse": "REAL",
    "localised_fraction": "REAL",
    "mean_steps": "REAL",
    "mean_area": "REAL",
    "n_areas": "REAL",
    "n_classes": "INTEGER NOT NULL",
    "scores": "BLOB NOT NULL",
    "steps": "BLOB NOT NULL",
    "areas": "BLOB NOT NULL",
    "fit_seconds": "REAL NOT NULL",
    "total_seconds": "REAL NOT NULL",
    "created": "REAL NOT NULL",
    "error": "TEXT",
    "warnings": "TEXT NOT NULL DEFAULT '[]'",
    "fitted": "TEXT NOT NULL DEFAULT '{}'",
    "map_labels": "BLOB",
    "exhausted": "INTEGER",
}
"""The ``results`` table: column -> SQL declaration, in `ConfigResult` field order."""

_ADDED_COLUMNS = ("warnings", "fitted", "map_labels", "exhausted")
"""Columns added after schema 1 was released; older stores gain them when opened."""

_SCHEMA = (
    "CREATE TABLE IF NOT EXISTS meta (name TEXT PRIMARY KEY, value TEXT NOT NULL);\n"
    "CREATE TABLE IF NOT EXISTS results (\n"
    + ",\n".join(f"    {name} {decl}" for name, decl in _COLUMNS.items())
    + "\n);\n"
    "CREATE INDEX IF NOT EXISTS results_method ON results (fingerprint, signature, module);\n"
)

_JSON_COLUMNS = ("settings", "params", "warnings", "fitted")
_FLOAT_BLOBS = ("scores", "steps", "areas")
_NULL_NAN = ("rmse", "localised_fraction", "mean_steps", "mean_area", "n_areas")


@dataclass
class ConfigResult:
    """The outcome of one configuration.

    Attributes
    ----------
    key : str
        Configuration key (see :func:`lostmetric.benchmark.config.config_key`).
    rmse : float
        Lost-metric RMSE (equation 4) pooled over the test runs; 0 best, 1 worst.
    localised_fraction : float
        Fraction of localisation paths that localised.
    mean_steps : float
        Mean localisation steps per path (perception areas).
    mean_area : float
        Mean localisation area per path, robot-area units.
    n_areas : float
        Mean number of perception areas per test inference map.
    n_classes : int
        Number of distinct classes the fitted module produced on the test runs.
    scores, steps, areas : ndarray
        Per-path ``f_lost`` values, steps and areas (robot-area units), in path order.
    fit_seconds, total_seconds : float
        Wall time spent fitting the classifier and in the whole configuration, seconds.
    error : str or None
        Why the module could not be built, fitted or could not classify with these settings
        (for instance fewer classes than its minimum); such a configuration has NaN metrics,
        is counted as failed in Table 2, and is stored so that a rerun does not try it again.
    warnings : list of str
        Distinct warnings raised while fitting and classifying (``Category: message``).
    fitted : dict
        What the fitted module chose: ``n_centres`` and, when the module has them,
        ``threshold`` (Leader), ``m``, ``n_collapsed``, ``n_iter`` (Fuzzy C-Means).
    map_labels : ndarray of int or None
        The classes the fitted module predicted for the first test run, one per frame, from
        which the report draws the best configuration's inference map (Figure 9) without
        refitting; ``None`` for failed configurations, non-integer classes and results stored
        before the labels were kept.
    exhausted : int or None
        Localisation paths whose search ran out of budget (``Settings.max_states``) and count
        as lost; ``None`` for failed configurations and results stored before it was kept.
    """

    key: str
    dataset: str
    fingerprint: str
    settings: dict
    signature: str
    module: str
    params: dict
    n: int
    seed: int
    random_state: int
    rmse: float
    localised_fraction: float
    mean_steps: float
    mean_area: float
    n_areas: float
    n_classes: int
    scores: np.ndarray
    steps: np.ndarray = field(default_factory=lambda: np.zeros(0))
    areas: np.ndarray = field(default_factory=lambda: np.zeros(0))
    fit_seconds: float = 0.0
    total_seconds: float = 0.0
    created: float = 0.0
    error: str | None = None
    warnings: list = field(default_factory=list)
    fitted: dict = field(default_factory=dict)
    map_labels: np.ndarray | None = None
    exhausted: int | None = None

    def __repr__(self) -> str:
        outcome = (
            f"rmse={self.rmse:.4f}, {counted(len(self.scores), 'path')}"
            if self.ok
            else f"error={self.error!r}"
        )
        return (
            f"ConfigResult(key={self.key!r}, {self.signature}/{self.module}, n={self.n}, "
            f"seed={self.seed}, {outcome})"
        )

    @property
    def ok(self) -> bool:
        """Whether the configuration could be computed (``error`` is ``None``)."""
        return self.error is None


def _null_nan(value: float) -> float | None:
    value = float(value)
    return None if np.isnan(value) else value


def _blob(values: np.ndarray) -> bytes:
    return np.ascontiguousarray(values, dtype="<f8").tobytes()


def _unblob(data: bytes) -> np.ndarray:
    return np.frombuffer(data, dtype="<f8").copy()


def _labels_blob(labels: np.ndarray | None) -> bytes | None:
    if labels is None or np.asarray(labels).dtype.kind not in "iu":
        return None
    return np.ascontiguousarray(labels, dtype="<i8").tobytes()


def _to_sql(result: ConfigResult, created: float) -> tuple:
    """The row of ``result`` in `_COLUMNS` order."""
    row: dict[str, Any] = {name: getattr(result, name) for name in _COLUMNS}
    for name in _JSON_COLUMNS:
        row[name] = json.dumps(row[name], sort_keys=name != "warnings")
    row["warnings"] = json.dumps(list(result.warnings))
    for name in _FLOAT_BLOBS:
        row[name] = _blob(row[name])
    for name in _NULL_NAN:
        row[name] = _null_nan(row[name])
    for name in ("n", "seed", "random_state", "n_classes"):
        row[name] = int(row[name])
    row["fit_seconds"] = float(result.fit_seconds)
    row["total_seconds"] = float(result.total_seconds)
    row["created"] = created
    row["map_labels"] = _labels_blob(result.map_labels)
    return tuple(row[name] for name in _COLUMNS)


def _from_sql(row: dict[str, Any]) -> ConfigResult:
    """The `ConfigResult` of a stored row (column name -> SQLite value); a value of the wrong
    type or outside its range raises ``ValueError`` (`_check_row`)."""
    d = dict(row)
    for name in _JSON_COLUMNS:
        d[name] = json.loads(d[name])
    for name in _FLOAT_BLOBS:
        d[name] = _unblob(d[name])
    for name in _NULL_NAN:
        d[name] = float("nan") if d[name] is None else d[name]
    labels = d.get("map_labels")
    d["map_labels"] = None if labels is None else np.frombuffer(labels, dtype="<i8").copy()
    _check_row(d)
    return ConfigResult(**d)


_INT_COLUMNS = {"n": 1, "seed": 0, "random_state": 0, "n_classes": 0}
"""Integer columns and their smallest value."""
_UNIT_COLUMNS = ("rmse", "localised_fraction")
"""Real columns of a computed configuration that lie in [0, 1]."""


def _check_row(d: dict[str, Any]) -> None:
    """Refuse (``ValueError``) a row whose values no benchmark writes: a store edited by hand
    or by another program, which would otherwise crash or print an RMSE of -0.5 as valid."""
    for name, low in _INT_COLUMNS.items():
        value = d[name]
        if not isinstance(value, int) or value < low:
            raise ValueError(f"{name} is {value!r}, expected an integer >= {low}")
    exhausted = d.get("exhausted")
    if exhausted is not None and (not isinstance(exhausted, int) or exhausted < 0):
        raise ValueError(f"exhausted is {exhausted!r}, expected an integer >= 0 or NULL")
    for name in (*_NULL_NAN, "fit_seconds", "total_seconds", "created"):
        value = d[name]
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise ValueError(f"{name} is {value!r}, expected a number")
    if d["error"] is not None:
        return
    for name in _UNIT_COLUMNS:
        if not 0.0 <= d[name] <= 1.0:
            raise ValueError(f"{name} is {d[name]!r}, expected a value in [0, 1]")
    for name in ("mean_steps", "mean_area", "n_areas"):
        if d[name] < 0:  # NaN (no path localised) passes
            raise ValueError(f"{name} is {d[name]!r}, expected a value >= 0")
    scores = d["scores"]
    if scores.size and not (
        np.isfinite(scores).all() and (scores >= 0).all() and (scores <= 1).all()
    ):
        raise ValueError("scores outside [0, 1]")


class ResultStore:
    """SQLite-backed store of configuration results.

    Parameters
    ----------
    path : str or os.PathLike
        Database file; created (with its folder) when missing, unless ``readonly``.
        ``":memory:"``: a store in memory only, gone when closed.
    readonly : bool
        Only read: the file must exist and is opened read-only (``lostmetric results``).

    Notes
    -----
    Only the process that owns the store writes to it (the benchmark driver); workers return
    results, they never open the database. WAL mode lets ``lostmetric results`` read while a
    benchmark is writing. An existing file is first opened read-only and its tables checked, so
    an SQLite file of another application is refused untouched. A store this object created
    and that is still empty when the ``with`` block fails is removed again.
    """

    def __init__(self, path: str | os.PathLike, readonly: bool = False):
        self.path = Path(path)
        self.readonly = readonly
        self._created = False
        if self.path.is_dir():
            raise InputError("is a folder, expected a results database file", path)
        exists = self.path.exists()
        if readonly and not exists:
            raise InputError("no results database (run `lostmetric bench` first)", path)
        if exists and self.path.stat().st_size > 0:
            self._check_schema()
        elif readonly:
            raise InputError("empty file, not a lostmetric results database", path)
        try:
            if readonly:
                self._conn = sqlite3.connect(readonly_uri(self.path), uri=True, timeout=30.0)
                return
            self.path.parent.mkdir(parents=True, exist_ok=True)
            self._created = not exists and os.fspath(path) != ":memory:"
            self._conn = sqlite3.connect(self.path, timeout=30.0)
            self._conn.execute("PRAGMA journal_mode=WAL")
            self._conn.execute("PRAGMA synchronous=NORMAL")
            with self._conn:
                self._conn.executescript(_SCHEMA)
                self._conn.execute(
                    "INSERT OR IGNORE INTO meta (name, value) VALUES ('schema', ?)",
                    (str(SCHEMA_VERSION),),
                )
            have = {r[1] for r in self._conn.execute("PRAGMA table_info(results)")}
            with self._conn:
                for name in _ADDED_COLUMNS:
                    if name not in have:
                        self._conn.execute(
                            f"ALTER TABLE results ADD COLUMN {name} {_COLUMNS[name]}"
                        )
        except sqlite3.Error as exc:
            raise InputError(f"cannot open the results database ({exc})", source=path) from None

    def _check_schema(self) -> None:
        """Refuse, without writing to it, a file that is not a lostmetric store of our version."""
        try:
            conn = sqlite3.connect(readonly_uri(self.path), uri=True, timeout=30.0)
            try:
                names = {
                    r[0]
                    for r in conn.execute("SELECT name FROM sqlite_master WHERE type='table'")
                    if not r[0].startswith("sqlite_")
                }
                triggers = [
                    r[0]
                    for r in conn.execute("SELECT name FROM sqlite_master WHERE type='trigger'")
                ]
                version = None
                if names == {"meta", "results"}:
                    version = conn.execute("SELECT value FROM meta WHERE name='schema'").fetchone()
            finally:
                conn.close()
        except sqlite3.Error as exc:
            raise InputError(f"not a lostmetric results database ({exc})", self.path) from None
        if names != {"meta", "results"}:
            shown = ", ".join(sorted(names)[:5]) or "none"
            raise InputError(
                f"not a lostmetric results database (its tables: {shown}); left untouched",
                self.path,
            )
        if triggers:
            raise InputError(
                f"holds a trigger ({triggers[0]}), which a lostmetric results database never "
                "has and which would run on every write; left untouched",
                self.path,
            )
        if version is None or version[0] != str(SCHEMA_VERSION):
            raise InputError(
                f"unsupported results schema {version[0] if version else None!r} "
                f"(this is version {SCHEMA_VERSION})",
                self.path,
            )

    def close(self) -> None:
        """Close the database connection."""
        self._conn.close()

    def __enter__(self) -> ResultStore:
        return self

    def __exit__(self, exc_type, *exc) -> None:
        empty = self._created and exc_type is not None and len(self) == 0
        self.close()
        if empty:
            for suffix in ("", "-wal", "-shm", "-journal"):
                Path(f"{self.path}{suffix}").unlink(missing_ok=True)

    def __len__(self) -> int:
        return self._conn.execute("SELECT COUNT(*) FROM results").fetchone()[0]

    def __contains__(self, key: str) -> bool:
        return (
            self._conn.execute("SELECT 1 FROM results WHERE key=?", (key,)).fetchone() is not None
        )

    def done_keys(self, keys: Iterable[str]) -> set[str]:
        """Return the subset of ``keys`` already stored."""
        keys = list(keys)
        found: set[str] = set()
        for i in range(0, len(keys), 500):
            chunk = keys[i : i + 500]
            marks = ",".join("?" * len(chunk))
            rows = self._conn.execute(f"SELECT key FROM results WHERE key IN ({marks})", chunk)
            found.update(r[0] for r in rows)
        return found

    def put(self, result: ConfigResult) -> None:
        """Insert one finished result (a no-op if its key is already stored)."""
        created = result.created or time.time()
        try:
            self._insert(result, created)
        except sqlite3.Error as exc:
            raise InputError(f"cannot write the result ({exc})", self.path) from None

    def _insert(self, result: ConfigResult, created: float) -> None:
        with self._conn:
            self._conn.execute(
                f"INSERT OR IGNORE INTO results ({', '.join(_COLUMNS)}) "
                f"VALUES ({','.join('?' * len(_COLUMNS))})",
                _to_sql(result, created),
            )

    def get(self, key: str) -> ConfigResult | None:
        """Return the stored result for ``key``, or ``None``."""
        rows = self._select("WHERE key=?", (key,))
        return rows[0] if rows else None

    def get_many(self, keys: Sequence[str]) -> dict[str, ConfigResult]:
        """Return ``{key: result}`` for the stored ones among ``keys``."""
        out: dict[str, ConfigResult] = {}
        keys = list(keys)
        for i in range(0, len(keys), 500):
            chunk = keys[i : i + 500]
            marks = ",".join("?" * len(chunk))
            for r in self._select(f"WHERE key IN ({marks})", chunk):
                out[r.key] = r
        return out

    def query(
        self,
        dataset: str | None = None,
        signature: str | None = None,
        module: str | None = None,
    ) -> list[ConfigResult]:
        """Return stored results, optionally filtered, ordered by method, ``n`` and seed."""
        clauses, values = [], []
        for column, value in (("dataset", dataset), ("signature", signature), ("module", module)):
            if value is not None:
                clauses.append(f"{column}=?")
                values.append(value)
        where = ("WHERE " + " AND ".join(clauses)) if clauses else ""
        return self._select(where + " ORDER BY dataset, signature, module, n, seed", values)

    def names(self, column: str) -> list[str]:
        """The distinct stored values of ``column`` (``dataset``, ``signature`` or ``module``),
        sorted: what `query` can filter by."""
        if column not in ("dataset", "signature", "module"):
            raise InputError(f"column must be dataset, signature or module, got {column!r}")
        cur = self._conn.execute(f"SELECT DISTINCT {column} FROM results ORDER BY {column}")
        return [row[0] for row in cur.fetchall()]

    def _select(self, tail: str, values: Sequence) -> list[ConfigResult]:
        cur = self._conn.execute(f"SELECT * FROM results {tail}", list(values))
        names = [d[0] for d in cur.description]
        out = []
        for raw in cur.fetchall():
            row = dict(zip(names, raw, strict=True))
            try:
                out.append(_from_sql(row))
            except (ValueError, TypeError, KeyError) as exc:
                raise InputError(
                    f"a damaged row: {exc}", self.path, f"the row of key {row.get('key')!r}"
                ) from None
        return out


def check_store(path: str | os.PathLike) -> None:
    """Refuse (`InputError`), before any work, a store path that cannot become our store."""
    path = Path(path)
    if path.is_dir() or (path.exists() and path.stat().st_size > 0):
        ResultStore(path, readonly=True).close()


def readonly_uri(path: Path) -> str:
    """URI opening ``path`` read-only; with no ``-wal`` file no one is writing, so it is opened
    immutable and SQLite leaves no ``-wal`` or ``-shm`` file behind."""
    from urllib.parse import quote

    uri = f"file:{quote(str(path.resolve()))}?mode=ro"
    return uri if Path(f"{path}-wal").exists() else uri + "&immutable=1"
