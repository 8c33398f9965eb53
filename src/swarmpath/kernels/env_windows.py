"""The egocentric windows of every robot at once (the environment's observations, issue 17).

One compiled pass computes what :func:`swarmpath.env.observations.windows_reference`
computes with numpy padding and fancy indexing (``tests/test_env.py`` says so).
Window ``[i, c, v, u]`` is the cell ``(x_i + u - R, y_i + v - R)`` of robot ``i``
at ``(x_i, y_i)``, channel ``c``:

0. a known wall (a cell believed blocked that no mover was seen on), 1 off the grid;
1. an unknown cell (never sensed);
2. another robot;
3. a mover's cell: believed blocked, and a mover was seen on it (the swarm's last sight of it);
4. the field: ``(d(robot) - d(cell)) / (R sqrt 2)`` clipped to [-1, 1], ``d`` the goal
   distance on the known map; -1 where ``d`` is infinite and off the grid.

``vec[i]`` is the goal's offset ``(gx - x, gy - y) / max(H, W)`` and the unit direction
``(dx, dy)`` of the neighbour of least ``d`` reached without cutting a corner (the field's
descent; 0 when none is lower; first in ``MOVES`` order on ties).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ..cells import MOVES

CHANNELS = 5
_DX = np.ascontiguousarray(MOVES[:, 0])
_DY = np.ascontiguousarray(MOVES[:, 1])


@njit(cache=True, nogil=True)
def gather_windows(pos, r, known, all_known, believed, mover_seen, occ, dist, goal_x, goal_y, out, vec):
    """Fill ``out`` (n, 5, 2R+1, 2R+1) float32 and ``vec`` (n, 4) float32 (module docstring).

    ``known``, ``believed`` and ``mover_seen`` are flat (H * W) bool (``known`` unread when
    ``all_known``), ``occ`` flat int32 robot indices (-1 empty), ``dist`` (H, W) float64.
    """
    n = pos.shape[0]
    h, w = dist.shape
    s = 2 * r + 1
    scale = 1.0 / (r * math.sqrt(2.0))
    big = max(h, w)
    for i in range(n):
        x0 = pos[i, 0]
        y0 = pos[i, 1]
        d0 = dist[y0, x0]
        for v in range(s):
            y = y0 + v - r
            for u in range(s):
                x = x0 + u - r
                if x < 0 or y < 0 or x >= w or y >= h:
                    out[i, 0, v, u] = 1.0
                    out[i, 1, v, u] = 0.0
                    out[i, 2, v, u] = 0.0
                    out[i, 3, v, u] = 0.0
                    out[i, 4, v, u] = -1.0
                    continue
                f = y * w + x
                kn = all_known or known[f]
                b = kn and believed[f]
                out[i, 0, v, u] = 1.0 if (b and not mover_seen[f]) else 0.0
                out[i, 1, v, u] = 0.0 if kn else 1.0
                o = occ[f]
                out[i, 2, v, u] = 1.0 if (o >= 0 and o != i) else 0.0
                out[i, 3, v, u] = 1.0 if (b and mover_seen[f]) else 0.0
                d = dist[y, x]
                if math.isinf(d) or math.isinf(d0):
                    out[i, 4, v, u] = -1.0
                else:
                    g = (d0 - d) * scale
                    out[i, 4, v, u] = min(1.0, max(-1.0, g))
        vec[i, 0] = (goal_x - x0) / big
        vec[i, 1] = (goal_y - y0) / big
        best = d0
        bm = 0
        for m in range(1, 9):
            x = x0 + _DX[m]
            y = y0 + _DY[m]
            if x < 0 or y < 0 or x >= w or y >= h:
                continue
            if _DX[m] != 0 and _DY[m] != 0 and (math.isinf(dist[y0, x]) or math.isinf(dist[y, x0])):
                continue  # a cut corner (blocked cells are infinitely far)
            if dist[y, x] < best:
                best = dist[y, x]
                bm = m
        if bm == 0:
            vec[i, 2] = 0.0
            vec[i, 3] = 0.0
        else:
            norm = 1.0 / math.sqrt(_DX[bm] * _DX[bm] + _DY[bm] * _DY[bm])
            vec[i, 2] = _DX[bm] * norm
            vec[i, 3] = _DY[bm] * norm
