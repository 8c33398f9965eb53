"""The egocentric windows of every robot at once (the environment's observations).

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
#: the moves' offsets as unsigned numbers (adding one wraps round: -1 is 2**64 - 1)
_OFFX = _DX.astype(np.uint64)
_OFF = _DY.astype(np.uint64)
#: the unit vector of each move, float32 (0 for staying)
_NORM = np.sqrt((MOVES ** 2).sum(axis=1).astype(np.float64))
_UX = np.where(_NORM > 0, MOVES[:, 0] / np.maximum(_NORM, 1.0), 0.0).astype(np.float32)
_UY = np.where(_NORM > 0, MOVES[:, 1] / np.maximum(_NORM, 1.0), 0.0).astype(np.float32)


@njit(cache=True, nogil=True)
def gather_windows(pos, r, walls, unknown, robots, movers, dists, slot, goals, out, sparse):
    """Fill ``out`` (n, 5 (2R+1)**2 + 4) float32, C-contiguous: row ``i`` is robot ``i``'s window
    ``(5, 2R+1, 2R+1)`` flattened in C order, then its vector (module docstring).

    ``walls``, ``unknown``, ``robots`` and ``movers`` are float32 ``(H + 2R, W + 2R)`` planes and
    ``dists`` ``(k, H + 2R, W + 2R)`` goal distances (float32), padded by ``R`` (1, 0, 0, 0 and
    inf off the grid); all C-contiguous. Robot ``i`` reads the distance ``dists[slot[i]]`` and
    its goal cell ``goals[i]`` ``(x, y)`` (one shared goal: ``k = 1``, every slot 0). ``sparse``: the ``unknown`` and ``movers`` planes are all 0 (full knowledge, no
    movers), written as zeros without reading them. Indices are unsigned in the copy loops (no negative-index wrap-around to test:
    the loops run about twice as fast).
    """
    n = pos.shape[0]
    s = 2 * r + 1
    ss = s * s
    vbase = 5 * ss
    scale = np.float32(1.0 / (r * math.sqrt(2.0)))
    one = np.float32(1.0)
    hp, wp = dists.shape[1], dists.shape[2]
    plane = hp * wp
    h = hp - 2 * r
    w = wp - 2 * r
    big = max(h, w)
    wf = walls.ravel()
    uf = unknown.ravel()
    rf = robots.ravel()
    mf = movers.ravel()
    dall = dists.reshape(-1)
    of = out.ravel()
    m = out.shape[1]
    su = uint64(s)
    ssu = uint64(ss)
    for i in range(n):
        x0 = pos[i, 0]
        y0 = pos[i, 1]
        df = dall[slot[i] * plane:(slot[i] + 1) * plane]
        d0 = df[(y0 + r) * wp + x0 + r]
        goal_x = goals[i, 0]
        goal_y = goals[i, 1]
        row0 = uint64(i * m)
        # channel after channel, row after row: each inner loop is one contiguous copy
        for v in range(s):
            src = uint64((y0 + v) * wp + x0)
            dst = row0 + uint64(v * s)
            for u in range(su):
                of[dst + u] = wf[src + u]
        if sparse:
            for k in range(ssu):
                of[row0 + ssu + k] = 0.0
        else:
            for v in range(s):
                src = uint64((y0 + v) * wp + x0)
                dst = row0 + ssu + uint64(v * s)
                for u in range(su):
                    of[dst + u] = uf[src + u]
        for v in range(s):
            src = uint64((y0 + v) * wp + x0)
            dst = row0 + 2 * ssu + uint64(v * s)
            for u in range(su):
                of[dst + u] = rf[src + u]
        if sparse:
            for k in range(ssu):
                of[row0 + 3 * ssu + k] = 0.0
        else:
            for v in range(s):
                src = uint64((y0 + v) * wp + x0)
                dst = row0 + 3 * ssu + uint64(v * s)
                for u in range(su):
                    of[dst + u] = mf[src + u]
        if d0 == np.inf:
            for k in range(ssu):
                of[row0 + 4 * ssu + k] = -1.0
        else:
            for v in range(s):
                src = uint64((y0 + v) * wp + x0)
                dst = row0 + 4 * ssu + uint64(v * s)
                for u in range(su):
                    g = (d0 - df[src + u]) * scale
                    of[dst + u] = min(one, max(-one, g))
        of[row0 + 2 * ssu + uint64(r * s + r)] = 0.0  # the robot itself
        vb = row0 + uint64(vbase)
        of[vb] = (goal_x - x0) / big
        of[vb + 1] = (goal_y - y0) / big
        here = uint64((y0 + r) * wp + x0 + r)
        best = d0
        bm = 0
        for k in range(1, 9):
            c = here + _OFF[k] * wp + _OFFX[k]  # wraps round as unsigned: the padded index of the neighbour
            if _DX[k] != 0 and _DY[k] != 0 and (df[here + _OFFX[k]] == np.inf or df[here + _OFF[k] * wp] == np.inf):
                continue  # a cut corner (blocked cells are infinitely far)
            d = df[c]
            if d < best:
                best = d
                bm = k
        of[vb + 2] = _UX[bm]
        of[vb + 3] = _UY[bm]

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


@njit(cache=True, nogil=True)
def refresh_planes(walls, unknown, movers, dist, r, flat, known, all_known, believed, mover_seen, distance):
    """Rewrite the padded planes (``walls``, ``unknown``, ``movers`` float32, ``dist`` float32,
    padded by ``r``) at the flat cells ``flat`` of an ``(H, W)`` grid from the flat (H * W)
    ``known`` (unread when ``all_known``), ``believed``, ``mover_seen`` and ``distance``."""
    w = dist.shape[1] - 2 * r
    for j in range(flat.shape[0]):
        f = flat[j]
        y = f // w + r
        x = f % w + r
        kn = all_known or known[f]
        b = kn and believed[f]
        seen = mover_seen[f]
        walls[y, x] = 1.0 if (b and not seen) else 0.0
        unknown[y, x] = 0.0 if kn else 1.0
        movers[y, x] = 1.0 if (b and seen) else 0.0
        dist[y, x] = distance[f]
