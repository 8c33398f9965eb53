"""Dijkstra from a set of cells on the 8-connected grid, stopping early: the searches of the team rules.

:func:`team_search` settles cells in order of their octile path length (moves
of 1 and sqrt 2, no corner cutting) from the nearest of several sources, each
source starting at its own offset, and stops as soon as a given cell is
settled or the next distance passes a bound. The team rules of
:mod:`swarmpath.swarm.team` use it three ways: from one frontier cell until a
robot's cell is settled (the robot's way to its frontier), from every frontier
cell at once (the distance to the nearest frontier, the rule of Yamauchi's
exploration), and from a robot within a bound (the frontier cells it can reach).

Written by hand rather than with :func:`scipy.sparse.csgraph.dijkstra`: these
searches stop after a small part of the grid, where scipy builds the whole
graph first. A binary heap (:mod:`.heap`), since the searches are small and their
sources start at arbitrary offsets (the bucket queue of :mod:`.search` needs
integral bucket starts).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ..cells import MOVES
from .heap import pop, push

_DX = np.ascontiguousarray(MOVES[1:, 0])
_DY = np.ascontiguousarray(MOVES[1:, 1])
_SQRT2 = math.sqrt(2.0)


@njit(cache=True, nogil=True, inline="always")
def _room(hd, hv, n):
    """The heap's arrays with room for one more entry (twice as large when full)."""
    if n < len(hd):
        return hd, hv
    return (np.concatenate((hd, np.empty(len(hd), dtype=np.float64))),
            np.concatenate((hv, np.empty(len(hv), dtype=np.int64))))


@njit(cache=True, nogil=True, inline="always")
def _move(flat, h, w, v, m):
    """Move ``m`` (of the eight neighbours) from flat cell ``v``: ``(target, cost)``, or ``(-1, 0)``
    when it leaves the grid, enters a blocked cell or cuts a blocked corner."""
    y, x = v // w, v % w
    dx, dy = _DX[m], _DY[m]
    nx, ny = x + dx, y + dy
    if nx < 0 or nx >= w or ny < 0 or ny >= h or flat[ny * w + nx]:
        return -1, 0.0
    if dx != 0 and dy != 0:
        if flat[y * w + nx] or flat[ny * w + x]:
            return -1, 0.0
        return ny * w + nx, _SQRT2
    return ny * w + nx, 1.0


@njit(cache=True, nogil=True, inline="always")
def _h(v, w, sx, sy):
    dx = abs(v % w - sx)
    dy = abs(v // w - sy)
    return max(dx, dy) + (_SQRT2 - 1.0) * min(dx, dy) - 1e-9 * (dx + dy)


@njit(cache=True, nogil=True)
def team_search(blocked, sources, offsets, stop, bound, aim, marks, need, dist, touched):
    """Multi-source octile Dijkstra over ``blocked`` (bool ``(H, W)``), in place.

    Parameters
    ----------
    blocked : bool (H, W)
        True where no robot may go.
    sources : int64 (k,)
        Flat cells ``y * W + x`` to start from (blocked ones are skipped).
    offsets : float64 (k,)
        The distance each source starts at.
    stop : int
        A flat cell: the search ends once it is settled (-1: never).
    bound : float
        The search ends once the next distance is above it (inf: never).
    aim : bool
        Aim at ``stop`` (A*: cells taken in order of distance plus the octile distance
        to ``stop``, which never overestimates; ``stop``'s distance and those of the
        cells on a shortest way to it are still exact).
    marks : bool (H * W,)
        Cells to count (the frontier cells).
    need : int
        The search ends once this many ``marks`` cells are settled (0: never).
    dist : float64 (H * W,)
        inf everywhere on entry; on return the settled cells hold their distance,
        cells reached but not settled a tentative one (>= the last settled).
    touched : int64 (H * W,)
        Scratch: on return its first ``count`` entries are the cells given a distance,
        so a caller resets only those.

    Returns
    -------
    count : int
        Cells written in ``dist`` (listed in ``touched``).
    """
    h, w = blocked.shape
    flat = blocked.reshape(-1)
    aim = aim and stop >= 0
    sy, sx = (stop // w, stop % w) if stop >= 0 else (0, 0)
    hd = np.empty(8 * len(sources) + 64, dtype=np.float64)
    hv = np.empty(len(hd), dtype=np.int64)
    n = 0
    count = 0
    for i in range(len(sources)):
        s = sources[i]
        if s < 0 or flat[s] or offsets[i] >= dist[s]:
            continue
        if dist[s] == np.inf:
            touched[count] = s
            count += 1
        dist[s] = offsets[i]
        hd, hv = _room(hd, hv, n)
        n = push(hd, hv, n, offsets[i] + (_h(s, w, sx, sy) if aim else 0.0), s)
    while n > 0:
        k = hd[0]
        v, n = pop(hd, hv, n)
        d = dist[v]
        if k > d + (_h(v, w, sx, sy) if aim else 0.0) + 1e-9:
            continue
        if d > bound:
            break
        if v == stop:
            break
        if need > 0 and marks[v]:
            need -= 1
            if need == 0:
                break
        for m in range(8):
            u, c = _move(flat, h, w, v, m)
            if u < 0:
                continue
            nd = d + c
            if nd < dist[u]:
                if dist[u] == np.inf:
                    touched[count] = u
                    count += 1
                dist[u] = nd
                hd, hv = _room(hd, hv, n)
                n = push(hd, hv, n, nd + (_h(u, w, sx, sy) if aim else 0.0), u)
    return count


@njit(cache=True, nogil=True)
def descend(blocked, dist, start, goal_count, out):
    """Walk from flat cell ``start`` down ``dist`` (float64 ``(H * W,)``) to a cell of distance
    at most 0 offset (a source), taking at each cell the legal neighbour of least ``c + dist``
    that lowers the distance; writes the cells (start first) to ``out`` and returns how many
    (at most ``goal_count``; the walk stops where no neighbour lowers the distance)."""
    h, w = blocked.shape
    flat = blocked.reshape(-1)
    v = start
    k = 0
    while k < goal_count:
        out[k] = v
        k += 1
        best, bu = dist[v], -1
        for m in range(8):
            u, c = _move(flat, h, w, v, m)
            if u < 0 or dist[u] == np.inf:
                continue
            # on a shortest way back: dist[u] + c == dist[v]; take the least dist[u] + c
            if dist[u] + c <= best + 1e-9 and dist[u] < dist[v]:
                if bu < 0 or dist[u] + c < best - 1e-12 or dist[u] < dist[bu]:
                    best, bu = dist[u] + c, u
        if bu < 0:
            break
        v = bu
    return k
