"""Operators on paths over free cells, compiled: the moves of the genetic algorithm and the annealer.

Both planners (:mod:`swarmpath.planners.ga`, :mod:`swarmpath.planners.sa`)
search a space of valid paths from the start to the goal; these are their
moves. A path is an int64 array ``(k, 2)`` of cells ``(x, y)``, each step one
of the 8 moves, no corner cut; every operator returns such a path again.

* :func:`greedy_route` joins two cells by a **randomised greedy best-first
  search** (GBFS; Doran & Michie 1966, Pearl 1984 section 2.3): the frontier
  cell with the least *key* is expanded next, the key being the octile
  distance to the target times ``1 + noise * u`` (``u`` uniform in [0, 1),
  drawn once per cell). A cell enters the frontier once and is never
  reopened, and the cost of the path so far takes no part in the order, so
  this is not a shortest-path search: the route is the tree path through
  which the target was first reached, as long and as crooked as the greedy
  order made it (around a trap it floods the trap first). It is complete over
  the cells it may use: it finds a route whenever one exists in its box.
* :func:`via_route` goes through a waypoint (two greedy routes): the
  waypoint decides on which side of the obstacles the route passes, so
  random waypoints give paths of different shapes (the way path GAs seed a
  varied first generation).
* :func:`construct` makes a first path: a greedy route over the whole grid,
  through a waypoint or not, pulled taut.
* :func:`reroute` is the mutation and the annealer's neighbour: it replaces
  the piece of a path between two of its cells at most ``window`` steps apart
  (the span drawn uniformly or log-uniformly) by a route through a random
  waypoint of the piece's bounding box grown by ``margin`` cells plus
  ``margin_per_step`` a step of span, the routes kept inside that box (a
  bounded window: the rest of the grid is not searched).
* :func:`crossover` cuts two paths at a cell they share and joins the head
  of one to the tail of the other (one-point crossover at a common node);
  the child is valid because both run through that cell.
* :func:`remove_loops` and :func:`tidy_piece` clean a path: a loop (a cell
  visited twice) is cut out, and a piece is pulled taut by
  :func:`swarmpath.kernels.paths.shortcut_kernel` (straight octile pieces over
  free cells). Neither searches: each only replaces a piece of the given
  path by a shorter one between the same two cells.

No operator runs an exact shortest-path search (Dijkstra, A*, breadth-first
search for fewest moves) of the problem: the planners that use them may know
only the grid and octile distances (the fair-play rule of
:mod:`swarmpath.planners.registry`).

Cells inside the kernels are **padded indices**, ``(y + 1) * w2 + x + 1`` with
``w2 = W + 2``, over a grid grown by a border of wall cells (as in
:mod:`swarmpath.kernels.paths`), so a neighbour is one addition and never off
the grid. The working arrays of the searches live in one :class:`Scratch`,
built once per plan by :func:`make_scratch`. Random numbers come from the
caller's generator through :mod:`swarmpath.kernels.rng` (a PCG64 state array,
or the Generator itself), so one seed gives one result.

Hand-written, not scipy or networkx: they offer no greedy best-first search
nor path operators, and a call of theirs per move would cost more than the
move (the planners make thousands of moves a plan).
"""

from __future__ import annotations

from collections import namedtuple

import numpy as np
from numba import njit

from ..cells import MOVES, SQRT2
from .grids import padded
from .heap import pop as _pop
from .heap import push as _push
from .paths import shortcut_kernel
from .rng import rng_draw, rng_load, rng_save

_DX = np.ascontiguousarray(MOVES[1:, 0])
_DY = np.ascontiguousarray(MOVES[1:, 1])

#: Cells looked ahead when a new path is pulled taut whole (:func:`swarmpath.path.tidy`'s default).
BUILD_TIDY_WINDOW = 64

