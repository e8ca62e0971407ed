"""The class-space benchmark: wiring, Table 2, intervals, paired comparison, resume."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from sklearn.cluster import KMeans

from bench_helpers import make_dataset
from lostmetric.benchmark.classspace import (
    MethodFailedWarning,
    plan,
    run_benchmark,
    select_methods,
    summarise,
)
from lostmetric.benchmark.config import (
    Configuration,
    Method,
    Settings,
)
from lostmetric.benchmark.datasets import describe, split_run
from lostmetric.benchmark.stats import bootstrap_rmse, paired_comparison
from lostmetric.benchmark.store import ConfigResult, ResultStore
from lostmetric.criteria import LostCriteria
from lostmetric.errors import InputError


@pytest.fixture(scope="module")
def dataset(tmp_path_factory):
    return describe(make_dataset(tmp_path_factory.mktemp("bench") / "ds"))


def _fake(sig, mod, n, seed, scores, key=None):
    scores = np.asarray(scores, dtype=float)
    r = float(np.sqrt(np.mean((1 - scores) ** 2)))
    return ConfigResult(
        key=key or f"{sig}{mod}{n}{seed}",
        dataset="d",
        fingerprint="f",
        settings={},
        signature=sig,
        module=mod,
        params={},
        n=n,
        seed=seed,
        random_state=0,
        rmse=r,
        localised_fraction=1.0,
        mean_steps=1.0,
        mean_area=1.0,
        n_areas=1.0,
        n_classes=n,
        scores=scores,
    )


def test_one_class_module_matches_closed_form(dataset):
    """One class, one area per map: every path has 1 step and the whole map's area."""
    from lostmetric.inference_map import build_inference_map
    from lostmetric.metric import LostCriteria, f_area
    from lostmetric.sources.run import Dataset

    method = Method("hue", "bench_helpers:PositionOracle")
    with ResultStore(":memory:") as store:
        run = run_benchmark(
            dataset,
            [method],
            store,
            n_grid=[1],
            seeds=1,
            n_jobs=1,
            settings=Settings(min_starts=0),
            refine=False,
        )
    (res,) = run.results
    ds = Dataset.load(dataset.path)
    errors = []
    for test in ds.test:
        imap = build_inference_map(test.odom[:, :2], np.zeros(len(test)))
        assert imap.n_areas == 1
        k = max(1, round(0.1 * len(test)))
        errors += [(1 - f_area(imap.graph.sizes[0], LostCriteria())) ** 2] * k
    assert res.rmse == pytest.approx(np.sqrt(np.mean(errors)), rel=1e-9)
    assert res.scores.size == len(errors)
    assert res.n_classes == 1 and res.localised_fraction == 1.0


def test_fit_seed_follows_the_fit_not_the_map_settings():
    """Readings that only change maps or scoring share fitted modules; the key still differs."""
    config = Configuration(Method("blue", "kmeans"), 28, 1)
    base = Settings()
    readings = [
        Settings(pose="odometry"),
        Settings(min_starts=10, map_scale="spacing"),
        Settings(question="where-am-i", eval_seed=3, start_fraction=0.5),
    ]
    for other in readings:
        assert config.key("fp", other) != config.key("fp", base)
        assert config.fit_seed(other) == config.fit_seed(base)
    assert config.fit_seed(Settings(train_stride=2)) != config.fit_seed(base)
    assert Configuration(Method("blue", "kmeans"), 28, 2).fit_seed(base) != config.fit_seed(base)
    assert 0 <= config.fit_seed(base) < 2**31


