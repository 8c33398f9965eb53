"""Dijkstra with a bucket queue over a padded flat array of any dimension.

The moves are the table of :func:`swarmpath.cells.move_table` for the array's
dimension (8 neighbours of a cell in 2D, 26 of a voxel in 3D; cost 1, sqrt 2,
sqrt 3), read from a table rather than unrolled. Every move costs at least 1,
so a cell in the lowest non-empty bucket ``[k, k + 1)`` already has its final
distance: a move from bucket ``k`` lands in bucket ``k + 1`` or ``k + 2``, and
four rotating buckets hold the queue. A move is legal when every cell of the
box it spans is free (no corner cutting); its box offsets are a table (``box``,
``box_len``) built once per array (:func:`move_offsets`).

Cells are flat indices of the array padded by one cell of wall on every side,
``sum((c[a] + 1) * stride[a])`` with the padded strides x first
(:func:`~swarmpath.kernels.grids.padded_strides`: ``(y + 1) (X + 2) + x + 1`` in 2D,
``((z + 1) (Y + 2) + y + 1) (X + 2) + x + 1`` in 3D), kept as int32 in the
buckets (2**31 cells, far above the 512^3 voxels allowed).

The grid planners' 2D distances come from :mod:`swarmpath.kernels.search`, which
unrolls the 8 moves and keeps exact move counts (equal lengths equal floats);
this search adds float costs, so its 2D distances agree with those to 1e-9.
Volumes are searched here (:func:`swarmpath.search.geodesic.voxel_distance`).
Written by hand: scipy's Dijkstra (the oracle of :mod:`swarmpath.search.geodesic`)
needs the neighbour graph built first and takes minutes on 256^3.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from .grids import box_offsets, padded_strides
from .sync import _atomic_fetch_add, _atomic_min, _ctz, barrier

from ..cells import move_table

#: ``dist`` of a wall cell (padding or blocked): negative, so that no move improves it.
WALL_DIST = -1.0
NBUCKETS = 4  # a power of two: bucket k is k & (NBUCKETS - 1)


def move_offsets(dims) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """``(offset, cost, box, box_len)`` of :func:`~swarmpath.cells.move_table` in the padded array
    of ``dims`` (cell order: ``(X, Y)`` or ``(X, Y, Z)``).

    ``offset[m]`` is the flat step of move ``m``, ``cost[m]`` its length;
    ``box[m, :box_len[m]]`` the flat offsets of the cells its box spans besides the
    start (the target included, last).

    >>> offset, cost, box, box_len = move_offsets((4, 3))
    >>> offset[1:3].tolist(), box[2, :box_len[2]].tolist()   # north, north-east (its box: east, north, itself)
    ([-6, -5], [1, -6, -5])
    """
    moves, cost = move_table(len(dims))
    strides = padded_strides(dims)
    box, box_len = box_offsets(moves, strides)  # x fastest, the target last
    return (moves @ strides).astype(np.int64), cost.astype(np.float64), box, box_len


def box_moves(dims: int) -> np.ndarray:
    """``need`` int64 ``(3**dims,)``: bit ``m'`` of ``need[m]`` is set when the cell of move ``m'``
    of :func:`~swarmpath.cells.move_table` is in the box move ``m`` spans (besides the start;
    the target included): the move is legal from a cell when all those neighbours are free.

    >>> [m for m in range(9) if box_moves(2)[2] >> m & 1]   # north-east: north, north-east, east
    [1, 2, 3]
    """
    moves, _ = move_table(dims)
    index = {tuple(v): i for i, v in enumerate(moves.tolist())}
    need = np.zeros(len(moves), dtype=np.int64)
    for m, d in enumerate(moves.tolist()):
        for other, k in index.items():
            if k and all(o in (0, v) for o, v in zip(other, d)):
                need[m] |= 1 << k
    return need


@njit(cache=True, nogil=True, inline="always")
def box_free(corners, u, m, box, box_len):
    """Whether the cells that move ``m`` from flat cell ``u`` spans besides its target are all
    ``corners`` (the target, the last box cell, is the caller's to test)."""
    for j in range(box_len[m] - 1):
        if corners[u + box[m, j]] == 0:
            return False
    return True


#: ``settled`` of a cell: not yet settled, settled, a wall (never entered).
OPEN, SETTLED, WALL = 0, 1, 2


@njit(cache=True, nogil=True, inline="always")
def _sizes(shape):
    """``(size, pstride)`` int64 ``(dim,)`` of an array of ``shape`` (array order): its sizes and
    its padded strides, x first."""
    dim = len(shape)
    size = np.empty(dim, dtype=np.int64)
    pstride = np.empty(dim, dtype=np.int64)
    step = 1
    for a in range(dim):
        size[a] = shape[dim - 1 - a]
        pstride[a] = step
        step *= size[a] + 2
    return size, pstride


@njit(cache=True, nogil=True, inline="always")
def _line_start(line, size, pstride):
    """The padded flat index of the first cell of line ``line`` (the lines of x, in array order)."""
    f = pstride[0]
    rest = line
    for a in range(1, size.shape[0]):
        f += (rest % size[a] + 1) * pstride[a]
        rest //= size[a]
    return f


@njit(cache=True, nogil=True)
def init_padded_slabs(o0, o1, passable, corners, dist, cor, settled):
    """:func:`init_padded` for the indices ``o0 .. o1 - 1`` of the outermost axis of ``passable``
    (and the padding next to an end of it), so that threads can share the pass
    (:func:`swarmpath.kernels.rows.by_rows`). An empty ``cor`` or ``settled`` is not written (the
    threads' search keeps neither)."""
    size, pstride = _sizes(passable.shape)
    dim = size.shape[0]
    xs = size[0]
    outer = size[dim - 1]
    slab = pstride[dim - 1]
    per = 1  # lines a slab
    for a in range(1, dim - 1):
        per *= size[a]
    flat_pass = passable.reshape(passable.size)
    flat_cor = corners.reshape(corners.size)
    marks = settled.shape[0] > 0
    boxes = cor.shape[0] > 0
    lo = o0 + 1 if o0 > 0 else 0
    hi = o1 + 1 if o1 < outer else outer + 2
    for k in range(lo * slab, hi * slab):
        dist[k] = WALL_DIST
    if boxes:
        for k in range(lo * slab, hi * slab):
            cor[k] = 0
    if marks:
        for k in range(lo * slab, hi * slab):
            settled[k] = WALL
    for line in range(o0 * per, o1 * per):
        base = _line_start(line, size, pstride)
        src = line * xs
        for x in range(xs):
            if flat_pass[src + x]:
                dist[base + x] = np.inf
                if marks:
                    settled[base + x] = OPEN
            if boxes and flat_cor[src + x]:
                cor[base + x] = 1


@njit(cache=True, nogil=True)
def init_padded(passable, corners, dist, cor, settled):
    """One pass over the flat padded arrays of ``passable`` (bool, any dimension, array order):
    ``dist`` ``inf`` on ``passable`` cells, ``WALL_DIST`` elsewhere and on the border; ``cor`` 1 on
    ``corners`` cells, else 0; ``settled`` ``OPEN`` on passable cells, ``WALL`` elsewhere."""
    init_padded_slabs(0, passable.shape[0], passable, corners, dist, cor, settled)


@njit(cache=True, nogil=True)
def compact_padded(dist, size):
    """Move the distances of the cells of flat padded ``dist`` (an array of ``size``, int64 x first)
    to its first ``prod(size)`` items, in place, in array order; walls (negative) become ``inf``.

    A cell's place in the compact layout is never after its padded place, so one pass
    in increasing order reads every distance before anything overwrites it (one thread:
    the threads' parts would overlap). The search's buffer becomes the caller's array,
    so no second array is allocated (on 256^3 each fresh volume is 134 MB of pages
    touched for the first time).
    """
    dim = size.shape[0]
    xs = size[0]
    pstride = np.empty(dim, dtype=np.int64)
    lines = 1
    step = 1
    for a in range(dim):
        pstride[a] = step
        step *= size[a] + 2
        if a > 0:
            lines *= size[a]
    for line in range(lines):
        base = _line_start(line, size, pstride)
        dst = line * xs
        for x in range(xs):
            d = dist[base + x]
            dist[dst + x] = d if d >= 0.0 else np.inf


def compact(dist: np.ndarray, dims) -> np.ndarray:
    """The distances in array order (``(H, W)`` or ``(Z, Y, X)``) of flat padded ``dist`` of an array
    of ``dims`` (cell order), ``inf`` on walls: :func:`compact_padded`, then a view of ``dist``'s
    first items."""
    compact_padded(dist, np.asarray(dims, dtype=np.int64))
    return dist[: int(np.prod(dims))].reshape(tuple(dims)[::-1])


@njit(cache=True, nogil=True)
def search(dist, corners, settled, src, target, offset, cost, box, box_len, cap):
    """Bucket-queue Dijkstra from flat cell ``src``; stops once ``target`` (>= 0) is settled.
    :func:`search_from` of the one source."""
    sources = np.empty(1, dtype=np.int64)
    sources[0] = src
    return search_from(dist, corners, settled, sources, target, offset, cost, box, box_len, cap)


@njit(cache=True, nogil=True)
def search_from(dist, corners, settled, sources, target, offset, cost, box, box_len, cap):
    """Bucket-queue Dijkstra from the nearest of the flat cells ``sources`` (int64, each at
    distance 0; walls among them are skipped); stops once ``target`` (>= 0) is settled.

    Parameters
    ----------
    dist : float64 (N,)
        :func:`init_padded`'s on entry (walls are negative); on return the distances of
        the settled cells (others keep ``inf`` or an upper bound).
    corners : uint8 (N,)
        1 on the cells a move's box may span (the passable ones, or more: a search
        restricted to some cells may still pass beside free ones).
    settled : uint8 (N,)
        ``OPEN`` / ``WALL`` on entry (:func:`init_padded`); ``SETTLED`` on the settled cells on return.
    offset, cost, box, box_len
        The move table of :func:`move_offsets` (index 0, staying, is skipped).
    cap : int
        Initial bucket capacity (buckets grow as needed).

    Returns
    -------
    int
        The number of cells settled.

    Settled cells and walls are skipped on their one-byte ``settled`` mark, before their
    distance is read: half the neighbours of a wavefront cell are behind it, and the marks
    take an eighth of the distances' memory (8% less time in an A/B on 256^3 pillars).
    """
    buckets = np.empty((NBUCKETS, max(cap, len(sources))), dtype=np.int32)
    count = np.zeros(NBUCKETS, dtype=np.int64)
    nm = offset.shape[0]
    for s in sources:
        if settled[s] == OPEN and dist[s] != 0.0:
            dist[s] = 0.0
            buckets[0, count[0]] = s
            count[0] += 1
    pending = count[0]
    k = 0
    done = 0
    while pending > 0:
        b = k & (NBUCKETS - 1)
        i = 0
        while i < count[b]:  # the bucket does not grow while it is swept (moves cost >= 1)
            u = buckets[b, i]
            i += 1
            if settled[u] != OPEN:
                continue
            settled[u] = SETTLED
            done += 1
            if u == target:
                return done
            du = dist[u]
            for m in range(1, nm):
                v = u + offset[m]
                if settled[v] != OPEN:
                    continue
                nd = du + cost[m]
                old = dist[v]
                if nd >= old:
                    continue
                if not box_free(corners, u, m, box, box_len):
                    continue
                dist[v] = nd
                if old < np.inf and int(old) == int(nd):
                    continue  # queued in this bucket already
                nb = int(nd) & (NBUCKETS - 1)
                if count[nb] == buckets.shape[1]:
                    bigger = np.empty((NBUCKETS, 2 * buckets.shape[1]), dtype=np.int32)
                    bigger[:, : buckets.shape[1]] = buckets
                    buckets = bigger
                buckets[nb, count[nb]] = v
                count[nb] += 1
                pending += 1
        pending -= count[b]
        count[b] = 0
        k += 1
    return done


@njit(cache=True, nogil=True)
def walk_back(dist, corners, settled, offset, cost, box, box_len, src, dst):
    """The flat cells of a shortest path from ``src`` to settled ``dst``, start first.

    From ``dst`` it steps to the first neighbour (in the move table's order) that is
    settled, legally connected and one move nearer ``src``."""
    out = [dst]
    cur = dst
    nm = offset.shape[0]
    while cur != src:
        best = -1
        for m in range(1, nm):
            p = cur + offset[m]
            if settled[p] != SETTLED:
                continue
            if abs(dist[p] + cost[m] - dist[cur]) > 1e-9:
                continue
            if box_free(corners, cur, m, box, box_len):
                best = p
                break
        if best < 0:
            break
        cur = best
        out.append(cur)
    res = np.empty(len(out), dtype=np.int64)
    for i in range(len(out)):
        res[i] = out[len(out) - 1 - i]
    return res


#: Per thread, ``count`` of :func:`search_team` keeps its buckets' sizes in a row of
#: this many int64 (two cache lines), so that one thread's pushes never share a line with another's.
TEAM_ROW = 16


#: Items of a bucket a thread of :func:`search_team` takes at a time (about 0.1 ms of work).
TEAM_CHUNK = 256


@njit(cache=True, nogil=True)
def search_team(t, nt, dist, bits, src, offset, cost, need, buckets, count, take, bar, over, chunk):
    """The whole-array search of :func:`search` on ``nt`` threads; this call is thread ``t``.

    Every move costs at least 1, so the cells of bucket ``k`` (distance in ``[k, k + 1)``)
    are final together and relax only cells of later buckets: the threads share the
    bucket's items (every thread's list for ``k``) in chunks of ``chunk`` items, each
    list's chunks taken from a counter of its own, a thread its own list first and then
    what is left of the others'; they relax at the same time and meet at a barrier
    before bucket ``k + 1``. A relaxation lowers ``dist[v]`` with an atomic
    minimum on ``bits`` (the int64 view of ``dist``: for non-negative floats the bit
    patterns order as the numbers), and the thread that lowered it into a new bucket
    pushes ``v`` onto its own list, so a cell enters each bucket once and a popped cell
    is current exactly when ``int(dist) == k`` (no ``settled`` marks). The distances are
    the serial search's bit for bit: each is the minimum of ``dist[u] + cost`` over its
    final legal neighbours, whatever the order and whichever thread relaxes it.

    Parameters
    ----------
    dist, bits : float64 (N,) and its int64 view
        :func:`init_padded`'s distances on entry; the distances on return.
    offset, cost
        As for :func:`search`.
    need : int64 (3**dims,)
        :func:`box_moves`: a move is legal when the neighbours its box spans are free
        (their distances are not negative: walls are, a free cell's never is, whichever
        thread lowers it).
    buckets : int32 (nt, NBUCKETS, cap)
        Each thread's bucket lists.
    count : int64 (nt, TEAM_ROW)
        Zeros on entry; each thread's list sizes in its row (written back once a bucket).
    take : int64 (16 * nt,)
        Zeros on entry: the chunk counter of thread ``w``'s list in buckets of parity ``p``
        is ``take[(p * nt + w) * 8]`` (each on a cache line of its own).
    bar : int64 (16,)
        The barrier's counters (:func:`swarmpath.kernels.sync.barrier`), zeros on entry.
    over : int64 (nt * 8,)
        ``over[8 * t]`` becomes 1 when thread ``t``'s list was full and a cell was dropped:
        the distances are then not to be used (the caller searches again with more room).
    chunk : int
        Items a thread takes at a time (:data:`TEAM_CHUNK`; the result does not depend on it).

    A thread's list sizes live in registers while it relaxes and go back to ``count``
    once a bucket: counting into the shared rows halved the speed at 128^3 (two cores
    writing one cache line). The neighbours a cell would lower, and its free neighbours,
    are first collected as bits in one loop without branches over the neighbours' distances (15-20%
    less time on 256^3 pillars, two threads, in an A/B of the two forms), then the lowered
    ones visited, a move's legality one mask test of the free bits (``need``) instead of a
    loop over the cells of its box. The chunks let a thread that
    runs take over the work of one the machine has descheduled (with fixed halves of
    each bucket, the other waited at the barrier for the rest of its half); a thread
    takes its own list first because it pushed those cells, whose neighbours are in
    its core's cache.
    """
    nm = offset.shape[0]
    cap = buckets.shape[2]
    if t == 0:
        dist[src] = 0.0
        buckets[0, 0, 0] = src
        count[0, 0] = 1
    barrier(bar, nt)
    mine = np.zeros(NBUCKETS, dtype=np.int64)
    k = 0
    while True:
        b = k & (NBUCKETS - 1)
        par = k & 1
        if t == 0:
            for w in range(nt):
                take[((1 - par) * nt + w) * 8] = 0  # the next bucket's counters (last used in bucket k - 1)
        for q in range(NBUCKETS):
            mine[q] = count[t, q]
        for step in range(nt):  # its own list first, then the others' (taking what is left of them)
            w = (t + step) % nt
            cnt = count[w, b]
            while True:
                lo = _atomic_fetch_add(take, (par * nt + w) * 8, chunk)
                if lo >= cnt:
                    break
                for j in range(lo, min(lo + chunk, cnt)):
                    u = buckets[w, b, j]
                    du = dist[u]
                    if int(du) != k:  # lowered into an earlier bucket since: settled there
                        continue
                    better = np.int64(0)  # the moves that would lower a neighbour, found without branches
                    free = np.int64(0)  # the free neighbours
                    for m in range(1, nm):  # (settled cells and walls, negative, never qualify)
                        dv = dist[u + offset[m]]
                        if du + cost[m] < dv:
                            better |= np.int64(1) << m
                        if dv >= 0.0:
                            free |= np.int64(1) << m
                    while better != 0:
                        m = _ctz(np.uint64(better))
                        better &= better - 1
                        if (free & need[m]) != need[m]:
                            continue
                        v = u + offset[m]
                        nd = du + cost[m]
                        ndb = np.float64(nd).view(np.int64)
                        oldb = _atomic_min(bits, v, ndb)
                        if ndb >= oldb:
                            continue  # another thread got there first with less
                        old = np.int64(oldb).view(np.float64)
                        if old < np.inf and int(old) == int(nd):
                            continue  # queued in this bucket already
                        nb = int(nd) & (NBUCKETS - 1)
                        if mine[nb] == cap:
                            over[8 * t] = 1
                            continue
                        buckets[t, nb, mine[nb]] = v
                        mine[nb] += 1
        for q in range(NBUCKETS):
            if q != b:
                count[t, q] = mine[q]
        barrier(bar, nt)
        count[t, b] = 0
        pending = 0
        for w2 in range(nt):
            for q in range(NBUCKETS):
                if q != b:
                    pending += count[w2, q]
        k += 1
        if pending == 0:
            return k
