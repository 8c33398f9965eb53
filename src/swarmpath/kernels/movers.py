"""One step of the moving obstacles: rigid footprints of cells on tracks, and random walkers.

Every mover is a rigid *footprint* of cells (offsets from its anchor cell) on a grid
or a volume that moves by one of the moves of :func:`swarmpath.cells.move_table`
a step (staying and the 8 or 26 neighbours). A *track* mover takes the next anchor
cell of its precomputed track (loop: round and round; bounce: to the end and back)
once its *credit* (its speed, in cells per step, added every step and capped at 1)
reaches 1; a *random walker* (one cell) takes a legal move drawn uniformly among
the legal ones and staying put. A move ``d`` is *legal* when, for every cell ``c``
of the footprint going to ``c + d``:

* ``c + d`` is inside and free on the true map, and so is every other corner of the
  box ``c .. c + d`` (``c + e`` with each ``e_i`` 0 or ``d_i``: no corner or edge cut);
* no robot holds ``c + d`` after the robots' move of this step (a mover waits
  for robots, never the other way round);
* no robot moved from ``c + d`` into a cell of the footprint before the move
  (mover and robot would pass through each other: a *swap*);
* no robot moved between two opposite corners ``c + e -> c + d - e`` of that box
  (a *crossing*: the two moves' doubled midpoints ``p + q`` coincide; in 2D the
  other diagonal of the 2 x 2 block).

A track mover whose move is not legal waits, keeping its credit (so it moves
at most one cell a step). Movers do not block one another: two movers may
cover the same cell (``cover`` counts them), so that movers never deadlock
among themselves. The movers are stepped one after the other in index order
(independent of one another, so the order changes nothing but the draws).

Encodings (read and written only as said here):

* cells are ``(x, y)`` or ``(x, y, z)``, flat ``sum(c * stride)`` with ``stride``
  ``(1, W)`` or ``(1, W, W * H)`` (the array over the grid indexed by the cell reversed);
* ``flags`` bits: :data:`WALKER` (a random walker, no track), :data:`BOUNCE`
  (a track walked to its end and back; else a loop);
* ``robot_to`` / ``robot_from``: -1 everywhere between steps; during a step the
  index of the robot that holds the cell after / before the robots' move;
* ``mark``: ``mark[c] == tick`` when ``c`` is in the footprint of the mover being
  moved (ticks only grow: never cleared).

Written by hand: a step is a few movers of up to a few hundred cells each,
tested against a handful of robots cell by cell with early exits; numpy would
build ``(K, cells, robots)`` arrays every step to test what usually fails at
the first cell, and a Python loop costs more than the rest of a robot's step.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit

#: ``flags`` bit: a random walker (no track).
WALKER = 1
#: ``flags`` bit: the track is walked to its end and back (else round and round).
BOUNCE = 2
#: A track mover moves when its credit is at least ``1 - CREDIT_SLACK`` (speeds such as 0.1
#: add up to 0.9999999999999999 in ten steps).
CREDIT_SLACK = 1e-9


class MoverArrays(NamedTuple):
    """The movers of one world: ``K`` movers, ``P`` footprint cells, ``Q`` track cells, ``N`` cells of ``D`` axes."""

    off: np.ndarray  #: int64 (P, D): footprint offsets from the anchor, mover by mover
    ostart: np.ndarray  #: int64 (K + 1,): mover i's offsets are off[ostart[i]:ostart[i + 1]]
    track: np.ndarray  #: int64 (Q, D): anchor cells of the tracks, mover by mover
    tstart: np.ndarray  #: int64 (K + 1,): mover i's track is track[tstart[i]:tstart[i + 1]]
    flags: np.ndarray  #: uint8 (K,): WALKER | BOUNCE
    speed: np.ndarray  #: float64 (K,): cells per step, 0 < speed <= 1
    credit: np.ndarray  #: float64 (K,): 0..1, a move is due at 1
    index: np.ndarray  #: int64 (K,): the anchor's position on the track
    direction: np.ndarray  #: int64 (K,): +1 or -1, along the track (bounce)
    anchor: np.ndarray  #: int64 (K, D): the anchor cell now
    blocked: np.ndarray  #: bool (N,): the true map
    cover: np.ndarray  #: int32 (N,): how many movers cover each cell
    mask: np.ndarray  #: bool (N,): cover > 0
    robot_to: np.ndarray  #: int64 (N,): see the module docstring
    robot_from: np.ndarray  #: int64 (N,): see the module docstring
    mark: np.ndarray  #: int64 (N,): see the module docstring
    size: np.ndarray  #: int64 (D,): cells along each axis, (W, H) or (W, H, Z)
    stride: np.ndarray  #: int64 (D,): see the module docstring
    moves: np.ndarray  #: int64 (M, D): the move table, staying first (a walker's choices, in this order)
    scalars: np.ndarray  #: int64 (1,): the last tick


@njit(cache=True, nogil=True)
def _flat(p, r, stride):
    f = 0
    for i in range(stride.shape[0]):
        f += p[r, i] * stride[i]
    return f


@njit(cache=True, nogil=True)
def _legal(a, o0, o1, i, d, tick, after):
    """Whether mover ``i``'s footprint ``off[o0:o1]`` may move by ``d`` ``(D,)`` now."""
    off, anchor, size, stride = a.off, a.anchor, a.size, a.stride
    blocked, robot_to, robot_from, mark = a.blocked, a.robot_to, a.robot_from, a.mark
    dims = size.shape[0]
    axes = 0
    for j in range(dims):
        if d[j] != 0:
            axes |= 1 << j
    for k in range(o0, o1):
        c = 0
        t = 0
        for j in range(dims):
            v = anchor[i, j] + off[k, j]
            nv = v + d[j]
            if nv < 0 or nv >= size[j]:
                return False
            c += v * stride[j]
            t += nv * stride[j]
        if blocked[t] or robot_to[t] >= 0:
            return False
        r = robot_from[t]
        if r >= 0 and mark[_flat(after, r, stride)] == tick:
            return False  # robot r left the cell for one the footprint leaves: they pass through each other
        for sub in range(1, axes):  # the box's other corners c + e, and their opposites c + d - e
            if sub & axes != sub:
                continue
            e = 0
            for j in range(dims):
                if (sub >> j) & 1:
                    e += d[j] * stride[j]
            if blocked[c + e]:
                return False
            r = robot_from[c + e]
            if r >= 0 and _flat(after, r, stride) == t - e:
                return False
    return True


