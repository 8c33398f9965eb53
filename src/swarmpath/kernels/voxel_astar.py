"""A* over a voxel volume, 26-connected: the optimal baseline in 3D.

The move table is that of :mod:`.voxel_search` (:func:`~.voxel_search.move_offsets`:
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
Written by hand for the reason :mod:`.astar` gives (scipy has no A*; a graph of
Python objects for networkx would be far larger than the volume).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ..cells import SQRT2, SQRT3
from .astar import _PAD, _grow, _pop, _push, tie_key
from .voxel_search import box_free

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
        The move table of :func:`~.voxel_search.move_offsets`.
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
