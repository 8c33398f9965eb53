"""A* over the 8-connected grid (Hart, Nilsson and Raphael 1968), with a binary heap.

:func:`astar` expands cells in order of ``f = g + weight * h``: ``g`` the length
of the best path found from the start, ``h`` an estimate of what is left to the
goal. Each cell is expanded at most once (a closed set, no reopening): with an
admissible, consistent ``h`` (octile, Euclidean, zero) and ``weight`` 1 the
first goal cell expanded is reached by a shortest path; with ``weight > 1``
(weighted A*, Pohl 1970) the path is at most ``weight`` times the shortest.

The open list is a 4-ary min-heap (each entry's four children side by side,
so a level of a sift-down is about one cache line) of two floats an entry:
``f`` and a packed key ``tie << cell_bits | cell`` (an integer below 2^53, so
exact in a float), with lazy deletion: a cell whose ``g`` improves is pushed
again, and an entry popped for a cell already expanded is stale and skipped.
The tie is ``g`` rounded to a grid of :func:`tie_scale` steps a cell (2 048 a
cell on a 1024 x 1024 grid), counted down for ``deep`` (equal ``f`` go to the
larger ``g``: fewer expansions in open space) or up for ``shallow``; the cell
index settles the rest, so the order of expansion is fully defined (a plain
``heapq`` A* with the same keys expands the same cells: the tests). Measured
side by side on 1024 x 1024 random maps, the 4-ary heap of two-float entries
took 0.58-0.76 times as long as the binary heap of ``(f, tie, cell)`` rows it
replaced (a bucket queue on ``f`` 0.76: the open list's front is wide).

Cells are flat indices ``y * W + x`` of the unpadded grid; the legal moves of
each cell come from :func:`swarmpath.kernels.grids.legal_bits` (bit ``m`` set
when ``MOVES[m]`` is legal: target free, no corner cut), so the grid border
and the corner rule need no test here. Move lengths are :data:`~swarmpath.cells.MOVE_COST`.

Written by hand: swarmpath's own search (:mod:`.search`) is Dijkstra without a
heuristic, and scipy has no A*; networkx's ``astar_path`` would need a graph of
Python objects built first. The tests check the lengths against the
bucket-queue Dijkstra and the expansions against a plain Python A*.

*Volumes.* A* on the 26-neighbour moves of a voxel world (:func:`voxel_astar`):

A* over a voxel volume, 26-connected: the optimal baseline in 3D.

The move table is that of :mod:`.bucket_search` (:func:`~.bucket_search.move_offsets`:
flat offsets, costs 1, sqrt 2, sqrt 3 and the box a move spans), on the same flat
volume padded by one voxel of wall, so the border needs no test and a move is legal
when every voxel of its box is free. Written once with the table (the dimension is
the table's), beside the 2D kernel :mod:`.astar`, which unrolls its 8 moves.

The heuristic to the goal voxel, voxels: ``octile`` (the exact distance in an empty
volume: with ``a >= b >= c`` the sorted absolute differences,
``sqrt 3 c + sqrt 2 (b - c) + (a - b)``), ``euclidean`` or ``zero``; minus ``slack``
(the goal ball's allowance), never below 0. All three are consistent: each is a
norm no larger than the move cost along any move (the octile norm of a move is its
cost), so ``h(u) <= cost(u, v) + h(v)``; subtracting a constant and clipping at 0
keeps that. With the goal ball of radius ``r``, ``slack = r * OCTILE3_PER_RADIUS``,
the largest octile norm of a unit vector (the norm of the coefficients
``(1, sqrt 2 - 1, sqrt 3 - sqrt 2)``), keeps ``h`` admissible for every voxel in the ball.

The open list is the 2D kernel's (:mod:`.astar`: a 4-ary heap of ``(f, tie << shift | voxel)``
rows, :func:`~.astar.tie_key`), with lazy deletion (a voxel whose ``g`` improves is
pushed again; a popped voxel already closed is skipped); the tie counts ``g`` down
(``deep``: equal ``f`` go to the larger ``g``) or up (``shallow``), then the voxel index
settles it: the order of expansion is fully defined. Against numba's ``heapq`` of
tuples it replaced: 0.76 of the time on 128^3 floors (1.70 s against 2.24 s, 1.88 M voxels
expanded, side by side), the same expansions and path.
Written by hand for the reason given above (scipy has no A*; a graph of
Python objects for networkx would be far larger than the volume).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ..cells import MOVE_COST, MOVES, SQRT2, SQRT3
from .bucket_search import box_free

_DX = np.ascontiguousarray(MOVES[:, 0])
_DY = np.ascontiguousarray(MOVES[:, 1])
_COST = np.ascontiguousarray(MOVE_COST, dtype=np.float64)

#: Heuristic codes of :func:`astar`, by name.
HEURISTICS = {"octile": 0, "euclidean": 1, "zero": 2}
#: Outcomes of :func:`astar`: a goal cell expanded; the open list ran empty; the budget ran out.
FOUND, EXHAUSTED, BUDGET = 0, 1, 2
#: The outcome of a search that stopped after its ``pause`` expansions and may be resumed.
PAUSED = 3
#: Largest octile distance to the goal cell of a cell within Euclidean distance 1 of it
#: (``sqrt(1 + (sqrt 2 - 1)**2)``): the octile heuristic to a goal disc of radius ``r``
#: subtracts ``r`` times this, and stays admissible and consistent.
OCTILE_PER_RADIUS = float(np.sqrt(1.0 + (SQRT2 - 1.0) ** 2))


@njit(cache=True, nogil=True, inline="always")
def heuristic(kind, x, y, gx, gy, slack):
    """Estimate from cell ``(x, y)`` to the goal ``(gx, gy)``, cells: octile (0), Euclidean (1)
    or zero (2), minus ``slack`` (the goal disc's allowance), never below 0."""
    dx = float(abs(x - gx))
    dy = float(abs(y - gy))
    if kind == 0:
        lo = min(dx, dy)
        d = max(dx, dy) - lo + SQRT2 * lo
    elif kind == 1:
        d = np.sqrt(dx * dx + dy * dy)
    else:
        return 0.0
    d -= slack
    return max(0.0, d)


#: Entries before the root, so that the four children of an entry share a 64-byte line.
_PAD = 3


def cell_bits(cells: int) -> int:
    """Bits of the packed key that hold the cell index, for a grid of ``cells`` cells."""
    return max(1, int(cells - 1).bit_length())


def tie_scale(cells: int) -> float:
    """Steps a cell of the tie's ``g`` in the packed key: a power of two such that ``g`` up to
    ``1.5 cells`` (more than any path's length) fits the ``53 - cell_bits`` bits left."""
    room = 53 - cell_bits(cells)
    return float(2.0 ** (room - 1 - int(1.5 * cells).bit_length()))


@njit(cache=True, nogil=True, inline="always")
def tie_key(g, deep, cell, shift, scale, tie_max):
    """The packed key of an entry: the tie (``g`` on its grid, counted down when ``deep``), then the cell."""
    t = int(g * scale + 0.5)
    if t > tie_max:
        t = tie_max
    if deep:
        t = tie_max - t
    return float((t << shift) | cell)


@njit(cache=True, nogil=True)
def _grow(heap):
    bigger = np.empty((2 * heap.shape[0], 2), dtype=np.float64)
    bigger[: heap.shape[0]] = heap
    return bigger


@njit(cache=True, nogil=True, inline="always")
def _push(heap, n, f, k):
    """Add the entry ``(f, k)`` to the heap of ``n`` entries (room for one more is there)."""
    i = n
    while i > 0:
        p = (i - 1) >> 2
        fp = heap[p + _PAD, 0]
        kp = heap[p + _PAD, 1]
        if not (f < fp or (f == fp and k < kp)):
            break
        heap[i + _PAD, 0] = fp
        heap[i + _PAD, 1] = kp
        i = p
    heap[i + _PAD, 0] = f
    heap[i + _PAD, 1] = k


@njit(cache=True, nogil=True, inline="always")
def _pop(heap, n, mask):
    """The cell of the least entry of the heap of ``n`` entries, and the new ``n``."""
    v = int(heap[_PAD, 1]) & mask
    n -= 1
    f = heap[n + _PAD, 0]
    k = heap[n + _PAD, 1]
    i = 0
    while True:
        c = 4 * i + 1
        if c >= n:
            break
        b = c
        fb = heap[c + _PAD, 0]
        kb = heap[c + _PAD, 1]
        for j in range(c + 1, min(c + 4, n)):
            fj = heap[j + _PAD, 0]
            kj = heap[j + _PAD, 1]
            if fj < fb or (fj == fb and kj < kb):
                b = j
                fb = fj
                kb = kj
        if not (fb < f or (fb == f and kb < k)):
            break
        heap[i + _PAD, 0] = fb
        heap[i + _PAD, 1] = kb
        i = b
    if n > 0:
        heap[i + _PAD, 0] = f
        heap[i + _PAD, 1] = k
    return v, n


@njit(cache=True, nogil=True)
def astar(legal, w, src, goal, goal_mask, kind, slack, weight, deep, budget, g, parent, order, shift, scale):
    """A* from ``src`` until a cell of ``goal_mask`` is expanded.

    Parameters
    ----------
    legal : uint16 (N,)
        Legal move bits of every cell (flat :func:`~swarmpath.kernels.grids.legal_bits`).
    w : int
        Grid width ``W``; cell ``(x, y)`` is ``y * w + x``.
    src, goal : int
        Start cell and the cell the heuristic aims at.
    goal_mask : uint8 (N,)
        1 on the cells that end the search.
    kind : int
        Heuristic, see :data:`HEURISTICS`.
    slack : float
        Subtracted from the heuristic (a goal disc's radius times :data:`OCTILE_PER_RADIUS`), cells.
    weight : float
        ``f = g + weight * h``.
    deep : bool
        Break ties of ``f`` towards the larger ``g``.
    budget : int
        Expand at most this many cells (0: no limit).
    g : float64 (N,)
        ``inf`` on entry; on return the best known path length from ``src``, cells.
    parent : int32 or int64 (N,)
        -1 on entry; on return each reached cell's predecessor on its best path.
    order : int32 or int64 (N,)
        0 on entry; on return the rank (1, 2, ...) in which each cell was expanded.
    shift, scale : int, float
        :func:`cell_bits` and :func:`tie_scale` of ``N``: the packed key's layout.

    Returns
    -------
    outcome : int
        :data:`FOUND`, :data:`EXHAUSTED` or :data:`BUDGET`.
    end : int
        The goal cell expanded (``FOUND``), else the expanded cell of least heuristic.
    expanded, pushed : int
        Cells expanded, and heap entries pushed (heuristic evaluations).
    """
    heap, counts, best_h = astar_begin(w, src, goal, kind, slack, weight, deep, g, shift, scale)
    outcome, heap = astar_resume(legal, w, goal, goal_mask, kind, slack, weight, deep, budget, g, parent, order,
                                 shift, scale, heap, counts, best_h, 0)
    return outcome, counts[3], counts[2], counts[1]


@njit(cache=True, nogil=True)
def astar_begin(w, src, goal, kind, slack, weight, deep, g, shift, scale):
    """The state of an A* search from ``src`` before its first expansion (arguments as :func:`astar`):
    ``(heap, counts, best_h)``, the open list, ``counts`` int64 ``[open entries, pushed, expanded,
    best cell]`` and ``best_h`` float64 ``[heuristic of the best cell]``."""
    heap = np.empty((1024 + _PAD, 2), dtype=np.float64)  # rows (f, tie << shift | cell)
    tie_max = (1 << (53 - shift)) - 1
    g[src] = 0.0
    h0 = heuristic(kind, src % w, src // w, goal % w, goal // w, slack)
    _push(heap, 0, weight * h0, tie_key(0.0, deep, src, shift, scale, tie_max))
    counts = np.array([1, 1, 0, src], dtype=np.int64)
    best_h = np.array([h0])
    return heap, counts, best_h


@njit(cache=True, nogil=True)
def astar_resume(legal, w, goal, goal_mask, kind, slack, weight, deep, budget, g, parent, order, shift, scale, heap,
                 counts, best_h, pause):
    """Go on with the A* search of :func:`astar_begin`'s state for ``pause`` more expansions at most
    (0: to the end). Returns ``(outcome, heap)``: :data:`PAUSED` when the pause came first (the
    state in ``heap``, ``counts``, ``best_h``, ``g``, ``parent``, ``order`` to resume from),
    else :func:`astar`'s outcome; a search run in pauses does exactly what one call does."""
    gx = goal % w
    gy = goal // w
    mask = (1 << shift) - 1
    tie_max = (1 << (53 - shift)) - 1
    n = counts[0]
    pushed = counts[1]
    expanded = counts[2]
    best = counts[3]
    bh = best_h[0]
    until = expanded + pause if pause > 0 else -1
    outcome = EXHAUSTED
    while n > 0:
        if expanded == until:
            outcome = PAUSED
            break
        v, n = _pop(heap, n, mask)
        if order[v] != 0:  # stale: expanded already
            continue
        if budget > 0 and expanded >= budget:
            outcome = BUDGET
            break
        expanded += 1
        order[v] = expanded
        x = v % w
        y = v // w
        hc = heuristic(kind, x, y, gx, gy, slack)
        if hc < bh:
            bh = hc
            best = v
        if goal_mask[v] != 0:
            best = v
            outcome = FOUND
            break
        bits = legal[v]
        gv = g[v]
        for m in range(1, 9):
            if not (bits >> m) & 1:
                continue
            u = v + _DY[m] * w + _DX[m]
            if order[u] != 0:
                continue
            gu = gv + _COST[m]
            if gu < g[u]:
                g[u] = gu
                parent[u] = v
                f = gu + weight * heuristic(kind, x + _DX[m], y + _DY[m], gx, gy, slack)
                if n + _PAD == heap.shape[0]:
                    heap = _grow(heap)
                _push(heap, n, f, tie_key(gu, deep, u, shift, scale, tie_max))
                n += 1
                pushed += 1
    counts[0] = n
    counts[1] = pushed
    counts[2] = expanded
    counts[3] = best
    best_h[0] = bh
    return outcome, heap


@njit(cache=True, nogil=True)
def walk_back(parent, w, end):
    """The cells ``(k, 2)`` ``(x, y)`` from the root of ``parent`` to ``end``."""
    k = 1
    v = end
    while parent[v] >= 0:
        v = parent[v]
        k += 1
    out = np.empty((k, 2), dtype=np.int64)
    v = end
    for i in range(k - 1, -1, -1):
        out[i, 0] = v % w
        out[i, 1] = v // w
        v = parent[v]
    return out


# --------------------------------------------------------------------------- volumes


#: Heuristic codes, by name (those of the 2D kernel).
HEURISTICS3 = {"octile": 0, "euclidean": 1, "zero": 2}
#: Outcomes: a goal voxel expanded; the open list ran empty; the budget ran out.
FOUND, EXHAUSTED, BUDGET = 0, 1, 2
#: The largest octile norm of a unit vector in 3D (module notes).
OCTILE3_PER_RADIUS = float(math.sqrt(1.0 + (SQRT2 - 1.0) ** 2 + (SQRT3 - SQRT2) ** 2))


@njit(cache=True, nogil=True, inline="always")
def heuristic3(kind, dx, dy, dz, slack):
    """The estimate for the voxel offsets ``(dx, dy, dz)`` from the goal (module notes)."""
    a, b, c = float(abs(dx)), float(abs(dy)), float(abs(dz))
    if kind == 2:
        return 0.0
    if kind == 1:
        h = math.sqrt(a * a + b * b + c * c)
    else:
        if a < b:
            a, b = b, a
        if b < c:
            b, c = c, b
        if a < b:
            a, b = b, a
        h = SQRT3 * c + SQRT2 * (b - c) + (a - b)
    h -= slack
    return h if h > 0.0 else 0.0


@njit(cache=True, nogil=True)
def voxel_astar(corners, goal_mask, src, goal, dims, offset, cost, box, box_len, kind, slack, weight, deep,
                budget, g, parent, shift, scale):
    """A* from flat padded voxel ``src`` until a voxel of ``goal_mask`` is expanded.

    Parameters
    ----------
    corners : uint8 (N,)
        1 on the free voxels of the padded volume (walls 0).
    goal_mask : uint8 (N,)
        1 on the goal voxels (the ball of the goal tolerance).
    src, goal : int
        Flat padded indices of the start and of the goal voxel (the heuristic's aim).
    dims : int64 (3,)
        ``(X, Y, Z)`` of the unpadded volume.
    offset, cost, box, box_len
        The move table of :func:`~.bucket_search.move_offsets`.
    kind, slack, weight, deep, budget
        The heuristic code, its goal allowance, ``w`` of ``f = g + w h``, the tie-break
        (``True``: larger ``g`` first) and the most voxels expanded (0: no limit).
    g : float64 (N,)
        ``inf`` on entry; the path lengths of the reached voxels on return.
    parent : int64 (N,)
        ``-1`` on entry; each reached voxel's predecessor on return.
    shift, scale : int, float
        :func:`~.astar.cell_bits` and :func:`~.astar.tie_scale` of ``N``: the packed keys.

    Returns
    -------
    (outcome, end, expanded, pushed)
        ``FOUND`` and the goal voxel expanded, ``EXHAUSTED`` and -1, or ``BUDGET`` and
        the expanded voxel of least heuristic; the voxels expanded; the entries pushed.
    """
    x2 = dims[0] + 2
    p2 = x2 * (dims[1] + 2)
    gz, rest = divmod(goal, p2)
    gy, gx = divmod(rest, x2)
    closed = np.zeros(g.shape[0], dtype=np.uint8)
    g[src] = 0.0
    sz, rest = divmod(src, p2)
    sy, sx = divmod(rest, x2)
    h0 = heuristic3(kind, sx - gx, sy - gy, sz - gz, slack)
    heap = np.empty((1024 + _PAD, 2), dtype=np.float64)
    mask = (1 << shift) - 1
    tie_max = (1 << (53 - shift)) - 1
    _push(heap, 0, weight * h0, tie_key(0.0, deep, src, shift, scale, tie_max))
    n = 1
    nm = offset.shape[0]
    expanded = 0
    pushed = 1
    best, best_h = src, h0
    while n > 0:
        u, n = _pop(heap, n, mask)
        if closed[u]:
            continue
        closed[u] = 1
        expanded += 1
        if goal_mask[u]:
            return FOUND, u, expanded, pushed
        uz, rest = divmod(u, p2)
        uy, ux = divmod(rest, x2)
        hu = heuristic3(kind, ux - gx, uy - gy, uz - gz, slack)
        if hu < best_h:
            best, best_h = u, hu
        if budget > 0 and expanded >= budget:
            return BUDGET, best, expanded, pushed
        gu = g[u]
        for m in range(1, nm):
            v = u + offset[m]
            if corners[v] == 0 or closed[v]:
                continue
            nd = gu + cost[m]
            if nd >= g[v]:
                continue
            if not box_free(corners, u, m, box, box_len):  # the target was tested above
                continue
            g[v] = nd
            parent[v] = u
            vz, rest = divmod(v, p2)
            vy, vx = divmod(rest, x2)
            f = nd + weight * heuristic3(kind, vx - gx, vy - gy, vz - gz, slack)
            if n + _PAD == heap.shape[0]:
                heap = _grow(heap)
            _push(heap, n, f, tie_key(nd, deep, v, shift, scale, tie_max))
            n += 1
            pushed += 1
    return EXHAUSTED, -1, expanded, pushed


@njit(cache=True, nogil=True)
def walk_parents(parent, end):
    """The flat voxels from the start to ``end`` through ``parent``, start first."""
    k = 1
    cur = end
    while parent[cur] >= 0:
        cur = parent[cur]
        k += 1
    out = np.empty(k, dtype=np.int64)
    cur = end
    for i in range(k - 1, -1, -1):
        out[i] = cur
        cur = parent[cur]
    return out
