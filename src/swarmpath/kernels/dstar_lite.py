"""D* Lite (Koenig and Likhachev 2002), the optimised version, on the 8-connected grid.

D* Lite searches *backwards*, from the goal cells towards the robot, so that
the distances it keeps stay valid as the robot moves. Every cell ``s`` keeps
``g(s)``, its distance to the goal, and ``rhs(s)``, the one-step look-ahead
``min over moves s -> s' of c(s, s') + g(s')`` (0 on a goal cell). A cell is
consistent when the two agree; the priority queue ``U`` holds exactly the
inconsistent ones, keyed ``[min(g, rhs) + h(s_start, s) + k_m, min(g, rhs)]``
(lexicographic), ``h`` an admissible, consistent estimate of the distance from
the robot's cell ``s_start`` to ``s``. :func:`compute` (ComputeShortestPath of
the paper's figure 4) takes cells from ``U`` until no key below ``s_start``'s is
left and ``s_start`` is not underconsistent: then ``rhs(s_start)`` is the shortest
distance on the believed map (the optimised loop may stop with ``s_start``
overconsistent, its ``g`` not lowered yet), and the robot moves to the neighbour
of least ``c + g``. When
the map changes (:func:`update_cells`), ``k_m`` grows by ``h(s_last, s_start)``
(the *key modifier*: keys already queued stay lower bounds however far the
robot moved, so they need no re-keying), the changed edges' sources get their
``rhs`` again and ``U`` is repaired; the next :func:`compute` reuses every
``g`` that did not change. Every optimisation of the paper's figure 4 is here:
a key is raised lazily only when a popped cell's key is out of date; an
overconsistent cell lowers its predecessors' ``rhs`` with one addition each;
an underconsistent one recomputes only the predecessors whose ``rhs`` came through it.

*Edge changes.* A cell becoming blocked or free changes the moves into and out
of it and the diagonal moves it stands beside; their sources are the cell and
its eight neighbours. :func:`update_cells` recomputes those (at most nine a
cell, each once a call) with the full minimum over their eight moves: the
paper's per-edge test would save at most those eight reads a cell.

*The graph*: moves of :data:`~swarmpath.cells.MOVES` cost 1 straight and sqrt 2
diagonal, a diagonal only when both orthogonal cells are free (no corner
cutting); a move touching a cell believed blocked costs ``inf``; with
``diagonal`` off the graph is 4-connected (a robot that never senses its
diagonal neighbours may not take those moves). The graph is undirected, so
predecessors are successors.

*Exact distances.* ``g``, ``rhs``, the heuristic and ``k_m`` are kept as counts
of straight and diagonal moves (:func:`swarmpath.kernels.repair.pack`), added
exactly in integers, and compared by their lengths ``a + b sqrt 2``, rounded
once (distinct counts of these sizes never round to equal or misordered floats,
see :mod:`swarmpath.kernels.repair`). The paper's guarantees rest on exact ties:
a cell whose key ties the robot's in ``k1`` and is lower in ``k2`` must be taken
before the search stops. Float sums in another order break such ties by
rounding, the search stops with stale cells beside the robot's path, and the
robot following the least ``c + g`` walks into them and back (measured on the
``rooms`` arenas). So the heuristic is octile or zero, both counts of moves.

Encodings (read and written only as said here):

* cells are flat indices of the grid padded by one wall cell, ``(y + 1) * (W + 2) + x + 1``;
  ``free`` is 1 on cells believed free, 0 on blocked cells and the border;
* ``g``, ``rhs``, ``km`` and heuristics: packed counts ``a << 32 | b`` of ``a``
  straight and ``b`` diagonal moves; :data:`~swarmpath.kernels.repair.NO_PATH` is inf;
* the queue is an indexed binary heap: entry ``i`` holds cell ``heap[i]`` with key
  ``key[i, 0], key[i, 1]``, the lengths of the two packed keys (ties broken by the
  cell index, so the order of expansion is fully defined); ``pos[p]`` is the entry of
  cell ``p``, -1 when ``p`` is not in ``U`` (the paper's ``U.Update`` and ``U.Remove`` need it);
* ``stamp[p] == epoch``: ``p`` has had its ``rhs`` recomputed in this :func:`update_cells`.

Written by hand: D* Lite is an incremental search whose state (``g``, ``rhs``,
the queue) lives across the robot's steps; no library keeps it, and a Python
version costs a hundred times more per expanded cell. The tests check it
against a full search (the optimal length on a known map) and the robot's walk
against the motion rules.

*Volumes* (the functions and arrays named with a 3):

D* Lite (Koenig and Likhachev 2002), the optimised version, on the 26-connected voxel grid.

The algorithm, the queue and its order are those of :mod:`swarmpath.kernels.dstar_lite`
(the 2D kernel, which holds the paper's notes): a backwards search from the goal
voxels, ``g`` and ``rhs`` per voxel, the indexed binary heap of the inconsistent
voxels keyed ``[min(g, rhs) + h(s_start, s) + k_m, min(g, rhs)]``, ties by the voxel
index. The heap operations are that kernel's (``_put``, ``_drop``); what differs is
the graph, read from a move table instead of unrolled:

* the moves are :data:`swarmpath.cells.MOVES3` (26 neighbours), as flat steps of the
  padded volume (:func:`swarmpath.kernels.bucket_search.move_offsets`); a move costs
  1, sqrt 2 or sqrt 3 and is legal when every voxel of the box it spans is believed
  free (no corner or edge cutting, :func:`swarmpath.kernels.grids.legal_move_bits`'s rule); the rule is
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

from ..cells import MOVES, MOVES3, SQRT2, SQRT3
from .repair import DIAGONAL, NO_PATH, STRAIGHT, moves_distance, pack
from .bucket_search import move_offsets

_DX = np.ascontiguousarray(MOVES[:, 0])
_DY = np.ascontiguousarray(MOVES[:, 1])
#: ``STEP[m]``: the packed moves of move ``m`` of MOVES (0 staying, then straight and diagonal in turn).
STEP = np.array([0] + [STRAIGHT, DIAGONAL] * 4, dtype=np.int64)

#: Heuristic codes, by name: octile (exact on an empty 8-connected grid), zero (no heuristic).
HEURISTICS = {"octile": 0, "zero": 1}

#: The scalars of :class:`DStarArrays` (one record).
SCALARS = np.dtype([
    ("w", np.int64), ("h", np.int64),  # grid width and height, cells
    ("start", np.int64), ("last", np.int64),  # s_start, and s_last of the last map change (padded flat)
    ("size", np.int64),  # entries in the heap
    ("kind", np.int64),  # the heuristic (HEURISTICS)
    ("diagonal", np.int64),  # 1: 8-connected, 0: straight moves only
    ("expanded", np.int64),  # cells made consistent by compute (over- or underconsistent), in all
    ("epoch", np.int64),  # the last update_cells call
    ("km", np.int64),  # the key modifier k_m, packed moves
], align=True)


class DStarArrays(NamedTuple):
    """The state of one D* Lite search over an ``(H, W)`` grid (``N = (H + 2) (W + 2)``)."""

    g: np.ndarray  #: int64 (N,): distance to the goal, packed moves (NO_PATH: none known)
    rhs: np.ndarray  #: int64 (N,): one-step look-ahead of g
    free: np.ndarray  #: uint8 (N,): 1 on cells believed free
    goal: np.ndarray  #: uint8 (N,): 1 on goal cells
    key: np.ndarray  #: float64 (N, 2): the key of heap entry i (lengths, cells)
    heap: np.ndarray  #: int64 (N,): the cell of heap entry i
    pos: np.ndarray  #: int64 (N,): the heap entry of cell p, -1 not queued
    stamp: np.ndarray  #: int64 (N,): see the module docstring
    scalars: np.ndarray  #: SCALARS (1,)


def new_arrays(free: np.ndarray, goal: np.ndarray, kind: int, diagonal: bool = True) -> DStarArrays:
    """A search over ``free`` / ``goal`` (uint8 padded ``(H + 2, W + 2)``), not started (see :func:`start_search`)."""
    h, w = free.shape[0] - 2, free.shape[1] - 2
    n = free.size
    sc = np.zeros(1, dtype=SCALARS)
    sc[0]["w"], sc[0]["h"], sc[0]["kind"], sc[0]["diagonal"] = w, h, kind, int(bool(diagonal))
    return DStarArrays(np.full(n, NO_PATH), np.full(n, NO_PATH), np.ascontiguousarray(free.reshape(-1), np.uint8),
                       np.ascontiguousarray(goal.reshape(-1), np.uint8), np.zeros((n, 2)), np.zeros(n, np.int64),
                       np.full(n, -1, dtype=np.int64), np.zeros(n, dtype=np.int64), sc)


@njit(cache=True, nogil=True, inline="always")
def length(x):
    """The length of packed moves ``x``, cells (inf for NO_PATH)."""
    return np.inf if x >= NO_PATH else moves_distance(x)


@njit(cache=True, nogil=True, inline="always")
def _add(x, y):
    return NO_PATH if x >= NO_PATH or y >= NO_PATH else x + y


@njit(cache=True, nogil=True, inline="always")
def _min(x, y):
    return x if moves_distance(x) <= moves_distance(y) else y


@njit(cache=True, nogil=True, inline="always")
def heuristic(kind, a, b, w2):
    """``h`` between padded cells ``a`` and ``b``, packed moves: octile (0) or zero (1)."""
    if kind == 1:
        return np.int64(0)
    dx = abs(a % w2 - b % w2)
    dy = abs(a // w2 - b // w2)
    lo = min(dx, dy)
    return pack(max(dx, dy) - lo, lo)


@njit(cache=True, nogil=True, inline="always")
def move_cost(free, u, m, w2, diagonal):
    """``c(u, u + MOVES[m])`` on the believed map, packed moves; NO_PATH when it touches a blocked cell
    (or is diagonal and ``diagonal`` is off)."""
    v = u + _DY[m] * w2 + _DX[m]
    if free[u] == 0 or free[v] == 0:
        return NO_PATH
    if m % 2 == 0 and (diagonal == 0 or free[u + _DX[m]] == 0 or free[u + _DY[m] * w2] == 0):
        return NO_PATH
    return STEP[m]


@njit(cache=True, nogil=True, inline="always")
def _before(key, heap, i, j):
    """Whether heap entry ``i`` comes before entry ``j``."""
    if key[i, 0] != key[j, 0]:
        return key[i, 0] < key[j, 0]
    if key[i, 1] != key[j, 1]:
        return key[i, 1] < key[j, 1]
    return heap[i] < heap[j]


@njit(cache=True, nogil=True, inline="always")
def _swap(key, heap, pos, i, j):
    k0 = key[i, 0]
    k1 = key[i, 1]
    key[i, 0] = key[j, 0]
    key[i, 1] = key[j, 1]
    key[j, 0] = k0
    key[j, 1] = k1
    c = heap[i]
    heap[i] = heap[j]
    heap[j] = c
    pos[heap[i]] = i
    pos[heap[j]] = j


@njit(cache=True, nogil=True)
def _sift(key, heap, pos, i, n):
    """Restore the heap order around entry ``i`` (its key changed, either way)."""
    while i > 0 and _before(key, heap, i, (i - 1) >> 1):
        _swap(key, heap, pos, i, (i - 1) >> 1)
        i = (i - 1) >> 1
    while True:
        c = 2 * i + 1
        if c >= n:
            break
        if c + 1 < n and _before(key, heap, c + 1, c):
            c += 1
        if not _before(key, heap, c, i):
            break
        _swap(key, heap, pos, i, c)
        i = c


@njit(cache=True, nogil=True)
def _put(key, heap, pos, p, k1, k2, n):
    """U.Insert / U.Update: cell ``p`` with key ``(k1, k2)`` (lengths); returns the heap's size."""
    i = pos[p]
    if i < 0:
        i = n
        heap[i] = p
        pos[p] = i
        n += 1
    key[i, 0] = k1
    key[i, 1] = k2
    _sift(key, heap, pos, i, n)
    return n