@njit(cache=True, nogil=True)
def cover_cells(a, i, add):
    """Add (``add`` 1) or remove (-1) mover ``i``'s footprint at its anchor to ``cover`` and ``mask``."""
    off, anchor, stride, cover, mask = a.off, a.anchor, a.stride, a.cover, a.mask
    for k in range(a.ostart[i], a.ostart[i + 1]):
        c = 0
        for j in range(stride.shape[0]):
            c += (anchor[i, j] + off[k, j]) * stride[j]
        cover[c] += add
        mask[c] = cover[c] > 0


@njit(cache=True, nogil=True)
def step_movers(a, before, after, u):
    """Move every mover one step, after the robots moved from ``before`` to ``after``.

    Parameters
    ----------
    a : MoverArrays
        The movers, updated in place (anchors, track positions, credits, ``cover``, ``mask``).
    before, after : int64 (n, D)
        The robots' cells before and after their move of this step.
    u : float64 (K,)
        One uniform draw in [0, 1) a mover (read for random walkers only).

    Returns
    -------
    int
        The number of movers that moved.
    """
    off, ostart, track, tstart, moves = a.off, a.ostart, a.track, a.tstart, a.moves
    flags, speed, credit, index, direction, anchor = a.flags, a.speed, a.credit, a.index, a.direction, a.anchor
    robot_to, robot_from, mark, stride = a.robot_to, a.robot_from, a.mark, a.stride
    dims = stride.shape[0]
    tick = a.scalars[0]
    n = before.shape[0]
    for r in range(n):
        robot_from[_flat(before, r, stride)] = r
        robot_to[_flat(after, r, stride)] = r
    moved = 0
    choices = np.empty(moves.shape[0], dtype=np.int64)
    d = np.empty(dims, dtype=np.int64)
    for i in range(anchor.shape[0]):
        o0 = ostart[i]
        o1 = ostart[i + 1]
        tick += 1
        for k in range(o0, o1):
            c = 0
            for j in range(dims):
                c += (anchor[i, j] + off[k, j]) * stride[j]
            mark[c] = tick
        if flags[i] & WALKER:
            count = 1
            choices[0] = 0
            for m in range(1, moves.shape[0]):
                if _legal(a, o0, o1, i, moves[m], tick, after):
                    choices[count] = m
                    count += 1
            pick = choices[min(int(u[i] * count), count - 1)]
            if pick == 0:
                continue
            d[:] = moves[pick]
        else:
            t0 = tstart[i]
            length = tstart[i + 1] - t0
            if length <= 1:
                continue
            cr = min(credit[i] + speed[i], 1.0)
            credit[i] = cr
            if cr < 1.0 - CREDIT_SLACK:
                continue
            step_dir = direction[i]
            if flags[i] & BOUNCE:
                nxt = index[i] + step_dir
                if nxt < 0 or nxt >= length:
                    step_dir = -step_dir
                    nxt = index[i] + step_dir
            else:
                nxt = (index[i] + 1) % length
            for j in range(dims):
                d[j] = track[t0 + nxt, j] - anchor[i, j]
            if not _legal(a, o0, o1, i, d, tick, after):
                continue  # wait, keeping the credit
            credit[i] = cr - 1.0
            index[i] = nxt
            direction[i] = step_dir
        cover_cells(a, i, -1)
        for j in range(dims):
            anchor[i, j] += d[j]
        cover_cells(a, i, 1)
        moved += 1
    for r in range(n):
        robot_from[_flat(before, r, stride)] = -1
        robot_to[_flat(after, r, stride)] = -1
    a.scalars[0] = tick
    return moved
