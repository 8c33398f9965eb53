"""Shortest paths on the 8-connected grid: Dijkstra with a bucket queue, exact.

:func:`octile_search` and :func:`weighted_search` are Dijkstra's algorithm
with a bucket queue of bucket width 1. Every edge costs at least 1, so a
cell in the lowest non-empty bucket already has its final distance: no cell
of the same bucket can improve it, and the bucket is settled in any order.
Unweighted (octile) distances are kept exactly as counts ``(a, b)`` of
straight and diagonal moves, ``d = a + b * sqrt 2`` rounded once: equal path
lengths are equal floats, whatever the search order.

Written by hand: scipy's general Dijkstra (kept as the tests' oracle in
:mod:`swarmpath.search.oracle`) needs a sparse graph built first and takes
10-20 times as long on a 1024 x 1024 grid.
"""

from __future__ import annotations

import time

import numpy as np
from numba import njit

from ..cells import SQRT2
from ..stop import NEVER, Chunks, current_stop
from .grids import padded
from .heap import pop, push
from .rows import by_rows

QUEUED, SETTLED, WALL = 1, 2, 3
#: ``dist`` value of a wall cell in :func:`octile_search` (settled cells hold <= -1).
WALL_MARK = -0.5
_LOW32 = (1 << 32) - 1


@njit(cache=True, nogil=True)
def _grow(buckets, row, cnt):
    nb, cap = buckets.shape
    if cnt < cap:
        return buckets
    bigger = np.empty((nb, 2 * cap), dtype=buckets.dtype)
    bigger[:, :cap] = buckets
    return bigger


@njit(cache=True, nogil=True)
def _init_rows(y0, y1, mask, w2, dist):
    w = mask.shape[1]
    if y0 == 0:
        for x in range(w2):
            dist[x] = WALL_MARK
    if y1 == mask.shape[0]:
        for x in range(w2):
            dist[(y1 + 1) * w2 + x] = WALL_MARK
    for y in range(y0, y1):
        base = (y + 1) * w2
        dist[base] = WALL_MARK
        dist[base + w2 - 1] = WALL_MARK
        for x in range(w):
            dist[base + x + 1] = np.inf if mask[y, x] else WALL_MARK


def search_grid(passable: np.ndarray) -> np.ndarray:
    """float64 ``((H + 2) * (W + 2),)``: the flattened padded grid :func:`octile_search`
    starts from: ``inf`` on passable cells, ``WALL_MARK`` elsewhere and on the border."""
    passable = np.ascontiguousarray(passable, dtype=bool)
    h, w = passable.shape
    dist = np.empty((h + 2) * (w + 2), dtype=np.float64)
    by_rows(_init_rows, h, h * w, passable, w + 2, dist)
    return dist


@njit(cache=True, nogil=True)
def octile_search(dist, corners, w2, src, target, min_count, diag, cap):
    """Bucket-queue Dijkstra over a padded grid, move costs 1 and sqrt 2, exact.

    Cells are flat indices ``y * w2 + x`` of the grid padded by one cell of
    wall. A cell of distance ``d`` sits in bucket ``floor(d)``; a straight move
    from bucket ``k`` lands in bucket ``k + 1``, a diagonal one in ``k + 1`` or
    ``k + 2``, so three rotating buckets of ``cap`` cells each suffice.

    Parameters
    ----------
    dist : float64 (N,)
        ``inf`` on passable cells, ``WALL_MARK`` (< 0) elsewhere (see
        :func:`search_grid`). On return a settled cell holds ``-(d + 1)`` (<= -1),
        a reached but unsettled one its tentative ``d``.
    corners : uint8 (N,)
        1 where a diagonal move may pass beside the cell (no corner cutting).
    w2 : int
        Padded width ``W + 2``.
    src, target : int
        Flat cells; the search stops once ``target`` is settled (-1: never).
    min_count : int
        Stop at the end of a bucket once this many cells are settled (0: never):
        then every cell nearer than the next bucket is settled.
    diag : int32 (N,)
        On return the number ``b`` of diagonal moves of every settled cell; with
        ``a = round(d - b * sqrt 2)`` straight moves its distance is exactly
        ``a + b * sqrt 2``, rounded once.
    cap : int
        Capacity of a bucket.

    Returns
    -------
    int
        Number of settled cells, or -1 when a bucket overflowed (search again
        with a larger ``cap``).
    """
    buf, state = octile_begin(dist, diag, src, cap)
    return octile_resume(dist, corners, w2, src, target, min_count, diag, cap, buf, state, 0)


