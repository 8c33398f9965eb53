"""Moving obstacles: discs and rectangles of cells on waypoint tracks, and random walkers.

*Specs* are frozen values, validated on construction, in cells (:mod:`swarmpath.cells`):

* :class:`DiscMover`: the cells ``(x, y)`` with ``(x - cx)**2 + (y - cy)**2 <= radius**2``
  around its centre cell (the rule of :func:`swarmpath.problem.disc_mask`; radius 0 is one cell);
* :class:`RectMover`: ``width x height`` cells below and right of its top-left cell;
* :class:`RandomWalker`: one cell, which walks at random.

A disc or a rectangle follows its ``waypoints`` (the centre cell, or the top-left cell)
at ``speed`` cells per step (``0 < speed <= 1``: one cell a step is the motion rule),
``loop`` (back to the first waypoint and round again) or ``bounce`` (to the last and
back). Between two waypoints it takes the straight octile line (the diagonal moves
spread evenly, as Bresenham's line); :class:`Movers` checks, once, that the whole
track stays on free cells of the true map without cutting a corner, and names the
mover and the cell otherwise. Arena files declare discs and rectangles in arena units
(:class:`MovingDisc`, :class:`MovingRectangle`, converted with ``in_cells(resolution)``).

*Motion* (:class:`Movers`, the compiled :func:`swarmpath.kernels.movers.step_movers`):
once a step, after the robots moved, every mover takes its next track cell, or a
random walker a legal move drawn uniformly (staying put included), unless that
would cover a cell a robot holds, swap with a robot or cross a robot's diagonal
move (see the kernel's docstring); then it waits. The walkers draw from the movers'
own generator (``seed``: :attr:`swarmpath.problem.Problem.mover_seed`), one number
a walker a step, independent of any planner's, so that every planner meets the
same movers given the same robots.

*In a voxel world* random walkers of one voxel (:class:`VoxelWalkers`, :func:`random_walkers3`)
move among a sensing swarm:
    Random walkers in a voxel world: moving obstacles of one voxel each.

    The voxel form of :class:`swarmpath.world.movers.RandomWalker` (``--movers K`` in a voxel
    world), with the 2D walkers' rule on the move table :data:`swarmpath.cells.MOVES3`: once a
    step, after the robots moved, each walker in index order draws one number from the movers'
    own generator and takes, uniformly, one of its legal moves (staying put included). A move is
    legal when every voxel of its box is inside the volume and free on the true map (no corner
    or edge cut), no robot holds its target after the robots' move, and it meets no robot's move
    of this step (two unit moves meet, swap or cross, exactly when their doubled midpoints
    ``p + q`` coincide). Walkers do not block one another (two may cover one voxel), so they
    never deadlock among themselves. A module of its own: the 2D movers' kernel
    (:mod:`swarmpath.kernels.movers`) moves footprints of cells on tracks and unrolls the 8 moves.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from itertools import pairwise
from typing import ClassVar, Literal

import numpy as np

from ..cells import MOVES3
from ..errors import InputError
from ..kernels import movers as km
from .shapes import Circle, Rectangle

MODES = ("loop", "bounce")
Mode = Literal["loop", "bounce"]
_EPS = 1e-9


def _check_speed(speed) -> float:
    if isinstance(speed, bool) or not isinstance(speed, (int, float, np.integer, np.floating)) or not (
            math.isfinite(speed) and 0 < speed <= 1):
        raise InputError(f"must be in (0, 1] cells per step (one cell a step is the motion rule), got {speed!r}",
                         field="speed")
    return float(speed)


def _check_mode(mode) -> str:
    if mode not in MODES:
        raise InputError(f"must be one of {', '.join(MODES)}, got {mode!r}", field="mode")
    return mode


def _is_int(v) -> bool:
    return isinstance(v, (int, np.integer)) and not isinstance(v, bool)


def _cell(value, where: str) -> tuple[int, int]:
    if not (isinstance(value, (tuple, list, np.ndarray)) and len(value) == 2 and all(_is_int(v) for v in value)):
        raise InputError(f"must be a cell of two integers x, y; got {value!r}", field=where)
    return int(value[0]), int(value[1])


def _cells(waypoints) -> tuple[tuple[int, int], ...]:
    pts = tuple(_cell(p, f"waypoints[{j}]") for j, p in enumerate(waypoints))
    if not pts:
        raise InputError("needs at least one waypoint", field="waypoints")
    return pts


def _points(waypoints) -> tuple[tuple[float, float], ...]:
    out = []
    for j, p in enumerate(waypoints):
        if not (isinstance(p, (tuple, list)) and len(p) == 2 and all(
                isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) for v in p)):
            raise InputError(f"must be a point of two finite numbers x, y; got {p!r}", field=f"waypoints[{j}]")
        out.append((float(p[0]), float(p[1])))
    if not out:
        raise InputError("needs at least one waypoint", field="waypoints")
    return tuple(out)


@dataclass(frozen=True)
class DiscMover:
    """A disc of cells following waypoints.

    Parameters
    ----------
    radius : float
        Cells (>= 0): the disc covers the cells within ``radius`` of its centre cell.
    waypoints : tuple of (int, int)
        The centre cell's waypoints ``(x, y)``; the first is where it starts.
    speed : float
        Cells per step, in (0, 1].
    mode : {"loop", "bounce"}
    """

    radius: float
    waypoints: tuple[tuple[int, int], ...]
    speed: float = 1.0
    mode: Mode = "loop"
    kind: ClassVar[str] = "disc"

    def __post_init__(self) -> None:
        r = self.radius
        if isinstance(r, bool) or not isinstance(r, (int, float, np.integer, np.floating)) or not (
                math.isfinite(r) and r >= 0):
            raise InputError(f"must be a number of cells >= 0, got {r!r}", field="radius")
        object.__setattr__(self, "radius", float(r))
        object.__setattr__(self, "waypoints", _cells(self.waypoints))
        object.__setattr__(self, "speed", _check_speed(self.speed))
        _check_mode(self.mode)

    def offsets(self) -> np.ndarray:
        """int64 ``(c, 2)``: the footprint's cells as offsets ``(dx, dy)`` from the centre cell."""
        r = math.floor(self.radius)
        d = np.arange(-r, r + 1)
        dx, dy = np.meshgrid(d, d)
        keep = dx * dx + dy * dy <= self.radius**2 + _EPS
        return np.stack([dx[keep], dy[keep]], axis=1).astype(np.int64)