def test_a_dataset_one_value_apart_is_fitted_from_the_same_seeds(dataset, tmp_path):
    """The fit seed does not hash the data: another fingerprint, the same random draws.

    One ulp more in one training value of ``hue`` leaves every ``intensity`` result as it was
    (same seeds, same numbers) and fits ``hue`` from the same seeds; the keys all differ.
    """
    import shutil

    from lostmetric.sources.run import Dataset

    copy = tmp_path / "ds"
    shutil.copytree(dataset.path, copy)
    ds = Dataset.load(copy)
    hue = ds.train[0].signatures["hue"]
    hue[3, 5] = np.nextafter(hue[3, 5], np.inf, dtype=hue.dtype)
    ds.train[0].save(copy / ds.train[0].name)
    other = describe(copy)
    assert other.fingerprint != dataset.fingerprint
    methods = [Method("intensity", "kmeans"), Method("hue", "gcs")]
    runs = []
    for d in (dataset, other):
        with ResultStore(":memory:") as store:
            kw = dict(n_grid=[4, 7], seeds=2, n_jobs=1, refine=False)
            runs.append(sorted(run_benchmark(d, methods, store, **kw).results, key=_order))
    for a, b in zip(*runs, strict=True):
        assert a.key != b.key and a.random_state == b.random_state
        if a.signature == "intensity":
            assert a.rmse == b.rmse and np.array_equal(a.scores, b.scores, equal_nan=True)
    assert len({r.random_state for r in runs[0]}) == len(runs[0])


def _order(r):
    return r.signature, r.module, r.n, r.seed


def test_configuration_equals_manual_pipeline(dataset):
    """The benchmark's RMSE is that of fit -> predict -> map -> evaluate_maps done by hand."""
    from lostmetric.inference_map import build_inference_map
    from lostmetric.metric import LostCriteria, evaluate_maps
    from lostmetric.perception.plugins import make_module
    from lostmetric.sources.run import Dataset

    method = Method("intensity", "kmeans")
    settings = Settings().resolve(dataset.kind, dataset.spacing)
    with ResultStore(":memory:") as store:
        run = run_benchmark(dataset, [method], store, n_grid=[6], seeds=1, n_jobs=1, refine=False)
    (res,) = run.results
    assert run.settings == settings
    key = Configuration(method, 6, 0).key(dataset.fingerprint, settings)
    seed = Configuration(method, 6, 0).fit_seed(settings)
    assert res.key == key and res.random_state == seed
    assert repr(res) == f"ConfigResult(key={key!r}, intensity/kmeans, n=6, seed=0, rmse=" + (
        f"{res.rmse:.4f}, 300 paths)"
    )
    assert repr(run) == (
        f"BenchmarkRun(dataset={dataset.name!r}, 1 method, 1 result (1 computed, 0 failed), "
        f"best='intensity/kmeans' (N=6, rmse={res.rmse:.4f}))"
    )
    ds = Dataset.load(dataset.path)
    module = make_module("kmeans", n_classes=6, random_state=seed)
    module.fit(np.concatenate([r.signatures["intensity"] for r in ds.train]))
    maps = [
        build_inference_map(r.odom[:, :2], module.predict(r.signatures["intensity"]))
        for r in ds.test
    ]
    ref = evaluate_maps(maps, LostCriteria(), "where-was-i", "explore", 0.1, 0, min_starts=300)
    assert ref.scores.size == 300  # 3 x 240 locations: 10% would be 72 starts
    assert res.rmse == ref.rmse
    np.testing.assert_array_equal(res.scores, ref.scores)
    assert res.n_areas == sum(m.graph.n_areas for m in maps) / len(maps)  # per map, mean
    used = {c for r in ds.test for c in module.predict(r.signatures["intensity"]).tolist()}
    assert res.n_classes == len(used)  # the classes the test runs really got, not N


def test_the_training_stride_is_what_the_module_is_fitted_on(dataset):
    """Leader draws no random numbers: its threshold shows which signatures it was fitted on."""
    from lostmetric.perception import Leader
    from lostmetric.sources.run import Dataset

    ds = Dataset.load(dataset.path)
    kw = {"n_grid": [4], "seeds": 1, "n_jobs": 1, "refine": False}
    for stride in (1, 3):
        run = run_benchmark(
            dataset, ["intensity/leader"], settings=Settings(train_stride=stride), **kw
        )
        (res,) = run.results
        X = np.concatenate([r.signatures["intensity"][::stride] for r in ds.train])
        assert res.fitted["threshold"] == Leader(n_classes=4).fit(X).threshold_


