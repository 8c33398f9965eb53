"""Operators on paths over free voxels, compiled: the moves of the genetic algorithm and the annealer in 3D.

The voxel form of :mod:`swarmpath.kernels.path_moves`, with the same operators
and the same fair-play rule (no exact shortest-path search of the problem):

* :func:`greedy_route`: randomised greedy best-first search (the frontier voxel
  of least key first, the key the 3D octile distance to the target times
  ``1 + noise u``; a voxel enters the frontier once, never reopened; the cost so
  far takes no part), kept in a box;
* :func:`via_route`: two greedy routes through a waypoint;
* :func:`construct`: a first path over the whole volume, pulled taut;
* :func:`reroute`: a segment of at most ``window`` steps replaced by a route
  through a random waypoint of its bounding box grown by a margin;
* :func:`crossover`: the head of one path and the tail of another joined at a
  voxel they share;
* :func:`remove_loops`, :func:`tidy_piece`, :func:`shortcut`: loops cut, pieces
  pulled taut by straight 3D octile pieces over free voxels.

A path is an int64 array ``(k,)`` of **flat padded indices**
``((z + 1) (Y + 2) + y + 1) (X + 2) + x + 1`` of the volume grown by a border of
wall voxels (:func:`swarmpath.search.geodesic.padded_index`; the caller converts
back with :func:`swarmpath.search.geodesic.padded_voxels`), so a move is one
addition from the 26-move table of :data:`swarmpath.cells.MOVES3`. Each step
is one of the 26 moves (cost 1, sqrt 2, sqrt 3), every voxel of the box it
spans free (no corner cutting, as :func:`swarmpath.kernels.grids.legal_move_bits` defines it).

The 2D kernels unroll the (x, y) cell pairs they keep; this module keeps flat
indices and reads the move table, and writes its own loops rather than
branching the 2D kernels (whose results and speed are pinned).
"""

from __future__ import annotations

import math
from collections import namedtuple

import numpy as np
from numba import njit

from ..cells import MOVES3, SQRT2, SQRT3
from .heap import pop as _pop
from .heap import push as _push
from .path_moves import below, uniform
from .rng import rng_draw, rng_load, rng_save

_MOVES = np.ascontiguousarray(MOVES3[1:].astype(np.int64))  # the 26 moves (MOVES3[0] is staying)

#: Voxels looked ahead when a new path is pulled taut whole.
BUILD_TIDY_WINDOW = 64

#: The working arrays over one volume (flat padded indices, ``n = (Z + 2) (Y + 2) (X + 2)``):
#: ``free`` uint8 ``(n,)`` 1 on free voxels; ``size`` int64 ``(3,)`` ``(X, Y, Z)``; ``sy``, ``sz``
#: the flat strides of y and z; ``mark``, ``parent`` int64 ``(n,)`` stamps and links of the
#: searches; ``heap_key`` float64, ``heap_cell`` int64 ``(n,)`` the frontier; ``clock`` int64
#: ``(1,)``; ``region`` uint8 ``(n,)`` 1 on the free voxels connected to the start (waypoints);
#: ``goal`` uint8 ``(n,)`` 1 on the voxels within the goal tolerance.
Scratch3 = namedtuple("Scratch3", ["free", "size", "sy", "sz", "mark", "parent", "heap_key", "heap_cell", "clock",
                                   "region", "goal"])


def _pad(mask: np.ndarray) -> np.ndarray:
    zs, ys, xs = mask.shape
    out = np.zeros((zs + 2, ys + 2, xs + 2), dtype=np.uint8)
    out[1:-1, 1:-1, 1:-1] = mask
    return out.reshape(-1)


def make_scratch3(blocked: np.ndarray, region: np.ndarray | None = None,
                  goal: np.ndarray | None = None) -> Scratch3:
    """The :class:`Scratch3` of a volume ``blocked`` ``(Z, Y, X)`` (True on obstacles), the voxels
    waypoints come from (``region``, default every free one) and the goal voxels (default none)."""
    blocked = np.asarray(blocked, dtype=bool)
    zs, ys, xs = blocked.shape
    free = _pad(~blocked)
    reg = free.copy() if region is None else _pad(np.asarray(region, dtype=bool) & ~blocked)
    n = free.shape[0]
    at_goal = np.zeros(n, np.uint8) if goal is None else _pad(np.asarray(goal, dtype=bool))
    sy = xs + 2
    return Scratch3(free, np.array([xs, ys, zs], dtype=np.int64), np.int64(sy), np.int64(sy * (ys + 2)),
                    np.zeros(n, np.int64), np.zeros(n, np.int64), np.zeros(n, np.float64), np.zeros(n, np.int64),
                    np.zeros(1, np.int64), reg, at_goal)