@dataclass(frozen=True)
class RectMover:
    """A ``width x height`` rectangle of cells following waypoints.

    Parameters
    ----------
    width, height : int
        Cells (>= 1).
    waypoints : tuple of (int, int)
        The top-left cell's waypoints ``(x, y)``; the first is where it starts.
    speed : float
        Cells per step, in (0, 1].
    mode : {"loop", "bounce"}
    """

    width: int
    height: int
    waypoints: tuple[tuple[int, int], ...]
    speed: float = 1.0
    mode: Mode = "loop"
    kind: ClassVar[str] = "rectangle"

    def __post_init__(self) -> None:
        for name in ("width", "height"):
            v = getattr(self, name)
            if not (_is_int(v) and v >= 1):
                raise InputError(f"must be an integer number of cells >= 1, got {v!r}", field=name)
            object.__setattr__(self, name, int(v))
        object.__setattr__(self, "waypoints", _cells(self.waypoints))
        object.__setattr__(self, "speed", _check_speed(self.speed))
        _check_mode(self.mode)

    def offsets(self) -> np.ndarray:
        """int64 ``(width * height, 2)``: the footprint's cells as offsets from the top-left cell."""
        dx, dy = np.meshgrid(np.arange(self.width), np.arange(self.height))
        return np.stack([dx.ravel(), dy.ravel()], axis=1).astype(np.int64)


@dataclass(frozen=True)
class RandomWalker:
    """A one-cell mover starting at ``cell`` ``(x, y)`` that takes a random legal move (or stays) each step."""

    cell: tuple[int, int]
    kind: ClassVar[str] = "walker"

    def __post_init__(self) -> None:
        object.__setattr__(self, "cell", _cell(self.cell, "cell"))

    @property
    def waypoints(self) -> tuple[tuple[int, int], ...]:
        return (self.cell,)

    def offsets(self) -> np.ndarray:
        return np.zeros((1, 2), dtype=np.int64)