def test_the_search_budget_is_a_setting_and_its_exhausted_paths_are_counted(dataset):
    from lostmetric.inference_map import build_inference_map
    from lostmetric.metric import LostCriteria, evaluate_maps
    from lostmetric.perception.plugins import make_module
    from lostmetric.sources.run import Dataset

    method = Method("intensity", "kmeans")
    kw = {"n_grid": [6], "seeds": 1, "n_jobs": 1, "refine": False}
    with ResultStore(":memory:") as store:
        tight = run_benchmark(dataset, [method], store, settings=Settings(max_states=1), **kw)
        full = run_benchmark(dataset, [method], store, **kw)
    (t,), (f,) = tight.results, full.results
    assert t.key != f.key and t.random_state == f.random_state
    assert t.settings["max_states"] == 1 and f.settings["max_states"] == 20_000
    ds = Dataset.load(dataset.path)
    module = make_module("kmeans", n_classes=6, random_state=t.random_state)
    module.fit(np.concatenate([r.signatures["intensity"] for r in ds.train]))
    maps = [
        build_inference_map(r.odom[:, :2], module.predict(r.signatures["intensity"]))
        for r in ds.test
    ]
    ref = evaluate_maps(maps, LostCriteria(), min_starts=300, max_states=1)
    assert t.exhausted == ref.exhausted > 0 and t.rmse == ref.rmse
    assert f.exhausted == 0 and f.rmse <= t.rmse
    assert tight.exhausted == {"paths": t.exhausted, "configurations": 1, "unknown": 0}
    assert tight.exhausted_sentence().startswith(
        f"{t.exhausted:,} localisation paths in 1 configuration exhausted the search budget "
        "(1 states a start)"
    )
    assert full.exhausted_sentence() == (
        "no localisation path exhausted the search budget (20,000 states a start)"
    )
    f.exhausted = None  # as read from a store written before the count was kept
    assert "(1 results stored before" in full.exhausted_sentence()


def test_table2_picks_lowest_mean_rmse_and_ties_to_smaller_n():
    good, mid, bad = np.full(50, 0.8), np.full(50, 0.6), np.full(50, 0.2)
    results = [
        _fake("hue", "kmeans", 5, 0, bad),
        _fake("hue", "kmeans", 10, 0, good),
        _fake("hue", "kmeans", 10, 1, mid),  # mean over seeds at N=10: (0.2+0.4)/2 = 0.3
        _fake("hue", "kmeans", 20, 0, mid),
        _fake("hue", "kmeans", 20, 1, mid),  # 0.4
        _fake("red", "leader", 3, 0, mid),
        _fake("red", "leader", 7, 0, mid),  # tie with N=3 -> N=3
    ]
    table, comparison = summarise(results)
    assert [(m.label, m.best_n) for m in table] == [("hue/kmeans", 10), ("red/leader", 3)]
    assert table[0].rmse == pytest.approx(0.3)
    assert table[0].ci_low == pytest.approx(0.3) == table[0].ci_high  # rows constant
    assert table[1].ci_low == table[1].ci_high == pytest.approx(0.4)  # constant scores
    assert comparison.difference == pytest.approx(0.1)


def test_failed_configurations_are_left_out():
    ok = _fake("hue", "gcs", 10, 0, np.full(20, 0.5))
    failed = _fake("hue", "gcs", 2, 0, np.full(20, 1.0))
    failed.error = "n_classes=2 is below the k+1=3 cells"
    (row,), _ = summarise([failed, ok])
    assert row.best_n == 10


def test_bootstrap_interval_covers_and_shrinks():
    rng = np.random.default_rng(1)
    small, large = rng.uniform(size=60), rng.uniform(size=2000)
    lo_s, hi_s = bootstrap_rmse(small, seed=3)
    lo_l, hi_l = bootstrap_rmse(large, seed=3)
    for s, (lo, hi) in ((small, (lo_s, hi_s)), (large, (lo_l, hi_l))):
        assert lo < np.sqrt(np.mean((1 - s) ** 2)) < hi
    assert hi_l - lo_l < hi_s - lo_s
    assert bootstrap_rmse(small, seed=3) == (lo_s, hi_s)  # seeded


def test_bootstrap_interval_has_nominal_coverage():
    """About 95% of intervals over fresh samples contain the population RMSE."""
    rng = np.random.default_rng(0)
    truth = np.sqrt(np.mean((1 - rng.beta(2, 2, 2_000_000)) ** 2))
    hits = 0
    for i in range(60):
        lo, hi = bootstrap_rmse(rng.beta(2, 2, 150), n_resamples=999, seed=i)
        hits += lo <= truth <= hi
    assert 50 <= hits <= 60


