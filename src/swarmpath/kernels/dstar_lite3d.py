"""D* Lite (Koenig and Likhachev 2002), the optimised version, on the 26-connected voxel grid.

The algorithm, the queue and its order are those of :mod:`swarmpath.kernels.dstar_lite`
(the 2D kernel, which holds the paper's notes): a backwards search from the goal
voxels, ``g`` and ``rhs`` per voxel, the indexed binary heap of the inconsistent
voxels keyed ``[min(g, rhs) + h(s_start, s) + k_m, min(g, rhs)]``, ties by the voxel
index. The heap operations are that kernel's (``_put``, ``_drop``); what differs is
the graph, read from a move table instead of unrolled:

* the moves are :data:`swarmpath.cells.MOVES3` (26 neighbours), as flat steps of the
  padded volume (:func:`swarmpath.kernels.voxel_search.move_offsets`); a move costs
  1, sqrt 2 or sqrt 3 and is legal when every voxel of the box it spans is believed
  free (no corner or edge cutting, :mod:`swarmpath.world.voxel`'s rule); the rule is
  symmetric, so predecessors are successors;
* a voxel's change alters the ``rhs`` of itself and of its 26 neighbours only (the
  boxes that hold it are the moves of those voxels).

*Exact distances.* As in 2D, ``g``, ``rhs``, the heuristic and ``k_m`` are counts of
moves, here of three kinds, packed ``a << 42 | b << 21 | c`` (``a`` straight moves,
``b`` face diagonals, ``c`` space diagonals), added in integers and compared by their
lengths ``a + b sqrt 2 + c sqrt 3`` rounded once. Distinct counts of the sizes that occur
(each below ``2**20``) have lengths far apart compared with the rounding error, so ties
are exact and the search stops with every voxel beside the robot's path consistent. The
heuristic ``octile`` is the exact distance on an empty 26-connected volume (``c`` the
smallest axis difference, ``b`` the middle one less it, ``a`` the largest less the
middle), admissible and consistent; ``zero`` is none.

Encodings: voxels are flat indices of the volume padded by one voxel of wall,
``((z + 1) * (Y + 2) + y + 1) * (X + 2) + x + 1``; ``free`` 1 on voxels believed free,
0 on blocked voxels and the border; ``stamp[p] == epoch``: ``p``'s ``rhs`` was recomputed
in this :func:`update_cells`.

Written by hand for the reason the 2D kernel is: the search's state lives across the
robot's steps and no library keeps it.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit

from ..cells import MOVES3, SQRT2, SQRT3
from .dstar_lite import _drop, _put
from .voxel_search import move_offsets

#: One straight move, one face diagonal, one space diagonal (packed counts).
STRAIGHT3 = np.int64(1 << 42)
DIAGONAL2 = np.int64(1 << 21)
DIAGONAL3 = np.int64(1)
_MASK = np.int64((1 << 21) - 1)
#: No path (blocked, cut off, the border): above every packed count of fields below 2**20.
NO_PATH3 = np.int64(1 << 62)

#: ``STEP3[m]``: the packed moves of :data:`MOVES3` ``[m]`` (0 staying).
STEP3 = np.array([(0, STRAIGHT3, DIAGONAL2, DIAGONAL3)[int(np.count_nonzero(m))] for m in MOVES3], dtype=np.int64)
#: ``KIND3[m]``: the axes move ``m`` changes (0 staying, 1 straight, 2, 3 diagonals).
KIND3 = np.count_nonzero(MOVES3, axis=1).astype(np.int64)

#: Heuristic codes, by name (the 2D names): octile (exact on an empty 26-connected volume), zero.
HEURISTICS3 = {"octile": 0, "zero": 1}

SCALARS3 = np.dtype([
    ("x2", np.int64), ("y2", np.int64),  # padded width and height, voxels
    ("start", np.int64), ("last", np.int64),  # s_start, and s_last of the last map change (padded flat)
    ("size", np.int64),  # entries in the heap
    ("kind", np.int64),  # the heuristic (HEURISTICS3)
    ("expanded", np.int64),  # voxels made consistent by compute, in all
    ("epoch", np.int64),  # the last update_cells call
    ("km", np.int64),  # the key modifier k_m, packed moves
], align=True)


class DStar3Arrays(NamedTuple):
    """The state of one D* Lite search over a volume ``(Z, Y, X)`` (``N = (Z + 2)(Y + 2)(X + 2)``)."""

    g: np.ndarray  #: int64 (N,): distance to the goal, packed moves (NO_PATH3: none known)
    rhs: np.ndarray  #: int64 (N,): one-step look-ahead of g
    free: np.ndarray  #: uint8 (N,): 1 on voxels believed free
    goal: np.ndarray  #: uint8 (N,): 1 on goal voxels
    key: np.ndarray  #: float64 (N, 2): the key of heap entry i
    heap: np.ndarray  #: int64 (N,): the voxel of heap entry i
    pos: np.ndarray  #: int64 (N,): the heap entry of voxel p, -1 not queued
    stamp: np.ndarray  #: int64 (N,): see the module docstring
    offset: np.ndarray  #: int64 (27,): flat step of each move
    box: np.ndarray  #: int64 (27, 7): flat offsets of the voxels of each move's box (target last)
    box_len: np.ndarray  #: int64 (27,): voxels of each box
    step: np.ndarray  #: int64 (27,): packed cost of each move, NO_PATH3 for a move the robot never takes
    scalars: np.ndarray  #: SCALARS3 (1,)


def new_arrays3(free: np.ndarray, goal: np.ndarray, kind: int, max_axes: int = 3) -> DStar3Arrays:
    """A search over ``free`` / ``goal`` (uint8 padded ``(Z + 2, Y + 2, X + 2)``), not started; the
    graph has the moves that change at most ``max_axes`` axes (3: all 26; a robot that never senses
    its diagonal neighbours never takes those moves)."""
    z2, y2, x2 = free.shape
    n = free.size
    offset, _, box, box_len = move_offsets((x2 - 2, y2 - 2, z2 - 2))
    sc = np.zeros(1, dtype=SCALARS3)
    sc[0]["x2"], sc[0]["y2"], sc[0]["kind"] = x2, y2, kind
    return DStar3Arrays(np.full(n, NO_PATH3), np.full(n, NO_PATH3), np.ascontiguousarray(free.reshape(-1), np.uint8),
                        np.ascontiguousarray(goal.reshape(-1), np.uint8), np.zeros((n, 2)), np.zeros(n, np.int64),
                        np.full(n, -1, dtype=np.int64), np.zeros(n, dtype=np.int64), offset, box, box_len,
                        np.where(KIND3 <= max_axes, STEP3, NO_PATH3).astype(np.int64), sc)


@njit(cache=True, nogil=True, inline="always")
def length3(x):
    """The length of packed moves ``x``, voxels (inf for NO_PATH3)."""
    if x >= NO_PATH3:
        return np.inf
    return float(x >> 42) + float((x >> 21) & _MASK) * SQRT2 + float(x & _MASK) * SQRT3


@njit(cache=True, nogil=True, inline="always")
def _add(x, y):
    return NO_PATH3 if x >= NO_PATH3 or y >= NO_PATH3 else x + y


@njit(cache=True, nogil=True, inline="always")
def _min(x, y):
    return x if length3(x) <= length3(y) else y


@njit(cache=True, nogil=True, inline="always")
def heuristic3(kind, a, b, x2, y2):
    """``h`` between padded voxels ``a`` and ``b``, packed moves: octile (0) or zero (1)."""
    if kind == 1:
        return np.int64(0)
    plane = x2 * y2
    dz = abs(a // plane - b // plane)
    ra = a % plane
    rb = b % plane
    dy = abs(ra // x2 - rb // x2)
    dx = abs(ra % x2 - rb % x2)
    hi = max(dx, dy, dz)
    lo = min(dx, dy, dz)
    mid = dx + dy + dz - hi - lo
    return np.int64(hi - mid) * STRAIGHT3 + np.int64(mid - lo) * DIAGONAL2 + np.int64(lo) * DIAGONAL3


@njit(cache=True, nogil=True, inline="always")
def move_cost3(free, u, m, box, box_len, step):
    """``c(u, u + offset[m])`` on the believed map, packed (``step[m]``); NO_PATH3 when its box holds
    a blocked voxel."""
    if free[u] == 0 or step[m] >= NO_PATH3:
        return NO_PATH3
    for j in range(box_len[m]):
        if free[u + box[m, j]] == 0:
            return NO_PATH3
    return step[m]


@njit(cache=True, nogil=True, inline="always")
def _key(g, rhs, u, start, km, kind, x2, y2):
    k2 = _min(g[u], rhs[u])
    return length3(k2 + heuristic3(kind, start, u, x2, y2) + km), length3(k2)


@njit(cache=True, nogil=True)
def _update_vertex(a, u, n):
    """UpdateVertex(u); returns the heap's size."""
    sc = a.scalars[0]
    if a.g[u] != a.rhs[u]:
        k1, k2 = _key(a.g, a.rhs, u, sc.start, sc.km, sc.kind, sc.x2, sc.y2)
        return _put(a.key, a.heap, a.pos, u, k1, k2, n)
    if a.pos[u] >= 0:
        return _drop(a.key, a.heap, a.pos, u, n)
    return n


