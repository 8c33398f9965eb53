"""Moving obstacles: discs (balls) and rectangles (boxes) of cells on waypoint tracks, and random walkers.

*Specs* are frozen values, validated on construction, in cells (:mod:`swarmpath.cells`), on a
grid (cells ``(x, y)``) or in a volume (voxels ``(x, y, z)``: the waypoints' length says which):

* :class:`DiscMover`: the cells ``c`` with ``|c - centre|**2 <= radius**2`` around its centre
  cell (the rule of :func:`swarmpath.problem.disc_mask`; radius 0 is one cell); in a volume a ball;
* :class:`RectMover`: ``width x height`` cells (``x depth`` voxels) from its lowest corner cell;
* :class:`RandomWalker`: one cell, which walks at random.

A disc or a rectangle follows its ``waypoints`` (the centre cell, or the corner cell)
at ``speed`` cells per step (``0 < speed <= 1``: one cell a step is the motion rule),
``loop`` (back to the first waypoint and round again) or ``bounce`` (to the last and
back). Between two waypoints it takes the straight line of moves of
:func:`~swarmpath.cells.move_table` (each axis's steps spread evenly, as Bresenham's line);
:class:`Movers` checks, once, that the whole track stays on free cells of the true map
without cutting a corner or an edge, and names the mover and the cell otherwise. Arena
files declare discs and rectangles (in 3D arenas spheres and boxes) in arena units
(:class:`MovingDisc`, :class:`MovingRectangle`, converted with ``in_cells(resolution)``).

*Motion* (:class:`Movers`, the compiled :func:`swarmpath.kernels.movers.step_movers`):
once a step, after the robots moved, every mover takes its next track cell, or a
random walker a legal move drawn uniformly (staying put included), unless that
would cover a cell a robot holds, swap with a robot or cross a robot's move (see
the kernel's docstring); then it waits. The walkers draw from the movers' own
generator (``seed``: :attr:`swarmpath.problem.Problem.mover_seed`), one number a
walker a step, independent of any planner's, so that every planner meets the same
movers given the same robots. One implementation serves grids and volumes.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from itertools import pairwise, product
from typing import ClassVar, Literal

import numpy as np

from ..cells import move_table
from ..errors import InputError
from ..kernels import movers as km
from .shapes import Box, Circle, Rectangle, Sphere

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


def _cell(value, where: str) -> tuple[int, ...]:
    if not (isinstance(value, (tuple, list, np.ndarray)) and len(value) in (2, 3) and all(_is_int(v) for v in value)):
        raise InputError(f"must be a cell of two integers x, y (three, x, y, z, in a volume); got {value!r}",
                         field=where)
    return tuple(int(v) for v in value)


def _same_dims(pts: list, what: str) -> tuple:
    if not pts:
        raise InputError("needs at least one waypoint", field="waypoints")
    for j, p in enumerate(pts):
        if len(p) != len(pts[0]):
            raise InputError(f"has {len(p)} coordinates, waypoints[0] has {len(pts[0])}; every {what} needs as many",
                             field=f"waypoints[{j}]")
    return tuple(pts)


def _cells(waypoints) -> tuple[tuple[int, ...], ...]:
    return _same_dims([_cell(p, f"waypoints[{j}]") for j, p in enumerate(waypoints)], "waypoint")


def _points(waypoints) -> tuple[tuple[float, ...], ...]:
    out = []
    for j, p in enumerate(waypoints):
        if not (isinstance(p, (tuple, list)) and len(p) in (2, 3) and all(
                isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) for v in p)):
            raise InputError(f"must be a point of two finite numbers x, y (three, x, y, z, in a 3D arena); got {p!r}",
                             field=f"waypoints[{j}]")
        out.append(tuple(float(v) for v in p))
    return _same_dims(out, "waypoint")


def _footprint(sizes) -> np.ndarray:
    """int64 ``(prod(sizes), D)``: the cells ``0 <= c < sizes`` (``(W, H[, Z])``), ``x`` fastest."""
    grids = np.meshgrid(*(np.arange(v) for v in sizes[::-1]), indexing="ij")
    return np.stack([g.ravel() for g in grids[::-1]], axis=1).astype(np.int64)


@dataclass(frozen=True)
class DiscMover:
    """A disc (in a volume, a ball) of cells following waypoints.

    Parameters
    ----------
    radius : float
        Cells (>= 0): the disc covers the cells within ``radius`` of its centre cell.
    waypoints : tuple of (int, int) or (int, int, int)
        The centre cell's waypoints; the first is where it starts.
    speed : float
        Cells per step, in (0, 1].
    mode : {"loop", "bounce"}
    """

    radius: float
    waypoints: tuple[tuple[int, ...], ...]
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

    @property
    def dims(self) -> int:
        return len(self.waypoints[0])

    def offsets(self) -> np.ndarray:
        """int64 ``(c, D)``: the footprint's cells as offsets from the centre cell."""
        r = math.floor(self.radius)
        c = _footprint((2 * r + 1,) * self.dims) - r
        return c[(c * c).sum(axis=1) <= self.radius**2 + _EPS]