def test_paired_comparison_detects_and_refuses():
    rng = np.random.default_rng(2)
    base = rng.uniform(size=400)
    better = np.clip(base + 0.1, 0, 1)
    c = paired_comparison(better, base)
    assert c.difference > 0 and c.significant and c.p_value < 0.01
    assert paired_comparison(base, better).difference < 0
    assert not paired_comparison(base, better).significant
    same = paired_comparison(base, base)
    assert same.difference == 0 and same.p_value == 1.0 and not same.significant
    noise = paired_comparison(base, base[rng.permutation(400)])
    assert noise.ci_low < 0 < noise.ci_high
    with pytest.raises(ValueError):
        paired_comparison(base, base[:10])


def test_plan_gives_leader_one_seed():
    configs = plan([Method("hue", "leader"), Method("hue", "kmeans")], [2, 4], 3)
    assert sum(c.method.module == "leader" for c in configs) == 2
    assert sum(c.method.module == "kmeans" for c in configs) == 6


def test_select_methods(dataset):
    assert len(select_methods(dataset.signatures)) == 2 * 4
    ms = select_methods(dataset.signatures, methods=["hue/kmeans", "intensity/fcm"])
    assert [m.label for m in ms] == ["hue/kmeans", "intensity/fcm"]
    with pytest.raises(InputError, match="unknown signature type 'red'"):
        select_methods(dataset.signatures, signatures=["red"])
    with pytest.raises(InputError, match="nosuch"):
        select_methods(dataset.signatures, modules=["nosuch"])
    with pytest.raises(InputError, match="SIGNATURE/MODULE"):
        select_methods(dataset.signatures, methods=["hue"])


def test_rerun_skips_done_and_resumes_after_interrupt(dataset, tmp_path):
    methods = [Method("hue", "kmeans"), Method("intensity", "leader")]
    kw = dict(n_grid=[3, 6, 12], seeds=2, n_jobs=1, refine=False)
    with ResultStore(tmp_path / "full.sqlite") as store:
        full = run_benchmark(dataset, methods, store, **kw)
    assert full.computed == 3 * 2 + 3 and full.skipped == 0

    class Stop(Exception):
        pass

    db = tmp_path / "partial.sqlite"
    with ResultStore(db) as store:
        put, count = store.put, []

        def put_then_die(result):
            put(result)
            count.append(1)
            if len(count) == 4:
                raise Stop

        store.put = put_then_die
        with pytest.raises(Stop):
            run_benchmark(dataset, methods, store, **kw)
    with ResultStore(db) as store:
        assert len(store) == 4
        resumed = run_benchmark(dataset, methods, store, **kw)
        again = run_benchmark(dataset, methods, store, **kw)
    assert (resumed.computed, resumed.skipped) == (5, 4)
    assert (again.computed, again.skipped) == (0, 9)
    assert [m.row() for m in resumed.table] == [m.row() for m in full.table]
    assert [r.rmse for r in resumed.results] == [r.rmse for r in full.results]


def test_local_processes_equal_in_process(dataset):
    methods = [Method("hue", "kmeans"), Method("hue", "fcm")]
    with ResultStore(":memory:") as a, ResultStore(":memory:") as b:
        one = run_benchmark(dataset, methods, a, n_grid=[4, 9], seeds=2, n_jobs=1, refine=False)
        two = run_benchmark(dataset, methods, b, n_grid=[4, 9], seeds=2, n_jobs=2, refine=False)
    assert [(r.key, r.rmse) for r in one.results] == [(r.key, r.rmse) for r in two.results]
    for r1, r2 in zip(one.results, two.results, strict=True):
        np.testing.assert_array_equal(r1.scores, r2.scores)


