"""Robot runs and datasets, and their versioned on-disk format (version 1).

A run directory holds:

- ``run.json``: ``{"format": "lostmetric-run", "version": 1, "name", "kind", "n_frames",
  "signature_params", "source", "meta"}``, ``signature_params`` the flat parameters of how the
  signatures were made (``lostmetric.signatures.SIGNATURE_PARAM_KEYS``);
- ``poses.npz``: ``t`` (n,) float64 seconds, strictly increasing; ``odom`` (n, 3) float64
  x, y (metres) and theta (radians); optional ``truth`` (n, 3);
- ``signatures.npz``: one float32 (n, sectors) array per signature type, named by the type;
- optional ``frames/`` (``000000.png`` ...) RGB frames, or ``scans.npz`` with ``ranges``
  (n, beams) float32 metres.

A dataset directory holds ``dataset.json`` (``{"format": "lostmetric-dataset", "version": 1,
"name", "train": [...], "test": [...], "scene": optional}``) and one run directory per run,
named by the run's name. Every array is read with ``allow_pickle=False``; every write is atomic.
"""

from __future__ import annotations

import json
import os
import zipfile
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from lostmetric.arrays import MAX_COORDINATE_M, median_spacing
from lostmetric.atomic import atomic_dir
from lostmetric.errors import InputError
from lostmetric.jsonfile import read_json, require, require_regular_file
from lostmetric.signatures import STORED_CAMERA_TYPES, align_signatures, check_signature_params
from lostmetric.sources.common import check_increasing, encode_png, read_frames

RUN_FORMAT = "lostmetric-run"
DATASET_FORMAT = "lostmetric-dataset"
FORMAT_VERSION = 1
RUN_KINDS = ("camera", "laser")
_META_KEYS = ("signature_params", "source")


def _as_poses(value: Any, n: int, what: str) -> np.ndarray:
    arr = np.asarray(value, dtype=np.float64)
    if arr.shape != (n, 3):
        raise InputError(f"{what} must have shape ({n}, 3), got {arr.shape}")
    bad = np.flatnonzero(~np.isfinite(arr).all(axis=1))
    if bad.size:
        raise InputError(f"{what} pose is not finite (NaN or infinite)", where=f"frame {bad[0]}")
    far = np.flatnonzero((np.abs(arr[:, :2]) > MAX_COORDINATE_M).any(axis=1))
    if far.size:
        x, y = arr[far[0], :2]
        raise InputError(
            f"{what} pose ({x:g}, {y:g}) lies beyond ±{MAX_COORDINATE_M:g} m",
            where=f"frame {far[0]}",
        )
    return arr


def check_name(name: Any, source: str | os.PathLike | None = None, where: str | None = None) -> str:
    """A run name: a plain folder name (no separator, not ``.`` or ``..``); else `InputError`."""
    if not isinstance(name, str) or not name:
        raise InputError(f"a run name must be a non-empty string, got {name!r}", source, where)
    bad = (
        name in (".", "..")
        or "/" in name
        or "\\" in name
        or "\0" in name
        or os.path.isabs(name)
        or name != name.strip()
    )
    if bad or any(ord(c) < 32 for c in name):
        raise InputError(
            f"a run name must be a plain folder name (no separator, '.' or '..'), got {name!r}",
            source,
            where,
        )
    return name