@dataclass(frozen=True)
class RectMover:
    """A ``width x height`` rectangle of cells (``x depth``: a box of voxels) following waypoints.

    Parameters
    ----------
    width, height : int
        Cells (>= 1).
    waypoints : tuple of (int, int) or (int, int, int)
        The lowest corner cell's waypoints (the top-left cell's on a grid); the first is where it starts.
    speed : float
        Cells per step, in (0, 1].
    mode : {"loop", "bounce"}
    depth : int or None
        Voxels (>= 1) along z: a box in a volume, whose waypoints are voxels; None on a grid.
    """

    width: int
    height: int
    waypoints: tuple[tuple[int, ...], ...]
    speed: float = 1.0
    mode: Mode = "loop"
    depth: int | None = None
    kind: ClassVar[str] = "rectangle"

    def __post_init__(self) -> None:
        for name in ("width", "height", "depth"):
            v = getattr(self, name)
            if name == "depth" and v is None:
                continue
            if not (_is_int(v) and v >= 1):
                raise InputError(f"must be an integer number of cells >= 1, got {v!r}", field=name)
            object.__setattr__(self, name, int(v))
        object.__setattr__(self, "waypoints", _cells(self.waypoints))
        if self.dims != (2 if self.depth is None else 3):
            raise InputError(f"a rectangle's waypoints have 2 coordinates, a box's (with a depth) 3; got "
                             f"{self.dims}", field="waypoints[0]")
        object.__setattr__(self, "speed", _check_speed(self.speed))
        _check_mode(self.mode)

    @property
    def dims(self) -> int:
        return len(self.waypoints[0])

    def offsets(self) -> np.ndarray:
        """int64 ``(width * height [* depth], D)``: the footprint's cells as offsets from the corner cell."""
        return _footprint((self.width, self.height) if self.depth is None else (self.width, self.height, self.depth))


@dataclass(frozen=True)
class RandomWalker:
    """A one-cell mover starting at ``cell`` ``(x, y)`` or ``(x, y, z)`` that takes a random legal
    move (or stays) each step."""

    cell: tuple[int, ...]
    kind: ClassVar[str] = "walker"

    def __post_init__(self) -> None:
        object.__setattr__(self, "cell", _cell(self.cell, "cell"))

    @property
    def waypoints(self) -> tuple[tuple[int, ...], ...]:
        return (self.cell,)

    @property
    def dims(self) -> int:
        return len(self.cell)

    def offsets(self) -> np.ndarray:
        return np.zeros((1, self.dims), dtype=np.int64)


MoverSpec = DiscMover | RectMover | RandomWalker


@dataclass(frozen=True)
class MovingDisc:
    """A moving disc (in a 3D arena: a sphere) as an arena file declares it, in arena units.

    ``radius`` (>= 0) and ``waypoints`` (the centre's, ``(x, y)`` or ``(x, y, z)``) are in units;
    ``speed`` is in cells per step (the motion rule), ``mode`` ``loop`` or ``bounce``.
    :meth:`in_cells` gives the :class:`DiscMover` (radius times the resolution, centred on
    the cell that contains each waypoint).
    """

    radius: float
    waypoints: tuple[tuple[float, ...], ...]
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

    def shape_at(self, point: tuple[float, ...]) -> Circle | Sphere:
        """The disc at a waypoint, in units (for the arena's bounds check; radius 0: a point)."""
        if len(point) == 3:
            return Sphere(*point, max(self.radius, _EPS))
        return Circle(point[0], point[1], max(self.radius, _EPS))

    def in_cells(self, resolution: float) -> DiscMover:
        cells = tuple(_unit_cell(p, resolution) for p in self.waypoints)
        return DiscMover(self.radius * resolution, cells, self.speed, self.mode)

    def to_dict(self) -> dict:
        return {"type": "disc" if len(self.waypoints[0]) == 2 else "sphere", "radius": self.radius,
                "waypoints": [list(p) for p in self.waypoints], "speed": self.speed, "mode": self.mode}