def test_split_run_by_time_length_and_index():
    from lostmetric.sources.run import Run

    n = 1000
    t = np.arange(n, dtype=float)
    run = Run(
        "log", t, np.zeros((n, 3)), signatures={"range": np.ones((n, 4), np.float32)}, kind="laser"
    )
    train, test = split_run(run, 0.4, 3, by="time")
    assert len(test) == 3 and train.name == "train-0"
    assert train.t[-1] < test[0].t[0] and test[0].t[-1] < test[1].t[0]
    assert sum(len(r) for r in (train, *test)) == n
    assert abs(len(train) - 400) <= 1 and all(abs(len(r) - 200) <= 1 for r in test)
    with pytest.raises(InputError, match="too short"):
        split_run(Run("s", t[:20], np.zeros((20, 3))), 0.4, 3)
    # A robot that stands still for the first half: equal seconds are not equal metres.
    x = np.r_[np.zeros(500), np.linspace(0, 60, 500)]
    moving = Run("m", t, np.c_[x, np.zeros(n), np.zeros(n)])
    by_time = [len(r) for r in (lambda a: [a[0], *a[1]])(split_run(moving, 0.4, 3, by="time"))]
    by_length = [len(r) for r in (lambda a: [a[0], *a[1]])(split_run(moving, 0.4, 3, by="length"))]
    by_index = [len(r) for r in (lambda a: [a[0], *a[1]])(split_run(moving, 0.5, 5, by="index"))]
    assert by_time == [400, 200, 200, 200]
    assert by_length == [700, 100, 100, 100]  # 24 m, then 12 m each
    assert by_index == [500, 100, 100, 100, 100, 100]
    with pytest.raises(InputError, match="--split must be one of"):
        split_run(moving, 0.4, 3, by="distance")
    with pytest.raises(InputError, match="--train-fraction"):
        split_run(moving, 1.0, 3)


@given(st.dictionaries(st.integers(1, 400), st.floats(0, 1), min_size=1, max_size=12))
@settings(max_examples=40, deadline=None)
def test_table2_best_n_is_the_argmin_property(score_by_n):
    results = [_fake("hue", "kmeans", n, 0, np.full(5, s)) for n, s in score_by_n.items()]
    ((row,), _) = summarise(results)
    rmse_by_n = {r.n: r.rmse for r in results}
    best = min(rmse_by_n.values())
    assert row.rmse == best
    assert row.best_n == min(n for n, v in rmse_by_n.items() if v == best)


def test_run_benchmark_takes_a_path_names_and_no_store(dataset):
    kw = {"n_grid": [3, 6], "seeds": 1, "n_jobs": 1, "refine": False}
    methods = [Method("intensity", "kmeans"), Method("hue", "leader")]
    with ResultStore(":memory:") as store:
        explicit = run_benchmark(dataset, methods, store, **kw)
    easy = run_benchmark(str(dataset.path), ["intensity/kmeans", methods[1]], **kw)
    assert easy.methods == methods and easy.dataset.fingerprint == dataset.fingerprint
    assert [r.key for r in easy.results] == [r.key for r in explicit.results]
    assert [m.row() for m in easy.table] == [m.row() for m in explicit.table]
    with pytest.raises(InputError, match="must be SIGNATURE/MODULE"):
        run_benchmark(dataset, ["intensity"], **kw)


def test_n_below_a_modules_smallest_is_skipped_as_impossible_not_failed(dataset):
    """GCS starts from a 3-cell simplex: N = 2 is impossible, like N above the training size."""
    methods = [Method("intensity", "gcs"), Method("intensity", "kmeans")]
    run = run_benchmark(dataset, methods, n_grid=[2, 5], seeds=1, n_jobs=1, refine=True)
    gcs, kmeans = (next(m for m in run.table if m.module == mod) for mod in ("gcs", "kmeans"))
    assert [(c.method.module, c.n) for c in run.impossible] == [("gcs", 2)]
    assert (gcs.failed, gcs.skipped, kmeans.skipped) == (0, 1, 0)
    assert min(r.n for r in run.results if r.module == "gcs") >= 3
    assert any(r.module == "kmeans" and r.n == 2 for r in run.results)
    assert run.impossible_reason == "N below the 3 classes gcs starts from"


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"question": "where-was-I"}, "unknown question 'where-was-I'"),
        ({"mode": "walk"}, "unknown mode 'walk'"),
        ({"start_fraction": 5}, r"start_fraction must be in \(0, 1\], got 5"),
        ({"robot_area": -1}, "robot_area must be a positive number"),
        ({"growth_radius": 0}, "growth_radius must be a positive number"),
        ({"criteria": {"omeg": 1}}, "omeg"),
        ({"criteria": "paper"}, "criteria must be a dict"),
        ({"train_stride": 0}, "train_stride must be an integer >= 1, got 0"),
        ({"eval_seed": -1}, "eval_seed must be an integer >= 0"),
        ({"min_starts": 2.5}, "min_starts must be an integer >= 0"),
        ({"map_scale": "robots"}, "map_scale must be one of robot, spacing or None"),
    ],
)
def test_settings_refuse_what_would_fail_later_or_change_a_number(kwargs, match):
    with pytest.raises(InputError, match=match):
        Settings(**kwargs)


