"""Benchmark datasets: the cached simulated lab, real Carmen buildings, or a user's folder.

Specs accepted by :func:`resolve_dataset`:

- ``essex-lab`` (default) or ``sim:SCENE``: a simulated dataset made on first use and cached in
  ``$LOSTMETRIC_HOME/datasets`` (default: the user cache folder, ``~/.cache/lostmetric``);
- ``carmen:NAME``: a building from the download registry, with laser signatures, split by path
  length (see :func:`split_run`);
- a path to a dataset directory (``dataset.json``);
- a single recording (a Carmen log, a bag, a frame folder or a run directory): read, given its
  signatures and split as ``lostmetric dataset`` does (:func:`recording_dataset`), cached in
  ``$LOSTMETRIC_HOME/datasets`` under a hash of its content and the options.
"""

from __future__ import annotations

import hashlib
import json
import os
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from lostmetric.benchmark import warmup
from lostmetric.errors import InputError
from lostmetric.inference_map import path_extent
from lostmetric.signatures import SignatureConfig, sign_run
from lostmetric.sources import registry, sim
from lostmetric.sources.common import refuse_repeated
from lostmetric.sources.detect import (
    holds_only_signatures,
    open_run,
    source_kind,
    source_path,
    source_sensor,
)
from lostmetric.sources.run import Dataset, location_spacing

DEFAULT_DATASET = "essex-lab"
SIM_SCENES = ("essex-lab",)
SIM_CACHE_VERSION = 2
"""Part of a cached simulated dataset's folder name; bumped when the simulated data change
(2: ``hue`` is the arithmetic mean and ``hue-circular`` is stored beside it)."""

RECORDING_CACHE_VERSION = 3
"""Part of the hash that names a cached recording dataset (``carmen:NAME`` included); bumped
when the datasets made from recordings change (2: ``run.json``'s ``signature_params`` is the
flat parameters of how the signatures were made, no longer one object per signature type;
3: camera recordings are cyclically aligned, as the simulated datasets always were)."""

CARMEN_TRAIN_FRACTION = 0.4
"""A single recording is split: its first 40% (by path length) trains the modules..."""
CARMEN_TEST_PARTS = 3
"""...and the rest is cut into three test runs of equal path length."""
SPLITS = ("length", "time", "index")
"""How a recording is split: equal path length (metres), equal duration or equal scan counts."""
MIN_PART = 10
"""Fewest frames a part of a split recording may hold."""