@njit(cache=True, nogil=True)
def _drop(key, heap, pos, p, n):
    """U.Remove: take cell ``p`` out of the heap; returns the heap's size."""
    i = pos[p]
    n -= 1
    if i != n:
        _swap(key, heap, pos, i, n)
        pos[p] = -1
        _sift(key, heap, pos, i, n)
    else:
        pos[p] = -1
    return n


@njit(cache=True, nogil=True, inline="always")
def _key(g, rhs, u, start, km, kind, w2):
    """CalculateKey(u): the lengths of ``min(g, rhs) + h(s_start, u) + k_m`` and ``min(g, rhs)``."""
    k2 = _min(g[u], rhs[u])
    return moves_distance(k2 + heuristic(kind, start, u, w2) + km), moves_distance(k2)


@njit(cache=True, nogil=True)
def _update_vertex(a, u, n):
    """UpdateVertex(u) of the paper's figure 4; returns the heap's size."""
    g, rhs, key, heap, pos = a.g, a.rhs, a.key, a.heap, a.pos
    sc = a.scalars[0]
    if g[u] != rhs[u]:
        k1, k2 = _key(g, rhs, u, sc.start, sc.km, sc.kind, sc.w + 2)
        return _put(key, heap, pos, u, k1, k2, n)
    if pos[u] >= 0:
        return _drop(key, heap, pos, u, n)
    return n


