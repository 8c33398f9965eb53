"""The egocentric windows of every robot at once (the environment's observations), in a grid or a volume.

The map's channels are kept as float32 planes padded by ``R`` cells (:class:`swarmpath.env.observations.Planes`,
updated only where something changed), so a window is a few contiguous row copies: one
compiled pass over the robots computes what :func:`swarmpath.env.observations.windows_reference`
computes with numpy padding and fancy indexing (``tests/test_env.py`` and ``tests/test_env3d.py``
say so). Window ``[i, c, v, u]`` is the cell ``(x_i + u - R, y_i + v - R)`` of robot ``i`` at
``(x_i, y_i)``, ``[i, c, w, v, u]`` the voxel ``(x + u - R, y + v - R, z + w - R)``; the
channels are listed in :mod:`swarmpath.env.observations`. The field channel is
``(d(robot) - d(cell)) / (R sqrt D)`` clipped to [-1, 1] (an infinite ``d(cell)`` gives -1 by
the clip; an infinite ``d(robot)`` makes the whole channel -1).

``vec[i]`` is the goal's offset ``(goal - cell) / max(shape)`` and the unit direction of the
neighbour of least ``d`` reached without cutting a corner (every cell of the box the move spans
at a finite ``d``: blocked cells are infinitely far; 0 when none is lower; first in move-table
order on ties).

The padded planes are read flat through a :class:`WindowTables` of the grid's shape.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit, uint64

from ..cells import move_table
from .grids import box_offsets

CHANNELS = 5


class WindowTables(NamedTuple):
    """Where a window's cells lie in planes of ``shape`` padded by ``r`` (flat, C order).

    ``pstrides`` (D,) the padded planes' flat strides, x first; ``neighbours`` (M,) uint64 the
    moves' flat offsets, ``box`` (M, 2**D - 1) uint64 and ``box_len`` (M,) the flat offsets of the
    corners of each move's box besides its start, the target last (all wrapping as unsigned
    numbers); ``unit`` float32 (M, D) each move's unit vector (0 for staying); ``big`` ``max(shape)``."""

    pstrides: np.ndarray
    neighbours: np.ndarray
    box: np.ndarray
    box_len: np.ndarray
    unit: np.ndarray
    big: int


def window_tables(shape: tuple[int, ...], r: int) -> WindowTables:
    """The :class:`WindowTables` of a grid ``(H, W)`` or volume ``(Z, Y, X)``, windows of radius ``r``."""
    padded = [int(n) + 2 * r for n in shape[::-1]]  # x first
    pstrides = np.cumprod([1, *padded[:-1]]).astype(np.int64)
    moves, _ = move_table(len(shape))
    box, box_len = box_offsets(moves, pstrides)
    norm = np.sqrt((moves ** 2).sum(axis=1).astype(np.float64))
    unit = (moves / np.maximum(norm, 1.0)[:, None]).astype(np.float32)
    return WindowTables(pstrides, (moves @ pstrides).astype(np.uint64), box.astype(np.uint64), box_len, unit,
                        int(max(shape)))


@njit(cache=True, nogil=True, inline="always")
def _copy(of, dst0, plane, origin, outer, s, py, pz):
    """Copy the window's rows of ``plane`` from the padded index ``origin`` to ``of[dst0:]``:
    ``outer`` planes (1 in 2D, S in 3D) of ``s`` rows of ``s`` cells, one contiguous run a row."""
    dst = dst0
    for w in range(outer):
        src = origin + w * pz
        for v in range(s):
            for u in range(s):
                of[dst + u] = plane[src + u]
            src += py
            dst += s


