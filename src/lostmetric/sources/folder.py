"""Runs from a folder of frames with a pose file.

Layout::

    RUN/
      frames/            PNG or JPEG frames (RGB or grey), all of one size
      poses.csv          t,x,y,theta[,frame]          (seconds, metres, metres, radians)
    or
      poses.txt|*.tum    TUM trajectory: t x y z qx qy qz qw   (yaw taken from the quaternion)
      frames.csv         frame,t   (optional; otherwise frame file names are their timestamps)

With ``poses.csv``, row i belongs to the frame named in its ``frame`` column, or, without that
column, to the i-th frame in sorted file-name order (the counts must then agree). With a TUM file,
each frame's timestamp comes from ``frames.csv`` or from a numeric file name (``1305031102.175.png``
is 1305031102.175 s), and the frame takes the nearest pose within ``tolerance`` seconds; frames with
no pose that near are dropped (their count is kept in ``run.meta["source"]``).
"""

from __future__ import annotations

import csv
import os
from pathlib import Path
from typing import Any

import numpy as np
from scipy.spatial.transform import Rotation

from lostmetric.errors import InputError, parse_float
from lostmetric.jsonfile import require_regular_file
from lostmetric.sources.common import (
    IMAGE_SUFFIXES,
    check_increasing,
    match_nearest,
    read_frames,
)
from lostmetric.sources.run import Run


def read_poses_csv(path: str | os.PathLike) -> tuple[np.ndarray, np.ndarray, list[str] | None]:
    """Read ``poses.csv`` (``t,x,y,theta[,frame]``).

    Returns
    -------
    t : ndarray (n,)
        Seconds, strictly increasing.
    poses : ndarray (n, 3)
        x, y in metres, theta in radians.
    frames : list of str or None
        The ``frame`` column, if present.
    """
    path = Path(path)
    text = read_text(path, "pose file")
    rows = csv.reader(text.splitlines())
    header = [h.strip() for h in next(rows, [])]
    need = ["t", "x", "y", "theta"]
    if any(h not in header for h in need):
        raise InputError(
            f"header must name the columns t,x,y,theta[,frame], got {header}", path, "line 1"
        )
    col = {h: header.index(h) for h in need}
    fcol = header.index("frame") if "frame" in header else None
    t, poses, names, lines = [], [], [], []
    for ln, row in enumerate(rows, start=2):
        if not row or not "".join(row).strip() or row[0].lstrip().startswith("#"):
            continue
        if len(row) != len(header):
            raise InputError(f"expected {len(header)} fields, got {len(row)}", path, f"line {ln}")
        vals = [parse_float(row[col[h]].strip(), h, path, ln, "is not finite") for h in need]
        t.append(vals[0])
        poses.append(vals[1:])
        lines.append(ln)
        if fcol is not None:
            names.append(row[fcol].strip())
    if not t:
        raise InputError("no poses", path)
    t_arr = np.asarray(t)
    check_increasing(t_arr, path, lambda i: f"line {lines[i]}")
    return t_arr, np.asarray(poses), (names if fcol is not None else None)


def read_text(path: Path, what: str) -> str:
    """A UTF-8 text file (a byte-order mark is dropped); unreadable or not UTF-8: `InputError`."""
    require_regular_file(path)
    try:
        return path.read_text(encoding="utf-8-sig")
    except OSError as exc:
        raise InputError(f"cannot read {what} ({exc.strerror or exc})", path) from None
    except UnicodeDecodeError as exc:
        raise InputError(f"{what} is not UTF-8 text (byte {exc.start})", path) from None


def read_tum(path: str | os.PathLike) -> tuple[np.ndarray, np.ndarray]:
    """Read a TUM trajectory (``t x y z qx qy qz qw``) as times and planar poses (x, y, yaw)."""
    path = Path(path)
    text = read_text(path, "trajectory")
    rows, lines = [], []
    for ln, line in enumerate(text.splitlines(), start=1):
        line = line.strip()
        if not line or line.startswith("#"):
            continue
        parts = line.replace(",", " ").split()
        if len(parts) != 8:
            raise InputError(
                f"a TUM line has 8 fields (t x y z qx qy qz qw), got {len(parts)}",
                path,
                f"line {ln}",
            )
        names = ("t", "x", "y", "z", "qx", "qy", "qz", "qw")
        rows.append(
            [
                parse_float(p, n, path, ln, "is not finite")
                for p, n in zip(parts, names, strict=True)
            ]
        )
        lines.append(ln)
    if not rows:
        raise InputError("no poses", path)
    arr = np.asarray(rows)
    norm = np.linalg.norm(arr[:, 4:8], axis=1)
    bad = np.flatnonzero(norm < 1e-9)
    if bad.size:
        raise InputError("quaternion is zero", path, f"line {lines[bad[0]]}")
    check_increasing(arr[:, 0], path, lambda i: f"line {lines[i]}")
    yaw = Rotation.from_quat(arr[:, 4:8]).as_euler("ZYX")[:, 0]
    return arr[:, 0], np.column_stack([arr[:, 1], arr[:, 2], yaw])


