"""D* Lite (Koenig and Likhachev 2002), the optimised version, on the grid of any dimension.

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

*The graph* is the move table of the grid's dimension
(:func:`swarmpath.cells.move_table`: 8 moves in 2D, 26 in 3D), as flat steps of
the padded grid: a move costs 1, sqrt 2 or sqrt 3 (the axes it changes) and is
legal when every cell of the box it spans is believed free (no corner or edge
cutting); a move touching a cell believed blocked costs ``inf``. ``max_axes``
drops the moves that change more axes (a robot that never senses its diagonal
neighbours may not take those moves). The rule is symmetric, so predecessors
are successors.

*Edge changes.* A cell becoming blocked or free changes the moves into and out
of it and the diagonal moves whose boxes hold it; their sources are the cell and
its neighbours. :func:`update_cells` recomputes those (each once a call) with
the full minimum over their moves: the paper's per-edge test would save at most
those reads a cell.

*Exact distances.* ``g``, ``rhs``, the heuristic and ``k_m`` are kept as counts
of moves of each kind, packed in one int64 (:data:`PACKING`: in 2D ``a << 32 | b``,
``a`` straight and ``b`` diagonal moves; in 3D ``a << 42 | b << 21 | c``, ``c``
space diagonals), added exactly in integers, and compared by their lengths
``a + b sqrt 2 + c sqrt 3``, rounded once (distinct counts of these sizes never
round to equal or misordered floats, see :mod:`swarmpath.kernels.repair`). The
paper's guarantees rest on exact ties: a cell whose key ties the robot's in
``k1`` and is lower in ``k2`` must be taken before the search stops. Float sums
in another order break such ties by rounding, the search stops with stale cells
beside the robot's path, and the robot following the least ``c + g`` walks into
them and back (measured on the ``rooms`` arenas). So the heuristic is octile
(the exact distance on an empty grid: in 3D ``c`` the smallest axis difference,
``b`` the middle one less it, ``a`` the largest less the middle) or zero, both
counts of moves.

Encodings (read and written only as said here):

* cells are flat indices of the grid padded by one wall cell (:func:`padded_cell`);
  ``free`` is 1 on cells believed free, 0 on blocked cells and the border;
* ``g``, ``rhs``, ``km`` and heuristics: packed counts; :data:`NO_PATH` is inf;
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
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit

from ..cells import MOVES, SQRT2, SQRT3, move_table
from .grids import box_offsets

_DX = np.ascontiguousarray(MOVES[:, 0])
_DY = np.ascontiguousarray(MOVES[:, 1])

#: No path (blocked, cut off, the border): above every packed count that occurs, in 2D and 3D.
NO_PATH = np.int64(1 << 62)

#: ``(sa, sb, mb, mc)`` per dimension: a packed count ``x`` holds ``x >> sa`` straight moves,
#: ``(x >> sb) & mb`` face diagonals and ``x & mc`` space diagonals.
_P2 = (32, 0, (1 << 32) - 1, 0)
_P3 = (42, 21, (1 << 21) - 1, (1 << 21) - 1)
PACKING = {2: _P2, 3: _P3}

#: Heuristic codes, by name: octile (exact on an empty grid), zero (no heuristic).
HEURISTICS = {"octile": 0, "zero": 1}

#: The scalars of :class:`DStarArrays` (one record).
SCALARS = np.dtype([
    ("nx", np.int64), ("ny", np.int64),  # grid width and height (or depth), cells
    ("x2", np.int64), ("plane", np.int64),  # padded row length; padded plane size in 3D, 0 in 2D
    ("start", np.int64), ("last", np.int64),  # s_start, and s_last of the last map change (padded flat)
    ("size", np.int64),  # entries in the heap
    ("kind", np.int64),  # the heuristic (HEURISTICS)
    ("expanded", np.int64),  # cells made consistent by compute (over- or underconsistent), in all
    ("epoch", np.int64),  # the last update_cells call
    ("km", np.int64),  # the key modifier k_m, packed moves
], align=True)


class DStarArrays(NamedTuple):
    """The state of one D* Lite search over a grid ``(H, W)`` or ``(Z, Y, X)``; ``N`` cells padded, ``M`` moves."""

    g: np.ndarray  #: int64 (N,): distance to the goal, packed moves (NO_PATH: none known)
    rhs: np.ndarray  #: int64 (N,): one-step look-ahead of g
    free: np.ndarray  #: uint8 (N,): 1 on cells believed free
    goal: np.ndarray  #: uint8 (N,): 1 on goal cells
    key: np.ndarray  #: float64 (N, 2): the key of heap entry i (lengths, cells)
    heap: np.ndarray  #: int64 (N,): the cell of heap entry i
    pos: np.ndarray  #: int64 (N,): the heap entry of cell p, -1 not queued
    stamp: np.ndarray  #: int64 (N,): see the module docstring
    moves: np.ndarray  #: int64 (M, 4 + 2**dims - 1): a move of move_table a row, columns OFFSET ... BOX
    scalars: np.ndarray  #: SCALARS (1,)


#: Columns of :attr:`DStarArrays.moves`: the move's flat step, the cells of its box, its packed cost
#: (NO_PATH for a move the robot never takes), the axes it changes (0 staying), then the flat
#: offsets of the cells of its box (the target last).
OFFSET, BOX_LEN, STEP, AXES, BOX = 0, 1, 2, 3, 4


def units(dims: int) -> np.ndarray:
    """int64 ``(4,)``: the packed count of staying, one straight, one face and one space diagonal move."""
    sa, sb, _, mc = PACKING[dims]
    return np.array([0, 1 << sa, 1 << sb, 1 if mc else 0], dtype=np.int64)


def new_arrays(free: np.ndarray, goal: np.ndarray, kind: int, max_axes: int | None = None) -> DStarArrays:
    """A search over ``free`` / ``goal`` (uint8, the grid padded by one cell: ``(H + 2, W + 2)`` or
    ``(Z + 2, Y + 2, X + 2)``), not started (see :func:`start_search`); the graph has the moves
    that change at most ``max_axes`` axes (None: all)."""
    dims = free.ndim
    moves, _ = move_table(dims)
    padded = free.shape[::-1]  # x first
    strides = np.cumprod((1,) + padded[:-1]).astype(np.int64)
    box, box_len = box_offsets(moves, strides)
    axes = np.count_nonzero(moves, axis=1).astype(np.int64)
    max_axes = dims if max_axes is None else max_axes
    step = np.where(axes <= max_axes, units(dims)[axes], NO_PATH).astype(np.int64)
    table = np.concatenate([np.stack([moves @ strides, box_len, step, axes], axis=1), box], axis=1)
    n = free.size
    sc = np.zeros(1, dtype=SCALARS)
    r = sc[0]
    r["nx"], r["ny"], r["x2"], r["kind"] = padded[0] - 2, padded[1] - 2, padded[0], kind
    r["plane"] = padded[0] * padded[1] if dims == 3 else 0
    return DStarArrays(np.full(n, NO_PATH), np.full(n, NO_PATH), np.ascontiguousarray(free.reshape(-1), np.uint8),
                       np.ascontiguousarray(goal.reshape(-1), np.uint8), np.zeros((n, 2)), np.zeros(n, np.int64),
                       np.full(n, -1, dtype=np.int64), np.zeros(n, dtype=np.int64),
                       np.ascontiguousarray(table, dtype=np.int64), sc)


def padded_cell(cell, shape) -> int:
    """The padded flat index of ``cell`` ``(x, y)`` / ``(x, y, z)`` in a grid of ``shape`` ``(H, W)`` /
    ``(Z, Y, X)``: ``(y + 1) (W + 2) + x + 1``, ``((z + 1) (Y + 2) + y + 1) (X + 2) + x + 1``."""
    if len(shape) == 2:
        return (int(cell[1]) + 1) * (shape[1] + 2) + int(cell[0]) + 1
    return ((int(cell[2]) + 1) * (shape[1] + 2) + int(cell[1]) + 1) * (shape[2] + 2) + int(cell[0]) + 1


def lengths(a: DStarArrays, values: np.ndarray) -> np.ndarray:
    """float64: the lengths of packed counts ``values`` of search ``a`` (finite ones only), cells."""
    sc = a.scalars[0]
    sa, sb, mb, mc = PACKING[3 if sc["plane"] else 2]
    v = np.asarray(values, dtype=np.int64)
    return (v >> sa).astype(np.float64) + ((v >> sb) & mb).astype(np.float64) * math.sqrt(2) \
        + (v & mc).astype(np.float64) * math.sqrt(3)


def expanded_layer(a: DStarArrays | None, shape) -> np.ndarray | None:
    """float ``shape``: the believed distance to the goal of the cells ``a`` has expanded (those with a
    finite ``g``) and believes free, cells; NaN elsewhere (a cell sensed blocked may keep the ``g`` of
    before). None before the first search."""
    if a is None:
        return None
    inner = (slice(1, -1),) * len(shape)
    padded = tuple(s + 2 for s in shape)
    g = a.g.reshape(padded)[inner]
    out = np.full(g.shape, np.nan)
    done = (g < NO_PATH) & (a.free.reshape(padded)[inner] != 0)
    out[done] = lengths(a, g[done])
    return out


@njit(cache=True, nogil=True, inline="always")
def _length(x, sa, sb, mb, mc):
    """The length of packed moves ``x``, cells: inf for NO_PATH in 3D, a length above every path's in
    2D (``mc == 0``: two kinds of moves, the test left out)."""
    if mc == 0:
        return float(x >> sa) + float(x & mb) * SQRT2
    if x >= NO_PATH:
        return np.inf
    return float(x >> sa) + float((x >> sb) & mb) * SQRT2 + float(x & mc) * SQRT3


@njit(cache=True, nogil=True)
def length(a, x):
    """The length of packed moves ``x`` of search ``a``, cells (inf for NO_PATH)."""
    sc = a.scalars[0]
    sa, sb, mb, mc = _P2 if sc.plane == 0 else _P3
    return np.inf if x >= NO_PATH else _length(x, sa, sb, mb, mc)


@njit(cache=True, nogil=True, inline="always")
def _add(x, y):
    return NO_PATH if x >= NO_PATH or y >= NO_PATH else x + y


@njit(cache=True, nogil=True, inline="always")
def heuristic(kind, a, b, x2, plane, sa, sb):
    """``h`` between padded cells ``a`` and ``b``, packed moves: octile (0) or zero (1); ``plane`` is
    the padded plane's size in 3D, 0 in 2D."""
    if kind == 1:
        return np.int64(0)
    dz = 0
    if plane > 0:
        dz = abs(a // plane - b // plane)
        a = a % plane
        b = b % plane
    dx = abs(a % x2 - b % x2)
    dy = abs(a // x2 - b // x2)
    hi = max(dx, dy, dz)
    lo = min(dx, dy, dz)
    mid = dx + dy + dz - hi - lo
    return (np.int64(hi - mid) << sa) + (np.int64(mid - lo) << sb) + np.int64(lo)


@njit(cache=True, nogil=True, inline="always")
def _to(u, m, offset, x2, nm):
    """The cell move ``m`` leads to from ``u`` (in 2D from the constant table)."""
    if nm == 9:
        return u + _DY[m] * x2 + _DX[m]
    return u + offset[m]


@njit(cache=True, nogil=True, inline="always")
def move_cost(free, u, m, box, box_len, step, x2, nm):
    """``c(u, u + offset[m])`` on the believed map, packed (``step[m]``); NO_PATH when its box holds
    a blocked cell (or the move is not taken). On the 8-connected grid (``nm`` 9) the box is read
    straight from :data:`~swarmpath.cells.MOVES` (the diagonal's two cells beside it)."""
    if free[u] == 0 or step[m] >= NO_PATH:
        return NO_PATH
    if nm == 9:
        if free[u + _DY[m] * x2 + _DX[m]] == 0 or (m % 2 == 0 and (free[u + _DX[m]] == 0 or free[u + _DY[m] * x2] == 0)):
            return NO_PATH
        return step[m]
    for j in range(box_len[m]):
        if free[u + box[m, j]] == 0:
            return NO_PATH
    return step[m]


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
def _key(g, rhs, u, start, km, kind, x2, plane, sa, sb, mb, mc):
    """CalculateKey(u): the lengths of ``min(g, rhs) + h(s_start, u) + k_m`` and ``min(g, rhs)``."""
    gu = g[u]
    ru = rhs[u]
    k2 = gu if _length(gu, sa, sb, mb, mc) <= _length(ru, sa, sb, mb, mc) else ru
    return _length(_add(k2, heuristic(kind, start, u, x2, plane, sa, sb) + km), sa, sb, mb, mc), \
        _length(k2, sa, sb, mb, mc)


@njit(cache=True, nogil=True, inline="always")
def _vertex(g, rhs, key, heap, pos, u, n, start, km, kind, x2, plane, sa, sb, mb, mc):
    """UpdateVertex(u) of the paper's figure 4; returns the heap's size."""
    if g[u] != rhs[u]:
        k1, k2 = _key(g, rhs, u, start, km, kind, x2, plane, sa, sb, mb, mc)
        return _put(key, heap, pos, u, k1, k2, n)
    if pos[u] >= 0:
        return _drop(key, heap, pos, u, n)
    return n


@njit(cache=True, nogil=True)
def _update_vertex(a, u, n):
    """UpdateVertex(u) with the scalars of ``a``; returns the heap's size."""
    sc = a.scalars[0]
    sa, sb, mb, mc = _P2 if sc.plane == 0 else _P3
    return _vertex(a.g, a.rhs, a.key, a.heap, a.pos, u, n, sc.start, sc.km, sc.kind, sc.x2, sc.plane, sa, sb, mb, mc)


@njit(cache=True, nogil=True, inline="always")
def _best_rhs(g, free, u, offset, box, box_len, step, x2, nm, sa, sb, mb, mc):
    """``min over moves u -> s of c(u, s) + g(s)``, packed."""
    best = NO_PATH
    lb = np.inf
    for m in range(1, nm):
        c = move_cost(free, u, m, box, box_len, step, x2, nm)
        if c < NO_PATH:
            v = _add(c, g[_to(u, m, offset, x2, nm)])
            lv = _length(v, sa, sb, mb, mc)
            if lb > lv or (lb == lv and best >= NO_PATH):
                best = v
                lb = lv
    return best


@njit(cache=True, nogil=True)
def start_search(a, s):
    """Initialize() of the paper: every ``g``, ``rhs`` inf, the goal cells' ``rhs`` 0 and queued;
    the robot at padded cell ``s``."""
    sc = a.scalars[0]
    a.g[:] = NO_PATH
    a.rhs[:] = NO_PATH
    a.pos[:] = -1
    sc.km = 0
    sc.start = s
    sc.last = s
    n = 0
    goal = a.goal
    for p in range(goal.shape[0]):
        if goal[p]:
            a.rhs[p] = 0
            n = _update_vertex(a, p, n)
    sc.size = n


@njit(cache=True, nogil=True)
def move_start(a, s):
    """The robot is at padded cell ``s`` now (``s_start``; ``k_m`` grows only with the map, :func:`update_cells`)."""
    a.scalars[0].start = s


@njit(cache=True, nogil=True)
def start_distance(a):
    """``rhs(s_start)``, cells (inf: no path on the believed map): the robot's believed distance to the goal.
    (The optimised search may stop with ``s_start`` overconsistent, its ``g`` not yet lowered.)"""
    return length(a, a.rhs[a.scalars[0].start])


@njit(cache=True, nogil=True)
def start_consistent(a):
    """Whether ``g(s_start) == rhs(s_start)`` or ``s_start`` is overconsistent (what :func:`compute` leaves)."""
    s = a.scalars[0].start
    return length(a, a.rhs[s]) <= length(a, a.g[s])


@njit(cache=True, nogil=True)
def compute(a, budget):
    """ComputeShortestPath() of the paper's figure 4; returns the cells expanded (made consistent).

    At most ``budget`` cells are expanded (0: no limit); the state stays in ``a``, so a further call
    goes on where this one stopped, and calls until one expands fewer than ``budget`` cells do
    exactly what one call without a limit does. (One compiled loop a dimension, its packing and
    move count constants.)"""
    if a.scalars[0].plane == 0:
        return _compute(a, budget, 9, _P2[0], _P2[1], _P2[2], _P2[3])
    return _compute(a, budget, 27, _P3[0], _P3[1], _P3[2], _P3[3])


@njit(cache=True, nogil=True, inline="always")
def _compute(a, budget, nm, sa, sb, mb, mc):
    g, rhs, free, goal, key, heap, pos = a.g, a.rhs, a.free, a.goal, a.key, a.heap, a.pos
    t = a.moves
    offset, box, box_len, step = t[:, OFFSET], t[:, BOX:], t[:, BOX_LEN], t[:, STEP]
    sc = a.scalars[0]
    x2, plane, kind, s, km = sc.x2, sc.plane, sc.kind, sc.start, sc.km
    n = sc.size
    done = 0
    while n > 0 and (budget == 0 or done < budget):
        k1s, k2s = _key(g, rhs, s, s, km, kind, x2, plane, sa, sb, mb, mc)
        top1 = key[0, 0]
        top2 = key[0, 1]
        if not (top1 < k1s or (top1 == k1s and top2 < k2s)
                or _length(rhs[s], sa, sb, mb, mc) > _length(g[s], sa, sb, mb, mc)):
            break
        u = heap[0]
        k1, k2 = _key(g, rhs, u, s, km, kind, x2, plane, sa, sb, mb, mc)
        if top1 < k1 or (top1 == k1 and top2 < k2):  # the key is out of date: raise it
            n = _put(key, heap, pos, u, k1, k2, n)
            continue
        done += 1
        if _length(g[u], sa, sb, mb, mc) > _length(rhs[u], sa, sb, mb, mc):  # overconsistent: a shorter path
            g[u] = rhs[u]
            n = _drop(key, heap, pos, u, n)
            gu = g[u]
            for m in range(1, nm):
                c = move_cost(free, u, m, box, box_len, step, x2, nm)
                if c < NO_PATH:
                    p = _to(u, m, offset, x2, nm)
                    if goal[p] == 0 and _length(c + gu, sa, sb, mb, mc) < _length(rhs[p], sa, sb, mb, mc):
                        rhs[p] = c + gu
                    n = _vertex(g, rhs, key, heap, pos, p, n, s, km, kind, x2, plane, sa, sb, mb, mc)
        else:  # underconsistent: the path through u is lost
            g_old = g[u]
            g[u] = NO_PATH
            for m in range(1, nm):
                c = move_cost(free, u, m, box, box_len, step, x2, nm)
                if c < NO_PATH:
                    p = _to(u, m, offset, x2, nm)
                    if goal[p] == 0 and rhs[p] == c + g_old:
                        rhs[p] = _best_rhs(g, free, p, offset, box, box_len, step, x2, nm, sa, sb, mb, mc)
                    n = _vertex(g, rhs, key, heap, pos, p, n, s, km, kind, x2, plane, sa, sb, mb, mc)
            n = _vertex(g, rhs, key, heap, pos, u, n, s, km, kind, x2, plane, sa, sb, mb, mc)
    sc.size = n
    sc.expanded += done
    return done


@njit(cache=True, nogil=True)
def update_cells(a, blocked, freed, s):
    """The believed map changed: ``blocked`` and ``freed`` cells (flat in the grid without padding,
    ``y * W + x`` / ``(z * Y + y) * X + x``), the robot at padded cell ``s``. Adds
    ``h(s_last, s_start)`` to ``k_m``, recomputes ``rhs`` of the sources of the changed moves (the
    cells and their neighbours) and repairs the queue (run :func:`compute` next). Returns the cells
    recomputed."""
    if a.scalars[0].plane == 0:
        return _update_cells(a, blocked, freed, s, 9, _P2[0], _P2[1], _P2[2], _P2[3])
    return _update_cells(a, blocked, freed, s, 27, _P3[0], _P3[1], _P3[2], _P3[3])


@njit(cache=True, nogil=True, inline="always")
def _update_cells(a, blocked, freed, s, nm, sa, sb, mb, mc):
    sc = a.scalars[0]
    sc.km += heuristic(sc.kind, sc.last, s, sc.x2, sc.plane, sa, sb)
    sc.last = s
    sc.start = s
    free, goal, stamp, g, rhs, pos, key, heap = a.free, a.goal, a.stamp, a.g, a.rhs, a.pos, a.key, a.heap
    t = a.moves
    offset, box, box_len, step = t[:, OFFSET], t[:, BOX:], t[:, BOX_LEN], t[:, STEP]
    nx, ny, x2, y2 = sc.nx, sc.ny, sc.x2, sc.ny + 2
    km, kind, plane = sc.km, sc.kind, sc.plane
    pz = 1 if plane > 0 else 0
    for c in blocked:
        r = c // nx
        free[((r // ny + pz) * y2 + r % ny + 1) * x2 + c % nx + 1] = 0
    for c in freed:
        r = c // nx
        free[((r // ny + pz) * y2 + r % ny + 1) * x2 + c % nx + 1] = 1
    sc.epoch += 1
    epoch = sc.epoch
    n = sc.size
    touched = 0
    for cells in (blocked, freed):
        for c in cells:
            r = c // nx
            p0 = ((r // ny + pz) * y2 + r % ny + 1) * x2 + c % nx + 1
            for m in range(nm):
                p = p0 + offset[m]
                if stamp[p] == epoch or (free[p] == 0 and goal[p] == 0 and g[p] >= NO_PATH
                                         and rhs[p] >= NO_PATH and pos[p] < 0):
                    continue  # a wall with nothing to repair (the border among them)
                stamp[p] = epoch
                touched += 1
                if goal[p] == 0:
                    rhs[p] = _best_rhs(g, free, p, offset, box, box_len, step, x2, nm, sa, sb, mb, mc)
                n = _vertex(g, rhs, key, heap, pos, p, n, s, km, kind, x2, plane, sa, sb, mb, mc)
    sc.size = n
    return touched


@njit(cache=True, nogil=True)
def best_move(a, bits, diagonal_first):
    """The move ``m`` (of :func:`~swarmpath.cells.move_table`) from ``s_start`` of least ``c + g`` among
    those whose bit is set in ``bits`` (the moves allowed now), exact ties going to the moves of fewer
    changed axes (or more: ``diagonal_first``), then to the first in the table's order; -1 when none
    has a finite ``c + g``."""
    g, free, t = a.g, a.free, a.moves
    offset, box, box_len, step, axes = t[:, OFFSET], t[:, BOX:], t[:, BOX_LEN], t[:, STEP], t[:, AXES]
    sc = a.scalars[0]
    s = sc.start
    dims = 2 if sc.plane == 0 else 3
    sa, sb, mb, mc = _P2 if dims == 2 else _P3
    best = np.inf
    pick = -1
    for rank in range(dims):
        want = dims - rank if diagonal_first else 1 + rank
        for m in range(1, axes.shape[0]):
            if axes[m] != want or not (bits >> m) & 1:
                continue
            v = _add(move_cost(free, s, m, box, box_len, step, sc.x2, axes.shape[0]), g[s + offset[m]])
            lv = _length(v, sa, sb, mb, mc)
            if v < NO_PATH and lv < best:
                best = lv
                pick = m
    return pick
