"""A planning problem: a grid, where the robots start, the goal and when to stop.

Kept apart from the planner and the result (as in OMPL). Build one from an
arena with :func:`problem_from_arena` or from any obstacle grid with
:func:`problem_from_blocked`. The grid has 2 or 3 dimensions (:attr:`Problem.dims`);
cells are ``(x, y)`` or ``(x, y, z)``, and everything here holds in both.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from functools import cached_property

import numpy as np
from scipy import ndimage

from .errors import InputError, KnowledgeError, UnreachableGoalError
from .search.geodesic import geodesic_distance
from .world.grid import (
    Grid,
    MatrixValues,
    build_grid,
    check_blocked,
    check_cell,
    rasterise,
    zone_cell,
    zone_cell_nearest,
)

#: The paper's "5% vicinity of the endpoint" (5.4 Step 7), as a fraction of the grid diagonal.
GOAL_VICINITY = 0.05


@dataclass(frozen=True, eq=False)
class Problem:
    """Start, goal and stopping rule over a grid.

    Attributes
    ----------
    grid : Grid
        The obstacle matrix.
    start_cell : tuple of int or None
        ``(x, y)`` when the start is a single cell (robots on the free cells
        nearest it); ``None`` when robots fill the start zone ``grid.start``.
        Either way every planner plans from one cell, :attr:`start_point`,
        so that path lengths compare.
    goal_tolerance : float
        The run succeeds when the leader is within this Euclidean distance, in
        cells, of ``grid.goal_cell``; 0 means the exact goal cell.
    given_step_limit : int or None
        The step limit asked for; None: :func:`default_step_limit` (see :attr:`step_limit`).
    source : str
        Where the problem came from, for messages.
    knows_distance : bool
        False in a :meth:`blind` copy: the exact goal distance (and the default
        step limit, which derives from it) are not to be seen.
    sensor : swarmpath.sensing.SensorModel or None
        What each robot senses (local planning); None: every robot knows the
        whole map before it moves (the default).
    movers : tuple
        Moving obstacles (:mod:`swarmpath.world.movers` specs); empty: a static map.
    walkers : int
        Random walkers of one voxel in a voxel world (``--movers K``), besides ``movers``, placed away
        from the robots and the goal by the planner that meets them
        (:func:`~swarmpath.world.movers.run_movers`); 0 in 2D, whose random walkers are specs among ``movers``.
    mover_seed : int
        Seed of the movers' own random stream (random walkers), independent of
        the planner's, so that every planner meets the same movers.

    The goal distance (:attr:`goal_distance`) is searched once, when first
    asked for, and shared by the default step limit, the field and the
    leader's guide; whether the goal can be reached is known without it.
    """

    grid: Grid
    start_cell: tuple[int, int] | None
    goal_tolerance: float
    given_step_limit: int | None
    source: str = ""
    knows_distance: bool = True
    sensor: object | None = None
    movers: tuple = ()
    mover_seed: int = 0
    walkers: int = 0

    @property
    def dims(self) -> int:
        """The dimension of the grid: 2 or 3."""
        return self.grid.dims

    @property
    def local(self) -> bool:
        """Whether robots plan locally: they sense only part of the map, or obstacles move."""
        return self.sensor is not None or bool(self.movers) or bool(self.walkers)

    def with_world(self, *, sensor=None, movers=(), mover_seed: int = 0) -> "Problem":
        """This problem in a world where robots sense with ``sensor`` and ``movers`` move."""
        return replace(self, sensor=sensor, movers=tuple(movers), mover_seed=int(mover_seed))

    @cached_property
    def goal_distance(self) -> np.ndarray:
        """Float over the grid: the shortest path length of every cell to the goal cell (inf
        where unreachable), read-only; :class:`~swarmpath.errors.KnowledgeError` in a blind problem."""
        if not self.knows_distance:
            raise KnowledgeError("this planner may not see the exact goal distance of the problem it solves")
        dist = geodesic_distance(self.grid.blocked, self.grid.goal_cell)
        dist.setflags(write=False)
        return dist

    @cached_property
    def step_limit(self) -> int:
        """The largest number of steps: the one asked for, else :func:`default_step_limit`
        (which needs the goal distance: a blind problem has only an explicit one). With a
        sensor, at least the number of free cells connected to the goal: a robot that
        explores may have to look into every dead end before it finds the way."""
        if self.given_step_limit is not None:
            return self.given_step_limit
        if not self.knows_distance:
            raise KnowledgeError("the default step limit derives from the exact goal distance; "
                                 "a planner that may not see it has only an explicit step limit")
        explore = int(np.isfinite(self.goal_distance).sum()) if self.sensor is not None else 0
        return default_step_limit(self.grid, self.start_distance, explore)

    @property
    def start_distance(self) -> float:
        """The shortest path length from the start (the nearest start-zone cell) to the goal."""
        d = self.goal_distance
        if self.start_cell is not None:
            return float(d[self.start_cell[::-1]])
        zone = d[self.grid.start]
        return float(zone.min()) if zone.size else math.inf

    def blind(self) -> "Problem":
        """This problem without its exact goal distance: what a planner sees that may
        know only the grid and straight-line or octile distances (the fair-play rule)."""
        return replace(self, knows_distance=False)

    def require_goal_distance(self, who: str = "this planner") -> np.ndarray:
        """The goal distance; :class:`~swarmpath.errors.KnowledgeError` naming ``who`` in a blind problem."""
        if not self.knows_distance:
            raise KnowledgeError(f"{who} may not see the exact goal distance of the problem it solves")
        return self.goal_distance

    @cached_property
    def start_point(self) -> tuple[int, ...]:
        """The one start cell every planner plans from: ``start_cell``, or the start zone
        resolved to one cell (:func:`zone_start_cell`: the zone's free cell nearest its
        centroid among those that reach the goal). A swarm fills the zone around it
        (:func:`swarmpath.swarm.state.formation`), and its path, like every planner's,
        runs from it, so the lengths of all planners on one problem compare."""
        if self.start_cell is not None:
            return self.start_cell
        return zone_start_cell(self.grid.start, self.grid.blocked, self.grid.goal_cell)

    def start_cells(self) -> list[tuple[int, ...]]:
        """The start cells: ``[start_cell]``, or every cell of the start zone (row-major)."""
        if self.start_cell is not None:
            return [self.start_cell]
        return [tuple(int(v) for v in c[::-1]) for c in np.argwhere(self.grid.start)]

    @cached_property
    def reachable(self) -> bool:
        """Whether the goal can be reached from the start (:func:`reachable_cells`; no distance needed).
        A volume with no step limit given reads it from the goal distance, which its default step
        limit searches anyway: a labelling pass over a volume costs about as much."""
        if "goal_distance" in self.__dict__ or (self.dims == 3 and self.given_step_limit is None
                                                and self.start_cell is not None and self.knows_distance):
            return bool(np.isfinite(self.start_distance))
        region = reachable_cells(self.grid.blocked, self.grid.goal_cell)
        if self.start_cell is not None:
            return bool(region[self.start_cell[::-1]])
        return bool((region & self.grid.start).any())

    def connected(self) -> bool:
        """Whether start and goal lie in one region of free cells, by labelling (no search: what a
        planner that may not see the goal distance asks)."""
        return bool(reachable_cells(self.grid.blocked, self.grid.goal_cell)[self.start_point[::-1]])

    @property
    def goal_cell(self) -> tuple[int, ...]:
        return self.grid.goal_cell

    def at_goal(self, cell) -> bool:
        d2 = 0.0
        for c, g in zip(cell, self.grid.goal_cell):
            d = float(c) - g
            d2 += d * d
        return d2 <= self.goal_tolerance**2 + 1e-9

    def goal_mask(self) -> np.ndarray:
        """bool over the grid: the cells where :meth:`at_goal` holds."""
        return disc_mask(self.grid.shape, self.grid.goal_cell, self.goal_tolerance)

    def goal_cells(self) -> tuple[np.ndarray, ...]:
        """``(ys, xs)`` (``(zs, ys, xs)`` in 3D) int64: the cells of :meth:`goal_mask`, row-major,
        without a pass over the grid."""
        return disc_cells(self.grid.shape, self.grid.goal_cell, self.goal_tolerance)


def _disc_box(shape: tuple[int, ...], centre: tuple[int, ...], radius: float):
    """``(corner, inside)``: the box of the disc or ball (cells farther than radius + 1 along an
    axis are outside) as its first index per axis (array order), and which of its cells lie in
    it, bool over the box."""
    r = int(np.ceil(radius)) + 1 if np.isfinite(radius) else max(shape)
    corner, d2 = [], None
    for axis, n in enumerate(shape):
        c = int(centre[len(shape) - 1 - axis])
        lo, hi = max(c - r, 0), min(c + r + 1, n)
        corner.append(lo)
        d = np.arange(lo, max(hi, lo), dtype=np.float64) - c
        d = (d * d).reshape([-1 if a == axis else 1 for a in range(len(shape))])
        d2 = d if d2 is None else d2 + d
    return tuple(corner), d2 <= radius**2 + 1e-9


def disc_mask(shape: tuple[int, ...], centre: tuple[int, ...], radius: float) -> np.ndarray:
    """bool over ``shape``: the cells ``(x, y)`` with ``(x - cx)**2 + (y - cy)**2 <= radius**2 + 1e-9``
    (a ball in 3D), evaluated as :meth:`Problem.at_goal` does."""
    out = np.zeros(shape, dtype=bool)
    corner, inside = _disc_box(shape, centre, radius)
    out[tuple(slice(c, c + n) for c, n in zip(corner, inside.shape))] = inside
    return out


def disc_cells(shape: tuple[int, ...], centre: tuple[int, ...], radius: float) -> tuple[np.ndarray, ...]:
    """``(ys, xs)`` (``(zs, ys, xs)``) int64: the cells of :func:`disc_mask`, row-major."""
    if radius == 0:  # the centre alone (a neighbour is 1 away)
        return tuple(np.array([int(v)], dtype=np.int64) for v in centre[::-1])
    corner, inside = _disc_box(shape, centre, radius)
    return tuple(i.astype(np.int64) + c for i, c in zip(np.nonzero(inside), corner))


def reachable_cells(blocked: np.ndarray, cell: tuple[int, ...]) -> np.ndarray:
    """bool over the grid: the cells connected to ``cell`` (``(x, y)`` or ``(x, y, z)``) over free cells.

    A diagonal move needs every cell of its box free, so it can always be made as
    straight moves: the 8- (26-) connected region without corner cutting is the 4-
    (6-) connected one, which :func:`scipy.ndimage.label` finds without a search.
    """
    free = ~np.asarray(blocked, dtype=bool)
    at = tuple(int(v) for v in cell)[::-1]
    if not free[at]:
        return np.zeros(free.shape, dtype=bool)
    labels, _ = ndimage.label(free)
    return labels == labels[at]


def zone_start_cell(zone: np.ndarray, blocked: np.ndarray, goal: tuple[int, ...]) -> tuple[int, ...]:
    """The one start cell of a start ``zone`` (bool over the grid): its free cell nearest the
    centroid of the zone's cells, among those from which ``goal`` can be reached (among all
    its free cells when none can). Deterministic: the same for every seed and every planner.

    >>> z = np.zeros((3, 5), bool); z[:, :3] = True
    >>> zone_start_cell(z, np.zeros((3, 5), bool), (4, 1))
    (1, 1)
    >>> b = np.zeros((3, 5), bool); b[:, 1] = True   # a wall through the zone: column 0 is cut off
    >>> zone_start_cell(z, b, (4, 1))
    (2, 1)
    """
    free = np.asarray(zone, dtype=bool) & ~blocked
    if not free.any():
        raise InputError("the start zone covers no free cell", field="start")
    centroid = tuple(c.mean() + 0.5 for c in np.nonzero(free)[::-1])
    pool = free & reachable_cells(blocked, goal)
    return zone_cell_nearest(pool if pool.any() else free, centroid)


def default_goal_tolerance(grid: Grid) -> float:
    """5% of the grid diagonal, in cells."""
    return GOAL_VICINITY * grid.diagonal


def default_step_limit(grid: Grid, start_distance: float, explore_cells: int = 0) -> int:
    """A step limit that scales with the map: at least 1000, 4 times the sum of the sides
    (4 (W + H) in 2D), three times the shortest path length from the start, and ``explore_cells``."""
    limit = max(1000, 4 * sum(grid.shape), int(explore_cells))
    if math.isfinite(start_distance):
        limit = max(limit, int(math.ceil(3 * start_distance)) + 100)
    return limit


def _finish(grid: Grid, start_cell, goal_tolerance, step_limit, source, check_reachable: bool = True) -> Problem:
    if goal_tolerance is None:
        goal_tolerance = default_goal_tolerance(grid)
    if isinstance(goal_tolerance, bool) or not (isinstance(goal_tolerance, (int, float, np.number))
                                                and math.isfinite(goal_tolerance) and goal_tolerance >= 0):
        raise InputError(f"must be a number of {grid.unit}s >= 0, got {goal_tolerance!r}", field="goal_tolerance")
    # a tolerance past the diagonal takes in every cell, as the diagonal does
    goal_tolerance = min(goal_tolerance, max(1.0, grid.diagonal))
    if step_limit is not None and not (isinstance(step_limit, (int, np.integer)) and step_limit >= 1):
        raise InputError(f"must be an integer >= 1, got {step_limit!r}", field="steps")
    problem = Problem(grid, start_cell, float(goal_tolerance), None if step_limit is None else int(step_limit),
                      source)
    if check_reachable and not problem.reachable:
        unit = grid.unit
        where = f"start {unit} {start_cell}" if start_cell is not None else "the start zone"
        raise UnreachableGoalError(
            f"the goal {unit} {grid.goal_cell} cannot be reached from {where}: obstacles separate them",
            source=source or None, field="goal",
        )
    return problem


def problem_from_blocked(
    blocked: np.ndarray,
    start: tuple[int, ...],
    goal: tuple[int, ...],
    *,
    values: MatrixValues = MatrixValues(),
    goal_tolerance: float | None = None,
    step_limit: int | None = None,
    resolution: float = 1.0,
    source: str = "",
    check_reachable: bool = True,
) -> Problem:
    """A problem on an obstacle grid, bool ``(H, W)`` or ``(Z, Y, X)``, with single start and
    goal cells ``(x, y)`` or ``(x, y, z)``.

    An unreachable goal raises :class:`~swarmpath.errors.UnreachableGoalError`
    unless ``check_reachable`` is False (a planner's checker makes such problems
    on purpose)."""
    if np.ndim(blocked) == 2:
        blocked = np.ascontiguousarray(blocked, dtype=bool)
    else:
        blocked = check_blocked(blocked, source=source or None, dims=3)
    s = check_cell(start, blocked, "start", source or None)
    g = check_cell(goal, blocked, "goal", source or None)
    smask = np.zeros(blocked.shape, dtype=bool)
    smask[s[::-1]] = True
    gmask = np.zeros(blocked.shape, dtype=bool)
    gmask[g[::-1]] = True
    blocked = blocked.view()  # read-only below, without changing the flags of the caller's array
    for a in (blocked, smask, gmask):
        a.setflags(write=False)
    # the zones are one free cell each (checked above): make_grid's passes over them would change nothing
    grid = Grid(blocked, smask, gmask, g, values, resolution)
    return _finish(grid, s, goal_tolerance, step_limit, source, check_reachable)


def problem_from_arena(
    arena,
    *,
    robots: int | None = None,
    values: MatrixValues = MatrixValues(),
    start: tuple[int, ...] | None = None,
    goal: tuple[int, ...] | None = None,
    goal_tolerance: float | None = None,
    step_limit: int | None = None,
    source: str = "",
) -> Problem:
    """A problem from an arena (2D or 3D); ``start``/``goal`` cells replace the zones when given.
    A 3D arena's robots start from the start zone's voxel nearest its centre."""
    if arena.dims == 3:
        return _problem_from_arena3d(arena, robots=robots, values=values, start=start, goal=goal,
                                     goal_tolerance=goal_tolerance, step_limit=step_limit, source=source)
    if start is None and goal is None:
        try:
            grid = build_grid(arena, values, robots=robots)
        except InputError as e:
            raise e.with_source(source) if source else e from None
        return _finish(grid, None, goal_tolerance, step_limit, source)
    blocked, szone, gzone = rasterise(arena)
    if start is None:  # the zone resolved as Problem.start_point resolves it
        start = zone_start_cell(szone, blocked, check_cell(goal, blocked, "goal", source or None))
    if goal is None:
        cx, cy = arena.goal.centre()
        goal = zone_cell_nearest(gzone & ~blocked, (cx * arena.resolution, cy * arena.resolution))
    return problem_from_blocked(
        blocked, start, goal, values=values, goal_tolerance=goal_tolerance,
        step_limit=step_limit, resolution=arena.resolution, source=source,
    )


def _problem_from_arena3d(arena, *, robots, values, start, goal, goal_tolerance, step_limit, source) -> Problem:
    """A 3D arena's problem: its zones, the start voxel nearest the start zone's centre (the robots
    take the voxels nearest it), unless ``start``/``goal`` voxels replace them."""
    try:
        if start is None and goal is None:
            grid = build_grid(arena, values, robots=robots)
            s = zone_cell(arena, "start")
        else:
            blocked = rasterise(arena)[0]
            s = start if start is not None else zone_cell(arena, "start")
            g = goal if goal is not None else zone_cell(arena, "goal")
            return problem_from_blocked(blocked, s, g, values=values, goal_tolerance=goal_tolerance,
                                        step_limit=step_limit, resolution=arena.resolution, source=source)
    except InputError as e:
        raise (e.with_source(source) if source else e) from None
    return _finish(grid, s, goal_tolerance, step_limit, source)