@dataclass
class Run:
    """One robot run: poses over time, what the sensors saw and the signatures made from it.

    Parameters
    ----------
    name : str
        Run name; also its directory name inside a dataset.
    t : array_like, shape (n,)
        Timestamps in seconds, strictly increasing.
    odom : array_like, shape (n, 3)
        Odometry poses: x, y in metres, theta in radians.
    truth : array_like, shape (n, 3), optional
        Ground-truth (or SLAM-corrected) poses, same units.
    signatures : dict of str to ndarray
        Signature type -> float32 array (n, sectors); row i belongs to pose i.
    frames : ndarray, shape (n, H, W, 3), uint8, optional
        RGB frames.
    scans : ndarray, shape (n, beams), float32, optional
        Laser ranges in metres.
    kind : {"camera", "laser"}
        Sensor kind.
    meta : dict
        JSON-serialisable metadata; ``signature_params`` (checked by
        `lostmetric.signatures.check_signature_params`) and ``source`` are stored at the top
        level of ``run.json``.
    """

    name: str
    t: np.ndarray
    odom: np.ndarray
    truth: np.ndarray | None = None
    signatures: dict[str, np.ndarray] = field(default_factory=dict)
    frames: np.ndarray | None = None
    scans: np.ndarray | None = None
    kind: str = "camera"
    meta: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        self.validate()

    def __repr__(self) -> str:
        extra = "".join(
            f", {name}={getattr(self, name).shape}"
            for name in ("frames", "scans")
            if getattr(self, name) is not None
        )
        return (
            f"Run(name={self.name!r}, kind={self.kind!r}, {len(self)} locations, "
            f"signatures={sorted(self.signatures)}{extra})"
        )

    def __len__(self) -> int:
        return int(self.t.shape[0])

    def validate(self) -> None:
        """Convert arrays to their canonical dtypes and check shapes; raise `InputError`."""
        check_name(self.name)
        if self.kind not in RUN_KINDS:
            raise InputError(f"run kind must be one of {RUN_KINDS}, got {self.kind!r}")
        t = np.asarray(self.t, dtype=np.float64)
        if t.ndim != 1:
            raise InputError(f"timestamps must be 1-D, got shape {t.shape}")
        bad = np.flatnonzero(~np.isfinite(t))
        if bad.size:
            raise InputError("timestamp is not finite", where=f"frame {bad[0]}")
        check_increasing(t, None, lambda i: f"frame {i}")
        n = t.shape[0]
        self.t = t
        self.odom = _as_poses(self.odom, n, "odometry")
        if self.truth is not None:
            self.truth = _as_poses(self.truth, n, "ground-truth")
        sigs = {}
        for key, value in dict(self.signatures).items():
            arr = np.asarray(value, dtype=np.float32)
            if arr.ndim != 2 or arr.shape[0] != n or (n and arr.shape[1] == 0):
                raise InputError(
                    f"signature {key!r} must have shape ({n}, sectors) with sectors >= 1, got "
                    f"{arr.shape}"
                )
            bad = np.flatnonzero(~np.isfinite(arr).all(axis=1))
            if bad.size:
                raise InputError(f"signature {key!r} is not finite", where=f"frame {bad[0]}")
            sigs[str(key)] = arr
        self.signatures = sigs
        if self.frames is not None:
            frames = np.asarray(self.frames)
            if frames.dtype != np.uint8 or frames.ndim != 4 or frames.shape[3] != 3:
                raise InputError(
                    f"frames must be uint8 (n, H, W, 3), got {frames.dtype} {frames.shape}"
                )
            if frames.shape[0] != n:
                raise InputError(f"{frames.shape[0]} frames for {n} poses")
            self.frames = frames
        if self.scans is not None:
            scans = np.asarray(self.scans, dtype=np.float32)
            if scans.ndim != 2 or scans.shape[0] != n:
                raise InputError(f"scans must have shape ({n}, beams), got {scans.shape}")
            self.scans = scans
        if not isinstance(self.meta, dict):
            raise InputError("run meta must be a dict")
        check_signature_params(self.meta.get("signature_params", {}), self.kind)

    @property
    def duration_s(self) -> float:
        """Time from the first to the last pose, in seconds."""
        return float(self.t[-1] - self.t[0]) if len(self) else 0.0

    @property
    def path_length_m(self) -> float:
        """Length of the odometry path, in metres."""
        if len(self) < 2:
            return 0.0
        return float(np.hypot(*np.diff(self.odom[:, :2], axis=0).T).sum())

    def with_signatures(self, signatures: dict[str, np.ndarray], params: dict) -> Run:
        """Return a copy with ``signatures`` merged in, made as ``params`` says.

        Parameters
        ----------
        signatures : dict of str to ndarray
            Signature type -> float32 array (n, sectors).
        params : dict
            How they were made: ``SignatureConfig.to_dict()`` for a camera run,
            `lostmetric.signatures.laser_params` for a laser run. It replaces
            ``meta["signature_params"]`` (stored in ``run.json``).
        """
        meta = dict(self.meta)
        meta["signature_params"] = params
        return replace(self, signatures={**self.signatures, **signatures}, meta=meta)

    def align(self, reference: dict[str, np.ndarray]) -> Run:
        """Return a copy whose signatures of the types in ``reference`` are cyclically aligned.

        Parameters
        ----------
        reference : dict of str to ndarray, shape (sectors,)
            Reference vector per signature type; types absent from it are left as they are.
        """
        sigs = dict(self.signatures)
        for key, ref in reference.items():
            if key in sigs:
                sigs[key] = align_signatures(sigs[key], ref)[0]
        return replace(self, signatures=sigs)

    # ----------------------------------------------------------------- on disk
    def _write(self, path: Path, shown: Path | None = None) -> None:
        """Write the run's files into ``path``; errors name ``shown`` (the final place)."""
        shown = path if shown is None else shown
        path.mkdir(parents=True, exist_ok=True)
        meta = dict(self.meta)
        head = {
            "format": RUN_FORMAT,
            "version": FORMAT_VERSION,
            "name": self.name,
            "kind": self.kind,
            "n_frames": len(self),
        }
        for key in _META_KEYS:
            head[key] = meta.pop(key, {})
        head["meta"] = meta
        try:
            text = json.dumps(head, indent=2, sort_keys=False, allow_nan=False)
        except (TypeError, ValueError) as exc:
            raise InputError(f"run meta is not JSON-serialisable: {exc}", source=shown) from exc
        (path / "run.json").write_text(text + "\n", encoding="utf-8")
        poses: dict[str, Any] = {"t": self.t, "odom": self.odom}
        if self.truth is not None:
            poses["truth"] = self.truth
        np.savez(path / "poses.npz", **poses)
        signatures: dict[str, Any] = dict(self.signatures)
        np.savez(path / "signatures.npz", **signatures)
        if self.scans is not None:
            np.savez(path / "scans.npz", ranges=self.scans)
        if self.frames is not None:
            (path / "frames").mkdir()
            for i, frame in enumerate(self.frames):
                png = encode_png(frame, source=shown, where=f"frame {i}")
                (path / "frames" / f"{i:06d}.png").write_bytes(png)

    def save(self, path: str | os.PathLike) -> Path:
        """Write the run directory atomically (replacing an existing one) and return its path."""
        path = Path(path)
        with atomic_dir(path, markers=("run.json",), ours=is_run_entry) as tmp:
            self._write(tmp, path)
        return path

    @classmethod
    def load(cls, path: str | os.PathLike, frames: bool = True) -> Run:
        """Read a run directory written by `save`.

        Parameters
        ----------
        path : path-like
            The run directory.
        frames : bool
            Decode ``frames/`` into memory (default); ``False`` skips them.
        """
        path = Path(path)
        src = path / "run.json"
        head = _read_json(src, RUN_FORMAT)
        require(head, "name", str, src, "a string")
        require(head, "kind", str, src, f"one of {', '.join(RUN_KINDS)}")
        require(head, "n_frames", int, src, "an integer")
        require(head, "meta", dict, src, "an object", optional=True)
        require(head, "signature_params", dict, src, "an object", optional=True)
        if head["kind"] in RUN_KINDS:
            check_signature_params(head.get("signature_params") or {}, head["kind"], src)
        require(head, "source", (dict, str), src, "an object or a string", optional=True)
        poses = _read_npz(path / "poses.npz", required=("t", "odom"))
        sigs = _read_npz(path / "signatures.npz") if (path / "signatures.npz").exists() else {}
        scans = None
        if (path / "scans.npz").exists():
            scans = _read_npz(path / "scans.npz", required=("ranges",))["ranges"]
        frame_arr = None
        if frames and (path / "frames").is_dir():
            files = sorted((path / "frames").glob("*.png"))
            frame_arr = read_frames(files)
        meta = dict(head.get("meta") or {})
        for key in _META_KEYS:
            if head.get(key):
                meta[key] = head[key]
        try:
            run = cls(
                name=head["name"],
                t=poses["t"],
                odom=poses["odom"],
                truth=poses.get("truth"),
                signatures=sigs,
                frames=frame_arr,
                scans=scans,
                kind=head["kind"],
                meta=meta,
            )
        except InputError as exc:
            raise InputError(exc.what, source=path, where=exc.where) from exc
        if len(run) != head["n_frames"]:
            raise InputError(
                f"run.json says {head['n_frames']} frames, poses.npz has {len(run)}",
                source=path / "run.json",
            )
        return run