@dataclass(frozen=True)
class MovingRectangle:
    """A moving axis-aligned rectangle (with a ``depth``: a box) as an arena file declares it, in arena units.

    ``width``, ``height``, ``depth`` (> 0) and ``waypoints`` (the lowest corner's: the top-left
    one on a grid) are in units; ``speed`` in cells per step. :meth:`in_cells` gives the
    :class:`RectMover` (``round(width * resolution)`` cells wide, at least 1, from the cell
    that contains each corner).
    """

    width: float
    height: float
    waypoints: tuple[tuple[float, ...], ...]
    speed: float = 1.0
    mode: Mode = "loop"
    depth: float | None = None
    kind: ClassVar[str] = "rectangle"

    def __post_init__(self) -> None:
        for name in ("width", "height", "depth"):
            v = getattr(self, name)
            if name == "depth" and v is None:
                continue
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not (math.isfinite(v) and v > 0):
                raise InputError(f"must be a positive number of units, got {v!r}", field=name)
        object.__setattr__(self, "waypoints", _points(self.waypoints))
        if len(self.waypoints[0]) != (2 if self.depth is None else 3):
            raise InputError(f"a rectangle's waypoints have 2 coordinates, a box's 3; got {len(self.waypoints[0])}",
                             field="waypoints[0]")
        object.__setattr__(self, "speed", _check_speed(self.speed))
        _check_mode(self.mode)

    def shape_at(self, point: tuple[float, ...]) -> Rectangle | Box:
        if self.depth is not None:
            return Box(*point, self.width, self.height, self.depth)
        return Rectangle(point[0], point[1], self.width, self.height)

    def in_cells(self, resolution: float) -> RectMover:
        cells = tuple(_unit_cell(p, resolution) for p in self.waypoints)
        w, h = (max(1, round(v * resolution)) for v in (self.width, self.height))
        d = None if self.depth is None else max(1, round(self.depth * resolution))
        return RectMover(w, h, cells, self.speed, self.mode, d)

    def to_dict(self) -> dict:
        size = {"width": self.width, "height": self.height} | ({} if self.depth is None else {"depth": self.depth})
        return {"type": "rectangle" if self.depth is None else "box", **size,
                "waypoints": [list(p) for p in self.waypoints], "speed": self.speed, "mode": self.mode}


ArenaMover = MovingDisc | MovingRectangle
#: The arena files' mover types: ``disc`` and ``rectangle`` in 2D arenas, ``sphere`` and ``box`` in 3D ones.
ARENA_MOVERS: dict[str, type] = {"disc": MovingDisc, "rectangle": MovingRectangle, "sphere": MovingDisc,
                                 "box": MovingRectangle}


def _unit_cell(point: tuple[float, ...], resolution: float) -> tuple[int, ...]:
    """The cell containing a point in units (a point on a cell border goes to the cell above it)."""
    return tuple(math.floor(v * resolution + _EPS) for v in point)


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
    blocked : bool (H, W) or (Z, Y, X)
        The true map.
    avoid : int (n, D)
        Cells to keep away from (the start cells and the goal).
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
    near = b.copy()
    for c in np.asarray(avoid, dtype=np.int64).reshape(-1, b.ndim).tolist():
        near[tuple(slice(max(v - margin, 0), v + margin + 1) for v in c[::-1])] = True
    free = np.flatnonzero(~near)
    what = "cells" if b.ndim == 2 else "voxels"
    if k > len(free):
        raise InputError(f"only {len(free)} free {what} lie more than {margin} {what} from the start and the goal; "
                         f"asked for {k} random walkers", field="movers")
    rng = seed if isinstance(seed, np.random.Generator) else np.random.default_rng(seed)
    picked = np.sort(rng.choice(free, size=int(k), replace=False)) if k else np.zeros(0, dtype=np.int64)
    return tuple(RandomWalker(tuple(int(v) for v in c[::-1])) for c in zip(*np.unravel_index(picked, b.shape)))


