"""Compiled breadth-first localisation search (numba), the fast twin of
``lostmetric.localisation.explore_path_reference``.

A hypothesis set holds areas of one class (the robot's current one): it is kept as bits of
their positions among that class's areas, 64 to a word, in one growing pool, so a subset test
costs the class's size / 64 words and a step the hypotheses' neighbours. A state's visited areas
are those on its chain of parents.

A new state is dropped when an earlier state at its area has a subset of its hypotheses; when
that state has the same set and is in the same layer, it takes the better of the two paths. The
earlier states are indexed by area and hypothesis count from time to time (``REINDEX_STATES``);
the states added since are chained per area in insertion order. The indexed states, all from
earlier layers, are read first, smallest sets first, then the chain in order. That gives the
same answer as reading all in insertion order: a state is never preceded by a proper subset of
its set (that would have dropped it), so the first subset in insertion order is the equal set
whenever one exists, and when an indexed state is a subset, the first one is an indexed state
from an earlier layer.

Calls between the compiled functions pass typed values (``np.int64(0)``, ``np.bool_(True)``),
not literal constants, so that each function is compiled once rather than once per literal.
Arrays are copied by loops, not into slices (numba compiles an error routine for each slice
copy), and ``explore_bounded`` and ``explore_refined`` are inlined into their caller, so that
``explore_one``'s code is not optimised once per caller. A cold process compiled for 67 s
before the typed values, 41 s before the rest, and 27 s now (``benchmarks/bench_compile.py``;
``docs/core.md``).
"""

from __future__ import annotations

import numba
import numpy as np

from lostmetric.criteria import area_score

WHERE_WAS_I = 0
WHERE_AM_I = 1

_area_score = numba.njit(cache=True)(area_score)
"""``lostmetric.criteria.area_score`` (equation 2), compiled. numba's cache does not see edits of
another file: after changing ``area_score``, delete ``__pycache__`` (``tests/test_criteria.py``
fails on a stale one)."""


@numba.njit(cache=True)
def _score(y, band, use_band):
    if not use_band:
        return -y
    return _area_score(y, band[0], band[1], band[2], band[3])


@numba.njit(cache=True)
def _visited(parent, area, s, b):
    while s >= 0:
        if area[s] == b:
            return True
        s = parent[s]
    return False


@numba.njit(cache=True)
def _offer(s, b, parent, area, ys, sizes, band, use_band, best):
    """``best`` (state, area, area so far, score) after a localising move from state ``s`` to
    ``b``: the higher area score wins, then the smaller area, then the first found."""
    best_s, best_b, best_y, best_score = best
    y2 = ys[s] if _visited(parent, area, s, b) else ys[s] + sizes[b]
    sc = _score(y2, band, use_band)
    if best_s < 0 or sc > best_score or (sc == best_score and y2 < best_y):
        return s, b, y2, sc
    return best


@numba.njit(cache=True)
def _grow(arr, size, fill):
    out = np.full(size, fill, dtype=arr.dtype)
    for i in range(arr.shape[0]):
        out[i] = arr[i]
    return out


@numba.njit(cache=True)
def _widest(ptr):
    """The largest ``ptr[i + 1] - ptr[i]`` of offsets ``ptr`` (0 for fewer than two)."""
    w = 0
    for i in range(ptr.shape[0] - 1):
        w = max(w, ptr[i + 1] - ptr[i])
    return w


@numba.njit(cache=True)
def _stable_order(key, lo, hi):
    """``np.argsort(key[lo:hi], kind="stable")``, by a bottom-up merge sort (numba's own compiles
    slowly)."""
    n = hi - lo
    a = np.empty(n, dtype=np.int64)
    b = np.empty(n, dtype=np.int64)
    for i in range(n):
        a[i] = i
    width = 1
    while width < n:
        for left in range(0, n, 2 * width):
            mid = min(left + width, n)
            right = min(left + 2 * width, n)
            i, j = left, mid
            for o in range(left, right):
                if i < mid and (j >= right or key[lo + a[i]] <= key[lo + a[j]]):
                    b[o] = a[i]
                    i += 1
                else:
                    b[o] = a[j]
                    j += 1
        a, b = b, a
        width *= 2
    return a


@numba.njit(cache=True)
def _find(idx, lo, hi, value):
    """Position of ``value`` in the sorted ``idx[lo:hi]``, or -1."""
    end = hi
    while lo < hi:
        mid = (lo + hi) // 2
        if idx[mid] < value:
            lo = mid + 1
        else:
            hi = mid
    return lo if lo < end and idx[lo] == value else -1


@numba.njit(cache=True)
def _covers(masks, h, b):
    """Whether every neighbour class of ``b`` is a neighbour class of ``h``."""
    for word in range(masks.shape[1]):
        if masks[b, word] & ~masks[h, word]:
            return False
    return True


@numba.njit(cache=True)
def _follows_twice(b, h, masks, indptr, indices, codes):
    """Whether each move of ``b`` has a same-class move of ``h`` that merges or covers it."""
    for j in range(indptr[b], indptr[b + 1]):
        b2 = indices[j]
        found = False
        for jj in range(indptr[h], indptr[h + 1]):
            h2 = indices[jj]
            if h2 == b2 or (codes[h2] == codes[b2] and _covers(masks, h2, b2)):
                found = True
                break
        if not found:
            return False
    return True


