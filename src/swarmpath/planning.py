"""One call from Python: plan a path in a world from a start to a goal with any planner.

:func:`plan` takes the world as it comes (an obstacle array of two or three
dimensions, a map or arena file, an arena), builds the problem and runs the
planner, and returns the planner's result: ``success``, ``path``,
``path_length``, ``status`` and ``reason``, the planner's ``stats``. It writes
no files (:func:`swarmpath.run` does, with figures and animations).

>>> import numpy as np, swarmpath
>>> blocked = np.zeros((5, 8), bool); blocked[0:4, 4] = True
>>> res = swarmpath.plan(blocked, (1, 1), (6, 1))
>>> res.success, round(res.path_length, 3), res.path[0].tolist(), res.path[-1].tolist()
(True, 9.243, [1, 1], [6, 1])
"""

from __future__ import annotations

import math
import os
from typing import Any

import numpy as np

from .errors import InputError
from .planners.astar import AStarPlanner
from .planners.base import PlanHooks
from .planners.registry import get_spec
from .planners.solve import solve
from .problem import GOAL_VICINITY, _check_cell, problem_from_arena, problem_from_blocked
from .world.arena import Arena
from .world.arena3d import Arena3D
from .world.sources import Source, load_source

_WORLDS = ("a boolean obstacle array (True blocked) of 2 dimensions (H, W) or 3 (Z, Y, X), a map or arena "
           "file path, or an Arena / Arena3D")


def _blocked(world) -> np.ndarray:
    b = np.asarray(world)
    if b.ndim not in (2, 3) or min(b.shape, default=0) < 1:
        raise InputError(f"must be {_WORLDS}; got an array of shape {b.shape}", field="world")
    if b.dtype != bool:
        if b.dtype.kind not in "biu" or not np.isin(b, (0, 1)).all():
            raise InputError(f"must be {_WORLDS}; got an array of dtype {b.dtype} (booleans or 0/1 allowed)",
                             field="world")
        b = b.astype(bool)
    return np.ascontiguousarray(b)


def _cell(value, name: str, dims: int, zones: bool) -> tuple[int, ...] | None:
    axes = "(x, y)" if dims == 2 else "(x, y, z)"
    if value is None:
        if zones:
            return None
        raise InputError(f"is required: a cell {axes} of {dims} integers (this world has no {name} zone)",
                         field=name)
    try:
        cell = tuple(value)
    except TypeError:
        cell = None
    if cell is None or len(cell) != dims or not all(
            isinstance(v, (int, np.integer)) and not isinstance(v, (bool, np.bool_)) for v in cell):
        raise InputError(f"must be a cell {axes} of {dims} integers, got {value!r}", field=name)
    return tuple(int(v) for v in cell)


