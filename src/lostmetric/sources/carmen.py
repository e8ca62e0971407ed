"""Carmen log files (``.log`` or gzip ``.log.gz``): laser runs.

Lines read (others, ``PARAM``, ``NEFF`` and ``#`` comments, are skipped):

- ``FLASER n r1 ... rn x y theta odom_x odom_y odom_theta ipc_timestamp ipc_hostname
  logger_timestamp``: n ranges (metres) over the laser's field of view, the corrected laser pose,
  the raw odometry pose (metres, radians) and timestamps (seconds);
- ``ODOM x y theta tv rv accel ipc_timestamp ipc_hostname logger_timestamp``: raw odometry.

A run has one frame per FLASER line, timed by its ``ipc_timestamp``. Its ``odom`` is the pose
chosen with ``pose`` (``"corrected"`` or ``"odometry"``) and its ``truth`` is the corrected pose.
Real logs have timestamps that repeat or step back (the Orebro log's are all 0): by default
(``strict=False``) a timestamp that does not increase becomes the previous one plus 1 ms, and a log
whose timestamps are all equal is timed by line order at 1 s a frame; the count of repaired
timestamps is kept in ``run.meta["source"]["time_repairs"]``. ``strict=True`` raises instead.
"""

from __future__ import annotations

import gzip
import io
import os
import zlib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from lostmetric.errors import InputError
from lostmetric.jsonfile import require_regular_file
from lostmetric.signatures import range_signatures
from lostmetric.sources.run import Run, check_increasing

POSES = ("corrected", "odometry")
_GZIP_MAGIC = b"\x1f\x8b"


@dataclass
class CarmenLog:
    """The FLASER and ODOM content of a Carmen log.

    Attributes
    ----------
    t : ndarray (n,)
        FLASER ipc timestamps, seconds, as written.
    ranges : ndarray (n, beams) float32
        Laser ranges, metres.
    corrected : ndarray (n, 3)
        Corrected laser poses (x, y metres, theta radians).
    odometry : ndarray (n, 3)
        Raw odometry poses at each scan.
    lines : ndarray (n,) int
        Line number (1-based) of each FLASER line.
    odom : ndarray (m, 7)
        ODOM lines: x, y, theta, tv, rv, accel, ipc_timestamp.
    params : dict of str to str
        PARAM lines.
    """

    t: np.ndarray
    ranges: np.ndarray
    corrected: np.ndarray
    odometry: np.ndarray
    lines: np.ndarray
    odom: np.ndarray
    params: dict[str, str] = field(default_factory=dict)


def _open_text(path: Path) -> io.TextIOBase:
    with open(path, "rb") as fh:
        magic = fh.read(2)
    if magic == _GZIP_MAGIC:
        return io.TextIOWrapper(gzip.open(path, "rb"), encoding="utf-8", errors="replace")
    return open(path, encoding="utf-8", errors="replace")


def _floats(parts: list[str], path: Path, ln: int, kind: str) -> np.ndarray:
    try:
        arr = np.array(parts, dtype=np.float64)
    except ValueError as exc:
        raise InputError(
            f"{kind} line has a field that is not a number", path, f"line {ln}"
        ) from exc
    return arr