@numba.njit(cache=True, nogil=True)
def pair_masks(indptr, indices, codes, class_ptr, class_areas):
    """Phase one of ``pair_depths``: each area's neighbour classes one move (``masks``) and two
    moves (``masks2``) away as bits, and per key ``c * 2 n_classes + x`` the areas of class ``c``
    with class ``x`` one move away (``x < n_classes``) or ``x - n_classes`` two moves away, as
    bits of their positions in the class: ``key_bits[key_off[key]:]``, the class's word count
    long (``key_off`` -1 where there are none)."""
    n = codes.shape[0]
    n_classes = class_ptr.shape[0] - 1
    w = (n_classes + 63) // 64
    masks = np.zeros((n, w), dtype=np.uint64)
    for a in range(n):
        for j in range(indptr[a], indptr[a + 1]):
            c = codes[indices[j]]
            masks[a, c // 64] |= np.uint64(1) << np.uint64(c % 64)
    masks2 = np.zeros((n, w), dtype=np.uint64)
    for a in range(n):
        for j in range(indptr[a], indptr[a + 1]):
            for word in range(w):
                masks2[a, word] |= masks[indices[j], word]
    n_keys = 2 * n_classes
    key_off = np.full(n_classes * n_keys, -1, dtype=np.int64)
    used = 0
    for fill in range(2):
        if fill:
            key_bits = np.zeros(used, dtype=np.uint64)
        for c in range(n_classes):
            for i in range(class_ptr[c], class_ptr[c + 1]):
                a = class_areas[i]
                p = i - class_ptr[c]
                for two in range(2):
                    mk = masks2 if two else masks
                    for word in range(w):
                        v = mk[a, word]
                        while v:
                            key = c * n_keys + two * n_classes + 64 * word + _lowest(v)
                            v &= v - np.uint64(1)
                            if fill:
                                key_bits[key_off[key] + (p >> 6)] |= np.uint64(1) << np.uint64(
                                    p & 63
                                )
                            elif key_off[key] < 0:
                                key_off[key] = used
                                used += (class_ptr[c + 1] - class_ptr[c] + 63) // 64
    return masks, masks2, key_off, key_bits


@numba.njit(cache=True, nogil=True)
def pair_candidates(lo_b, hi_b, indptr, indices, codes, class_ptr, class_areas, phase1):
    """Phase two of ``pair_depths`` for the areas ``lo_b:hi_b``: the hypotheses ``h`` of each area
    ``b`` that have all its neighbour classes one and two moves away (the bits of all its keys
    of ``pair_masks``) and follow each of its moves by one that merges or covers it (the pairs
    with ``d`` 0 or above 2).

    Returns the count per area and the ``h``, area after area, each area's sorted.
    """
    masks, masks2, key_off, key_bits = phase1
    n_classes = class_ptr.shape[0] - 1
    n_keys = 2 * n_classes
    w = masks.shape[1]
    counts = np.zeros(max(0, hi_b - lo_b), dtype=np.int64)
    offs = np.empty(max(1, n_keys), dtype=np.int64)
    idx = np.empty(16, dtype=np.int64)
    m = 0
    for b in range(lo_b, hi_b):
        c = codes[b]
        base = class_ptr[c]
        size = class_ptr[c + 1] - base
        nk = 0
        for two in range(2):
            mk = masks2 if two else masks
            for word in range(w):
                v = mk[b, word]
                while v:
                    offs[nk] = key_off[c * n_keys + two * n_classes + 64 * word + _lowest(v)]
                    v &= v - np.uint64(1)
                    nk += 1
        before = m
        for word in range((size + 63) // 64):
            v = ~np.uint64(0)
            if 64 * word + 64 > size:
                v = (np.uint64(1) << np.uint64(size - 64 * word)) - np.uint64(1)
            for q in range(nk):
                v &= key_bits[offs[q] + word]
                if not v:
                    break
            while v:
                h = class_areas[base + 64 * word + _lowest(v)]
                v &= v - np.uint64(1)
                if h != b and _follows_twice(b, h, masks, indptr, indices, codes):
                    if m == idx.shape[0]:
                        idx = _grow(idx, 2 * m, np.int64(0))
                    idx[m] = h
                    m += 1
        counts[b - lo_b] = m - before
    return counts, idx[:m].copy()


@numba.njit(cache=True, nogil=True)
def pair_slots(ptr, idx, indptr):
    """Phase three of ``pair_depths``: each stored pair's area ``owner`` and the start ``slot`` of
    its witness counts (one per move of the area)."""
    n = ptr.shape[0] - 1
    m = idx.shape[0]
    owner = np.empty(m, dtype=np.int64)
    slot = np.empty(m + 1, dtype=np.int64)
    slot[0] = 0
    for b in range(n):
        owner[ptr[b] : ptr[b + 1]] = b
        for q in range(ptr[b], ptr[b + 1]):
            slot[q + 1] = slot[q] + indptr[b + 1] - indptr[b]
    return owner, slot


@numba.njit(cache=True, nogil=True)
def pair_witnesses(lo_q, hi_q, indptr, indices, codes, ptr, idx, owner, slot, witnesses, depth):
    """Phase four of ``pair_depths`` for the pairs ``lo_q:hi_q``: ``witnesses[slot[q] + i]``, the
    moves of ``h`` that follow the ``i``-th move of ``b`` (merging into it or to a stored pair),
    for pair ``q = (b, h)``; ``depth[q] = 3`` when a move of ``b`` has none."""
    for q in range(lo_q, hi_q):
        b, h = owner[q], idx[q]
        for i in range(indptr[b + 1] - indptr[b]):
            b2 = indices[indptr[b] + i]
            c = codes[b2]
            count = 0
            for jj in range(indptr[h], indptr[h + 1]):
                h2 = indices[jj]
                if h2 == b2 or (codes[h2] == c and _find(idx, ptr[b2], ptr[b2 + 1], h2) >= 0):
                    count += 1
            witnesses[slot[q] + i] = count
            if count == 0:
                depth[q] = 3


@numba.njit(cache=True, nogil=True)
def pair_rounds(indptr, indices, codes, ptr, idx, owner, slot, witnesses, depth):
    """Phase five of ``pair_depths``: from the pairs of depth 3, round by round, each removed pair
    takes a witness from each pair one move before it; a pair whose move loses its last witness
    leaves in the next round (``depth``, set in place; ``pair_round``)."""
    wave = np.nonzero(depth == 3)[0].astype(np.int64)
    level = 3
    while wave.shape[0]:
        wave = pair_round(
            wave, level, indptr, indices, codes, ptr, idx, owner, slot, witnesses, depth
        )
        level += 1


@numba.njit(cache=True, nogil=True)
def pair_round(wave, level, indptr, indices, codes, ptr, idx, owner, slot, witnesses, depth):
    """One round of ``pair_rounds`` for some of its removed pairs ``wave`` (all of depth
    ``level``): each takes a witness from each pair one move before it, and the pairs whose move
    loses its last witness get depth ``level + 1``; returns them (a pair may be listed twice
    when two calls run at once). A witness count belongs to the move of its pair to the area of
    the removed pair, so calls whose removed pairs have no area in common may run at once."""
    out = np.empty(16, dtype=np.int64)
    m = 0
    for t in range(wave.shape[0]):
        p = wave[t]
        b2, h2 = owner[p], idx[p]
        for j in range(indptr[b2], indptr[b2 + 1]):
            b = indices[j]
            c = codes[b]
            for jj in range(indptr[h2], indptr[h2 + 1]):
                h = indices[jj]
                if codes[h] != c or h == b:
                    continue
                q = _find(idx, ptr[b], ptr[b + 1], h)
                if q < 0 or depth[q] != 0:
                    continue
                i = _find(indices, indptr[b], indptr[b + 1], b2) - indptr[b]
                witnesses[slot[q] + i] -= 1
                if witnesses[slot[q] + i] == 0:
                    depth[q] = level + 1
                    if m == out.shape[0]:
                        out = _grow(out, 2 * m, np.int64(0))
                    out[m] = q
                    m += 1
    return out[:m]


@numba.njit(cache=True, nogil=True)
def pair_depths(indptr, indices, codes, class_ptr, class_areas):
    """How many moves from area ``b`` it takes to shake off a hypothesis ``h`` of its class.

    ``d(b, h)`` is the fewest moves of a walk from ``b`` that no walk from ``h`` with the same
    classes can follow without merging into it; 0 when ``h`` follows every walk of ``b`` (``h``
    simulates ``b``). ``d = 1`` when some neighbour class of ``b`` is not one of ``h`` (see the
    class bit ``masks``), ``d = 2`` when one move settles it; only pairs with ``d`` 0 or above 2
    are listed: those of ``b`` are ``idx[ptr[b]:ptr[b + 1]]`` (sorted), with ``d`` in ``depth``.
    Computed as simulation refinement with witness counts: a pair leaves in the round after one
    of its moves loses its last following move, so each removal is propagated once. The phases
    (``pair_masks`` to ``pair_rounds``) are separate so that ``localisation`` can run the second
    and fourth on ranges in threads.

    Returns ``(masks, ptr, idx, depth)``; ``_depth`` reads ``d`` of any pair from them.
    """
    n = codes.shape[0]
    phase1 = pair_masks(indptr, indices, codes, class_ptr, class_areas)
    counts, idx = pair_candidates(
        np.int64(0), n, indptr, indices, codes, class_ptr, class_areas, phase1
    )
    ptr = np.zeros(n + 1, dtype=np.int64)
    for b in range(n):
        ptr[b + 1] = ptr[b] + counts[b]
    owner, slot = pair_slots(ptr, idx, indptr)
    witnesses = np.zeros(slot[-1], dtype=np.int32)
    depth = np.zeros(idx.shape[0], dtype=np.int64)
    pair_witnesses(0, idx.shape[0], indptr, indices, codes, ptr, idx, owner, slot, witnesses, depth)
    pair_rounds(indptr, indices, codes, ptr, idx, owner, slot, witnesses, depth)
    return phase1[0], ptr, idx, depth


@numba.njit(cache=True)
def _depth(b, h, masks, ptr, idx, depth):
    """``d(b, h)`` of ``pair_depths`` for two areas of one class (0: never shaken off)."""
    if not _covers(masks, h, b):
        return 1
    q = _find(idx, ptr[b], ptr[b + 1], h)
    return 2 if q < 0 else depth[q]


MOVE_ENTRIES = 64
"""Most walks of three moves from one area that ``move_table`` lists (bounds its cost on areas
with many neighbours)."""

_DE_BRUIJN = 0x03F79D71B4CB0A89
_LOWEST = np.zeros(64, dtype=np.int64)
_LOWEST[[((_DE_BRUIJN << i) & (2**64 - 1)) >> 58 for i in range(64)]] = np.arange(64)


@numba.njit(cache=True)
def _lowest(word):
    """Position of the lowest set bit of a non-zero 64-bit word (de Bruijn multiplication)."""
    return _LOWEST[((word & (~word + np.uint64(1))) * np.uint64(_DE_BRUIJN)) >> np.uint64(58)]


@numba.njit(cache=True)
def _has(bits, i):
    return (bits[i >> 6] >> np.uint64(i & 63)) & np.uint64(1) != 0


@numba.njit(cache=True)
def _step(pool, off, length, c, graph, slot_of, bits, lst, counts, folds):
    """The neighbours of the class-``c`` hypotheses of one state, sorted by class, in one pass.

    The state's hypotheses are ``pool[off:off + length]``: their positions when ``length`` is
    at most the class's word count, else its bit words. A neighbour of class ``x`` with
    ``slot_of[x] = q >= 0`` has its position set in ``bits[q]`` (all clear before) and listed in
    ``lst[q, :counts[q]]``; ``folds[q]`` is their 64-bit fold (bit ``i % 64`` for each position
    ``i``: a subset's fold is a subset of it). Other classes are skipped.
    """
    eptr, ecode, epos = graph[8], graph[9], graph[10]
    base = graph[4][c]
    nwc = graph[7][c]
    sparse = length <= nwc
    n = length if sparse else nwc
    for w in range(n):
        word = pool[off + w]
        while sparse or word:
            if sparse:
                h = base + np.int64(word)
            else:
                h = base + 64 * w + _lowest(word)
                word &= word - np.uint64(1)
            for j in range(eptr[h], eptr[h + 1]):
                q = slot_of[ecode[j]]
                if q >= 0:
                    i = epos[j]
                    bit = np.uint64(1) << np.uint64(i & 63)
                    if not bits[q, i >> 6] & bit:
                        bits[q, i >> 6] |= bit
                        folds[q] |= bit
                        lst[q, counts[q]] = i
                        counts[q] += 1
            if sparse:
                break


@numba.njit(cache=True)
def _clear(bits, lst, k):
    for q in range(k):
        bits[lst[q] >> 6] = 0


@numba.njit(cache=True)
def _subset(pool, off, length, nw, bits):
    """Whether the hypotheses ``pool[off:off + length]`` (see ``_step``) are all set in ``bits``."""
    if length <= nw:
        for q in range(off, off + length):
            if not _has(bits, np.int64(pool[q])):
                return False
        return True
    for w in range(nw):
        if pool[off + w] & ~bits[w]:
            return False
    return True


@numba.njit(cache=True, nogil=True)
def bound_lists(ptr, idx, depth, local):
    """The stored pairs of ``pair_depths`` for the bound: per area ``b``, the class bits of its
    hypotheses ``h`` and a key, ``d(b, h)`` or a large number for ``d = 0``, largest key first.
    """
    big = np.int64(1) << np.int64(40)
    neg = np.empty(depth.shape[0], dtype=np.int64)
    for i in range(depth.shape[0]):
        neg[i] = -big if depth[i] == 0 else -depth[i]
    bits = np.empty(idx.shape[0], dtype=np.int64)
    keys = np.empty(idx.shape[0], dtype=np.int64)
    for b in range(ptr.shape[0] - 1):
        lo, hi = ptr[b], ptr[b + 1]
        o = _stable_order(neg, lo, hi)
        for q in range(hi - lo):
            bits[lo + q] = local[idx[lo + o[q]]]
            keys[lo + q] = -neg[lo + o[q]]
    return bits, keys


@numba.njit(cache=True)
def _bound_exceeds(b, bits, lst, k, remaining, graph, bound):
    """Whether the hypotheses (set in ``bits``, listed in ``lst[:k]``) cannot all be shaken off
    within ``remaining`` further moves from ``b``.

    With one move left this is exact: no neighbour class of ``b`` is missing from every
    hypothesis's neighbour classes. With more, some hypothesis ``h`` needs more moves than are left
    (``d(b, h)``: 1 when ``h`` lacks a neighbour class of ``b``, else 2 unless the pair is
    stored; stored pairs (``bound_lists``) have ``d = 0`` or ``d > 2``).
    """
    if k == 0:
        return False
    if remaining < 1:
        return True
    masks, ptr, pos, keys = bound[:4]
    if remaining < 2:
        base = graph[4][graph[2][b]]
        for word in range(masks.shape[1]):
            free = masks[b, word]
            for q in range(k):
                free &= ~masks[graph[5][base + lst[q]], word]
                if not free:
                    break
            if free:
                return False
        return True
    for q in range(ptr[b], ptr[b + 1]):
        if keys[q] <= remaining:
            break
        if _has(bits, pos[q]):
            return True
    return False


@numba.njit(cache=True)
def _free_classes(pool, off, length, a, graph, masks, free):
    """Set ``free`` to the neighbour classes of area ``a`` that none of the state's hypotheses
    (``pool[off:off + length]``, as ``_step`` reads them) has as a neighbour class: the moves
    after which no hypothesis is left."""
    c = graph[2][a]
    base = graph[4][c]
    nwc = graph[7][c]
    class_areas = graph[5]
    left = np.uint64(0)
    for word in range(masks.shape[1]):
        free[word] = masks[a, word]
        left |= free[word]
    sparse = length <= nwc
    n = length if sparse else nwc
    for w in range(n):
        bits = pool[off + w]
        while sparse or bits:
            if sparse:
                h = class_areas[base + np.int64(bits)]
            else:
                h = class_areas[base + 64 * w + _lowest(bits)]
                bits &= bits - np.uint64(1)
            left = np.uint64(0)
            for word in range(masks.shape[1]):
                free[word] &= ~masks[h, word]
                left |= free[word]
            if not left:
                return
            if sparse:
                break


@numba.njit(cache=True)
def _store(pool, used, bits, lst, k, nw):
    """Store a hypothesis set at ``pool[used:]`` as ``_step`` reads it; returns the new end."""
    if k <= nw:
        for q in range(k):
            pool[used + q] = np.uint64(lst[q])
        return used + k
    for w in range(nw):
        pool[used + w] = bits[w]
    return used + nw


_GOLDEN = np.uint64(0x9E3779B97F4A7C15)


@numba.njit(cache=True)
def new_memo(h0, nw0, table=True):
    """The hypothesis sets met by one start's searches (``explore_one``'s ``memo``): the node of a
    class sequence (0: ``h0``, with ``nw0`` words) is its set, stored once in ``pool`` (as
    ``_step`` reads it, at ``node_off``, with ``node_len`` hypotheses and fold ``node_fold``), and
    the node after class ``x`` is ``vals`` at key ``node * n_classes + x`` of an open-addressing
    table (``keys``, -1 where free). ``meta`` holds the node count, the pool words used and the
    keys used. A set depends on the start's hypotheses and the classes seen only, so the searches
    of one start under growing step limits step each set once. Without ``table`` a set is stored
    only when a state has it (once per expanded state and class), for a single search."""
    memo = (
        np.zeros(3, dtype=np.int64),
        np.zeros(64, dtype=np.int64),
        np.zeros(64, dtype=np.int64),
        np.zeros(64, dtype=np.uint64),
        np.empty(max(1024, 4 * nw0), dtype=np.uint64),
        np.full(256 if table else 0, -1, np.int64),
        np.empty(256 if table else 0, np.int64),
    )
    _set_root(memo, h0, nw0)
    return memo


@numba.njit(cache=True)
def _set_root(memo, h0, nw0):
    """Empty ``memo`` but for node 0, ``h0`` (``nw0`` words; the pool must hold them)."""
    meta, node_off, node_len, node_fold, pool, keys, _ = memo
    h0_bits, h0_lst, n0 = h0
    if meta[2]:
        keys[:] = -1
    fold0 = np.uint64(0)
    for q in range(n0):
        fold0 |= np.uint64(1) << np.uint64(h0_lst[q] & 63)
    used = _put_node(
        node_off,
        node_len,
        node_fold,
        pool,
        np.int64(0),
        np.int64(0),
        h0_bits,
        h0_lst,
        n0,
        fold0,
        nw0,
    )
    meta[0], meta[1], meta[2] = 1, used, 0


MEMO_KEPT = 4096
"""``reset_memo`` keeps a memo's table and node arrays up to this many entries (and its pool up to
16 times as many words); larger ones, grown by a large search, are allocated afresh."""


@numba.njit(cache=True)
def reset_memo(memo, h0, nw0):
    """``new_memo(h0, nw0)``, in ``memo``'s arrays where they are not too large (``MEMO_KEPT``):
    the searches of a span's starts reuse one memo, so that a small search allocates nothing."""
    _, node_off, _, _, pool, keys, _ = memo
    if (
        keys.shape[0] > MEMO_KEPT
        or node_off.shape[0] > MEMO_KEPT
        or pool.shape[0] > 16 * MEMO_KEPT
        or pool.shape[0] < 4 * nw0
    ):
        return new_memo(h0, nw0, keys.shape[0] > 0)
    _set_root(memo, h0, nw0)
    return memo


@numba.njit(cache=True)
def _probe(keys, key):
    """The place of ``key`` in the open-addressing table ``keys`` (a power of two long), or of the
    free place where it belongs."""
    mask = np.uint64(keys.shape[0] - 1)
    i = np.int64(((np.uint64(key) * _GOLDEN) >> np.uint64(20)) & mask)
    while keys[i] != -1 and keys[i] != key:
        i = np.int64((np.uint64(i) + np.uint64(1)) & mask)
    return i


@numba.njit(cache=True)
def _rehash(keys, vals):
    """``keys`` and ``vals`` in a table twice as long."""
    keys2 = np.full(2 * keys.shape[0], -1, dtype=np.int64)
    vals2 = np.empty(2 * keys.shape[0], dtype=np.int64)
    for i in range(keys.shape[0]):
        if keys[i] != -1:
            j = _probe(keys2, keys[i])
            keys2[j] = keys[i]
            vals2[j] = vals[i]
    return keys2, vals2


@numba.njit(cache=True)
def _put_node(node_off, node_len, node_fold, pool, n, used, bits, lst, k, fold, nw):
    """Store a hypothesis set (``bits``, ``lst[:k]``, ``fold``) as node ``n`` at ``pool[used:]``
    (``_room`` has made room); returns the pool's new end."""
    node_off[n], node_len[n], node_fold[n] = used, k, fold
    return _store(pool, used, bits, lst, k, nw)


@numba.njit(cache=True)
def _room(node_off, node_len, node_fold, pool, n, words):
    """A memo's node arrays with room for node ``n`` and its pool with room for ``words``."""
    if n == node_off.shape[0]:
        node_off = _grow(node_off, 2 * n, np.int64(0))
        node_len = _grow(node_len, 2 * n, np.int64(0))
        node_fold = _grow(node_fold, 2 * n, np.uint64(0))
    if words > pool.shape[0]:
        pool = _grow(pool, 2 * words, np.uint64(0))
    return node_off, node_len, node_fold, pool


@numba.njit(cache=True)
def _load(pool, off, length, nw, bits, lst):
    """Set a stored hypothesis set (``pool[off:]``, as ``_step`` reads it) in the clear ``bits``
    and list its positions in ``lst``."""
    if length <= nw:
        for r in range(length):
            i = np.int64(pool[off + r])
            bits[i >> 6] |= np.uint64(1) << np.uint64(i & 63)
            lst[r] = i
        return
    n = 0
    for w in range(nw):
        word = pool[off + w]
        bits[w] = word
        while word:
            lst[n] = 64 * w + _lowest(word)
            word &= word - np.uint64(1)
            n += 1


REINDEX_STATES = 32
"""``explore_one`` indexes its earlier states by area and hypothesis count (``_by_area``) at the
start of a layer once at least this many, and half the indexed ones, have been added since the
last index. The dominance test then reads each area's indexed states in one run, smallest sets
first, up to the new state's count, before the states added since, which it walks in order."""


@numba.njit(cache=True)
def _by_area(area, hlen, n, seg_lo, seg_hi):
    """The states ``0:n`` sorted by area, then by hypothesis count, then in order; the states at
    area ``b`` are ``seg_lo[b]:seg_hi[b]`` of it."""
    key = np.empty(n, dtype=np.int64)
    for q in range(n):
        key[q] = (area[q] << np.int64(32)) | hlen[q]
    order = _stable_order(key, 0, n)
    for q in range(n):
        b = area[order[q]]
        if q == 0 or area[order[q - 1]] != b:
            seg_lo[b] = q
        seg_hi[b] = q + 1
    return order


@numba.njit(cache=True)
def explore_one(
    start, h0, question, limit, max_states, band, use_band, graph, bound, use_bound, scratch, memo
):
    """Search from ``start`` with initial hypotheses ``h0`` (class bits), up to ``limit`` steps.

    ``graph`` is ``(indptr, indices, codes, sizes, class_ptr, class_areas, local, nwords, eptr,
    ecode, epos)``: the CSR adjacency, area classes and sizes, the areas of each class
    (``class_areas[class_ptr[c]:class_ptr[c + 1]]``, sorted), each area's position among them,
    the 64-bit words of each class's bit sets and the adjacency in class order
    (``class_edges``). A hypothesis set is the bits of its areas' positions.

    With ``use_bound`` (where-was-i only), a state is dropped when some hypothesis needs more
    moves to shake off (``pair_depths``) than ``limit`` leaves, or can never be shaken off. Such a
    state and all its successors could never localise within ``limit``, and no state that could
    is ever dominated by one of them, so the walks found within ``limit`` do not change.
    ``h0`` is ``(bits, positions, count)``. ``scratch`` is ``search_scratch``'s: each part is
    left as it was found.

    ``memo`` is ``new_memo(h0, ...)``'s, or one returned by an earlier search with the same
    ``start`` and ``h0``: a hypothesis set it holds is read, not stepped again.

    Returns (status, steps, area, walk, expanded, bounded, memo): status 1 localised, 0 lost, -1
    budget exhausted; ``bounded`` tells whether the bound dropped a state or the limit cut the
    search short, so that a larger limit might localise; ``memo`` with the sets met added.
    """
    indptr, indices, codes, sizes, _, _, local, nwords = graph[:8]
    (
        head,
        tail,
        seg_lo,
        seg_hi,
        slot_bits,
        slot_lst,
        slot_of,
        slot_class,
        counts,
        folds,
        key_slot,
        need,
    ) = scratch
    h0_bits, h0_lst, n0 = h0
    walk_none = np.empty(0, dtype=np.int64)
    if limit < 1:
        return 0, 0, 0.0, walk_none, 0, False, memo
    if (question == WHERE_WAS_I and n0 == 0) or (question == WHERE_AM_I and n0 == 1):
        w1 = np.empty(1, dtype=np.int64)
        w1[0] = start
        return 1, 1, sizes[start], w1, 0, False, memo
    if use_bound and _bound_exceeds(start, h0_bits, h0_lst, n0, limit - 1, graph, bound):
        return 0, 0, 0.0, walk_none, 0, True, memo
    meta, node_off, node_len, node_fold, pool, keys, vals = memo
    n_nodes, used, filled = meta[0], meta[1], meta[2]
    n_classes = graph[4].shape[0] - 1
    child = np.empty(slot_bits.shape[0], dtype=np.int64)
    use_table = keys.shape[0] > 0
    cap = 256
    area = np.empty(cap, dtype=np.int64)
    parent = np.empty(cap, dtype=np.int64)
    layer = np.empty(cap, dtype=np.int64)
    ys = np.empty(cap, dtype=np.float64)
    hoff = np.empty(cap, dtype=np.int64)
    hlen = np.empty(cap, dtype=np.int64)
    fold = np.empty(cap, dtype=np.uint64)
    nxt_same = np.full(cap, -1, dtype=np.int64)
    node = np.empty(cap, dtype=np.int64)
    area[0], parent[0], layer[0], ys[0], hoff[0], hlen[0] = start, -1, 1, sizes[start], 0, n0
    fold[0], node[0] = node_fold[0], 0
    head[start] = 0
    tail[start] = 0
    count = 1
    built = 0
    old_len = np.zeros(0, dtype=np.int64)
    old_fold = np.zeros(0, dtype=np.uint64)
    old_off = np.zeros(0, dtype=np.int64)
    lo, hi = np.int64(0), np.int64(1)
    expanded = 0
    bounded = False
    ran_out = False
    status = 0
    n_steps = 0
    best_y = 0.0
    last = use_bound and question == WHERE_WAS_I
    free = np.zeros(bound[0].shape[1], dtype=np.uint64)
    walk = walk_none
    for steps in range(2, limit + 1):
        if hi - built >= max(REINDEX_STATES, built // 2):
            for i in range(built, hi):
                head[area[i]] = -1
                tail[area[i]] = -1
            order = _by_area(area, hlen, hi, seg_lo, seg_hi)
            old_len, old_fold, old_off = hlen[order], fold[order], hoff[order]
            built = hi
        best_s = np.int64(-1)
        best_b = np.int64(-1)
        best_score = -np.inf
        for s in range(lo, hi):
            expanded += 1
            if expanded > max_states:
                status = -1
                break
            a = area[s]
            if last and steps == limit:
                _free_classes(pool, hoff[s], hlen[s], a, graph, bound[0], free)
                for j in range(indptr[a], indptr[a + 1]):
                    b = indices[j]
                    cb = codes[b]
                    if free[cb >> 6] & (np.uint64(1) << np.uint64(cb & 63)):
                        best = (best_s, best_b, best_y, best_score)
                        best_s, best_b, best_y, best_score = _offer(
                            s, b, parent, area, ys, sizes, band, use_band, best
                        )
                    else:
                        bounded = True
                continue
            n_slots = 0
            for j in range(indptr[a], indptr[a + 1]):
                cb = codes[indices[j]]
                if slot_of[cb] < 0:
                    slot_of[cb] = n_slots
                    slot_class[n_slots] = cb
                    n_slots += 1
            missing = n_slots
            for q in range(n_slots):
                child[q] = -1
                if use_table:
                    i = _probe(keys, node[s] * n_classes + slot_class[q])
                    if keys[i] >= 0:
                        child[q] = vals[i]
                        slot_of[slot_class[q]] = -1
                        missing -= 1
            if missing:
                _step(
                    pool,
                    hoff[s],
                    hlen[s],
                    codes[a],
                    graph,
                    slot_of,
                    slot_bits,
                    slot_lst,
                    counts,
                    folds,
                )
            for q in range(n_slots):
                x = slot_class[q]
                slot_of[x] = q
                nw = nwords[x]
                if child[q] >= 0:
                    c = child[q]
                    _load(pool, node_off[c], node_len[c], nw, slot_bits[q], slot_lst[q])
                    counts[q], folds[q] = node_len[c], node_fold[c]
                    continue
                if use_table:
                    if n_nodes == node_off.shape[0] or used + nw > pool.shape[0]:
                        node_off, node_len, node_fold, pool = _room(
                            node_off, node_len, node_fold, pool, n_nodes, used + nw
                        )
                    used = _put_node(
                        node_off,
                        node_len,
                        node_fold,
                        pool,
                        n_nodes,
                        used,
                        slot_bits[q],
                        slot_lst[q],
                        counts[q],
                        folds[q],
                        nw,
                    )
                    child[q] = n_nodes
                    if 2 * (filled + 1) > keys.shape[0]:
                        keys, vals = _rehash(keys, vals)
                    i = _probe(keys, node[s] * n_classes + x)
                    keys[i], vals[i] = node[s] * n_classes + x, n_nodes
                    filled += 1
                    n_nodes += 1
            for j in range(indptr[a], indptr[a + 1]):
                b = indices[j]
                cb = codes[b]
                q = slot_of[cb]
                h2, lst, k, g = slot_bits[q], slot_lst[q], counts[q], folds[q]
                if (question == WHERE_WAS_I and k == 0) or (question == WHERE_AM_I and k == 1):
                    best = (best_s, best_b, best_y, best_score)
                    best_s, best_b, best_y, best_score = _offer(
                        s, b, parent, area, ys, sizes, band, use_band, best
                    )
                    continue
                if question == WHERE_WAS_I and _has(h2, local[b]):
                    continue
                if best_s >= 0:
                    continue
                if use_bound and (
                    _bound_exceeds(b, h2, lst, k, limit - steps, graph, bound)
                    or (
                        question == WHERE_WAS_I
                        and (limit - steps == 2 or limit - steps == 3)
                        and _moves_exceed(
                            b,
                            lst,
                            k,
                            graph,
                            bound[4] if limit - steps == 2 else bound[5],
                            key_slot,
                            need,
                        )
                    )
                ):
                    bounded = True
                    continue
                y2 = ys[s] if _visited(parent, area, s, b) else ys[s] + sizes[b]
                nw = nwords[cb]
                pruned = False
                for r in range(seg_lo[b], seg_hi[b]):
                    if old_len[r] > k:
                        break
                    if (old_fold[r] & ~g) == 0 and _subset(pool, old_off[r], old_len[r], nw, h2):
                        pruned = True
                        break
                if pruned:
                    continue
                t = head[b]
                while t >= 0:
                    if (
                        hlen[t] <= k
                        and (fold[t] & ~g) == 0
                        and _subset(pool, hoff[t], hlen[t], nw, h2)
                    ):
                        if layer[t] == steps and hlen[t] == k:
                            st = _score(ys[t], band, use_band)
                            sc = _score(y2, band, use_band)
                            if sc > st or (sc == st and y2 < ys[t]):
                                ys[t] = y2
                                parent[t] = s
                        pruned = True
                        break
                    t = nxt_same[t]
                if pruned:
                    continue
                if count == cap:
                    cap *= 2
                    area = _grow(area, cap, np.int64(0))
                    parent = _grow(parent, cap, np.int64(0))
                    layer = _grow(layer, cap, np.int64(0))
                    ys = _grow(ys, cap, 0.0)
                    hoff = _grow(hoff, cap, np.int64(0))
                    hlen = _grow(hlen, cap, np.int64(0))
                    fold = _grow(fold, cap, np.uint64(0))
                    nxt_same = _grow(nxt_same, cap, np.int64(-1))
                    node = _grow(node, cap, np.int64(0))
                if child[q] < 0:
                    if n_nodes == node_off.shape[0] or used + nw > pool.shape[0]:
                        node_off, node_len, node_fold, pool = _room(
                            node_off, node_len, node_fold, pool, n_nodes, used + nw
                        )
                    used = _put_node(
                        node_off, node_len, node_fold, pool, n_nodes, used, h2, lst, k, g, nw
                    )
                    child[q] = n_nodes
                    n_nodes += 1
                area[count], parent[count], layer[count], ys[count] = b, s, steps, y2
                hoff[count], hlen[count], fold[count] = node_off[child[q]], k, g
                node[count] = child[q]
                if head[b] < 0:
                    head[b] = count
                else:
                    nxt_same[tail[b]] = count
                tail[b] = count
                count += 1
            for q in range(n_slots):
                _clear(slot_bits[q], slot_lst[q], counts[q])
                counts[q] = 0
                folds[q] = 0
                slot_of[slot_class[q]] = -1
        if status < 0:
            break
        if best_s >= 0:
            walk = np.empty(steps, dtype=np.int64)
            walk[steps - 1] = best_b
            s = best_s
            for i in range(steps - 2, -1, -1):
                walk[i] = area[s]
                s = parent[s]
            status, n_steps = 1, steps
            break
        if count == hi:
            ran_out = True
            break
        lo, hi = hi, count
    if status == 0 and not ran_out:
        bounded = True
    for i in range(count):
        head[area[i]] = -1
        tail[area[i]] = -1
        seg_lo[area[i]] = 0
        seg_hi[area[i]] = 0
    if status != 1:
        best_y = 0.0
    meta[0], meta[1], meta[2] = n_nodes, used, filled
    memo = (meta, node_off, node_len, node_fold, pool, keys, vals)
    return status, n_steps, best_y, walk, expanded, bounded, memo


@numba.njit(cache=True)
def _largest_depth(start, h0, graph, pairs):
    """The largest pair depth ``d(start, h)`` over the hypotheses ``h0`` and the position in
    ``h0`` of the first with it; ``(0, q)`` for the first ``h`` never shaken off, ``(-1, -1)``
    when there are none."""
    codes, class_ptr, class_areas = graph[2], graph[4], graph[5]
    masks, ptr, idx, depth = pairs
    base = class_ptr[codes[start]]
    h0_lst, n0 = h0[1], h0[2]
    most, first = -1, -1
    for q in range(n0):
        d = _depth(start, class_areas[base + h0_lst[q]], masks, ptr, idx, depth)
        if d == 0:
            return 0, q
        if d > most:
            most, first = d, q
    return most, first


STEPWISE_LIMITS = 10
"""The step limits of ``explore_bounded`` grow by 1 at least up to this one. A limit above a
start's fewest steps finds the same walk but prunes less (the exact tests and the last-layer
shortcut act on the wrong layers): on the noisy 256,000-location recipe map, 65% of the states of
the searches that localised were in searches whose limit was one step too large."""


@numba.njit(cache=True, inline="always")
def explore_bounded(
    start, h0, depth, max_steps, max_states, band, use_band, graph, bound, scratch, lower, memo
):
    """Where-was-i ``explore_one`` with the bound, under growing step limits up to ``max_steps``.

    A limit of at least the fewest localising steps finds the same walk as the full search, and
    a smaller one finds none, so the first limit that localises gives the full search's answer.
    Each limit is searched with the whole budget (its states are a subset of the full search's).
    The limit starts at 1 + the start's largest pair depth over ``h0`` (``depth``, the first of
    ``_largest_depth``'s results) or at ``lower`` (a lower bound on the fewest localising steps),
    whichever is larger (the step limit if that is over half of it), and grows by 1 up to
    ``STEPWISE_LIMITS`` and while the work at least doubles per limit, else by a doubling stride.
    ``memo`` (any, reset here for ``start`` and ``h0``) carries the hypothesis sets from limit to
    limit; it is returned, perhaps in new arrays, after the search's results (status, steps,
    area, walk, states expanded).
    """
    if depth == 0:
        return 0, 0, 0.0, np.empty(0, dtype=np.int64), 0, memo
    limit = max(2, depth + 1, lower)
    limit = max_steps if 2 * limit > max_steps else limit
    stride = 1
    previous = 0
    spent = 0
    memo = reset_memo(memo, h0, graph[7][graph[2][start]])
    while True:
        st, n_steps, y, walk, expanded, bounded, memo = explore_one(
            start,
            h0,
            np.int64(WHERE_WAS_I),
            limit,
            max_states,
            band,
            use_band,
            graph,
            bound,
            np.bool_(True),
            scratch,
            memo,
        )
        spent += expanded
        if st != 0 or not bounded or limit >= max_steps:
            return st, n_steps, y, walk, spent, memo
        if expanded < 2 * previous and limit >= STEPWISE_LIMITS:
            stride *= 2
        previous = expanded
        limit = min(max_steps, limit + stride)


@numba.njit(cache=True)
def followers(walk, graph, now, before):
    """Which areas of the class of ``walk[0]`` have a walk with the same classes as ``walk``.

    Marks them by their position in that class in ``now`` or ``before`` (each as long as the
    largest class; both overwritten) and returns that one. Computed backwards: an area can follow
    the walk from step ``t`` when one of its neighbours of the next step's class can from ``t + 1``.
    """
    codes, class_ptr = graph[2], graph[4]
    eptr, ecode, epos = graph[8], graph[9], graph[10]
    n = walk.shape[0]
    c = codes[walk[n - 1]]
    now[: class_ptr[c + 1] - class_ptr[c]] = True
    for t in range(n - 2, -1, -1):
        after = c
        c = codes[walk[t]]
        base = class_ptr[c]
        for i in range(class_ptr[c + 1] - base):
            ok = False
            for j in range(eptr[base + i], eptr[base + i + 1]):
                if ecode[j] == after and now[epos[j]]:
                    ok = True
                    break
            before[i] = ok
        now, before = before, now
    return now


@numba.njit(cache=True, inline="always")
def explore_refined(
    start,
    h0,
    largest,
    max_steps,
    max_states,
    band,
    use_band,
    graph,
    bound,
    pairs,
    scratch,
    allowance,
    min_depth,
    join,
    memo,
):
    """Where-was-i search by refining a subset ``K`` of the initial hypotheses ``H``.

    A walk that tells the start apart from ``H`` tells it apart from any ``K`` within ``H`` as
    soon or sooner, so ``K``'s fewest localising steps are a lower bound of ``H``'s, and no walk
    for ``K`` within the step limit means none for ``H``. ``K`` starts as the hypothesis with the
    largest pair depth. Each round searches ``K`` up to ``max_steps`` (``explore_one`` with the
    bound); when it finds a walk, the hypotheses of ``H`` that can follow that walk
    (``followers``) join ``K``: at most ``join`` in the first round and twice as many in each
    round after, the deepest first (``d(start, h)``, ties in class order; ``join`` 0: all at
    once). When none can, the walk tells the start apart from ``H`` too, so its length is
    ``H``'s fewest localising steps, and ``H`` is searched with that step limit
    (the full search's answer, as in ``explore_bounded``). ``largest`` is
    ``_largest_depth(start, h0, graph, pairs)``.

    Returns ``(decided, status, steps, area, walk, lower, memo)``: ``decided`` False when the
    rounds spent ``allowance`` expanded states first, with ``lower`` the lower bound found so far;
    ``memo`` as ``explore_bounded`` returns it.
    """
    codes, class_ptr, nwords = graph[2], graph[4], graph[7]
    h0_bits, h0_lst, n0 = h0
    walk_none = np.empty(0, dtype=np.int64)
    first_d, first = largest
    if first_d == 0:
        return True, 0, 0, 0.0, walk_none, 0, memo
    if first_d < min_depth:
        return False, 0, 0, 0.0, walk_none, 0, memo
    k_bits = np.zeros(nwords[codes[start]], dtype=np.uint64)
    k_lst = np.empty(max(1, n0), dtype=np.int64)
    largest = _widest(class_ptr)
    now = np.empty(largest, dtype=np.bool_)
    before = np.empty(largest, dtype=np.bool_)
    p = h0_lst[first]
    k_bits[p >> 6] |= np.uint64(1) << np.uint64(p & 63)
    k_lst[0] = p
    nk = np.int64(1)
    lower = np.int64(0)
    spent = 0
    masks, ptr, idx, depth = pairs
    class_areas = graph[5]
    base = class_ptr[codes[start]]
    joining = np.empty(max(1, n0), dtype=np.int64)
    deeper = np.empty(max(1, n0), dtype=np.int64)
    most = np.int64(join) if join > 0 else np.int64(max(1, n0))
    while spent < allowance:
        st, n_steps, y, walk, expanded, memo = explore_bounded(
            start,
            (k_bits, k_lst, nk),
            _largest_depth(start, (k_bits, k_lst, nk), graph, pairs)[0],
            max_steps,
            allowance - spent,
            band,
            use_band,
            graph,
            bound,
            scratch,
            lower,
            memo,
        )
        spent += expanded
        if st == 0:
            return True, 0, 0, 0.0, walk_none, 0, memo
        if st < 0:
            break
        lower = n_steps
        can = followers(walk, graph, now, before)
        added = 0
        for q in range(n0):
            p = h0_lst[q]
            if can[p] and not _has(k_bits, p):
                joining[added] = p
                deeper[added] = -_depth(start, class_areas[base + p], masks, ptr, idx, depth)
                added += 1
        o = _stable_order(deeper, 0, added)
        for i in range(min(added, most)):
            p = joining[o[i]]
            k_bits[p >> 6] |= np.uint64(1) << np.uint64(p & 63)
            k_lst[nk] = p
            nk += 1
        most = min(2 * most, max(1, n0))
        if added == 0:
            memo = reset_memo(memo, h0, nwords[codes[start]])
            st, n_steps, y, walk, _, _, memo = explore_one(
                start,
                h0,
                np.int64(WHERE_WAS_I),
                n_steps,
                max_states,
                band,
                use_band,
                graph,
                bound,
                np.bool_(True),
                scratch,
                memo,
            )
            return True, st, n_steps, y, walk, lower, memo
    return False, 0, 0, 0.0, walk_none, lower, memo


@numba.njit(cache=True)
def class_bits(codes, class_ptr, class_areas):
    """Each area's position among the areas of its class, and each class's 64-bit word count."""
    local = np.empty(codes.shape[0], dtype=np.int64)
    for c in range(class_ptr.shape[0] - 1):
        for i in range(class_ptr[c], class_ptr[c + 1]):
            local[class_areas[i]] = i - class_ptr[c]
    nwords = np.empty(class_ptr.shape[0] - 1, dtype=np.int64)
    for c in range(nwords.shape[0]):
        nwords[c] = (class_ptr[c + 1] - class_ptr[c] + 63) // 64
    return local, nwords


@numba.njit(cache=True)
def class_edges(indptr, indices, codes, class_areas, local):
    """The adjacency in class order: the ``i``-th area of ``class_areas`` has the neighbours
    ``eptr[i]:eptr[i + 1]``, each as its class ``ecode`` and its position ``epos`` in that class
    (read in sequence by ``_step``)."""
    n = class_areas.shape[0]
    eptr = np.zeros(n + 1, dtype=np.int64)
    for i in range(n):
        a = class_areas[i]
        eptr[i + 1] = eptr[i] + indptr[a + 1] - indptr[a]
    ecode = np.empty(eptr[n], dtype=codes.dtype)
    epos = np.empty(eptr[n], dtype=np.int64)
    for i in range(n):
        a = class_areas[i]
        for q in range(indptr[a + 1] - indptr[a]):
            b = indices[indptr[a] + q]
            ecode[eptr[i] + q] = codes[b]
            epos[eptr[i] + q] = local[b]
    return eptr, ecode, epos


@numba.njit(cache=True)
def search_graph(indptr, indices, codes, sizes, class_ptr, class_areas):
    """The ``graph`` tuple of ``explore_one`` from the CSR adjacency and the class lists."""
    local, nwords = class_bits(codes, class_ptr, class_areas)
    return (
        indptr,
        indices,
        codes,
        sizes,
        class_ptr,
        class_areas,
        local,
        nwords,
        *class_edges(indptr, indices, codes, class_areas, local),
    )


@numba.njit(cache=True)
def search_scratch(graph, keys):
    """The ``scratch`` tuple of ``explore_one`` for ``graph``: ``(head, tail, seg_lo, seg_hi, bits,
    positions, slot_of, slot_class, counts, folds, key_slot, need)``, -1 per area twice (the
    current layer's states at an area), 0 per area twice (the earlier layers' states at an area,
    ``_by_area``), then per neighbour class of the expanded area (a slot, ``slot_of`` -1 for other
    classes) the bit words and positions of its hypotheses (sized by the largest class), their
    count and fold; then -1 per key of ``move_table`` (``keys``: the number of classes squared,
    or 1 for a search without the bound) and room for an area's entries, for
    ``_moves_exceed``."""
    indptr, class_ptr = graph[0], graph[4]
    largest = _widest(class_ptr)
    slots = max(1, _widest(indptr))
    n = graph[3].shape[0]
    return (
        np.full(n, -1, dtype=np.int64),
        np.full(n, -1, dtype=np.int64),
        np.zeros(n, dtype=np.int64),
        np.zeros(n, dtype=np.int64),
        np.zeros((slots, max(1, (largest + 63) // 64)), np.uint64),
        np.empty((slots, max(1, largest)), np.int64),
        np.full(max(1, class_ptr.shape[0] - 1), -1, dtype=np.int64),
        np.zeros(slots, dtype=np.int64),
        np.zeros(slots, dtype=np.int64),
        np.zeros(slots, dtype=np.uint64),
        np.full(max(1, keys), -1, dtype=np.int64),
        np.zeros((max(slots, MOVE_ENTRIES), max(1, (class_ptr.shape[0] + 62) // 64)), np.uint64),
    )


@numba.njit(cache=True)
def start_hypotheses(start, question, graph, bits, lst):
    """Write the initial hypotheses of ``start`` (its class, without it for where-was-i) into
    ``bits`` and ``lst``, as ``explore_one`` takes them; returns their count."""
    local, class_ptr = graph[6], graph[4]
    c = graph[2][start]
    bits[:] = 0
    n0 = 0
    for q in range(class_ptr[c + 1] - class_ptr[c]):
        if question == WHERE_AM_I or q != local[start]:
            bits[q >> 6] |= np.uint64(1) << np.uint64(q & 63)
            lst[n0] = q
            n0 += 1
    return n0


@numba.njit(cache=True)
def bound_arrays(pairs, graph):
    """The ``bound`` tuple of ``explore_one`` from ``pair_depths``' output: the class masks, the
    pair lists of ``bound_lists`` and the ``move_table`` of two and of three moves."""
    pos, keys = bound_lists(pairs[1], pairs[2], pairs[3], graph[6])
    two = move_table(graph, pairs[0], np.int64(2))
    three = move_table(graph, pairs[0], np.int64(3))
    return (pairs[0], pairs[1], pos, keys, two, three)


@numba.njit(cache=True, nogil=True)
def move_table(graph, masks, moves):
    """The class sequences of each area's walks of ``moves`` (2 or 3) moves.

    For the area at ``class_areas[i]``, entries ``tptr[i]:tptr[i + 1]`` hold a key, the classes
    of the first ``moves - 1`` moves (``x`` or ``x * n_classes + x2``), and the class mask
    ``tmask`` of the last move's classes after them. An area with more than ``MOVE_ENTRIES``
    walks of three moves gets none (``full`` False): it is skipped as a hypothesis and not tested
    as the robot's area, which only weakens the test.
    """
    indptr, indices, codes, class_areas = graph[0], graph[1], graph[2], graph[5]
    n_classes = graph[4].shape[0] - 1
    n = class_areas.shape[0]
    most = 0
    full = np.ones(n, dtype=np.bool_)
    for i in range(n):
        a = class_areas[i]
        m = 0
        for j in range(indptr[a], indptr[a + 1]):
            m += 1 if moves == 2 else indptr[indices[j] + 1] - indptr[indices[j]]
        if moves == 3 and m > MOVE_ENTRIES:
            full[i] = False
        else:
            most += m
    tptr = np.zeros(n + 1, dtype=np.int64)
    tkey = np.empty(most, dtype=np.int64)
    tmask = np.zeros((most, masks.shape[1]), dtype=np.uint64)
    entry = np.full(n_classes if moves == 2 else n_classes**2, -1, dtype=np.int64)
    used = 0
    for i in range(n):
        a = class_areas[i]
        if not full[i]:
            tptr[i + 1] = used
            continue
        for j in range(indptr[a], indptr[a + 1]):
            a1 = indices[j]
            lo = indptr[a1] if moves == 3 else 0
            hi = indptr[a1 + 1] if moves == 3 else 1
            for jj in range(lo, hi):
                last = indices[jj] if moves == 3 else a1
                key = codes[a1] if moves == 2 else codes[a1] * n_classes + codes[last]
                if entry[key] < 0:
                    entry[key] = used
                    tkey[used] = key
                    used += 1
                for word in range(masks.shape[1]):
                    tmask[entry[key], word] |= masks[last, word]
        tptr[i + 1] = used
        for e in range(tptr[i], used):
            entry[tkey[e]] = -1
    return tptr, tkey[:used].copy(), tmask[:used].copy(), full


@numba.njit(cache=True)
def _moves_exceed(b, lst, k, graph, table, slot_of, need):
    """Whether no walk of ``table``'s moves (``move_table``) from ``b`` shakes off all the
    hypotheses ``lst[:k]``: each class sequence of ``b``'s walks is one of some hypothesis's.
    Exact but for merges, which only make shaking off harder. ``slot_of`` is -1 per key (left
    so); ``need`` has a row per entry of ``b``."""
    tptr, tkey, tmask, full = table
    base = graph[4][graph[2][b]]
    ib = base + graph[6][b]
    if not full[ib]:
        return False
    w = tmask.shape[1]
    n = 0
    live = 0
    for e in range(tptr[ib], tptr[ib + 1]):
        slot_of[tkey[e]] = n
        some = False
        for word in range(w):
            need[n, word] = tmask[e, word]
            if tmask[e, word]:
                some = True
        if some:
            live += 1
        n += 1
    q = 0
    while q < k and live > 0:
        ih = base + lst[q]
        for e in range(tptr[ih], tptr[ih + 1]):
            x = slot_of[tkey[e]]
            if x < 0:
                continue
            was = False
            now = False
            for word in range(w):
                if need[x, word]:
                    was = True
                need[x, word] &= ~tmask[e, word]
                if need[x, word]:
                    now = True
            if was and not now:
                live -= 1
        q += 1
    for e in range(tptr[ib], tptr[ib + 1]):
        slot_of[tkey[e]] = -1
    return live == 0


@numba.njit(cache=True, nogil=True)
def explore_span(
    starts,
    graph,
    question,
    max_steps,
    max_states,
    band,
    use_band,
    bounded,
    quick_states,
    refine_states,
    refine_depth,
    refine_join,
    pairs,
    bound,
    scratch,
    have_pairs,
):
    """``explore_one`` for each start of ``starts`` in order; initial hypotheses from the classes.

    With ``bounded`` (where-was-i with the bound) and ``have_pairs`` (``pairs``: ``pair_depths``'
    output, ``bound``: ``bound_arrays``'), each start is searched by ``explore_refined`` and, when
    that does not decide, by ``explore_bounded``. With ``bounded`` but no pair depths yet, each
    start has a plain search of at most ``quick_states`` states, and the span stops before the
    first start that needs more. ``scratch`` is ``search_scratch``'s for ``graph`` (one per thread).

    Returns ``(done, status, steps, area, walks, walk_ptr)`` for ``starts[:done]``, the walks
    concatenated with their offsets.
    """
    m = starts.shape[0]
    status = np.zeros(m, dtype=np.int64)
    steps = np.zeros(m, dtype=np.int64)
    area = np.zeros(m, dtype=np.float64)
    walk_ptr = np.zeros(m + 1, dtype=np.int64)
    walks = np.empty(16 * m + 16, dtype=np.int64)
    h0_bits = np.zeros_like(scratch[4][0])
    h0_lst = np.empty_like(scratch[5][0])
    memo = new_memo((h0_bits, h0_lst, np.int64(0)), np.int64(1), np.bool_(True))
    plain = new_memo((h0_bits, h0_lst, np.int64(0)), np.int64(1), np.bool_(False))
    quick = min(max_states, quick_states) if bounded else max_states
    for i in range(m):
        s = starts[i]
        h0 = (h0_bits, h0_lst, start_hypotheses(s, question, graph, h0_bits, h0_lst))
        if bounded and have_pairs:
            largest = _largest_depth(s, h0, graph, pairs)
            decided, st, n_steps, y, walk, lower, memo = explore_refined(
                s,
                h0,
                largest,
                max_steps,
                max_states,
                band,
                use_band,
                graph,
                bound,
                pairs,
                scratch,
                refine_states,
                refine_depth,
                refine_join,
                memo,
            )
            if not decided:
                st, n_steps, y, walk, _, memo = explore_bounded(
                    s,
                    h0,
                    largest[0],
                    max_steps,
                    max_states,
                    band,
                    use_band,
                    graph,
                    bound,
                    scratch,
                    lower,
                    memo,
                )
        else:
            plain = reset_memo(plain, h0, graph[7][graph[2][s]])
            st, n_steps, y, walk, _, _, plain = explore_one(
                s,
                h0,
                question,
                max_steps,
                quick,
                band,
                use_band,
                graph,
                bound,
                np.bool_(False),
                scratch,
                plain,
            )
            if bounded and st < 0 and quick < max_states:
                return i, status, steps, area, walks, walk_ptr
        status[i], steps[i], area[i] = st, n_steps, y
        end = walk_ptr[i] + walk.shape[0]
        if end > walks.shape[0]:
            walks = _grow(walks, 2 * end, np.int64(0))
        for j in range(walk.shape[0]):
            walks[walk_ptr[i] + j] = walk[j]
        walk_ptr[i + 1] = end
    return m, status, steps, area, walks, walk_ptr


@numba.njit(cache=True)
def no_pairs():
    """Placeholders for ``pairs`` and ``bound`` of a search without the bound (or before the pair
    depths exist)."""
    pairs = (
        np.zeros((1, 1), dtype=np.uint64),
        np.zeros(1, dtype=np.int64),
        np.zeros(0, dtype=np.int64),
        np.zeros(0, dtype=np.int64),
    )
    table = (
        np.zeros(1, dtype=np.int64),
        np.zeros(0, dtype=np.int64),
        np.zeros((0, 1), np.uint64),
        np.zeros(0, dtype=np.bool_),
    )
    return pairs, (pairs[0], pairs[1], pairs[2], pairs[3], table, table)
