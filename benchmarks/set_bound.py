"""What a bound on hypothesis sets would prune in a hard start's answering limit, and its cost.

Run: .venv/bin/python benchmarks/set_bound.py [--map 256000:0.3] [--starts 168237,38317,124019]
[--budget 64] [--modes plain,oracle,refine]

For each start (an area of ``bench_localisation.recipe_map``'s map that localises; where-was-i,
default criteria), this times the compiled search of the start alone, then runs, at the start's
fewest steps ``L``, a plain-Python breadth-first model of one step limit of ``explore_one``:
successor sets by neighbour class, a state dropped when the robot's area is among its hypotheses
(a merge), when the pair bound rules it out, or when an earlier state at its area has a subset of
its hypotheses. With three moves left or fewer a state is kept only if the compiled search from it
localises within them (the kernel's exact tests). The modes differ in the states with four or
more moves left:

- ``plain``: nothing more, so the model's states should match the kernel's answering limit
  (``bound_gap.py --trace``);
- ``oracle``: kept only if the compiled search from the state localises within the moves left
  (a perfect bound on the set, computed by search);
- ``exactN`` (``exact4``, ``exact5``, ...): kept only if the compiled search from it localises
  within the moves left when at most ``N`` are left (an exact test of ``N`` moves);
- ``refine``: dropped when a subset ``K`` of its hypotheses provably cannot be told apart within
  the moves left, ``K`` grown from the deepest hypothesis by the followers of each walk found, as
  ``explore_refined`` grows it, with at most ``--budget`` states of searches per state.

Prints the states per layer, the tests and the states and seconds spent in compiled calls for
them. The model is Python, so only the compiled calls' seconds compare with the search's time.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from bench_localisation import recipe_map, span_settings
from lostmetric import _explore_kernel as k
from lostmetric.localisation import _bound_arrays, _pair_depths


class Model:
    """One map's arrays and the compiled calls the model makes, with their cost counted."""

    def __init__(self, spec: str, budget: int):
        self.imap, _, self.graph, order, self.class_ptr = recipe_map(spec)
        indptr, indices = self.imap.graph.csr
        self.codes = self.imap.graph.codes
        self.pairs = _pair_depths(indptr, indices, self.codes, self.class_ptr, order, 2)
        self.bound = _bound_arrays(self.pairs, self.graph, 2)
        self.scratch = k.search_scratch(self.graph, (self.class_ptr.shape[0] - 1) ** 2)
        self.settings = span_settings()
        self.neighbours = [indices[indptr[a] : indptr[a + 1]] for a in range(self.codes.size)]
        widest = int(np.diff(self.class_ptr).max())
        self.bits = np.zeros((widest + 63) // 64, np.uint64)
        self.lst = np.empty(widest, np.int64)
        self.now, self.before = np.empty(widest, np.bool_), np.empty(widest, np.bool_)
        self.memo = k.new_memo((self.bits, self.lst, np.int64(0)), np.int64(1), np.bool_(True))
        self.budget = budget
        self.reset()

    def reset(self) -> None:
        self.tests, self.states, self.seconds = 0, 0, 0.0

    def depth(self, a: int, h: int) -> int:
        return k._depth(a, h, *self.pairs)

    def search(self, a: int, hypotheses, moves: int, cap: int) -> tuple[int, np.ndarray]:
        """The compiled search from ``a`` within ``moves`` moves: (status, walk)."""
        local = self.graph[6]
        positions = np.sort(np.fromiter((local[h] for h in hypotheses), np.int64))
        self.bits[:] = 0
        for q in positions:
            self.bits[q >> 6] |= np.uint64(1) << np.uint64(q & 63)
        self.lst[: positions.size] = positions
        h0 = (self.bits, self.lst, np.int64(positions.size))
        _, _, max_states, band, use_band = self.settings[:5]
        t = time.perf_counter()
        self.memo = k.reset_memo(self.memo, h0, self.graph[7][self.codes[a]])
        out = k.explore_one(
            a, h0, np.int64(k.WHERE_WAS_I), moves + 1, min(cap, max_states), band, use_band,
            self.graph, self.bound, np.bool_(True), self.scratch, self.memo,
        )  # fmt: skip
        self.seconds += time.perf_counter() - t
        self.memo = out[6]
        self.states += int(out[4])
        return int(out[0]), out[3]

    def can_localise(self, a: int, hypotheses, moves: int) -> bool:
        self.tests += 1
        return self.search(a, hypotheses, moves, 1 << 40)[0] == 1

    def subset_rules_out(self, a: int, hypotheses, moves: int) -> bool:
        """Whether a subset of ``hypotheses``, grown by followers, cannot be told apart within
        ``moves`` moves, within ``budget`` states of searches."""
        self.tests += 1
        depth = {h: self.depth(a, h) for h in hypotheses}
        subset = [max(hypotheses, key=lambda h: (depth[h], -h))]
        spent, most, local = 0, 8, self.graph[6]
        while spent < self.budget:
            before = self.states
            status, walk = self.search(a, subset, moves, self.budget - spent)
            spent += self.states - before
            if status <= 0:
                return status == 0
            t = time.perf_counter()
            can = k.followers(walk, self.graph, self.now, self.before)
            self.seconds += time.perf_counter() - t
            joining = sorted(
                (h for h in hypotheses if can[local[h]] and h not in subset),
                key=lambda h: (-depth[h], h),
            )
            if not joining:
                return False
            subset += joining[:most]
            most *= 2
        return False

    def answering_limit(self, start: int, steps: int, mode: str) -> list[int]:
        """The states per layer of the model's search of ``start`` at ``steps`` steps."""
        c = self.codes[start]
        members = self.graph[5][self.class_ptr[c] : self.class_ptr[c + 1]]
        layer = [(start, frozenset(int(h) for h in members if h != start))]
        earlier: dict[int, list[frozenset]] = {start: [layer[0][1]]}
        counts = [1]
        exact = int(mode[5:]) if mode.startswith("exact") else 3
        for x in range(1, steps):
            following = []
            for a, hypotheses in layer:
                by_class: dict[int, frozenset] = {}
                for b in map(int, self.neighbours[a]):
                    cb = int(self.codes[b])
                    if cb not in by_class:
                        by_class[cb] = frozenset(
                            int(h2)
                            for h in hypotheses
                            for h2 in self.neighbours[h]
                            if self.codes[h2] == cb
                        )
                    after = by_class[cb]
                    left = steps - (x + 1)
                    if not after or b in after or left == 0:
                        continue
                    if any(d == 0 or d > left for d in (self.depth(b, h) for h in after)):
                        continue
                    if any(old <= after for old in earlier.get(b, [])):
                        continue
                    if left <= exact or mode == "oracle":
                        if not self.can_localise(b, after, left):
                            continue
                    elif mode == "refine" and self.subset_rules_out(b, after, left):
                        continue
                    earlier.setdefault(b, []).append(after)
                    following.append((b, after))
            layer = following
            counts.append(len(layer))
            if not layer:
                break
        return counts


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--map", default="256000:0.3")
    ap.add_argument("--starts", default="168237,38317,124019")
    ap.add_argument("--budget", type=int, default=64)
    ap.add_argument("--modes", default="plain,oracle,refine")
    args = ap.parse_args()
    model = Model(args.map, args.budget)
    for start in map(int, args.starts.split(",")):
        one = np.array([start], dtype=np.int64)
        k.explore_span(
            one, model.graph, *model.settings, model.pairs, model.bound, model.scratch, True
        )
        t = time.perf_counter()
        out = k.explore_span(
            one, model.graph, *model.settings, model.pairs, model.bound, model.scratch, True
        )
        seconds = time.perf_counter() - t
        if out[1][0] != 1:
            print(f"start {start} does not localise")
            continue
        steps = int(out[2][0])
        print(f"start {start}: {steps} steps, its search {seconds * 1e3:.0f} ms")
        for mode in args.modes.split(","):
            model.reset()
            counts = model.answering_limit(start, steps, mode)
            print(
                f"  {mode:6s}: {sum(counts[:-1]):6d} states expanded, per layer {counts}; "
                f"{model.tests} tests, {model.states} states and "
                f"{model.seconds * 1e3:.0f} ms in compiled searches for them"
            )


if __name__ == "__main__":
    main()