#: The working arrays of the searches over one grid (padded indices, ``n = (H + 2) * (W + 2)``):
#: ``free`` uint8 ``(n,)`` 1 on free cells, 0 on walls and the border; ``w2`` the padded width;
#: ``mark`` int64 ``(n,)`` the stamp of the last search that reached a cell; ``parent`` int64
#: ``(n,)`` the cell it was reached from, or the cell's index in a path; ``heap_key`` float64,
#: ``heap_cell`` int64 ``(n,)`` the frontier; ``clock`` int64 ``(1,)`` the last stamp used;
#: ``region`` uint8 ``(n,)`` 1 on the free cells connected to the start (waypoints come from it);
#: ``goal`` uint8 ``(n,)`` 1 on the cells within the goal tolerance (:func:`goal_length` stops there).
Scratch = namedtuple("Scratch", ["free", "w2", "mark", "parent", "heap_key", "heap_cell", "clock", "region", "goal"])


def make_scratch(blocked: np.ndarray, region: np.ndarray | None = None, goal: np.ndarray | None = None) -> Scratch:
    """The :class:`Scratch` of a grid.

    Parameters
    ----------
    blocked : bool array ``(H, W)``
        True on obstacle cells.
    region : bool array ``(H, W)``, optional
        The cells waypoints may be drawn from (default: every free cell).
    goal : bool array ``(H, W)``, optional
        The cells within the goal tolerance (default: none; :func:`goal_length` is then the whole length).
    """
    blocked = np.asarray(blocked, dtype=bool)
    w = blocked.shape[1]
    free = padded(~blocked).reshape(-1)
    reg = free.copy() if region is None else padded(np.asarray(region, dtype=bool) & ~blocked).reshape(-1)
    n = free.shape[0]
    at_goal = np.zeros(n, np.uint8) if goal is None else padded(np.asarray(goal, dtype=bool)).reshape(-1)
    return Scratch(free, np.int64(w + 2), np.zeros(n, np.int64), np.zeros(n, np.int64), np.zeros(n, np.float64),
                   np.zeros(n, np.int64), np.zeros(1, np.int64), reg, at_goal)


@njit(cache=True, nogil=True, inline="always")
def _uniform(rs):
    st = rng_load(rs)
    st, u = rng_draw(st)
    rng_save(st, rs)
    return u


@njit(cache=True, nogil=True)
def uniform(rs):
    """One uniform double in [0, 1) from ``rs`` (a PCG64 state array or a Generator)."""
    return _uniform(rs)


@njit(cache=True, nogil=True)
def below(rs, n):
    """A uniform integer in ``0 .. n - 1`` (``n >= 1``)."""
    i = int(_uniform(rs) * n)
    return i if i < n else n - 1


@njit(cache=True, nogil=True, inline="always")
def _octile(ax, ay, bx, by):
    dx = abs(bx - ax)
    dy = abs(by - ay)
    lo = min(dx, dy)
    return (max(dx, dy) - lo) + SQRT2 * lo


@njit(cache=True, nogil=True)
def path_length(path):
    """Octile length of a path ``(k, 2)``: 1 a straight step, sqrt 2 a diagonal one, in cells."""
    total = 0.0
    for i in range(1, path.shape[0]):
        if path[i, 0] != path[i - 1, 0] and path[i, 1] != path[i - 1, 1]:
            total += SQRT2
        elif path[i, 0] != path[i - 1, 0] or path[i, 1] != path[i - 1, 1]:
            total += 1.0
    return total


@njit(cache=True, nogil=True)
def goal_length(scr, path):
    """Octile length of ``path`` ``(k, 2)`` up to its first cell within the goal tolerance
    (``scr.goal``; the whole path when none is), cells: the fitness of the GA and the energy
    of the annealer, the length the result reports once the path is cut there."""
    w2 = scr.w2
    total = 0.0
    for i in range(path.shape[0] - 1):
        if scr.goal[(path[i, 1] + 1) * w2 + path[i, 0] + 1] != 0:
            break
        if path[i + 1, 0] != path[i, 0] and path[i + 1, 1] != path[i, 1]:
            total += SQRT2
        elif path[i + 1, 0] != path[i, 0] or path[i + 1, 1] != path[i, 1]:
            total += 1.0
    return total