def read_carmen_log(path: str | os.PathLike) -> CarmenLog:
    """Parse a Carmen log; errors name the file and line (bad gzip, malformed FLASER or ODOM)."""
    path = require_regular_file(path)
    t, ranges, corr, odo, lines, odom_rows = [], [], [], [], [], []
    params: dict[str, str] = {}
    beams = None
    ln = 0
    try:
        with _open_text(path) as fh:
            for ln, line in enumerate(fh, start=1):
                parts = line.split()
                if not parts:
                    continue
                tag = parts[0]
                if tag == "FLASER":
                    try:
                        n = int(parts[1])
                    except (IndexError, ValueError) as exc:
                        raise InputError(
                            "FLASER line has no range count", path, f"line {ln}"
                        ) from exc
                    if n < 1:
                        raise InputError(
                            f"FLASER line says {n} ranges, expected at least 1", path, f"line {ln}"
                        )
                    if len(parts) != n + 11:
                        got = len(parts) - 11
                        raise InputError(
                            f"malformed FLASER line: says {n} ranges but has {got} range fields "
                            f"(expected {n + 11} fields in all, got {len(parts)})",
                            path,
                            f"line {ln}",
                        )
                    if beams is None:
                        beams = n
                    elif n != beams:
                        raise InputError(
                            f"FLASER line has {n} ranges, earlier ones {beams}", path, f"line {ln}"
                        )
                    vals = _floats(parts[2 : n + 9], path, ln, "FLASER")
                    ts = _floats([parts[n + 8]], path, ln, "FLASER")[0]
                    if not np.isfinite(vals[n:]).all() or not np.isfinite(ts):
                        raise InputError(
                            "FLASER pose or timestamp is not finite", path, f"line {ln}"
                        )
                    ranges.append(vals[:n])
                    corr.append(vals[n : n + 3])
                    odo.append(vals[n + 3 : n + 6])
                    t.append(ts)
                    lines.append(ln)
                elif tag == "ODOM":
                    if len(parts) != 10:
                        raise InputError(
                            f"malformed ODOM line: expected 10 fields, got {len(parts)}",
                            path,
                            f"line {ln}",
                        )
                    odom_rows.append(_floats(parts[1:8], path, ln, "ODOM"))
                elif tag == "PARAM" and len(parts) >= 3:
                    params[parts[1]] = parts[2]
    except (gzip.BadGzipFile, EOFError, zlib.error) as exc:
        raise InputError(f"corrupt gzip data ({exc})", path, f"line {ln + 1}") from exc
    except OSError as exc:
        raise InputError(f"cannot read log ({exc})", path, f"line {ln + 1}") from exc
    if not t:
        raise InputError("no FLASER lines", path)
    return CarmenLog(
        t=np.asarray(t),
        ranges=np.asarray(ranges, dtype=np.float32),
        corrected=np.asarray(corr),
        odometry=np.asarray(odo),
        lines=np.asarray(lines),
        odom=np.asarray(odom_rows).reshape(-1, 7),
        params=params,
    )


def repair_times(t: np.ndarray, step: float = 1e-3) -> tuple[np.ndarray, int]:
    """Make timestamps strictly increasing, keeping their order (see the module docstring).

    Returns the repaired times (seconds) and how many were changed.
    """
    t = np.asarray(t, dtype=np.float64)
    if len(t) > 1 and np.all(t == t[0]):
        return np.arange(len(t), dtype=np.float64), len(t) - 1
    out = t.copy()
    changed = 0
    for i in range(1, len(out)):
        if out[i] <= out[i - 1]:
            out[i] = out[i - 1] + step
            changed += 1
    return out, changed


def read_carmen(
    path: str | os.PathLike,
    *,
    pose: str = "corrected",
    max_range: float | None = None,
    sectors: int = 128,
    strict: bool = False,
    name: str | None = None,
) -> Run:
    """Read a Carmen log as a laser run with ``range`` signatures.

    Parameters
    ----------
    path : path-like
        ``.log`` or ``.log.gz`` file.
    pose : {"corrected", "odometry"}
        Which FLASER pose becomes the run's ``odom``.
    max_range : float, optional
        Laser maximum range in metres; by default the largest reading in the log (the saturation
        value the laser writes for no return: 50 m in aces, 81.83 m in intel, 32.767 m in orebro).
    sectors : int
        Sectors of the ``range`` signature.
    strict : bool
        Raise on timestamps that do not increase, instead of repairing them.
    name : str, optional
        Run name; by default the file name without ``.log``/``.log.gz``.
    """
    if pose not in POSES:
        raise InputError(f"pose must be one of {POSES}, got {pose!r}")
    path = Path(path)
    log = read_carmen_log(path)
    if strict:
        check_increasing(log.t, path, lambda i: f"line {log.lines[i]}")
        t, repairs = log.t, 0
    else:
        t, repairs = repair_times(log.t)
    valid = log.ranges[np.isfinite(log.ranges) & (log.ranges > 0)]
    if not valid.size:
        raise InputError("no laser reading is a finite positive range", path)
    mr = float(max_range) if max_range is not None else float(valid.max())
    sig = range_signatures(log.ranges, mr, sectors)
    stem = path.name.removesuffix(".gz").removesuffix(".log")
    return Run(
        name=name or stem,
        t=t,
        odom=log.corrected if pose == "corrected" else log.odometry,
        truth=log.corrected,
        signatures={"range": sig},
        scans=log.ranges,
        kind="laser",
        meta={
            "source": {
                "reader": "carmen",
                "path": str(path),
                "pose": pose,
                "beams": int(log.ranges.shape[1]),
                "odom_lines": int(log.odom.shape[0]),
                "time_repairs": int(repairs),
            },
            "signature_params": {"range": {"max_range": mr, "sectors": int(sectors)}},
        },
    )


read_run = read_carmen  # the name every reader module offers
