"""Operators on paths over flat cells of a padded array of any dimension, compiled.

The moves of the genetic algorithm and the annealer (and the ant colony's tidying) on a
volume, written once for any dimension: the moves, their flat steps and the cells their
boxes span come from :func:`swarmpath.cells.move_table` (8 neighbours in 2D, 26 in 3D;
cost 1, sqrt 2, sqrt 3), and a move is legal when every cell of its box is free (no
corner cutting, as :func:`swarmpath.kernels.grids.legal_move_bits` defines it). The
operators are those of :mod:`swarmpath.kernels.path_moves`, with the same fair-play rule
(no exact shortest-path search of the problem):

* :func:`greedy_route`: randomised greedy best-first search (the frontier cell of least
  key first, the key the octile distance to the target times ``1 + noise u``; a cell
  enters the frontier once, never reopened; the cost so far takes no part), kept in a box;
* :func:`via_route`: two greedy routes through a waypoint;
* :func:`construct`: a first path over the whole array, pulled taut;
* :func:`reroute`: a segment of at most ``window`` steps replaced by a route through a
  random waypoint of its bounding box grown by a margin;
* :func:`crossover`: the head of one path and the tail of another joined at a cell they share;
* :func:`remove_loops`, :func:`tidy_piece`, :func:`shortcut`: loops cut, pieces pulled taut
  by straight octile pieces over free cells.

A path is an int64 array ``(k,)`` of **flat padded indices** ``sum((c[a] + 1) * stride[a])``
of the array grown by a border of wall cells (:func:`swarmpath.search.geodesic.padded_index`;
the caller converts back with :func:`swarmpath.search.geodesic.padded_cells`), so a move is
one addition. The octile distance of an offset with sorted absolute differences
``d1 <= ... <= dn`` is ``sqrt n d1 + sqrt (n - 1) (d2 - d1) + ... + (dn - dn-1)``: the length
of a shortest path without obstacles.

The 2D planners keep :mod:`swarmpath.kernels.path_moves`, which unrolls the (x, y) cell
pairs it keeps and draws its random numbers in another order (its results are pinned);
the volume planners use this module, and it holds in 2D as well (the tests run both).
"""

from __future__ import annotations

import math
from collections import namedtuple

import numpy as np
from numba import njit

from ..cells import move_table
from .grids import box_offsets, padded_strides
from .heap import pop as _pop
from .heap import push as _push
from .path_moves import below, uniform
from .rng import rng_draw, rng_load, rng_save

#: Cells looked ahead when a new path is pulled taut whole.
BUILD_TIDY_WINDOW = 64

#: ``ROOTS[n]``: the length of a move that changes ``n`` axes.
ROOTS = np.sqrt(np.arange(4, dtype=np.float64))

#: The working arrays over one padded array of ``dims`` axes (flat padded indices, ``n`` cells):
#: ``free`` uint8 ``(n,)`` 1 on free cells; ``size`` int64 ``(dims,)`` the unpadded sizes, x first;
#: ``stride`` int64 ``(dims,)`` the padded flat step of each axis; ``delta`` int64 ``(M, dims)`` and
#: ``step`` int64 ``(M,)`` the moves but staying (:func:`~swarmpath.cells.move_table` order) and
#: their flat steps; ``box``, ``box_len`` the flat offsets of the cells each move's box spans
#: (the target included); ``code`` int64 ``(3**dims,)`` the move of an offset (its digits
#: ``d + 1`` in base 3, x first; -1 for staying); ``mark``, ``parent`` int64 ``(n,)`` stamps and
#: links of the searches; ``heap_key`` float64, ``heap_cell`` int64 ``(n,)`` the frontier;
#: ``clock`` int64 ``(1,)``; ``region`` uint8 ``(n,)`` 1 on the free cells connected to the start
#: (waypoints); ``goal`` uint8 ``(n,)`` 1 on the cells within the goal tolerance; ``work`` int64
#: ``(8, dims)`` cells and offsets the operators unpack (rows 0-2 :func:`_line`'s, 3-5
#: :func:`greedy_route`'s, 6-7 :func:`shortcut`'s: no allocation in their loops); ``axes`` a tuple of
#: ``dims`` zeros, whose length numba knows when it compiles (the loops over axes are unrolled).
FlatScratch = namedtuple("FlatScratch", ["free", "size", "stride", "delta", "step", "box", "box_len", "code", "mark",
                                         "parent", "heap_key", "heap_cell", "clock", "region", "goal", "work", "axes"])


