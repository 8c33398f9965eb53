"""The motion rules every robot obeys at every step, whatever the planner.

A robot stays or moves to one of its 8 neighbours (26 in a volume); it never enters
a blocked cell or leaves the grid; a diagonal move needs every cell of the box it
spans free (no corner cutting); no two robots share a cell; no two robots swap cells
or cross diagonally (through the same 2 x 2 block; in a volume, two face diagonals of
one square or two space diagonals of one cube) in one step.

:func:`legal_move_bits` precomputes the static part (obstacles and corners) once
per grid; :func:`check_transition` is the reference checker used by the tests
and by ``validate=True`` runs.

With moving obstacles (:mod:`swarmpath.world.movers`) three rules more hold, which
:func:`check_transition_with_movers` checks: no robot ever shares a cell with a
mover, swaps with one (passes through it) or crosses a mover's diagonal move in one
2 x 2 block; and every mover obeys the motion rules of a robot (one move a step,
rigidly, on free cells, no corner cut).
"""

from __future__ import annotations

from fractions import Fraction
from itertools import product

import numpy as np

from ..cells import MOVES3, move_table
from ..kernels.grids import legal_move_bits  # noqa: F401  (the motion rules' static part, any dimension)


def legal_move_bits_reference(blocked: np.ndarray) -> np.ndarray:
    """:func:`~swarmpath.kernels.grids.legal_move_bits` in plain numpy for a grid of any
    dimension, one pass per move and corner of its box (the tests' reference)."""
    blocked = np.asarray(blocked, dtype=bool)
    shape = blocked.shape
    free = np.pad(~blocked, 1)
    bits = np.zeros(shape, dtype=np.uint16 if blocked.ndim == 2 else np.uint32)

    def shifted(offset):  # offset in cell order (dx, dy[, dz])
        return free[tuple(slice(1 + d, n + 1 + d) for d, n in zip(offset[::-1], shape))]

    for m, move in enumerate(move_table(blocked.ndim)[0].tolist()):
        ok = shifted([0] * blocked.ndim).copy()
        for corner in product(*({0, d} for d in move)):
            ok &= shifted(corner)
        bits |= ok.astype(bits.dtype) << bits.dtype.type(m)
    return bits


def check_transition(blocked: np.ndarray, before: np.ndarray, after: np.ndarray) -> list[str]:
    """Every motion rule broken going from positions ``before`` to ``after`` ``(n, 2)``, or
    ``(n, 3)`` in a volume (the box of every move voxel by voxel, every pair of moves by exact
    segment geometry: no swap, and no crossing of two face diagonals of one square or two
    space diagonals of one cube).

    Returns an empty list when the transition is legal. Written for clarity, not speed.
    """
    blocked = np.asarray(blocked, dtype=bool)
    if blocked.ndim == 3:
        return _check_transition3(blocked, before, after)
    h, w = blocked.shape
    b = np.asarray(before, dtype=np.int64)
    a = np.asarray(after, dtype=np.int64)
    problems: list[str] = []
    for i, ((x0, y0), (x1, y1)) in enumerate(zip(b.tolist(), a.tolist())):
        dx, dy = x1 - x0, y1 - y0
        if max(abs(dx), abs(dy)) > 1:
            problems.append(f"robot {i} jumped from ({x0},{y0}) to ({x1},{y1})")
            continue
        if not (0 <= x1 < w and 0 <= y1 < h):
            problems.append(f"robot {i} left the grid at ({x1},{y1})")
            continue
        if blocked[y1, x1]:
            problems.append(f"robot {i} entered blocked cell ({x1},{y1})")
        if dx and dy and (blocked[y0, x1] or blocked[y1, x0]):
            problems.append(f"robot {i} cut a corner from ({x0},{y0}) to ({x1},{y1})")
    cells = [tuple(c) for c in a.tolist()]
    if len(set(cells)) != len(cells):
        seen: dict[tuple, int] = {}
        for i, c in enumerate(cells):
            if c in seen:
                problems.append(f"robots {seen[c]} and {i} share cell {c}")
            seen[c] = i
    moves = {}
    for i, (p, q) in enumerate(zip(map(tuple, b.tolist()), cells)):
        if p != q:
            moves[(p, q)] = i
    for (p, q), i in moves.items():
        if (q, p) in moves:
            problems.append(f"robots {i} and {moves[(q, p)]} swapped {p} and {q}")
        if p[0] != q[0] and p[1] != q[1]:
            # the other diagonal of the same 2x2 block
            c1, c2 = (q[0], p[1]), (p[0], q[1])
            j = moves.get((c1, c2), moves.get((c2, c1)))
            if j is not None and j != i:
                problems.append(f"robots {i} and {j} crossed in the block of {p} and {q}")
    return problems