@dataclass
class Dataset:
    """A named set of runs: training runs and test runs.

    Parameters
    ----------
    name : str
        Dataset name.
    train, test : list of Run
        Training and test runs; run names must be unique across both.
    meta : dict
        JSON-serialisable metadata (``scene`` is stored at the top level of ``dataset.json``).
    """

    name: str
    train: list[Run]
    test: list[Run]
    meta: dict[str, Any] = field(default_factory=dict)

    def __repr__(self) -> str:
        return f"Dataset(name={self.name!r}, train={self.train!r}, test={self.test!r})"

    def __post_init__(self) -> None:
        if not isinstance(self.name, str):
            raise InputError(f"a dataset name must be a string, got {self.name!r}")
        for part in ("train", "test"):
            runs = getattr(self, part)
            if not isinstance(runs, list | tuple) or not all(isinstance(r, Run) for r in runs):
                raise InputError(f"a dataset's {part} runs must be a list of Run, got {runs!r:.60}")
        if not isinstance(self.meta, dict):
            raise InputError(f"a dataset's meta must be a dict, got {type(self.meta).__name__}")
        scene = self.meta.get("scene")
        if scene is not None and not isinstance(scene, str):
            raise InputError(f"meta['scene'] must be a scene name (a string), got {scene!r}")
        names = [r.name for r in self.runs]
        dup = {n for n in names if names.count(n) > 1}
        if dup:
            raise InputError(f"run names must be unique in a dataset, repeated: {sorted(dup)}")
        if not self.train:
            raise InputError("a dataset needs at least one training run")

    @property
    def runs(self) -> list[Run]:
        """Training runs, then test runs."""
        return [*self.train, *self.test]

    def reference(self) -> dict[str, np.ndarray]:
        """The default alignment reference: the first training signature of each camera type."""
        first = self.train[0]
        return {k: v[0] for k, v in first.signatures.items() if k in STORED_CAMERA_TYPES and len(v)}

    def align(self, reference: dict[str, np.ndarray] | None = None) -> Dataset:
        """Return a copy whose camera signatures are all aligned to ``reference``.

        Parameters
        ----------
        reference : dict of str to ndarray, optional
            Reference vector per type; by default `reference()` (the first training signature
            of each camera type). Laser ``range`` signatures are never shifted.
        """
        ref = self.reference() if reference is None else reference
        meta = {**self.meta, "aligned": True}
        return Dataset(
            self.name,
            [r.align(ref) for r in self.train],
            [r.align(ref) for r in self.test],
            meta,
        )

    def save(self, path: str | os.PathLike) -> Path:
        """Write the dataset directory atomically and return its path."""
        path = Path(path)
        meta = dict(self.meta)
        head = {
            "format": DATASET_FORMAT,
            "version": FORMAT_VERSION,
            "name": self.name,
            "train": [r.name for r in self.train],
            "test": [r.name for r in self.test],
        }
        if "scene" in meta:
            head["scene"] = meta.pop("scene")
        head["meta"] = meta
        try:
            text = json.dumps(head, indent=2, allow_nan=False)
        except (TypeError, ValueError) as exc:
            raise InputError(f"dataset meta is not JSON-serialisable: {exc}", source=path) from exc
        with atomic_dir(path, markers=("dataset.json",), ours=is_dataset_entry) as tmp:
            for run in self.runs:
                run._write(tmp / run.name, path / run.name)
            (tmp / "dataset.json").write_text(text + "\n", encoding="utf-8")
        return path

    @classmethod
    def load(cls, path: str | os.PathLike, frames: bool = False) -> Dataset:
        """Read a dataset directory; ``frames=True`` also decodes the runs' frames."""
        path = Path(path)
        src = path / "dataset.json"
        head = _read_json(src, DATASET_FORMAT)
        run_names(head, src)
        require(head, "name", str, src, "a string")
        require(head, "meta", dict, src, "an object", optional=True)
        require(head, "scene", (str, type(None)), src, "a scene name", optional=True)
        meta = dict(head.get("meta") or {})
        if head.get("scene") is not None:
            meta["scene"] = head["scene"]
        train = [Run.load(path / n, frames=frames) for n in head["train"]]
        test = [Run.load(path / n, frames=frames) for n in head["test"]]
        try:
            return cls(head["name"], train, test, meta)
        except InputError as exc:
            raise InputError(exc.what, src, exc.where) from None


