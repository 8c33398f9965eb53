"""Shortest 26-connected paths in a voxel volume: Dijkstra with a bucket queue.

The 3D form of :mod:`swarmpath.kernels.search`, written once with the move table
of :data:`swarmpath.cells.MOVES3` rather than unrolled: the 2D kernel unrolls its
8 moves and keeps exact move counts, which does not carry over to three costs.
Every move costs at least 1 (1, sqrt 2 or sqrt 3 < 2), so a voxel in the lowest
non-empty bucket ``[k, k + 1)`` already has its final distance: a move from
bucket ``k`` lands in bucket ``k + 1`` or ``k + 2``, and four rotating buckets
hold the queue. A move is legal when every voxel of the box it spans is free;
its box offsets are a table (``box``, ``box_len``) built once per volume.

Cells are flat indices ``(z * (Y + 2) + y) * (X + 2) + x`` of the volume padded by
one voxel of wall, kept as int32 in the buckets (2**31 voxels, far above the
512^3 allowed). Written by hand: scipy's Dijkstra (the oracle of
:mod:`swarmpath.search.geodesic`) needs the 26-neighbour graph built first and
takes minutes on 256^3.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from .grids import box_offsets
from .sync import _atomic_fetch_add, _atomic_min, _ctz, barrier

from ..cells import MOVE_COST3, MOVES3

#: ``dist`` of a wall voxel (padding or blocked): negative, so that no move improves it.
WALL_DIST = -1.0
NBUCKETS = 4  # a power of two: bucket k is k & (NBUCKETS - 1)


def move_offsets(dims: tuple[int, int, int]) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """``(offset, cost, box, box_len)`` of :data:`MOVES3` in a padded volume of ``dims`` ``(X, Y, Z)``.

    ``offset[m]`` is the flat step of move ``m``; ``box[m, :box_len[m]]`` the flat
    offsets of the voxels its box spans besides the start (the target included).
    """
    strides = np.array([1, dims[0] + 2, (dims[0] + 2) * (dims[1] + 2)], dtype=np.int64)
    flat = MOVES3 @ strides
    box, box_len = box_offsets(MOVES3, strides)  # x fastest, the target last
    return flat.astype(np.int64), MOVE_COST3.astype(np.float64), box, box_len


def box_moves() -> np.ndarray:
    """``need`` int64 ``(27,)``: bit ``m'`` of ``need[m]`` is set when the voxel of move
    ``MOVES3[m']`` is in the box move ``MOVES3[m]`` spans (besides the start; the target
    included): the move is legal from a voxel when all those neighbours are free."""
    index = {tuple(v): i for i, v in enumerate(MOVES3.tolist())}
    need = np.zeros(len(MOVES3), dtype=np.int64)
    for m, (dx, dy, dz) in enumerate(MOVES3.tolist()):
        for ex in {0, dx}:
            for ey in {0, dy}:
                for ez in {0, dz}:
                    if (ex, ey, ez) != (0, 0, 0):
                        need[m] |= 1 << index[(ex, ey, ez)]
    return need


@njit(cache=True, nogil=True, inline="always")
def box_free(corners, u, m, box, box_len):
    """Whether the voxels that move ``m`` from flat voxel ``u`` spans besides its target are all
    ``corners`` (the target, the last box voxel, is the caller's to test)."""
    for j in range(box_len[m] - 1):
        if corners[u + box[m, j]] == 0:
            return False
    return True


#: ``settled`` of a voxel: not yet settled, settled, a wall (never entered).
OPEN, SETTLED, WALL = 0, 1, 2


@njit(cache=True, nogil=True)
def init_padded_planes(z0, z1, passable, corners, dist, cor, settled):
    """:func:`init_padded` for the voxel planes ``z0 .. z1 - 1`` (and the padding plane next
    to an end of the volume), so that threads can share the pass (:func:`swarmpath.kernels.rows.by_rows`).
    An empty ``cor`` or ``settled`` is not written (the threads' search keeps neither)."""
    zs, ys, xs = passable.shape
    x2, y2 = xs + 2, ys + 2
    marks = settled.shape[0] > 0
    boxes = cor.shape[0] > 0
    lo = z0 + 1 if z0 > 0 else 0
    hi = z1 + 1 if z1 < zs else zs + 2
    for k in range(lo * x2 * y2, hi * x2 * y2):
        dist[k] = WALL_DIST
    if boxes:
        for k in range(lo * x2 * y2, hi * x2 * y2):
            cor[k] = 0
    if marks:
        for k in range(lo * x2 * y2, hi * x2 * y2):
            settled[k] = WALL
    for z in range(z0, z1):
        for y in range(ys):
            base = ((z + 1) * y2 + y + 1) * x2 + 1
            for x in range(xs):
                if passable[z, y, x]:
                    dist[base + x] = np.inf
                    if marks:
                        settled[base + x] = OPEN
                if boxes and corners[z, y, x]:
                    cor[base + x] = 1


@njit(cache=True, nogil=True)
def init_padded(passable, corners, dist, cor, settled):
    """One pass over the flat padded arrays: ``dist`` ``inf`` on ``passable`` voxels, ``WALL_DIST``
    elsewhere and on the border; ``cor`` 1 on ``corners`` voxels, else 0; ``settled`` ``OPEN`` on
    passable voxels, ``WALL`` elsewhere."""
    init_padded_planes(0, passable.shape[0], passable, corners, dist, cor, settled)


@njit(cache=True, nogil=True)
def compact_padded(dist, xs, ys, zs):
    """Move the distances of the voxels of flat padded ``dist`` (a volume of ``(xs, ys, zs)``)
    to its first ``zs * ys * xs`` items, in place, laid out ``(Z, Y, X)``; walls (negative)
    become ``inf``.

    A voxel's place in the compact layout is never after its padded place, so one pass
    in increasing order reads every distance before anything overwrites it (one thread:
    the threads' parts would overlap). The search's buffer becomes the caller's array,
    so no second volume is allocated (on 256^3 each fresh volume is 134 MB of pages
    touched for the first time).
    """
    x2, y2 = xs + 2, ys + 2
    for z in range(zs):
        for y in range(ys):
            base = ((z + 1) * y2 + y + 1) * x2 + 1
            dst = (z * ys + y) * xs
            for x in range(xs):
                d = dist[base + x]
                dist[dst + x] = d if d >= 0.0 else np.inf


def compact(dist: np.ndarray, dims) -> np.ndarray:
    """The distances ``(Z, Y, X)`` of flat padded ``dist`` of a volume of ``dims`` ``(X, Y, Z)``,
    ``inf`` on walls: :func:`compact_padded`, then a view of ``dist``'s first items."""
    xs, ys, zs = dims
    compact_padded(dist, xs, ys, zs)
    return dist[: xs * ys * zs].reshape(zs, ys, xs)


@njit(cache=True, nogil=True)
def voxel_search(dist, corners, settled, src, target, offset, cost, box, box_len, cap):
    """Bucket-queue Dijkstra from flat voxel ``src``; stops once ``target`` (>= 0) is settled.
    :func:`voxel_search_from` of the one source."""
    sources = np.empty(1, dtype=np.int64)
    sources[0] = src
    return voxel_search_from(dist, corners, settled, sources, target, offset, cost, box, box_len, cap)


@njit(cache=True, nogil=True)
def voxel_search_from(dist, corners, settled, sources, target, offset, cost, box, box_len, cap):
    """Bucket-queue Dijkstra from the nearest of the flat voxels ``sources`` (int64, each at
    distance 0; walls among them are skipped); stops once ``target`` (>= 0) is settled.

    Parameters
    ----------
    dist : float64 (N,)
        :func:`init_padded`'s on entry (walls are negative); on return the distances of
        the settled voxels (others keep ``inf`` or an upper bound).
    corners : uint8 (N,)
        1 on the voxels a move's box may span (the passable ones, or more: a search
        restricted to some voxels may still pass beside free ones).
    settled : uint8 (N,)
        ``OPEN`` / ``WALL`` on entry (:func:`init_padded`); ``SETTLED`` on the settled voxels on return.
    offset, cost, box, box_len
        The move table of :func:`move_offsets` (index 0, staying, is skipped).
    cap : int
        Initial bucket capacity (buckets grow as needed).

    Returns
    -------
    int
        The number of voxels settled.

    Settled voxels and walls are skipped on their one-byte ``settled`` mark, before their
    distance is read: half the neighbours of a wavefront voxel are behind it, and the marks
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
    """The flat voxels of a shortest path from ``src`` to settled ``dst``, start first.

    From ``dst`` it steps to the first neighbour (in :data:`MOVES3` order) that is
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


#: Per thread, ``count`` of :func:`voxel_search_team` keeps its buckets' sizes in a row of
#: this many int64 (two cache lines), so that one thread's pushes never share a line with another's.
TEAM_ROW = 16


#: Items of a bucket a thread of :func:`voxel_search_team` takes at a time (about 0.1 ms of work).
TEAM_CHUNK = 256


@njit(cache=True, nogil=True)
def voxel_search_team(t, nt, dist, bits, src, offset, cost, need, buckets, count, take, bar, over, chunk):
    """The whole-volume search of :func:`voxel_search` on ``nt`` threads; this call is thread ``t``.

    Every move costs at least 1, so the voxels of bucket ``k`` (distance in ``[k, k + 1)``)
    are final together and relax only voxels of later buckets: the threads share the
    bucket's items (every thread's list for ``k``) in chunks of ``chunk`` items, each
    list's chunks taken from a counter of its own, a thread its own list first and then
    what is left of the others'; they relax at the same time and meet at a barrier
    before bucket ``k + 1``. A relaxation lowers ``dist[v]`` with an atomic
    minimum on ``bits`` (the int64 view of ``dist``: for non-negative floats the bit
    patterns order as the numbers), and the thread that lowered it into a new bucket
    pushes ``v`` onto its own list, so a voxel enters each bucket once and a popped voxel
    is current exactly when ``int(dist) == k`` (no ``settled`` marks). The distances are
    the serial search's bit for bit: each is the minimum of ``dist[u] + cost`` over its
    final legal neighbours, whatever the order and whichever thread relaxes it.

    Parameters
    ----------
    dist, bits : float64 (N,) and its int64 view
        :func:`init_padded`'s distances on entry; the distances on return.
    offset, cost
        As for :func:`voxel_search`.
    need : int64 (27,)
        :func:`box_moves`: a move is legal when the neighbours its box spans are free
        (their distances are not negative: walls are, a free voxel's never is, whichever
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
        ``over[8 * t]`` becomes 1 when thread ``t``'s list was full and a voxel was dropped:
        the distances are then not to be used (the caller searches again with more room).
    chunk : int
        Items a thread takes at a time (:data:`TEAM_CHUNK`; the result does not depend on it).

    A thread's list sizes live in registers while it relaxes and go back to ``count``
    once a bucket: counting into the shared rows halved the speed at 128^3 (two cores
    writing one cache line). The neighbours a voxel would lower, and its free neighbours,
    are first collected as bits in one loop without branches over the 26 distances (15-20%
    less time on 256^3 pillars, two threads, in an A/B of the two forms), then the lowered
    ones visited, a move's legality one mask test of the free bits (``need``) instead of a
    loop over the voxels of its box. The chunks let a thread that
    runs take over the work of one the machine has descheduled (with fixed halves of
    each bucket, the other waited at the barrier for the rest of its half); a thread
    takes its own list first because it pushed those voxels, whose neighbours are in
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
                    for m in range(1, nm):  # (settled voxels and walls, negative, never qualify)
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
