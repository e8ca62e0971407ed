"""Results store: keys, persistence, resume, exports."""

from __future__ import annotations

import csv
import io
import sqlite3
from dataclasses import replace

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from bench_helpers import fake_result
from lostmetric.benchmark.config import (
    Configuration,
    Method,
    Settings,
    config_key,
    derive_seed,
    geometric_grid,
    make_params,
    parse_n_grid,
)
from lostmetric.benchmark.store import ConfigResult, ResultStore
from lostmetric.errors import InputError
from lostmetric.report.tables import export_rows, latex_escape


def _result(key: str, n: int = 5, seed: int = 0, rmse: float = 0.5, mean_steps=2.0) -> ConfigResult:
    return fake_result(
        key,
        n=n,
        seed=seed,
        rmse=rmse,
        mean_steps=mean_steps,
        dataset="lab <&>",
        steps=np.array([1.0, np.nan, 3.0]),
        areas=np.array([0.5, np.nan, 2.0]),
        fit_seconds=0.1,
        total_seconds=0.2,
    )


def test_key_changes_with_every_input():
    m = Method("hue", "kmeans", make_params({"n_init": 3}))
    s = Settings()
    base = config_key("fp", s, m, 10, 0)
    assert base == Configuration(m, 10, 0).key("fp", s)
    variants = [
        config_key("fp2", s, m, 10, 0),
        config_key("fp", Settings(eval_seed=1), m, 10, 0),
        config_key("fp", Settings(criteria={**s.criteria, "theta": 0.8}), m, 10, 0),
        config_key("fp", s, Method("red", "kmeans", m.params), 10, 0),
        config_key("fp", s, Method("hue", "fcm", m.params), 10, 0),
        config_key("fp", s, Method("hue", "kmeans", make_params({"n_init": 4})), 10, 0),
        config_key("fp", s, m, 11, 0),
        config_key("fp", s, m, 10, 1),
        config_key("fp", Settings(max_states=5), m, 10, 0),
    ]
    assert len({base, *variants}) == len(variants) + 1
    # the search budget is a reading of the scoring: it changes the key, not the fit
    c = Configuration(m, 10, 0)
    assert c.fit_seed(Settings(max_states=5)) == c.fit_seed(s)


def test_numpy_settings_are_stored_as_plain_numbers(tmp_path):
    s = Settings(max_states=np.int64(5), min_starts=np.int64(7), start_fraction=np.float64(0.2))
    assert type(s.to_dict()["max_states"]) is int and s == Settings(
        max_states=5, min_starts=7, start_fraction=0.2
    )
    assert s.to_dict() == Settings(max_states=5, min_starts=7, start_fraction=0.2).to_dict()
    r = _result("a")
    r.settings = s.to_dict()
    with ResultStore(tmp_path / "r.sqlite") as store:
        store.put(r)
        got = store.get("a").settings
    assert (got["max_states"], got["min_starts"], got["start_fraction"]) == (5, 7, 0.2)


@pytest.mark.parametrize("budget", [0, -3, True, 2.5, "100", 2**62 + 1])
def test_settings_refuse_a_bad_search_budget(budget):
    with pytest.raises(InputError, match="search budget"):
        Settings(max_states=budget)


def test_key_changes_with_the_results_version_but_the_fit_seed_does_not(monkeypatch):
    from lostmetric.benchmark import config

    m = Method("hue", "kmeans", make_params({"n_init": 3}))
    c, s = Configuration(m, 10, 0), Settings()
    key, seed = c.key("fp", s), c.fit_seed(s)
    assert isinstance(config.RESULTS_VERSION, int) and config.RESULTS_VERSION >= 1
    monkeypatch.setattr(config, "RESULTS_VERSION", config.RESULTS_VERSION + 1)
    assert c.key("fp", s) != key and config_key("fp", s, m, 10, 0) != key
    assert c.fit_seed(s) == seed


def test_store_misses_rows_of_another_results_version(monkeypatch):
    from lostmetric.benchmark import config

    c, s = Configuration(Method("hue", "kmeans", make_params({"n_init": 3})), 10, 0), Settings()
    with ResultStore(":memory:") as store:
        store.put(_result(c.key("fp", s)))
        assert c.key("fp", s) in store
        monkeypatch.setattr(config, "RESULTS_VERSION", config.RESULTS_VERSION + 1)
        assert c.key("fp", s) not in store