def count_violations(blocked: np.ndarray, frames: np.ndarray) -> int:
    """The number of motion-rule breaks over consecutive recorded ``frames`` ``(F, n, dims)``: in a
    volume vectorised (for benchmarks over thousands of steps), else by :func:`check_transition`."""
    frames = np.asarray(frames)
    if np.ndim(blocked) == 3:
        return _count_violations3(blocked, frames)
    return sum(len(check_transition(blocked, frames[i], frames[i + 1])) for i in range(len(frames) - 1))


def _mover_cells(movers, dims: int = 2) -> list[np.ndarray]:
    """Movers as a list of int64 ``(c_i, D)`` arrays: a list of arrays, or one ``(K, D)`` array of one-cell movers."""
    if isinstance(movers, np.ndarray) and movers.ndim == 2:
        return [row.reshape(1, dims) for row in movers.astype(np.int64)]
    return [np.asarray(m, dtype=np.int64).reshape(-1, dims) for m in movers]


def check_transition_with_movers(blocked: np.ndarray, before: np.ndarray, after: np.ndarray, movers_before,
                                 movers_after) -> list[str]:
    """Every rule between robots and movers broken going from ``before`` to ``after`` ``(n, D)``.

    Parameters
    ----------
    blocked : bool (H, W) or (Z, Y, X)
        The true map.
    before, after : int (n, D)
        The robots' cells before and after the step.
    movers_before, movers_after : sequence of int (c_i, D), or int (K, D)
        The cells each of ``K`` movers covers before and after the step (a ``(K, D)`` array:
        ``K`` movers of one cell each, as a trajectory's ``movers`` record holds them).

    Returns
    -------
    list of str
        Empty when the step is legal. Reported: a mover that does not move rigidly by one of
        the moves of :func:`~swarmpath.cells.move_table`, leaves the map, covers a blocked cell
        or cuts a corner (a corner of the move's box blocked); a robot in a cell a mover covers
        after the step; a robot that *swaps* with a mover (moves from a cell the mover covers
        after to one it covered before: they pass through each other); a robot's move crossing
        the move of a mover's cell (the two moves' doubled midpoints ``p + q`` coincide: in 2D
        the two diagonals of one 2 x 2 block). The robots' own rules are
        :func:`check_transition`'s. Written for clarity, not speed.

    Examples
    --------
    >>> free = np.zeros((3, 3), bool)
    >>> check_transition_with_movers(free, [[0, 0]], [[1, 0]], [[1, 0]], [[0, 0]])
    ['robot 0 and mover 0 swapped (0, 0) and (1, 0)']
    >>> check_transition_with_movers(free, [[0, 0]], [[1, 1]], [[1, 0]], [[0, 1]])
    ['robot 0 and mover 0 crossed in the block of (0, 0) and (1, 1)']
    """
    blocked = np.asarray(blocked, dtype=bool)
    dims = blocked.ndim
    size = blocked.shape[::-1]
    b = np.asarray(before, dtype=np.int64).reshape(-1, dims)
    a = np.asarray(after, dtype=np.int64).reshape(-1, dims)
    m0, m1 = _mover_cells(movers_before, dims), _mover_cells(movers_after, dims)
    problems: list[str] = []
    if len(m0) != len(m1):
        return [f"{len(m0)} movers before the step, {len(m1)} after"]
    shifts = []
    for i, (c0, c1) in enumerate(zip(m0, m1)):
        d = None
        if len(c0) == len(c1) and len(c0):
            d0 = c1[np.lexsort(c1.T[::-1])][0] - c0[np.lexsort(c0.T[::-1])][0]
            if {tuple(c) for c in (c0 + d0).tolist()} == {tuple(c) for c in c1.tolist()}:
                d = d0
        if d is None or np.abs(d).max() > 1:
            problems.append(f"mover {i} did not move rigidly by one cell")
            shifts.append(None)
            continue
        shifts.append(tuple(int(v) for v in d))
        for p0, p1 in zip(c0.tolist(), (c0 + d).tolist()):
            name = ",".join(map(str, p1))
            if not all(0 <= v < n for v, n in zip(p1, size)):
                problems.append(f"mover {i} left the grid at ({name})")
            elif blocked[tuple(p1[::-1])]:
                problems.append(f"mover {i} entered blocked cell ({name})")
            elif any(blocked[tuple((np.array(p0) + e)[::-1])] for e in product(*((0, v) for v in d.tolist()))):
                problems.append(f"mover {i} cut a corner from ({','.join(map(str, p0))}) to ({name})")
    for r, (p, q) in enumerate(zip(map(tuple, b.tolist()), map(tuple, a.tolist()))):
        mid = tuple(u + v for u, v in zip(p, q))
        for i, (c0, c1) in enumerate(zip(m0, m1)):
            covered0 = {tuple(c) for c in c0.tolist()}
            covered1 = {tuple(c) for c in c1.tolist()}
            if q in covered1:
                problems.append(f"robot {r} and mover {i} share cell {q}")
            elif p != q and p in covered1 and q in covered0:
                problems.append(f"robot {r} and mover {i} swapped {p} and {q}")
            d = shifts[i]
            if d is None or p == q or not any(d):
                continue
            if any(c not in (p, q) and tuple(2 * u + v for u, v in zip(c, d)) == mid for c in covered0):
                problems.append(f"robot {r} and mover {i} crossed in the block of {p} and {q}")
    return problems


