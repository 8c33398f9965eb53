"""Cleaning a found path over free cells: loop removal and local shortcutting (string pulling).

Neither is a shortest-path search: both only ever replace a piece of the path
they are given by a shorter piece between the same two cells, so a planner
that may not search exact shortest paths (an ant colony, a genetic
algorithm...) may use them on the paths it found.

* :func:`remove_loops` cuts every loop: when a cell comes back, everything
  between its two visits goes.
* :func:`shortcut` pulls the path taut: from each cell it looks up to
  ``window`` cells ahead for the farthest cell that a *straight octile piece*
  reaches over free cells, shorter than the piece of path it replaces. A
  straight octile piece from ``a`` to ``b`` has ``min(|dx|, |dy|)`` diagonal and
  ``|dx| - |dy|`` straight moves, so its length is the octile distance; three
  orders are tried (diagonals spread evenly as a Bresenham line does, all
  diagonals first, all straight moves first). Passes repeat until one changes
  nothing (at most ``passes``).

Cells are flat indices of the grid padded by one wall cell, ``(y + 1) * w2 + x + 1``.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ..cells import SQRT2
from .grids import padded


@njit(cache=True, nogil=True)
def _octile(ax, ay, bx, by):
    dx = abs(bx - ax)
    dy = abs(by - ay)
    lo = min(dx, dy)
    return (max(dx, dy) - lo) + SQRT2 * lo


@njit(cache=True, nogil=True)
def _piece(ax, ay, bx, by, order, free, w2, out):
    """Write the straight octile piece from ``a`` to ``b`` (excluding ``a``) into ``out``
    (``(n, 2)``) in ``order`` 0 even, 1 diagonals first, 2 straight first; returns its number
    of cells, or -1 when a cell is blocked or a diagonal cuts a corner."""
    dx = bx - ax
    dy = by - ay
    sx = 1 if dx > 0 else (-1 if dx < 0 else 0)
    sy = 1 if dy > 0 else (-1 if dy < 0 else 0)
    adx = abs(dx)
    ady = abs(dy)
    steps = max(adx, ady)
    nd = min(adx, ady)
    x = ax
    y = ay
    for t in range(steps):
        if order == 0:
            diag = (t + 1) * nd // steps > t * nd // steps
        elif order == 1:
            diag = t < nd
        else:
            diag = t >= steps - nd
        if diag:
            mx, my = sx, sy
        elif adx > ady:
            mx, my = sx, 0
        else:
            mx, my = 0, sy
        nx = x + mx
        ny = y + my
        if free[(ny + 1) * w2 + nx + 1] == 0:
            return -1
        if mx != 0 and my != 0:
            if free[(y + 1) * w2 + nx + 1] == 0 or free[(ny + 1) * w2 + x + 1] == 0:
                return -1
        out[t, 0] = nx
        out[t, 1] = ny
        x = nx
        y = ny
    return steps


@njit(cache=True, nogil=True)
def _prefix_lengths(path):
    k = path.shape[0]
    acc = np.zeros(k, dtype=np.float64)
    for i in range(1, k):
        d = abs(path[i, 0] - path[i - 1, 0]) + abs(path[i, 1] - path[i - 1, 1])
        acc[i] = acc[i - 1] + (SQRT2 if d == 2 else float(d))
    return acc


@njit(cache=True, nogil=True)
def shortcut_kernel(path, free, w2, window, passes):
    """:func:`shortcut` on a path ``(k, 2)`` int64 over the padded ``free`` mask (flat uint8)."""
    cur = path.copy()
    buf = np.empty((window + 2, 2), dtype=np.int64)
    for _ in range(passes):
        k = cur.shape[0]
        if k < 3:
            break
        acc = _prefix_lengths(cur)
        out = np.empty((k, 2), dtype=np.int64)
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
                ax, ay, bx, by = cur[i, 0], cur[i, 1], cur[j, 0], cur[j, 1]
                direct = _octile(ax, ay, bx, by)
                if direct < acc[j] - acc[i] - 1e-9 and max(abs(bx - ax), abs(by - ay)) <= window:
                    for order in range(3):
                        m = _piece(ax, ay, bx, by, order, free, w2, buf)
                        if m >= 0:
                            best_j, best_n, best_order = j, m, order
                            break
                    if best_n >= 0:
                        break
                j -= 1
            if best_n >= 0:
                _piece(cur[i, 0], cur[i, 1], cur[best_j, 0], cur[best_j, 1], best_order, free, w2, buf)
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
def remove_loops_kernel(path, h, w):
    """:func:`remove_loops` on a path ``(k, 2)`` int64 over an ``h x w`` grid, or ``(k, 3)`` over a
    volume of ``h`` rows of ``w`` voxels a plane."""
    k, dims = path.shape
    plane = h * w
    where = {}  # flat cell -> its index in out
    out = np.empty((k, dims), dtype=np.int64)
    n = 0
    for i in range(k):
        c = path[i, 1] * w + path[i, 0] + (path[i, 2] * plane if dims == 3 else 0)
        if c in where:
            back = where[c]
            for t in range(back + 1, n):  # forget the cells of the loop
                del where[out[t, 1] * w + out[t, 0] + (out[t, 2] * plane if dims == 3 else 0)]
            n = back + 1
            continue
        where[c] = n
        out[n] = path[i]
        n += 1
    return out[:n].copy()


def remove_loops(path: np.ndarray, shape: tuple[int, ...]) -> np.ndarray:
    """``path`` ``(k, 2)`` over a grid of ``shape`` ``(H, W)`` (or ``(k, 3)`` over ``(Z, Y, X)``) with
    every loop cut out (a cell visited twice keeps only its first visit)."""
    p = np.ascontiguousarray(path, dtype=np.int64).reshape(-1, len(shape))
    return remove_loops_kernel(p, int(shape[-2]), int(shape[-1]))


def shortcut(path: np.ndarray, blocked: np.ndarray, *, window: int = 64, passes: int = 8,
             free_padded: np.ndarray | None = None) -> np.ndarray:
    """``path`` ``(k, 2)`` pulled taut over the free cells of ``blocked`` ``(H, W)`` (see the module
    docstring); never longer, same ends, every move legal. ``free_padded`` (flat uint8 of
    :func:`~swarmpath.kernels.grids.padded` of the free cells) saves building it each call."""
    p = np.ascontiguousarray(path, dtype=np.int64).reshape(-1, 2)
    h, w = np.shape(blocked)
    free = padded(~np.asarray(blocked, dtype=bool)).reshape(-1) if free_padded is None else free_padded
    return shortcut_kernel(p, free, w + 2, int(window), int(passes))
