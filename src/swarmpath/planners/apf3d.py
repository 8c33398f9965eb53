"""The classic potential field in a voxel world: the 2D planner's rules on the 26-neighbour moves.

The same planner as :mod:`swarmpath.planners.apf`, with the dimension a parameter: the
potential ``U = U_att + U_rep`` is built by the same functions over the volume
(straight-line distance to the goal voxel, scipy's 3D distance transform for the
obstacles), and the robot's steepest descents and random-walk escapes are the same
kernels (:mod:`swarmpath.kernels.descent`) and the same run (``_Run``), reading the
26-move table's flat steps and :func:`~swarmpath.kernels.grids.legal_move_bits`. It
takes the ``apf`` planner's options (:class:`~swarmpath.planners.apf.APFOptions`); the
move budget counts voxels as the 2D one counts cells. The path: with ``tidy_window``
above 0, the shortest legal path through the voxels the kept walk visited (its loops
cut and pulled taut; the 3D form of :func:`swarmpath.path.tidy`, whose window is 2D
only); with 0, the walk as made. Like the 2D planner it sees the volume, the goal
voxel and straight-line distances only: no search of the goal distance (the default
step limit derives from it, so only an explicit limit cuts the path). Randomness only
from the ``rng`` given.
"""

from __future__ import annotations

import time

import numpy as np

from ..kernels import descent as kd
from ..problem import Problem
from ..kernels.grids import legal_move_bits
from .apf import APFOptions, APFPlanner, _Run, potential_field
from .base import APPROXIMATE, FAILED, SOLVED
from .registry import register_3d
from .base import PlanResult
from .pso3d import retrace3


def plan_voxels_apf(problem: Problem, options: APFOptions, rng: np.random.Generator) -> PlanResult:
    """The potential field planner on ``problem`` with the ``apf`` planner's ``options``."""
    o = options
    params = o.to_dict()
    t0 = time.perf_counter()
    grid = problem.grid
    _, ys, xs = grid.shape
    start = tuple(int(v) for v in problem.start_cell)
    u3 = potential_field(grid.blocked, problem.goal_cell, o)
    layers = {"potential": np.where(grid.blocked, np.nan, u3)}
    if not problem.connected():  # the connected-component test, no search
        return PlanResult("apf", FAILED, "unreachable", np.array([start]), start, start, params,
                          {"plan_s": time.perf_counter() - t0}, layers=layers)
    legal = legal_move_bits(grid.blocked).reshape(-1)
    mask = problem.goal_mask().astype(np.uint8).reshape(-1)
    budget = APFPlanner(o).move_budget(problem)
    t_field = time.perf_counter()
    x, y, z = start
    run = _Run(u3.reshape(-1), legal, kd.move_steps(grid.shape), mask, budget, (z * ys + y) * xs + x, o.walk_moves)
    reason = run.to_the_end(o, rng)
    t_walk = time.perf_counter()
    cells = np.concatenate(run.kept)
    z, rest = np.divmod(cells, xs * ys)
    y, x = np.divmod(rest, xs)
    path = np.stack([x, y, z], axis=1).astype(np.int64)
    if o.tidy_window and len(path) > 1:
        visited = np.zeros(grid.shape, dtype=bool)
        visited[path[:, 2], path[:, 1], path[:, 0]] = True
        path = retrace3(visited, start, tuple(int(v) for v in path[-1]), grid.blocked)
    limit = problem.given_step_limit  # the default derives from the goal distance: not to be seen
    if limit is not None and len(path) - 1 > limit:
        path, reason = path[: limit + 1], "step_limit"
    status = SOLVED if reason == "goal" else APPROXIMATE
    layers["visits"] = run.visits.reshape(grid.shape).astype(np.float64)
    t_end = time.perf_counter()
    summary = {"descents": run.descents, "escapes": run.escapes, "moves": run.moves}
    return PlanResult("apf", status, reason, path, start, tuple(int(v) for v in path[-1]), params,
                      {"plan_s": t_end - t0, "field_s": t_field - t0, "walk_s": t_walk - t_field,
                       "path_s": t_end - t_walk}, layers=layers, summary=summary)


def _plan3d(problem: Problem, options, rng: np.random.Generator, *, recording=None, stop=None) -> PlanResult:
    """The registered 3D form: one search or descent (a stop is checked around it)."""
    return plan_voxels_apf(problem, options, rng)


register_3d("apf", _plan3d)