@njit(cache=True, nogil=True)
def _best_rhs(g, free, u, w2, diagonal):
    """``min over moves u -> s of c(u, s) + g(s)``, packed."""
    best = NO_PATH
    for m in range(1, 9):
        c = move_cost(free, u, m, w2, diagonal)
        if c < NO_PATH:
            best = _min(best, _add(c, g[u + _DY[m] * w2 + _DX[m]]))
    return best


@njit(cache=True, nogil=True)
def start_search(a, sx, sy):
    """Initialize() of the paper: every ``g``, ``rhs`` inf, the goal cells' ``rhs`` 0 and queued;
    the robot at ``(sx, sy)``."""
    sc = a.scalars[0]
    w2 = sc.w + 2
    a.g[:] = NO_PATH
    a.rhs[:] = NO_PATH
    a.pos[:] = -1
    sc.km = 0
    sc.start = (sy + 1) * w2 + sx + 1
    sc.last = sc.start
    n = 0
    goal = a.goal
    for p in range(goal.shape[0]):
        if goal[p]:
            a.rhs[p] = 0
            n = _update_vertex(a, p, n)
    sc.size = n


@njit(cache=True, nogil=True)
def move_start(a, sx, sy):
    """The robot is at ``(sx, sy)`` now (``s_start``; ``k_m`` grows only with the map, :func:`update_cells`)."""
    sc = a.scalars[0]
    sc.start = (sy + 1) * (sc.w + 2) + sx + 1