@njit(cache=True, nogil=True, inline="always")
def _xyz(scr, c):
    z = c // scr.sz
    r = c - z * scr.sz
    y = r // scr.sy
    return r - y * scr.sy - 1, y - 1, z - 1


@njit(cache=True, nogil=True, inline="always")
def _flat(scr, x, y, z):
    return (z + 1) * scr.sz + (y + 1) * scr.sy + x + 1


@njit(cache=True, nogil=True, inline="always")
def octile3(dx, dy, dz):
    """The 3D octile distance of an offset: the length of a shortest 26-move path without obstacles."""
    a = abs(dx)
    b = abs(dy)
    c = abs(dz)
    lo = min(a, b, c)
    hi = max(a, b, c)
    mid = a + b + c - lo - hi
    return SQRT3 * lo + SQRT2 * (mid - lo) + (hi - mid)


@njit(cache=True, nogil=True, inline="always")
def _dist(scr, a, b):
    ax, ay, az = _xyz(scr, a)
    bx, by, bz = _xyz(scr, b)
    return octile3(bx - ax, by - ay, bz - az)


@njit(cache=True, nogil=True, inline="always")
def step_free(scr, u, dx, dy, dz):
    """Whether the move ``(dx, dy, dz)`` (each -1, 0 or 1) from flat voxel ``u`` is legal: every voxel
    of the box it spans besides ``u`` (the target included) is free."""
    free = scr.free
    for ex in range(2):
        if ex and dx == 0:
            continue
        for ey in range(2):
            if ey and dy == 0:
                continue
            for ez in range(2):
                if ez and dz == 0:
                    continue
                if ex + ey + ez and free[u + ex * dx + ey * dy * scr.sy + ez * dz * scr.sz] == 0:
                    return False
    return True


@njit(cache=True, nogil=True)
def step_cost(scr, a, b):
    """The cost of the step from flat voxel ``a`` to ``b``: 0, 1, sqrt 2 or sqrt 3 (axes that change)."""
    ax, ay, az = _xyz(scr, a)
    bx, by, bz = _xyz(scr, b)
    n = (ax != bx) + (ay != by) + (az != bz)
    return 0.0 if n == 0 else (1.0 if n == 1 else (SQRT2 if n == 2 else SQRT3))


@njit(cache=True, nogil=True)
def path_length(scr, path):
    """The length of ``path`` ``(k,)``, voxels."""
    total = 0.0
    for i in range(1, path.shape[0]):
        total += step_cost(scr, path[i - 1], path[i])
    return total


@njit(cache=True, nogil=True)
def goal_length(scr, path):
    """The length of ``path`` up to its first goal voxel (``scr.goal``; the whole path when none is):
    the GA's fitness and the annealer's energy."""
    total = 0.0
    for i in range(path.shape[0] - 1):
        if scr.goal[path[i]] != 0:
            break
        total += step_cost(scr, path[i], path[i + 1])
    return total


@njit(cache=True, nogil=True)
def greedy_route(scr, rs, a, b, lo, hi, noise):
    """A route from flat voxel ``a`` to ``b`` by randomised greedy best-first search, every voxel in the
    box ``lo..hi`` (int64 ``(3,)`` each, ``(x, y, z)`` inclusive); ``(0,)`` when none exists there."""
    mark = scr.mark
    parent = scr.parent
    keys = scr.heap_key
    cells = scr.heap_cell
    scr.clock[0] += 1
    stamp = scr.clock[0]
    bx, by, bz = _xyz(scr, b)
    mark[a] = stamp
    parent[a] = -1
    found = a == b
    n = _push(keys, cells, 0, 0.0, a)
    st = rng_load(rs)
    while n > 0 and not found:
        c, n = _pop(keys, cells, n)
        cx, cy, cz = _xyz(scr, c)
        for m in range(_MOVES.shape[0]):
            dx = _MOVES[m, 0]
            dy = _MOVES[m, 1]
            dz = _MOVES[m, 2]
            qx = cx + dx
            qy = cy + dy
            qz = cz + dz
            if qx < lo[0] or qx > hi[0] or qy < lo[1] or qy > hi[1] or qz < lo[2] or qz > hi[2]:
                continue
            q = c + dx + dy * scr.sy + dz * scr.sz
            if mark[q] == stamp or not step_free(scr, c, dx, dy, dz):
                continue
            mark[q] = stamp
            parent[q] = c
            if q == b:
                found = True
                break
            st, u = rng_draw(st)
            n = _push(keys, cells, n, octile3(bx - qx, by - qy, bz - qz) * (1.0 + noise * u), q)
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
    """A voxel of the region drawn uniformly in the box ``lo..hi`` (``tries`` draws at most); -1 when
    every draw missed."""
    for _ in range(tries):
        x = lo[0] + below(rs, hi[0] - lo[0] + 1)
        y = lo[1] + below(rs, hi[1] - lo[1] + 1)
        z = lo[2] + below(rs, hi[2] - lo[2] + 1)
        c = _flat(scr, x, y, z)
        if scr.region[c] != 0:
            return c
    return -1