@njit(cache=True, nogil=True)
def octile_begin(dist, diag, src, cap):
    """The state of an :func:`octile_search` from ``src`` before its first bucket: ``(buf, state)``,
    the three buckets and ``state`` int64 ``[o0, o1, o2, c0, c1, c2, settled, k]`` (the buckets'
    offsets and counts, the cells settled, the current bucket)."""
    buf = np.empty(3 * cap, dtype=np.uint64)
    dist[src] = 0.0
    diag[src] = 0
    buf[0] = np.uint64(src)
    state = np.array([0, cap, 2 * cap, 1, 0, 0, 0, 0], dtype=np.int64)
    return buf, state


#: What :func:`octile_resume` returns when it paused (the search goes on with another call).
PAUSED = -2


@njit(cache=True, nogil=True)
def octile_resume(dist, corners, w2, src, target, min_count, diag, cap, buf, state, buckets):
    """Go on with the search of :func:`octile_begin`'s state for ``buckets`` more buckets at most (0:
    to the end). Returns what :func:`octile_search` returns, or :data:`PAUSED` when the pause came
    first (the state in ``dist``, ``diag``, ``buf``, ``state``); a search run in pauses settles the
    same cells at the same distances as one call."""
    W = np.uint64(w2)
    inc = np.uint64(1)
    o0 = np.uint64(state[0])
    o1 = np.uint64(state[1])
    o2 = np.uint64(state[2])
    lim = np.uint64(cap - 8)
    tgt = np.uint64(src if target < 0 else target)
    has_target = target >= 0
    c0 = np.uint64(state[3])
    c1 = np.uint64(state[4])
    c2 = np.uint64(state[5])
    settled = state[6]
    k = state[7]
    until = k + buckets if buckets > 0 else -1
    while c0 + c1 > 0:
        if k == until:
            state[0] = np.int64(o0)
            state[1] = np.int64(o1)
            state[2] = np.int64(o2)
            state[3] = np.int64(c0)
            state[4] = np.int64(c1)
            state[5] = np.int64(c2)
            state[6] = settled
            state[7] = k
            return PAUSED
        i = np.uint64(0)
        while i < c0:
            u = buf[o0 + i]
            i += inc
            du = dist[u]
            if du < 0:  # settled already: a stale entry
                continue
            dist[u] = -(du + 1.0)
            settled += 1
            if has_target and u == tgt:
                return settled
            bs = diag[u]
            bd = bs + 1
            a = int(du - bs * SQRT2 + 0.5)
            ds = float(a + 1) + float(bs) * SQRT2
            dd = float(a) + float(bd) * SQRT2
            un = u - W
            us = u + W
            cn = corners[un] != 0
            ce = corners[u + inc] != 0
            cs = corners[us] != 0
            cw = corners[u - inc] != 0
            # straight moves: bucket k + 1
            v = un
            if ds < dist[v]:
                dist[v] = ds
                diag[v] = bs
                buf[o1 + c1] = v
                c1 += inc
            v = u + inc
            if ds < dist[v]:
                dist[v] = ds
                diag[v] = bs
                buf[o1 + c1] = v
                c1 += inc
            v = us
            if ds < dist[v]:
                dist[v] = ds
                diag[v] = bs
                buf[o1 + c1] = v
                c1 += inc
            v = u - inc
            if ds < dist[v]:
                dist[v] = ds
                diag[v] = bs
                buf[o1 + c1] = v
                c1 += inc
            # diagonal moves: bucket k + 1 or k + 2, both orthogonal cells free
            near = int(dd) == k + 1
            od = o1 if near else o2
            cd = c1 if near else c2
            if cn and ce:
                v = un + inc
                if dd < dist[v]:
                    dist[v] = dd
                    diag[v] = bd
                    buf[od + cd] = v
                    cd += inc
            if cs and ce:
                v = us + inc
                if dd < dist[v]:
                    dist[v] = dd
                    diag[v] = bd
                    buf[od + cd] = v
                    cd += inc
            if cs and cw:
                v = us - inc
                if dd < dist[v]:
                    dist[v] = dd
                    diag[v] = bd
                    buf[od + cd] = v
                    cd += inc
            if cn and cw:
                v = un - inc
                if dd < dist[v]:
                    dist[v] = dd
                    diag[v] = bd
                    buf[od + cd] = v
                    cd += inc
            if near:
                c1 = cd
            else:
                c2 = cd
            if c1 >= lim or c2 >= lim:
                return -1
        if min_count > 0 and settled >= min_count:
            break
        o0, o1, o2 = o1, o2, o0
        c0 = c1
        c1 = c2
        c2 = np.uint64(0)
        k += 1
    return settled