@njit(cache=True, nogil=True)
def _best_rhs(g, free, u, offset, box, box_len, step):
    best = NO_PATH3
    for m in range(1, 27):
        c = move_cost3(free, u, m, box, box_len, step)
        if c < NO_PATH3:
            best = _min(best, _add(c, g[u + offset[m]]))
    return best


@njit(cache=True, nogil=True)
def start_search3(a, s):
    """Initialize(): every ``g``, ``rhs`` inf, the goal voxels' ``rhs`` 0 and queued; the robot at padded ``s``."""
    sc = a.scalars[0]
    a.g[:] = NO_PATH3
    a.rhs[:] = NO_PATH3
    a.pos[:] = -1
    sc.km = 0
    sc.start = s
    sc.last = s
    n = 0
    for p in range(a.goal.shape[0]):
        if a.goal[p]:
            a.rhs[p] = 0
            n = _update_vertex(a, p, n)
    sc.size = n


@njit(cache=True, nogil=True)
def move_start3(a, s):
    """The robot is at padded voxel ``s`` now."""
    a.scalars[0].start = s


@njit(cache=True, nogil=True)
def start_distance3(a):
    """``rhs(s_start)``, voxels (inf: no path on the believed map)."""
    return length3(a.rhs[a.scalars[0].start])