def _pad(mask: np.ndarray) -> np.ndarray:
    out = np.zeros(tuple(s + 2 for s in mask.shape), dtype=np.uint8)
    out[(slice(1, -1),) * mask.ndim] = mask
    return out.reshape(-1)


def make_scratch(blocked: np.ndarray, region: np.ndarray | None = None,
                 goal: np.ndarray | None = None) -> FlatScratch:
    """The :class:`FlatScratch` of ``blocked`` (a grid ``(H, W)`` or volume ``(Z, Y, X)``, True on
    obstacles), the cells waypoints come from (``region``, default every free one) and the goal
    cells (default none)."""
    blocked = np.asarray(blocked, dtype=bool)
    dims = tuple(blocked.shape[::-1])
    free = _pad(~blocked)
    reg = free.copy() if region is None else _pad(np.asarray(region, dtype=bool) & ~blocked)
    n = free.shape[0]
    at_goal = np.zeros(n, np.uint8) if goal is None else _pad(np.asarray(goal, dtype=bool))
    stride = padded_strides(dims)
    moves = move_table(len(dims))[0][1:]
    box, box_len = box_offsets(moves, stride)
    code = np.full(3 ** len(dims), -1, dtype=np.int64)
    code[(moves + 1) @ 3 ** np.arange(len(dims))] = np.arange(len(moves))
    return FlatScratch(free, np.array(dims, dtype=np.int64), stride, np.ascontiguousarray(moves), moves @ stride,
                       box, box_len, code, np.zeros(n, np.int64), np.zeros(n, np.int64), np.zeros(n, np.float64),
                       np.zeros(n, np.int64), np.zeros(1, np.int64), reg, at_goal,
                       np.zeros((8, len(dims)), np.int64), (0,) * len(dims))


@njit(cache=True, nogil=True, inline="always")
def _unpack(axes, stride, c, out):
    """The cell ``(x, y[, z])`` of flat index ``c`` into ``out`` ``(dims,)``."""
    for a in range(len(axes) - 1, 0, -1):
        q = c // stride[a]
        out[a] = q - 1
        c -= q * stride[a]
    out[0] = c - 1  # x's stride is 1


@njit(cache=True, nogil=True, inline="always")
def _coords(scr, c, out):
    """The cell ``(x, y[, z])`` of flat index ``c`` into ``out`` ``(dims,)``."""
    _unpack(scr.axes, scr.stride, c, out)


@njit(cache=True, nogil=True, inline="always")
def octile(d):
    """The octile distance of an offset whose absolute differences are ``d`` ``(dims,)`` (sorted in
    place): the length of a shortest path without obstacles."""
    n = d.shape[0]
    for i in range(n - 1):  # sorted ascending by compare-exchange (no branches)
        for j in range(n - 1 - i):
            lo = min(d[j], d[j + 1])
            d[j + 1] = max(d[j], d[j + 1])
            d[j] = lo
    total = ROOTS[n] * d[0]
    for i in range(1, n):
        total += ROOTS[n - i] * (d[i] - d[i - 1])
    return total


@njit(cache=True, nogil=True, inline="always")
def _box_free(free, box, box_len, u, m):
    """Whether move ``m`` (an index of the scratch's ``delta``; -1 staying) from flat cell ``u`` is
    legal: every cell of the box it spans besides ``u`` (the target included) is ``free``."""
    if m < 0:
        return True
    for j in range(box_len[m]):
        if free[u + box[m, j]] == 0:
            return False
    return True


@njit(cache=True, nogil=True)
def step_cost(scr, a, b):
    """The cost of the step from flat cell ``a`` to ``b``: 0, 1, sqrt 2 or sqrt 3 (axes that change)."""
    return _step_cost(scr.axes, scr.stride, a, b)


@njit(cache=True, nogil=True, inline="always")
def _step_cost(axes, stride, a, b):
    changed = 0
    for k in range(len(axes) - 1, 0, -1):
        s = stride[k]
        qa = a // s
        qb = b // s
        if qa != qb:
            changed += 1
        a -= qa * s
        b -= qb * s
    if a != b:  # x's stride is 1
        changed += 1
    return ROOTS[changed]


