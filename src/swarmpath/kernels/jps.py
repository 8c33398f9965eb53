"""Jump point search over the 8-connected grid without corner cutting (Harabor and Grastien 2011).

:func:`jump_point_search` is A* (:mod:`.astar`: the same heuristics, weight,
tie-break, open list and budget) over the *jump points* of the grid instead of
its cells. From a node reached moving in direction ``(dx, dy)`` only the
*pruned* neighbours are followed, and each of them is not pushed but *jumped*:
walked in its direction until a cell that must be expanded (a jump point), a
wall or the border. With ``weight`` 1 every path it finds is a shortest one
(the canonical paths of the grid pass through jump points only), so the path
*length* is that of cell-by-cell A*; the path itself may be another of equal
length, and far fewer nodes are expanded.

The rules, for moves that may not cut a corner (a diagonal needs both
orthogonal cells free, as in the MovingAI benchmarks):

* a node reached diagonally has no forced neighbours (a diagonal move beside a
  wall is not legal); its pruned neighbours are ``(dx, 0)``, ``(0, dy)`` and
  ``(dx, dy)``;
* a node ``n`` reached straight, east say, from ``c``, has a forced side ``s``
  (north or south) when the cell beside ``n`` on that side is free and the cell
  beside ``c`` on that side is blocked: then the side cell and the diagonal
  ``(dx, s)`` are reached well only through ``n``. Its pruned neighbours are
  ``(dx, 0)`` and, for each forced side, ``(0, s)`` and ``(dx, s)``;
* a straight jump stops at a cell with a forced side; a diagonal jump stops at
  a cell from which one of its two straight jumps ``(dx, 0)``, ``(0, dy)``
  stops somewhere; both stop at a goal cell (any cell of the goal mask, so a
  goal disc works as a goal cell does).

Straight jumps read the grid 64 cells at a time (the block-based jumps of
Harabor and Grastien 2014): :class:`Boards` holds the free cells as bit rows
and, transposed, as bit columns, and for each of the four straight directions
the cells where a jump stops (walls, goal cells, and the cells with a forced
side: ``side & ~(side << 1)``, free beside the cell and blocked beside the one
before), built once a search in a few word operations a line (:func:`fill_boards`, in one compiled
pass into arrays a caller may keep from one search to the next). A jump east,
west, south or north is then a scan for the next set bit (a count of trailing
or leading zeros). The boards of one orientation are interleaved word by word
(the free cells, the two directions' stops and the goal cells of a 64-cell
block side by side, 32 bytes), so a step of a diagonal jump, which tests the
free cells of two lines and scans a row and a column, reads about two cache
lines instead of one from each of seven boards: on the 768-1024 cave maps
the search took two thirds of the time it took with the boards apart, whose
reads missed the cache. Cells are flat indices ``y * W2 + x`` of the grid padded by one cell of
wall (``W2 = W + 2``), so no jump tests the border; between two consecutive
jump points of a path the moves are diagonal, then straight (either part may be
empty), which :func:`jps_walk_back` fills back in.

With ``weight`` 1, a diagonal jump point as far on as the node whose diagonal
found it (``f`` no larger: the diagonal heads for the goal) is expanded on the
spot, with no record and no heap entry: A* would take it next, and its path
length is already the least (any shorter path would leave an open node of
smaller ``f``). Its straight jump points become successors of the node the
diagonal started from, and the diagonal goes on. On the 768-1024 cave maps
that leaves 0.6-0.8 of the expansions, and a whole plan took 0.76-0.99 of the
time (paired with pyastar2d calls, in either order).

The open list is the 4-ary heap of :mod:`.astar` with a *front*: a pushed entry less than
every entry of the heap (often a successor of the node just expanded: as far on by ``f``, and
deeper) waits beside it and is taken next without going through it; the order of expansion
is the heap's. On the 768-1024 cave maps that took 0.75-0.9 of the search's time, the same
nodes expanded. Two more changes of the same order there (0.85-0.95 each) make the memory
reads overlap: the records of a node's jump points are read together once its jumps are
done, and when a node comes off the heap the record and the board words of the next one are
read before the node is expanded.

Written by hand: no library of the project's stack (scipy, scikit-image,
networkx) has jump point search, and pyastar2d's A* cuts corners and costs a
diagonal move 1. The tests check the lengths against the bucket-queue Dijkstra
(:mod:`.search`) and the cell-by-cell A* on random grids and on MovingAI
scenarios, and the bit boards against the grid they pack.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit
from numba.cpython.unsafe.numbers import leading_zeros, trailing_zeros

from .astar import _PAD, BUDGET, EXHAUSTED, FOUND, PAUSED, _grow, _pop, _push, heuristic, tie_key

_SQRT2 = float(np.sqrt(2.0))
#: Direction codes of a node's ``came`` byte (its low nibble): 0 the start (every
#: neighbour), then ``(dx, dy)`` of :data:`DIRECTIONS` ``[k]``.
DIRECTIONS = np.array([[0, 0], [1, 0], [1, 1], [0, 1], [-1, 1], [-1, 0], [-1, -1], [0, -1], [1, -1]],
                      dtype=np.int64)
#: Flags of the ``came`` byte: the node's ``g`` and ``parent`` are set; the node is expanded.
REACHED, CLOSED = 16, 32
_DX = np.ascontiguousarray(DIRECTIONS[:, 0])
_DY = np.ascontiguousarray(DIRECTIONS[:, 1])
_ALL = np.uint64(0xFFFFFFFFFFFFFFFF)
_ONE = np.uint64(1)
_ZERO = np.uint64(0)


class Boards(NamedTuple):
    """The padded grid as bits, for :func:`jump_point_search`, laid out so that a jump reads one
    cache line where it would read one from each of four boards.

    Attributes
    ----------
    row_words : uint64 (H + 2, R, 4)
        Word ``x // 64`` of line ``y`` of four boards, side by side: :attr:`rows`, :attr:`east`,
        :attr:`west` and :attr:`goal_rows` (``R = ceil((W + 2) / 64)``).
    col_words : uint64 (64 R, C, 4)
        The same for the columns: :attr:`cols`, :attr:`south`, :attr:`north` and the goal cells
        transposed (``C = ceil((H + 2) / 64)``).
    """

    row_words: np.ndarray
    col_words: np.ndarray

    @property
    def rows(self) -> np.ndarray:
        """uint64 (H + 2, R): bit ``x % 64`` of word ``x // 64`` of line ``y`` set when the padded cell
        ``(x, y)`` is free (bits past ``W + 1`` clear)."""
        return self.row_words[..., 0]

    @property
    def cols(self) -> np.ndarray:
        """uint64 (64 R, C): the transpose, bit ``y % 64`` of word ``y // 64`` of line ``x`` set when
        ``(x, y)`` is free (lines past ``W + 1`` clear)."""
        return self.col_words[..., 0]

    @property
    def goal_rows(self) -> np.ndarray:
        """The goal cells, as :attr:`rows`."""
        return self.row_words[..., 3]

    @property
    def east(self) -> np.ndarray:
        """The cells where a jump along a row east stops, as :attr:`rows`: walls, goal cells and the
        cells with a forced side (free beside, blocked beside the cell before)."""
        return self.row_words[..., 1]

    @property
    def west(self) -> np.ndarray:
        """:attr:`east` for jumps west."""
        return self.row_words[..., 2]

    @property
    def south(self) -> np.ndarray:
        """:attr:`east` for jumps along a column south (``y`` growing), as :attr:`cols`."""
        return self.col_words[..., 1]

    @property
    def north(self) -> np.ndarray:
        """:attr:`south` for jumps north."""
        return self.col_words[..., 2]


#: Slots of a word of :class:`Boards`: the free cells, the stops of the jumps towards larger and
#: smaller positions, the goal cells.
FREE, FORWARD, BACKWARD, GOAL = 0, 1, 2, 3


@njit(cache=True, nogil=True)
def _transpose64(a):
    """Transpose the 64 x 64 bit matrix ``a`` (word ``i`` bit ``j``) in place, anti-diagonally
    (Hacker's Delight 7-3): bit ``j`` of word ``i`` goes to bit ``63 - i`` of word ``63 - j``."""
    j = 32
    m = np.uint64(0x00000000FFFFFFFF)
    while j != 0:
        uj = np.uint64(j)
        k = 0
        while k < 64:
            t = (a[k] ^ (a[k + j] >> uj)) & m
            a[k] ^= t
            a[k + j] ^= t << uj
            k = (k + j + 1) & ~j
        j >>= 1
        m ^= m << np.uint64(j)


@njit(cache=True, nogil=True)
def fill_boards(packed, w, goal_ys, goal_xs, row_words, col_words):
    """Write the :class:`Boards` of a grid of width ``w`` into ``row_words`` and ``col_words`` (every
    word: arrays of any content will do): ``packed`` uint64 ``(H, *)`` the blocked cells as bits
    (``np.packbits(blocked, axis=1, bitorder="little")`` viewed as words), ``goal_ys``,
    ``goal_xs`` the goal cells of the unpadded grid."""
    h = packed.shape[0]
    r = row_words.shape[1]
    c = col_words.shape[1]
    r0 = packed.shape[1]
    top = np.uint64(63)
    row_words[:] = _ZERO
    col_words[:] = _ZERO
    for y in range(h):  # the free cells, moved up one bit for the padding column
        carry = _ZERO
        for k in range(r):
            v = ~packed[y, k] if k < r0 else _ZERO
            row_words[y + 1, k, FREE] = (v << _ONE) | carry
            carry = v >> top
    last = w + 1  # clear the bits from the padding column W + 1 on
    for y in range(1, h + 1):
        for k in range(r):
            lo = k << 6
            if lo + 64 <= last:
                continue
            if lo >= last:
                row_words[y, k, FREE] = _ZERO
            else:
                row_words[y, k, FREE] &= (_ONE << np.uint64(last - lo)) - _ONE
    for i in range(goal_ys.shape[0]):
        y = goal_ys[i] + 1
        x = goal_xs[i] + 1
        row_words[y, x >> 6, GOAL] |= _ONE << np.uint64(x & 63)
        col_words[x, y >> 6, GOAL] |= _ONE << np.uint64(y & 63)
    buf = np.empty(64, dtype=np.uint64)
    lines = h + 2
    for bi in range(c):  # the transpose, 64 x 64 bits at a time, reversed in and out: the
        for bj in range(r):  # anti-transpose becomes the transpose
            for i in range(64):
                y = 64 * bi + 63 - i
                buf[i] = row_words[y, bj, FREE] if y < lines else _ZERO
            _transpose64(buf)
            for i in range(64):
                col_words[64 * bj + i, bi, FREE] = buf[63 - i]
    _stops(row_words, h + 1)
    _stops(col_words, w + 1)


@njit(cache=True, nogil=True)
def _stops(words, lines):
    """The slots :data:`FORWARD` and :data:`BACKWARD` of lines ``1 .. lines - 1`` of ``words``, the stops of
    the jumps along each line towards larger and smaller positions, from the slots :data:`FREE` and
    :data:`GOAL` (see :class:`Boards`)."""
    r = words.shape[1]
    top = np.uint64(63)
    for line in range(1, lines):
        for k in range(r):
            a = words[line - 1, k, FREE]
            b = words[line + 1, k, FREE]
            a_lo = words[line - 1, k - 1, FREE] >> top if k > 0 else _ZERO
            b_lo = words[line + 1, k - 1, FREE] >> top if k > 0 else _ZERO
            a_hi = words[line - 1, k + 1, FREE] << top if k + 1 < r else _ZERO
            b_hi = words[line + 1, k + 1, FREE] << top if k + 1 < r else _ZERO
            base = words[line, k, GOAL] | ~words[line, k, FREE]
            words[line, k, FORWARD] = base | (a & ~((a << _ONE) | a_lo)) | (b & ~((b << _ONE) | b_lo))
            words[line, k, BACKWARD] = base | (a & ~((a >> _ONE) | a_hi)) | (b & ~((b >> _ONE) | b_hi))


def board_shapes(shape: tuple[int, int]) -> tuple[tuple[int, int, int], tuple[int, int, int]]:
    """The shapes of :attr:`Boards.row_words` and :attr:`Boards.col_words` of a grid ``(H, W)``."""
    h, w = shape
    r = (w + 2 + 63) // 64
    c = (h + 2 + 63) // 64
    return (h + 2, r, 4), (64 * r, c, 4)


def boards(blocked: np.ndarray, goal_cells: tuple[np.ndarray, np.ndarray], out: Boards | None = None) -> Boards:
    """The :class:`Boards` of the obstacle grid ``blocked`` ``(H, W)`` and the goal cells ``(ys, xs)``,
    written into ``out`` (arrays of :func:`board_shapes`) when given."""
    blocked = np.ascontiguousarray(blocked, dtype=bool)
    h, w = blocked.shape
    packed = np.packbits(blocked, axis=1, bitorder="little")
    nbytes = -(-packed.shape[1] // 8) * 8
    if nbytes != packed.shape[1]:
        packed = np.concatenate([packed, np.zeros((h, nbytes - packed.shape[1]), np.uint8)], axis=1)
    if out is None:
        rs, cs = board_shapes((h, w))
        out = Boards(np.empty(rs, dtype=np.uint64), np.empty(cs, dtype=np.uint64))
    ys, xs = (np.ascontiguousarray(v, dtype=np.int64) for v in goal_cells)
    fill_boards(packed.view(np.uint64), w, ys, xs, out.row_words, out.col_words)
    return out


#: Columns of a node record (see :func:`jump_point_search`): ``g`` (float64 bits) and the meta word,
#: the search's stamp (bits 40-63), the ``came`` byte (32-39) and the parent node (0-31).
G, META = 0, 1
#: The parent of the start node.
NO_PARENT = 0xFFFFFFFF
#: Stamps run from 1 to this, then the records are cleared and the stamps start again.
MAX_STAMP = (1 << 24) - 1
_GEN_AT = np.uint64(40)
_CAME_AT = np.uint64(32)
_BYTE = np.uint64(255)
_PARENT = np.uint64(NO_PARENT)


@njit(cache=True, nogil=True, inline="always")
def _meta(gen, came, parent):
    return (np.uint64(gen) << _GEN_AT) | (np.uint64(came) << _CAME_AT) | np.uint64(parent)


@njit(cache=True, nogil=True, inline="always")
def _bit(words, slot, line, pos):
    return (words[line, pos >> 6, slot] >> np.uint64(pos & 63)) & _ONE


@njit(cache=True, nogil=True, inline="always")
def jump_forward(words, line, pos):
    """Jump from cell ``pos`` of ``line`` of ``words`` (:attr:`Boards.row_words` or
    :attr:`Boards.col_words`) towards larger ``pos``: ``(p, moves)`` with ``p`` the jump point (the
    first stop after ``pos``), or ``(-1, moves)`` when that stop is a wall."""
    start = pos + 1
    k = start >> 6
    hit = words[line, k, FORWARD] & (_ALL << np.uint64(start & 63))
    while hit == _ZERO:
        k += 1
        hit = words[line, k, FORWARD]
    t = trailing_zeros(hit)
    p = (k << 6) + t
    if (words[line, k, FREE] >> np.uint64(t)) & _ONE:
        return p, p - pos
    return -1, p - 1 - pos


@njit(cache=True, nogil=True, inline="always")
def jump_backward(words, line, pos):
    """:func:`jump_forward` towards smaller ``pos``."""
    start = pos - 1
    k = start >> 6
    hit = words[line, k, BACKWARD] & (_ALL >> np.uint64(63 - (start & 63)))
    while hit == _ZERO:
        k -= 1
        hit = words[line, k, BACKWARD]
    t = 63 - leading_zeros(hit)
    p = (k << 6) + t
    if (words[line, k, FREE] >> np.uint64(t)) & _ONE:
        return p, pos - p
    return -1, pos - p - 1


@njit(cache=True, nogil=True, inline="always")
def _jump_line(words, line, pos, step):
    if step > 0:
        return jump_forward(words, line, pos)
    return jump_backward(words, line, pos)


@njit(cache=True, nogil=True)
def jump_diagonal(rw, cw, x, y, dx, dy):
    """Jump from padded cell ``(x, y)`` diagonally by ``(dx, dy)`` over the words ``rw``, ``cw`` of the
    :class:`Boards`: ``(x, y, moves)`` of the jump point, or ``x = -1`` when the diagonal is blocked
    (its target or either orthogonal cell) first."""
    k = 0
    while True:
        if (_bit(rw, FREE, y, x + dx) == _ZERO or _bit(rw, FREE, y + dy, x) == _ZERO
                or _bit(rw, FREE, y + dy, x + dx) == _ZERO):
            return -1, -1, k
        x += dx
        y += dy
        k += 1
        if _bit(rw, GOAL, y, x) != _ZERO:
            return x, y, k
        if _jump_line(rw, y, x, dx)[0] >= 0:
            return x, y, k
        if _jump_line(cw, x, y, dy)[0] >= 0:
            return x, y, k


@njit(cache=True, nogil=True)
def jump_point_search(b, w2, src, goal, kind, slack, weight, deep, budget, rec, gen, closed, shift, scale):
    """A* over jump points from ``src`` until a goal cell is expanded.

    Parameters
    ----------
    b : Boards
        The bits of the grid.
    w2 : int
        Padded width ``W + 2``; cell ``(x, y)`` of the padded grid is ``y * w2 + x``.
    src, goal : int
        Start cell and the cell the heuristic aims at (padded flat indices).
    kind, slack, weight, deep, budget, shift, scale
        As :func:`swarmpath.kernels.astar.astar` (``budget``: jump points expanded).
    rec : uint64 (N, 2)
        The node records, one a cell (``N < 2**32 - 1``): column :data:`G` the best known path
        length (float64 bits) and :data:`META` the stamp of the search that set it, the ``came``
        byte (the node's :data:`DIRECTIONS` code, ``| REACHED``, ``| CLOSED`` once expanded) and
        the previous jump point (:data:`NO_PARENT` at ``src``). A record whose stamp is not
        ``gen`` is a node this search has not reached, so the records of one search need no
        clearing before the next: on entry, no stamp may be ``gen`` (records of zeros and a
        ``gen`` from 1 to :data:`MAX_STAMP`, one more each search, hold that).
    gen : int
        This search's stamp.
    closed : int32 or int64 (N,)
        On return its first ``expanded`` entries are the expanded nodes, in order.

    Returns
    -------
    outcome : int
        ``FOUND``, ``EXHAUSTED`` or ``BUDGET`` (of :mod:`.astar`).
    end : int
        The goal cell expanded (``FOUND``), else the expanded node of least heuristic.
    expanded, pushed, scanned : int
        Nodes expanded, heap entries pushed, and the moves of the jumps that were followed.
    """
    heap, counts, best_h = jps_begin(w2, src, goal, kind, slack, weight, deep, rec, gen, shift, scale)
    outcome, heap = jps_resume(b, w2, goal, kind, slack, weight, deep, budget, rec, gen, closed, shift, scale,
                               heap, counts, best_h, 0)
    return outcome, counts[4], counts[2], counts[1], counts[3]


@njit(cache=True, nogil=True)
def jps_begin(w2, src, goal, kind, slack, weight, deep, rec, gen, shift, scale):
    """The state of a jump point search from ``src`` before its first expansion (arguments as
    :func:`jump_point_search`): ``(heap, counts, best_h)``, the open list, ``counts`` int64
    ``[open entries, pushed, expanded, scanned, best node]`` and ``best_h`` float64 ``[its heuristic]``."""
    heap = np.empty((1024 + _PAD, 2), dtype=np.float64)
    tie_max = (1 << (53 - shift)) - 1
    rec[src, G] = _ZERO
    rec[src, META] = _meta(gen, REACHED, NO_PARENT)
    h0 = heuristic(kind, src % w2, src // w2, goal % w2, goal // w2, slack)
    _push(heap, 0, weight * h0, tie_key(0.0, deep, src, shift, scale, tie_max))
    counts = np.array([1, 1, 0, 0, src], dtype=np.int64)
    best_h = np.array([h0])
    return heap, counts, best_h


@njit(cache=True, nogil=True)
def jps_resume(b, w2, goal, kind, slack, weight, deep, budget, rec, gen, closed, shift, scale, heap, counts,
               best_h, pause):
    """Go on with the search of :func:`jps_begin`'s state for ``pause`` more expansions at most (0: to
    the end); returns ``(outcome, heap)``, :data:`~swarmpath.kernels.astar.PAUSED` when the pause came
    first (as :func:`swarmpath.kernels.astar.astar_resume`)."""
    rw = b.row_words
    cw = b.col_words
    g = rec.view(np.float64)
    ugen = np.uint64(gen)
    gx = goal % w2
    gy = goal // w2
    mask = (1 << shift) - 1
    tie_max = (1 << (53 - shift)) - 1
    n = counts[0]
    pushed = counts[1]
    expanded = counts[2]
    scanned = counts[3]
    best = counts[4]
    bh = best_h[0]
    until = expanded + pause if pause > 0 else -1
    outcome = EXHAUSTED
    dirs = np.empty(8, dtype=np.int64)
    # room for the successors of one node: a diagonal walked on (see below) adds up to two a cell
    room = 2 * (rw.shape[0] + w2) + 16
    succ = np.empty((room, 4), dtype=np.int64)
    succ_g = np.empty(room)
    succ_meta = np.empty(room, dtype=np.uint64)
    walk_on = weight == 1.0
    # the front: an entry less than every entry of the heap, taken next without going through it
    # (a node's successor is often the next node expanded: as far on, and deeper)
    front = False
    touch = _ZERO
    front_f = 0.0
    front_k = 0.0
    while n > 0 or front:
        if expanded == until:
            outcome = PAUSED
            break
        if front:
            v = int(front_k) & mask
            front = False
        else:
            v, n = _pop(heap, n, mask)
            if n > 0:  # what the next node will read first, read now: the misses overlap this expansion
                u = int(heap[_PAD, 1]) & mask
                ux = u % w2
                uy = u // w2
                touch ^= (rec[u, META] ^ rw[uy, ux >> 6, FREE] ^ cw[ux, uy >> 6, FREE] ^ rw[uy - 1, ux >> 6, FREE]
                          ^ rw[uy + 1, ux >> 6, FREE])
        mv = rec[v, META]
        cv = np.int64((mv >> _CAME_AT) & _BYTE)
        if cv & CLOSED:
            continue
        if budget > 0 and expanded >= budget:
            outcome = BUDGET
            break
        rec[v, META] = mv | (np.uint64(CLOSED) << _CAME_AT)
        closed[expanded] = v
        expanded += 1
        x = v % w2
        y = v // w2
        hc = heuristic(kind, x, y, gx, gy, slack)
        if hc < bh:
            bh = hc
            best = v
        if _bit(rw, GOAL, y, x) != _ZERO:
            best = v
            outcome = FOUND
            break
        d = cv & 15
        nd = 0
        if d == 0:
            for k in range(1, 9):
                dirs[nd] = k
                nd += 1
        else:
            dx = _DX[d]
            dy = _DY[d]
            if dx != 0 and dy != 0:
                dirs[0] = 1 if dx > 0 else 5
                dirs[1] = 3 if dy > 0 else 7
                dirs[2] = d
                nd = 3
            else:
                dirs[0] = d
                nd = 1
                for s in (-1, 1):
                    ox = s if dx == 0 else 0
                    oy = s if dy == 0 else 0
                    if _bit(rw, FREE, y + oy, x + ox) != _ZERO and _bit(rw, FREE, y + oy - dy, x + ox - dx) == _ZERO:
                        for e in range(1, 9):
                            if _DX[e] == ox and _DY[e] == oy:
                                dirs[nd] = e
                            if _DX[e] == dx + ox and _DY[e] == dy + oy:
                                dirs[nd + 1] = e
                        nd += 2
        gv = g[v, G]
        fv = gv + hc + 1e-9  # (path lengths a + b sqrt 2 of a grid this size differ by far more)
        found = 0  # the jumps first, then the records of the jump points they reached, read together
        for i in range(nd):
            e = dirs[i]
            ex = _DX[e]
            ey = _DY[e]
            if ex != 0 and ey != 0:
                # The diagonal, walked here as jump_diagonal does. A jump point on it as far on as
                # this node (f no larger: the diagonal heads for the goal) would be expanded next,
                # and its path length is already the least, so it is expanded here instead, with no
                # record and no heap entry: its straight jump points become this node's successors
                # (reached diagonally, then straight) and the walk goes on. The first jump point
                # farther on is this node's successor, as in plain jump point search.
                jx = x
                jy = y
                k = 0
                j = -1
                while True:
                    if (_bit(rw, FREE, jy, jx + ex) == _ZERO or _bit(rw, FREE, jy + ey, jx) == _ZERO
                            or _bit(rw, FREE, jy + ey, jx + ex) == _ZERO):
                        break
                    jx += ex
                    jy += ey
                    k += 1
                    if _bit(rw, GOAL, jy, jx) != _ZERO:
                        j = jy * w2 + jx
                        break
                    p, m = _jump_line(rw, jy, jx, ex)
                    q = -1
                    mq = 0
                    if p < 0:
                        q, mq = _jump_line(cw, jx, jy, ey)
                        if q < 0:
                            continue
                    gd = gv + k * _SQRT2
                    if not walk_on or found + 10 > room or gd + heuristic(kind, jx, jy, gx, gy, slack) > fv:
                        j = jy * w2 + jx
                        break
                    if p >= 0:
                        q, mq = _jump_line(cw, jx, jy, ey)
                        succ[found, 0] = jy * w2 + p
                        succ[found, 1] = p
                        succ[found, 2] = jy
                        succ[found, 3] = 1 if ex > 0 else 5
                        succ_g[found] = gd + m
                        found += 1
                        scanned += m
                    if q >= 0:
                        succ[found, 0] = q * w2 + jx
                        succ[found, 1] = jx
                        succ[found, 2] = q
                        succ[found, 3] = 3 if ey > 0 else 7
                        succ_g[found] = gd + mq
                        found += 1
                        scanned += mq
                cost = k * _SQRT2
            elif ex != 0:
                p, k = _jump_line(rw, y, x, ex)
                jx, jy = p, y
                j = -1 if p < 0 else y * w2 + p
                cost = float(k)
            else:
                p, k = _jump_line(cw, x, y, ey)
                jx, jy = x, p
                j = -1 if p < 0 else p * w2 + x
                cost = float(k)
            if j < 0:
                continue
            scanned += k
            succ[found, 0] = j
            succ[found, 1] = jx
            succ[found, 2] = jy
            succ[found, 3] = e
            succ_g[found] = gv + cost
            found += 1
        for i in range(found):  # independent reads: their cache misses overlap
            succ_meta[i] = rec[succ[i, 0], META]
        for i in range(found):
            j = succ[i, 0]
            jx = succ[i, 1]
            jy = succ[i, 2]
            e = succ[i, 3]
            mj = succ_meta[i]
            seen = (mj >> _GEN_AT) == ugen  # reached in this search
            if seen and (mj >> _CAME_AT) & np.uint64(CLOSED):
                continue
            gj = succ_g[i]
            if not seen or gj < g[j, G]:
                g[j, G] = gj
                rec[j, META] = _meta(gen, REACHED | e, v)
                f = gj + weight * heuristic(kind, jx, jy, gx, gy, slack)
                key = tie_key(gj, deep, j, shift, scale, tie_max)
                pushed += 1
                if not front:
                    if n == 0 or f < heap[_PAD, 0] or (f == heap[_PAD, 0] and key < heap[_PAD, 1]):
                        front = True
                        front_f = f
                        front_k = key
                        continue
                elif f < front_f or (f == front_f and key < front_k):
                    f, front_f = front_f, f
                    key, front_k = front_k, key
                if n + _PAD == heap.shape[0]:
                    heap = _grow(heap)
                _push(heap, n, f, key)
                n += 1
    if front:  # back into the heap, for a search resumed or its open list read
        if n + _PAD == heap.shape[0]:
            heap = _grow(heap)
        _push(heap, n, front_f, front_k)
        n += 1
    counts[0] = n
    counts[1] = pushed
    counts[2] = expanded
    counts[3] = scanned
    succ_meta[0] = touch  # (stored, so that the reads are kept)
    counts[4] = best
    best_h[0] = bh
    return outcome, heap


@njit(cache=True, nogil=True)
def jps_expanded(rec, closed, expanded):
    """The path lengths (float64, cells) of the first ``expanded`` nodes of ``closed``, from the records
    ``rec``: what the search's footprint needs once the records go to another search."""
    g = rec.view(np.float64)
    out = np.empty(expanded, dtype=np.float64)
    for i in range(expanded):
        out[i] = g[closed[i], G]
    return out


@njit(cache=True, nogil=True)
def jps_walk_back(rec, w2, end):
    """The cells ``(k, 2)`` ``(x, y)`` of the unpadded grid from the root of the parents in the
    records ``rec`` (of :func:`jump_point_search`) to ``end``, every move between two jump points
    filled in (diagonal, then straight)."""
    moves = 0
    v = end
    while (rec[v, META] & _PARENT) != _PARENT:
        p = np.int64(rec[v, META] & _PARENT)
        moves += max(abs(v % w2 - p % w2), abs(v // w2 - p // w2))
        v = p
    out = np.empty((moves + 1, 2), dtype=np.int64)
    i = moves
    v = end
    out[i, 0] = v % w2 - 1
    out[i, 1] = v // w2 - 1
    while (rec[v, META] & _PARENT) != _PARENT:
        p = np.int64(rec[v, META] & _PARENT)
        x = v % w2
        y = v // w2
        rx = p % w2 - x
        ry = p // w2 - y
        for _ in range(max(abs(rx), abs(ry))):  # back along the straight part, then the diagonal
            sx = np.sign(rx) if abs(rx) >= abs(ry) else 0
            sy = np.sign(ry) if abs(ry) >= abs(rx) else 0
            x += sx
            y += sy
            rx -= sx
            ry -= sy
            i -= 1
            out[i, 0] = x - 1
            out[i, 1] = y - 1
        v = p
    return out
