"""The Python API refuses bad arguments with an `InputError` that names them (an audit's cases)."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest

import lostmetric as lm
from lostmetric.errors import InputError
from lostmetric.inference_map import AreaGraph
from lostmetric.metric import evaluate_graphs, evaluate_maps
from lostmetric.signatures import SignatureConfig
from lostmetric.sources.run import Run

XY = np.column_stack([np.arange(6) * 0.05, np.zeros(6)])


@pytest.fixture(scope="module")
def small_map():
    rng = np.random.default_rng(0)
    return lm.build_inference_map(
        np.cumsum(rng.random((300, 2)) - 0.5, 0) * 0.1, np.arange(300) % 4
    )


@pytest.mark.parametrize(
    ("labels", "match"),
    [
        (np.array([0, 0, np.nan, np.nan, np.nan, 1.0]), "class label 2 is NaN"),
        ([0, 0, math.nan, 1, 1, 1], "class label 2 is NaN"),
        (np.zeros((6, 2), int), r"one per location, got an array of shape \(6, 2\)"),
        ([[1]] * 6, "one per location"),
        (3, "must be a sequence, one per location, got int"),
        (None, "got NoneType"),
        ([0, 1, 2], "6 locations but 3 class labels"),
    ],
)
def test_build_inference_map_refuses_bad_labels(labels, match):
    with pytest.raises(InputError, match=match):
        lm.build_inference_map(XY, labels)


def test_hashable_labels_of_any_kind_still_work():
    labels = [("a", 1)] * 3 + [("b", 2)] * 3
    assert lm.build_inference_map(XY, labels).n_areas == 2


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"growth_radius": "a"}, "growth radius must be a number of metres"),
        ({"cell_size": "x"}, "cell size must be a number of metres"),
        ({"robot_area": True}, "robot area must be a positive number"),
    ],
)
def test_build_inference_map_refuses_bad_geometry_arguments(kwargs, match):
    with pytest.raises(InputError, match=match):
        lm.build_inference_map(XY, [0] * 6, **kwargs)


def test_numpy_scalars_are_numbers():
    robot = lm.build_inference_map(XY, [0] * 6, robot_area=np.float32(0.0418))
    assert robot.n_areas == 1
    crit = lm.LostCriteria(t_theta=np.int64(10), omega=np.float32(5))
    assert crit == lm.LostCriteria() and type(crit.omega) is float


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [({"omega": True}, "omega must be a finite number"), ({"t_w": -2, "t_lambda": -1}, "t_w")],
)
def test_criteria_refuse_booleans_and_negative_areas(kwargs, match):
    with pytest.raises(InputError, match=match):
        lm.LostCriteria(**kwargs)


@pytest.mark.parametrize(
    ("edges", "ids", "match"),
    [
        ([[0, 1, 2], [1, 2, 3]], None, r"shape \(n_edges, 2\), got int64 of shape \(2, 3\)"),
        ([[0, 1.9]], None, "integer pairs"),
        ([0, 1, 1, 2], None, "integer pairs"),
        ([[0, 1]], ["a", "b"], "4 areas but 2 ids"),
    ],
)
def test_area_graph_refuses_what_it_would_reshape_or_truncate(edges, ids, match):
    with pytest.raises(InputError, match=match):
        AreaGraph(list("abab"), [1.0] * 4, edges, ids)


def test_area_graph_takes_empty_edges_and_refuses_text_sizes():
    assert AreaGraph(list("ab"), [1, 2], []).edges.shape == (0, 2)
    with pytest.raises(InputError, match="area sizes must be numbers"):
        AreaGraph(list("ab"), ["x", 2], [])


def test_evaluate_graphs_reads_a_generator_once(small_map):
    g = small_map.graph
    assert evaluate_graphs(iter([g])).n_areas == evaluate_graphs([g]).n_areas == g.n_areas


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"starts": [[1.7]]}, "integer area indices, got float64"),
        ({"starts": [[0], [1]]}, "one sequence of start areas per graph: 1 graphs, 2"),
        ({"criteria": None}, "criteria must be a LostCriteria, got NoneType"),
    ],
)
def test_evaluate_graphs_refuses_bad_arguments(small_map, kwargs, match):
    with pytest.raises(InputError, match=match):
        evaluate_graphs([small_map.graph], **kwargs)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"seed": -1}, "seed must be a non-negative integer"),
        ({"seed": 1.5}, "seed must be a non-negative integer"),
        ({"seed": "a"}, "seed must be a non-negative integer"),
        ({"start_fraction": "0.1"}, "start fraction must be a number"),
        ({"min_starts": -5}, "min_starts must be an integer >= 0"),
        ({"criteria": {}}, "criteria must be a LostCriteria, got dict"),
    ],
)
def test_evaluate_maps_refuses_bad_arguments(small_map, kwargs, match):
    with pytest.raises(InputError, match=match):
        evaluate_maps([small_map], **kwargs)


def test_evaluate_maps_takes_numpy_seeds_and_iterables(small_map):
    a = evaluate_maps([small_map], seed=0)
    b = evaluate_maps(iter([small_map]), seed=np.int64(0))
    np.testing.assert_array_equal(a.scores, b.scores)


@pytest.mark.parametrize(
    ("args", "meta", "match"),
    [
        ((None,), {}, "dataset name must be a string, got None"),
        ((5,), {}, "dataset name must be a string, got 5"),
        (("d",), {"scene": 5}, r"meta\['scene'\] must be a scene name"),
    ],
)
def test_dataset_refuses_what_it_could_save_but_not_load(args, meta, match):
    run = Run("a", np.arange(5.0), np.zeros((5, 3)))
    with pytest.raises(InputError, match=match):
        lm.Dataset(*args, [run], [], meta)


def test_dataset_refuses_runs_that_are_not_runs():
    run = Run("a", np.arange(5.0), np.zeros((5, 3)))
    with pytest.raises(InputError, match="train runs must be a list of Run"):
        lm.Dataset("d", None, [])
    with pytest.raises(InputError, match="test runs must be a list of Run"):
        lm.Dataset("d", [run], [1])


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"sectors": "a"}, "sectors must be an integer"),
        ({"sectors": math.nan}, "sectors must be an integer"),
        ({"sectors": True}, "sectors must be an integer"),
        ({"gaussian_ksize": "a"}, "gaussian_ksize must be an integer"),
        ({"gaussian_sigma": "a"}, "gaussian_sigma must be a finite number"),
        ({"centre": (math.nan, 150)}, "centre must be a finite number"),
        ({"panorama_rows": (10.7, 50.2)}, "panorama_rows must be an integer"),
    ],
)
def test_signature_config_refuses_what_it_would_truncate(kwargs, match):
    with pytest.raises(InputError, match=match):
        SignatureConfig(**kwargs)


def test_signature_config_takes_integral_floats_as_integers():
    cfg = SignatureConfig(sectors=128.0, gaussian_ksize=5.0)
    assert cfg == SignatureConfig() and type(cfg.sectors) is int


def test_camera_signatures_refuse_a_dict_config_and_a_bad_chunk():
    frames = np.zeros((1, 300, 300, 3), np.uint8)
    with pytest.raises(InputError, match="cfg must be a SignatureConfig, got dict"):
        lm.camera_signatures(frames, {"sectors": 8})
    with pytest.raises(InputError, match="chunk must be an integer >= 1"):
        lm.camera_signatures(frames, chunk="a")


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"seeds": 0}, "seeds must be an integer >= 1, got 0"),
        ({"seeds": 1.5}, "seeds must be an integer >= 1"),
        ({"n_grid": [4.5]}, "n_grid must hold integers >= 1"),
        ({"n_grid": ["4"]}, "n_grid must hold integers >= 1"),
        ({"n_grid": 4}, "n_grid must be a sequence"),
        ({"n_jobs": 0}, "n_jobs must be an integer >= 1 or None"),
        ({"max_n": "x"}, "max_n must be an integer >= 1 or None"),
    ],
)
def test_run_benchmark_refuses_counts_it_would_change(kwargs, match, tmp_path):
    with pytest.raises(InputError, match=match):
        lm.run_benchmark(tmp_path / "no-dataset-needed", ["intensity/kmeans"], **kwargs)


def test_fcm_with_centres_out_of_float_range_is_an_input_error():
    X = np.random.default_rng(0).random((300, 8)).astype(np.float32)
    est = lm.make_module("fcm", 2, init=[[0.0] * 8, [1e10] * 8])
    with np.errstate(all="ignore"), pytest.raises(InputError, match="membership of a sample"):
        est.fit(X)


def test_a_run_that_cannot_be_saved_names_where_it_was_to_go(tmp_path):
    run = Run("a", np.arange(5.0), np.zeros((5, 3)), meta={"x": object()})
    with pytest.raises(InputError) as err:
        run.save(tmp_path / "m1")
    assert err.value.source == str(tmp_path / "m1")
    with pytest.raises(InputError) as err:
        lm.Dataset("d", [run], []).save(tmp_path / "ds")
    assert err.value.source == str(tmp_path / "ds" / "a")
    assert sorted(p.name for p in tmp_path.iterdir()) == []


@pytest.mark.parametrize("source", ["", None, 5])
def test_open_run_refuses_an_empty_or_missing_source(source):
    with pytest.raises(InputError, match="a source must be a non-empty path or carmen:NAME"):
        lm.open_run(source)


def test_complex_locations_are_refused_not_cast():
    with pytest.raises(InputError, match="locations must be real numbers"):
        lm.build_inference_map(XY + 1j, [0] * 6)


def test_a_frame_array_of_the_wrong_shape_is_reported_as_given():
    with pytest.raises(InputError, match=r"got \(3, 300, 300\)"):
        lm.camera_signatures(np.zeros((3, 300, 300), np.uint8))


HUGE = 10**400  # an integer beyond the float range: math.isfinite raises OverflowError on it


@pytest.mark.parametrize(
    ("call", "match"),
    [
        (lambda: lm.LostCriteria(omega=HUGE), "criterion omega must be a finite number"),
        (lambda: SignatureConfig(gaussian_sigma=HUGE), "gaussian_sigma must be a finite"),
        (lambda: lm.build_inference_map(XY, [0] * 6, robot_area=HUGE), "robot area"),
    ],
)
def test_integers_beyond_the_float_range_are_refused_not_overflowed(call, match):
    with pytest.raises(InputError, match=match):
        call()


def test_is_finite_real_on_the_edges():
    from lostmetric.errors import is_finite_real

    assert is_finite_real(np.float32(1.5)) and is_finite_real(2**1000)
    assert not is_finite_real(HUGE) and not is_finite_real(math.inf)
    assert not is_finite_real(True) and not is_finite_real("1") and not is_finite_real(1j)


@pytest.mark.parametrize(
    "module", ["Leader", "KMeansModule", "FuzzyCMeans", "GrowingCellStructures"]
)
def test_signatures_whose_squared_distances_overflow_are_refused(module):
    from lostmetric import perception

    x = np.random.default_rng(0).random((30, 8)).astype(np.float32)
    estimator = getattr(perception, module)(n_classes=3, random_state=0)
    with pytest.raises(InputError, match="squared distances of float32 overflow"):
        estimator.fit(x * np.float32(1e19))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", perception.CentreCollapseWarning)  # uniform data
        estimator.fit(x * np.float32(1e17))  # below the limit sqrt(3.4e38 / 8) / 2 = 3.3e18
    with pytest.raises(InputError, match=r"signature values reach 9\.\d+e\+18"):
        estimator.predict(x * np.float32(1e19))


def test_fcm_refuses_signatures_closer_than_its_distance_floor():
    from lostmetric.perception import FuzzyCMeans

    rng = np.random.default_rng(0)
    x = np.r_[rng.normal(0, 0.1, (20, 8)), rng.normal(1, 0.1, (20, 8)), rng.normal(2, 0.1, (20, 8))]
    fcm = FuzzyCMeans(n_classes=3, random_state=0)
    assert np.bincount(fcm.fit(x * 1e-12).predict(x * 1e-12)).tolist() == [20, 20, 20]
    with pytest.raises(InputError, match="below 1e-12"):
        fcm.fit(x * 1e-16)  # it found 2 of the 3 clusters there before it was refused


def test_counted_words_agree_with_their_number():
    from lostmetric.errors import counted

    assert counted(1, "configuration") == "1 configuration"
    assert counted(0, "configuration") == "0 configurations"
    assert counted(1062, "configuration") == "1,062 configurations"
    assert counted(2, "process", "processes") == "2 processes"
    assert counted(1, "process", "processes") == "1 process"


@pytest.mark.parametrize(
    ("call", "match"),
    [
        (lambda m: evaluate_maps(m), r"maps must be a sequence of InferenceMap.*\(pass \[it\]\)"),
        (lambda m: evaluate_maps([m.graph]), r"maps\[0\] is a AreaGraph.*evaluate_graphs"),
        (lambda m: evaluate_maps([np.zeros(3)]), r"maps\[0\] is a ndarray, not an InferenceMap"),
        (lambda m: evaluate_graphs([m]), r"graphs\[0\] is a InferenceMap.*evaluate_maps"),
        (lambda m: evaluate_maps([m], progress=3), "progress must be a callable or None, got int"),
        (lambda m: evaluate_graphs([m.graph], progress="x"), "progress must be a callable"),
    ],
)
def test_evaluate_refuses_what_is_not_a_map_or_graph(small_map, call, match):
    with pytest.raises(InputError, match=match):
        call(small_map)


@pytest.mark.parametrize(
    ("call", "match"),
    [
        (lambda: lm.metric.rmse([2.0, 3.0]), r"in \[0, 1\] \(NaN for lost\), got 2 at path 0"),
        (lambda: lm.metric.rmse([1.0, -5]), "got -5 at path 1"),
        (lambda: lm.metric.rmse([np.inf]), "got inf at path 0"),
        (lambda: lm.metric.rmse(["a"]), "scores must be numbers"),
        (lambda: lm.criteria.f_steps([-3]), "localisation steps must be >= 0"),
        (lambda: lm.criteria.f_area([-1.0]), "localisation areas must be >= 0"),
        (lambda: lm.criteria.f_area([np.nan, -2.0]), r"for unlocalised\), got -2$"),
        (lambda: lm.criteria.f_lost([1, 2, 3], [1.0, 2.0]), r"shape \(3,\) and areas of shape"),
    ],
)
def test_scores_steps_and_areas_out_of_range_are_refused(call, match):
    with pytest.raises(InputError, match=match):
        call()


def test_rmse_scores_a_nan_as_lost():
    assert lm.metric.rmse([1.0, np.nan]) == pytest.approx(math.sqrt(0.5))
    assert lm.criteria.f_lost([1, np.inf], [1.0, np.nan]).tolist() == [1.0, 0.0]


def test_reprs_are_short_and_say_what_is_there(small_map):
    result = evaluate_maps([small_map])
    text = repr(result)
    assert text.startswith(f"LostMetricResult(rmse={result.rmse:.4f}, n_paths={result.n_paths},")
    assert len(text) < 200
    run = Run(
        name="r",
        t=np.arange(6.0),
        odom=np.zeros((6, 3)),
        signatures={"red": np.zeros((6, 4), np.float32)},
    )
    assert repr(run) == "Run(name='r', kind='camera', 6 locations, signatures=['red'])"
    # 300 locations: numpy printed every array of the map and its geometry (over 500 lines)
    n_edges = len(small_map.graph.edges)
    assert repr(small_map) == (
        f"InferenceMap(300 locations, {small_map.n_areas} areas, 4 classes, {n_edges} edges, "
        f"method='exact', growth_radius={small_map.growth_radius:.4g})"
    )
    assert repr(small_map.graph) == (
        f"AreaGraph({small_map.n_areas} areas, 4 classes, {n_edges} edges)"
    )
    area = small_map.areas[0]
    assert repr(area) == (
        f"PerceptionArea(index=0, label=0, size={area.size:.4g}, {len(area.locations)} locations)"
    )
    geometry = lm.inference_map.path_geometry(small_map.xy)
    assert repr(geometry).startswith(
        f"PathGeometry(300 locations, {len(geometry.touch):,} touching pairs, "
    )
    assert len(repr(geometry)) < 200


def test_the_stages_and_the_papers_names_are_reachable_from_the_package():
    assert lm.inference_map.PerceptionArea is lm.PerceptionArea
    assert lm.localisation.LocalisationPath is lm.LocalisationPath
    for name in lm.__all__:
        assert getattr(lm, name) is not None


def test_open_run_refuses_an_option_no_reader_takes(tmp_path):
    with pytest.raises(InputError, match=r"open_run has no option 'bogus', 'tolerence'; it takes"):
        lm.open_run(tmp_path, tolerence=0.1, bogus=1)


def test_tuple_labels_are_classes_and_a_string_is_refused():
    imap = lm.build_inference_map(XY, [(1, 2), (1, 2), (3, 4), (3, 4), (5, 6), (5, 6)])
    assert imap.n_areas == 3 and imap.graph.class_values == [(1, 2), (3, 4), (5, 6)]
    with pytest.raises(InputError, match="a string would be read character by character"):
        lm.build_inference_map(XY, "abcabc")