def test_params_order_does_not_matter():
    a = Method("hue", "gcs", make_params({"a": 1, "b": 2}))
    b = Method("hue", "gcs", make_params({"b": 2, "a": 1}))
    assert config_key("fp", Settings(), a, 3, 0) == config_key("fp", Settings(), b, 3, 0)


@given(st.text(alphabet="0123456789abcdef", min_size=16, max_size=64))
def test_derived_seed_in_range(key):
    assert 0 <= derive_seed(key) < 2**31
    assert derive_seed(key) == derive_seed(key)


def test_geometric_grid_default_has_twenty_values():
    grid = geometric_grid(2, 400, 20)
    assert grid[0] == 2 and grid[-1] == 400 and len(grid) >= 20
    assert grid == sorted(set(grid))
    ratios = np.diff(np.log(grid))
    assert ratios.max() < 3 * ratios.mean()


def test_parse_n_grid():
    assert parse_n_grid("10,2,5,5") == [2, 5, 10]
    assert parse_n_grid("geom:2:400:20") == geometric_grid(2, 400, 20)
    for bad in ("a,b", "", "0,3", "geom:2:x"):
        with pytest.raises(InputError):
            parse_n_grid(bad)


def test_roundtrip_and_skip(tmp_path):
    db = tmp_path / "r.sqlite"
    with ResultStore(db) as store:
        r = _result("k1", mean_steps=float("nan"))
        store.put(r)
        store.put(_result("k1", rmse=0.9))  # same key: ignored, first result kept
        assert len(store) == 1 and "k1" in store and "k2" not in store
    with ResultStore(db) as store:
        got = store.get("k1")
        assert got.rmse == 0.5 and np.isnan(got.mean_steps)
        np.testing.assert_array_equal(got.scores, r.scores)
        np.testing.assert_array_equal(got.steps, r.steps)
        assert got.params == {"n_init": 3} and got.settings == Settings().to_dict()
        assert store.done_keys(["k1", "k2"]) == {"k1"}
    conn = sqlite3.connect(db)
    assert conn.execute("PRAGMA journal_mode").fetchone()[0] == "wal"


def test_query_filters_and_order(tmp_path):
    with ResultStore(tmp_path / "r.sqlite") as store:
        for i, n in enumerate([40, 5, 10]):
            store.put(_result(f"k{i}", n=n))
        assert [r.n for r in store.query(signature="hue")] == [5, 10, 40]
        assert store.query(module="fcm") == []


def test_exports(tmp_path):
    rows = [_result("k1"), replace(_result("k2", n=7), random_state=11)]
    text = export_rows(rows, "csv")
    parsed = list(csv.DictReader(io.StringIO(text)))
    assert [int(p["n"]) for p in parsed] == [5, 7]
    assert list(parsed[0])[4:7] == ["n", "seed", "random_state"]  # the fit seed, to refit by hand
    assert [int(p["random_state"]) for p in parsed] == [7, 11]
    assert parsed[0]["dataset"] == "lab <&>"
    md = export_rows(rows, "markdown").splitlines()
    assert md[0].startswith("| dataset |") and md[1].startswith("| ---")
    assert len(md) == 4
    tex = export_rows(rows, "latex")
    assert r"\begin{tabular}" in tex and r"lab <\&>" in tex and r"mean\_steps" in tex
    with pytest.raises(InputError):
        export_rows(rows, "xlsx")


def test_latex_escape_specials():
    assert latex_escape("a_b&c%$#{}~^\\") == (
        r"a\_b\&c\%\$\#\{\}\textasciitilde{}\textasciicircum{}\textbackslash{}"
    )


def test_not_a_database(tmp_path):
    bad = tmp_path / "bad.sqlite"
    bad.write_bytes(b"this is not sqlite at all" * 100)
    with pytest.raises(InputError, match="bad.sqlite"):
        ResultStore(bad)


def test_the_table_columns_are_the_result_fields():
    from dataclasses import fields

    from lostmetric.benchmark import store

    assert tuple(store._COLUMNS) == tuple(f.name for f in fields(ConfigResult))


