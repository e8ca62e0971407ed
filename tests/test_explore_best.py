"""Mode ``explore-best``: the localising walk with the highest f_lost, against brute force."""

import json
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from lostmetric.cli import main
from lostmetric.errors import InputError
from lostmetric.inference_map import AreaGraph, build_inference_map
from lostmetric.localisation import (
    _done,
    _initial,
    _step,
    explore_best_path,
    explore_best_paths,
    explore_paths,
)
from lostmetric.metric import LostCriteria, evaluate_graphs, evaluate_maps, f_lost

C = LostCriteria()
SIZES = [0.05, 0.2, 0.4, 0.7, 1.0, 2.5, 6.0]


def score(x, y, criteria=C) -> float:
    return float(f_lost(x, y, criteria))


def brute_best(graph, start, question, max_steps, criteria):
    """(f_lost, steps, area) of the best localising walk, by listing every walk."""
    sizes = graph.sizes.tolist()
    h0 = _initial(graph, start, question)
    if _done(h0, start, question):
        return (score(1, sizes[start], criteria), 1, sizes[start])
    best = None

    def walk_on(walk, hyp):
        nonlocal best
        if len(walk) >= max_steps:
            return
        for b in graph.adjacency[walk[-1]]:
            h2, w2 = _step(graph, hyp, int(graph.codes[b])), [*walk, b]
            verdict = _done(h2, b, question)
            if verdict:
                y = math.fsum(sizes[i] for i in set(w2))
                key = (round(score(len(w2), y, criteria), 12), -len(w2), -round(y, 12))
                if best is None or key > best[0]:
                    best = (key, score(len(w2), y, criteria), len(w2), y)
            elif verdict is False:
                walk_on(w2, h2)

    walk_on([start], h0)
    return None if best is None else best[1:]


def replays(graph, path, question) -> bool:
    """The walk moves along edges, localises at its last area and at no earlier one."""
    walk = path.walk
    hyp = _initial(graph, walk[0], question)
    for i, b in enumerate(walk[1:], 1):
        if b not in graph.adjacency[walk[i - 1]]:
            return False
        if _done(hyp, walk[i - 1], question) is not False:
            return False
        hyp = _step(graph, hyp, int(graph.codes[b]))
    return bool(_done(hyp, walk[-1], question)) and path.steps == len(walk)


def small_graph(seed, n, k):
    rng = np.random.default_rng(seed)
    pairs = [(i, j) for i in range(n) for j in range(i + 1, n) if rng.random() < 0.4]
    pairs += [(i, i + 1) for i in range(n - 1) if (i, i + 1) not in pairs]
    return AreaGraph(rng.integers(0, k, n), rng.choice(SIZES, n), np.array(pairs))


@settings(max_examples=60, deadline=None)
@given(
    st.integers(0, 100_000),
    st.integers(2, 9),
    st.integers(1, 4),
    st.sampled_from(["where-was-i", "where-am-i"]),
    st.integers(1, 6),
)
def test_the_best_walk_is_the_best_of_all_walks(seed, n, k, question, t_theta):
    """The highest f_lost of every walk listed, then fewer steps, then the smaller area; with
    or without the fewest-steps walk to start from; never below that walk."""
    g = small_graph(seed, n, k)
    c = LostCriteria(theta=0.8, t_theta=float(t_theta))
    limit = 7
    fewest = explore_paths(g, range(n), question, limit, c.band(), threads=1)
    batch = explore_best_paths(g, range(n), c, question, limit, threads=1)
    for s in range(n):
        want = brute_best(g, s, question, limit, c)
        for incumbent in (None, fewest[s], "batch"):
            if incumbent == "batch":
                got = batch[s]
            else:
                got = explore_best_path(g, s, c, question, limit, incumbent=incumbent)
            assert (got.walk is None) == (want is None) == (fewest[s].walk is None)
            if want is None:
                continue
            assert replays(g, got, question)
            area = math.fsum(g.sizes[list(set(got.walk))])
            assert got.area == pytest.approx(area, abs=1e-9)
            assert score(got.steps, got.area, c) == pytest.approx(want[0], abs=1e-9)
            assert (got.steps, got.area) == (want[1], pytest.approx(want[2], abs=1e-9))
            assert score(got.steps, got.area, c) >= score(fewest[s].steps, fewest[s].area, c)