@dataclass(frozen=True)
class ResolvedDataset:
    """A dataset ready for the benchmark.

    Attributes
    ----------
    spec : str
        What the user asked for.
    name : str
        Dataset name (from ``dataset.json``).
    path : Path
        Dataset directory.
    fingerprint : str
        SHA-256 over the dataset's files: results are keyed by it.
    signatures : tuple of str
        Signature types present in every run.
    kind : str
        ``camera`` or ``laser``.
    train_sizes : tuple of int
        Frames (signatures) of each training run.
    spacing : float
        Median distance between consecutive locations of the test runs, metres (steps under
        1 mm, a robot standing still, left out).
    warnings : tuple of str
        What the readers warned about when the dataset was made (clock repairs, poses).
    test_extents : tuple of (str, float)
        Each test run's name and the longer side of its odometry's bounding box, metres
        (`path_extent`).
    """

    spec: str
    name: str
    path: Path
    fingerprint: str
    signatures: tuple[str, ...]
    kind: str
    train_sizes: tuple[int, ...] = ()
    spacing: float = float("nan")
    warnings: tuple[str, ...] = ()
    test_extents: tuple[tuple[str, float], ...] = ()

    def train_size(self, stride: int = 1) -> int:
        """Training signatures a module is fitted on with ``stride`` (every stride-th)."""
        return sum(-(-n // max(1, int(stride))) for n in self.train_sizes)


def home() -> Path:
    """The lostmetric user folder: ``$LOSTMETRIC_HOME`` or the user cache folder."""
    env = os.environ.get("LOSTMETRIC_HOME")
    if env:
        return Path(env).expanduser()
    import pooch

    return Path(pooch.os_cache("lostmetric"))


def fingerprint(path: str | os.PathLike) -> str:
    """SHA-256 (hex) of ``dataset.json`` and every run's json and npz files, in a fixed order."""
    path = Path(path)
    digest = hashlib.sha256()
    files = [path / "dataset.json"]
    head = json.loads((path / "dataset.json").read_text(encoding="utf-8"))
    for run in [*head.get("train", []), *head.get("test", [])]:
        files += [path / run / n for n in ("run.json", "poses.npz", "signatures.npz")]
    for f in files:
        digest.update(str(f.relative_to(path)).encode() + b"\0")
        if f.exists():
            with open(f, "rb") as fh:
                for block in iter(lambda: fh.read(1 << 20), b""):
                    digest.update(block)
        digest.update(b"\0")
    return digest.hexdigest()


def describe(path: str | os.PathLike, spec: str | None = None) -> ResolvedDataset:
    """Load a dataset directory once to check it, and describe it."""
    path = Path(path)
    if not (path / "dataset.json").is_file():
        raise InputError("not a lostmetric dataset (no dataset.json)", source=path)
    ds = Dataset.load(path)
    if not ds.test:
        raise InputError("the dataset has no test runs", source=path / "dataset.json")
    common = set.intersection(*(set(r.signatures) for r in ds.runs))
    if not common:
        raise InputError("the runs share no signature type", source=path)
    for run in ds.runs:
        if len(run) == 0:
            raise InputError("the run has no frames", source=path / run.name)
        for kind in sorted(common):
            sectors, first = run.signatures[kind].shape[1], ds.train[0].signatures[kind].shape[1]
            if sectors != first:
                raise InputError(
                    f"{kind} signatures have {sectors} sectors, {ds.train[0].name} has {first}",
                    source=path / run.name,
                )
    return ResolvedDataset(
        spec=spec or str(path),
        name=ds.name,
        path=path,
        fingerprint=fingerprint(path),
        signatures=tuple(sorted(common)),
        kind=ds.train[0].kind,
        train_sizes=tuple(len(r) for r in ds.train),
        spacing=location_spacing(ds.test),
        warnings=tuple(ds.meta.get("warnings", [])),
        test_extents=tuple((r.name, path_extent(np.asarray(r.odom)[:, :2])) for r in ds.test),
    )


def resolve_dataset(
    spec: str | None = None, seed: int = 0, split: SplitOptions | None = None, **sim_options
) -> ResolvedDataset:
    """Turn a dataset spec into a checked dataset directory, making or fetching it if needed.

    Parameters
    ----------
    spec : str, optional
        ``essex-lab`` (default), ``sim:SCENE``, ``carmen:NAME``, a dataset directory, or one
        recording (Carmen log, bag, frame folder, run directory).
    seed : int
        Simulation seed for simulated datasets (part of the cache name).
    split : SplitOptions, optional
        How a single recording (``carmen:NAME`` included) is split.
    **sim_options
        Passed to ``lostmetric.sources.sim.make_dataset`` (they also name the cache entry).
    """
    spec = spec or DEFAULT_DATASET
    kind = spec_kind(spec)
    if spec.startswith("carmen:"):  # spec_kind says carmen for a Carmen log file too
        return describe(carmen_dataset(spec.split(":", 1)[1], split), spec)
    if kind == "sim":
        scene = spec[4:] if spec.startswith("sim:") else spec
        return describe(sim_dataset(scene, seed, **sim_options), spec)
    path = Path(spec).expanduser()
    if kind != "dataset":
        return describe(recording_dataset(path, split), spec)
    if not path.exists():
        raise InputError(
            f"unknown dataset {spec!r}: not a directory, nor essex-lab, sim:SCENE or carmen:NAME"
        )
    if path.is_file():
        source_kind(path)  # raises what is wrong with it: a file is never a dataset folder
    return describe(path, spec)  # a folder without dataset.json: says it is not a dataset


def spec_kind(spec: str | None) -> str:
    """What `resolve_dataset` makes of ``spec``: ``sim``, ``dataset`` (a dataset folder), or the
    `lostmetric.sources.detect.source_kind` of one recording (``carmen`` for ``carmen:NAME``)."""
    spec = spec or DEFAULT_DATASET
    if spec.startswith("carmen:"):
        return "carmen"
    if spec.startswith("sim:") or spec in SIM_SCENES:
        return "sim"
    path = Path(spec).expanduser()
    if (path / "dataset.json").is_file() or not path.exists():
        return "dataset"  # a missing one: resolve_dataset says what is wrong
    try:
        return source_kind(path)
    except InputError:
        return "dataset"


def sim_dataset(scene: str = DEFAULT_DATASET, seed: int = 0, **options) -> Path:
    """The cached simulated dataset for ``scene`` and ``seed``, made on first use."""
    suffix = "".join(f"-{k}{v}" for k, v in sorted(options.items()))
    out = home() / "datasets" / f"{scene}-v{SIM_CACHE_VERSION}-seed{seed}{suffix}"
    if not (out / "dataset.json").is_file():
        compiling = warmup.start()
        sim.make_dataset(scene=scene, out=out, seed=seed, **options)
        warmup.finish(compiling)
    return out


@dataclass(frozen=True)
class SplitOptions:
    """How one recording becomes a dataset (see `split_run`).

    Parameters
    ----------
    train_fraction : float
        Share of the recording, in (0, 1), that trains the modules.
    test_runs : int
        Number of test runs the rest is cut into.
    split : {"length", "time", "index"}
        Equal path length (metres, the default), equal duration (seconds) or equal frame counts.
    read_options : dict, optional
        Reader options (see `lostmetric.sources.detect.open_run`).
    config : SignatureConfig, optional
        Camera sampling (and sectors of laser signatures).
    max_range : float, optional
        Laser maximum range in metres.
    align : bool
        Cyclically shift camera signatures to the first training signature of each type (the
        paper's section 5, and what the simulated datasets do); ``False`` keeps them as
        computed. Laser signatures are never shifted.
    """

    train_fraction: float = CARMEN_TRAIN_FRACTION
    test_runs: int = CARMEN_TEST_PARTS
    split: str = "length"
    read_options: dict | None = None
    config: SignatureConfig | None = None
    max_range: float | None = None
    align: bool = True

    def __post_init__(self) -> None:
        if not 0 < self.train_fraction < 1:
            raise InputError(f"--train-fraction must be in (0, 1), got {self.train_fraction}")
        if int(self.test_runs) != self.test_runs or self.test_runs < 1:
            raise InputError(f"--test-runs must be a positive integer, got {self.test_runs}")
        if self.split not in SPLITS:
            raise InputError(f"--split must be one of {', '.join(SPLITS)}, got {self.split!r}")
        if not isinstance(self.align, bool):
            raise InputError(f"align must be True or False, got {self.align!r}")

    def to_dict(self) -> dict:
        """The split, as stored in ``dataset.json``."""
        return {
            "train_fraction": self.train_fraction,
            "test_parts": self.test_runs,
            "by": self.split,
        }

    def key(self) -> dict:
        """Everything the dataset depends on, as plain JSON (names its cache entry)."""
        opts = {k: str(v) for k, v in sorted((self.read_options or {}).items()) if v is not None}
        opts.pop("progress", None)
        cfg = None if self.config is None else self.config.to_dict()
        out = {**self.to_dict(), "read": opts, "config": cfg, "max_range": self.max_range}
        return out if self.align else {**out, "align": False}


def split_run(
    run,
    train_fraction: float = CARMEN_TRAIN_FRACTION,
    parts: int = CARMEN_TEST_PARTS,
    by: str = "length",
):
    """Split one recording into a training run, then ``parts`` test runs.

    The training run holds the first ``train_fraction`` of the recording and each test run an
    equal share of the rest, measured along ``by``: ``"length"`` the odometry path length
    (metres), ``"time"`` the timestamps (seconds), ``"index"`` the frame count.

    Returns
    -------
    train : Run
    test : list of Run
    """
    SplitOptions(train_fraction, parts, by)
    if by == "length":
        coord = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(run.odom[:, :2], axis=0).T))])
    elif by == "time":
        coord = run.t - run.t[0]
    else:
        coord = np.arange(len(run), dtype=np.float64)
    span = coord[-1] if len(run) else 0.0
    cuts = span * (train_fraction + (1 - train_fraction) * np.arange(parts) / parts)
    part = np.searchsorted(cuts, coord, side="right")
    pieces = []
    for i in range(parts + 1):
        idx = np.flatnonzero(part == i)
        if idx.size < MIN_PART:
            raise InputError(
                f"the recording is too short to split by {by}: part {i} has {idx.size} frames "
                f"(at least {MIN_PART} needed)",
                source=run.meta.get("source", {}).get("path") or run.name,
            )
        pieces.append(_take(run, idx, "train-0" if i == 0 else f"test-{i - 1}"))
    return pieces[0], pieces[1:]


