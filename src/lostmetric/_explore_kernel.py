"""Compiled breadth-first localisation search (numba), the fast twin of
``lostmetric.localisation.explore_path_reference``.

Hypothesis sets are sorted arrays of area indices kept in one growing pool, so the cost of a
state is proportional to its hypotheses, not to the map. A state's visited areas are those on its
chain of parents. States at the same area are chained in insertion order for dominance checks.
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
def _step(pool, off, length, code, indptr, indices, codes, mark, stamp, out):
    """Neighbours of class ``code`` of the hypotheses; returns their count, sorted in ``out``."""
    k = 0
    for i in range(off, off + length):
        a = pool[i]
        for j in range(indptr[a], indptr[a + 1]):
            b = indices[j]
            if codes[b] == code and mark[b] != stamp:
                mark[b] = stamp
                out[k] = b
                k += 1
    out[:k].sort()
    return k


@numba.njit(cache=True)
def _contains(arr, k, value):
    lo, hi = 0, k
    while lo < hi:
        mid = (lo + hi) // 2
        if arr[mid] < value:
            lo = mid + 1
        else:
            hi = mid
    return lo < k and arr[lo] == value


@numba.njit(cache=True)
def _subset(pool, off, length, arr, k):
    """Whether pool[off:off+length] (sorted) is a subset of arr[:k] (sorted)."""
    if length > k:
        return False
    j = 0
    for i in range(off, off + length):
        v = pool[i]
        while j < k and arr[j] < v:
            j += 1
        if j == k or arr[j] != v:
            return False
        j += 1
    return True


@numba.njit(cache=True)
def _visited(parent, area, s, b):
    while s >= 0:
        if area[s] == b:
            return True
        s = parent[s]
    return False


@numba.njit(cache=True)
def _grow(arr, size, fill):
    out = np.full(size, fill, dtype=arr.dtype)
    out[: arr.shape[0]] = arr
    return out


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


@numba.njit(cache=True)
def pair_depths(indptr, indices, codes, class_ptr, class_areas):
    """How many moves from area ``b`` it takes to shake off a hypothesis ``h`` of its class.

    ``d(b, h)`` is the fewest moves of a walk from ``b`` that no walk from ``h`` with the same
    classes can follow without merging into it; 0 when ``h`` follows every walk of ``b`` (``h``
    simulates ``b``). ``d = 1`` when some neighbour class of ``b`` is not one of ``h`` (see the
    class bit ``masks``), ``d = 2`` when one move settles it; only pairs with ``d`` 0 or above 2
    are listed: those of ``b`` are ``idx[ptr[b]:ptr[b + 1]]`` (sorted), with ``d`` in ``depth``.
    Computed as simulation refinement with witness counts: a pair leaves in the round after one
    of its moves loses its last following move, so each removal is propagated once.

    Returns ``(masks, ptr, idx, depth)``; ``_depth`` reads ``d`` of any pair from them.
    """
    n = codes.shape[0]
    n_classes = class_ptr.shape[0] - 1
    w = (n_classes + 63) // 64
    masks = np.zeros((n, w), dtype=np.uint64)
    for a in range(n):
        for j in range(indptr[a], indptr[a + 1]):
            c = codes[indices[j]]
            masks[a, c // 64] |= np.uint64(1) << np.uint64(c % 64)
    # two steps away: the classes of the neighbours' neighbours (kept by h if d(b, h) > 2)
    masks2 = np.zeros((n, w), dtype=np.uint64)
    for a in range(n):
        for j in range(indptr[a], indptr[a + 1]):
            masks2[a] |= masks[indices[j]]
    # bucket (c, x): the areas of class c with class x one (x < n_classes) or two steps away
    n_keys = 2 * n_classes
    bucket_ptr = np.zeros(n_classes * n_keys + 1, dtype=np.int64)
    for fill in range(2):
        if fill:
            bucket_ptr = np.cumsum(bucket_ptr)
            bucket = np.empty(bucket_ptr[-1], dtype=np.int64)
            pos = bucket_ptr[:-1].copy()
        for i in range(n):
            a = class_areas[i]
            for x in range(n_keys):
                mk = masks if x < n_classes else masks2
                y = x % n_classes
                if mk[a, y // 64] & (np.uint64(1) << np.uint64(y % 64)):
                    key = codes[a] * n_keys + x
                    if fill:
                        bucket[pos[key]] = a
                        pos[key] += 1
                    else:
                        bucket_ptr[key + 1] += 1
    ptr = np.zeros(n + 1, dtype=np.int64)
    idx = np.empty(16, dtype=np.int64)
    m = 0
    for b in range(n):
        c = codes[b]
        lo, hi = class_ptr[c], class_ptr[c + 1]
        cands = class_areas
        for x in range(n_keys):
            mk = masks if x < n_classes else masks2
            y = x % n_classes
            if mk[b, y // 64] & (np.uint64(1) << np.uint64(y % 64)):
                key = c * n_keys + x
                if bucket_ptr[key + 1] - bucket_ptr[key] < hi - lo or cands is class_areas:
                    lo, hi, cands = bucket_ptr[key], bucket_ptr[key + 1], bucket
        for i in range(lo, hi):
            h = cands[i]
            if h == b or not _covers(masks, h, b) or not _covers(masks2, h, b):
                continue
            if _follows_twice(b, h, masks, indptr, indices, codes):
                if m == idx.shape[0]:
                    idx = _grow(idx, 2 * m, 0)
                idx[m] = h
                m += 1
        ptr[b + 1] = m
    idx = idx[:m].copy()
    owner = np.empty(m, dtype=np.int64)
    slot = np.empty(m + 1, dtype=np.int64)
    slot[0] = 0
    for b in range(n):
        owner[ptr[b] : ptr[b + 1]] = b
        for q in range(ptr[b], ptr[b + 1]):
            slot[q + 1] = slot[q] + indptr[b + 1] - indptr[b]
    # witnesses[slot[q] + i]: moves of h that follow the i-th move of b, for pair q = (b, h)
    witnesses = np.zeros(slot[m], dtype=np.int32)
    depth = np.zeros(m, dtype=np.int64)
    wave = np.empty(16, dtype=np.int64)
    size = 0
    for q in range(m):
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
            if count == 0 and depth[q] == 0:
                depth[q] = 3
                if size == wave.shape[0]:
                    wave = _grow(wave, 2 * size, 0)
                wave[size] = q
                size += 1
    done = 0
    while done < size:
        # pairs removed in round depth[p] take a witness from each pair one move before them
        p = wave[done]
        done += 1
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
                    depth[q] = depth[p] + 1
                    if size == wave.shape[0]:
                        wave = _grow(wave, 2 * size, 0)
                    wave[size] = q
                    size += 1
    return masks, ptr, idx, depth


@numba.njit(cache=True)
def _depth(b, h, masks, ptr, idx, depth):
    """``d(b, h)`` of ``pair_depths`` for two areas of one class (0: never shaken off)."""
    if not _covers(masks, h, b):
        return 1
    q = _find(idx, ptr[b], ptr[b + 1], h)
    return 2 if q < 0 else depth[q]


@numba.njit(cache=True)
def _bound_exceeds(b, hyp, off, length, limit, masks, ptr, idx, depth):
    """Whether some hypothesis needs more than ``limit`` further moves from ``b`` to shake off."""
    for i in range(off, off + length):
        d = _depth(b, hyp[i], masks, ptr, idx, depth)
        if d == 0 or d > limit:
            return True
    return False


@numba.njit(cache=True)
def _signature(arr, off, k):
    """Two 64-bit words with one hashed bit per element: a subset's bits are a subset too."""
    w0 = np.uint64(0)
    w1 = np.uint64(0)
    for i in range(off, off + k):
        bit = (np.uint64(arr[i]) * np.uint64(0x9E3779B97F4A7C15)) >> np.uint64(57)
        if bit < 64:
            w0 |= np.uint64(1) << bit
        else:
            w1 |= np.uint64(1) << (bit - np.uint64(64))
    return w0, w1


