"""The egocentric windows of every robot at once (the environment's observations, issue 17).

The map's channels are kept as float32 planes padded by ``R`` cells (:class:`swarmpath.env.observations.Planes`,
updated only where something changed), so a window is a few contiguous row copies: one
compiled pass over the robots computes what :func:`swarmpath.env.observations.windows_reference`
computes with numpy padding and fancy indexing (``tests/test_env.py`` says so). Window
``[i, c, v, u]`` is the cell ``(x_i + u - R, y_i + v - R)`` of robot ``i`` at ``(x_i, y_i)``;
the channels are listed in :mod:`swarmpath.env.observations`. The field channel is
``(d(robot) - d(cell)) / (R sqrt 2)`` clipped to [-1, 1] (an infinite ``d(cell)`` gives -1 by
the clip; an infinite ``d(robot)`` makes the whole channel -1).

``vec[i]`` is the goal's offset ``(gx - x, gy - y) / max(H, W)`` and the unit direction
``(dx, dy)`` of the neighbour of least ``d`` reached without cutting a corner (the field's
descent; 0 when none is lower; first in ``MOVES`` order on ties).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, uint64

from ..cells import MOVES

CHANNELS = 5
_DX = np.ascontiguousarray(MOVES[:, 0])
_DY = np.ascontiguousarray(MOVES[:, 1])


@njit(cache=True, nogil=True)
def gather_windows(pos, r, walls, unknown, robots, movers, dist, goal_x, goal_y, out, sparse):
    """Fill ``out`` (n, 5 (2R+1)**2 + 4) float32, C-contiguous: row ``i`` is robot ``i``'s window
    ``(5, 2R+1, 2R+1)`` flattened in C order, then its vector (module docstring).

    ``walls``, ``unknown``, ``robots`` and ``movers`` are float32 ``(H + 2R, W + 2R)`` planes and
    ``dist`` the goal distance (float32), padded by ``R`` (1, 0, 0, 0 and inf off the grid); all
    C-contiguous. ``sparse``: the ``unknown`` and ``movers`` planes are all 0 (full knowledge, no
    movers), written as zeros without reading them. Indices are unsigned in the copy loops (no negative-index wrap-around to test:
    the loops run about twice as fast).
    """
    n = pos.shape[0]
    s = 2 * r + 1
    ss = s * s
    vbase = 5 * ss
    scale = np.float32(1.0 / (r * math.sqrt(2.0)))
    one = np.float32(1.0)
    hp, wp = dist.shape
    h = hp - 2 * r
    w = wp - 2 * r
    big = max(h, w)
    wf = walls.ravel()
    uf = unknown.ravel()
    rf = robots.ravel()
    mf = movers.ravel()
    df = dist.ravel()
    of = out.ravel()
    m = out.shape[1]
    su = uint64(s)
    ssu = uint64(ss)
    for i in range(n):
        x0 = pos[i, 0]
        y0 = pos[i, 1]
        d0 = dist[y0 + r, x0 + r]
        row0 = uint64(i * m)
        for v in range(s):
            src = uint64((y0 + v) * wp + x0)
            dst = row0 + uint64(v * s)
            if sparse:
                for u in range(su):
                    of[dst + u] = wf[src + u]
                    of[dst + ssu + u] = 0.0
                    of[dst + 2 * ssu + u] = rf[src + u]
                    of[dst + 3 * ssu + u] = 0.0
            else:
                for u in range(su):
                    of[dst + u] = wf[src + u]
                    of[dst + ssu + u] = uf[src + u]
                    of[dst + 2 * ssu + u] = rf[src + u]
                    of[dst + 3 * ssu + u] = mf[src + u]
            fd = dst + 4 * ssu
            if d0 == np.inf:
                for u in range(su):
                    of[fd + u] = -1.0
            else:
                for u in range(su):
                    g = (d0 - df[src + u]) * scale
                    of[fd + u] = min(one, max(-one, g))
        out[i, 2 * ss + r * s + r] = 0.0  # the robot itself
        out[i, vbase] = (goal_x - x0) / big
        out[i, vbase + 1] = (goal_y - y0) / big
        best = d0
        bm = 0
        for k in range(1, 9):
            dx = _DX[k]
            dy = _DY[k]
            if dx != 0 and dy != 0 and (dist[y0 + r, x0 + dx + r] == np.inf or dist[y0 + dy + r, x0 + r] == np.inf):
                continue  # a cut corner (blocked cells are infinitely far)
            d = dist[y0 + dy + r, x0 + dx + r]
            if d < best:
                best = d
                bm = k
        if bm == 0:
            out[i, vbase + 2] = 0.0
            out[i, vbase + 3] = 0.0
        else:
            norm = 1.0 / math.sqrt(_DX[bm] * _DX[bm] + _DY[bm] * _DY[bm])
            out[i, vbase + 2] = _DX[bm] * norm
            out[i, vbase + 3] = _DY[bm] * norm


@njit(cache=True, nogil=True)
def mark_moves(robots, r, before, after, outcome, moved_code):
    """The robots' plane (padded by ``r``) after the robots whose ``outcome`` is ``moved_code``
    went from ``before`` to ``after`` (n, 2): the old cells cleared first, then the new set."""
    n = before.shape[0]
    for i in range(n):
        if outcome[i] == moved_code:
            robots[before[i, 1] + r, before[i, 0] + r] = 0.0
    for i in range(n):
        if outcome[i] == moved_code:
            robots[after[i, 1] + r, after[i, 0] + r] = 1.0