def tie_graph() -> AreaGraph:
    """Start 0 (A) reaches D via a big B area (0, 1, 3) or a small D area (0, 2, 3); the twin
    start 5 can follow A B C but not A D C, and both walks localise at E (4) four areas in."""
    classes = ["A", "B", "D", "C", "E", "A", "B", "C", "D", "C"]
    sizes = [1.0, 5.0, 0.1, 0.1, 0.1, 1.0, 1.0, 1.0, 1.0, 1.0]
    edges = [(0, 1), (0, 2), (1, 3), (2, 3), (3, 4), (5, 6), (5, 8), (6, 7), (8, 7), (8, 9)]
    return AreaGraph(classes, sizes, np.array(edges))


def test_a_walk_the_fewest_steps_search_drops_is_found():
    """The fewest-steps search drops (0, 2, 3) at area 3 for the earlier (0, 1, 3), whose
    hypotheses are a subset, and scores 6.2 robot areas; the best walk has 1.3."""
    g = tie_graph()
    (fewest,) = explore_paths(g, [0], band=C.band(), threads=1)
    assert (fewest.walk, fewest.area) == ((0, 1, 3, 4), pytest.approx(6.2))
    best = explore_best_path(g, 0, C, incumbent=fewest)
    assert (best.walk, best.steps, best.area) == ((0, 2, 3, 4), 4, pytest.approx(1.3))
    assert score(4, best.area) == 1.0 and score(4, 6.2) == pytest.approx(math.exp(-0.5 * 4.7))


def test_a_longer_walk_wins_when_the_short_one_is_too_small():
    """From 0 (A), C localises at once with 0.2 robot areas (f_area = exp(-5 * 0.3)); B does not
    (the twin 5 has a B neighbour too), and D after it localises with 0.7, in the band."""
    g = AreaGraph(
        ["A", "B", "C", "D", "A", "B"],
        [0.1, 0.1, 0.1, 0.5, 0.1, 0.1],
        np.array([(0, 1), (0, 2), (1, 3), (4, 5)]),
    )
    (fewest,) = explore_paths(g, [0], band=C.band(), threads=1)
    assert fewest.walk == (0, 2) and score(2, fewest.area) == pytest.approx(math.exp(-1.5))
    best = explore_best_path(g, 0, C, incumbent=fewest)
    assert (best.walk, best.steps, best.area) == ((0, 1, 3), 3, pytest.approx(0.7))
    # a tighter step criterion makes the third step cost more than the small area
    strict = LostCriteria(t_theta=2, theta=0.1)
    assert explore_best_path(g, 0, strict).walk == (0, 2)


def test_a_state_below_t_w_does_not_dominate_one_with_more_area():
    """(0, 1) reaches area 1 with the hypotheses of (0, 2, 0, 1) and fewer visited areas, but
    its 0.15 robot areas are below t_w: its only completion (0, 1, 3) ends at 0.45, while
    (0, 2, 0, 1, 3) ends at 0.75, in the band."""
    g = AreaGraph(
        ["A", "X", "Y", "Z", "A", "X", "Y"],
        [0.1, 0.05, 0.3, 0.3, 0.1, 0.1, 0.1],
        np.array([(0, 1), (0, 2), (1, 3), (4, 5), (4, 6)]),
    )
    (fewest,) = explore_paths(g, [0], band=C.band(), threads=1)
    assert fewest.walk == (0, 1, 3) and score(3, fewest.area) == pytest.approx(math.exp(-0.25))
    best = explore_best_path(g, 0, C, incumbent=fewest)
    assert (best.walk, best.area) == ((0, 2, 0, 1, 3), pytest.approx(0.75))


def test_equal_scores_and_steps_take_the_smaller_area():
    g = AreaGraph(["A", "B", "C", "A"], [0.1, 1.1, 0.5, 0.1], np.array([(0, 1), (0, 2)]))
    best = explore_best_path(g, 0, C)
    assert (best.walk, best.area) == ((0, 2), pytest.approx(0.6))