@njit(cache=True, nogil=True)
def path_length(scr, path):
    """The length of ``path`` ``(k,)``, cells."""
    axes, stride = scr.axes, scr.stride
    total = 0.0
    for i in range(1, path.shape[0]):
        total += _step_cost(axes, stride, path[i - 1], path[i])
    return total


@njit(cache=True, nogil=True)
def goal_length(scr, path):
    """The length of ``path`` up to its first goal cell (``scr.goal``; the whole path when none is):
    the GA's fitness and the annealer's energy."""
    axes, stride, goal = scr.axes, scr.stride, scr.goal
    total = 0.0
    for i in range(path.shape[0] - 1):
        if goal[path[i]] != 0:
            break
        total += _step_cost(axes, stride, path[i], path[i + 1])
    return total


@njit(cache=True, nogil=True)
def greedy_route(scr, rs, a, b, lo, hi, noise):
    """A route from flat cell ``a`` to ``b`` by randomised greedy best-first search, every cell in the
    box ``lo..hi`` (int64 ``(dims,)`` each, cell order, inclusive); ``(0,)`` when none exists there."""
    mark = scr.mark
    parent = scr.parent
    keys = scr.heap_key
    cells = scr.heap_cell
    delta = scr.delta
    axes, stride, step, free, box, box_len = scr.axes, scr.stride, scr.step, scr.free, scr.box, scr.box_len
    n_ax = len(axes)
    scr.clock[0] += 1
    stamp = scr.clock[0]
    cb = scr.work[3]
    cc = scr.work[4]
    d = scr.work[5]
    _coords(scr, b, cb)
    mark[a] = stamp
    parent[a] = -1
    found = a == b
    n = _push(keys, cells, 0, 0.0, a)
    st = rng_load(rs)
    while n > 0 and not found:
        c, n = _pop(keys, cells, n)
        _unpack(axes, stride, c, cc)
        for m in range(delta.shape[0]):
            inside = True
            for k in range(n_ax):
                q = cc[k] + delta[m, k]
                if q < lo[k] or q > hi[k]:
                    inside = False
                    break
                d[k] = abs(cb[k] - q)
            if not inside:
                continue
            q = c + step[m]
            if mark[q] == stamp or not _box_free(free, box, box_len, c, m):
                continue
            mark[q] = stamp
            parent[q] = c
            if q == b:
                found = True
                break
            st, u = rng_draw(st)
            n = _push(keys, cells, n, octile(d) * (1.0 + noise * u), q)
    rng_save(st, rs)
    if not found:
        return np.zeros(0, dtype=np.int64)
    k = 1
    c = b
    while parent[c] >= 0:
        c = parent[c]
        k += 1
    out = np.empty(k, dtype=np.int64)
    c = b
    for i in range(k - 1, -1, -1):
        out[i] = c
        c = parent[c]
    return out


@njit(cache=True, nogil=True)
def random_waypoint(scr, rs, lo, hi, tries):
    """A cell of the region drawn uniformly in the box ``lo..hi`` (each axis drawn in turn, x
    first; ``tries`` draws at most); -1 when every draw missed."""
    for _ in range(tries):
        c = 0
        for k in range(len(scr.axes)):
            c += (lo[k] + below(rs, hi[k] - lo[k] + 1) + 1) * scr.stride[k]
        if scr.region[c] != 0:
            return c
    return -1


@njit(cache=True, nogil=True)
def join(a, b):
    """Path ``a`` followed by path ``b``, whose first cell is ``a``'s last (kept once)."""
    if a.shape[0] == 0:
        return b.copy()
    out = np.empty(a.shape[0] + b.shape[0] - 1, dtype=np.int64)
    out[: a.shape[0]] = a
    out[a.shape[0]:] = b[1:]
    return out


@njit(cache=True, nogil=True)
def remove_loops(scr, path):
    """``path`` with every loop cut out (a cell that comes back drops everything between its visits)."""
    mark = scr.mark
    where = scr.parent
    scr.clock[0] += 1
    stamp = scr.clock[0]
    k = path.shape[0]
    out = np.empty(k, dtype=np.int64)
    n = 0
    for i in range(k):
        c = path[i]
        if mark[c] == stamp:
            back = where[c]
            for t in range(back + 1, n):
                mark[out[t]] = 0
            n = back + 1
            continue
        mark[c] = stamp
        where[c] = n
        out[n] = c
        n += 1
    return out[:n].copy()