RUN_ENTRIES = frozenset({"run.json", "poses.npz", "signatures.npz", "scans.npz", "frames"})
"""What a run directory holds (`Run.save`)."""


def is_run_entry(entry: Path) -> bool:
    """Whether ``entry`` is one `Run.save` writes into a run directory."""
    return entry.name in RUN_ENTRIES


def is_dataset_entry(entry: Path) -> bool:
    """Whether ``entry`` is one `Dataset.save` writes: ``dataset.json`` or a run directory of
    nothing but run entries."""
    if entry.name == "dataset.json":
        return True
    if entry.is_symlink() or not (entry / "run.json").is_file():
        return False
    return all(is_run_entry(e) for e in entry.iterdir())


def location_spacing(runs: Sequence[Run]) -> float:
    """Median distance (metres) between consecutive locations of ``runs``, ignoring steps < 1 mm;
    NaN when no run moves (`median_spacing` of their odometry)."""
    return median_spacing([r.odom for r in runs])


def run_names(head: dict[str, Any], source: str | os.PathLike) -> list[str]:
    """The checked run names (``train`` then ``test``) of a parsed ``dataset.json``."""
    names = []
    for key in ("train", "test"):
        value = require(head, key, list, source, "a list of run names")
        names += [check_name(n, source, f"{key}[{i}]") for i, n in enumerate(value)]
    return names


