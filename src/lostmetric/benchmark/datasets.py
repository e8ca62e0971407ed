"""Benchmark datasets: the cached simulated lab, real Carmen buildings, or a user's folder.

Specs accepted by :func:`resolve_dataset`:

- ``essex-lab`` (default) or ``sim:SCENE``: a simulated dataset made on first use and cached in
  ``$LOSTMETRIC_HOME/datasets`` (default: the user cache folder, ``~/.cache/lostmetric``);
- ``carmen:NAME``: a building from the download registry, with ``range`` signatures, split in
  time (see :func:`carmen_split`);
- a path to a dataset directory (``dataset.json``).
"""

from __future__ import annotations

import hashlib
import json
import os
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from lostmetric.errors import InputError

DEFAULT_DATASET = "essex-lab"
SIM_SCENES = ("essex-lab",)
SIM_CACHE_VERSION = 2
"""Part of a cached simulated dataset's folder name; bumped when the simulated data change
(2: ``hue`` is the arithmetic mean and ``hue-circular`` is stored beside it)."""

CARMEN_TRAIN_FRACTION = 0.4
"""Carmen logs are single runs: the first 40% of the log (by time) trains the module..."""
CARMEN_TEST_PARTS = 3
"""...and the remaining 60% is cut into three equal-duration test runs."""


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
    """

    spec: str
    name: str
    path: Path
    fingerprint: str
    signatures: tuple[str, ...]
    kind: str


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
    from lostmetric.sources.run import Dataset

    path = Path(path)
    if not (path / "dataset.json").is_file():
        raise InputError("not a lostmetric dataset (no dataset.json)", source=path)
    ds = Dataset.load(path)
    if not ds.test:
        raise InputError("the dataset has no test runs", source=path / "dataset.json")
    common = set.intersection(*(set(r.signatures) for r in ds.runs))
    if not common:
        raise InputError("the runs share no signature type", source=path)
    return ResolvedDataset(
        spec=spec or str(path),
        name=ds.name,
        path=path,
        fingerprint=fingerprint(path),
        signatures=tuple(sorted(common)),
        kind=ds.train[0].kind,
    )


def resolve_dataset(spec: str | None = None, seed: int = 0, **sim_options) -> ResolvedDataset:
    """Turn a dataset spec into a checked dataset directory, making or fetching it if needed.

    Parameters
    ----------
    spec : str, optional
        ``essex-lab`` (default), ``sim:SCENE``, ``carmen:NAME`` or a dataset directory.
    seed : int
        Simulation seed for simulated datasets (part of the cache name).
    **sim_options
        Passed to ``lostmetric.sources.sim.make_dataset`` (they also name the cache entry).
    """
    spec = spec or DEFAULT_DATASET
    if spec.startswith("carmen:"):
        return describe(carmen_dataset(spec.split(":", 1)[1]), spec)
    scene = spec[4:] if spec.startswith("sim:") else spec
    if scene in SIM_SCENES or spec.startswith("sim:"):
        return describe(sim_dataset(scene, seed, **sim_options), spec)
    path = Path(spec).expanduser()
    if not path.exists():
        raise InputError(
            f"unknown dataset {spec!r}: not a directory, nor essex-lab, sim:SCENE or carmen:NAME"
        )
    return describe(path, spec)


def sim_dataset(scene: str = DEFAULT_DATASET, seed: int = 0, **options) -> Path:
    """The cached simulated dataset for ``scene`` and ``seed``, made on first use."""
    from lostmetric.sources import sim

    suffix = "".join(f"-{k}{v}" for k, v in sorted(options.items()))
    out = home() / "datasets" / f"{scene}-v{SIM_CACHE_VERSION}-seed{seed}{suffix}"
    if not (out / "dataset.json").is_file():
        sim.make_dataset(scene=scene, out=out, seed=seed, **options)
    return out


def carmen_split(
    run, train_fraction: float = CARMEN_TRAIN_FRACTION, parts: int = CARMEN_TEST_PARTS
):
    """Split one long run in time: a training run, then ``parts`` equal-duration test runs.

    Returns
    -------
    train : Run
    test : list of Run
    """
    t = run.t
    span = t[-1] - t[0]
    cuts = t[0] + span * (train_fraction + (1 - train_fraction) * np.arange(parts) / parts)
    part = np.searchsorted(cuts, t, side="right")
    pieces = []
    for i in range(parts + 1):
        idx = np.flatnonzero(part == i)
        if idx.size < 10:
            raise InputError(f"the log is too short to split: part {i} has {idx.size} scans")
        name = "train-0" if i == 0 else f"test-{i - 1}"
        pieces.append(
            replace(
                run,
                name=name,
                t=run.t[idx],
                odom=run.odom[idx],
                truth=None if run.truth is None else run.truth[idx],
                signatures={k: v[idx] for k, v in run.signatures.items()},
                frames=None,
                scans=None if run.scans is None else run.scans[idx],
            )
        )
    return pieces[0], pieces[1:]


def carmen_dataset(name: str) -> Path:
    """The cached benchmark dataset for Carmen building ``name`` (downloaded on first use)."""
    from lostmetric.sources import carmen, registry
    from lostmetric.sources.run import Dataset

    out = home() / "datasets" / f"carmen-{name}"
    if (out / "dataset.json").is_file():
        return out
    try:
        log = registry.fetch(name)
    except KeyError:
        raise InputError(f"unknown Carmen building {name!r}") from None
    run = carmen.read_run(log)
    train, test = carmen_split(run)
    meta = {
        "source": f"carmen:{name}",
        "split": {"train_fraction": CARMEN_TRAIN_FRACTION, "test_parts": CARMEN_TEST_PARTS},
    }
    Dataset(f"carmen-{name}", [train], test, meta).save(out)
    return out
