"""Localisation paths: the Starmaze, hand-built maps, properties, and the compiled search."""

import math
import sys
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from lostmetric.errors import InputError
from lostmetric.formats import starmaze_graph
from lostmetric.inference_map import AreaGraph, build_inference_map
from lostmetric.localisation import (
    _class_order,
    area_band,
    explore_path,
    explore_path_reference,
    explore_paths,
    localisation_paths,
)
from lostmetric.metric import LostCriteria, evaluate_graphs, evaluate_maps, f_lost

C = LostCriteria()


def test_starmaze_exactly():
    g = starmaze_graph(9)
    was = evaluate_graphs([g], C, "where-was-i")
    am = evaluate_graphs([g], C, "where-am-i")
    assert was.localised_fraction == pytest.approx(0.1)
    assert am.localised_fraction == pytest.approx(1.0)
    # where-was-i: the centre in 1 step (area 1, f=1); the nine arms never
    assert was.rmse == pytest.approx(math.sqrt(9 / 10))
    # where-am-i: centre in 1 step; each arm in 2 (arm then centre, area 2)
    arm = float(f_lost(2, 2.0, C))
    assert am.rmse == pytest.approx(math.sqrt(9 * (1 - arm) ** 2 / 10))
    assert [p.steps for p in am.paths] == [1] + [2] * 9
    assert all(p.walk == (i, 0) for i, p in enumerate(am.paths[1:], start=1))


@pytest.mark.parametrize("arms", [1, 2, 4, 9, 20])
def test_starmaze_any_arms(arms):
    g = starmaze_graph(arms)
    was = evaluate_graphs([g], C, "where-was-i")
    expected = 1.0 if arms == 1 else 1 / (arms + 1)
    assert was.localised_fraction == pytest.approx(expected)


def chain():
    # A1 - B - A2 - C, sizes 1, 2, 0.5, 1 (robot areas)
    return AreaGraph(["A", "B", "A", "C"], [1.0, 2.0, 0.5, 1.0], [[0, 1], [1, 2], [2, 3]])


def test_hand_built_where_was_i_explore():
    g = chain()
    paths = explore_paths(g, range(4), "where-was-i", band=area_band(C))
    # A1: its only way is B, where A2's walk can follow it into B: merged, never localised
    assert paths[0].walk is None
    assert paths[1].walk == (1,) and paths[1].area == 2.0
    # A2: via C (no other A has a C neighbour) in 2 steps; via B would merge
    assert paths[2].walk == (2, 3) and paths[2].steps == 2 and paths[2].area == 1.5
    assert paths[3].walk == (3,)


def test_hand_built_where_am_i_explore():
    g = chain()
    paths = explore_paths(g, range(4), "where-am-i", band=area_band(C))
    assert paths[0].walk == (0, 1) and paths[0].area == 3.0
    # A2: both B and C end in one area; C gives area 1.5 (f_area 1), B gives 2.5
    assert paths[2].walk == (2, 3)


def test_tie_break_prefers_the_ideal_area():
    # start X (class s) has two same-class twins; two neighbours of unique classes p, q
    g = AreaGraph(["s", "s", "p", "q"], [0.2, 0.2, 3.0, 1.0], [[0, 2], [0, 3]])
    p = explore_path(g, 0, "where-was-i", band=area_band(C))
    assert p.walk == (0, 3) and p.area == pytest.approx(1.2)
    # without the band, the smaller area wins too
    assert explore_path(g, 0, "where-was-i").walk == (0, 3)


def test_revisits_count_steps_but_not_area():
    # X(a) - Y(b) - Z(c) and a twin W(a) - V(b): only reaching Z's class tells them apart.
    g = AreaGraph(["a", "b", "c", "a", "b"], [1, 1, 1, 1, 1], [[0, 1], [1, 2], [3, 4]])
    p = explore_path(g, 0, "where-was-i", band=area_band(C))
    assert p.walk == (0, 1, 2) and p.steps == 3 and p.area == 3.0


def corridor_map(labels, spacing=0.05, per=10):
    seq = np.repeat(labels, per)
    xy = np.column_stack([np.arange(len(seq)) * spacing, np.zeros(len(seq))])
    return build_inference_map(xy, seq)


def test_recorded_mode_on_a_built_map():
    imap = corridor_map(["A", "B", "A", "C"])
    assert imap.n_areas == 4
    starts = [0, 10, 20, 30]
    was = localisation_paths(imap, starts, "where-was-i", "recorded")
    assert was[0].walk is None  # A1 then B: A2's walk follows into B
    assert was[1].walk == (1,)
    assert was[2].walk == (2, 3)
    assert was[3].walk == (3,)
    am = localisation_paths(imap, starts, "where-am-i", "recorded")
    assert am[0].walk == (0, 1) and am[2].walk == (2, 3)