def _take(run, idx: np.ndarray, name: str):
    return replace(
        run,
        name=name,
        t=run.t[idx],
        odom=run.odom[idx],
        truth=None if run.truth is None else run.truth[idx],
        signatures={k: v[idx] for k, v in run.signatures.items()},
        frames=None,
        scans=None if run.scans is None else run.scans[idx],
    )


def signed_recording(source, read_options: dict | None = None, config=None, max_range=None):
    """Read any source (see `lostmetric.sources.detect.open_run`) and compute its signatures.

    A run directory that holds signatures but no frames or scans (what ``lostmetric
    signatures`` writes by default) keeps its signatures as they are."""
    run = open_run(source, **(read_options or {}))
    if recorded_sensor(source) is None:
        return run
    return sign_run(run, config, max_range, source=str(source))


def recorded_sensor(source) -> str | None:
    """``camera`` or ``laser``: what a source's signatures are computed from; ``None`` for a run
    directory that holds signatures but neither frames nor scans (they are used as they are)."""
    return None if holds_only_signatures(source) else source_sensor(source)


def build_dataset(
    train: list,
    test: list | None = None,
    out: str | os.PathLike | None = None,
    name: str | None = None,
    split: SplitOptions | None = None,
) -> Path:
    """Make a version-1 dataset from recordings and save it at ``out``.

    Parameters
    ----------
    train : list of source
        One recording to split (with ``test`` empty), or the training recordings.
    test : list of source, optional
        Test recordings; each becomes one test run.
    out : path-like
        Dataset directory to write.
    name : str, optional
        Dataset name; default the first recording's file name without its extension.
    split : SplitOptions, optional
        How a single recording is split, and how recordings are read and given signatures.
    """
    if out is None:
        raise InputError("no dataset folder to write given")
    split = split or SplitOptions()
    train, test = list(train), list(test or [])
    if not train:
        raise InputError("no recording given")
    refuse_repeated(
        [*train, *test],
        "each recording makes one run (a test run given twice counts its paths twice, one "
        "among both the training and the test recordings is tested on its own training data)",
    )
    runs = [
        signed_recording(s, split.read_options, split.config, split.max_range) for s in train + test
    ]
    kinds = {r.kind for r in runs}
    if len(kinds) > 1:
        raise InputError(f"the recordings mix sensor kinds: {', '.join(sorted(kinds))}")
    warnings = [
        f"{r.name}: {w}" for r in runs for w in r.meta.get("source", {}).get("warnings", [])
    ]
    meta: dict = {"sources": [_source_name(s) for s in train + test], "warnings": warnings}
    if test:
        seen = {_same_data_key(r): str(s) for s, r in zip(train, runs, strict=False)}
        for s, r in zip(test, runs[len(train) :], strict=True):
            same = seen.get(_same_data_key(r))
            if same is not None:
                warnings.append(
                    f"test recording {s} holds the same data as training recording {same}: "
                    "its scores measure recall, not localisation in a new run"
                )
        train_runs = [replace(r, name=f"train-{i}") for i, r in enumerate(runs[: len(train)])]
        test_runs = [replace(r, name=f"test-{i}") for i, r in enumerate(runs[len(train) :])]
    elif len(train) == 1:
        train_runs, test_runs = split_run(
            runs[0], split.train_fraction, split.test_runs, split.split
        )
        train_runs = [train_runs]
        meta["split"] = split.to_dict()
    else:
        raise InputError("several recordings need --train A ... --test B ...")
    name = name or _stem(runs[0].meta.get("source", {}).get("path") or _source_name(train[0]))
    camera = kinds == {"camera"}
    if camera:
        meta["aligned"] = False  # `Dataset.align` sets it
    dataset = Dataset(name, train_runs, test_runs, meta)
    if camera and split.align:
        dataset = dataset.align()
    dataset.save(out)
    return Path(out)