@njit(cache=True, nogil=True)
def greedy_route(scr, rs, ax, ay, bx, by, x0, y0, x1, y1, noise):
    """A route from ``(ax, ay)`` to ``(bx, by)`` by randomised greedy best-first search.

    Parameters
    ----------
    scr : Scratch
    rs : uint64 array ``(4,)`` or np.random.Generator
        The random stream.
    ax, ay, bx, by : int
        The two cells (free, inside the box).
    x0, y0, x1, y1 : int
        The box the route stays in, cells, inclusive.
    noise : float
        The key of a cell is its octile distance to ``b`` times ``1 + noise * u``,
        ``u`` uniform in [0, 1); 0 is plain greedy best-first search.

    Returns
    -------
    int64 array ``(k, 2)``
        The route, both ends included; ``(0, 2)`` when none exists inside the box.
    """
    free = scr.free
    w2 = scr.w2
    mark = scr.mark
    parent = scr.parent
    keys = scr.heap_key
    cells = scr.heap_cell
    scr.clock[0] += 1
    stamp = scr.clock[0]
    a = (ay + 1) * w2 + ax + 1
    b = (by + 1) * w2 + bx + 1
    mark[a] = stamp
    parent[a] = -1
    found = a == b
    n = _push(keys, cells, 0, 0.0, a)
    st = rng_load(rs)
    while n > 0 and not found:
        c, n = _pop(keys, cells, n)
        cy = c // w2 - 1
        cx = c - (cy + 1) * w2 - 1
        for m in range(8):
            dx = _DX[m]
            dy = _DY[m]
            q = c + dy * w2 + dx
            if free[q] == 0 or mark[q] == stamp:
                continue
            if dx != 0 and dy != 0 and (free[c + dx] == 0 or free[c + dy * w2] == 0):
                continue
            qx = cx + dx
            qy = cy + dy
            if qx < x0 or qx > x1 or qy < y0 or qy > y1:
                continue
            mark[q] = stamp
            parent[q] = c
            if q == b:
                found = True
                break
            st, u = rng_draw(st)
            n = _push(keys, cells, n, _octile(qx, qy, bx, by) * (1.0 + noise * u), q)
    rng_save(st, rs)
    if not found:
        return np.zeros((0, 2), dtype=np.int64)
    k = 1
    c = b
    while parent[c] >= 0:
        c = parent[c]
        k += 1
    out = np.empty((k, 2), dtype=np.int64)
    c = b
    for i in range(k - 1, -1, -1):
        y = c // w2 - 1
        out[i, 0] = c - (y + 1) * w2 - 1
        out[i, 1] = y
        c = parent[c]
    return out


@njit(cache=True, nogil=True)
def random_waypoint(scr, rs, x0, y0, x1, y1, tries):
    """A free cell of the scratch's region drawn uniformly in the box ``x0..x1, y0..y1``
    (``tries`` draws at most); ``(-1, -1)`` when every draw fell on a wall."""
    w2 = scr.w2
    for _ in range(tries):
        x = x0 + below(rs, x1 - x0 + 1)
        y = y0 + below(rs, y1 - y0 + 1)
        if scr.region[(y + 1) * w2 + x + 1] != 0:
            return x, y
    return -1, -1


@njit(cache=True, nogil=True)
def join(a, b):
    """Path ``a`` followed by path ``b``, whose first cell is ``a``'s last (kept once)."""
    if a.shape[0] == 0:
        return b.copy()
    out = np.empty((a.shape[0] + b.shape[0] - 1, 2), dtype=np.int64)
    out[: a.shape[0]] = a
    out[a.shape[0]:] = b[1:]
    return out


@njit(cache=True, nogil=True)
def via_route(scr, rs, ax, ay, wx, wy, bx, by, x0, y0, x1, y1, noise):
    """A route from ``a`` through the waypoint ``w`` to ``b`` (two :func:`greedy_route` calls in the box),
    loops cut out; ``(0, 2)`` when either leg has no route in the box. ``wx < 0``: no waypoint."""
    if wx < 0 or (wx == ax and wy == ay) or (wx == bx and wy == by):
        return greedy_route(scr, rs, ax, ay, bx, by, x0, y0, x1, y1, noise)
    first = greedy_route(scr, rs, ax, ay, wx, wy, x0, y0, x1, y1, noise)
    if first.shape[0] == 0:
        return first
    second = greedy_route(scr, rs, wx, wy, bx, by, x0, y0, x1, y1, noise)
    if second.shape[0] == 0:
        return second
    return remove_loops(scr, join(first, second))