def test_settings_criteria_are_stored_whole_under_the_field_names():
    full = Settings(criteria=LostCriteria(lam=1.0).__dict__)
    assert Settings(criteria={"lambda": 1.0}).criteria == full.criteria
    assert Settings(criteria={"lam": 1.0}).to_dict() == full.to_dict()
    assert LostCriteria.from_dict(LostCriteria(lam=2.0, t_w=0.1).as_dict()) == LostCriteria(
        lam=2.0, t_w=0.1
    )


def test_settings_resolve_the_map_scale_by_the_datasets_kind():
    camera = Settings().resolve("camera", 0.0374)
    assert (camera.map_scale, camera.growth_radius, camera.robot_area) == ("robot", None, 0.0418)
    laser = Settings().resolve("laser", 0.5)
    assert (laser.map_scale, laser.growth_radius) == ("spacing", 1.5)
    assert laser.robot_area == pytest.approx(math.pi * 1.5**2)
    assert laser.resolve("laser", 0.9) == laser  # resolved values are kept
    given = Settings(map_scale="robot", robot_area=0.05).resolve("laser", 0.5)
    assert (given.map_scale, given.growth_radius, given.robot_area) == ("robot", None, 0.05)
    assert Settings(growth_radius=0.2).resolve("laser", 0.5).growth_radius == 0.2


def test_run_benchmark_resolves_the_settings_it_stores_and_keys(dataset):
    with ResultStore(":memory:") as store:
        run = run_benchmark(
            dataset, ["intensity/kmeans"], store, n_grid=[4], seeds=1, n_jobs=1, refine=False
        )
        laser = Settings(map_scale="spacing")
        spaced = run_benchmark(
            dataset,
            ["intensity/kmeans"],
            store,
            n_grid=[4],
            seeds=1,
            n_jobs=1,
            refine=False,
            settings=laser,
        )
    assert run.settings == Settings().resolve(dataset.kind, dataset.spacing)
    assert spaced.settings.growth_radius == round(3 * dataset.spacing, 6)
    (a,), (b,) = run.results, spaced.results
    assert b.settings["growth_radius"] == spaced.settings.growth_radius
    assert a.key != b.key and a.rmse != b.rmse  # the scale is applied, not only recorded


@pytest.mark.parametrize(
    ("call", "match"),
    [
        (
            {"settings": {"question": "where-am-i"}},
            "settings must be a lostmetric Settings, got dict",
        ),
        ({"methods": []}, "no methods to benchmark"),
        ({"methods": "intensity/kmeans"}, "methods must be a list of methods"),
        ({"methods": [Method("intensity", "kmeans", (("bogus", 5),))]}, "no parameter"),
        ({"methods": [Method("range", "kmeans")]}, "unknown signature type 'range'"),
        ({"methods": [3]}, "a method must be a Method or a 'SIGNATURE/MODULE' name, got int"),
    ],
)
def test_run_benchmark_refuses_bad_methods_and_settings_up_front(dataset, call, match):
    kwargs = {"methods": ["intensity/kmeans"], "n_grid": [4], "seeds": 1, "n_jobs": 1, **call}
    with pytest.raises(InputError, match=match):
        run_benchmark(dataset, **kwargs)


def test_run_benchmark_refuses_a_dataset_object_with_a_hint(dataset):
    from lostmetric.sources.run import Dataset

    with pytest.raises(InputError, match="save it with Dataset.save and give its folder"):
        run_benchmark(Dataset.load(dataset.path), ["intensity/kmeans"], n_grid=[4], seeds=1)