@njit(cache=True, nogil=True)
def start_consistent3(a):
    s = a.scalars[0].start
    return length3(a.rhs[s]) <= length3(a.g[s])


@njit(cache=True, nogil=True)
def compute3(a, budget):
    """ComputeShortestPath(); returns the voxels expanded (at most ``budget``, 0: no limit;
    calls until one expands fewer than ``budget`` do what one call without a limit does)."""
    g, rhs, free, goal, key, heap, pos = a.g, a.rhs, a.free, a.goal, a.key, a.heap, a.pos
    offset, box, box_len, step = a.offset, a.box, a.box_len, a.step
    sc = a.scalars[0]
    x2, y2, kind, s, km = sc.x2, sc.y2, sc.kind, sc.start, sc.km
    n = sc.size
    done = 0
    while n > 0 and (budget == 0 or done < budget):
        k1s, k2s = _key(g, rhs, s, s, km, kind, x2, y2)
        top1 = key[0, 0]
        top2 = key[0, 1]
        if not (top1 < k1s or (top1 == k1s and top2 < k2s) or length3(rhs[s]) > length3(g[s])):
            break
        u = heap[0]
        k1, k2 = _key(g, rhs, u, s, km, kind, x2, y2)
        if top1 < k1 or (top1 == k1 and top2 < k2):
            n = _put(key, heap, pos, u, k1, k2, n)
            continue
        done += 1
        if length3(g[u]) > length3(rhs[u]):
            g[u] = rhs[u]
            n = _drop(key, heap, pos, u, n)
            gu = g[u]
            for m in range(1, 27):
                c = move_cost3(free, u, m, box, box_len, step)
                if c < NO_PATH3:
                    p = u + offset[m]
                    if goal[p] == 0 and length3(c + gu) < length3(rhs[p]):
                        rhs[p] = c + gu
                    n = _update_vertex(a, p, n)
        else:
            g_old = g[u]
            g[u] = NO_PATH3
            for m in range(1, 27):
                c = move_cost3(free, u, m, box, box_len, step)
                if c < NO_PATH3:
                    p = u + offset[m]
                    if goal[p] == 0 and rhs[p] == _add(c, g_old):
                        rhs[p] = _best_rhs(g, free, p, offset, box, box_len, step)
                    n = _update_vertex(a, p, n)
            n = _update_vertex(a, u, n)
    sc.size = n
    sc.expanded += done
    return done