@numba.njit(cache=True)
def explore_one(
    start,
    h0,
    indptr,
    indices,
    codes,
    sizes,
    question,
    limit,
    max_states,
    band,
    use_band,
    mark,
    stamp0,
    head,
    tail,
    h2,
    masks,
    pair_ptr,
    pair_idx,
    pair_depth,
    use_bound,
):
    """Search from ``start`` with initial hypotheses ``h0`` (sorted), up to ``limit`` steps.

    With ``use_bound`` (where-was-i only), a state is dropped when some hypothesis needs more
    moves to shake off (``pair_depths``) than ``limit`` leaves, or can never be shaken off. Such a
    state and all its successors could never localise within ``limit``, and no state that could
    is ever dominated by one of them, so the walks found within ``limit`` do not change.
    ``head`` and ``tail`` (-1 per area) and ``h2`` are scratch arrays, left as they were found.

    Returns (status, steps, area, walk, stamp, expanded, bounded): status 1 localised, 0 lost,
    -1 budget exhausted; ``stamp`` is the next free marker stamp for ``mark`` (a scratch array
    of the area count); ``bounded`` tells whether the bound dropped a state or the limit cut the
    search short, so that a larger limit might localise.
    """
    stamp = stamp0
    walk_none = np.empty(0, dtype=np.int64)
    if limit < 1:
        return 0, 0, 0.0, walk_none, stamp, 0, False
    n0 = h0.shape[0]
    if (question == WHERE_WAS_I and n0 == 0) or (question == WHERE_AM_I and n0 == 1):
        w = np.empty(1, dtype=np.int64)
        w[0] = start
        return 1, 1, sizes[start], w, stamp, 0, False
    if use_bound and _bound_exceeds(
        start, h0, 0, n0, limit - 1, masks, pair_ptr, pair_idx, pair_depth
    ):
        return 0, 0, 0.0, walk_none, stamp, 0, True
    cap = 256
    area = np.empty(cap, dtype=np.int64)
    parent = np.empty(cap, dtype=np.int64)
    layer = np.empty(cap, dtype=np.int64)
    ys = np.empty(cap, dtype=np.float64)
    hoff = np.empty(cap, dtype=np.int64)
    hlen = np.empty(cap, dtype=np.int64)
    sig0 = np.empty(cap, dtype=np.uint64)
    sig1 = np.empty(cap, dtype=np.uint64)
    nxt_same = np.full(cap, -1, dtype=np.int64)
    pool = np.empty(max(1024, 4 * n0), dtype=np.int64)
    pool[:n0] = h0
    used = n0
    area[0], parent[0], layer[0], ys[0], hoff[0], hlen[0] = start, -1, 1, sizes[start], 0, n0
    sig0[0], sig1[0] = _signature(h0, 0, n0)
    head[start] = 0
    tail[start] = 0
    count = 1
    lo, hi = 0, 1
    expanded = 0
    bounded = False
    ran_out = False
    status = 0
    n_steps = 0
    best_y = 0.0
    walk = walk_none
    for steps in range(2, limit + 1):
        best_s = -1
        best_b = -1
        best_score = -np.inf
        for s in range(lo, hi):
            expanded += 1
            if expanded > max_states:
                status = -1
                break
            a = area[s]
            for j in range(indptr[a], indptr[a + 1]):
                b = indices[j]
                stamp += 1
                k = _step(pool, hoff[s], hlen[s], codes[b], indptr, indices, codes, mark, stamp, h2)
                y2 = ys[s] if _visited(parent, area, s, b) else ys[s] + sizes[b]
                if (question == WHERE_WAS_I and k == 0) or (question == WHERE_AM_I and k == 1):
                    sc = _score(y2, band, use_band)
                    if best_s < 0 or sc > best_score or (sc == best_score and y2 < best_y):
                        best_s, best_b, best_y, best_score = s, b, y2, sc
                    continue
                if question == WHERE_WAS_I and _contains(h2, k, b):
                    continue
                if best_s >= 0:
                    continue
                if use_bound and _bound_exceeds(
                    b, h2, 0, k, limit - steps, masks, pair_ptr, pair_idx, pair_depth
                ):
                    bounded = True
                    continue
                g0, g1 = _signature(h2, 0, k)
                t = head[b]
                pruned = False
                while t >= 0:
                    if (
                        hlen[t] <= k
                        and (sig0[t] & ~g0) == 0
                        and (sig1[t] & ~g1) == 0
                        and _subset(pool, hoff[t], hlen[t], h2, k)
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
                    area = _grow(area, cap, 0)
                    parent = _grow(parent, cap, 0)
                    layer = _grow(layer, cap, 0)
                    ys = _grow(ys, cap, 0.0)
                    hoff = _grow(hoff, cap, 0)
                    hlen = _grow(hlen, cap, 0)
                    sig0 = _grow(sig0, cap, np.uint64(0))
                    sig1 = _grow(sig1, cap, np.uint64(0))
                    nxt_same = _grow(nxt_same, cap, -1)
                if used + k > pool.shape[0]:
                    pool = _grow(pool, 2 * (used + k), 0)
                pool[used : used + k] = h2[:k]
                area[count], parent[count], layer[count], ys[count] = b, s, steps, y2
                hoff[count], hlen[count] = used, k
                sig0[count], sig1[count] = g0, g1
                used += k
                if head[b] < 0:
                    head[b] = count
                else:
                    nxt_same[tail[b]] = count
                tail[b] = count
                count += 1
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
    if status != 1:
        best_y = 0.0
    return status, n_steps, best_y, walk, stamp, expanded, bounded


@numba.njit(cache=True)
def explore_bounded(
    start,
    h0,
    indptr,
    indices,
    codes,
    sizes,
    max_steps,
    max_states,
    band,
    use_band,
    mark,
    stamp,
    head,
    tail,
    h2,
    masks,
    pair_ptr,
    pair_idx,
    pair_depth,
):
    """Where-was-i ``explore_one`` with the bound, under growing step limits up to ``max_steps``.

    A limit of at least the fewest localising steps finds the same walk as the full search, and
    a smaller one finds none, so the first limit that localises gives the full search's answer.
    Each limit is searched with the whole budget (its states are a subset of the full search's).
    The limit starts at 1 + the start's largest pair depth (the step limit if that is over half of
    it) and grows by 1 while the work at least doubles per limit, else by a doubling stride.
    """
    limit = 2
    for i in range(h0.shape[0]):
        d = _depth(start, h0[i], masks, pair_ptr, pair_idx, pair_depth)
        if d == 0:
            return 0, 0, 0.0, np.empty(0, dtype=np.int64), stamp
        limit = max(limit, d + 1)
    limit = max_steps if 2 * limit > max_steps else limit
    stride = 1
    previous = 0
    while True:
        st, n_steps, y, walk, stamp, expanded, bounded = explore_one(
            start,
            h0,
            indptr,
            indices,
            codes,
            sizes,
            WHERE_WAS_I,
            limit,
            max_states,
            band,
            use_band,
            mark,
            stamp,
            head,
            tail,
            h2,
            masks,
            pair_ptr,
            pair_idx,
            pair_depth,
            True,
        )
        if st != 0 or not bounded or limit >= max_steps:
            return st, n_steps, y, walk, stamp
        if expanded < 2 * previous:
            stride *= 2
        previous = expanded
        limit = min(max_steps, limit + stride)


@numba.njit(cache=True)
def explore_many(
    starts,
    class_ptr,
    class_areas,
    indptr,
    indices,
    codes,
    sizes,
    question,
    max_steps,
    max_states,
    band,
    use_band,
    use_bound,
    quick_states,
):
    """``explore_one`` for each distinct start; initial hypotheses from the class lists.

    ``class_areas[class_ptr[c]:class_ptr[c + 1]]`` are the areas of class ``c``, sorted.
    With ``use_bound`` (where-was-i), a start whose plain search expands more than
    ``quick_states`` states is searched again by ``explore_bounded``, with the pair depths
    computed once, when first needed.
    Returns status, steps, area per start, and the walks concatenated with their offsets.
    """
    m = starts.shape[0]
    n = sizes.shape[0]
    status = np.zeros(m, dtype=np.int64)
    steps = np.zeros(m, dtype=np.int64)
    area = np.zeros(m, dtype=np.float64)
    walk_ptr = np.zeros(m + 1, dtype=np.int64)
    walks = np.empty(16 * m + 16, dtype=np.int64)
    mark = np.zeros(n, dtype=np.int64)
    head = np.full(n, -1, dtype=np.int64)
    tail = np.full(n, -1, dtype=np.int64)
    h2 = np.empty(n, dtype=np.int64)
    masks = np.zeros((1, 1), dtype=np.uint64)
    pair_ptr = np.zeros(1, dtype=np.int64)
    pair_idx = np.zeros(0, dtype=np.int64)
    pair_depth = np.zeros(0, dtype=np.int64)
    have_pairs = False
    bounded = use_bound and question == WHERE_WAS_I
    quick = min(max_states, quick_states) if bounded else max_states
    stamp = 0
    for i in range(m):
        s = starts[i]
        c = codes[s]
        same = class_areas[class_ptr[c] : class_ptr[c + 1]]
        if question == WHERE_WAS_I:
            h0 = np.empty(same.shape[0] - 1, dtype=np.int64)
            k = 0
            for a in same:
                if a != s:
                    h0[k] = a
                    k += 1
        else:
            h0 = same.copy()
        st, n_steps, y, walk, stamp, _, _ = explore_one(
            s,
            h0,
            indptr,
            indices,
            codes,
            sizes,
            question,
            max_steps,
            quick,
            band,
            use_band,
            mark,
            stamp,
            head,
            tail,
            h2,
            masks,
            pair_ptr,
            pair_idx,
            pair_depth,
            False,
        )
        if bounded and st < 0 and quick < max_states:
            if not have_pairs:
                masks, pair_ptr, pair_idx, pair_depth = pair_depths(
                    indptr, indices, codes, class_ptr, class_areas
                )
                have_pairs = True
            st, n_steps, y, walk, stamp = explore_bounded(
                s,
                h0,
                indptr,
                indices,
                codes,
                sizes,
                max_steps,
                max_states,
                band,
                use_band,
                mark,
                stamp,
                head,
                tail,
                h2,
                masks,
                pair_ptr,
                pair_idx,
                pair_depth,
            )
        status[i], steps[i], area[i] = st, n_steps, y
        end = walk_ptr[i] + walk.shape[0]
        if end > walks.shape[0]:
            walks = _grow(walks, 2 * end, 0)
        walks[walk_ptr[i] : end] = walk
        walk_ptr[i + 1] = end
    return status, steps, area, walks, walk_ptr
