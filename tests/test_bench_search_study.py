"""`run_search`'s trials, objectives and resumption, read back from
the Optuna study it stores."""

from __future__ import annotations

import optuna
import pytest

from bench_helpers import make_dataset
from lostmetric.benchmark.config import Method
from lostmetric.benchmark.datasets import describe
from lostmetric.benchmark.search import check_storage, run_search, signature_scale
from lostmetric.benchmark.store import ResultStore
from lostmetric.errors import InputError


@pytest.fixture(scope="module")
def dataset(tmp_path_factory):
    return describe(make_dataset(tmp_path_factory.mktemp("search") / "ds"))


@pytest.fixture(scope="module")
def leader_search(dataset, tmp_path_factory):
    """Three trials of leader (a scaled parameter) with a batch of two, on sqlite storage."""
    d = tmp_path_factory.mktemp("study")
    storage = f"sqlite:///{d / 'study.sqlite'}"
    store = ResultStore(d / "r.sqlite")
    out = run_search(
        dataset,
        Method("hue", "leader"),
        store,
        n_trials=3,
        batch=2,
        n_range=(2, 40),
        storage=storage,
        study_name="s",
        seed=1,
        n_jobs=1,
    )
    study = optuna.load_study(study_name="s", storage=storage)
    yield out, study, store, storage
    store.close()


def test_search_stops_at_the_asked_number_of_trials(leader_search):
    """n_trials is the total the study should have, even when it is not a batch multiple."""
    out, study, _, _ = leader_search
    assert out.n_trials == 3 and out.new_trials == 3
    assert len(study.trials) == 3


def test_n_is_searched_log_uniform_in_the_range(leader_search):
    _, study, _, _ = leader_search
    for t in study.trials:
        dist = t.distributions["n_classes"]
        assert (dist.low, dist.high, dist.log) == (2, 40, True)


def test_second_objective_is_the_classes_the_module_produced(leader_search):
    """objectives rmse,classes: the number of classes produced, not the N asked."""
    _, study, store, _ = leader_search
    for t in study.trials:
        result = store.get(t.user_attrs["key"])
        assert t.values == [result.rmse, float(result.n_classes)]
        assert t.user_attrs["n_classes_found"] == result.n_classes


def test_best_lists_the_pareto_front_by_rmse_with_the_produced_classes(leader_search):
    out, study, store, _ = leader_search
    rmses = [b["rmse"] for b in out.best]
    assert rmses == sorted(rmses) and out.best
    assert {b["number"] for b in out.best} == {t.number for t in study.best_trials}
    for b in out.best:
        assert b["n_classes"] == store.get(b["key"]).n_classes


def test_scaled_parameters_are_suggested_in_median_distance_units(dataset, leader_search):
    """leader's threshold is suggested as a scale of the training signatures' median
    distance: the stored threshold is the suggestion times that distance."""
    _, study, _, _ = leader_search
    scale = signature_scale(dataset, "hue")
    assert scale > 0 and scale != 1.0
    for t in study.trials:
        stored = t.user_attrs["params"]["threshold"]
        assert stored == pytest.approx(t.params["threshold_scale"] * scale, rel=1e-12)


def test_resuming_with_other_search_settings_is_refused(dataset, leader_search):
    _, _, store, storage = leader_search
    for change in ({"seed": 2}, {"n_range": (2, 50)}, {"batch": 3}):
        kw = dict(n_trials=3, batch=2, n_range=(2, 40), seed=1, n_jobs=1) | change
        with pytest.raises(InputError, match="was made with"):
            run_search(
                dataset, Method("hue", "leader"), store, storage=storage, study_name="s", **kw
            )


def test_n_range_starts_at_the_modules_smallest_n(dataset, tmp_path):
    """gcs needs N >= 3: a range from 2 searches from 3, and no trial fails for it."""
    with ResultStore(":memory:") as store:
        out = run_search(
            dataset,
            Method("hue", "gcs"),
            store,
            n_trials=2,
            n_range=(2, 3),
            n_jobs=1,
            objectives="rmse",
        )
    assert out.search["n_range"] == [3, 3]
    assert out.failed_trials == 0 and out.n_trials == 2


def test_an_empty_file_is_a_usable_optuna_storage(tmp_path):
    """check_optuna_sqlite: an empty file is a new storage, not refused."""
    empty = tmp_path / "empty.sqlite"
    empty.touch()
    check_storage(f"sqlite:///{empty}")
    other = tmp_path / "other.sqlite"
    other.write_bytes(b"not sqlite" * 100)
    with pytest.raises(InputError):
        check_storage(f"sqlite:///{other}")