def test_recorded_mode_lost_when_the_run_ends():
    imap = corridor_map(["A", "B", "A"])
    p = localisation_paths(imap, [25], "where-am-i", "recorded")[0]
    assert p.walk is None  # the run ends in A2, which is not unique
    p = localisation_paths(imap, [25], "where-am-i", "explore")[0]
    assert p.walk == (2, 1)  # exploring, it can turn back to B


def test_start_locations_are_a_seeded_ten_percent():
    rng = np.random.default_rng(0)
    xy = np.cumsum(rng.normal(0, 0.05, (500, 2)), axis=0)
    imap = build_inference_map(xy, rng.integers(0, 8, 500))
    a = evaluate_maps([imap, imap], seed=3)
    b = evaluate_maps([imap, imap], seed=3)
    assert a.n_paths == 100
    assert [p.start_index for p in a.paths] == [p.start_index for p in b.paths]
    assert a.rmse == b.rmse
    c = evaluate_maps([imap, imap], seed=4)
    assert [p.start_index for p in a.paths] != [p.start_index for p in c.paths]


def random_graph(seed, n, n_classes, degree=2.5):
    rng = np.random.default_rng(seed)
    m = int(degree * n / 2)
    edges = rng.integers(0, n, (m, 2))
    edges = np.concatenate([edges, np.column_stack([np.arange(n - 1), np.arange(1, n)])])
    return (rng.integers(0, n_classes, n), rng.uniform(0.05, 3.0, n), edges)


def same_paths(new, old):
    """Identical walks and scores where neither search exhausted; the new exhausts no more."""
    for f, r in zip(new, old, strict=True):
        assert not (f.exhausted and not r.exhausted)
        if f.exhausted or r.exhausted:
            continue
        assert (f.walk, f.steps) == (r.walk, r.steps)
        assert (f.area is None) == (r.area is None)
        if f.area is not None:
            assert f.area == pytest.approx(r.area, rel=1e-12)


@settings(max_examples=40, deadline=None)
@given(
    st.integers(0, 100_000),
    st.integers(3, 40),
    st.integers(1, 8),
    st.sampled_from(["where-was-i", "where-am-i"]),
    st.sampled_from([20, 75]),
)
def test_compiled_search_equals_its_reference(seed, n, k, question, max_steps):
    g = AreaGraph(*random_graph(seed, n, k))
    # the bounded search for every start, or after 50 plain states
    compiled_equals_reference(g, list(range(n)), question, max_steps, 2000, (0, 50))


def compiled_equals_reference(g, starts, question, max_steps, budget, quick_states):
    """The compiled search, plain and bounded, gives the reference's walks and exhausted starts."""
    band = area_band(C)
    ref = [explore_path_reference(g, s, question, max_steps, band, budget) for s in starts]
    plain = explore_paths(g, starts, question, max_steps, band, budget, bound=False)
    for f, r in zip(plain, ref, strict=True):
        assert f.exhausted == r.exhausted
    same_paths(plain, ref)
    for quick in quick_states:
        same_paths(explore_paths(g, starts, question, max_steps, band, budget, True, quick), ref)
        # refinement of a subset of the hypotheses for every start, deciding or giving up early,
        # its followers joining a few at a time (the default 8, 1) or all at once (0)
        for allowance, join in ((budget, 8), (budget, 1), (budget, 0), (20, 8)):
            new = explore_paths(
                g, starts, question, max_steps, band, budget, True, quick, allowance, 0, join
            )
            same_paths(new, ref)


@settings(max_examples=15, deadline=None)
@given(
    st.integers(0, 100_000),
    st.integers(150, 400),
    st.integers(2, 40),
    st.sampled_from(["where-was-i", "where-am-i"]),
)
def test_compiled_search_equals_its_reference_on_classes_of_many_words(seed, n, k, question):
    # half the areas in class 0 (2 to 4 words of bits), the rest in k small classes: hypothesis
    # sets of several 64-bit words, and small ones, kept as lists of positions
    classes, sizes, edges = random_graph(seed, n, k)
    rng = np.random.default_rng(seed)
    classes = np.where(rng.random(n) < 0.5, 0, classes + 1)
    g = AreaGraph(classes, sizes, edges)
    starts = rng.choice(np.flatnonzero(classes == 0), 12, replace=False).tolist()
    compiled_equals_reference(g, starts, question, 30, 300, (0,))


@settings(max_examples=15, deadline=None)
@given(st.integers(0, 100_000), st.integers(80, 300), st.integers(65, 200))
def test_compiled_search_equals_its_reference_with_over_64_classes(seed, n, k):
    # class masks of two to four 64-bit words (the one- and two-move tests, the free classes)
    g = AreaGraph(*random_graph(seed, n, k, degree=4))
    compiled_equals_reference(g, list(range(0, n, 3)), "where-was-i", 30, 500, (0,))