@njit(cache=True, nogil=True)
def remove_loops(scr, path):
    """``path`` with every loop cut out: when a cell comes back, everything between its two
    visits goes (the result equals :func:`swarmpath.kernels.paths.remove_loops_kernel`'s, in
    ``O(k)`` with the scratch's stamps instead of a dictionary)."""
    w2 = scr.w2
    mark = scr.mark
    where = scr.parent
    scr.clock[0] += 1
    stamp = scr.clock[0]
    k = path.shape[0]
    out = np.empty((k, 2), dtype=np.int64)
    n = 0
    for i in range(k):
        c = (path[i, 1] + 1) * w2 + path[i, 0] + 1
        if mark[c] == stamp:
            back = where[c]
            for t in range(back + 1, n):  # forget the cells of the loop
                mark[(out[t, 1] + 1) * w2 + out[t, 0] + 1] = 0
            n = back + 1
            continue
        mark[c] = stamp
        where[c] = n
        out[n, 0] = path[i, 0]
        out[n, 1] = path[i, 1]
        n += 1
    return out[:n].copy()


@njit(cache=True, nogil=True)
def splice(path, i, j, piece):
    """``path`` with its cells ``i..j`` replaced by ``piece`` (which runs from ``path[i]`` to ``path[j]``)."""
    k = path.shape[0]
    m = piece.shape[0]
    out = np.empty((i + m + k - j - 1, 2), dtype=np.int64)
    out[:i] = path[:i]
    out[i:i + m] = piece
    out[i + m:] = path[j + 1:]
    return out


@njit(cache=True, nogil=True)
def tidy_piece(scr, path, i, j, window, passes):
    """``path`` with its cells ``i..j`` pulled taut (:func:`~swarmpath.kernels.paths.shortcut_kernel`,
    ``window`` cells ahead, ``passes`` at most), then its loops cut out."""
    i = max(i, 0)
    j = min(j, path.shape[0] - 1)
    if j - i < 2:
        return path
    piece = shortcut_kernel(path[i:j + 1].copy(), scr.free, scr.w2, window, passes)
    if piece.shape[0] == j - i + 1:
        return path
    return remove_loops(scr, splice(path, i, j, piece))


@njit(cache=True, nogil=True)
def construct(scr, rs, sx, sy, gx, gy, noise, waypoint_rate, spread, tries):
    """A valid path from ``s`` to ``g`` (an individual of the first generation, the annealer's start).

    With probability ``waypoint_rate`` it passes a waypoint drawn from the
    region inside the box of ``s`` and ``g`` grown by ``spread`` times their
    octile distance (at least 2 cells) on every side; the routes may use the
    whole grid. The path is then tidied whole. ``(0, 2)`` when no route exists.
    """
    h = scr.free.shape[0] // scr.w2 - 2
    w = scr.w2 - 2
    wx, wy = -1, -1
    if _uniform(rs) < waypoint_rate:
        grow = int(spread * _octile(sx, sy, gx, gy)) + 2
        wx, wy = random_waypoint(scr, rs, max(min(sx, gx) - grow, 0), max(min(sy, gy) - grow, 0),
                                 min(max(sx, gx) + grow, w - 1), min(max(sy, gy) + grow, h - 1), tries)
    path = via_route(scr, rs, sx, sy, wx, wy, gx, gy, 0, 0, w - 1, h - 1, noise)
    if path.shape[0] == 0 and wx >= 0:
        path = greedy_route(scr, rs, sx, sy, gx, gy, 0, 0, w - 1, h - 1, noise)
    if path.shape[0] == 0:
        return path
    return tidy_piece(scr, path, 0, path.shape[0] - 1, BUILD_TIDY_WINDOW, 8)