def _same_data_key(run) -> bytes:
    """A run's timestamps, poses and signatures as bytes: equal for the same recording."""
    parts = [np.ascontiguousarray(run.t).tobytes(), np.ascontiguousarray(run.odom).tobytes()]
    parts += [np.ascontiguousarray(run.signatures[k]).tobytes() for k in sorted(run.signatures)]
    return hashlib.sha256(b"".join(parts)).digest()


def _source_name(source) -> str:
    text = str(source)
    return text if text.startswith("carmen:") else Path(text).name


def _stem(name: str) -> str:
    for suffix in (".gz", ".log", ".clf", ".bag"):
        name = name.removesuffix(suffix)
    return name


def content_hash(path: str | os.PathLike) -> str:
    """SHA-256 (hex) of a file, or of a folder's relative file names and contents."""
    path = Path(path)
    digest = hashlib.sha256()
    files = sorted(p for p in path.rglob("*") if p.is_file()) if path.is_dir() else [path]
    for f in files:
        digest.update((str(f.relative_to(path)) if path.is_dir() else "").encode() + b"\0")
        with open(f, "rb") as fh:
            for block in iter(lambda: fh.read(1 << 20), b""):
                digest.update(block)
    return digest.hexdigest()


def recording_dataset(source, split: SplitOptions | None = None, name: str | None = None) -> Path:
    """The cached dataset of one recording, split with ``split`` (made on first use).

    The cache entry is named by a hash of the recording's content, the options and
    `RECORDING_CACHE_VERSION`, never by where the recording or the cache lives.
    """
    split = split or SplitOptions()
    path = source_path(source)
    key = hashlib.sha256(
        json.dumps(
            {
                "content": content_hash(path),
                "split": split.key(),
                "name": name,
                "version": RECORDING_CACHE_VERSION,
            },
            sort_keys=True,
        ).encode()
    ).hexdigest()[:16]
    stem = name or _stem(path.name)
    out = home() / "datasets" / f"{stem}-{key}"
    if not (out / "dataset.json").is_file():
        build_dataset([path], out=out, name=name, split=split)
    return out


def carmen_dataset(name: str, split: SplitOptions | None = None) -> Path:
    """The cached benchmark dataset for Carmen building ``name`` (downloaded on first use)."""
    try:
        registry.file_name(name)
    except InputError:
        raise InputError(f"unknown Carmen building {name!r}") from None
    return recording_dataset(f"carmen:{name}", split, name=f"carmen-{name}")