def test_followers_of_a_walk_by_hand():
    # a path A0 - B0 - C0 and A1 - B1 - D, A2 - B2: of class A, only A0 follows A-B-C
    from lostmetric import _explore_kernel as kernel

    classes = ["A", "A", "A", "B", "B", "B", "C", "D"]
    edges = [[0, 3], [3, 6], [1, 4], [4, 7], [2, 5]]
    g = AreaGraph(classes, [1.0] * 8, edges)
    codes = g.codes
    order, class_ptr = _class_order(g)
    graph = kernel.search_graph(*g.csr, codes, g.sizes, class_ptr, order)
    now, before = np.zeros(8, dtype=bool), np.zeros(8, dtype=bool)
    can = kernel.followers(np.array([0, 3, 6]), graph, now, before)
    assert can[:3].tolist() == [True, False, False]
    can = kernel.followers(np.array([1, 4]), graph, now, before)
    assert can[:3].tolist() == [True, True, True]
    can = kernel.followers(np.array([1, 4, 7]), graph, now, before)
    assert can[:3].tolist() == [False, True, False]


def test_a_small_hypothesis_set_of_a_large_class_keeps_its_first_area():
    # classes A and B of 70 areas (two words of bits). From A1 the robot sees B, C, D; the
    # only other walk A0 - B0 - C0 with those classes is told apart at D: 4 steps. B0 is the
    # first area of class B, alone in the hypotheses at B1 (kept as a list of positions).
    a, b = list(range(70)), list(range(70, 140))
    classes = ["A"] * 70 + ["B"] * 70 + ["C", "C", "D", "X"]
    c0, c1, d, x = 140, 141, 142, 143
    edges = [[a[0], b[0]], [a[1], b[1]], [b[0], c0], [b[1], c1], [c1, d]]
    edges += [[a[i], x] for i in range(2, 70)] + [[b[i], x] for i in range(2, 70)]
    g = AreaGraph(classes, [1.0] * len(classes), edges)
    for bound in (False, True):
        (p,) = explore_paths(
            g, [a[1]], "where-was-i", 75, area_band(C), bound=bound, quick_states=0
        )
        assert (p.walk, p.steps) == ((a[1], b[1], c1, d), 4)
    assert explore_path_reference(g, a[1], "where-was-i", 75, area_band(C)).steps == 4


@settings(max_examples=200, deadline=None)
@given(st.integers(1, 2**64 - 1))
def test_lowest_set_bit(word):
    from lostmetric import _explore_kernel as kernel

    assert kernel._lowest(np.uint64(word)) == (word & -word).bit_length() - 1


@settings(max_examples=200, deadline=None)
@given(
    st.lists(st.integers(-3, 3) | st.integers(-(2**62), 2**62), max_size=70),
    st.integers(0, 70),
    st.integers(0, 70),
)
def test_stable_order_is_numpys_stable_argsort(values, a, b):
    from lostmetric import _explore_kernel as kernel

    key = np.array(values, dtype=np.int64)
    lo, hi = sorted((min(a, key.size), min(b, key.size)))
    got = kernel._stable_order(key, lo, hi)
    assert np.array_equal(got, np.argsort(key[lo:hi], kind="stable"))


@settings(max_examples=100, deadline=None)
@given(st.lists(st.integers(0, 1000), max_size=20))
def test_widest_gap_of_offsets(gaps):
    from lostmetric import _explore_kernel as kernel

    ptr = np.concatenate([[0], np.cumsum(gaps)]).astype(np.int64)
    assert kernel._widest(ptr) == max(gaps, default=0)


def naive_pair_depths(g):
    """d(b, h) by the definition: the first k at which h can no longer follow every k-move walk
    of b (moving with it into the same class, or merging into it); 0 if never."""
    codes, adj = g.codes, g.adjacency
    rel = {(b, h) for b in range(g.n_areas) for h in range(g.n_areas) if h != b}
    rel = {(b, h) for b, h in rel if codes[b] == codes[h]}
    depth, k = {}, 1
    while True:
        keep = {
            (b, h)
            for b, h in rel
            if all(
                any(h2 == b2 or (codes[h2] == codes[b2] and (b2, h2) in rel) for h2 in adj[h])
                for b2 in adj[b]
            )
        }
        depth.update({pair: k for pair in rel - keep})
        if keep == rel:
            return depth | {pair: 0 for pair in rel}
        rel, k = keep, k + 1


def kernel_pair_depths(g):
    from lostmetric import _explore_kernel as kernel

    order, class_ptr = _class_order(g)
    pairs = kernel.pair_depths(*g.csr, g.codes, class_ptr, order)
    n = g.n_areas
    return {
        (b, h): int(kernel._depth(b, h, *pairs))
        for b in range(n)
        for h in range(n)
        if b != h and g.codes[b] == g.codes[h]
    }