@njit(cache=True, nogil=True)
def gather_windows(pos, r, walls, unknown, robots, movers, dists, slot, goals, out, sparse, pstrides, neighbours, box,
                   box_len, unit, big):
    """Fill ``out`` (n, 5 S**D + 2 D) float32, C-contiguous: row ``i`` is robot ``i``'s window
    ``(5, S, ..., S)`` flattened in C order, then its vector (module docstring); ``S = 2R + 1``.

    ``walls``, ``unknown``, ``robots`` and ``movers`` are the flat float32 planes and ``dists``
    ``(k, P)`` the flat goal distances (float32 or float64), padded by ``R`` (1, 0, 0, 0 and inf
    off the grid), read through the tables of :func:`window_tables` (``pstrides`` ... ``big``:
    separate arguments, as a tuple they would cost more to pass than the windows to gather).
    Robot ``i`` at ``pos[i]`` ``(D,)`` reads the distance ``dists[slot[i]]`` and its goal cell
    ``goals[i]`` (one shared goal: ``k = 1``, every slot 0). ``sparse``: the ``unknown`` and
    ``movers`` planes are all 0 (full knowledge, no movers), written as zeros without reading
    them. Indices are unsigned in the copy loops (no negative-index wrap-around to test: the
    loops run about twice as fast).
    """
    n, dims = pos.shape
    s = uint64(2 * r + 1)
    outer = uint64(1) if dims == 2 else s
    py = uint64(pstrides[1])
    pz = uint64(pstrides[2]) if dims == 3 else uint64(0)
    ss = outer * s * s
    scale = np.float32(1.0 / (r * math.sqrt(dims)))
    one = np.float32(1.0)
    centre = 0
    for k in range(dims):
        centre = centre * (2 * r + 1) + r
    m = out.shape[1]
    of = out.ravel()
    for i in range(n):
        o = 0
        h = 0
        for k in range(dims):
            o += pos[i, k] * pstrides[k]
            h += (pos[i, k] + r) * pstrides[k]
        origin = uint64(o)
        here = uint64(h)
        df = dists[slot[i]]
        d0 = df[here]
        row0 = uint64(i * m)
        # channel after channel, row after row: each inner loop is one contiguous copy
        _copy(of, row0, walls, origin, outer, s, py, pz)
        if sparse:
            for k in range(ss):
                of[row0 + ss + k] = 0.0
        else:
            _copy(of, row0 + ss, unknown, origin, outer, s, py, pz)
        _copy(of, row0 + 2 * ss, robots, origin, outer, s, py, pz)
        if sparse:
            for k in range(ss):
                of[row0 + 3 * ss + k] = 0.0
        else:
            _copy(of, row0 + 3 * ss, movers, origin, outer, s, py, pz)
        if d0 == np.inf:
            for k in range(ss):
                of[row0 + 4 * ss + k] = -1.0
        else:
            f0 = np.float32(d0)
            dst = row0 + 4 * ss
            for w in range(outer):
                src = origin + w * pz
                for v in range(s):
                    for u in range(s):
                        g = (f0 - np.float32(df[src + u])) * scale
                        of[dst + u] = min(one, max(-one, g))
                    src += py
                    dst += s
        of[row0 + 2 * ss + uint64(centre)] = 0.0  # the robot itself
        vb = row0 + 5 * ss
        for k in range(dims):
            of[vb + uint64(k)] = (goals[i, k] - pos[i, k]) / big
        best = d0
        bm = 0
        for mv in range(1, neighbours.shape[0]):
            d = df[here + neighbours[mv]]  # wraps round as unsigned: the padded index of the neighbour
            if d < best:
                cut = False
                for j in range(box_len[mv] - 1):  # the box's corners besides the target
                    if df[here + box[mv, j]] == np.inf:
                        cut = True  # a cut corner (blocked cells are infinitely far)
                        break
                if not cut:
                    best = d
                    bm = mv
        for k in range(dims):
            of[vb + uint64(dims + k)] = unit[bm, k]


@njit(cache=True, nogil=True)
def mark_moves(robots, r, pstrides, before, after, outcome, moved_code):
    """The robots' flat plane (padded by ``r``, strides ``pstrides``) after the robots whose
    ``outcome`` is ``moved_code`` went from ``before`` to ``after`` (n, D): the old cells cleared
    first, then the new set."""
    n, dims = before.shape
    for i in range(n):
        if outcome[i] == moved_code:
            f = 0
            for k in range(dims):
                f += (before[i, k] + r) * pstrides[k]
            robots[f] = 0.0
    for i in range(n):
        if outcome[i] == moved_code:
            f = 0
            for k in range(dims):
                f += (after[i, k] + r) * pstrides[k]
            robots[f] = 1.0


@njit(cache=True, nogil=True)
def refresh_planes(walls, unknown, movers, dist, r, pstrides, sizes, flat, known, all_known, believed, mover_seen,
                   distance):
    """Rewrite the flat padded planes (``walls``, ``unknown``, ``movers`` float32, ``dist``,
    padded by ``r``, strides ``pstrides``) at the flat cells ``flat`` of a grid of ``sizes``
    (D,) cells a side, x first, from the flat ``known`` (unread when ``all_known``),
    ``believed``, ``mover_seen`` and ``distance``."""
    for j in range(flat.shape[0]):
        f = flat[j]
        rest = f
        p = 0
        for k in range(sizes.shape[0]):
            p += (rest % sizes[k] + r) * pstrides[k]
            rest //= sizes[k]
        kn = all_known or known[f]
        b = kn and believed[f]
        seen = mover_seen[f]
        walls[p] = 1.0 if (b and not seen) else 0.0
        unknown[p] = 0.0 if kn else 1.0
        movers[p] = 1.0 if (b and seen) else 0.0
        dist[p] = distance[f]