def octile_line(a: tuple[int, ...], b: tuple[int, ...]) -> np.ndarray:
    """int64 ``(k + 1, D)``: the cells from ``a`` to ``b`` (both included) of the straight line of
    ``k = max |b - a|`` moves, each axis's ``|b_i - a_i|`` steps spread evenly.

    >>> octile_line((0, 0), (3, 1)).tolist()
    [[0, 0], [1, 0], [2, 0], [3, 1]]
    """
    d = np.asarray(b, dtype=np.int64) - np.asarray(a, dtype=np.int64)
    steps = int(np.abs(d).max())
    if steps == 0:
        return np.array([a], dtype=np.int64)
    t = np.arange(steps)[:, None]
    n = np.abs(d)[None, :]
    moves = np.where((t + 1) * n // steps > t * n // steps, np.sign(d)[None, :], 0)
    return np.vstack([np.array([a]), np.array(a) + np.cumsum(moves, axis=0)]).astype(np.int64)


def track_of(spec: MoverSpec) -> np.ndarray:
    """int64 ``(L, D)``: the anchor cells a mover takes in turn (a loop's closing leg included,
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


def _fmt(c) -> str:
    return "(" + ", ".join(str(int(v)) for v in c) + ")"


def _check_track(i: int, spec: MoverSpec, track: np.ndarray, blocked: np.ndarray) -> None:
    """InputError naming ``movers[i]`` when its footprint leaves the map, covers a blocked cell
    or cuts a corner (an edge) anywhere on its track."""
    size = np.array(blocked.shape[::-1])
    off = spec.offsets()
    where = f"movers[{i}]"
    if spec.dims != blocked.ndim:
        raise InputError(f"has cells of {spec.dims} coordinates on a map of {blocked.ndim} dimensions", field=where)
    cells = track[:, None, :] + off[None, :, :]
    out = ((cells < 0) | (cells >= size)).any(axis=2)
    if out.any():
        t, k = np.argwhere(out)[0]
        room = " x ".join(str(v) for v in size) + (" grid" if blocked.ndim == 2 else " volume")
        raise InputError(f"covers cell {_fmt(cells[t, k])} at track cell {_fmt(track[t])}, outside the {room}",
                         field=where)
    hit = blocked[tuple(cells[..., j] for j in range(blocked.ndim - 1, -1, -1))]
    if hit.any():
        t, k = np.argwhere(hit)[0]
        raise InputError(f"covers blocked cell {_fmt(cells[t, k])} at track cell {_fmt(track[t])}; "
                         "the straight lines between waypoints must keep it on free cells", field=where)
    ends = np.vstack([track[1:], track[:1]]) if getattr(spec, "mode", "") == "loop" else track[1:]
    d = ends - track[: len(ends)]
    for t in np.flatnonzero((d != 0).sum(axis=1) > 1).tolist():
        for e in product(*((0, v) for v in d[t].tolist())):  # every corner of every footprint cell's box
            c = track[t] + off + np.array(e)
            if blocked[tuple(c[:, j] for j in range(blocked.ndim - 1, -1, -1))].any():
                raise InputError(f"cuts a blocked corner moving from track cell {_fmt(track[t])} to "
                                 f"{_fmt(track[t] + d[t])}", field=where)


class Movers:
    """The moving obstacles of one run, stepped once a step (see the module docstring).

    Parameters
    ----------
    specs : sequence of DiscMover, RectMover, RandomWalker
        The movers, in cells (voxels in a volume).
    blocked : bool (H, W) or (Z, Y, X)
        The true map.
    seed : int or np.random.Generator
        The walkers' generator (an int: ``np.random.default_rng(seed)``).

    Raises
    ------
    InputError
        Naming ``movers[i]`` when a track leaves the map or the free cells, or cuts a corner.

    Examples
    --------
    >>> m = Movers([RectMover(2, 1, ((0, 0), (3, 0)), mode="bounce")], np.zeros((3, 5), bool))
    >>> m.step([[3, 1]], [[3, 1]]), m.cells.tolist()   # the robot stays at (3, 1)
    (1, [[1, 0]])
    >>> m.step([[3, 1]], [[3, 0]]), m.cells.tolist()   # it holds (3, 0), which the rectangle would cover
    (0, [[1, 0]])
    """

    def __init__(self, specs, blocked: np.ndarray, seed: int | np.random.Generator = 0):
        self.specs = tuple(specs)
        tb = np.ascontiguousarray(blocked, dtype=bool)
        self.shape = tb.shape
        dims = tb.ndim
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
        n = tb.size
        size = np.array(self.shape[::-1], dtype=np.int64)
        self._a = km.MoverArrays(
            np.ascontiguousarray(np.vstack([np.zeros((0, dims), np.int64), *offs]), dtype=np.int64),
            np.cumsum([0] + [len(o) for o in offs]).astype(np.int64),
            np.ascontiguousarray(np.vstack([np.zeros((0, dims), np.int64), *tracks]), dtype=np.int64),
            np.cumsum([0] + [len(t) for t in tracks]).astype(np.int64),
            flags.reshape(k), np.array([getattr(s, "speed", 1.0) for s in self.specs], dtype=np.float64).reshape(k),
            np.zeros(k), np.zeros(k, dtype=np.int64), np.ones(k, dtype=np.int64),
            np.array([t[0] for t in tracks], dtype=np.int64).reshape(k, dims),
            tb.reshape(-1), np.zeros(n, dtype=np.int32), np.zeros(n, dtype=bool),
            np.full(n, -1, dtype=np.int64), np.full(n, -1, dtype=np.int64), np.zeros(n, dtype=np.int64),
            size, np.concatenate([[1], np.cumprod(size[:-1])]).astype(np.int64), move_table(dims)[0],
            np.zeros(1, dtype=np.int64))
        for i in range(k):
            km.cover_cells(self._a, i, 1)
        self._walkers = np.flatnonzero(flags & km.WALKER)
        self._u = np.zeros(k)
        self._rng = seed if isinstance(seed, np.random.Generator) else np.random.default_rng(seed)
        self.steps = 0

    def __len__(self) -> int:
        return len(self.specs)

    @property
    def cells(self) -> np.ndarray:
        """int64 ``(K, D)`` (a copy): each mover's anchor cell now (disc: centre; rectangle: lowest
        corner; walker: its cell): what a trajectory records."""
        return self._a.anchor.copy()

    @property
    def mask(self) -> np.ndarray:
        """bool ``(H, W)`` or ``(Z, Y, X)`` (read-only view, updated in place): the cells some mover covers now."""
        v = self._a.mask.reshape(self.shape).view()
        v.flags.writeable = False
        return v

    def offsets(self, i: int) -> np.ndarray:
        """int64 ``(c, D)``: mover ``i``'s footprint, offsets from its anchor."""
        a = self._a
        return a.off[a.ostart[i]:a.ostart[i + 1]].copy()

    def footprints(self, i: int | None = None) -> np.ndarray | list[np.ndarray]:
        """The cells ``(c, D)`` mover ``i`` covers now; all movers' (a list) when ``i`` is None."""
        if i is None:
            return [self.footprints(j) for j in range(len(self))]
        return self.offsets(i) + self._a.anchor[i]

    def covered_flat(self) -> np.ndarray:
        """int64 ``(P,)``: every mover's covered cells, flat in the map's C order (a cell covered
        twice is listed twice)."""
        a = self._a
        c = a.off + np.repeat(a.anchor, np.diff(a.ostart), axis=0)
        return c @ a.stride

    def step(self, robots_before: np.ndarray, robots_after: np.ndarray) -> int:
        """Move the movers once, after the robots moved from ``robots_before`` to ``robots_after``
        (int ``(n, D)`` cells); returns how many moved. Draws one number a walker."""
        dims = len(self.shape)
        before = np.ascontiguousarray(robots_before, dtype=np.int64).reshape(-1, dims)
        after = np.ascontiguousarray(robots_after, dtype=np.int64).reshape(-1, dims)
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
    "run_movers",
    "track_of",
]


def run_movers(specs, walkers: int, blocked: np.ndarray, avoid, seed: int) -> Movers | None:
    """The movers of a run in a voxel world: ``specs`` and ``walkers`` random walkers placed away
    from ``avoid`` (:func:`random_walkers`) from the movers' own generator ``default_rng(seed)``,
    which then draws their steps; None when there are none."""
    if not specs and not walkers:
        return None
    rng = np.random.default_rng(seed)
    return Movers((*specs, *random_walkers(walkers, blocked, avoid, rng)), blocked, rng)