@njit(cache=True, nogil=True)
def via_route(scr, rs, a, w, b, lo, hi, noise):
    """A route from ``a`` through waypoint ``w`` to ``b`` in the box, loops cut; ``w < 0``: none."""
    if w < 0 or w == a or w == b:
        return greedy_route(scr, rs, a, b, lo, hi, noise)
    first = greedy_route(scr, rs, a, w, lo, hi, noise)
    if first.shape[0] == 0:
        return first
    second = greedy_route(scr, rs, w, b, lo, hi, noise)
    if second.shape[0] == 0:
        return second
    return remove_loops(scr, join(first, second))


@njit(cache=True, nogil=True, inline="always")
def _sign(v):
    return 1 if v > 0 else (-1 if v < 0 else 0)


@njit(cache=True, nogil=True, inline="always")
def _lines(scr):
    """What :func:`_line` reads of the scratch, as one small tuple (it runs for every piece tried)."""
    return scr.axes, scr.stride, scr.free, scr.box, scr.box_len, scr.code, scr.work[0], scr.work[1], scr.work[2]


@njit(cache=True, nogil=True)
def _line(lines, a, b, spread, out):
    """The straight piece from ``a`` to ``b`` into ``out`` (``a`` not written), moving on every axis
    still to go (``spread`` False) or on each axis as its share of the line passes the next cell
    (True); -1 when a cell or a box on it is blocked, else the cells written. ``lines`` is
    :func:`_lines` of the scratch."""
    axes, stride, free, box, box_len, code_of, ca, cb, cur = lines
    n_ax = len(axes)
    _unpack(axes, stride, a, ca)
    _unpack(axes, stride, b, cb)
    total = 0
    for k in range(n_ax):
        total = max(total, abs(cb[k] - ca[k]))
        cur[k] = ca[k]
    c = a
    for t in range(total):
        f = (t + 1) / total if spread else 0.0
        code = 0
        place = 1
        step = 0
        for k in range(n_ax):
            if spread:
                dk = int(math.floor(ca[k] + (cb[k] - ca[k]) * f + 0.5)) - cur[k]  # rounding half up: monotone
            else:
                dk = _sign(cb[k] - cur[k])
            cur[k] += dk
            code += (dk + 1) * place
            place *= 3
            step += dk * stride[k]
        m = code_of[code]
        if m >= 0:
            for j in range(box_len[m]):
                if free[c + box[m, j]] == 0:
                    return -1
        c = c + step
        out[t] = c
    return total