MoverSpec = DiscMover | RectMover | RandomWalker


@dataclass(frozen=True)
class MovingDisc:
    """A moving disc as an arena file declares it, in arena units.

    ``radius`` (>= 0) and ``waypoints`` (the centre's, ``(x, y)``) are in units; ``speed``
    is in cells per step (the motion rule), ``mode`` ``loop`` or ``bounce``. :meth:`in_cells`
    gives the :class:`DiscMover` (radius times the resolution, centred on the cell that
    contains each waypoint).
    """

    radius: float
    waypoints: tuple[tuple[float, float], ...]
    speed: float = 1.0
    mode: Mode = "loop"
    kind: ClassVar[str] = "disc"

    def __post_init__(self) -> None:
        if isinstance(self.radius, bool) or not isinstance(self.radius, (int, float)) or not (
                math.isfinite(self.radius) and self.radius >= 0):
            raise InputError(f"must be a number of units >= 0, got {self.radius!r}", field="radius")
        object.__setattr__(self, "waypoints", _points(self.waypoints))
        object.__setattr__(self, "speed", _check_speed(self.speed))
        _check_mode(self.mode)

    def shape_at(self, point: tuple[float, float]) -> Circle | Rectangle:
        """The disc at a waypoint, in units (for the arena's bounds check; radius 0: a point)."""
        return Circle(point[0], point[1], max(self.radius, _EPS))

    def in_cells(self, resolution: float) -> DiscMover:
        cells = tuple(_unit_cell(p, resolution) for p in self.waypoints)
        return DiscMover(self.radius * resolution, cells, self.speed, self.mode)

    def to_dict(self) -> dict:
        return {"type": "disc", "radius": self.radius, "waypoints": [list(p) for p in self.waypoints],
                "speed": self.speed, "mode": self.mode}


