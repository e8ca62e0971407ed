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


def _home_with(home: Path, *names: str) -> Path:
    """A LOSTMETRIC_HOME whose registry cache holds the shared logs (so nothing is downloaded)."""
    (home / "carmen").mkdir(parents=True, exist_ok=True)
    for name in names:
        log = DATA / "carmen" / f"{name}-corrected.log.gz"
        if not log.exists():
            pytest.skip("shared Carmen data not available")
        shutil.copy(log, home / "carmen" / log.name)
    return home


def test_carmen_building_length_split(monkeypatch, tmp_path):
    monkeypatch.setenv("LOSTMETRIC_HOME", str(_home_with(tmp_path, "aces")))
    ds = resolve_dataset("carmen:aces")
    assert ds.signatures == ("range", "range-sorted") and ds.kind == "laser"
    from lostmetric.sources.run import Dataset

    loaded = Dataset.load(ds.path)
    assert len(loaded.train) == 1 and len(loaded.test) == CARMEN_TEST_PARTS
    n = len(loaded.train[0]) + sum(len(r) for r in loaded.test)
    assert n == 440  # every FLASER scan of aces, none lost or repeated
    assert loaded.train[0].t[-1] < loaded.test[0].t[0]
    lengths = [r.path_length_m for r in loaded.test]
    assert max(lengths) - min(lengths) < 3.0  # equal metres (one scan spacing is ~1 m)
    assert loaded.meta["split"] == {"train_fraction": 0.4, "test_parts": 3, "by": "length"}
    assert ds.train_size() == len(loaded.train[0]) and 0.9 < ds.spacing < 1.1
    methods = select_methods(ds.signatures, modules=["kmeans"])
    assert [m.label for m in methods] == ["range/kmeans", "range-sorted/kmeans"]
    with ResultStore(":memory:") as store:
        run = run_benchmark(
            ds, methods, store, n_grid=[4, 12, 500], seeds=1, n_jobs=1, refine=False
        )
    assert 0 <= run.best.rmse <= 1
    assert len(run.impossible) == 2 and {c.n for c in run.impossible} == {500}
    assert all(m.skipped == 1 for m in run.table)
    from lostmetric.report.html import _skipped_html
    from lostmetric.report.outputs import write_outputs

    write_outputs(run, tmp_path / "out", report=False)
    rows = (tmp_path / "out" / "table2.csv").read_text().splitlines()
    assert rows[0].endswith(",skipped") and all(r.endswith(",1") for r in rows[1:])
    note = _skipped_html(run)
    assert "2 configurations skipped: N at or above the 183 training signatures (N = 500)" in note
    with pytest.raises(InputError, match="unknown Carmen building"):
        resolve_dataset("carmen:nosuch")


def test_table2_is_the_same_in_any_home_folder_and_job_count(monkeypatch, tmp_path, capsys):
    from lostmetric.cli import main

    tables = []
    for i, jobs in enumerate(("1", "2")):
        home = _home_with(tmp_path / f"home-{i}", "orebro")
        monkeypatch.setenv("LOSTMETRIC_HOME", str(home))
        work = tmp_path / f"work-{i}"
        work.mkdir()
        monkeypatch.chdir(work)
        argv = ["bench", "carmen:orebro", "--out", "out", "--n-grid", "4,16", "--seeds", "1"]
        argv += ["--modules", "kmeans", "--jobs", jobs, "--no-report"]
        assert main(argv) == 0
        assert "timed by scan order" in capsys.readouterr().err  # orebro's clock is all zeros
        tables.append((work / "out" / "table2.csv").read_bytes())
        data = next((home / "datasets").iterdir())
        assert str(home) not in (data / "train-0" / "run.json").read_text()
    assert tables[0] == tables[1]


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