@njit(cache=True, nogil=True)
def straight_piece(lines, a, b, order, out):
    """A straight piece from ``a`` to ``b`` into ``out`` (``b`` included, ``a`` not), or -1 when a cell
    or a box on it is blocked. ``order`` 0 moves on every axis still to go first (diagonals first,
    length the octile distance), 1 the same from ``b`` back (diagonals last, the same length), 2
    spreads each axis's moves evenly along the piece (a line, at least that length). Returns the
    number of cells written; ``lines`` is :func:`_lines` of the scratch."""
    if order != 1:
        return _line(lines, a, b, order == 2, out)
    m = _line(lines, b, a, False, out)  # b -> a without b, a last
    if m < 0:
        return -1
    for t in range(m // 2):
        tmp = out[t]
        out[t] = out[m - 1 - t]
        out[m - 1 - t] = tmp
    for t in range(m - 1):  # out[0] is a: drop it, b last
        out[t] = out[t + 1]
    out[m - 1] = b
    return m


@njit(cache=True, nogil=True)
def _piece_length(axes, stride, a, piece, m):
    total = _step_cost(axes, stride, a, piece[0]) if m > 0 else 0.0
    for t in range(1, m):
        total += _step_cost(axes, stride, piece[t - 1], piece[t])
    return total


@njit(cache=True, nogil=True)
def shortcut(scr, path, window, passes):
    """``path`` pulled taut: from each cell, the farthest cell up to ``window`` ahead whose straight
    piece (:func:`straight_piece`, the three orders tried) is shorter than the path between them and
    free replaces that stretch; ``passes`` rounds at most."""
    axes, stride = scr.axes, scr.stride
    n_ax = len(axes)
    ca = scr.work[6]
    d = scr.work[7]
    cur = path.copy()
    buf = np.empty(window + 2, dtype=np.int64)
    for _ in range(passes):
        k = cur.shape[0]
        if k < 3:
            break
        acc = np.empty(k, dtype=np.float64)
        acc[0] = 0.0
        for i in range(1, k):
            acc[i] = acc[i - 1] + _step_cost(axes, stride, cur[i - 1], cur[i])
        out = np.empty(k, dtype=np.int64)
        n = 0
        out[n] = cur[0]
        n += 1
        i = 0
        changed = False
        lines = _lines(scr)
        while i < k - 1:
            best_j = i + 1
            best_n = -1
            best_order = 0
            j = min(k - 1, i + window)
            _unpack(axes, stride, cur[i], ca)
            while j > i + 1:
                _unpack(axes, stride, cur[j], d)
                far = 0
                for a in range(n_ax):
                    d[a] = abs(d[a] - ca[a])
                    far = max(far, d[a])
                direct = octile(d)
                if direct < acc[j] - acc[i] - 1e-9 and far <= window:
                    for order in range(3):
                        m = straight_piece(lines, cur[i], cur[j], order, buf)
                        if m >= 0 and _piece_length(axes, stride, cur[i], buf, m) < acc[j] - acc[i] - 1e-9:
                            best_j, best_n, best_order = j, m, order
                            break
                    if best_n >= 0:
                        break
                j -= 1
            if best_n >= 0:
                straight_piece(lines, cur[i], cur[best_j], best_order, buf)
                for t in range(best_n):
                    out[n] = buf[t]
                    n += 1
                changed = True
            else:
                out[n] = cur[i + 1]
                n += 1
            i = best_j
        cur = out[:n].copy()
        if not changed:
            break
    return cur


@njit(cache=True, nogil=True)
def splice(path, i, j, piece):
    """``path`` with its cells ``i..j`` replaced by ``piece`` (from ``path[i]`` to ``path[j]``)."""
    k = path.shape[0]
    m = piece.shape[0]
    out = np.empty(i + m + k - j - 1, dtype=np.int64)
    out[:i] = path[:i]
    out[i:i + m] = piece
    out[i + m:] = path[j + 1:]
    return out


@njit(cache=True, nogil=True)
def tidy_piece(scr, path, i, j, window, passes):
    """``path`` with its cells ``i..j`` pulled taut (:func:`shortcut`), then its loops cut."""
    i = max(i, 0)
    j = min(j, path.shape[0] - 1)
    if j - i < 2:
        return path
    piece = shortcut(scr, path[i:j + 1].copy(), window, passes)
    if piece.shape[0] == j - i + 1:
        return path
    return remove_loops(scr, splice(path, i, j, piece))


@njit(cache=True, nogil=True)
def construct(scr, rs, s, g, noise, waypoint_rate, spread, tries):
    """A path from flat cell ``s`` to ``g``: with probability ``waypoint_rate`` through a waypoint of the
    region in the box of ``s`` and ``g`` grown by ``spread`` times their octile distance (+2 cells),
    routes over the whole array, then pulled taut whole. ``(0,)`` when no route exists."""
    n_ax = len(scr.axes)
    lo = np.zeros(n_ax, dtype=np.int64)
    hi = scr.size - 1
    w = -1
    if uniform(rs) < waypoint_rate:
        cs = np.empty(n_ax, dtype=np.int64)
        cg = np.empty(n_ax, dtype=np.int64)
        _coords(scr, s, cs)
        _coords(scr, g, cg)
        blo = np.empty(n_ax, dtype=np.int64)
        bhi = np.empty(n_ax, dtype=np.int64)
        for k in range(n_ax):
            blo[k] = abs(cg[k] - cs[k])
        grow = int(spread * octile(blo)) + 2
        for k in range(n_ax):
            blo[k] = max(min(cs[k], cg[k]) - grow, 0)
            bhi[k] = min(max(cs[k], cg[k]) + grow, hi[k])
        w = random_waypoint(scr, rs, blo, bhi, tries)
    path = via_route(scr, rs, s, w, g, lo, hi, noise)
    if path.shape[0] == 0 and w >= 0:
        path = greedy_route(scr, rs, s, g, lo, hi, noise)
    if path.shape[0] == 0:
        return path
    return tidy_piece(scr, path, 0, path.shape[0] - 1, BUILD_TIDY_WINDOW, 8)


@njit(cache=True, nogil=True)
def reroute(scr, rs, path, window, log_spans, margin, margin_per_step, noise, tidy_window, tries):
    """The mutation (and the annealer's neighbour): the cells ``i..j`` of ``path`` (span drawn in
    ``2..min(window, k - 1)``, uniformly or log-uniformly, then ``i`` uniformly) replaced by a route
    through a waypoint of their bounding box grown by ``margin + margin_per_step * span`` cells,
    the routes kept in that box; the new piece and ``tidy_window`` cells either side pulled taut.
    ``path`` itself when it has fewer than 3 cells or no route was found."""
    k = path.shape[0]
    if k < 3:
        return path
    top = min(window, k - 1)
    if log_spans:
        span = min(max(int(2.0 * (top / 2.0) ** uniform(rs)), 2), top)
    else:
        span = 2 + below(rs, max(top - 1, 1))
    i = below(rs, k - span)
    j = i + span
    grow = margin + int(margin_per_step * span)
    n_ax = len(scr.axes)
    lo = np.empty(n_ax, dtype=np.int64)
    hi = np.empty(n_ax, dtype=np.int64)
    c = np.empty(n_ax, dtype=np.int64)
    _coords(scr, path[i], lo)
    hi[:] = lo
    for t in range(i + 1, j + 1):
        _coords(scr, path[t], c)
        for a in range(n_ax):
            lo[a] = min(lo[a], c[a])
            hi[a] = max(hi[a], c[a])
    for a in range(n_ax):
        lo[a] = max(lo[a] - grow, 0)
        hi[a] = min(hi[a] + grow, scr.size[a] - 1)
    w = random_waypoint(scr, rs, lo, hi, tries)
    piece = via_route(scr, rs, path[i], w, path[j], lo, hi, noise)
    if piece.shape[0] == 0:
        return path
    out = remove_loops(scr, splice(path, i, j, piece))
    a0 = max(i - tidy_window, 0)
    a1 = min(i + piece.shape[0] + tidy_window, out.shape[0] - 1)
    return tidy_piece(scr, out, a0, a1, tidy_window, 2)


@njit(cache=True, nogil=True)
def crossover(scr, rs, a, b, tidy_window):
    """A child of ``a`` and ``b`` (same start, same goal, loops cut): ``a`` up to a cell they share
    (drawn uniformly among the shared ones other than the ends), then ``b`` on; the joint and
    ``tidy_window`` cells either side pulled taut. ``a`` when they share no other cell."""
    mark = scr.mark
    where = scr.parent
    scr.clock[0] += 1
    stamp = scr.clock[0]
    for i in range(1, a.shape[0] - 1):
        mark[a[i]] = stamp
        where[a[i]] = i
    shared = 0
    for j in range(1, b.shape[0] - 1):
        if mark[b[j]] == stamp:
            shared += 1
    if shared == 0:
        return a
    pick = below(rs, shared)
    ia = 0
    jb = 0
    for j in range(1, b.shape[0] - 1):
        if mark[b[j]] == stamp:
            if pick == 0:
                ia = where[b[j]]
                jb = j
                break
            pick -= 1
    child = np.empty(ia + b.shape[0] - jb, dtype=np.int64)
    child[:ia] = a[:ia]
    child[ia:] = b[jb:]
    child = remove_loops(scr, child)
    return tidy_piece(scr, child, ia - tidy_window, ia + tidy_window, tidy_window, 2)


@njit(cache=True, nogil=True)
def legal_path(scr, path):
    """Whether every step of ``path`` is one legal move between free cells."""
    for i in range(path.shape[0]):
        if scr.free[path[i]] == 0:
            return False
    n_ax = len(scr.axes)
    ca = np.empty(n_ax, dtype=np.int64)
    cb = np.empty(n_ax, dtype=np.int64)
    for i in range(1, path.shape[0]):
        _coords(scr, path[i - 1], ca)
        _coords(scr, path[i], cb)
        code = 0
        place = 1
        far = 0
        for a in range(n_ax):
            dk = cb[a] - ca[a]
            far = max(far, abs(dk))
            if far <= 1:
                code += (dk + 1) * place
            place *= 3
        if far != 1 or not _box_free(scr.free, scr.box, scr.box_len, path[i - 1], scr.code[code]):
            return False
    return True