@njit(cache=True, inline="always")
def settled_moves(dist, diag, j):
    """``(a, b)``: straight and diagonal moves of the settled cell ``j``."""
    b = diag[j]
    return int(-dist[j] - 1.0 - b * SQRT2 + 0.5), b


@njit(cache=True)
def settled_distances(dist, diag, cells):
    """The distances of the settled flat cells ``cells`` of an :func:`octile_search`
    (what :func:`octile_distances` gives them)."""
    out = np.empty(cells.shape[0], dtype=np.float64)
    for q in range(cells.shape[0]):
        a, b = settled_moves(dist, diag, cells[q])
        out[q] = float(a) + float(b) * SQRT2
    return out


@njit(cache=True, nogil=True)
def _octile_rows(y0, y1, dist, diag, w2):
    """Settled cells of rows ``y0..y1`` to their distance, every other cell to inf, in place."""
    for y in range(y0 + 1, y1 + 1):
        for j in range(y * w2 + 1, y * w2 + w2 - 1):
            if dist[j] <= -1.0:
                a, b = settled_moves(dist, diag, j)
                dist[j] = float(a) + float(b) * SQRT2
            else:
                dist[j] = np.inf


@njit(cache=True, nogil=True)
def weighted_search(state, vic, w2, src, vcost, dist):
    """Dijkstra with vicinity costs over a padded grid (``state`` as in :func:`octile_search`,
    corners = passable cells). A move costs ``base + vcost * (v_u + v_v) / 2``
    (``base`` 1 or sqrt 2, ``v`` 1 on vicinity cells), summed in path order.

    A bucket queue of width 1 when the largest move cost is small, a binary
    heap otherwise; ``dist`` (float64 (N,)) holds the distances on return.
    """
    offs = np.array([-w2, -w2 + 1, 1, w2 + 1, w2, w2 - 1, -1, -w2 - 1], dtype=np.int64)
    use_heap = SQRT2 + vcost >= 15.0  # a move costs up to SQRT2 + vcost: over 16 buckets, the heap
    nbk = 1 if use_heap else int(SQRT2 + vcost) + 2  # (tested before the cast: a huge vcost overflows int64)
    dist[src] = 0.0
    state[src] = QUEUED
    if use_heap:
        hd = np.empty(1024, dtype=np.float64)
        hv = np.empty(1024, dtype=np.int64)
        hn = push(hd, hv, 0, 0.0, src)
        buckets = np.empty((1, 1), dtype=np.int64)
        cnt = np.zeros(1, dtype=np.int64)
    else:
        buckets = np.empty((nbk, 1024), dtype=np.int64)
        cnt = np.zeros(nbk, dtype=np.int64)
        buckets[0, 0] = src
        cnt[0] = 1
        hd = np.empty(1, dtype=np.float64)
        hv = np.empty(1, dtype=np.int64)
        hn = 0
    live = 1
    k = 0
    while live > 0:
        b = k % nbk
        i = 0
        while True:
            if use_heap:
                if hn == 0:
                    break
                u, hn = pop(hd, hv, hn)
                live -= 1
            else:
                if i >= cnt[b]:
                    break
                u = buckets[b, i]
                i += 1
            if state[u] == SETTLED:
                continue
            state[u] = SETTLED
            du = dist[u]
            vu = float(vic[u])
            pn = state[u - w2] != WALL
            pe = state[u + 1] != WALL
            ps = state[u + w2] != WALL
            pw = state[u - 1] != WALL
            for m in range(8):
                v = u + offs[m]
                sv = state[v]
                if sv >= SETTLED:
                    continue
                if m & 1:
                    if m == 1:
                        ok = pn and pe
                    elif m == 3:
                        ok = ps and pe
                    elif m == 5:
                        ok = ps and pw
                    else:
                        ok = pn and pw
                    if not ok:
                        continue
                    c = SQRT2
                else:
                    c = 1.0
                c = c + vcost * (vu + float(vic[v])) / 2
                nd = du + c
                if sv == QUEUED and not nd < dist[v]:
                    continue
                dist[v] = nd
                state[v] = QUEUED
                if use_heap:
                    if hn == hd.shape[0]:
                        hd2 = np.empty(2 * hn, dtype=np.float64)
                        hv2 = np.empty(2 * hn, dtype=np.int64)
                        hd2[:hn] = hd
                        hv2[:hn] = hv
                        hd, hv = hd2, hv2
                    hn = push(hd, hv, hn, nd, v)
                else:
                    nb = int(nd) % nbk
                    if cnt[nb] == buckets.shape[1]:
                        buckets = _grow(buckets, nb, cnt[nb])
                    buckets[nb, cnt[nb]] = v
                    cnt[nb] += 1
                live += 1
        if use_heap:
            break
        live -= cnt[b]
        cnt[b] = 0
        k += 1