def plan(world, start=None, goal=None, planner: str = "astar", *, goal_tolerance: float | None = 0.0,
         step_limit: int | None = None, seed: int = 0, **options: Any):
    """Plan a path in ``world`` from ``start`` to ``goal`` with ``planner``.

    Parameters
    ----------
    world : array, str, os.PathLike, Arena or Arena3D
        The obstacles: a boolean array ``(H, W)`` or ``(Z, Y, X)``, True blocked (0/1 integers
        too); a map file (MovingAI ``.map``, ROS map YAML, PNG/BMP image, ``.3dmap``, ``.npy``)
        or arena file (``.toml``, ``.json``, ``.yaml``), read by extension; or an arena.
    start, goal : sequence of int, optional
        Cells ``(x, y)`` = (column, row), or voxels ``(x, y, z)``; arrays are indexed
        ``[y, x]`` / ``[z, y, x]``. Required unless the world is an arena (with zones), whose
        zones they replace when given.
    planner : str
        A registered planner (:data:`swarmpath.PLANNERS`); voxel worlds take ``pso``,
        ``astar`` and ``apf``.
    goal_tolerance : float or None
        The path ends within this Euclidean distance of the goal, cells; 0 (the default) the
        goal cell itself; None the problem's default, 5% of the grid diagonal (the paper's
        goal vicinity).
    step_limit : int, optional
        The most moves (None: the problem's default, which scales with the map).
    seed : int
        Seed of the planner's random stream (the same seed, the same result).
    **options
        The planner's options (``swarmpath.PLANNERS[planner].options``; for ``astar``:
        ``heuristic``, ``weight``, ``tie_break``, ``max_expansions``, ``expand``).

    Returns
    -------
    PlanResult
        (a :class:`~swarmpath.planners.pso3d.VoxelPlanResult` in a voxel world) with
        ``success``, ``status`` and ``reason``, ``path`` ``(k, 2)`` or ``(k, 3)`` int cells from
        the start, ``path_length`` (cells; moves 1, sqrt 2, sqrt 3) and the planner's ``stats``.
        A goal that cannot be reached from the start is a result with ``success`` False; an
        arena is checked first as ``swarmpath run`` checks it (its zones' free cells, and
        :class:`~swarmpath.errors.UnreachableGoalError` for a goal out of reach).

    Raises
    ------
    InputError
        Naming the argument: a world, cell, planner, option or number outside what is allowed.
    """
    spec = get_spec(planner)
    opts = spec.parse(options)
    if not isinstance(seed, (int, np.integer)) or isinstance(seed, bool) or seed < 0:
        raise InputError(f"must be an integer >= 0, got {seed!r}", field="seed")
    if isinstance(world, (str, os.PathLike)):
        world = load_source(world)
    if isinstance(world, Source):
        world = world.arena if world.arena is not None else world.blocked
    if isinstance(world, (Arena, Arena3D)):
        dims = 3 if isinstance(world, Arena3D) else 2
        s, g = _cell(start, "start", dims, True), _cell(goal, "goal", dims, True)
        if dims == 3:
            from .voxel_problem import problem_from_arena3d

            problem = problem_from_arena3d(world, robots=getattr(opts, "robots", None), start=s, goal=g,
                                           goal_tolerance=goal_tolerance, step_limit=step_limit)
            return _plan3(planner, problem, opts, seed)
        robots = getattr(opts, "robots", None) if s is None else None
        problem = problem_from_arena(world, robots=robots, start=s, goal=g, goal_tolerance=goal_tolerance,
                                     step_limit=step_limit)
        return solve(problem, spec, opts, rng=int(seed))
    blocked = _blocked(world)
    dims = blocked.ndim
    s, g = _cell(start, "start", dims, False), _cell(goal, "goal", dims, False)
    if dims == 3:
        from .voxel_problem import problem_from_voxels

        problem = problem_from_voxels(blocked, s, g, goal_tolerance=goal_tolerance, step_limit=step_limit,
                                      check_reachable=False)
        return _plan3(planner, problem, opts, seed)
    if spec.name == "astar":
        return _astar(blocked, s, g, opts, goal_tolerance, step_limit)
    problem = problem_from_blocked(blocked, s, g, goal_tolerance=goal_tolerance, step_limit=step_limit,
                                   check_reachable=False)
    return solve(problem, spec, opts, rng=int(seed))


def _astar(blocked: np.ndarray, start, goal, options, goal_tolerance, step_limit):
    """A* on an obstacle array: what :func:`~swarmpath.planners.solve.solve` gives on the problem of
    :func:`~swarmpath.problem.problem_from_blocked`, checked as that problem is, without building
    the problem's obstacle matrix and vicinity, which A* does not read (a third of a call's time
    on a 1024 x 1024 map)."""
    s = _check_cell(start, blocked, "start", "")
    g = _check_cell(goal, blocked, "goal", "")
    h, w = blocked.shape
    diagonal = math.hypot(w, h)
    if goal_tolerance is None:
        goal_tolerance = GOAL_VICINITY * diagonal
    if not (math.isfinite(goal_tolerance) and goal_tolerance >= 0):
        raise InputError(f"must be a number of cells >= 0, got {goal_tolerance!r}", field="goal_tolerance")
    goal_tolerance = float(min(goal_tolerance, max(1.0, diagonal)))
    if step_limit is not None and not (isinstance(step_limit, (int, np.integer)) and step_limit >= 1):
        raise InputError(f"must be an integer >= 1, got {step_limit!r}", field="steps")
    hooks = PlanHooks()
    result = AStarPlanner(options, hooks).plan_obstacles(blocked, s, g, goal_tolerance,
                                                         None if step_limit is None else int(step_limit))
    return result.with_walk(hooks.recording)


def _plan3(planner: str, problem, options, seed: int):
    from .planners.voxels import plan_in_voxels

    return plan_in_voxels(planner, problem, options, np.random.default_rng(int(seed)))