def test_pair_depths_by_hand():
    # X(a) - Y(b) - Z(c) and W(a) - V(b): X shakes W off in 2 moves (to Z); W never shakes X
    g = AreaGraph(["a", "b", "c", "a", "b"], [1, 1, 1, 1, 1], [[0, 1], [1, 2], [3, 4]])
    assert kernel_pair_depths(g) == {(0, 3): 2, (3, 0): 0, (4, 1): 0, (1, 4): 1}
    assert naive_pair_depths(g) == kernel_pair_depths(g)
    # the Starmaze arms follow each other for ever: where-was-i is lost there without a search
    arms = starmaze_graph(4)
    assert set(kernel_pair_depths(arms).values()) == {0}


@settings(max_examples=60, deadline=None)
@given(st.integers(0, 100_000), st.integers(2, 30), st.integers(1, 5))
def test_pair_depths_match_their_definition(seed, n, k):
    g = AreaGraph(*random_graph(seed, n, k, degree=1.5))
    assert kernel_pair_depths(g) == naive_pair_depths(g)


@settings(max_examples=20, deadline=None)
@given(st.integers(0, 100_000), st.integers(100, 220), st.integers(65, 80))
def test_pair_depths_match_their_definition_with_over_64_classes(seed, n, k):
    # class masks of two words; the candidates of a pair are the bits of its keys, ANDed
    g = AreaGraph(*random_graph(seed, n, k, degree=3.0))
    assert kernel_pair_depths(g) == naive_pair_depths(g)


