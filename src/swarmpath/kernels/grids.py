"""Grids as kernels see them: padded masks, the boxes of moves, and the legal move bits of every cell.

:func:`legal_bits_any` serves grids and volumes from the move table: a straight
move is legal when its target is free, any other when its target is free and the
moves one axis shorter are legal (a box's corners are the targets of those), so a
cell costs one read per move (a 3D space diagonal's box has 7 other corners).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ..cells import MOVES, move_table
from .rows import by_rows

_DX = np.ascontiguousarray(MOVES[:, 0])
_DY = np.ascontiguousarray(MOVES[:, 1])


@njit(cache=True, nogil=True)
def _pad_rows(y0, y1, mask, out):
    w = mask.shape[1]
    for y in range(y0, y1):
        for x in range(w):
            out[y + 1, x + 1] = 1 if mask[y, x] else 0


def padded(mask: np.ndarray) -> np.ndarray:
    """``uint8`` ``(H + 2, W + 2)``: 1 on ``mask`` cells, a border of 0 around it."""
    mask = np.ascontiguousarray(mask, dtype=bool)
    h, w = mask.shape
    out = np.zeros((h + 2, w + 2), dtype=np.uint8)
    by_rows(_pad_rows, h, h * w, mask, out)
    return out


@njit(cache=True, nogil=True)
def _legal_rows(y0, y1, free, out):
    # free: padded (H + 2, W + 2), 1 on free cells; out[y, x] bit m: MOVES[m] legal
    w = out.shape[1]
    for y in range(y0, y1):
        for x in range(w):
            if free[y + 1, x + 1] == 0:
                out[y, x] = 0
                continue
            bits = 1
            for m in range(1, 9):
                dx = _DX[m]
                dy = _DY[m]
                if free[y + 1 + dy, x + 1 + dx] != 0 and (
                        dx == 0 or dy == 0 or (free[y + 1, x + 1 + dx] != 0 and free[y + 1 + dy, x + 1] != 0)):
                    bits |= 1 << m
            out[y, x] = bits


def legal_bits(blocked: np.ndarray) -> np.ndarray:
    """:func:`swarmpath.motion.legal_move_bits_reference` in one compiled pass (the same bits)."""
    blocked = np.asarray(blocked, dtype=bool)
    h, w = blocked.shape
    free = padded(~blocked)
    out = np.empty((h, w), dtype=np.uint16)
    by_rows(_legal_rows, h, h * w, free, out)
    return out


def box_offsets(moves: np.ndarray, strides) -> tuple[np.ndarray, np.ndarray]:
    """``(box, box_len)``: for each move of ``moves`` ``(M, dim)`` the flat offsets (``strides``
    per axis) of the corners of its box besides the start, over ``2**dim - 1`` columns; the
    corners run with x fastest, the target last."""
    nm, dim = moves.shape
    box = np.zeros((nm, 2 ** dim - 1), dtype=np.int64)
    box_len = np.zeros(nm, dtype=np.int64)
    for m in range(nm):
        axes = [a for a in range(dim) if moves[m, a] != 0]
        for sub in range(1, 2 ** len(axes)):
            box[m, sub - 1] = sum(int(moves[m, a]) * int(strides[a]) for j, a in enumerate(axes) if sub >> j & 1)
        box_len[m] = 2 ** len(axes) - 1
    return box, box_len


def _needs(moves: np.ndarray) -> np.ndarray:
    """int64 ``(M,)``: for each move, the bits of staying (its own cell free) and of the moves
    with one of its axes dropped."""
    index = {tuple(v): k for k, v in enumerate(moves.tolist())}
    out = np.ones(len(moves), dtype=np.int64)
    for m, d in enumerate(moves.tolist()):
        if sum(1 for v in d if v) >= 2:
            for a in range(len(d)):
                if d[a]:
                    out[m] |= 1 << index[tuple(0 if b == a else v for b, v in enumerate(d))]
    return out


@njit(cache=True, nogil=True)
def _legal_planes(o0, o1, free, dims, pstrides, offset, order, needs, out):
    # free: flat padded, 1 on free cells; dims (dim,) unpadded x, y[, z]; pstrides the padded
    # strides; out: flat unpadded; writes the lines (rows of x) of outermost index o0 .. o1
    dim = dims.shape[0]
    xs = dims[0]
    per = 1  # lines per index of the outermost axis
    for a in range(1, dim - 1):
        per *= dims[a]
    nmv = order.shape[0]
    for line in range(o0 * per, o1 * per):
        f = pstrides[0]  # x = 0, padded
        rest = line
        for a in range(1, dim):
            f += (rest % dims[a] + 1) * pstrides[a]
            rest //= dims[a]
        c = line * xs
        for x in range(xs):
            out[c + x] = free[f + x]
        for k in range(nmv):  # along the line, without branches: the loop vectorises
            m = order[k]
            o = f + offset[m]
            need = needs[m]
            for x in range(xs):
                b = out[c + x]
                ok = (free[o + x] != 0) & ((b & need) == need)
                out[c + x] = b | (ok << m)


def padded_strides(dims) -> np.ndarray:
    """int64 ``(len(dims),)``: the flat step of each axis, x first, in the array of ``dims``
    (cell order ``(X, Y)`` or ``(X, Y, Z)``) padded by one cell on every side.

    >>> padded_strides((4, 3)).tolist(), padded_strides((4, 3, 2)).tolist()
    ([1, 6], [1, 6, 30])
    """
    return np.cumprod((1,) + tuple(int(d) + 2 for d in tuple(dims)[:-1])).astype(np.int64)


def move_tables(shape: tuple[int, ...]) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """``(pstrides, poffset, order, needs)`` of the move table on a grid of ``shape`` padded by one
    cell: the padded strides (x first), each move's padded flat step, the moves by their number of
    axes (straight first), and each move's :func:`_needs` bits."""
    dim = len(shape)
    moves, _ = move_table(dim)
    pstrides = padded_strides(shape[::-1])
    nz = (moves != 0).sum(axis=1)
    order = np.array([m for k in range(1, dim + 1) for m in range(len(moves)) if nz[m] == k], dtype=np.int64)
    return pstrides, moves @ pstrides, order, _needs(moves)


