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

import os
from typing import Any

import numpy as np

from .errors import InputError
from .planners.registry import get_spec
from .planners.solve import solve
from .problem import problem_from_arena, problem_from_blocked
from .world.arena import Arena
from .world.sources import Source, load_source

_WORLDS = ("a boolean obstacle array (True blocked) of 2 dimensions (H, W) or 3 (Z, Y, X), a map or arena "
           "file path, or an Arena")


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
    world : array, str, os.PathLike or Arena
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
        With ``success``, ``status`` and ``reason``, ``path`` ``(k, 2)`` or ``(k, 3)`` int cells from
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
    if isinstance(world, Arena):
        s, g = _cell(start, "start", world.dims, True), _cell(goal, "goal", world.dims, True)
        robots = getattr(opts, "robots", None) if s is None else None
        problem = problem_from_arena(world, robots=robots, start=s, goal=g, goal_tolerance=goal_tolerance,
                                     step_limit=step_limit)
        return solve(problem, spec, opts, rng=int(seed))
    blocked = _blocked(world)
    s, g = _cell(start, "start", blocked.ndim, False), _cell(goal, "goal", blocked.ndim, False)
    problem = problem_from_blocked(blocked, s, g, goal_tolerance=goal_tolerance, step_limit=step_limit,
                                   check_reachable=False)
    return solve(problem, spec, opts, rng=int(seed))