@settings(max_examples=25, deadline=None)
@given(
    st.integers(0, 100_000),
    st.integers(20, 120),
    st.integers(1, 4),
    st.sampled_from(["where-was-i", "where-am-i"]),
)
def test_indexed_dominance_and_the_memo_never_change_a_search(seed, n, k, question):
    """The dominance test reads indexed states smallest first, then the chain: the same states
    are expanded, with the same walks, as when every earlier state is read in insertion order
    (``REINDEX_STATES`` too large to index; with 1, every layer starts with an index). A memo
    carried from search to search under growing step limits, as ``explore_bounded`` carries it,
    changes nothing either."""
    from lostmetric import _explore_kernel as kernel

    def fields(out):
        return (*out[:3], out[3].tolist(), *out[4:6])

    g = AreaGraph(*random_graph(seed, n, k, degree=3.0))
    order, class_ptr = _class_order(g)
    graph = kernel.search_graph(*g.csr, g.codes, g.sizes, class_ptr, order)
    q = kernel.WHERE_WAS_I if question == "where-was-i" else kernel.WHERE_AM_I
    bounds = [(False, kernel.no_pairs()[1])]
    if q == kernel.WHERE_WAS_I:
        pairs = kernel.pair_depths(*g.csr, g.codes, class_ptr, order)
        bounds.append((True, kernel.bound_arrays(pairs, graph)))
    band = area_band(C).as_array()
    scratch = kernel.search_scratch(graph, (class_ptr.shape[0] - 1) ** 2)
    bits, lst = np.zeros_like(scratch[4][0]), np.empty_like(scratch[5][0])
    shared = kernel.new_memo((bits, lst, 0), 1)
    for start in range(0, n, max(1, n // 6)):
        h0 = (bits, lst, kernel.start_hypotheses(start, q, graph, bits, lst))
        nw = graph[7][graph[2][start]]
        for use_bound, bound in bounds:
            shared = kernel.reset_memo(shared, h0, nw)
            for limit in (4, 12):
                args = (start, h0, q, limit, 3000, band, True, graph, bound, use_bound, scratch)
                found = {}
                for every in (1, 10**9):
                    kernel.REINDEX_STATES = every
                    try:
                        found[every] = fields(
                            kernel.explore_one.py_func(*args, kernel.new_memo(h0, nw))
                        )
                    finally:
                        kernel.REINDEX_STATES = 32
                compiled = fields(kernel.explore_one(*args, kernel.new_memo(h0, nw)))
                *again, shared = kernel.explore_one(*args, shared)
                assert found[1] == found[10**9] == compiled == fields(again)


@settings(max_examples=40, deadline=None)
@given(
    st.integers(0, 100_000),
    st.integers(2, 30),
    st.integers(1, 6),
    st.sampled_from(["where-was-i", "where-am-i"]),
)
def test_renaming_classes_never_changes_a_score(seed, n, k, question):
    classes, sizes, edges = random_graph(seed, n, k)
    perm = np.random.default_rng(seed + 1).permutation(k)
    renamed = [f"class-{perm[c]}" for c in classes]
    a = evaluate_graphs([AreaGraph(classes, sizes, edges)], C, question)
    b = evaluate_graphs([AreaGraph(renamed, sizes, edges)], C, question)
    np.testing.assert_array_equal(a.scores, b.scores)


@settings(max_examples=30, deadline=None)
@given(st.integers(0, 100_000), st.integers(1, 40))
def test_distinct_classes_localise_every_start_in_one_step(seed, n):
    _, sizes, edges = random_graph(seed, n, 1)
    for question in ("where-was-i", "where-am-i"):
        r = evaluate_graphs([AreaGraph(list(range(n)), sizes, edges)], C, question)
        assert r.localised_fraction == 1.0
        assert np.all(r.steps == 1)


@settings(max_examples=60, deadline=None)
@given(st.integers(0, 100_000), st.integers(2, 25), st.integers(2, 6), st.data())
def test_merging_two_classes_never_raises_where_was_i_localisation(seed, n, k, data):
    classes, sizes, edges = random_graph(seed, n, k)
    a = data.draw(st.integers(0, k - 1))
    b = data.draw(st.integers(0, k - 1))
    merged = np.where(classes == b, a, classes)
    before = evaluate_graphs([AreaGraph(classes, sizes, edges)], C, "where-was-i")
    after = evaluate_graphs([AreaGraph(merged, sizes, edges)], C, "where-was-i")
    assert after.localised_fraction <= before.localised_fraction
    # per start, too: a localised start after merging was localised before, no sooner
    for p, q in zip(before.paths, after.paths, strict=True):
        if q.walk is not None:
            assert p.walk is not None and p.steps <= q.steps


@pytest.mark.parametrize("budget", [0, -1, False, 1.5, "20", None, 2**62 + 1])
def test_a_bad_search_budget_is_refused(budget):
    g = starmaze_graph(3)
    with pytest.raises(InputError, match="search budget"):
        explore_paths(g, [0], max_states=budget)


@settings(max_examples=30, deadline=None)
@given(
    st.integers(0, 100_000),
    st.integers(3, 60),
    st.integers(1, 5),
    st.sampled_from(["where-was-i", "where-am-i"]),
    st.integers(1, 400),
    st.integers(1, 400),
)
def test_a_larger_budget_keeps_every_walk_and_exhausts_no_more(seed, n, k, question, b1, b2):
    # exhausted starts are the only ones a budget changes, and more states decide more of them
    g = AreaGraph(*random_graph(seed, n, k, 3.0))
    small, large = sorted((b1, b2))
    band = area_band(C)
    few = explore_paths(g, range(n), question, 40, band, small, quick_states=0)
    many = explore_paths(g, range(n), question, 40, band, np.int64(large), quick_states=0)
    same_paths(many, few)
    for a, b in zip(few, many, strict=True):
        if not a.exhausted:
            assert (a.walk, a.exhausted) == (b.walk, b.exhausted)
    r1, r2 = (evaluate_graphs([g], C, question, max_states=b) for b in (small, large))
    assert r1.exhausted == sum(p.exhausted for p in r1.paths) >= r2.exhausted
    assert r1.rmse >= r2.rmse - 1e-12
    assert (r1.summary()["max_states"], r2.max_states) == (small, large)


def test_search_budget_marks_exhausted_starts():
    rng = np.random.default_rng(0)
    xy = np.cumsum(rng.normal(0, 0.05, (3000, 2)), axis=0)
    imap = build_inference_map(xy, rng.integers(0, 3, 3000))
    for question, bound in [("where-was-i", False), ("where-am-i", True)]:
        paths = explore_paths(imap.graph, range(20), question, 75, None, 5, bound)
        assert any(p.exhausted for p in paths)
        assert all(p.walk is None for p in paths if p.exhausted)


def test_the_evaluations_pass_the_budget_on_and_count_what_it_exhausts():
    from lostmetric.demo import demo_path, evaluate_demo

    _, xy, _, labels = demo_path()
    imap = build_inference_map(xy, labels)
    starts = np.arange(0, imap.n_locations, 7)
    tight = [p.exhausted for p in localisation_paths(imap, starts, max_states=5)]
    assert tight == [
        p.exhausted for p in explore_paths(imap.graph, imap.location_area[starts], max_states=5)
    ]
    assert any(tight)
    few = evaluate_maps([imap], C, max_states=5)
    full = evaluate_maps([imap], C)
    assert few.exhausted > 0 == full.exhausted
    assert few.rmse > full.rmse
    assert (few.max_states, full.max_states) == (5, 20_000)
    assert evaluate_demo(xy, labels, C, max_states=5).exhausted == few.exhausted
    recorded = evaluate_maps([imap], C, mode="recorded", max_states=5)
    assert recorded.max_states is None and recorded.exhausted == 0


sys.path.insert(0, str(Path(__file__).parents[1] / "benchmarks"))


@pytest.mark.parametrize("n, sigma", [(6000, 0.0), (6000, 0.3)])
def test_bound_keeps_the_walks_on_the_scaling_recipe(n, sigma):
    # the recipe at a small size: with and without the bound, and against the reference
    from bench_localisation import recipe

    imap = build_inference_map(*recipe(n, sigma))
    rng = np.random.default_rng(0)
    starts = np.unique(imap.location_area[rng.choice(n, 120, replace=False)]).tolist()
    band, limit = area_band(C), C.max_steps()
    new = explore_paths(imap.graph, starts, "where-was-i", limit, band, quick_states=0)
    old = explore_paths(imap.graph, starts, "where-was-i", limit, band, bound=False)
    same_paths(new, old)
    same_paths(explore_paths(imap.graph, starts, "where-was-i", limit, band), old)
    refined = explore_paths(
        imap.graph, starts, "where-was-i", limit, band, quick_states=0, refine_depth=0
    )
    same_paths(refined, old)
    assert sum(p.walk is not None for p in new) > 20
    for i in range(0, len(starts), 12):
        ref = explore_path_reference(imap.graph, starts[i], "where-was-i", limit, band)
        same_paths([new[i]], [ref])


def path_fields(paths):
    return [(p.start_area, p.walk, p.steps, p.area, p.exhausted) for p in paths]


@settings(max_examples=30, deadline=None)
@given(
    st.integers(0, 100_000),
    st.integers(3, 80),
    st.integers(1, 6),
    st.sampled_from([0, 3, 50]),
    st.sampled_from([2, 3, 5]),
)
def test_threads_never_change_the_paths(seed, n, k, quick, threads):
    # quick 0 sends every start to the threads, 3 and 50 some: those are searched first in order
    g = AreaGraph(*random_graph(seed, n, k))
    starts = [int(s) for s in np.random.default_rng(seed).integers(0, n, 2 * n)]
    band = area_band(C)
    one = explore_paths(g, starts, "where-was-i", 75, band, 2000, True, quick, threads=1)
    many = explore_paths(g, starts, "where-was-i", 75, band, 2000, True, quick, threads=threads)
    assert path_fields(many) == path_fields(one)
    plain = explore_paths(g, starts, "where-was-i", 75, band, 2000, False, threads=1)
    same_paths(one, plain)
    # searches without the bound go to the threads whole
    many = explore_paths(g, starts, "where-was-i", 75, band, 2000, False, threads=threads)
    assert path_fields(many) == path_fields(plain)
    am_i = [explore_paths(g, starts, "where-am-i", 75, band, 2000, threads=t) for t in (1, threads)]
    assert path_fields(am_i[1]) == path_fields(am_i[0])
    assert explore_paths(g, [], threads=threads) == []


@settings(max_examples=30, deadline=None)
@given(
    st.integers(0, 100_000),
    st.integers(2, 120),
    st.integers(1, 5),
    st.integers(2, 4),
    st.sampled_from([1, 4096]),
)
def test_pair_depths_and_bound_in_threads_equal_the_serial_ones(seed, n, k, threads, wave):
    """``wave`` 1 runs every round of the pair depths in threads, 4096 (``SERIAL_WAVE``) only
    the large ones: the small maps here have none."""
    from lostmetric import _explore_kernel as kernel
    from lostmetric import localisation
    from lostmetric.localisation import _bound_arrays, _pair_depths

    def flat(parts):
        return [a for p in parts for a in (flat(p) if isinstance(p, tuple) else [p])]

    g = AreaGraph(*random_graph(seed, n, k, degree=1.5))
    order, class_ptr = _class_order(g)
    args = (*g.csr, g.codes, class_ptr, order)
    pairs = kernel.pair_depths(*args)
    search = kernel.search_graph(*g.csr, g.codes, g.sizes, class_ptr, order)
    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(localisation, "SERIAL_WAVE", wave)
        threaded = _pair_depths(*args, threads)
    for a, b in zip(flat(threaded), flat(pairs), strict=True):
        np.testing.assert_array_equal(a, b)
    serial = kernel.bound_arrays(pairs, search)
    for a, b in zip(flat(_bound_arrays(pairs, search, threads)), flat(serial), strict=True):
        np.testing.assert_array_equal(a, b)


@pytest.mark.parametrize("sigma", [0.0, 0.3])
def test_pair_rounds_in_threads_give_the_serial_depths_on_the_recipe(monkeypatch, sigma):
    """Every round of the pair depths in threads (``SERIAL_WAVE`` 1) on maps whose depths need
    many rounds gives the serial phase's depths exactly."""
    from bench_localisation import recipe
    from lostmetric import _explore_kernel as kernel
    from lostmetric import localisation
    from lostmetric.localisation import _pair_depths

    g = build_inference_map(*recipe(6000, sigma)).graph
    order, class_ptr = _class_order(g)
    args = (*g.csr, g.codes, class_ptr, order)
    serial = kernel.pair_depths(*args)
    assert serial[3].max() >= 6 and (serial[3] > 3).sum() > 100
    monkeypatch.setattr(localisation, "SERIAL_WAVE", 1)
    for a, b in zip(_pair_depths(*args, 2), serial, strict=True):
        np.testing.assert_array_equal(a, b)


def test_threads_on_the_scaling_recipe_and_their_check():
    from bench_localisation import recipe

    imap = build_inference_map(*recipe(6000, 0.3))
    starts = np.unique(imap.location_area[::40]).tolist()
    band, limit = area_band(C), C.max_steps()
    one = explore_paths(imap.graph, starts, "where-was-i", limit, band, quick_states=0, threads=1)
    two = explore_paths(imap.graph, starts, "where-was-i", limit, band, quick_states=0, threads=2)
    assert path_fields(two) == path_fields(one)
    assert sum(p.walk is not None for p in one) > 20
    for bad in (0, -1, 2.5, "2", True):
        with pytest.raises(InputError, match="threads must be an integer >= 1"):
            explore_paths(imap.graph, starts[:1], threads=bad)


@pytest.mark.parametrize("threads, quick", [(1, 200), (2, 200), (2, 0), (1, 10**9)])
def test_progress_counts_every_start_once_and_changes_nothing(threads, quick):
    """``progress`` adds up to the starts given (repeats counted), with the plain searches first
    (``quick``: the default, none, or all of them) and the rest in chunks; the paths are those
    of a search without it."""
    import threading

    from bench_localisation import recipe

    imap = build_inference_map(*recipe(6000, 0.3))
    starts = imap.location_area[::25].tolist()
    starts += starts[::3]
    assert len(set(starts)) < len(starts)
    band, limit = area_band(C), C.max_steps()
    seen: list[int] = []
    lock = threading.Lock()

    def advance(n):
        with lock:
            seen.append(n)

    run = dict(quick_states=quick, threads=threads)
    got = explore_paths(imap.graph, starts, "where-was-i", limit, band, progress=advance, **run)
    plain = explore_paths(imap.graph, starts, "where-was-i", limit, band, **run)
    assert path_fields(got) == path_fields(plain)
    assert sum(seen) == len(starts) and min(seen) > 0
    assert len(seen) >= 32


def test_evaluate_maps_progress_adds_up_to_its_start_count():
    from bench_localisation import recipe
    from lostmetric.metric import start_count

    maps = [build_inference_map(*recipe(n, 0.3)) for n in (2000, 3001)]
    seen: list[int] = []
    for mode in ("explore", "recorded"):
        seen.clear()
        result = evaluate_maps(maps, C, mode=mode, start_fraction=0.07, progress=seen.append)
        total = sum(start_count(m.n_locations, 0.07) for m in maps)
        assert sum(seen) == total == result.n_paths


@pytest.mark.parametrize("join", [-1, 2.0, True, "8"])
def test_refine_join_must_be_a_count(join):
    g = chain()
    with pytest.raises(InputError, match="refine_join"):
        explore_paths(g, [0], refine_join=join)


@pytest.mark.parametrize("join", [8, 3, 0])
def test_refinement_joins_the_deepest_followers_a_few_at_a_time(monkeypatch, join):
    """Each round of ``explore_refined`` adds to its subset at most ``join`` followers of the
    round's walk, twice as many each round after, the deepest first (0: all); it decides as the
    compiled search does. On the clean recipe map some walks have many followers, so a cap acts.
    """
    from bench_localisation import recipe
    from lostmetric import _explore_kernel as kernel

    imap = build_inference_map(*recipe(6000, 0.0))
    g = imap.graph
    order, class_ptr = _class_order(g)
    graph = kernel.search_graph(*g.csr, g.codes, g.sizes, class_ptr, order)
    pairs = kernel.pair_depths(*g.csr, g.codes, class_ptr, order)
    bound = kernel.bound_arrays(pairs, graph)
    band = area_band(C).as_array()
    scratch = kernel.search_scratch(graph, (class_ptr.shape[0] - 1) ** 2)
    bits, lst = np.zeros_like(scratch[4][0]), np.empty_like(scratch[5][0])
    now = np.empty(bits.shape[0] * 64, dtype=np.bool_)
    before = np.empty_like(now)
    compiled_bounded = kernel.explore_bounded
    rounds = []

    def recording(start, h0, *args):
        out = compiled_bounded(start, h0, *args)
        rounds.append((set(h0[1][: h0[2]].tolist()), out[0], out[3].copy()))
        return out

    capped = 0
    for start in np.unique(imap.location_area[::40]).tolist():
        c = g.codes[start]
        h0 = (bits, lst, kernel.start_hypotheses(start, kernel.WHERE_WAS_I, graph, bits, lst))
        largest = kernel._largest_depth(start, h0, graph, pairs)
        if largest[0] < 9:
            continue
        nw = graph[7][c]
        args = (start, h0, largest, C.max_steps(), 20_000, band, True, graph, bound, pairs)
        rest = (scratch, 20_000, 9, join)
        compiled = kernel.explore_refined(*args, *rest, kernel.new_memo(h0, nw))
        rounds.clear()
        monkeypatch.setattr(kernel, "explore_bounded", recording)
        twin = kernel.explore_refined.py_func(*args, *rest, kernel.new_memo(h0, nw))
        monkeypatch.setattr(kernel, "explore_bounded", compiled_bounded)
        assert (*twin[:4], twin[4].tolist(), twin[5]) == (
            *compiled[:4],
            compiled[4].tolist(),
            compiled[5],
        )
        hypotheses = set(lst[: h0[2]].tolist())
        for i in range(len(rounds) - 1):
            k_set, status, walk = rounds[i]
            assert status == 1
            can = kernel.followers(walk, graph, now, before)
            candidates = {p for p in hypotheses - k_set if can[p]}
            joined = rounds[i + 1][0] - k_set
            assert rounds[i + 1][0] >= k_set
            assert joined <= candidates
            assert len(joined) == (min(len(candidates), join * 2**i) if join else len(candidates))
            capped += len(joined) < len(candidates)

            if joined != candidates:
                depth = {
                    p: int(kernel._depth(start, order[class_ptr[c] + p], *pairs))
                    for p in candidates
                }
                assert min(depth[p] for p in joined) >= max(depth[p] for p in candidates - joined)
    assert (capped > 0) == (join > 0)


# Boundary cases a mutation audit (session 20) found untested.
@pytest.mark.parametrize("flip", [False, True])
def test_equally_scored_walks_report_the_smaller_area(flip):
    """Start 0 (class a) has a twin 3 whose only neighbour has class d, so stepping to b or to
    c localises it in 2 steps. Both areas, 0.7 and 1.0, lie in [t_w, t_lambda] = [0.5, 1.5]
    (f_area = 1), so f_lost ties and the smaller area decides, in either neighbour order."""
    edges = [[0, 2], [0, 1], [3, 4]] if flip else [[0, 1], [0, 2], [3, 4]]
    g = AreaGraph(["a", "b", "c", "a", "d"], [0.2, 0.5, 0.8, 0.2, 1.0], edges)
    band = area_band(C)
    for p in (explore_path(g, 0, band=band), explore_path_reference(g, 0, band=band)):
        assert p.walk == (0, 1) and p.steps == 2 and p.area == pytest.approx(0.7)


def test_a_step_limit_below_one_step_localises_nothing():
    g = AreaGraph(["u", "a", "a"], [1.0, 1.0, 1.0], [[0, 1]])  # area 0 is unique at once
    assert explore_path_reference(g, 0, max_steps=1).walk == (0,)
    assert explore_path_reference(g, 0, max_steps=0).walk is None


def test_recorded_paths_stop_at_the_step_limit():
    imap = corridor_map(["A", "B", "A", "C"])
    assert localisation_paths(imap, [20], "where-was-i", "recorded")[0].walk == (2, 3)
    assert localisation_paths(imap, [20], "where-was-i", "recorded", 2)[0].walk == (2, 3)
    assert localisation_paths(imap, [20], "where-was-i", "recorded", 1)[0].walk is None


def test_a_recorded_walk_that_turns_back_counts_each_area_once():
    """Two A-B pairs, one with a C beside its A: the recording A, B, back to A, then C tells
    them apart in 4 steps, and its area counts A once (2 + 1 + 0.5, not 2 + 1 + 2 + 0.5)."""
    from lostmetric.localisation import recorded_path

    g = AreaGraph(["A", "B", "A", "B", "C"], [2.0, 1.0, 2.0, 1.0, 0.5], [[0, 1], [2, 3], [0, 4]])
    p = recorded_path(g, [0, 1, 1, 0, 4], "where-am-i")
    assert p.walk == (0, 1, 0, 4) and p.steps == 4 and p.area == pytest.approx(3.5)


def test_starts_one_past_the_end_are_refused():
    g = chain()
    with pytest.raises(InputError, match="start area 4 is not in the map"):
        explore_paths(g, [4])
    imap = corridor_map(["A", "B"])
    with pytest.raises(InputError, match="outside the path"):
        localisation_paths(imap, [imap.n_locations])


def test_a_budget_of_exactly_the_states_expanded_is_enough():
    """X(a) - Y(b) - Z(c) with a twin W(a) - V(b): the search expands X's state, then Y's, and
    sees Z tell them apart. Two states are 'no more than' a budget of 2: it localises; a budget
    of 1 runs out (the budget counts states expanded, docs/core.md)."""
    g = AreaGraph(["a", "b", "c", "a", "b"], [1, 1, 1, 1, 1], [[0, 1], [1, 2], [3, 4]])
    for search in (explore_path_reference, lambda *a, **k: explore_path(*a, bound=False, **k)):
        assert search(g, 0, max_states=2).walk == (0, 1, 2)
        out = search(g, 0, max_states=1)
        assert out.walk is None and out.exhausted