def test_method_params_may_be_a_dict():
    assert Method("intensity", KMeans).module == f"{KMeans.__module__}:KMeans"
    from lostmetric.perception.kmeans import KMeansModule

    assert Method("intensity", KMeansModule) == Method("intensity", "kmeans")  # the same keys

    class Local(KMeans):
        pass

    with pytest.raises(InputError, match="give its import path, such as 'package.module:Local'"):
        Method("intensity", Local)
    assert Method("intensity", "kmeans", {"tol": 0.1, "max_iter": 5}) == Method(
        "intensity", "kmeans", (("max_iter", 5), ("tol", 0.1))
    )
    with pytest.raises(InputError, match="params must be a dict of JSON values"):
        Method("intensity", "kmeans", {"init": np.zeros((2, 2))})


def test_a_method_that_only_fails_is_a_warning_naming_its_first_failure(dataset):
    method = Method("intensity", "bench_helpers:FragileKMeans", (("max_ok", 1),))
    with pytest.warns(
        MethodFailedWarning,
        match=r"every one of its 2 configurations failed.*"
        "cannot make 4 classes",
    ):
        run = run_benchmark(dataset, [method], n_grid=[4, 6], seeds=1, n_jobs=1, refine=False)
    assert run.best is None and run.failed == 2


@pytest.mark.parametrize(
    "fault, match",
    [
        ("nan", r"FaultyLabels.predict gave the label nan for signature 3 of test run test-0"),
        ("half", r"gave the label 0.5 for signature 5 of test run test-0; it must give one"),
        ("text", r"gave labels of type <U\d+ for test run test-0"),
        ("many", r"made \d+ classes with N = 4; a module may make at most N"),
    ],
)
def test_labels_that_break_the_module_contract_fail_only_their_configuration(dataset, fault, match):
    """A NaN, fractional or text label, or more than N classes, fails that configuration with a
    message naming the module and the run; the other methods of the run are scored as usual."""
    bad = Method("intensity", "bench_helpers:FaultyLabels", (("fault", fault),))
    good = Method("intensity", "kmeans")
    with pytest.warns(MethodFailedWarning, match=match):
        run = run_benchmark(dataset, [bad, good], n_grid=[4], seeds=1, n_jobs=1, refine=False)
    assert run.failed == 1 and run.best is not None and run.best.module == "kmeans"


@pytest.mark.parametrize("form", ["floats", "objects"])
def test_integer_classes_given_as_floats_score_as_the_integers(dataset, form):
    floats = Method("intensity", "bench_helpers:FaultyLabels", (("fault", form),))
    ints = Method("intensity", "bench_helpers:FaultyLabels", (("fault", "none"),))
    run = run_benchmark(dataset, [floats, ints], n_grid=[4], seeds=1, n_jobs=1, refine=False)
    a, b = run.results
    assert a.error is None and b.error is None
    assert a.rmse == b.rmse and a.n_classes == b.n_classes == 4
    assert np.array_equal(a.scores, b.scores)


def test_a_plug_in_without_random_state_is_fitted_once_per_n(dataset):
    """AgglomerativeClustering takes no seed, so three seeds would fit it three times alike."""
    method = "intensity/sklearn.cluster:AgglomerativeClustering"
    run = run_benchmark(dataset, [method], n_grid=[4, 6], seeds=3, n_jobs=1, refine=False)
    assert sorted((r.n, r.seed) for r in run.results) == [(4, 0), (6, 0)]


def test_a_notebook_plug_in_that_workers_cannot_import_says_so():
    from lostmetric.perception.plugins import resolve_module

    with pytest.raises(InputError, match="not there in worker processes.*n_jobs=1"):
        resolve_module("__main__:NotebookModule")


def test_a_script_s_own_module_class_runs_in_one_process(dataset, monkeypatch):
    """A class defined in a script (``__main__``) is given as itself; with ``n_jobs=1`` the
    benchmark runs it and records it as ``__main__:Name``."""
    import sys

    class ScriptKMeans(KMeans):
        pass

    ScriptKMeans.__module__, ScriptKMeans.__qualname__ = "__main__", "ScriptKMeans"
    monkeypatch.setattr(sys.modules["__main__"], "ScriptKMeans", ScriptKMeans, raising=False)
    run = run_benchmark(
        dataset, [Method("intensity", ScriptKMeans)], n_grid=[4], seeds=1, n_jobs=1, refine=False
    )
    assert run.failed == 0 and run.best.module == "__main__:ScriptKMeans"


