"""A robot on a potential over the grid: steepest descent, and random walks to leave its minima.

:func:`descend` moves from a cell to its legal neighbour of least potential as
long as that is lower than the potential where it stands (steepest descent on
the 8-connected grid; ties go to the first move of :data:`~swarmpath.cells.MOVES`,
clockwise from north). The potential falls at every move, so a descent ends:
at a goal cell, at a local minimum (no neighbour lower) or when its budget of
moves runs out. :func:`random_walk` moves to a uniformly drawn legal neighbour
at every step, one given uniform number a step (the escape of Barraquand and
Latombe's randomized path planner, 1991).

Cells are flat indices of the grid or the volume (``y * W + x``, ``(z * Y + y) * X + x``);
a move is its flat step ``offset[m]`` (:func:`move_steps`), so the dimension is the
move table's: 8 moves in 2D, 26 in a voxel world. Legal moves come from the legal
move bits (:func:`swarmpath.kernels.grids.legal_bits`,
:func:`swarmpath.kernels.grids.legal_move_bits`: target free, no corner cut, the
border a wall), so every move made is one the motion rules allow and none leaves
the grid. Both write the cells they enter into ``out`` and return how many. Written by hand
because a walk is a sequential loop of a few operations a step; the tests
check both against a plain Python walk.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ..cells import move_table

#: How a descent ended: at a goal cell; at a local minimum; out of moves.
GOAL, MINIMUM, BUDGET = 0, 1, 2


def move_steps(shape: tuple[int, ...]) -> np.ndarray:
    """``offset`` int64: the flat step of each move of :func:`~swarmpath.cells.move_table` on an
    unpadded array of ``shape`` (``(H, W)`` or ``(Z, Y, X)``), staying first."""
    moves, _ = move_table(len(shape))
    strides = np.cumprod((1,) + tuple(shape[::-1]))[: len(shape)]  # x, then y, then z
    return np.ascontiguousarray(moves.astype(np.int64) @ strides.astype(np.int64))


@njit(cache=True, nogil=True)
def descend(potential, legal, offset, src, goal_mask, budget, out):
    """Steepest descent from ``src``.

    Parameters
    ----------
    potential : float64 (N,)
        The potential of every cell (only free cells are ever read).
    legal : uint16 or uint32 (N,)
        Legal move bits of every cell.
    offset : int64 (moves,)
        The flat step of every move (:func:`move_steps`); bit ``m`` of ``legal`` is move ``m``.
    src : int
        The cell the descent starts from (not written to ``out``).
    goal_mask : uint8 (N,)
        1 on the cells that end the descent.
    budget : int
        Moves at most (``out`` holds at least this many cells).
    out : int64 (budget,)
        The cells entered, in order.

    Returns
    -------
    how : int
        :data:`GOAL`, :data:`MINIMUM` or :data:`BUDGET`.
    moves : int
        Cells written to ``out``.
    reads : int
        Potentials of neighbours read.
    """
    v = src
    n = 0
    reads = 0
    while True:
        if goal_mask[v] != 0:
            return GOAL, n, reads
        bits = legal[v]
        best = -1
        best_p = potential[v]
        for m in range(1, offset.shape[0]):
            if (bits >> m) & 1:
                u = v + offset[m]
                reads += 1
                if potential[u] < best_p:
                    best_p = potential[u]
                    best = u
        if best < 0:
            return MINIMUM, n, reads
        if n >= budget:
            return BUDGET, n, reads
        out[n] = best
        n += 1
        v = best


@njit(cache=True, nogil=True)
def random_walk(legal, offset, src, goal_mask, draws, out):
    """A random walk from ``src``: at step ``t`` the move ``floor(draws[t] * k)`` of the ``k``
    legal moves other than staying (in the move table's order); it stops early
    on a goal cell or where no move is legal. Returns the number of cells written to ``out``."""
    v = src
    n = 0
    for t in range(draws.shape[0]):
        if goal_mask[v] != 0:
            break
        bits = legal[v]
        k = 0
        for m in range(1, offset.shape[0]):
            k += (bits >> m) & 1
        if k == 0:
            break
        pick = min(int(draws[t] * k), k - 1)
        for m in range(1, offset.shape[0]):
            if (bits >> m) & 1:
                if pick == 0:
                    v = v + offset[m]
                    break
                pick -= 1
        out[n] = v
        n += 1
    return n