def _frame_files(frames_dir: Path) -> list[Path]:
    files = sorted(p for p in frames_dir.iterdir() if p.suffix.lower() in IMAGE_SUFFIXES)
    if not files:
        raise InputError("no PNG or JPEG frames", frames_dir)
    return files


def _frame_times(folder: Path, files: list[Path]) -> np.ndarray:
    table = folder / "frames.csv"
    if table.exists():
        t_of: dict[str, float] = {}
        rows = csv.reader(read_text(table, "frame table").splitlines())
        header = [h.strip() for h in next(rows, [])]
        if "frame" not in header or "t" not in header:
            raise InputError("header must name the columns frame,t", table, "line 1")
        fi, ti = header.index("frame"), header.index("t")
        for ln, row in enumerate(rows, start=2):
            if row:
                if len(row) <= max(fi, ti):
                    raise InputError(f"expected {len(header)} fields", table, f"line {ln}")
                t_of[row[fi].strip()] = parse_float(
                    row[ti].strip(), "t", table, ln, "is not finite"
                )
        missing = [f.name for f in files if f.name not in t_of]
        if missing:
            raise InputError(f"no timestamp for frame {missing[0]!r}", table)
        return np.array([t_of[f.name] for f in files])
    times = []
    for i, f in enumerate(files):
        try:
            times.append(float(f.stem))
        except ValueError as exc:
            raise InputError(
                "frame timestamps unknown: give frames.csv (frame,t) or name frames by their "
                "timestamp in seconds",
                f,
                f"frame {i}",
            ) from exc
    return np.array(times)


def read_folder(
    path: str | os.PathLike,
    *,
    poses: str | os.PathLike | None = None,
    tolerance: float = 0.05,
    name: str | None = None,
    load_frames: bool = True,
    progress=None,
) -> Run:
    """Read a run from a folder of frames and a pose file.

    Parameters
    ----------
    path : path-like
        The folder (see the module docstring for its layout).
    poses : path-like, optional
        The pose file; by default ``poses.csv``, else ``poses.txt`` or a single ``*.tum`` file.
        A ``.csv`` file is read as ``t,x,y,theta[,frame]``, anything else as TUM.
    tolerance : float
        For TUM files: the largest frame-to-pose time difference accepted, in seconds.
    name : str, optional
        Run name; the folder name by default.
    load_frames : bool
        Decode the frames (default) or only check that they exist.
    progress : callable, optional
        Called after each decoded frame.
    """
    folder = Path(path)
    if not folder.is_dir():
        raise InputError("not a folder", folder)
    frames_dir = folder / "frames"
    if not frames_dir.is_dir():
        raise InputError("no frames/ folder", folder)
    if poses is None:
        candidates = [folder / "poses.csv", folder / "poses.txt", *sorted(folder.glob("*.tum"))]
        found = [c for c in candidates if c.exists()]
        if not found:
            raise InputError("no pose file (poses.csv, poses.txt or *.tum)", folder)
        pose_file = found[0]
    else:
        pose_file = Path(poses)
    files = _frame_files(frames_dir)
    source: dict[str, Any] = {"reader": "folder", "path": folder.name, "poses": pose_file.name}
    if pose_file.suffix.lower() == ".csv":
        t, odom, names = read_poses_csv(pose_file)
        if names is not None:
            by_name = {f.name: f for f in files}
            chosen = []
            first: dict[str, int] = {}
            for i, nm in enumerate(names):
                if nm not in by_name:
                    raise InputError(f"frame file {nm!r} not in frames/", pose_file, f"pose {i}")
                if nm in first:
                    raise InputError(
                        f"frame file {nm!r} is named again (first by pose {first[nm]}): each "
                        "pose needs its own frame",
                        pose_file,
                        f"pose {i}",
                    )
                first[nm] = i
                chosen.append(by_name[nm])
            files = chosen
        elif len(files) != len(t):
            raise InputError(f"{len(files)} frames in frames/ but {len(t)} poses", pose_file)
    else:
        pose_t, pose_xyt = read_tum(pose_file)
        frame_t = _frame_times(folder, files)
        order = np.argsort(frame_t, kind="stable")
        files, frame_t = [files[i] for i in order], frame_t[order]
        rep = np.flatnonzero(np.diff(frame_t) <= 0)
        if rep.size:
            raise InputError("two frames share a timestamp", files[rep[0] + 1])
        keep, pose_idx = match_nearest(frame_t, pose_t, tolerance)
        if keep.size == 0:
            raise InputError(
                f"frame timestamps ({frame_t[0]:.3f}..{frame_t[-1]:.3f} s) and pose timestamps "
                f"({pose_t[0]:.3f}..{pose_t[-1]:.3f} s) never come within {tolerance} s",
                pose_file,
            )
        source["dropped_frames"] = int(len(files) - keep.size)
        files = [files[i] for i in keep]
        t, odom = frame_t[keep], pose_xyt[pose_idx]
    frames = read_frames(files, progress) if load_frames else None
    source["frame_files"] = [f.name for f in files]
    return Run(
        name=name or folder.resolve().name,
        t=t,
        odom=odom,
        frames=frames,
        kind="camera",
        meta={"source": source},
    )


read_run = read_folder  # the name every reader module offers
