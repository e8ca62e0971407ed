"""Carmen log files (``.log`` or gzip ``.log.gz``): laser runs.

Lines read (others, ``PARAM``, ``NEFF`` and ``#`` comments, are skipped):

- ``FLASER n r1 ... rn x y theta odom_x odom_y odom_theta ipc_timestamp ipc_hostname
  logger_timestamp``: n ranges (metres) over the laser's field of view, the corrected laser pose,
  the raw odometry pose (metres, radians) and timestamps (seconds);
- ``ODOM x y theta tv rv accel ipc_timestamp ipc_hostname logger_timestamp``: raw odometry.

A run has one frame per FLASER line. Its ``odom`` is the pose chosen with ``pose``
(``"corrected"`` or ``"odometry"``) and its ``truth`` is the corrected pose.

**Clocks.** A scan is timed by its ``ipc_timestamp`` when that clock is usable (see
`clock_problems`: no negative stamps, at least half the values distinct, at most 5% that do not
increase, no jump beyond 1000 median scan intervals). Otherwise the scan takes the time of the ODOM
stream, interpolated by line position between the ODOM lines around it, when that stream's clock is
usable; otherwise the scan order, at 1 s a scan. Either fallback is reported in
``run.meta["source"]["warnings"]``. On a usable clock a timestamp that does not increase becomes the
previous one plus 1 ms; ``run.meta["source"]["time_repairs"]`` counts the changed timestamps and
``time_source`` says which clock was used. ``strict=True`` raises on the first timestamp that does
not increase instead.

**Ranges.** Readings at or above the log's no-return value and +inf are no-returns. The
no-return value is the log's largest reading when that value makes up at least 0.1% of the
readings and is at least 4 times the median: 50 m in aces, 81.83 m in intel, 32.767 m in orebro.
The signatures use one maximum range for every log, `DEFAULT_MAX_RANGE` (30 m), unless
``max_range`` is given: returns beyond it count as it.
"""

from __future__ import annotations

import gzip
import io
import os
import zlib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from lostmetric.errors import InputError, plain_number_text
from lostmetric.jsonfile import require_regular_file
from lostmetric.signatures import DEFAULT_MAX_RANGE, laser_params, laser_signatures
from lostmetric.sources.common import check_increasing
from lostmetric.sources.run import Run

POSES = ("corrected", "odometry")
NO_RETURN_SHARE = 1e-3
"""The largest reading of a log is its no-return value when it makes up this share of readings..."""
NO_RETURN_RATIO = 4.0
"""...and is at least this many times the median reading (11.8 to 53 in the five shared logs)."""
MAX_LINE_CHARS = 4_000_000
"""Longest line read, in characters: a FLASER line of 180 ranges is about 1,500; this bounds
the memory one line of a small compressed file can take."""
_FLOAT32_MAX = float(np.finfo(np.float32).max)
MAX_JUMP = 1000.0
"""A clock that jumps forward by more than this many median scan intervals is unusable."""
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
    odom_line_numbers : ndarray (m,) int
        Line number (1-based) of each ODOM line.
    params : dict of str to str
        PARAM lines.
    """

    t: np.ndarray
    ranges: np.ndarray
    corrected: np.ndarray
    odometry: np.ndarray
    lines: np.ndarray
    odom: np.ndarray
    odom_line_numbers: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=int))
    params: dict[str, str] = field(default_factory=dict)


def _open_text(path: Path) -> io.TextIOBase:
    with open(path, "rb") as fh:
        magic = fh.read(2)
    if magic == _GZIP_MAGIC:
        return io.TextIOWrapper(gzip.open(path, "rb"), encoding="utf-8-sig", errors="replace")
    return open(path, encoding="utf-8-sig", errors="replace")


def _floats(parts: list[str], path: Path, ln: int, kind: str) -> np.ndarray:
    try:
        if not plain_number_text("".join(parts)):
            raise ValueError(parts)
        arr = np.array(parts, dtype=np.float64)
    except ValueError as exc:
        raise InputError(
            f"{kind} line has a field that is not a number", path, f"line {ln}"
        ) from exc
    return arr


def read_carmen_log(path: str | os.PathLike) -> CarmenLog:
    """Parse a Carmen log; errors name the file and line (bad gzip, malformed FLASER or ODOM)."""
    path = require_regular_file(path)
    t, ranges, corr, odo, lines, odom_rows, odom_lines = [], [], [], [], [], [], []
    params: dict[str, str] = {}
    beams = None
    ln = 0
    try:
        with _open_text(path) as fh:
            for ln, line in enumerate(iter(lambda: fh.readline(MAX_LINE_CHARS + 1), ""), start=1):
                if len(line) > MAX_LINE_CHARS:
                    raise InputError(
                        f"line is longer than {MAX_LINE_CHARS:,} characters (not a Carmen log?)",
                        path,
                        f"line {ln}",
                    )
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
                    if (np.abs(vals[:n]) > _FLOAT32_MAX).any():
                        raise InputError(
                            "FLASER range beyond the float32 scans' range "
                            f"({np.abs(vals[:n]).max():g} m)",
                            path,
                            f"line {ln}",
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
                    row = _floats(parts[1:8], path, ln, "ODOM")
                    if not np.isfinite(row).all():
                        raise InputError("ODOM value is not finite", path, f"line {ln}")
                    odom_rows.append(row)
                    odom_lines.append(ln)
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
        odom_line_numbers=np.asarray(odom_lines, dtype=int),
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


def clock_problems(t: np.ndarray) -> list[str]:
    """Why a clock (timestamps in seconds, in line order) cannot time the scans; empty if usable.

    A clock is unusable when it has a negative stamp, fewer distinct values than half its
    length, more than 5% of steps that do not increase, or a forward jump of more than
    `MAX_JUMP` median intervals (the scan rate).
    """
    t = np.asarray(t, dtype=np.float64)
    n = t.size
    if n < 2:
        return ["fewer than two timestamps"]
    out = []
    if (t < 0).any():
        out.append(f"{int((t < 0).sum())} negative timestamps")
    distinct = np.unique(t).size
    if distinct < n / 2:
        out.append(f"{distinct} distinct values for {n} timestamps")
    d = np.diff(t)
    back = int((d <= 0).sum())
    if back > 0.05 * d.size:
        out.append(f"{back} of {d.size} steps do not increase")
    pos = d[d > 0]
    if pos.size:
        med = float(np.median(pos))
        if pos.max() > MAX_JUMP * med:
            out.append(f"a jump of {pos.max():.6g} s ({pos.max() / med:.0f} scan intervals)")
    return out


def scan_times(log: CarmenLog) -> tuple[np.ndarray, int, str, list[str]]:
    """Times of the scans (seconds) and how they were found (see the module docstring).

    Returns
    -------
    t : ndarray (n,)
        Strictly increasing scan times, seconds.
    repairs : int
        Timestamps changed (the whole log when a fallback clock is used).
    source : {"ipc", "odom", "order"}
        The clock used.
    warnings : list of str
    """
    problems = clock_problems(log.t)
    if not problems:
        t, repairs = repair_times(log.t)
        warn = []
        if repairs:
            warn.append(
                f"{repairs} scan timestamps did not increase: each set 1 ms after the previous"
            )
        return t, repairs, "ipc", warn
    n = len(log.t)
    why = "; ".join(problems)
    odom_t = log.odom[:, 6] if log.odom.size else np.zeros(0)
    odom_problems = clock_problems(odom_t)
    if not odom_problems:
        odom_t, _ = repair_times(odom_t)
        t = np.interp(log.lines, log.odom_line_numbers, odom_t)
        t, _ = repair_times(t)
        return t, n, "odom", [f"unusable scan timestamps ({why}): timed by the ODOM stream"]
    odom_why = "; ".join(odom_problems) if odom_t.size else "no ODOM lines"
    return (
        np.arange(n, dtype=np.float64),
        n,
        "order",
        [
            f"unusable scan timestamps ({why}) and ODOM timestamps ({odom_why}): "
            "timed by scan order, 1 s a scan"
        ],
    )


def no_return_value(ranges: np.ndarray) -> float:
    """The log's no-return reading (metres): its largest, if frequent and far enough, else inf."""
    r = np.asarray(ranges)
    valid = r[np.isfinite(r) & (r > 0)]
    if not valid.size:
        return float("inf")
    top = float(valid.max())
    frequent = (valid >= top).mean() >= NO_RETURN_SHARE
    return top if frequent and top >= NO_RETURN_RATIO * float(np.median(valid)) else float("inf")


