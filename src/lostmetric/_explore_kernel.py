"""Compiled breadth-first localisation search (numba), the fast twin of
``lostmetric.localisation.explore_path_reference``.

Hypothesis sets are sorted arrays of area indices kept in one growing pool, so the cost of a
state is proportional to its hypotheses, not to the map. A state's visited areas are those on its
chain of parents. States at the same area are chained in insertion order for dominance checks.
"""

from __future__ import annotations

import math

import numba
import numpy as np

WHERE_WAS_I = 0
WHERE_AM_I = 1


@numba.njit(cache=True)
def _score(y, band, use_band):
    if not use_band:
        return -y
    omega, t_w, lam, t_l = band[0], band[1], band[2], band[3]
    if y < t_w:
        return math.exp(-omega * (t_w - y))
    if y > t_l:
        return math.exp(-lam * (y - t_l))
    return 1.0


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
def _follows(b, h, k, ptr, idx, depth, indptr, indices, codes):
    """Whether every move from ``b`` has a same-class move from ``h`` that merges with it or
    whose pair is still in the relation after round ``k - 1``."""
    for j in range(indptr[b], indptr[b + 1]):
        b2 = indices[j]
        c = codes[b2]
        found = False
        for jj in range(indptr[h], indptr[h + 1]):
            h2 = indices[jj]
            if h2 == b2:
                found = True
                break
            if codes[h2] == c:
                q = _find(idx, ptr[b2], ptr[b2 + 1], h2)
                if q >= 0 and (depth[q] == 0 or depth[q] == k):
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
    simulates ``b``). Pairs with ``d = 1`` (some neighbour class of ``b`` is not one of ``h``)
    are not listed. Returns ``(ptr, idx, depth)``: the listed ``h`` of ``b`` are
    ``idx[ptr[b]:ptr[b + 1]]`` (sorted) with their ``d`` in ``depth``. Computed by rounds of
    simulation refinement, each round re-checking only the pairs next to those just removed.
    """
    n = codes.shape[0]
    n_classes = class_ptr.shape[0] - 1
    w = (n_classes + 63) // 64
    masks = np.zeros((n, w), dtype=np.uint64)
    for a in range(n):
        for j in range(indptr[a], indptr[a + 1]):
            c = codes[indices[j]]
            masks[a, c // 64] |= np.uint64(1) << np.uint64(c % 64)
    ptr = np.zeros(n + 1, dtype=np.int64)
    for fill in range(2):
        if fill:
            ptr = np.cumsum(ptr)
            idx = np.empty(ptr[n], dtype=np.int64)
            pos = ptr[:-1].copy()
        for c in range(n_classes):
            for i in range(class_ptr[c], class_ptr[c + 1]):
                b = class_areas[i]
                for j in range(class_ptr[c], class_ptr[c + 1]):
                    h = class_areas[j]
                    if h == b:
                        continue
                    ok = True
                    for word in range(w):
                        if masks[b, word] & ~masks[h, word]:
                            ok = False
                            break
                    if ok:
                        if fill:
                            idx[pos[b]] = h
                            pos[b] += 1
                        else:
                            ptr[b + 1] += 1
    m = idx.shape[0]
    owner = np.empty(m, dtype=np.int64)
    for b in range(n):
        owner[ptr[b] : ptr[b + 1]] = b
    depth = np.zeros(m, dtype=np.int64)
    queued = np.zeros(m, dtype=np.int64)
    work = np.arange(m)
    k = 2
    while work.shape[0]:
        removed = np.empty(work.shape[0], dtype=np.int64)
        r = 0
        for p in work:
            if not _follows(owner[p], idx[p], k, ptr, idx, depth, indptr, indices, codes):
                depth[p] = k
                removed[r] = p
                r += 1
        k += 1
        nxt = np.empty(16, dtype=np.int64)
        t = 0
        for i in range(r):
            b2, h2 = owner[removed[i]], idx[removed[i]]
            for j in range(indptr[b2], indptr[b2 + 1]):
                b = indices[j]
                c = codes[b]
                for jj in range(indptr[h2], indptr[h2 + 1]):
                    h = indices[jj]
                    if codes[h] != c or h == b:
                        continue
                    q = _find(idx, ptr[b], ptr[b + 1], h)
                    if q >= 0 and depth[q] == 0 and queued[q] != k:
                        queued[q] = k
                        if t == nxt.shape[0]:
                            nxt = _grow(nxt, 2 * t, 0)
                        nxt[t] = q
                        t += 1
        work = np.sort(nxt[:t])
    return ptr, idx, depth


@numba.njit(cache=True)
def _bound_exceeds(b, hyp, off, length, limit, ptr, idx, depth):
    """Whether some hypothesis needs more than ``limit`` further moves from ``b`` to shake off."""
    for i in range(off, off + length):
        q = _find(idx, ptr[b], ptr[b + 1], hyp[i])
        if q >= 0 and (depth[q] == 0 or depth[q] > limit):
            return True
    return False


@numba.njit(cache=True)
def explore_one(
    start,
    h0,
    indptr,
    indices,
    codes,
    sizes,
    question,
    max_steps,
    max_states,
    band,
    use_band,
    mark,
    stamp0,
    pair_ptr,
    pair_idx,
    pair_depth,
    use_bound,
):
    """Search from ``start`` with initial hypotheses ``h0`` (sorted).

    With ``use_bound`` (where-was-i only), a state is dropped when some hypothesis needs more
    moves to shake off (``pair_depths``) than the step limit leaves, or can never be shaken off.
    Such a state and all its successors could never localise in time, so the walks found do not
    change; only fewer states are expanded.

    Returns (status, steps, area, walk, stamp): status 1 localised, 0 lost, -1 budget exhausted;
    ``stamp`` is the next free marker stamp for ``mark`` (a scratch array of the area count).
    """
    stamp = stamp0
    walk_none = np.empty(0, dtype=np.int64)
    if max_steps < 1:
        return 0, 0, 0.0, walk_none, stamp
    n0 = h0.shape[0]
    if (question == WHERE_WAS_I and n0 == 0) or (question == WHERE_AM_I and n0 == 1):
        w = np.empty(1, dtype=np.int64)
        w[0] = start
        return 1, 1, sizes[start], w, stamp
    if use_bound and _bound_exceeds(
        start, h0, 0, n0, max_steps - 1, pair_ptr, pair_idx, pair_depth
    ):
        return 0, 0, 0.0, walk_none, stamp
    n = sizes.shape[0]
    cap = 256
    area = np.empty(cap, dtype=np.int64)
    parent = np.empty(cap, dtype=np.int64)
    layer = np.empty(cap, dtype=np.int64)
    ys = np.empty(cap, dtype=np.float64)
    hoff = np.empty(cap, dtype=np.int64)
    hlen = np.empty(cap, dtype=np.int64)
    nxt_same = np.full(cap, -1, dtype=np.int64)
    head = np.full(n, -1, dtype=np.int64)
    tail = np.full(n, -1, dtype=np.int64)
    pool = np.empty(max(1024, 4 * n0), dtype=np.int64)
    pool[:n0] = h0
    used = n0
    area[0], parent[0], layer[0], ys[0], hoff[0], hlen[0] = start, -1, 1, sizes[start], 0, n0
    head[start] = 0
    tail[start] = 0
    count = 1
    lo, hi = 0, 1
    expanded = 0
    h2 = np.empty(n, dtype=np.int64)
    for steps in range(2, max_steps + 1):
        best_s = -1
        best_b = -1
        best_y = 0.0
        best_score = -np.inf
        for s in range(lo, hi):
            expanded += 1
            if expanded > max_states:
                return -1, 0, 0.0, walk_none, stamp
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
                    b, h2, 0, k, max_steps - steps, pair_ptr, pair_idx, pair_depth
                ):
                    continue
                t = head[b]
                pruned = False
                while t >= 0:
                    if _subset(pool, hoff[t], hlen[t], h2, k):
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
                    nxt_same = _grow(nxt_same, cap, -1)
                if used + k > pool.shape[0]:
                    pool = _grow(pool, 2 * (used + k), 0)
                pool[used : used + k] = h2[:k]
                area[count], parent[count], layer[count], ys[count] = b, s, steps, y2
                hoff[count], hlen[count] = used, k
                used += k
                if head[b] < 0:
                    head[b] = count
                else:
                    nxt_same[tail[b]] = count
                tail[b] = count
                count += 1
        if best_s >= 0:
            walk = np.empty(steps, dtype=np.int64)
            walk[steps - 1] = best_b
            s = best_s
            for i in range(steps - 2, -1, -1):
                walk[i] = area[s]
                s = parent[s]
            return 1, steps, best_y, walk, stamp
        if count == hi:
            return 0, 0, 0.0, walk_none, stamp
        lo, hi = hi, count
    return 0, 0, 0.0, walk_none, stamp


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
    pair_ptr,
    pair_idx,
    pair_depth,
    use_bound,
):
    """``explore_one`` for each distinct start; initial hypotheses from the class lists.

    ``class_areas[class_ptr[c]:class_ptr[c + 1]]`` are the areas of class ``c``, sorted.
    Returns status, steps, area per start, and the walks concatenated with their offsets.
    """
    m = starts.shape[0]
    status = np.zeros(m, dtype=np.int64)
    steps = np.zeros(m, dtype=np.int64)
    area = np.zeros(m, dtype=np.float64)
    walk_ptr = np.zeros(m + 1, dtype=np.int64)
    walks = np.empty(16 * m + 16, dtype=np.int64)
    mark = np.zeros(sizes.shape[0], dtype=np.int64)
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
        st, n_steps, y, walk, stamp = explore_one(
            s,
            h0,
            indptr,
            indices,
            codes,
            sizes,
            question,
            max_steps,
            max_states,
            band,
            use_band,
            mark,
            stamp,
            pair_ptr,
            pair_idx,
            pair_depth,
            use_bound,
        )
        status[i], steps[i], area[i] = st, n_steps, y
        end = walk_ptr[i] + walk.shape[0]
        if end > walks.shape[0]:
            walks = _grow(walks, 2 * end, 0)
        walks[walk_ptr[i] : end] = walk
        walk_ptr[i + 1] = end
    return status, steps, area, walks, walk_ptr
