"""A planning problem: a grid, where the robots start, the goal and when to stop.

Kept apart from the planner and the result (as in OMPL). Build one from an
arena with :func:`problem_from_arena` or from any obstacle grid with
:func:`problem_from_blocked`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from functools import cached_property

import numpy as np
from scipy import ndimage

from .errors import InputError, KnowledgeError, UnreachableGoalError
from .search.geodesic import geodesic_distance
from .world.arena import Arena
from .world.grid import (
    Grid,
    MatrixValues,
    build_grid,
    make_grid,
    rasterise,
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

    @property
    def local(self) -> bool:
        """Whether robots plan locally: they sense only part of the map, or obstacles move."""
        return self.sensor is not None or bool(self.movers)

    def with_world(self, *, sensor=None, movers=(), mover_seed: int = 0) -> "Problem":
        """This problem in a world where robots sense with ``sensor`` and ``movers`` move."""
        return replace(self, sensor=sensor, movers=tuple(movers), mover_seed=int(mover_seed))

    @cached_property
    def goal_distance(self) -> np.ndarray:
        """``(H, W)`` float: the shortest path length of every cell to the goal cell (inf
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
            return float(d[self.start_cell[1], self.start_cell[0]])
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
    def start_point(self) -> tuple[int, int]:
        """The one start cell every planner plans from: ``start_cell``, or the start zone
        resolved to one cell (:func:`zone_start_cell`: the zone's free cell nearest its
        centroid among those that reach the goal). A swarm fills the zone around it
        (:func:`swarmpath.swarm.state.formation`), and its path, like every planner's,
        runs from it, so the lengths of all planners on one problem compare."""
        if self.start_cell is not None:
            return self.start_cell
        return zone_start_cell(self.grid.start, self.grid.blocked, self.grid.goal_cell)

    def start_cells(self) -> list[tuple[int, int]]:
        """The start cells: ``[start_cell]``, or every cell of the start zone (row-major)."""
        if self.start_cell is not None:
            return [self.start_cell]
        ys, xs = np.nonzero(self.grid.start)
        return [(int(x), int(y)) for x, y in zip(xs, ys)]

    @cached_property
    def reachable(self) -> bool:
        """Whether the goal can be reached from the start (:func:`reachable_cells`; no distance needed)."""
        region = reachable_cells(self.grid.blocked, self.grid.goal_cell)
        if self.start_cell is not None:
            return bool(region[self.start_cell[1], self.start_cell[0]])
        return bool((region & self.grid.start).any())

    @property
    def goal_cell(self) -> tuple[int, int]:
        return self.grid.goal_cell

    def at_goal(self, cell) -> bool:
        gx, gy = self.grid.goal_cell
        dx, dy = float(cell[0]) - gx, float(cell[1]) - gy
        return dx * dx + dy * dy <= self.goal_tolerance**2 + 1e-9

    def goal_mask(self) -> np.ndarray:
        """bool ``(H, W)``: the cells where :meth:`at_goal` holds."""
        return disc_mask(self.grid.shape, self.grid.goal_cell, self.goal_tolerance)

    def goal_cells(self) -> tuple[np.ndarray, np.ndarray]:
        """``(ys, xs)`` int64: the cells of :meth:`goal_mask`, row-major, without a pass over the grid."""
        return disc_cells(self.grid.shape, self.grid.goal_cell, self.goal_tolerance)


def _disc_box(shape: tuple[int, int], centre: tuple[int, int], radius: float):
    """``(y0, x0, inside)``: the box of the disc (cells farther than radius + 1 along an axis are
    outside) and which of its cells lie in the disc, bool ``(y1 - y0, x1 - x0)``."""
    h, w = shape
    cx, cy = int(centre[0]), int(centre[1])
    r = int(np.ceil(radius)) + 1 if np.isfinite(radius) else max(h, w)
    x0, x1 = max(cx - r, 0), min(cx + r + 1, w)
    y0, y1 = max(cy - r, 0), min(cy + r + 1, h)
    dx = np.arange(x0, max(x1, x0), dtype=np.float64) - cx
    dy = np.arange(y0, max(y1, y0), dtype=np.float64) - cy
    return y0, x0, (dx * dx)[None, :] + (dy * dy)[:, None] <= radius**2 + 1e-9


def disc_mask(shape: tuple[int, int], centre: tuple[int, int], radius: float) -> np.ndarray:
    """bool ``(H, W)``: the cells ``(x, y)`` with ``(x - cx)**2 + (y - cy)**2 <= radius**2 + 1e-9``,
    evaluated as :meth:`Problem.at_goal` does."""
    out = np.zeros(shape, dtype=bool)
    y0, x0, inside = _disc_box(shape, centre, radius)
    out[y0:y0 + inside.shape[0], x0:x0 + inside.shape[1]] = inside
    return out


def disc_cells(shape: tuple[int, int], centre: tuple[int, int], radius: float) -> tuple[np.ndarray, np.ndarray]:
    """``(ys, xs)`` int64: the cells of :func:`disc_mask`, row-major."""
    y0, x0, inside = _disc_box(shape, centre, radius)
    ys, xs = np.nonzero(inside)
    return ys.astype(np.int64) + y0, xs.astype(np.int64) + x0


def reachable_cells(blocked: np.ndarray, cell: tuple[int, int]) -> np.ndarray:
    """bool ``(H, W)``: the cells connected to ``cell`` (``(x, y)``) over free cells.

    A diagonal move needs both orthogonal cells free, so it can always be made
    as two straight moves: the 8-connected region without corner cutting is the
    4-connected one, which :func:`scipy.ndimage.label` finds without a search.
    """
    free = ~np.asarray(blocked, dtype=bool)
    x, y = int(cell[0]), int(cell[1])
    if not free[y, x]:
        return np.zeros(free.shape, dtype=bool)
    labels, _ = ndimage.label(free)
    return labels == labels[y, x]


def zone_start_cell(zone: np.ndarray, blocked: np.ndarray, goal: tuple[int, int]) -> tuple[int, int]:
    """The one start cell of a start ``zone`` (bool ``(H, W)``): its free cell nearest the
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
    ys, xs = np.nonzero(free)
    centroid = (xs.mean() + 0.5, ys.mean() + 0.5)
    pool = free & reachable_cells(blocked, goal)
    return zone_cell_nearest(pool if pool.any() else free, centroid)


def default_goal_tolerance(grid: Grid) -> float:
    """5% of the grid diagonal, in cells."""
    return GOAL_VICINITY * grid.diagonal


def default_step_limit(grid: Grid, start_distance: float, explore_cells: int = 0) -> int:
    """A step limit that scales with the map: at least 1000, 4 (W + H), three
    times the shortest path length from the start, and ``explore_cells``."""
    h, w = grid.shape
    limit = max(1000, 4 * (w + h), int(explore_cells))
    if math.isfinite(start_distance):
        limit = max(limit, int(math.ceil(3 * start_distance)) + 100)
    return limit


def _finish(grid: Grid, start_cell, goal_tolerance, step_limit, source, check_reachable: bool = True) -> Problem:
    if goal_tolerance is None:
        goal_tolerance = default_goal_tolerance(grid)
    if not (math.isfinite(goal_tolerance) and goal_tolerance >= 0):
        raise InputError(f"must be a number of cells >= 0, got {goal_tolerance!r}", field="goal_tolerance")
    # a tolerance past the diagonal takes in every cell, as the diagonal does
    goal_tolerance = min(goal_tolerance, max(1.0, grid.diagonal))
    if step_limit is not None and not (isinstance(step_limit, (int, np.integer)) and step_limit >= 1):
        raise InputError(f"must be an integer >= 1, got {step_limit!r}", field="steps")
    problem = Problem(grid, start_cell, float(goal_tolerance), None if step_limit is None else int(step_limit),
                      source)
    if check_reachable and not problem.reachable:
        where = f"start cell {start_cell}" if start_cell is not None else "the start zone"
        raise UnreachableGoalError(
            f"the goal cell {grid.goal_cell} cannot be reached from {where}: obstacles separate them",
            source=source or None, field="goal",
        )
    return problem


def _check_cell(cell, blocked: np.ndarray, name: str, source: str) -> tuple[int, int]:
    h, w = blocked.shape
    x, y = int(cell[0]), int(cell[1])
    if not (0 <= x < w and 0 <= y < h):
        raise InputError(f"cell ({x}, {y}) is outside the grid; allowed x 0..{w - 1}, y 0..{h - 1}", source=source or None, field=name)
    if blocked[y, x]:
        raise InputError(f"cell ({x}, {y}) is blocked; choose a free cell", source=source or None, field=name)
    return x, y


def problem_from_blocked(
    blocked: np.ndarray,
    start: tuple[int, int],
    goal: tuple[int, int],
    *,
    values: MatrixValues = MatrixValues(),
    goal_tolerance: float | None = None,
    step_limit: int | None = None,
    resolution: float = 1.0,
    source: str = "",
    check_reachable: bool = True,
) -> Problem:
    """A problem on an obstacle grid ``(H, W)`` bool with single start and goal cells ``(x, y)``.

    An unreachable goal raises :class:`~swarmpath.errors.UnreachableGoalError`
    unless ``check_reachable`` is False (a planner's checker makes such problems
    on purpose)."""
    blocked = np.asarray(blocked, dtype=bool)
    s = _check_cell(start, blocked, "start", source)
    g = _check_cell(goal, blocked, "goal", source)
    smask = np.zeros(blocked.shape, dtype=bool)
    smask[s[1], s[0]] = True
    gmask = np.zeros(blocked.shape, dtype=bool)
    gmask[g[1], g[0]] = True
    grid = make_grid(blocked, smask, gmask, goal_cell=g, values=values, resolution=resolution)
    return _finish(grid, s, goal_tolerance, step_limit, source, check_reachable)


def problem_from_arena(
    arena: Arena,
    *,
    robots: int | None = None,
    values: MatrixValues = MatrixValues(),
    start: tuple[int, int] | None = None,
    goal: tuple[int, int] | None = None,
    goal_tolerance: float | None = None,
    step_limit: int | None = None,
    source: str = "",
) -> Problem:
    """A problem from an arena; ``start``/``goal`` cells replace the zones when given."""
    if start is None and goal is None:
        try:
            grid = build_grid(arena, values, robots=robots)
        except InputError as e:
            raise e.with_source(source) if source else e from None
        return _finish(grid, None, goal_tolerance, step_limit, source)
    blocked, szone, gzone = rasterise(arena)
    if start is None:  # the zone resolved as Problem.start_point resolves it
        start = zone_start_cell(szone, blocked, _check_cell(goal, blocked, "goal", source))
    if goal is None:
        cx, cy = arena.goal.centre()
        goal = zone_cell_nearest(gzone & ~blocked, (cx * arena.resolution, cy * arena.resolution))
    return problem_from_blocked(
        blocked, start, goal, values=values, goal_tolerance=goal_tolerance,
        step_limit=step_limit, resolution=arena.resolution, source=source,
    )