def padded_free(blocked: np.ndarray) -> np.ndarray:
    """Flat ``uint8`` of ``blocked``'s shape padded by one cell: 1 on free cells."""
    free = np.zeros(tuple(s + 2 for s in blocked.shape), dtype=np.uint8)
    free[(slice(1, -1),) * blocked.ndim] = ~blocked
    return free.reshape(-1)


@njit(cache=True, nogil=True, inline="always")
def cell_bits(free, pf, poffset, order, needs):
    """The legal move bits of the cell at padded flat index ``pf`` (one cell of :func:`legal_bits_any`)."""
    if free[pf] == 0:
        return 0
    bits = 1
    for k in range(order.shape[0]):
        m = order[k]
        if free[pf + poffset[m]] != 0 and (bits & needs[m]) == needs[m]:
            bits |= 1 << m
    return bits


def legal_bits_any(blocked: np.ndarray) -> np.ndarray:
    """The legal move bits of a grid ``(H, W)`` (uint16) or volume ``(Z, Y, X)`` (uint32): bit
    ``m`` is set when move ``m`` of :func:`~swarmpath.cells.move_table` stays on the grid and
    every cell of the box it spans is free; blocked cells get 0. One compiled pass, the
    outermost axis split between threads."""
    blocked = np.ascontiguousarray(blocked, dtype=bool)
    shape = blocked.shape
    pstrides, offset, order, needs = move_tables(shape)
    dims = np.array(shape[::-1], dtype=np.int64)
    out = np.empty(blocked.size, dtype=np.uint16 if len(shape) == 2 else np.uint32)
    by_rows(_legal_planes, shape[0], blocked.size, padded_free(blocked), dims, pstrides, offset, order, needs, out)
    return out.reshape(shape)


def legal_move_bits(blocked: np.ndarray) -> np.ndarray:
    """The legal move bits of a grid of any dimension: :func:`legal_bits` (uint16) in 2D,
    :func:`legal_bits_any` (uint32) in 3D; bit ``m`` is set when move ``m`` of
    :func:`~swarmpath.cells.move_table` from the cell is legal (every cell of the box it spans
    on the grid and free), blocked cells get 0.

    >>> b = np.zeros((1, 2, 2), bool); b[0, 0, 1] = True
    >>> bits = int(legal_move_bits(b)[0, 1, 0])
    >>> [m for m in range(27) if bits >> m & 1]   # stay, north (0,-1,0), east (1,0,0); not north-east
    [0, 11, 14]
    """
    return legal_bits(blocked) if np.ndim(blocked) == 2 else legal_bits_any(blocked)