def test_a_plug_in_without_a_source_file_is_keyed_without_one(monkeypatch):
    """A class of ``python -c`` or a notebook has no file: inspect raises, which used to escape
    config_key and end the run; such a class is keyed by no source."""
    import sys
    import types

    from lostmetric.benchmark.config import module_source

    assert len(module_source("bench_helpers:SlowKMeans")) == 64
    fileless = types.ModuleType("__main__")  # __main__ under python -c: no __file__
    exec("from sklearn.cluster import KMeans\n\nclass Mine(KMeans):\n    pass\n", fileless.__dict__)
    monkeypatch.setitem(sys.modules, "__main__", fileless)
    assert module_source("__main__:Mine") == ""  # Python 3.11 raises OSError for it
    key = Configuration(Method("hue", "__main__:Mine"), 4, 0).key("f", Settings())
    assert len(key) == 64


def test_a_method_with_no_possible_n_is_a_warning_not_a_silent_gap(dataset):
    size = dataset.train_size(1)
    with pytest.warns(MethodFailedWarning, match=r"intensity/kmeans: no N of the grid is possible"):
        run = run_benchmark(
            dataset, ["intensity/kmeans"], n_grid=[size, size + 5], seeds=1, n_jobs=1
        )
    assert run.table == [] and len(run.impossible) == 2


def test_classes_used_are_the_test_runs_distinct_classes_not_n(dataset):
    from lostmetric.perception import Leader
    from lostmetric.sources.run import Dataset

    ds = Dataset.load(dataset.path)
    run = run_benchmark(
        dataset, ["intensity/leader"], n_grid=[100], seeds=1, n_jobs=1, refine=False
    )
    (res,) = run.results
    leader = Leader(n_classes=100).fit(
        np.concatenate([r.signatures["intensity"] for r in ds.train])
    )
    used = {c for r in ds.test for c in leader.predict(r.signatures["intensity"]).tolist()}
    assert res.n_classes == len(used) < 100


def test_a_growth_radius_over_a_test_runs_extent_is_warned_once(dataset):
    """The benchmark warns once, naming the first such test run, not once per configuration
    (their map builds, in the workers, stay quiet)."""
    from lostmetric.errors import GrowthRadiusWarning

    with pytest.warns(GrowthRadiusWarning) as caught, ResultStore(":memory:") as store:
        run_benchmark(
            dataset,
            ["hue/kmeans"],
            store,
            n_grid=[2, 3],
            seeds=2,
            n_jobs=1,
            settings=Settings(robot_area=418.0, min_starts=0),
            refine=False,
        )
    ours = [w for w in caught if issubclass(w.category, GrowthRadiusWarning)]
    assert len(ours) == 1
    assert "larger than the extent of test run test-0" in str(ours[0].message)
    assert "robot area of 418 m²" in str(ours[0].message)


def test_a_growth_radius_of_hundreds_of_location_spacings_is_warned_once(tmp_path):
    """Test runs 50 m across, 1 cm apart: a 2 m radius is inside the runs but 200 spacings."""
    from lostmetric.benchmark.classspace import _warn_radius_mismatch
    from lostmetric.benchmark.datasets import ResolvedDataset
    from lostmetric.errors import GrowthRadiusWarning

    ds = ResolvedDataset(
        "d", "d", tmp_path, "f", ("hue",), "camera", (10,), 0.01, (), (("a", 50.0), ("b", 40.0))
    )
    resolved = Settings(growth_radius=2.0).resolve("camera", 0.01)
    with pytest.warns(GrowthRadiusWarning) as caught:
        _warn_radius_mismatch(ds, resolved)
    assert len(caught) == 1
    assert "2 m (as given) is 200 times the median location spacing of the test runs" in str(
        caught[0].message
    )
    _warn_radius_mismatch(ds, Settings(growth_radius=0.5).resolve("camera", 0.01))  # 50: quiet