def _read_json(path: Path, fmt: str) -> dict[str, Any]:
    head = read_json(path)
    if not isinstance(head, dict) or head.get("format") != fmt:
        raise InputError(f"not a {fmt} file (format field)", source=path)
    if head.get("version") != FORMAT_VERSION:
        raise InputError(
            f"unsupported {fmt} version {head.get('version')!r} (this is version {FORMAT_VERSION})",
            source=path,
        )
    return head


MAX_DEFLATE_RATIO = 1100
"""Deflate cannot compress more than about 1032:1, so a member claiming more is refused."""


def check_npz(path: Path) -> None:
    """Check each ``.npy`` header of an ``.npz`` against the bytes stored, before allocating.

    Raises `InputError` when a member declares more data than it holds (a hostile or truncated
    file), is compressed beyond what deflate can do, or holds objects (pickles).
    A device or FIFO under its name is refused before it is opened.
    """
    require_regular_file(path)
    try:
        with zipfile.ZipFile(path) as archive:
            for info in archive.infolist():
                if info.compress_type != zipfile.ZIP_STORED and (
                    info.file_size > MAX_DEFLATE_RATIO * info.compress_size + 4096
                ):
                    raise InputError(
                        f"member {info.filename!r} claims {info.file_size} bytes from "
                        f"{info.compress_size} compressed (not a plausible deflate stream)",
                        path,
                    )
                with archive.open(info) as fh:
                    version = np.lib.format.read_magic(fh)
                    if version == (1, 0):
                        shape, _, dtype = np.lib.format.read_array_header_1_0(fh)
                    else:
                        shape, _, dtype = np.lib.format.read_array_header_2_0(fh)
                    offset = fh.tell()
                if dtype.hasobject:
                    raise InputError(f"member {info.filename!r} holds Python objects", path)
                need = int(np.prod(shape, dtype=object)) * dtype.itemsize
                if need > info.file_size - offset:
                    raise InputError(
                        f"member {info.filename!r} declares shape {tuple(shape)} "
                        f"({need} bytes) but holds {info.file_size - offset} bytes",
                        path,
                    )
    except FileNotFoundError:
        raise InputError("file not found", source=path) from None
    except (ValueError, OSError, zipfile.BadZipFile, EOFError, KeyError) as exc:
        raise InputError(f"not a readable .npz file ({exc})", source=path) from None


def _read_npz(path: Path, required: tuple[str, ...] = ()) -> dict[str, np.ndarray]:
    """Read every array of an ``.npz`` (no pickles) into a dict; raise `InputError` if bad."""
    check_npz(path)
    try:
        with np.load(path, allow_pickle=False) as data:
            out = {k: data[k] for k in data.files}
    except FileNotFoundError as exc:
        raise InputError("file not found", source=path) from exc
    except (ValueError, OSError, zipfile.BadZipFile, EOFError) as exc:
        raise InputError(f"not a readable .npz file ({exc})", source=path) from exc
    for key in required:
        if key not in out:
            raise InputError(f"missing array {key!r}", source=path)
    for key, arr in out.items():
        if arr.dtype.kind not in "iuf":
            raise InputError(
                f"array {key!r} holds {arr.dtype} values, expected real numbers", source=path
            )
    return out