@njit(cache=True, nogil=True)
def reroute(scr, rs, path, window, log_spans, margin, margin_per_step, noise, tidy_window, tries):
    """The mutation (and the annealer's neighbour): a piece of ``path`` re-routed through a waypoint.

    The span ``j - i`` is drawn in ``2..min(window, k - 1)``, uniformly or (``log_spans``)
    log-uniformly, ``2 (top / 2)^u``; then ``i`` uniformly. The piece between the cells
    ``i`` and ``j`` is replaced by :func:`via_route` through a waypoint drawn in the
    piece's bounding box grown by ``margin + margin_per_step * span`` cells, both routes
    kept in that box (the bounded window); the new piece and ``tidy_window`` cells
    either side are pulled taut and the loops cut.

    Parameters
    ----------
    scr : Scratch
    rs : uint64 array ``(4,)`` or np.random.Generator
    path : int64 ``(k, 2)``
        A valid path without loops.
    window : int
        Largest span, steps.
    log_spans : bool
    margin : int
        Cells.
    margin_per_step : float
        Cells per step of span.
    noise : float
        Of :func:`greedy_route`.
    tidy_window : int
        Of :func:`tidy_piece`, cells.
    tries : int
        Of :func:`random_waypoint`.

    Returns
    -------
    int64 array ``(k', 2)``
        The new path, or ``path`` itself when the path has fewer than 3 cells
        or no route was found in the box.
    """
    k = path.shape[0]
    if k < 3:
        return path
    h = scr.free.shape[0] // scr.w2 - 2
    w = scr.w2 - 2
    top = min(window, k - 1)
    if log_spans:  # span = 2 (top / 2)^u, u uniform: as many short as long re-routes per octave
        span = min(max(int(2.0 * (top / 2.0) ** _uniform(rs)), 2), top)
    else:
        span = 2 + below(rs, max(top - 1, 1))
    i = below(rs, k - span)
    j = i + span
    margin = margin + int(margin_per_step * span)
    x0 = x1 = path[i, 0]
    y0 = y1 = path[i, 1]
    for t in range(i + 1, j + 1):
        x0 = min(x0, path[t, 0])
        x1 = max(x1, path[t, 0])
        y0 = min(y0, path[t, 1])
        y1 = max(y1, path[t, 1])
    x0 = max(x0 - margin, 0)
    y0 = max(y0 - margin, 0)
    x1 = min(x1 + margin, w - 1)
    y1 = min(y1 + margin, h - 1)
    wx, wy = random_waypoint(scr, rs, x0, y0, x1, y1, tries)
    piece = via_route(scr, rs, path[i, 0], path[i, 1], wx, wy, path[j, 0], path[j, 1], x0, y0, x1, y1, noise)
    if piece.shape[0] == 0:
        return path
    out = remove_loops(scr, splice(path, i, j, piece))
    lo = max(i - tidy_window, 0)
    hi = min(i + piece.shape[0] + tidy_window, out.shape[0] - 1)
    return tidy_piece(scr, out, lo, hi, tidy_window, 2)


@njit(cache=True, nogil=True)
def crossover(scr, rs, a, b, tidy_window):
    """One child of ``a`` and ``b`` (both from the same start to the same goal): ``a`` up to a
    cell the two share, then ``b`` from that cell on, drawn uniformly among the shared cells
    other than the two ends; the joint and ``tidy_window`` cells either side are pulled taut.
    ``a`` itself when they share no other cell. (Cells of ``a`` must be distinct: loops cut.)"""
    w2 = scr.w2
    mark = scr.mark
    where = scr.parent
    scr.clock[0] += 1
    stamp = scr.clock[0]
    for i in range(1, a.shape[0] - 1):
        c = (a[i, 1] + 1) * w2 + a[i, 0] + 1
        mark[c] = stamp
        where[c] = i
    shared = 0
    for j in range(1, b.shape[0] - 1):
        if mark[(b[j, 1] + 1) * w2 + b[j, 0] + 1] == stamp:
            shared += 1
    if shared == 0:
        return a
    pick = below(rs, shared)
    ia = 0
    jb = 0
    for j in range(1, b.shape[0] - 1):
        c = (b[j, 1] + 1) * w2 + b[j, 0] + 1
        if mark[c] == stamp:
            if pick == 0:
                ia = where[c]
                jb = j
                break
            pick -= 1
    child = np.empty((ia + b.shape[0] - jb, 2), dtype=np.int64)
    child[:ia] = a[:ia]
    child[ia:] = b[jb:]
    child = remove_loops(scr, child)
    return tidy_piece(scr, child, ia - tidy_window, ia + tidy_window, tidy_window, 2)