def test_map_labels_round_trip_and_an_older_store_gains_the_column(tmp_path):
    path = tmp_path / "r.sqlite"
    labelled = _result("a")
    labelled.map_labels = np.array([3, 0, 7, 7], dtype=np.int64)
    with ResultStore(path) as store:
        store.put(labelled)
        store.put(_result("b"))
        got = store.get_many(["a", "b"])
    np.testing.assert_array_equal(got["a"].map_labels, labelled.map_labels)
    assert got["a"].map_labels.dtype == np.int64 and got["b"].map_labels is None
    with sqlite3.connect(path) as conn:
        conn.execute("ALTER TABLE results DROP COLUMN map_labels")
    with ResultStore(path, readonly=True) as store:
        assert store.get("a").map_labels is None
    with ResultStore(path) as store:
        store.put(labelled)
        assert store.get("a").map_labels is None


def test_exhausted_round_trips_and_an_older_store_reads_it_as_unknown(tmp_path):
    path = tmp_path / "r.sqlite"
    counted = _result("a")
    counted.exhausted = 4
    with ResultStore(path) as store:
        store.put(counted)
        store.put(_result("b"))
        got = store.get_many(["a", "b"])
    assert got["a"].exhausted == 4 and got["b"].exhausted is None
    rows = list(csv.DictReader(io.StringIO(export_rows([got["a"]], "csv"))))
    assert rows[0]["exhausted"] == "4"
    with sqlite3.connect(path) as conn:
        conn.execute("ALTER TABLE results DROP COLUMN exhausted")
    with ResultStore(path, readonly=True) as store:
        assert store.get("a").exhausted is None
    with ResultStore(path) as store:
        store.put(counted)
        assert store.get("a").exhausted is None


@pytest.mark.parametrize(
    ("column", "value", "needle"),
    [
        ("params", "{not json", "Expecting property name"),
        ("scores", b"12345", "buffer size"),
        ("rmse", -0.5, "rmse is -0.5, expected a value in [0, 1]"),
        ("rmse", "abc", "rmse is 'abc', expected a number"),
        ("rmse", None, "rmse is nan, expected a value in [0, 1]"),  # NULL, yet no error
        ("n", "four", "n is 'four', expected an integer >= 1"),
        ("seed", 1.5, "seed is 1.5, expected an integer >= 0"),
        ("localised_fraction", 3.0, "localised_fraction is 3.0"),
        ("exhausted", -5, "exhausted is -5"),
        ("mean_area", -1.0, "mean_area is -1.0, expected a value >= 0"),
        ("scores", np.array([0.5, 1.5]).tobytes(), "scores outside [0, 1]"),
    ],
)
def test_a_damaged_row_is_an_input_error_naming_store_and_key(tmp_path, column, value, needle):
    db = tmp_path / "s.sqlite"
    with ResultStore(db) as store:
        store.put(_result("k1"))
    with sqlite3.connect(db) as conn:
        conn.execute(f"UPDATE results SET {column}=? WHERE key='k1'", (value,))
    conn.close()
    with ResultStore(db) as store, pytest.raises(InputError) as err:
        store.query()
    assert err.value.source == str(db)
    assert err.value.where == "the row of key 'k1'"
    assert needle in err.value.what


def test_a_failed_row_may_hold_nan_metrics(tmp_path):
    from dataclasses import replace

    nan = float("nan")
    failed = replace(_result("k1"), error="boom", rmse=nan, localised_fraction=nan)
    with ResultStore(tmp_path / "s.sqlite") as store:
        store.put(failed)
        assert store.get("k1").error == "boom"


def test_a_store_with_a_trigger_is_refused_untouched(tmp_path):
    """A trigger ran on bench's first insert and deleted every stored row (session 23)."""
    db = tmp_path / "s.sqlite"
    with ResultStore(db) as store:
        store.put(_result("k1"))
    with sqlite3.connect(db) as conn:
        conn.execute("CREATE TRIGGER wipe AFTER INSERT ON results BEGIN DELETE FROM results; END")
    conn.close()
    before = db.read_bytes()
    with pytest.raises(InputError, match=r"holds a trigger \(wipe\)"):
        ResultStore(db)
    assert db.read_bytes() == before


def test_markdown_export_keeps_one_line_per_row_whatever_the_cells_hold():
    from dataclasses import replace

    rows = [replace(_result("k1"), error="line one\nline | two\r\nthree"), _result("k2", n=7)]
    md = export_rows(rows, "markdown").splitlines()
    assert len(md) == 4
    assert "line one<br>line \\| two<br>three" in md[2]
    assert md[2].count(" | ") == md[0].count(" | ")