@njit(cache=True, nogil=True)
def start_distance(a):
    """``rhs(s_start)``, cells (inf: no path on the believed map): the robot's believed distance to the goal.
    (The optimised search may stop with ``s_start`` overconsistent, its ``g`` not yet lowered.)"""
    return length(a.rhs[a.scalars[0].start])


@njit(cache=True, nogil=True)
def start_consistent(a):
    """Whether ``g(s_start) == rhs(s_start)`` or ``s_start`` is overconsistent (what :func:`compute` leaves)."""
    s = a.scalars[0].start
    return moves_distance(a.rhs[s]) <= moves_distance(a.g[s])


@njit(cache=True, nogil=True)
def compute(a, budget):
    """ComputeShortestPath() of the paper's figure 4; returns the cells expanded (made consistent).

    At most ``budget`` cells are expanded (0: no limit); the state stays in ``a``, so a further call
    goes on where this one stopped, and calls until one expands fewer than ``budget`` cells do
    exactly what one call without a limit does."""
    g, rhs, free, goal, key, heap, pos = a.g, a.rhs, a.free, a.goal, a.key, a.heap, a.pos
    sc = a.scalars[0]
    w2 = sc.w + 2
    kind = sc.kind
    diagonal = sc.diagonal
    s = sc.start
    km = sc.km
    n = sc.size
    done = 0
    while n > 0 and (budget == 0 or done < budget):
        k1s, k2s = _key(g, rhs, s, s, km, kind, w2)
        top1 = key[0, 0]
        top2 = key[0, 1]
        if not (top1 < k1s or (top1 == k1s and top2 < k2s) or moves_distance(rhs[s]) > moves_distance(g[s])):
            break
        u = heap[0]
        k1, k2 = _key(g, rhs, u, s, km, kind, w2)
        if top1 < k1 or (top1 == k1 and top2 < k2):  # the key is out of date: raise it
            n = _put(key, heap, pos, u, k1, k2, n)
            continue
        done += 1
        if moves_distance(g[u]) > moves_distance(rhs[u]):  # overconsistent: a shorter path found
            g[u] = rhs[u]
            n = _drop(key, heap, pos, u, n)
            gu = g[u]
            for m in range(1, 9):
                c = move_cost(free, u, m, w2, diagonal)
                if c < NO_PATH:
                    p = u + _DY[m] * w2 + _DX[m]
                    if goal[p] == 0 and moves_distance(c + gu) < moves_distance(rhs[p]):
                        rhs[p] = c + gu
                    n = _update_vertex(a, p, n)
        else:  # underconsistent: the path through u is lost
            g_old = g[u]
            g[u] = NO_PATH
            for m in range(1, 9):
                c = move_cost(free, u, m, w2, diagonal)
                if c < NO_PATH:
                    p = u + _DY[m] * w2 + _DX[m]
                    if goal[p] == 0 and rhs[p] == c + g_old:
                        rhs[p] = _best_rhs(g, free, p, w2, diagonal)
                    n = _update_vertex(a, p, n)
            n = _update_vertex(a, u, n)
    sc.size = n
    sc.expanded += done
    return done


