"""A planning problem in a voxel world: the 3D form of :mod:`swarmpath.problem`.

Start, goal, the goal tolerance and the step limit over a
:class:`~swarmpath.world.voxel.VoxelGrid`. Voxels are ``(x, y, z)``, arrays ``[z, y, x]``.
The goal distance (26-neighbour, :func:`swarmpath.search.voxel.voxel_distance`) is
searched once, when first asked for, and shared by the step limit, the field and the
leader's guide.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np
from scipy import ndimage

from .errors import InputError, UnreachableGoalError
from .problem import GOAL_VICINITY
from .search.voxel import voxel_distance
from .world.grid import MatrixValues, rasterise
from .world.voxel import VoxelGrid, check_volume, check_voxel, make_voxel_grid


@dataclass(frozen=True, eq=False)
class VoxelProblem:
    """Start, goal and stopping rule in a voxel world.

    Attributes
    ----------
    grid : VoxelGrid
        The obstacle matrix ``(Z, Y, X)``.
    start_cell : tuple of int
        ``(x, y, z)``; the robots take the free voxels nearest it.
    goal_tolerance : float
        The run succeeds when the leader is within this Euclidean distance, voxels,
        of ``grid.goal_cell``; 0 means the exact voxel.
    given_step_limit : int or None
        The step limit asked for; None: :func:`default_step_limit3`.
    source : str
        Where the problem came from, for messages.
    sensor : swarmpath.sensing.SensorModel or None
        How the robots sense (``--sensing R --sensor-model M``); None: the map is known. Only
        planners whose 3D form senses take a problem with one.
    walkers : int
        Random walkers of one voxel (``--movers K``; :mod:`swarmpath.world.voxel_movers`), placed
        (away from the robots and the goal) and moved from their own stream ``mover_seed``; only
        the sensing swarm meets them.
    mover_seed : int
    """

    grid: VoxelGrid
    start_cell: tuple[int, int, int]
    goal_tolerance: float
    given_step_limit: int | None
    source: str = ""
    knows_distance: bool = True
    dims: int = 3
    sensor: object | None = None
    walkers: int = 0
    mover_seed: int = 0

    @property
    def local(self) -> bool:
        """Whether the robots sense only part of the map."""
        return self.sensor is not None

    @property
    def goal_cell(self) -> tuple[int, int, int]:
        return self.grid.goal_cell

    @property
    def start_point(self) -> tuple[int, int, int]:
        return self.start_cell

    @cached_property
    def goal_distance(self) -> np.ndarray:
        """``(Z, Y, X)`` float: the 26-neighbour path length of every voxel to the goal (inf where
        unreachable), read-only."""
        d = voxel_distance(self.grid.blocked, self.grid.goal_cell)
        d.setflags(write=False)
        return d

    @property
    def start_distance(self) -> float:
        x, y, z = self.start_cell
        return float(self.goal_distance[z, y, x])

    @cached_property
    def step_limit(self) -> int:
        if self.given_step_limit is not None:
            return self.given_step_limit
        return default_step_limit3(self.grid, self.start_distance)

    @cached_property
    def reachable(self) -> bool:
        """Whether the goal can be reached from the start. The default step limit needs the goal
        distance anyway, so it is read from there when the search was made or will be (no step
        limit given); else a move whose box is free can be made as face moves, and the
        26-connected region is the 6-connected one that :func:`scipy.ndimage.label` finds."""
        if self.given_step_limit is None or "goal_distance" in self.__dict__:
            return bool(np.isfinite(self.start_distance))
        return self.connected()

    def connected(self) -> bool:
        """Whether start and goal lie in one 6-connected region of free voxels (no search: what
        a planner that may not see the goal distance asks, the 3D form of the 2D problem's test)."""
        labels, _ = ndimage.label(~self.grid.blocked)
        gx, gy, gz = self.grid.goal_cell
        sx, sy, sz = self.start_cell
        return bool(labels[gz, gy, gx] != 0 and labels[gz, gy, gx] == labels[sz, sy, sx])

    def at_goal(self, cell) -> bool:
        d = np.asarray(cell, dtype=np.float64) - np.asarray(self.grid.goal_cell, dtype=np.float64)
        return float(d @ d) <= self.goal_tolerance**2 + 1e-9

    def goal_mask(self) -> np.ndarray:
        """bool ``(Z, Y, X)``: the voxels where :meth:`at_goal` holds."""
        zs, ys, xs = self.grid.shape
        gx, gy, gz = self.grid.goal_cell
        z, y, x = np.ogrid[:zs, :ys, :xs]
        return (x - gx) ** 2 + (y - gy) ** 2 + (z - gz) ** 2 <= self.goal_tolerance**2 + 1e-9


def default_step_limit3(grid: VoxelGrid, start_distance: float) -> int:
    """At least 1000, 4 (X + Y + Z), and three times the start's path length plus 100."""
    limit = max(1000, 4 * sum(grid.shape))
    if math.isfinite(start_distance):
        limit = max(limit, int(math.ceil(3 * start_distance)) + 100)
    return limit


def _checked_problem(grid: VoxelGrid, start, goal_tolerance: float | None, step_limit: int | None,
                     source: str) -> VoxelProblem:
    """The problem of ``grid`` from voxel ``start``, its tolerance (None: the default) and step
    limit checked (one clear error naming the field)."""
    if goal_tolerance is None:
        goal_tolerance = GOAL_VICINITY * grid.diagonal
    if not (isinstance(goal_tolerance, (int, float)) and math.isfinite(goal_tolerance) and goal_tolerance >= 0):
        raise InputError(f"must be a number of voxels >= 0, got {goal_tolerance!r}", field="goal_tolerance")
    if step_limit is not None and not (isinstance(step_limit, (int, np.integer)) and step_limit >= 1):
        raise InputError(f"must be an integer >= 1, got {step_limit!r}", field="steps")
    return VoxelProblem(grid, start, float(goal_tolerance), None if step_limit is None else int(step_limit), source)


def problem_from_voxels(blocked: np.ndarray, start, goal, *, values: MatrixValues = MatrixValues(),
                        goal_tolerance: float | None = None, step_limit: int | None = None,
                        resolution: float = 1.0, source: str = "", check_reachable: bool = True) -> VoxelProblem:
    """A problem in a blocked volume ``(Z, Y, X)`` with start and goal voxels ``(x, y, z)``.

    ``goal_tolerance`` defaults to 5% of the space diagonal (the paper's goal vicinity).
    An unreachable goal raises :class:`~swarmpath.errors.UnreachableGoalError` unless
    ``check_reachable`` is False.
    """
    b = check_volume(blocked, source=source or None)
    s = check_voxel(start, b, "start", source or None)
    g = check_voxel(goal, b, "goal", source or None)
    smask = np.zeros(b.shape, dtype=bool)
    smask[s[2], s[1], s[0]] = True
    gmask = np.zeros(b.shape, dtype=bool)
    gmask[g[2], g[1], g[0]] = True
    grid = make_voxel_grid(b, smask, gmask, goal_cell=g, values=values, resolution=resolution)
    problem = _checked_problem(grid, s, goal_tolerance, step_limit, source)
    if check_reachable and not problem.reachable:
        raise UnreachableGoalError(f"the goal voxel {g} cannot be reached from start voxel {s}: obstacles "
                                   "separate them", source=source or None, field="goal")
    return problem


def problem_from_arena3d(arena, *, robots: int | None = None, values: MatrixValues = MatrixValues(),
                         start=None, goal=None, goal_tolerance: float | None = None, step_limit: int | None = None,
                         source: str = "") -> VoxelProblem:
    """A problem from a 3D arena (:class:`~swarmpath.world.arena3d.Arena3D`): its zones, the start
    voxel nearest the start zone's centre (the robots take the voxels nearest it), unless
    ``start``/``goal`` voxels replace them."""
    from .world.arena3d import build_voxel_grid3, zone_voxel

    try:
        if start is None and goal is None:
            grid = build_voxel_grid3(arena, values, robots=robots)
            s = zone_voxel(arena, "start")
        else:
            blocked = rasterise(arena)[0]
            s = start if start is not None else zone_voxel(arena, "start")
            g = goal if goal is not None else zone_voxel(arena, "goal")
            return problem_from_voxels(blocked, s, g, values=values, goal_tolerance=goal_tolerance,
                                       step_limit=step_limit, resolution=arena.resolution, source=source)
    except InputError as e:
        raise (e.with_source(source) if source else e) from None
    problem = _checked_problem(grid, s, goal_tolerance, step_limit, source)
    if not problem.reachable:
        raise UnreachableGoalError(f"the goal voxel {grid.goal_cell} cannot be reached from the start zone: "
                                   "obstacles separate them", source=source or None, field="goal")
    return problem
