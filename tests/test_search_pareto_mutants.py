"""The Pareto front `run_search` reports (``best``), built from an Optuna study whose trials are
told by hand: which trials it holds, in which order, and what each entry says.

The study-level tests in ``test_bench_search_study.py`` run three real trials, whose front may
hold one trial only; here the front and its order are known in closed form.
"""

from __future__ import annotations

import math

import optuna
import pytest
from optuna.distributions import IntDistribution
from optuna.trial import TrialState, create_trial

from bench_helpers import fake_result
from lostmetric.benchmark.search import _best, _describe, _tell
from lostmetric.benchmark.store import ConfigResult

# (rmse, classes produced, N asked): trials 0, 1 and 3 are the Pareto front; 2 is dominated by
# 3 and 4 by 0. Sorted by RMSE the front is 0, 3, 1, which is neither the trial-number order
# nor the order by classes (1, 3, 0).
TRIALS = [(0.1, 9, 12), (0.5, 2, 3), (0.4, 6, 7), (0.3, 5, 40), (0.2, 9, 20)]


def _study(two: bool = True, trials=TRIALS) -> optuna.Study:
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    study = optuna.create_study(directions=["minimize", "minimize"] if two else ["minimize"])
    for k, (rmse, classes, n) in enumerate(trials):
        study.add_trial(
            create_trial(
                values=[rmse, float(classes)] if two else [rmse],
                params={"n_classes": n},
                distributions={"n_classes": IntDistribution(2, 400, log=True)},
                user_attrs={
                    "key": f"key{k}",
                    "n_classes_found": classes,
                    "params": {"threshold": k / 10},
                    "exhausted": k,
                },
            )
        )
    return study


def test_the_front_holds_exactly_the_non_dominated_trials_sorted_by_rmse():
    best = _best(_study(), two=True)
    assert [t.number for t in best] == [0, 3, 1]
    assert [t.values for t in best] == [[0.1, 9.0], [0.3, 5.0], [0.5, 2.0]]


def test_trials_equal_in_both_objectives_are_all_on_the_front_in_trial_order():
    best = _best(_study(trials=[(0.3, 4, 5), (0.2, 8, 9), (0.3, 4, 6)]), two=True)
    assert [t.number for t in best] == [1, 0, 2]


def test_one_objective_gives_the_single_best_trial():
    best = _best(_study(two=False), two=False)
    assert [t.number for t in best] == [0]


def test_a_study_without_finished_trials_has_an_empty_front():
    assert _best(_study(two=False, trials=[]), two=False) == []
    assert _best(_study(two=True, trials=[]), two=True) == []


def test_an_entry_reports_the_rmse_the_classes_produced_and_the_n_asked():
    entries = [_describe(t) for t in _best(_study(), two=True)]
    assert entries == [
        {
            "number": 0,
            "rmse": 0.1,
            "n_classes": 9,
            "n": 12,
            "params": {"threshold": 0.0},
            "key": "key0",
            "exhausted": 0,
        },
        {
            "number": 3,
            "rmse": 0.3,
            "n_classes": 5,
            "n": 40,
            "params": {"threshold": 0.3},
            "key": "key3",
            "exhausted": 3,
        },
        {
            "number": 1,
            "rmse": 0.5,
            "n_classes": 2,
            "n": 3,
            "params": {"threshold": 0.1},
            "key": "key1",
            "exhausted": 1,
        },
    ]


def _result(rmse: float, n_classes: int, error: str | None = None) -> ConfigResult:
    return fake_result(
        module="leader",
        params={"threshold": 0.5},
        n=7,
        rmse=rmse,
        n_classes=n_classes,
        error=error,
        exhausted=2,
    )


def test_tell_reports_rmse_first_and_the_classes_produced_second():
    study = optuna.create_study(directions=["minimize", "minimize"])
    trial = study.ask()
    assert _tell(study, trial, _result(0.25, 6), two=True) is True
    (done,) = study.get_trials(deepcopy=False)
    assert done.state == TrialState.COMPLETE
    assert done.values == [0.25, 6.0]
    assert done.user_attrs == {
        "key": "k",
        "n_classes_found": 6,
        "params": {"threshold": 0.5},
        "exhausted": 2,
    }


@pytest.mark.parametrize(
    ("rmse", "error", "said"), [(math.nan, None, "no result"), (0.2, "too few", "too few")]
)
def test_tell_fails_a_trial_with_a_nan_rmse_or_an_error(rmse, error, said):
    """A NaN RMSE never reaches the study as a value, so the front holds finite RMSEs only."""
    study = optuna.create_study(directions=["minimize", "minimize"])
    trial = study.ask()
    assert _tell(study, trial, _result(rmse, 3, error), two=True) is False
    (done,) = study.get_trials(deepcopy=False)
    assert done.state == TrialState.FAIL
    assert done.user_attrs["error"] == said
    assert _best(study, two=True) == []


def test_tell_without_a_result_fails_the_trial():
    study = optuna.create_study()
    trial = study.ask()
    assert _tell(study, trial, None, two=False) is False
    assert study.get_trials(deepcopy=False)[0].state == TrialState.FAIL
    assert _best(study, two=False) == []