@njit(cache=True, nogil=True)
def update_cells(a, blocked, freed, sx, sy):
    """The believed map changed: ``blocked`` and ``freed`` (flat ``y * W + x``) cells, the robot at
    ``(sx, sy)``. Adds ``h(s_last, s_start)`` to ``k_m``, recomputes ``rhs`` of the sources of the
    changed moves and repairs the queue (run :func:`compute` next). Returns the cells recomputed."""
    sc = a.scalars[0]
    w = sc.w
    h = sc.h
    w2 = w + 2
    start = (sy + 1) * w2 + sx + 1
    sc.km += heuristic(sc.kind, sc.last, start, w2)
    sc.last = start
    sc.start = start
    free, goal, stamp = a.free, a.goal, a.stamp
    for c in blocked:
        free[(c // w + 1) * w2 + c % w + 1] = 0
    for c in freed:
        free[(c // w + 1) * w2 + c % w + 1] = 1
    sc.epoch += 1
    epoch = sc.epoch
    n = sc.size
    touched = 0
    for cells in (blocked, freed):
        for c in cells:
            p0 = (c // w + 1) * w2 + c % w + 1
            for m in range(9):
                p = p0 + _DY[m] * w2 + _DX[m]
                x = p % w2
                y = p // w2
                if x < 1 or x > w or y < 1 or y > h or stamp[p] == epoch:
                    continue
                stamp[p] = epoch
                touched += 1
                if goal[p] == 0:
                    a.rhs[p] = _best_rhs(a.g, free, p, w2, sc.diagonal)
                n = _update_vertex(a, p, n)
    sc.size = n
    return touched


@njit(cache=True, nogil=True)
def best_move(a, bits, diagonal_first):
    """The move ``m`` (of :data:`~swarmpath.cells.MOVES`) from ``s_start`` of least ``c + g`` among those
    whose bit is set in ``bits`` (the moves allowed now), exact ties going to diagonal
    (``diagonal_first``) or straight moves, then to the first in ``MOVES`` order; -1 when none
    has a finite ``c + g``."""
    g, free = a.g, a.free
    sc = a.scalars[0]
    w2 = sc.w + 2
    s = sc.start
    best = NO_PATH
    pick = -1
    for rank in range(2):
        for m in range(1, 9):
            if ((m % 2 == 0) == diagonal_first) != (rank == 0) or not (bits >> m) & 1:
                continue
            v = _add(move_cost(free, s, m, w2, sc.diagonal), g[s + _DY[m] * w2 + _DX[m]])
            if v < NO_PATH and moves_distance(v) < moves_distance(best):
                best = v
                pick = m
    return pick


# --------------------------------------------------------------------------- volumes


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
def _add3(x, y):
    return NO_PATH3 if x >= NO_PATH3 or y >= NO_PATH3 else x + y


@njit(cache=True, nogil=True, inline="always")
def _min3(x, y):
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
def _key3(g, rhs, u, start, km, kind, x2, y2):
    k2 = _min3(g[u], rhs[u])
    return length3(k2 + heuristic3(kind, start, u, x2, y2) + km), length3(k2)


@njit(cache=True, nogil=True)
def _update_vertex3(a, u, n):
    """UpdateVertex(u); returns the heap's size."""
    sc = a.scalars[0]
    if a.g[u] != a.rhs[u]:
        k1, k2 = _key3(a.g, a.rhs, u, sc.start, sc.km, sc.kind, sc.x2, sc.y2)
        return _put(a.key, a.heap, a.pos, u, k1, k2, n)
    if a.pos[u] >= 0:
        return _drop(a.key, a.heap, a.pos, u, n)
    return n


@njit(cache=True, nogil=True)
def _best_rhs3(g, free, u, offset, box, box_len, step):
    best = NO_PATH3
    for m in range(1, 27):
        c = move_cost3(free, u, m, box, box_len, step)
        if c < NO_PATH3:
            best = _min3(best, _add3(c, g[u + offset[m]]))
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
            n = _update_vertex3(a, p, n)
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
        k1s, k2s = _key3(g, rhs, s, s, km, kind, x2, y2)
        top1 = key[0, 0]
        top2 = key[0, 1]
        if not (top1 < k1s or (top1 == k1s and top2 < k2s) or length3(rhs[s]) > length3(g[s])):
            break
        u = heap[0]
        k1, k2 = _key3(g, rhs, u, s, km, kind, x2, y2)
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
                    n = _update_vertex3(a, p, n)
        else:
            g_old = g[u]
            g[u] = NO_PATH3
            for m in range(1, 27):
                c = move_cost3(free, u, m, box, box_len, step)
                if c < NO_PATH3:
                    p = u + offset[m]
                    if goal[p] == 0 and rhs[p] == _add3(c, g_old):
                        rhs[p] = _best_rhs3(g, free, p, offset, box, box_len, step)
                    n = _update_vertex3(a, p, n)
            n = _update_vertex3(a, u, n)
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
                    a.rhs[p] = _best_rhs3(a.g, free, p, offset, a.box, a.box_len, a.step)
                n = _update_vertex3(a, p, n)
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
            v = _add3(move_cost3(free, s, m, a.box, a.box_len, a.step), g[s + a.offset[m]])
            if v < NO_PATH3 and length3(v) < length3(best):
                best = v
                pick = m
    return pick
