"""Benchmark datasets: cached simulation, Carmen time split, user folders, fingerprints."""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest

from bench_helpers import make_dataset
from lostmetric.benchmark.classspace import run_benchmark, select_methods
from lostmetric.benchmark.datasets import (
    CARMEN_TEST_PARTS,
    describe,
    fingerprint,
    home,
    resolve_dataset,
)
from lostmetric.benchmark.store import ResultStore
from lostmetric.errors import InputError

DATA = Path(__file__).resolve().parents[1] / ".." / "shared" / "data"


def test_home_follows_environment(monkeypatch, tmp_path):
    monkeypatch.setenv("LOSTMETRIC_HOME", str(tmp_path / "h"))
    assert home() == tmp_path / "h"
    monkeypatch.delenv("LOSTMETRIC_HOME")
    assert home().name == "lostmetric"


def test_fingerprint_tracks_content(tmp_path):
    a = make_dataset(tmp_path / "a")
    b = make_dataset(tmp_path / "b")
    assert fingerprint(a) == fingerprint(b)  # same content, different folder
    sig = np.load(b / "test-0" / "signatures.npz")
    arrays = {k: sig[k].copy() for k in sig.files}
    arrays["hue"][3, 2] += 1
    np.savez(b / "test-0" / "signatures.npz", **arrays)
    assert fingerprint(a) != fingerprint(b)


def test_user_folder_and_bad_specs(tmp_path):
    ds = describe(make_dataset(tmp_path / "ds"))
    assert resolve_dataset(str(tmp_path / "ds")).fingerprint == ds.fingerprint
    assert ds.signatures == ("hue", "intensity") and ds.kind == "camera"
    with pytest.raises(InputError, match="unknown dataset"):
        resolve_dataset(str(tmp_path / "missing"))
    (tmp_path / "empty").mkdir()
    with pytest.raises(InputError, match="no dataset.json"):
        resolve_dataset(str(tmp_path / "empty"))


def test_carmen_building_time_split(monkeypatch, tmp_path):
    log = DATA / "carmen" / "aces-corrected.log.gz"
    if not log.exists():
        pytest.skip("shared Carmen data not available")
    monkeypatch.setenv("LOSTMETRIC_HOME", str(tmp_path))
    (tmp_path / "carmen").mkdir()
    shutil.copy(log, tmp_path / "carmen" / log.name)  # the registry's cache: no download
    ds = resolve_dataset("carmen:aces")
    assert ds.signatures == ("range",) and ds.kind == "laser"
    from lostmetric.sources.run import Dataset

    loaded = Dataset.load(ds.path)
    assert len(loaded.train) == 1 and len(loaded.test) == CARMEN_TEST_PARTS
    n = len(loaded.train[0]) + sum(len(r) for r in loaded.test)
    assert n == 440  # every FLASER scan of aces, none lost or repeated
    assert loaded.train[0].t[-1] < loaded.test[0].t[0]
    methods = select_methods(ds.signatures, modules=["kmeans"])
    assert [m.label for m in methods] == ["range/kmeans"]
    with ResultStore(":memory:") as store:
        run = run_benchmark(ds, methods, store, n_grid=[4, 12], seeds=1, n_jobs=1, refine=False)
    assert 0 <= run.best.rmse <= 1
    with pytest.raises(InputError, match="unknown Carmen building"):
        resolve_dataset("carmen:nosuch")


def test_simulated_default_is_made_once_and_cached(monkeypatch, tmp_path):
    from lostmetric.sources import sim

    calls = []

    def fake_make_dataset(scene, out, seed, **options):
        calls.append((scene, seed, options))
        return make_dataset(Path(out), name=scene)

    monkeypatch.setenv("LOSTMETRIC_HOME", str(tmp_path))
    monkeypatch.setattr(sim, "make_dataset", fake_make_dataset)
    first = resolve_dataset()
    second = resolve_dataset("essex-lab")
    assert calls == [("essex-lab", 0, {})]
    assert first.path == second.path == tmp_path / "datasets" / "essex-lab-v2-seed0"
    assert first.fingerprint == second.fingerprint
    other = resolve_dataset("essex-lab", seed=1)
    assert other.path.name == "essex-lab-v2-seed1" and len(calls) == 2
