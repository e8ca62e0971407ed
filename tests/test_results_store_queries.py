"""The results store's documented round trips, chunks and order."""

from __future__ import annotations

import sqlite3

import numpy as np
import pytest

from bench_helpers import fake_result
from lostmetric.benchmark.store import ResultStore, check_store


def _result(key: str, n: int = 5, seed: int = 0, signature="hue", module="kmeans", **kw):
    return fake_result(key, n=n, seed=seed, signature=signature, module=module, **kw)


def test_map_labels_are_kept_only_when_they_are_integers(tmp_path):
    """ConfigResult.map_labels: None for non-integer classes."""
    with ResultStore(tmp_path / "r.sqlite") as store:
        store.put(_result("float", map_labels=np.array([0.0, 1.5, 2.0])))
        store.put(_result("text", map_labels=np.array(["a", "b"])))
        store.put(_result("int", map_labels=np.array([3, 1, 2], dtype=np.int32)))
        assert store.get("float").map_labels is None
        assert store.get("text").map_labels is None
        got = store.get("int").map_labels
        assert got.dtype == np.int64 and got.tolist() == [3, 1, 2]


@pytest.mark.parametrize("count", [499, 500, 501, 1234])
def test_done_keys_and_get_many_see_every_key_whatever_the_count(count):
    keys = [f"k{i:05d}" for i in range(count)]
    with ResultStore(":memory:") as store:
        stored = [k for i, k in enumerate(keys) if i != 3]
        for k in stored:
            store.put(_result(k))
        asked = keys + ["missing"]
        assert store.done_keys(asked) == set(stored)
        assert sorted(store.get_many(asked)) == stored


def test_query_orders_by_method_then_n_then_seed(tmp_path):
    rows = [("a", 10, 0), ("b", 5, 1), ("c", 5, 0), ("d", 40, 2), ("e", 10, 1)]
    with ResultStore(tmp_path / "r.sqlite") as store:
        for key, n, seed in rows:
            store.put(_result(key, n=n, seed=seed))
        store.put(_result("f", n=2, signature="blue"))
        store.put(_result("g", n=3, module="fcm"))
        got = [(r.signature, r.module, r.n, r.seed) for r in store.query()]
        assert got == [
            ("blue", "kmeans", 2, 0),
            ("hue", "fcm", 3, 0),
            ("hue", "kmeans", 5, 0),
            ("hue", "kmeans", 5, 1),
            ("hue", "kmeans", 10, 0),
            ("hue", "kmeans", 10, 1),
            ("hue", "kmeans", 40, 2),
        ]
        assert [r.key for r in store.query(module="fcm")] == ["g"]
        assert [r.key for r in store.query(signature="blue", module="kmeans")] == ["f"]
        assert store.query(signature="blue", module="fcm") == []


def test_put_keeps_the_first_result_and_its_creation_time(tmp_path):
    with ResultStore(tmp_path / "r.sqlite") as store:
        store.put(_result("k", created=1234.5))
        store.put(_result("k", rmse=0.9, created=99.0))
        got = store.get("k")
        assert got.rmse == 0.5 and got.created == 1234.5
        store.put(_result("fresh"))
        assert store.get("fresh").created > 1e9  # unset: the time of writing


def test_an_empty_file_passes_check_store_and_becomes_a_store(tmp_path):
    empty = tmp_path / "r.sqlite"
    empty.touch()
    check_store(empty)
    with ResultStore(empty) as store:
        store.put(_result("k"))
    assert ResultStore(empty, readonly=True).get("k").rmse == 0.5


def test_a_reader_sees_what_an_open_writer_stored(tmp_path):
    """WAL mode lets `lostmetric results` read while a benchmark writes."""
    path = tmp_path / "r.sqlite"
    writer = ResultStore(path)
    try:
        writer.put(_result("first"))
        with ResultStore(path, readonly=True) as reader:
            assert "first" in reader
        writer.put(_result("second"))
        with ResultStore(path, readonly=True) as reader:
            assert reader.done_keys(["first", "second"]) == {"first", "second"}
    finally:
        writer.close()


def test_an_older_store_gains_every_added_column(tmp_path):
    """A store made before warnings, fitted, map_labels and exhausted were kept."""
    path = tmp_path / "old.sqlite"
    with ResultStore(path) as store:
        store.put(_result("k"))
    conn = sqlite3.connect(path)
    with conn:
        for column in ("warnings", "fitted", "map_labels", "exhausted"):
            conn.execute(f"ALTER TABLE results DROP COLUMN {column}")
    conn.close()
    with ResultStore(path) as store:
        got = store.get("k")
        assert got.warnings == [] and got.fitted == {} and got.map_labels is None
        assert got.exhausted is None
        store.put(_result("new", exhausted=3))
        assert store.get("new").exhausted == 3