@njit(cache=True, nogil=True)
def join(a, b):
    """Path ``a`` followed by path ``b``, whose first voxel is ``a``'s last (kept once)."""
    if a.shape[0] == 0:
        return b.copy()
    out = np.empty(a.shape[0] + b.shape[0] - 1, dtype=np.int64)
    out[: a.shape[0]] = a
    out[a.shape[0]:] = b[1:]
    return out


@njit(cache=True, nogil=True)
def remove_loops(scr, path):
    """``path`` with every loop cut out (a voxel that comes back drops everything between its visits)."""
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


@njit(cache=True, nogil=True)
def _line(scr, a, b, spread, out):
    """The straight piece from ``a`` to ``b`` into ``out`` (``a`` not written), moving on every axis
    still to go (``spread`` False) or on each axis as its share of the line passes the next voxel
    (True); -1 when a voxel or a box on it is blocked, else the voxels written."""
    ax, ay, az = _xyz(scr, a)
    bx, by, bz = _xyz(scr, b)
    rx = bx - ax
    ry = by - ay
    rz = bz - az
    total = max(abs(rx), abs(ry), abs(rz))
    c = a
    cx, cy, cz = ax, ay, az
    for t in range(total):
        if spread:
            f = (t + 1) / total
            dx = int(math.floor(ax + rx * f + 0.5)) - cx  # rounding half up: monotone, one voxel a step
            dy = int(math.floor(ay + ry * f + 0.5)) - cy
            dz = int(math.floor(az + rz * f + 0.5)) - cz
        else:
            dx = _sign(bx - cx)
            dy = _sign(by - cy)
            dz = _sign(bz - cz)
        if not step_free(scr, c, dx, dy, dz):
            return -1
        cx += dx
        cy += dy
        cz += dz
        c = c + dx + dy * scr.sy + dz * scr.sz
        out[t] = c
    return total


@njit(cache=True, nogil=True)
def straight_piece(scr, a, b, order, out):
    """A straight piece from ``a`` to ``b`` into ``out`` (``b`` included, ``a`` not), or -1 when a voxel
    or a box on it is blocked. ``order`` 0 moves on every axis still to go first (diagonals first,
    length ``octile3(b - a)``), 1 the same from ``b`` back (diagonals last, the same length), 2
    spreads each axis's moves evenly along the piece (a 3D line, at least that length). Returns the
    number of voxels written."""
    if order != 1:
        return _line(scr, a, b, order == 2, out)
    m = _line(scr, b, a, False, out)  # b -> a without b, a last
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
def _piece_length(scr, a, piece, m):
    total = step_cost(scr, a, piece[0]) if m > 0 else 0.0
    for t in range(1, m):
        total += step_cost(scr, piece[t - 1], piece[t])
    return total


@njit(cache=True, nogil=True)
def shortcut(scr, path, window, passes):
    """``path`` pulled taut: from each voxel, the farthest voxel up to ``window`` ahead whose straight
    piece (:func:`straight_piece`, the three orders tried) is shorter than the path between them and
    free replaces that stretch; ``passes`` rounds at most."""
    cur = path.copy()
    buf = np.empty(window + 2, dtype=np.int64)
    for _ in range(passes):
        k = cur.shape[0]
        if k < 3:
            break
        acc = np.empty(k, dtype=np.float64)
        acc[0] = 0.0
        for i in range(1, k):
            acc[i] = acc[i - 1] + step_cost(scr, cur[i - 1], cur[i])
        out = np.empty(k, dtype=np.int64)
        n = 0
        out[n] = cur[0]
        n += 1
        i = 0
        changed = False
        while i < k - 1:
            best_j = i + 1
            best_n = -1
            best_order = 0
            j = min(k - 1, i + window)
            while j > i + 1:
                ax, ay, az = _xyz(scr, cur[i])
                bx, by, bz = _xyz(scr, cur[j])
                direct = octile3(bx - ax, by - ay, bz - az)
                if direct < acc[j] - acc[i] - 1e-9 and max(abs(bx - ax), abs(by - ay), abs(bz - az)) <= window:
                    for order in range(3):
                        m = straight_piece(scr, cur[i], cur[j], order, buf)
                        if m >= 0 and _piece_length(scr, cur[i], buf, m) < acc[j] - acc[i] - 1e-9:
                            best_j, best_n, best_order = j, m, order
                            break
                    if best_n >= 0:
                        break
                j -= 1
            if best_n >= 0:
                straight_piece(scr, cur[i], cur[best_j], best_order, buf)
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
    """``path`` with its voxels ``i..j`` replaced by ``piece`` (from ``path[i]`` to ``path[j]``)."""
    k = path.shape[0]
    m = piece.shape[0]
    out = np.empty(i + m + k - j - 1, dtype=np.int64)
    out[:i] = path[:i]
    out[i:i + m] = piece
    out[i + m:] = path[j + 1:]
    return out