# --------------------------------------------------------------------------- volumes

def meet3(p, q, a, b) -> Fraction | None:
    """Whether segments ``p -> q`` and ``a -> b`` (integer points) meet other than where one ends
    and the other begins; exact, in rationals. Returns a witness ``t`` along ``p -> q`` or None."""
    d1 = [Fraction(q[k] - p[k]) for k in range(3)]
    d2 = [Fraction(b[k] - a[k]) for k in range(3)]
    w = [Fraction(a[k] - p[k]) for k in range(3)]

    def cross(u, v):
        return [u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]]

    def dot(u, v):
        return sum(x * y for x, y in zip(u, v))

    n = cross(d1, d2)
    nn = dot(n, n)
    if nn == 0:  # parallel
        if any(cross(w, d1)):
            return None
        dd = dot(d1, d1)
        s0, s1 = dot(w, d1) / dd, (dot(w, d1) + dot(d2, d1)) / dd  # the ends of a -> b along p -> q
        lo, hi = max(min(s0, s1), 0), min(max(s0, s1), 1)
        if lo > hi:
            return None
        if lo == hi and ((lo == 0 and tuple(b) == tuple(p)) or (lo == 1 and tuple(a) == tuple(q))):
            return None  # one enters where the other leaves
        return lo
    if dot(w, n) != 0:
        return None
    t = dot(cross(w, d2), n) / nn
    s = dot(cross(w, d1), n) / nn
    if not (0 <= t <= 1 and 0 <= s <= 1):
        return None
    if (t == 0 and s == 1) or (t == 1 and s == 0):
        return None  # one enters where the other leaves
    return t


