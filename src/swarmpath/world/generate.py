"""Hard arenas, generated: obstacle grids that trap a swarm following an obstacle-blind field.

Each generator takes a ``seed`` and a size and returns a :class:`GeneratedArena`:
a boolean obstacle grid ``(H, W)`` (True = blocked, indexed ``[y, x]``) with a
free start cell and a free goal cell ``(x, y)`` connected by a legal
8-connected path (no corner cutting). The same seed always gives the same
arena. The families, registered in :data:`GENERATORS`:

``cavity``
    A U-shaped cavity around the start whose opening faces away from the goal:
    the straight line to the goal runs into the back of the U.
``wall_gap``
    A wall across the whole arena with one gap near one end, far off the
    straight line from the start to the goal.
``rings``
    Concentric rings around the goal, each with one opening, the openings of
    neighbouring rings on opposite sides.
``comb``
    A comb of dead-end pockets opening towards the start, between the start
    and the goal; the only way round is at the far end of the comb.
``rooms``
    A grid of rooms joined by doors (a random spanning tree of doors, plus a
    few extra ones); start and goal in opposite corner rooms.
``maze``
    A perfect maze (random depth-first search) with corridors ``corridor``
    cells wide; start and goal in opposite corners.
``cups``
    U-shaped cups between the start and the goal, every one opening towards
    the start.
``office``
    Rows of rooms with one door each onto corridors that meet a spine corridor
    at one end; start and goal in rooms at the other end.
``spiral``
    A square spiral around the goal; the start outside it.

Walls are one cell thick; a wall of blocked cells touching only diagonally still
blocks, because a diagonal move may not cut a blocked corner.

>>> a = GENERATORS["maze"](seed=3, cells=4)
>>> a.blocked.shape, a.start, a.goal
((13, 13), (1, 1), (11, 11))
>>> 14.0 <= a.optimal < 13 * 13   # finite, at least the octile distance 10 * sqrt 2
True
>>> bool((GENERATORS["maze"](seed=3, cells=4).blocked == a.blocked).all())
True

*Voxel worlds.* :func:`generate_voxels` makes the four families of the 3D benchmarks
(:data:`VOXEL_FAMILIES`) from a side ``n`` and a generator: ``(blocked, start, goal)``, a
bool volume ``(n, n, n)`` indexed ``[z, y, x]`` and two connected free voxels ``(x, y, z)``.
``cup`` is an upturned cup (a cubic shell one voxel thick, one face open) around the
start, opening away from the goal (the 3D form of the 2D trap); ``floors`` horizontal
floors stacked between a start below and a goal above, one hole in each on alternating
sides; ``pillars`` random vertical pillars of random square section; ``blobs`` random
solid spheres.

>>> b, s, g = generate_voxels("floors", 16, np.random.default_rng(0))
>>> b.shape, bool(b[s[2], s[1], s[0]]), bool(b[g[2], g[1], g[0]])
((16, 16, 16), False, False)
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property
from typing import Callable

import numpy as np

from ..errors import InputError
from ..search.geodesic import geodesic_distance


@dataclass(frozen=True, eq=False)
class GeneratedArena:
    """A generated obstacle grid with its start and goal cells.

    Attributes
    ----------
    family : str
        The generator's name in :data:`GENERATORS`.
    name : str
        A label, ``family-<index>`` in a :func:`suite`.
    seed : int
        The seed that reproduces it: ``GENERATORS[family](seed, **size)``.
    blocked : bool array ``(H, W)``
        True on obstacle cells.
    start, goal : tuple of int
        Free cells ``(x, y)``.
    """

    family: str
    name: str
    seed: int
    blocked: np.ndarray
    start: tuple[int, int]
    goal: tuple[int, int]

    @property
    def shape(self) -> tuple[int, int]:
        """``(H, W)`` of the grid."""
        return self.blocked.shape

    @cached_property
    def optimal(self) -> float:
        """Shortest legal path length from start to goal, in cells (the oracle of
        :func:`swarmpath.geodesic.geodesic_distance`)."""
        return float(geodesic_distance(self.blocked, self.goal)[self.start[1], self.start[0]])

    def problem(self, **options):
        """The :class:`~swarmpath.problem.Problem` of this arena; ``options`` go to
        :func:`~swarmpath.problem.problem_from_blocked`."""
        from ..problem import problem_from_blocked

        return problem_from_blocked(self.blocked, self.start, self.goal, source=self.name, **options)

    def to_arena(self):
        """The same grid as an :class:`~swarmpath.arena.Arena` (one raster obstacle,
        one-cell start and goal zones, resolution 1), e.g. to save with
        :func:`~swarmpath.arena_file.save_arena` and replay with ``swarmpath run``."""
        from .arena import Arena
        from .shapes import Raster, Rectangle

        h, w = self.shape
        (sx, sy), (gx, gy) = self.start, self.goal
        return Arena(width=w, height=h, start=Rectangle(sx, sy, 1, 1), goal=Rectangle(gx, gy, 1, 1),
                     obstacles=(Raster.from_mask(self.blocked),), resolution=1.0, min_gap=0.0, name=self.name)


def _rng(seed: int) -> np.random.Generator:
    if not isinstance(seed, (int, np.integer)) or isinstance(seed, bool) or seed < 0:
        raise InputError(f"must be an integer >= 0, got {seed!r}", field="seed")
    return np.random.default_rng(int(seed))


def _check_int(value, name: str, low: int, high: int) -> int:
    if not isinstance(value, (int, np.integer)) or isinstance(value, bool) or not low <= value <= high:
        raise InputError(f"must be an integer {low}..{high}, got {value!r}", field=name)
    return int(value)


def _finish(family: str, seed: int, blocked: np.ndarray, start, goal) -> GeneratedArena:
    start = (int(start[0]), int(start[1]))
    goal = (int(goal[0]), int(goal[1]))
    blocked = np.ascontiguousarray(blocked, dtype=bool)
    blocked[start[1], start[0]] = False
    blocked[goal[1], goal[0]] = False
    blocked.setflags(write=False)
    arena = GeneratedArena(family, f"{family}-{seed}", int(seed), blocked, start, goal)
    if not math.isfinite(arena.optimal):  # pragma: no cover - every generator keeps a way open
        raise AssertionError(f"{family} seed {seed}: the goal is not reachable")
    return arena


def cavity(seed: int = 0, *, size: int = 48) -> GeneratedArena:
    """A U-shaped cavity around the start, its opening facing away from the goal.

    Parameters
    ----------
    seed : int
        Seed of the random depth, width and placement.
    size : int
        Side of the square grid, in cells (24..1024).
    """
    rng = _rng(seed)
    n = _check_int(size, "size", 24, 1024)
    blocked = np.zeros((n, n), dtype=bool)
    depth = int(rng.integers(n // 4, n // 2))  # inside length of the arms, cells
    half = int(rng.integers(max(3, n // 8), max(4, n // 4)))  # half the inside height
    back = int(rng.integers(n // 2, n - n // 5))  # column of the back wall
    yc = int(rng.integers(half + 3, n - half - 3))
    blocked[yc - half - 1 : yc + half + 2, back] = True
    blocked[yc - half - 1, back - depth : back + 1] = True
    blocked[yc + half + 1, back - depth : back + 1] = True
    start = (back - 2, yc + int(rng.integers(-(half // 2), half // 2 + 1)))
    goal = (int(rng.integers(back + 3, n - 1)), yc + int(rng.integers(-(half // 2), half // 2 + 1)))
    return _finish("cavity", seed, blocked, start, goal)


def wall_gap(seed: int = 0, *, size: int = 48) -> GeneratedArena:
    """A wall across the arena with a single gap near one end.

    Parameters
    ----------
    seed : int
        Seed of the wall column, the gap end and the start and goal rows.
    size : int
        Side of the square grid, in cells (16..1024).
    """
    rng = _rng(seed)
    n = _check_int(size, "size", 16, 1024)
    blocked = np.zeros((n, n), dtype=bool)
    col = int(rng.integers(n // 3, 2 * n // 3 + 1))
    gap = int(rng.integers(2, 4))  # gap width, cells
    offset = int(rng.integers(1, 3))  # distance of the gap from the border
    blocked[:, col] = True
    if rng.random() < 0.5:
        blocked[offset : offset + gap, col] = False
    else:
        blocked[n - offset - gap : n - offset, col] = False
    rows = rng.integers(n // 3, 2 * n // 3 + 1, size=2)
    start = (int(rng.integers(1, col - 2)), int(rows[0]))
    goal = (int(rng.integers(col + 2, n - 1)), int(rows[1]))
    return _finish("wall_gap", seed, blocked, start, goal)


def rings(seed: int = 0, *, size: int = 49, count: int | None = None) -> GeneratedArena:
    """Concentric rings around the goal with openings on alternating sides.

    Parameters
    ----------
    seed : int
        Seed of the angle of the first opening and the start corner.
    size : int
        Side of the square grid, in cells (21..1024).
    count : int, optional
        Number of rings (default as many as fit at a spacing of 5 cells).
    """
    rng = _rng(seed)
    n = _check_int(size, "size", 21, 1024)
    spacing = 5
    most = (n // 2 - 3) // spacing
    k = most if count is None else _check_int(count, "count", 1, most)
    c = n // 2
    ys, xs = np.mgrid[0:n, 0:n]
    d = np.hypot(xs - c, ys - c)
    ang = np.arctan2(ys - c, xs - c)
    blocked = np.zeros((n, n), dtype=bool)
    theta = float(rng.uniform(-math.pi, math.pi))
    for i in range(1, k + 1):
        r = i * spacing
        band = (d >= r - 0.5) & (d < r + 0.5)
        diff = np.abs((ang - theta + math.pi) % (2 * math.pi) - math.pi)
        opening = diff * r < 1.6  # about three cells wide
        blocked |= band & ~opening
        theta += math.pi
    corner = int(rng.integers(4))
    start = ((1, 1), (n - 2, 1), (n - 2, n - 2), (1, n - 2))[corner]
    return _finish("rings", seed, blocked, start, (c, c))


def comb(seed: int = 0, *, width: int = 60, height: int = 40) -> GeneratedArena:
    """A comb of dead-end pockets between the start and the goal.

    The back of the comb is a horizontal wall with one gap at its far end;
    teeth rise from it towards the start, so every pocket between two teeth is a
    dead end that points at the goal.

    Parameters
    ----------
    seed : int
        Seed of the tooth spacing, the comb's height and the start and goal cells.
    width, height : int
        Size of the grid, in cells (24..1024 and 20..1024).
    """
    rng = _rng(seed)
    w = _check_int(width, "width", 24, 1024)
    h = _check_int(height, "height", 20, 1024)
    blocked = np.zeros((h, w), dtype=bool)
    back = int(rng.integers(h // 2, 2 * h // 3 + 1))  # row of the back wall
    top = int(rng.integers(5, max(6, back // 2)))  # row where the teeth end
    pitch = int(rng.integers(3, 6))  # columns between teeth
    gap = 3
    last = w - gap - 2  # column of the last tooth, which closes the last pocket
    blocked[back, : last + 1] = True
    for x in [*range(0, last - 1, pitch), last]:  # no two teeth side by side
        blocked[top : back + 1, x] = True
    start = (int(rng.integers(1, w // 4)), int(rng.integers(0, top - 1)))
    goal = (int(rng.integers(1, w // 3)), int(rng.integers(back + 2, h)))
    return _finish("comb", seed, blocked, start, goal)


def _spanning_doors(rng: np.random.Generator, rows: int, cols: int, extra: float) -> set[tuple]:
    """Edges ``((r, c), (r2, c2))`` between grid cells: a random spanning tree (randomised
    Kruskal) plus each other edge with probability ``extra``."""
    edges = [((r, c), (r, c + 1)) for r in range(rows) for c in range(cols - 1)]
    edges += [((r, c), (r + 1, c)) for r in range(rows - 1) for c in range(cols)]
    order = rng.permutation(len(edges))
    parent = {(r, c): (r, c) for r in range(rows) for c in range(cols)}

    def root(a):
        while parent[a] != a:
            parent[a] = parent[parent[a]]
            a = parent[a]
        return a

    doors = set()
    for i in order:
        a, b = edges[i]
        ra, rb = root(a), root(b)
        if ra != rb:
            parent[ra] = rb
            doors.add(edges[i])
        elif rng.random() < extra:
            doors.add(edges[i])
    return doors


def rooms(seed: int = 0, *, rooms_x: int = 5, rooms_y: int = 4, room: int = 9,
          far_doors: bool = False) -> GeneratedArena:
    """A grid of rooms joined by doors two cells wide.

    Parameters
    ----------
    seed : int
        Seed of the doors and of the start and goal cells.
    rooms_x, rooms_y : int
        Rooms per row and per column (2..64).
    room : int
        Inside side of a room, in cells (4..64); walls are one cell thick.
    far_doors : bool
        Every door at one end of its wall, next to a corner (else anywhere along it).
    """
    rng = _rng(seed)
    cx = _check_int(rooms_x, "rooms_x", 2, 64)
    cy = _check_int(rooms_y, "rooms_y", 2, 64)
    s = _check_int(room, "room", 4, 64)
    p = s + 1
    # room (r, c) covers rows r*p .. r*p+s-1 and columns c*p .. c*p+s-1; the walls
    # between rooms are the rows and columns s, s+p, ...; the grid border is a wall already
    h, w = cy * p - 1, cx * p - 1
    blocked = np.zeros((h, w), dtype=bool)
    blocked[s::p, :] = True
    blocked[:, s::p] = True
    for (r, c), (r2, c2) in sorted(_spanning_doors(rng, cy, cx, extra=0.15)):
        at = (s - 2) * int(rng.integers(0, 2)) if far_doors else int(rng.integers(0, s - 1))  # door: at, at + 1
        if r2 == r:  # door in the wall column between (r, c) and (r, c + 1)
            blocked[r * p + at : r * p + at + 2, c * p + s] = False
        else:
            blocked[r * p + s, c * p + at : c * p + at + 2] = False
    start = (int(rng.integers(0, s)), int(rng.integers(0, s)))
    goal = ((cx - 1) * p + int(rng.integers(0, s)), (cy - 1) * p + int(rng.integers(0, s)))
    return _finish("rooms", seed, blocked, start, goal)


def maze(seed: int = 0, *, cells: int = 8, corridor: int = 2, branching: bool = False) -> GeneratedArena:
    """A perfect maze: every two corridor cells are joined by exactly one way.

    Parameters
    ----------
    seed : int
        Seed of the random depth-first search.
    cells : int
        Maze cells per side (2..256).
    corridor : int
        Corridor width in grid cells (1..16); walls are one cell thick, so the
        grid side is ``cells * (corridor + 1) + 1``.
    branching : bool
        Carve a random spanning tree (randomised Kruskal: many short dead ends off
        every corridor) instead of a depth-first search (long winding corridors).
    """
    rng = _rng(seed)
    m = _check_int(cells, "cells", 2, 256)
    c = _check_int(corridor, "corridor", 1, 16)
    p = c + 1
    n = m * p + 1
    blocked = np.ones((n, n), dtype=bool)
    for r in range(m):
        for q in range(m):
            blocked[r * p + 1 : r * p + 1 + c, q * p + 1 : q * p + 1 + c] = False
    if branching:
        for (r, q), (r2, q2) in sorted(_spanning_doors(rng, m, m, extra=0.0)):
            if r2 == r:
                blocked[r * p + 1 : r * p + 1 + c, q2 * p] = False
            else:
                blocked[r2 * p, q * p + 1 : q * p + 1 + c] = False
        return _finish("maze", seed, blocked, (1, 1), (n - 2, n - 2))
    seen = np.zeros((m, m), dtype=bool)
    stack = [(0, 0)]
    seen[0, 0] = True
    steps = ((0, 1), (1, 0), (0, -1), (-1, 0))
    while stack:
        r, q = stack[-1]
        nxt = [(r + dr, q + dq) for dr, dq in steps
               if 0 <= r + dr < m and 0 <= q + dq < m and not seen[r + dr, q + dq]]
        if not nxt:
            stack.pop()
            continue
        r2, q2 = nxt[int(rng.integers(len(nxt)))]
        if r2 == r:  # knock down the vertical wall between them
            x = max(q, q2) * p
            blocked[r * p + 1 : r * p + 1 + c, x] = False
        else:
            y = max(r, r2) * p
            blocked[y, q * p + 1 : q * p + 1 + c] = False
        seen[r2, q2] = True
        stack.append((r2, q2))
    return _finish("maze", seed, blocked, (1, 1), (n - 2, n - 2))


def cups(seed: int = 0, *, width: int = 80, height: int = 60, count: int | None = None) -> GeneratedArena:
    """Cup traps: U-shaped cups between the start and the goal, each opening towards the start.

    The start is near the left border, the goal near the right; the cups stand in
    the columns between them, their backs towards the goal, so the straight way
    to the goal runs into the back of a cup and out again.

    Parameters
    ----------
    seed : int
        Seed of the cups' sizes and places and of the start and goal rows.
    width, height : int
        Size of the grid, in cells (40..1024 and 30..1024).
    count : int, optional
        Cups to place (default about one per 300 cells of the middle band).
    """
    rng = _rng(seed)
    w = _check_int(width, "width", 40, 1024)
    h = _check_int(height, "height", 30, 1024)
    blocked = np.zeros((h, w), dtype=bool)
    lo, hi = w // 6, w - w // 6  # the band the cups stand in
    k = max(2, (hi - lo) * h // 300) if count is None else _check_int(count, "count", 1, 4096)
    taken = np.zeros((h, w), dtype=bool)
    for _ in range(k * 8):
        if k == 0:
            break
        depth = int(rng.integers(4, max(5, min(h // 3, (hi - lo) // 2))))  # inside length of the arms
        half = int(rng.integers(2, max(3, h // 8)))  # half the inside height
        back = int(rng.integers(lo + depth + 1, hi))
        yc = int(rng.integers(half + 2, h - half - 2))
        y0, y1, x0 = yc - half - 1, yc + half + 1, back - depth
        if taken[max(y0 - 2, 0):y1 + 3, max(x0 - 2, 0):back + 3].any():
            continue
        blocked[y0:y1 + 1, back] = True
        blocked[y0, x0:back + 1] = True
        blocked[y1, x0:back + 1] = True
        taken[y0:y1 + 1, x0:back + 1] = True
        k -= 1
    start = (int(rng.integers(1, max(2, lo - 2))), int(rng.integers(1, h - 1)))
    goal = (int(rng.integers(min(hi + 2, w - 2), w - 1)), int(rng.integers(1, h - 1)))
    return _finish("cups", seed, blocked, start, goal)


def office(seed: int = 0, *, rooms: int = 6, room: int = 7, floors: int = 2) -> GeneratedArena:
    """An office floor: rows of rooms, each with one door onto a corridor.

    Every corridor (3 cells wide) runs the floor's length with a row of rooms on
    each side; the corridors meet a spine corridor at one end. The start is in a
    room of the first row at the end away from the spine, the goal in a room of
    the last row at the same end, so the straight way down crosses rooms whose
    only door is on the far side.

    Parameters
    ----------
    seed : int
        Seed of the doors, the spine's end and the start and goal cells.
    rooms : int
        Rooms along a corridor (3..128).
    room : int
        Inside side of a room, in cells (3..64); walls are one cell thick.
    floors : int
        Corridors (2..32).
    """
    rng = _rng(seed)
    m = _check_int(rooms, "rooms", 3, 128)
    s = _check_int(room, "room", 3, 64)
    f = _check_int(floors, "floors", 2, 32)
    corridor = spine = 3
    band = 2 * s + corridor + 3  # wall, room row, wall, corridor, wall, room row
    h, w = f * band + 1, m * (s + 1) + spine + 2
    blocked = np.ones((h, w), dtype=bool)
    rx = [1 + j * (s + 1) for j in range(m)]  # first inside column of every room
    blocked[1:h - 1, w - 1 - spine:w - 1] = False  # the spine (at the right; mirrored below)
    start = goal = None
    for k in range(f):
        a = k * band + 1  # first row of the rooms above the corridor
        cy = a + s + 1  # first corridor row
        b = cy + corridor + 1  # first row of the rooms below it
        blocked[cy:cy + corridor, 1:w - 1] = False
        for x in rx:
            blocked[a:a + s, x:x + s] = False
            blocked[b:b + s, x:x + s] = False
            da, db = (x + int(v) for v in rng.integers(0, s - 1, size=2))
            blocked[a + s, da:da + 2] = False
            blocked[b - 1, db:db + 2] = False
        if k == 0:
            start = (rx[0] + int(rng.integers(0, s)), a + int(rng.integers(0, s)))
        if k == f - 1:
            goal = (rx[0] + int(rng.integers(0, s)), b + int(rng.integers(0, s)))
    if rng.random() < 0.5:  # the spine at the left end
        blocked = blocked[:, ::-1].copy()
        start, goal = (w - 1 - start[0], start[1]), (w - 1 - goal[0], goal[1])
    return _finish("office", seed, blocked, start, goal)


def spiral(seed: int = 0, *, size: int = 61, corridor: int = 3, pockets: int = 0) -> GeneratedArena:
    """A square spiral wall, the goal at its centre, the start outside it.

    The corridor winds from one opening on the outermost turn to the centre; the
    start is outside the spiral at a random place, so a robot first has to find
    the opening, then follow every turn. With ``pockets``, teeth stand out of
    every turn of the wall into the corridor beyond it: dead-end pockets along the
    corridor's inner side, each pointing at the centre.

    Parameters
    ----------
    seed : int
        Seed of the spiral's rotation and mirror, the teeth's spacing and the start cell.
    size : int
        Side of the square grid, in cells (21..1024).
    corridor : int
        Corridor width between two turns (beyond the teeth), in cells (1..16).
    pockets : int
        Depth of the pockets, in cells (0: none; 0..32).
    """
    rng = _rng(seed)
    n = _check_int(size, "size", 21, 1024)
    c = _check_int(corridor, "corridor", 1, 16)
    depth = _check_int(pockets, "pockets", 0, 32)
    pitch = int(rng.integers(3, 6))  # cells between two teeth
    p = c + 1 + depth
    blocked = np.zeros((n, n), dtype=bool)
    margin = c + 2  # free ring between the spiral and the border
    cx = cy = n // 2
    x, y = cx, cy
    dirs = ((1, 0), (0, 1), (-1, 0), (0, -1))
    length, d = p, 0
    lo, hi = margin, n - 1 - margin
    done = False
    segments = []
    while not done:
        for _ in range(2):
            dx, dy = dirs[d % 4]
            cells = []
            for _ in range(length):
                nx, ny = x + dx, y + dy
                if not (lo <= nx <= hi and lo <= ny <= hi):
                    done = True
                    break
                x, y = nx, ny
                blocked[y, x] = True
                cells.append((x, y))
            segments.append(((dx, dy), cells))
            d += 1
            if done:
                break
        length += p
    for (dx, dy), cells in segments[:-1] if depth else ():
        ox, oy = dy, -dx  # the spiral turns right: away from the centre is the left of the way along it
        for x, y in cells[depth + 2:len(cells) - depth - 2:pitch]:
            for k in range(1, depth + 1):
                blocked[y + k * oy, x + k * ox] = True
    blocked[cy, cx] = False
    # the goal: the centre, a cell inside the innermost turn
    k = int(rng.integers(4))
    blocked = np.rot90(blocked, k).copy()
    if rng.random() < 0.5:
        blocked = blocked[:, ::-1].copy()
    free = np.flatnonzero(~blocked[cy - 1:cy + 2, cx - 1:cx + 2].reshape(-1))
    g = int(free[0])
    goal = (cx - 1 + g % 3, cy - 1 + g // 3)
    side = int(rng.integers(4))
    t = int(rng.integers(1, n - 1))
    start = ((t, 1), (n - 2, t), (t, n - 2), (1, t))[side]
    return _finish("spiral", seed, blocked, start, goal)


#: family name -> generator ``(seed, **size) -> GeneratedArena``
GENERATORS: dict[str, Callable[..., GeneratedArena]] = {
    "cavity": cavity,
    "wall_gap": wall_gap,
    "rings": rings,
    "comb": comb,
    "rooms": rooms,
    "maze": maze,
    "cups": cups,
    "office": office,
    "spiral": spiral,
}


def suite(instances: int = 4, seed: int = 0, *, families: tuple[str, ...] | None = None,
          sizes: dict[str, dict] | None = None) -> list[GeneratedArena]:
    """``instances`` arenas of every family, named ``family-00``, ``family-01``, ...

    Instance ``k`` of a family uses seed ``seed * 1000 + k`` (so every instance
    can be rebuilt alone from its ``seed`` attribute).

    Parameters
    ----------
    instances : int
        Arenas per family (1..1000).
    seed : int
        Base seed (>= 0).
    families : tuple of str, optional
        Which families (default all of :data:`GENERATORS`).
    sizes : dict, optional
        ``family -> keyword arguments`` of its generator (e.g. ``{"maze": {"cells": 4}}``).
    """
    n = _check_int(instances, "instances", 1, 1000)
    _rng(seed)
    families = tuple(GENERATORS) if families is None else tuple(families)
    for f in families:
        if f not in GENERATORS:
            raise InputError(f"unknown arena family {f!r}; allowed: {', '.join(GENERATORS)}", field="families")
    sizes = sizes or {}
    out = []
    for f in families:
        for k in range(n):
            a = GENERATORS[f](seed * 1000 + k, **sizes.get(f, {}))
            out.append(GeneratedArena(a.family, f"{f}-{k:02d}", a.seed, a.blocked, a.start, a.goal))
    return out


# --------------------------------------------------------------------------- voxel worlds

#: The families, in the order the benchmarks list them.
VOXEL_FAMILIES = ("cup", "floors", "pillars", "blobs")


def _clear(b: np.ndarray, cell, r: int = 1) -> None:
    x, y, z = cell
    b[max(z - r, 0):z + r + 1, max(y - r, 0):y + r + 1, max(x - r, 0):x + r + 1] = False


def cup(n: int, rng: np.random.Generator):
    """An upturned cup around the start, open on the side away from the goal (module notes)."""
    b = np.zeros((n, n, n), dtype=bool)
    r = max(2, n // 6 + int(rng.integers(0, max(n // 12, 1) + 1)))
    c = int(rng.integers(r + 2, n // 2))
    sx = sy = sz = c
    start = (sx, sy, sz)
    goal = (n - 1 - int(rng.integers(1, max(n // 8, 2))), n - 1 - int(rng.integers(1, max(n // 8, 2))),
            n - 1 - int(rng.integers(1, max(n // 8, 2))))
    lo, hi = c - r, c + r
    b[lo:hi + 1, lo:hi + 1, lo:hi + 1] = True
    b[lo + 1:hi, lo + 1:hi, lo + 1:hi] = False
    axis = int(rng.integers(0, 3))  # open the face on the low side of one axis: away from the goal
    sl = [slice(lo + 1, hi), slice(lo + 1, hi), slice(lo + 1, hi)]
    sl[2 - axis] = slice(lo, lo + 1)
    b[tuple(sl)] = False
    return b, start, goal


def floors(n: int, rng: np.random.Generator):
    """Floors stacked in ``z``, each with one hole, the holes on alternating sides in ``x``."""
    b = np.zeros((n, n, n), dtype=bool)
    gap = max(3, n // 5)
    hole = max(2, n // 8)
    side = int(rng.integers(0, 2))
    for k, z in enumerate(range(gap, n - 2, gap)):
        b[z] = True
        y0 = int(rng.integers(0, n - hole + 1))
        x0 = 0 if (k + side) % 2 == 0 else n - hole
        b[z, y0:y0 + hole, x0:x0 + hole] = False
    start = (n // 2, n // 2, 0)
    goal = (n // 2, n // 2, n - 1)
    if b[n - 1].any():
        b[n - 1] = False
    return b, start, goal


def pillars(n: int, rng: np.random.Generator, density: float = 0.15):
    """Vertical pillars of random square section 1..n/8 until ``density`` of the columns is covered."""
    b = np.zeros((n, n, n), dtype=bool)
    cover = np.zeros((n, n), dtype=bool)
    while cover.mean() < density:
        w = int(rng.integers(1, max(n // 8, 1) + 1))
        x, y = (int(v) for v in rng.integers(0, n - w + 1, size=2))
        cover[y:y + w, x:x + w] = True
    b[:] = cover[None]
    start, goal = (1, 1, int(rng.integers(0, n))), (n - 2, n - 2, int(rng.integers(0, n)))
    _clear(b, start)
    _clear(b, goal)
    return b, start, goal


def blobs(n: int, rng: np.random.Generator, density: float = 0.2):
    """Solid spheres of radius 1..n/6 at random centres until ``density`` of the volume is blocked."""
    b = np.zeros((n, n, n), dtype=bool)
    z, y, x = np.ogrid[:n, :n, :n]
    while b.mean() < density:
        r = float(rng.uniform(1, max(n / 6, 1.5)))
        cx, cy, cz = (float(v) for v in rng.uniform(0, n, size=3))
        b |= (x - cx) ** 2 + (y - cy) ** 2 + (z - cz) ** 2 <= r * r
    start, goal = (1, 1, 1), (n - 2, n - 2, n - 2)
    _clear(b, start)
    _clear(b, goal)
    return b, start, goal


_MAKERS = {"cup": cup, "floors": floors, "pillars": pillars, "blobs": blobs}


def generate_voxels(family: str, n: int, rng: np.random.Generator):
    """``(blocked, start, goal)`` of ``family`` with side ``n`` (>= 12), connected start and goal.

    A draw whose start and goal are not connected (rare: blobs) is redrawn from the same stream.
    """
    from scipy import ndimage

    if family not in _MAKERS:
        raise InputError(f"unknown voxel family {family!r}; allowed: {', '.join(VOXEL_FAMILIES)}", field="family")
    if not (isinstance(n, int) and 12 <= n <= 512):
        raise InputError(f"must be an integer 12..512, got {n!r}", field="size")
    for _ in range(100):
        b, s, g = _MAKERS[family](n, rng)
        labels, _ = ndimage.label(~b)
        if labels[s[2], s[1], s[0]] and labels[s[2], s[1], s[0]] == labels[g[2], g[1], g[0]]:
            return b, tuple(int(v) for v in s), tuple(int(v) for v in g)
    raise RuntimeError(f"no connected {family} world in 100 draws")  # pragma: no cover