def read_carmen(
    path: str | os.PathLike,
    *,
    pose: str = "corrected",
    max_range: float | None = None,
    sectors: int = 128,
    strict: bool = False,
    name: str | None = None,
) -> Run:
    """Read a Carmen log as a laser run with ``range`` and ``range-sorted`` signatures.

    Parameters
    ----------
    path : path-like
        ``.log`` or ``.log.gz`` file.
    pose : {"corrected", "odometry"}
        Which FLASER pose becomes the run's ``odom``.
    max_range : float, optional
        Maximum range of the signatures in metres (default `DEFAULT_MAX_RANGE`).
    sectors : int
        Sectors of the ``range`` and ``range-sorted`` signatures.
    strict : bool
        Raise on timestamps that do not increase, instead of repairing them.
    name : str, optional
        Run name; by default the file name without ``.log``/``.log.gz``.
    """
    if pose not in POSES:
        raise InputError(f"pose must be one of {POSES}, got {pose!r}")
    path = Path(path)
    log = read_carmen_log(path)
    warnings: list[str]
    if strict:
        check_increasing(log.t, path, lambda i: f"line {log.lines[i]}")
        t, repairs, clock, warnings = log.t, 0, "ipc", []
    else:
        t, repairs, clock, warnings = scan_times(log)
    if pose == "odometry" and np.array_equal(log.odometry, log.corrected):
        warnings.append(
            "--pose odometry: this log's FLASER odometry equals its corrected pose, "
            "so the results are those of the corrected pose"
        )
    invalid = int(np.count_nonzero(~(log.ranges > 0)))  # NaN or <= 0
    if invalid:
        warnings.append(
            f"{invalid} of {log.ranges.size} range readings are NaN or not positive: ignored, "
            "as readings with no range"
        )
    mr = float(max_range) if max_range is not None else DEFAULT_MAX_RANGE
    no_return = no_return_value(log.ranges)
    sigs = laser_signatures(log.ranges, mr, sectors, no_return=no_return, source=path)
    stem = path.name.removesuffix(".gz").removesuffix(".log")
    nr = None if not np.isfinite(no_return) else no_return
    return Run(
        name=name or stem,
        t=t,
        odom=log.corrected if pose == "corrected" else log.odometry,
        truth=log.corrected,
        signatures=sigs,
        scans=log.ranges,
        kind="laser",
        meta={
            "source": {
                "reader": "carmen",
                "path": path.name,
                "pose": pose,
                "beams": int(log.ranges.shape[1]),
                "odom_lines": int(log.odom.shape[0]),
                "time_source": clock,
                "time_repairs": int(repairs),
                "no_return_m": nr,
                "warnings": warnings,
            },
            "signature_params": laser_params(mr, sectors, nr),
        },
    )


read_run = read_carmen  # the name every reader module offers