def _check_transition3(blocked: np.ndarray, before: np.ndarray, after: np.ndarray) -> list[str]:
    """Every 3D motion rule broken going from ``before`` to ``after`` ``(n, 3)``; empty when legal.

    Written for clarity, not speed: the box of every move voxel by voxel, and every pair
    of moves by exact segment geometry (independent of the engines' midpoint test).
    """
    blocked = np.asarray(blocked, dtype=bool)
    zs, ys, xs = blocked.shape
    b = np.asarray(before, dtype=np.int64).reshape(-1, 3).tolist()
    a = np.asarray(after, dtype=np.int64).reshape(-1, 3).tolist()
    problems: list[str] = []
    for i, (p, q) in enumerate(zip(b, a)):
        d = [q[k] - p[k] for k in range(3)]
        if max(abs(v) for v in d) > 1:
            problems.append(f"robot {i} jumped from {tuple(p)} to {tuple(q)}")
            continue
        if not (0 <= q[0] < xs and 0 <= q[1] < ys and 0 <= q[2] < zs):
            problems.append(f"robot {i} left the volume at {tuple(q)}")
            continue
        for ex in {0, d[0]}:
            for ey in {0, d[1]}:
                for ez in {0, d[2]}:
                    c = (p[0] + ex, p[1] + ey, p[2] + ez)
                    if blocked[c[2], c[1], c[0]]:
                        what = "entered blocked voxel" if c == tuple(q) else "cut past blocked voxel"
                        problems.append(f"robot {i} {what} {c} moving from {tuple(p)} to {tuple(q)}")
    seen: dict[tuple, int] = {}
    for i, c in enumerate(map(tuple, a)):
        if c in seen:
            problems.append(f"robots {seen[c]} and {i} share voxel {c}")
        seen[c] = i
    movers = [i for i in range(len(a)) if a[i] != b[i]]
    for k, i in enumerate(movers):
        for j in movers[k + 1:]:
            if a[i] == a[j]:
                continue  # said above
            if meet3(b[i], a[i], b[j], a[j]) is not None:
                kind = "swapped" if (b[i], a[i]) == (a[j], b[j]) else "crossed"
                problems.append(f"robots {i} and {j} {kind}: {tuple(b[i])}->{tuple(a[i])} meets "
                                f"{tuple(b[j])}->{tuple(a[j])}")
    return problems


def _count_violations3(blocked: np.ndarray, frames: np.ndarray, legal: np.ndarray | None = None) -> int:
    """The number of motion-rule breaks over consecutive ``frames`` ``(F, n, 3)``, vectorised.

    The same rules as :func:`check_transition` in a volume (a test holds them equal): moves of one
    voxel whose box is free (``legal``, :func:`legal_move_bits`), no shared voxel, and
    no two moves with the same doubled midpoint (which is when two unit moves meet).
    For benchmarks over thousands of steps, where the exact checker is too slow.
    """
    f = np.asarray(frames, dtype=np.int64)
    if len(f) < 2:
        return 0
    if legal is None:
        legal = legal_move_bits(blocked)
    zs, ys, xs = np.shape(blocked)
    a, b = f[:-1], f[1:]
    d = b - a
    bad = int(np.count_nonzero(np.abs(d).max(axis=2) > 1))
    inside = ((b >= 0) & (b < np.array([xs, ys, zs]))).all(axis=2) & (np.abs(d).max(axis=2) <= 1)
    code = (d[..., 0] + 1) + 3 * (d[..., 1] + 1) + 9 * (d[..., 2] + 1)  # MOVES3 runs dx fastest
    table = np.full(27, -1, dtype=np.int64)
    for m, (dx, dy, dz) in enumerate(MOVES3.tolist()):
        table[(dx + 1) + 3 * (dy + 1) + 9 * (dz + 1)] = m
    m = table[np.clip(code, 0, 26)]
    bits = legal[a[..., 2].clip(0, zs - 1), a[..., 1].clip(0, ys - 1), a[..., 0].clip(0, xs - 1)].astype(np.int64)
    bad += int(np.count_nonzero(inside & ((bits >> np.maximum(m, 0)) & 1 == 0)))
    bad += int(np.count_nonzero(~inside & (np.abs(d).max(axis=2) <= 1)))
    for k in range(len(a)):
        cells = b[k]
        bad += len(cells) - len(np.unique(cells, axis=0))
        moving = (d[k] != 0).any(axis=1)
        mids = (a[k] + b[k])[moving]
        bad += len(mids) - len(np.unique(mids, axis=0))
    return bad