def test_a_fewest_steps_walk_that_scores_1_can_still_lose_on_area():
    """a, b, a, e and a, c, a, e both score 1 in four steps (where-am-i); the second has 0.5
    robot areas, not 0.9. The batch search used to keep the first for scoring 1."""
    g = AreaGraph(
        [2, 0, 0, 2, 2], [0.1, 0.7, 0.3, 0.3, 0.1], np.array([(0, 1), (0, 2), (0, 4), (2, 3)])
    )
    (fewest,) = explore_paths(g, [0], "where-am-i", band=C.band(), threads=1)
    assert score(fewest.steps, fewest.area) == 1.0
    (best,) = explore_best_paths(g, [0], C, "where-am-i", threads=1)
    assert (best.steps, best.area) == (fewest.steps, pytest.approx(0.5)) and fewest.area > 0.5


def test_an_exhausted_search_keeps_the_walk_it_has():
    g = tie_graph()
    (fewest,) = explore_paths(g, [0], band=C.band(), threads=1)
    cut = explore_best_path(g, 0, C, max_states=1, incumbent=fewest)
    assert cut.exhausted and cut.walk == fewest.walk
    lost = explore_best_path(g, 0, C, max_states=1)
    assert lost.exhausted and lost.walk is None


def test_evaluate_maps_explore_best_scores_each_path_at_least_as_well():
    rng = np.random.default_rng(4)
    xy = np.cumsum(rng.normal(0, 0.03, (1500, 2)), axis=0)
    labels = np.repeat(rng.integers(0, 12, 150), 10)
    imap = build_inference_map(xy, labels)
    a = evaluate_maps([imap], C, mode="explore", seed=1, threads=1)
    b = evaluate_maps([imap], C, mode="explore-best", seed=1, threads=1)
    assert b.mode == "explore-best" and b.n_paths == a.n_paths
    assert [p.start_index for p in a.paths] == [p.start_index for p in b.paths]
    assert [p.localised for p in a.paths] == [p.localised for p in b.paths]
    assert np.all(np.asarray(b.scores) >= np.asarray(a.scores) - 1e-12)
    assert b.rmse < a.rmse
    many = explore_best_paths(imap.graph, [p.start_area for p in a.paths], C, threads=1)
    assert [(p.walk, p.steps) for p in many] == [(p.walk, p.steps) for p in b.paths]


def test_explore_best_needs_criteria_and_an_area_graph_takes_it():
    with pytest.raises(InputError, match="explore-best needs LostCriteria"):
        explore_best_paths(tie_graph(), [0], None)
    with pytest.raises(InputError, match="start area 10 is not in the map"):
        explore_best_path(tie_graph(), 10, C)
    with pytest.raises(InputError, match="search budget must be an integer"):
        explore_best_path(tie_graph(), 0, C, max_states=0)
    res = evaluate_graphs([tie_graph()], C, mode="explore-best", threads=1)
    assert res.mode == "explore-best"
    with pytest.raises(InputError, match="area graphs support 'explore' and 'explore-best'"):
        evaluate_graphs([tie_graph()], C, mode="recorded")


def test_the_cli_scores_an_area_graph_with_explore_best(tmp_path, capsys):
    areas = [
        {"id": str(i), "class": c, "size": s}
        for i, (c, s) in enumerate(
            zip(
                ["A", "B", "D", "C", "E", "A", "B", "C", "D", "C"],
                [1.0, 5.0, 0.1, 0.1, 0.1, 1.0, 1.0, 1.0, 1.0, 1.0],
                strict=True,
            )
        )
    ]
    edges = [[str(a), str(b)] for a, b in tie_graph().edges.tolist()]
    path = tmp_path / "map.json"
    path.write_text(json.dumps({"unit": "robot-area", "areas": areas, "edges": edges}))
    rmse = {}
    for mode in ("explore", "explore-best"):
        assert main(["evaluate-map", str(path), "--mode", mode, "--json", "--no-progress"]) == 0
        out = json.loads(capsys.readouterr().out)
        assert out["mode"] == mode
        rmse[mode] = out["rmse"]
    assert rmse["explore-best"] < rmse["explore"]
    assert main(["starmaze", "--mode", "explore-best"]) == 2


def test_the_benchmark_records_the_mode_and_fits_the_same_modules():
    from lostmetric.benchmark.config import Configuration, Method, Settings

    fewest, best = Settings(), Settings(mode="explore-best")
    config = Configuration(Method("hue", "kmeans"), 8, 0)
    assert best.to_dict()["mode"] == "explore-best"
    assert config.key("f", fewest) != config.key("f", best)
    assert config.fit_seed(fewest) == config.fit_seed(best)