@dataclass(frozen=True)
class MovingRectangle:
    """A moving axis-aligned rectangle as an arena file declares it, in arena units.

    ``width``, ``height`` (> 0) and ``waypoints`` (the top-left corner's) are in units;
    ``speed`` in cells per step. :meth:`in_cells` gives the :class:`RectMover`
    (``round(width * resolution)`` cells wide, at least 1, from the cell that contains
    each corner).
    """

    width: float
    height: float
    waypoints: tuple[tuple[float, float], ...]
    speed: float = 1.0
    mode: Mode = "loop"
    kind: ClassVar[str] = "rectangle"

    def __post_init__(self) -> None:
        for name in ("width", "height"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not (math.isfinite(v) and v > 0):
                raise InputError(f"must be a positive number of units, got {v!r}", field=name)
        object.__setattr__(self, "waypoints", _points(self.waypoints))
        object.__setattr__(self, "speed", _check_speed(self.speed))
        _check_mode(self.mode)

    def shape_at(self, point: tuple[float, float]) -> Circle | Rectangle:
        return Rectangle(point[0], point[1], self.width, self.height)

    def in_cells(self, resolution: float) -> RectMover:
        cells = tuple(_unit_cell(p, resolution) for p in self.waypoints)
        w = max(1, round(self.width * resolution))
        h = max(1, round(self.height * resolution))
        return RectMover(w, h, cells, self.speed, self.mode)

    def to_dict(self) -> dict:
        return {"type": "rectangle", "width": self.width, "height": self.height,
                "waypoints": [list(p) for p in self.waypoints], "speed": self.speed, "mode": self.mode}


ArenaMover = MovingDisc | MovingRectangle
ARENA_MOVERS: dict[str, type] = {"disc": MovingDisc, "rectangle": MovingRectangle}


def _unit_cell(point: tuple[float, float], resolution: float) -> tuple[int, int]:
    """The cell containing a point in units (a point on a cell border goes to the cell right / below)."""
    return math.floor(point[0] * resolution + _EPS), math.floor(point[1] * resolution + _EPS)


def arena_mover_from_dict(d: dict) -> ArenaMover:
    """Inverse of ``to_dict`` of :class:`MovingDisc` and :class:`MovingRectangle`."""
    d = dict(d)
    cls = ARENA_MOVERS.get(d.pop("type", None))
    if cls is None:
        raise InputError(f"unknown mover type; allowed: {', '.join(ARENA_MOVERS)}", field="type")
    d["waypoints"] = tuple(tuple(p) for p in d.get("waypoints", ()))
    return cls(**d)


def random_walkers(k: int, blocked: np.ndarray, avoid, seed: int | np.random.Generator = 0, *,
                   margin: int = 2) -> tuple[RandomWalker, ...]:
    """``k`` random walkers on distinct free cells farther than ``margin`` cells from ``avoid``.

    Parameters
    ----------
    k : int
        How many (>= 0).
    blocked : bool (H, W)
        The true map.
    avoid : int (n, 2)
        Cells ``(x, y)`` to keep away from (the start cells and the goal).
    seed : int or np.random.Generator
        Where the cells are drawn from (every free cell far enough equally likely).
    margin : int
        Chebyshev distance, cells: walkers start more than this from every ``avoid`` cell.

    >>> [w.cell for w in random_walkers(2, np.zeros((6, 6), bool), [(0, 0)], seed=1)]
    [(3, 3), (4, 3)]
    """
    if not (_is_int(k) and k >= 0):
        raise InputError(f"must be an integer >= 0, got {k!r}", field="movers")
    b = np.asarray(blocked, dtype=bool)
    w = b.shape[1]
    near = b.copy()
    for x, y in np.asarray(avoid, dtype=np.int64).reshape(-1, 2).tolist():
        near[max(y - margin, 0):y + margin + 1, max(x - margin, 0):x + margin + 1] = True
    free = np.flatnonzero(~near)
    if k > len(free):
        raise InputError(f"only {len(free)} free cells lie more than {margin} cells from the start and the goal; "
                         f"asked for {k} random walkers", field="movers")
    rng = seed if isinstance(seed, np.random.Generator) else np.random.default_rng(seed)
    picked = np.sort(rng.choice(free, size=int(k), replace=False)) if k else np.zeros(0, dtype=np.int64)
    return tuple(RandomWalker((int(c % w), int(c // w))) for c in picked)


def octile_line(a: tuple[int, int], b: tuple[int, int]) -> np.ndarray:
    """int64 ``(k + 1, 2)``: the cells from ``a`` to ``b`` (both included) of the straight octile
    line, its ``min(|dx|, |dy|)`` diagonal moves spread evenly.

    >>> octile_line((0, 0), (3, 1)).tolist()
    [[0, 0], [1, 0], [2, 0], [3, 1]]
    """
    dx, dy = b[0] - a[0], b[1] - a[1]
    steps = max(abs(dx), abs(dy))
    if steps == 0:
        return np.array([a], dtype=np.int64)
    nd = min(abs(dx), abs(dy))
    t = np.arange(steps)
    diag = (t + 1) * nd // steps > t * nd // steps
    sx, sy = int(np.sign(dx)), int(np.sign(dy))
    mx = np.where(diag | (abs(dx) > abs(dy)), sx, 0)
    my = np.where(diag | (abs(dy) > abs(dx)), sy, 0)
    moves = np.stack([mx, my], axis=1)
    return np.vstack([np.array([a]), np.array(a) + np.cumsum(moves, axis=0)]).astype(np.int64)


def track_of(spec: MoverSpec) -> np.ndarray:
    """int64 ``(L, 2)``: the anchor cells a mover takes in turn (a loop's closing leg included,
    its return to the first cell not repeated; consecutive repeats dropped)."""
    pts = list(spec.waypoints)
    if spec.kind == "walker" or len(pts) == 1:
        return np.array(pts[:1], dtype=np.int64)
    if spec.mode == "loop" and pts[-1] != pts[0]:
        pts.append(pts[0])
    legs = [octile_line(p, q)[1:] for p, q in pairwise(pts)]
    track = np.vstack([np.array(pts[:1], dtype=np.int64), *legs])
    keep = np.ones(len(track), dtype=bool)
    keep[1:] = (np.diff(track, axis=0) != 0).any(axis=1)
    track = track[keep]
    if spec.mode == "loop" and len(track) > 1 and (track[-1] == track[0]).all():
        track = track[:-1]
    return track


def _check_track(i: int, spec: MoverSpec, track: np.ndarray, blocked: np.ndarray) -> None:
    """InputError naming ``movers[i]`` when its footprint leaves the grid, covers a blocked cell
    or cuts a corner anywhere on its track."""
    h, w = blocked.shape
    off = spec.offsets()
    where = f"movers[{i}]"
    cells = track[:, None, :] + off[None, :, :]
    x, y = cells[..., 0], cells[..., 1]
    out = (x < 0) | (x >= w) | (y < 0) | (y >= h)
    if out.any():
        t, k = np.argwhere(out)[0]
        raise InputError(f"covers cell ({x[t, k]}, {y[t, k]}) at track cell ({track[t, 0]}, {track[t, 1]}), outside "
                         f"the {w} x {h} grid", field=where)
    hit = blocked[y, x]
    if hit.any():
        t, k = np.argwhere(hit)[0]
        raise InputError(f"covers blocked cell ({x[t, k]}, {y[t, k]}) at track cell ({track[t, 0]}, {track[t, 1]}); "
                         "the straight lines between waypoints must keep it on free cells", field=where)
    ends = np.vstack([track[1:], track[:1]]) if getattr(spec, "mode", "") == "loop" else track[1:]
    d = ends - track[: len(ends)]
    diag = np.flatnonzero((d[:, 0] != 0) & (d[:, 1] != 0))
    for t in diag.tolist():
        c = track[t] + off
        if blocked[c[:, 1], c[:, 0] + d[t, 0]].any() or blocked[c[:, 1] + d[t, 1], c[:, 0]].any():
            raise InputError(f"cuts a blocked corner moving from track cell ({track[t, 0]}, {track[t, 1]}) to "
                             f"({track[t, 0] + d[t, 0]}, {track[t, 1] + d[t, 1]})", field=where)


class Movers:
    """The moving obstacles of one run, stepped once a step (see the module docstring).

    Parameters
    ----------
    specs : sequence of DiscMover, RectMover, RandomWalker
        The movers, in cells.
    blocked : bool (H, W)
        The true map.
    seed : int
        Seed of the walkers' generator (``np.random.default_rng(seed)``).

    Raises
    ------
    InputError
        Naming ``movers[i]`` when a track leaves the grid or the free cells, or cuts a corner.

    Examples
    --------
    >>> m = Movers([RectMover(2, 1, ((0, 0), (3, 0)), mode="bounce")], np.zeros((3, 5), bool))
    >>> m.step([[3, 1]], [[3, 1]]), m.anchors.tolist()   # the robot stays at (3, 1)
    (1, [[1, 0]])
    >>> m.step([[3, 1]], [[3, 0]]), m.anchors.tolist()   # it holds (3, 0), which the rectangle would cover
    (0, [[1, 0]])
    """

    def __init__(self, specs, blocked: np.ndarray, seed: int = 0):
        self.specs = tuple(specs)
        tb = np.ascontiguousarray(blocked, dtype=bool)
        h, w = self.shape = tb.shape
        for i, s in enumerate(self.specs):
            if not isinstance(s, (DiscMover, RectMover, RandomWalker)):
                raise InputError(f"must be a DiscMover, RectMover or RandomWalker, got {type(s).__name__}",
                                 field=f"movers[{i}]")
        tracks = [track_of(s) for s in self.specs]
        for i, (s, t) in enumerate(zip(self.specs, tracks)):
            _check_track(i, s, t, tb)
        offs = [s.offsets() for s in self.specs]
        k = len(self.specs)
        flags = np.array([(km.WALKER if s.kind == "walker" else 0) | (km.BOUNCE if getattr(s, "mode", "") == "bounce"
                                                                       else 0) for s in self.specs], dtype=np.uint8)
        n = h * w
        self._a = km.MoverArrays(
            np.ascontiguousarray(np.vstack([np.zeros((0, 2), np.int64), *offs]), dtype=np.int64),
            np.cumsum([0] + [len(o) for o in offs]).astype(np.int64),
            np.ascontiguousarray(np.vstack([np.zeros((0, 2), np.int64), *tracks]), dtype=np.int64),
            np.cumsum([0] + [len(t) for t in tracks]).astype(np.int64),
            flags.reshape(k), np.array([getattr(s, "speed", 1.0) for s in self.specs], dtype=np.float64).reshape(k),
            np.zeros(k), np.zeros(k, dtype=np.int64), np.ones(k, dtype=np.int64),
            np.array([t[0] for t in tracks], dtype=np.int64).reshape(k, 2),
            tb.reshape(-1), np.zeros(n, dtype=np.int32), np.zeros(n, dtype=bool),
            np.full(n, -1, dtype=np.int64), np.full(n, -1, dtype=np.int64), np.zeros(n, dtype=np.int64),
            np.array([w, h, 0], dtype=np.int64))
        for i in range(k):
            a = self._a
            km.cover_cells(a.off, a.ostart[i], a.ostart[i + 1], a.anchor[i, 0], a.anchor[i, 1], w, a.cover, a.mask, 1)
        self._walkers = np.flatnonzero(flags & km.WALKER)
        self._u = np.zeros(k)
        self._rng = np.random.default_rng(seed)
        self.steps = 0

    def __len__(self) -> int:
        return len(self.specs)

    @property
    def anchors(self) -> np.ndarray:
        """int64 ``(K, 2)`` (a copy): each mover's anchor cell ``(x, y)`` now (disc: centre; rectangle:
        top-left; walker: its cell): what a trajectory records."""
        return self._a.anchor.copy()

    @property
    def mask(self) -> np.ndarray:
        """bool ``(H, W)`` (read-only view, updated in place): the cells some mover covers now."""
        v = self._a.mask.reshape(self.shape).view()
        v.flags.writeable = False
        return v

    def offsets(self, i: int) -> np.ndarray:
        """int64 ``(c, 2)``: mover ``i``'s footprint, offsets from its anchor."""
        a = self._a
        return a.off[a.ostart[i]:a.ostart[i + 1]].copy()

    def cells(self, i: int | None = None) -> np.ndarray | list[np.ndarray]:
        """The cells ``(c, 2)`` mover ``i`` covers now; all movers' (a list) when ``i`` is None."""
        if i is None:
            return [self.cells(j) for j in range(len(self))]
        return self.offsets(i) + self._a.anchor[i]

    def covered_flat(self) -> np.ndarray:
        """int64 ``(P,)``: every mover's covered cells, flat ``y * W + x`` (a cell covered twice is listed twice)."""
        a = self._a
        sizes = np.diff(a.ostart)
        c = a.off + np.repeat(a.anchor, sizes, axis=0)
        return c[:, 1] * self.shape[1] + c[:, 0]

    def step(self, robots_before: np.ndarray, robots_after: np.ndarray) -> int:
        """Move the movers once, after the robots moved from ``robots_before`` to ``robots_after``
        (int ``(n, 2)`` cells); returns how many moved. Draws one number a walker."""
        before = np.ascontiguousarray(robots_before, dtype=np.int64).reshape(-1, 2)
        after = np.ascontiguousarray(robots_after, dtype=np.int64).reshape(-1, 2)
        if len(self._walkers):
            self._u[self._walkers] = self._rng.random(len(self._walkers))
        self.steps += 1
        return int(km.step_movers(self._a, before, after, self._u))


__all__ = [
    "MODES",
    "ArenaMover",
    "DiscMover",
    "MoverSpec",
    "Movers",
    "MovingDisc",
    "MovingRectangle",
    "RandomWalker",
    "RectMover",
    "arena_mover_from_dict",
    "octile_line",
    "random_walkers",
    "track_of",
]


# --------------------------------------------------------------------------- voxel worlds


_AXES = (MOVES3 != 0).sum(axis=1)


def random_walkers3(k: int, blocked: np.ndarray, avoid, rng: np.random.Generator, *, margin: int = 2) -> np.ndarray:
    """int64 ``(k, 3)``: ``k`` distinct free voxels ``(x, y, z)`` farther than ``margin`` voxels
    (Chebyshev) from every voxel of ``avoid`` ``(n, 3)``, every such voxel equally likely.

    >>> random_walkers3(2, np.zeros((5, 5, 5), bool), [(0, 0, 0)], np.random.default_rng(1)).shape
    (2, 3)
    """
    if isinstance(k, bool) or not isinstance(k, (int, np.integer)) or k < 0:
        raise InputError(f"must be an integer >= 0, got {k!r}", field="movers")
    near = np.asarray(blocked, dtype=bool).copy()
    for x, y, z in np.asarray(avoid, dtype=np.int64).reshape(-1, 3).tolist():
        near[max(z - margin, 0):z + margin + 1, max(y - margin, 0):y + margin + 1, max(x - margin, 0):x + margin + 1] = True
    free = np.argwhere(~near)[:, ::-1]
    if k > len(free):
        raise InputError(f"only {len(free)} free voxels lie more than {margin} voxels from the start and the goal; "
                         f"asked for {k} random walkers", field="movers")
    picked = np.sort(rng.choice(len(free), size=int(k), replace=False)) if k else np.zeros(0, dtype=np.int64)
    return free[picked].astype(np.int64)


class VoxelWalkers:
    """Random walkers on the true map ``blocked`` ``(Z, Y, X)`` from ``cells`` ``(k, 3)``, drawing
    from ``rng`` (the movers' own generator). :attr:`cells` is where they are now."""

    def __init__(self, cells: np.ndarray, blocked: np.ndarray, rng: np.random.Generator):
        self.blocked = np.asarray(blocked, dtype=bool)
        self.cells = np.asarray(cells, dtype=np.int64).reshape(-1, 3).copy()
        self.rng = rng
        zs, ys, xs = self.blocked.shape
        for c in self.cells.tolist():
            if not (0 <= c[0] < xs and 0 <= c[1] < ys and 0 <= c[2] < zs) or self.blocked[c[2], c[1], c[0]]:
                raise InputError(f"a random walker's voxel {tuple(c)} is not a free voxel", field="movers")

    @property
    def mask(self) -> np.ndarray:
        """bool ``(Z, Y, X)``: the voxels a walker covers now."""
        m = np.zeros(self.blocked.shape, dtype=bool)
        m[self.cells[:, 2], self.cells[:, 1], self.cells[:, 0]] = True
        return m

    def _box_free(self, c, d) -> bool:
        zs, ys, xs = self.blocked.shape
        for ez in {0, d[2]}:
            for ey in {0, d[1]}:
                for ex in {0, d[0]}:
                    x, y, z = c[0] + ex, c[1] + ey, c[2] + ez
                    if not (0 <= x < xs and 0 <= y < ys and 0 <= z < zs) or self.blocked[z, y, x]:
                        return False
        return True

    def step(self, robots_before: np.ndarray, robots_after: np.ndarray) -> int:
        """Every walker moves once around the robots' move ``robots_before -> robots_after`` ``(n, 3)``
        (module docstring); returns how many moved."""
        before = np.asarray(robots_before, dtype=np.int64).reshape(-1, 3)
        after = np.asarray(robots_after, dtype=np.int64).reshape(-1, 3)
        held = set(map(tuple, after.tolist()))
        meets = {tuple(m) for m, moved in zip((before + after).tolist(), (before != after).any(axis=1)) if moved}
        moved = 0
        for i in range(len(self.cells)):
            u = float(self.rng.random())
            c = self.cells[i].tolist()
            legal = [0]
            for m in range(1, len(MOVES3)):
                d = MOVES3[m].tolist()
                t = (c[0] + d[0], c[1] + d[1], c[2] + d[2])
                if t in held or (2 * c[0] + d[0], 2 * c[1] + d[1], 2 * c[2] + d[2]) in meets:
                    continue
                if self._box_free(c, d):
                    legal.append(m)
            m = legal[min(int(u * len(legal)), len(legal) - 1)]
            if m:
                self.cells[i] += MOVES3[m]
                moved += 1
        return moved
