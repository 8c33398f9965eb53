"""A binary min-heap of ``(key, cell)`` pairs held in two arrays, for the kernels' searches.

``keys`` float64 and ``cells`` int64, of a capacity the caller keeps; ``n`` the size. Written
by hand: numba compiles no ``heapq`` over a pair of arrays, and the searches keep their own
buffers between calls.
"""

from __future__ import annotations

from numba import njit


@njit(cache=True, nogil=True, inline="always")
def push(keys, cells, n, key, cell):
    """Add ``cell`` with ``key``; returns the new size."""
    i = n
    while i > 0:
        p = (i - 1) >> 1
        if keys[p] <= key:
            break
        keys[i] = keys[p]
        cells[i] = cells[p]
        i = p
    keys[i] = key
    cells[i] = cell
    return n + 1


@njit(cache=True, nogil=True, inline="always")
def pop(keys, cells, n):
    """Take the cell of least key; returns ``(cell, new size)``."""
    top = cells[0]
    n -= 1
    key = keys[n]
    cell = cells[n]
    i = 0
    while True:
        c = 2 * i + 1
        if c >= n:
            break
        if c + 1 < n and keys[c + 1] < keys[c]:
            c += 1
        if keys[c] >= key:
            break
        keys[i] = keys[c]
        cells[i] = cells[c]
        i = c
    if n > 0:
        keys[i] = key
        cells[i] = cell
    return top, n