@njit(cache=True, nogil=True)
def tidy_piece(scr, path, i, j, window, passes):
    """``path`` with its voxels ``i..j`` pulled taut (:func:`shortcut`), then its loops cut."""
    i = max(i, 0)
    j = min(j, path.shape[0] - 1)
    if j - i < 2:
        return path
    piece = shortcut(scr, path[i:j + 1].copy(), window, passes)
    if piece.shape[0] == j - i + 1:
        return path
    return remove_loops(scr, splice(path, i, j, piece))


@njit(cache=True, nogil=True)
def _whole(scr):
    lo = np.zeros(3, dtype=np.int64)
    hi = scr.size - 1
    return lo, hi


@njit(cache=True, nogil=True)
def construct(scr, rs, s, g, noise, waypoint_rate, spread, tries):
    """A path from flat voxel ``s`` to ``g``: with probability ``waypoint_rate`` through a waypoint of the
    region in the box of ``s`` and ``g`` grown by ``spread`` times their octile distance (+2 voxels),
    routes over the whole volume, then pulled taut whole. ``(0,)`` when no route exists."""
    lo, hi = _whole(scr)
    w = -1
    if uniform(rs) < waypoint_rate:
        sx, sy, sz = _xyz(scr, s)
        gx, gy, gz = _xyz(scr, g)
        grow = int(spread * octile3(gx - sx, gy - sy, gz - sz)) + 2
        blo = np.empty(3, dtype=np.int64)
        bhi = np.empty(3, dtype=np.int64)
        blo[0] = max(min(sx, gx) - grow, 0)
        blo[1] = max(min(sy, gy) - grow, 0)
        blo[2] = max(min(sz, gz) - grow, 0)
        bhi[0] = min(max(sx, gx) + grow, hi[0])
        bhi[1] = min(max(sy, gy) + grow, hi[1])
        bhi[2] = min(max(sz, gz) + grow, hi[2])
        w = random_waypoint(scr, rs, blo, bhi, tries)
    path = via_route(scr, rs, s, w, g, lo, hi, noise)
    if path.shape[0] == 0 and w >= 0:
        path = greedy_route(scr, rs, s, g, lo, hi, noise)
    if path.shape[0] == 0:
        return path
    return tidy_piece(scr, path, 0, path.shape[0] - 1, BUILD_TIDY_WINDOW, 8)


@njit(cache=True, nogil=True)
def reroute(scr, rs, path, window, log_spans, margin, margin_per_step, noise, tidy_window, tries):
    """The mutation (and the annealer's neighbour): the voxels ``i..j`` of ``path`` (span drawn in
    ``2..min(window, k - 1)``, uniformly or log-uniformly, then ``i`` uniformly) replaced by a route
    through a waypoint of their bounding box grown by ``margin + margin_per_step * span`` voxels,
    the routes kept in that box; the new piece and ``tidy_window`` voxels either side pulled taut.
    ``path`` itself when it has fewer than 3 voxels or no route was found."""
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
    lo = np.empty(3, dtype=np.int64)
    hi = np.empty(3, dtype=np.int64)
    x, y, z = _xyz(scr, path[i])
    lo[0] = hi[0] = x
    lo[1] = hi[1] = y
    lo[2] = hi[2] = z
    for t in range(i + 1, j + 1):
        x, y, z = _xyz(scr, path[t])
        lo[0] = min(lo[0], x)
        hi[0] = max(hi[0], x)
        lo[1] = min(lo[1], y)
        hi[1] = max(hi[1], y)
        lo[2] = min(lo[2], z)
        hi[2] = max(hi[2], z)
    for a in range(3):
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
    """A child of ``a`` and ``b`` (same start, same goal, loops cut): ``a`` up to a voxel they share
    (drawn uniformly among the shared ones other than the ends), then ``b`` on; the joint and
    ``tidy_window`` voxels either side pulled taut. ``a`` when they share no other voxel."""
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
    """Whether every step of ``path`` is one legal move between free voxels."""
    for i in range(path.shape[0]):
        if scr.free[path[i]] == 0:
            return False
    for i in range(1, path.shape[0]):
        ax, ay, az = _xyz(scr, path[i - 1])
        bx, by, bz = _xyz(scr, path[i])
        dx, dy, dz = bx - ax, by - ay, bz - az
        if max(abs(dx), abs(dy), abs(dz)) != 1 or not step_free(scr, path[i - 1], dx, dy, dz):
            return False
    return True