@njit(cache=True, nogil=True)
def update_cells3(a, blocked, freed, s):
    """The believed map changed: ``blocked`` and ``freed`` padded voxels, the robot at padded ``s``.
    Adds ``h(s_last, s_start)`` to ``k_m``, recomputes ``rhs`` of the changed voxels and their
    26 neighbours and repairs the queue (run :func:`compute3` next). Returns the voxels recomputed."""
    sc = a.scalars[0]
    sc.km += heuristic3(sc.kind, sc.last, s, sc.x2, sc.y2)
    sc.last = s
    sc.start = s
    free, goal, stamp, offset = a.free, a.goal, a.stamp, a.offset
    for p in blocked:
        free[p] = 0
    for p in freed:
        free[p] = 1
    sc.epoch += 1
    epoch = sc.epoch
    n = sc.size
    touched = 0
    for cells in (blocked, freed):
        for p0 in cells:
            for m in range(27):
                p = p0 + offset[m]
                if stamp[p] == epoch or (free[p] == 0 and goal[p] == 0 and a.g[p] >= NO_PATH3
                                         and a.rhs[p] >= NO_PATH3 and a.pos[p] < 0):
                    continue  # a wall with nothing to repair (the border among them)
                stamp[p] = epoch
                touched += 1
                if goal[p] == 0:
                    a.rhs[p] = _best_rhs(a.g, free, p, offset, a.box, a.box_len, a.step)
                n = _update_vertex(a, p, n)
    sc.size = n
    return touched


@njit(cache=True, nogil=True)
def best_move3(a, bits, diagonal_first):
    """The move ``m`` of :data:`MOVES3` from ``s_start`` of least ``c + g`` among those whose bit is
    set in ``bits``, exact ties to the moves of fewer changed axes (or more: ``diagonal_first``),
    then to the first in ``MOVES3`` order; -1 when none has a finite ``c + g``."""
    g, free = a.g, a.free
    s = a.scalars[0].start
    best = NO_PATH3
    pick = -1
    for rank in range(3):
        want = 3 - rank if diagonal_first else 1 + rank
        for m in range(1, 27):
            if KIND3[m] != want or not (bits >> m) & 1:
                continue
            v = _add(move_cost3(free, s, m, a.box, a.box_len, a.step), g[s + a.offset[m]])
            if v < NO_PATH3 and length3(v) < length3(best):
                best = v
                pick = m
    return pick