@njit(cache=True, nogil=True)
def _weighted_rows(y0, y1, state, dist, w2, out):
    w = out.shape[1]
    for y in range(y0, y1):
        base = (y + 1) * w2 + 1
        for x in range(w):
            j = base + x
            out[y, x] = dist[j] if state[j] == SETTLED else np.inf


@njit(cache=True, nogil=True)
def octile_walk_back(dist, corners, diag, w2, src, dst):
    """The cells (flat padded indices, ``src`` first) of a shortest path found by
    :func:`octile_search` from ``src`` to the settled ``dst``: from each cell the
    first neighbour (clockwise from north) that is settled exactly one move nearer."""
    offs = np.array([-w2, -w2 + 1, 1, w2 + 1, w2, w2 - 1, -1, -w2 - 1], dtype=np.int64)
    a, b = settled_moves(dist, diag, dst)
    out = np.empty(a + b + 1, dtype=np.int64)
    n = 0
    u = dst
    out[n] = u
    n += 1
    while u != src:
        au, bu = settled_moves(dist, diag, u)
        nxt = -1
        for m in range(8):
            v = u + offs[m]
            if not dist[v] <= -1.0:
                continue
            av, bv = settled_moves(dist, diag, v)
            if m & 1:
                if corners[u + offs[(m + 7) % 8]] == 0 or corners[u + offs[(m + 1) % 8]] == 0:
                    continue
                if av != au or bv + 1 != bu:
                    continue
            elif av + 1 != au or bv != bu:
                continue
            nxt = v
            break
        u = nxt
        out[n] = u
        n += 1
    return out[:n][::-1].copy()


def run_octile_search(passable: np.ndarray, src: int, target: int = -1, min_count: int = 0,
                      corners: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """:func:`octile_search` from flat padded cell ``src`` over ``passable`` ``(H, W)``;
    returns ``(dist, diag, corners)`` (flat padded), growing the buckets until they fit. Under a
    run's stop (:func:`swarmpath.stop.current_stop`) the search goes in chunks of buckets with
    the stop checked between two."""
    h, w = passable.shape
    cor = padded(passable if corners is None else corners).reshape(-1)
    cap = 8 * (h + w) + 4096
    stop = current_stop()
    while True:
        dist = search_grid(passable)
        diag = np.empty(dist.shape, dtype=np.int32)
        if stop is NEVER:
            done = octile_search(dist, cor, w + 2, src, target, min_count, diag, cap)
        else:  # in chunks of buckets, the run's stop checked between two
            buf, state = octile_begin(dist, diag, src, cap)
            chunks = Chunks(first=64)
            while True:
                size, t = chunks.size, time.perf_counter()
                done = octile_resume(dist, cor, w + 2, src, target, min_count, diag, cap, buf, state, size)
                if done != PAUSED:
                    break
                chunks.done(size, time.perf_counter() - t)
                stop.check()
        if done >= 0:
            return dist, diag, cor
        cap *= 4


def octile_distances(dist: np.ndarray, diag: np.ndarray, shape: tuple[int, int]) -> np.ndarray:
    """The distances ``(H, W)`` of the settled cells of an :func:`octile_search`, inf
    elsewhere: converted in place, returned as a view into the padded ``dist``."""
    h, w = shape
    by_rows(_octile_rows, h, h * w, dist, diag, w + 2)
    return dist.reshape(h + 2, w + 2)[1:-1, 1:-1]


def weighted_distances(state: np.ndarray, dist: np.ndarray, shape: tuple[int, int]) -> np.ndarray:
    """``(H, W)`` float distances of the settled cells of a :func:`weighted_search`, inf elsewhere."""
    h, w = shape
    out = np.empty((h, w), dtype=np.float64)
    by_rows(_weighted_rows, h, h * w, state, dist, w + 2, out)
    return out


