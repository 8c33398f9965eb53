"""A* in a voxel world: the optimal baseline beside the swarm, on the same 26-neighbour moves.

It takes the options of the ``astar`` planner (:class:`~swarmpath.planners.astar.AStarOptions`:
heuristic, weight, tie-break, expansion budget), so ``swarmpath run WORLD.3dmap
--planner astar`` and ``swarmpath bench *.3dscen --planner astar`` take the 2D flags.
The search is :func:`swarmpath.kernels.voxel_astar.voxel_astar` (moves 1, sqrt 2,
sqrt 3, no corner cutting: every voxel of a move's box free). One robot walks the
path, a move a step, so the run has the swarm's outputs with one robot: frames
``(T + 1, 1, 3)``, the trail, the visited voxels. Results as in 2D: ``solved`` /
``goal``; ``failed`` / ``unreachable``; ``approximate`` / ``budget`` (the path to the
expanded voxel nearest the goal by the heuristic) or ``step_limit`` (cut there). The
layer ``expanded`` is the path length from the start of every voxel the search reached (NaN
elsewhere). It draws no random numbers.
"""

from __future__ import annotations

import time

import numpy as np

from ..kernels import voxel_astar as kva
from ..kernels.astar import cell_bits, tie_scale
from ..kernels.voxel_search import move_offsets
from ..search.geodesic import padded_index, padded_voxels
from ..problem import Problem, default_step_limit
from .astar import AStarOptions
from .base import APPROXIMATE, FAILED, SOLVED
from .registry import register_3d
from .base import PlanResult


def _padded_flags(mask: np.ndarray) -> np.ndarray:
    zs, ys, xs = mask.shape
    out = np.zeros((zs + 2, ys + 2, xs + 2), dtype=np.uint8)
    out[1:-1, 1:-1, 1:-1] = mask
    return out.reshape(-1)


def plan_voxels_astar(problem: Problem, options: AStarOptions) -> PlanResult:
    """A* on ``problem`` with the ``astar`` planner's ``options``."""
    o = options
    params = o.to_dict()
    t0 = time.perf_counter()
    grid = problem.grid
    zs, ys, xs = grid.shape
    start = tuple(int(v) for v in problem.start_cell)
    corners = _padded_flags(~grid.blocked)
    mask = _padded_flags(problem.goal_mask())
    n = corners.shape[0]
    g = np.full(n, np.inf)
    parent = np.full(n, -1, dtype=np.int64)
    dims = (xs, ys, zs)
    offset, cost, box, box_len = move_offsets(dims)
    outcome, end, expanded, pushed = kva.voxel_astar(
        corners, mask, padded_index(start, dims), padded_index(problem.goal_cell, dims),
        np.array(dims, dtype=np.int64), offset, cost,
        box, box_len, kva.HEURISTICS3[o.heuristic], problem.goal_tolerance * kva.OCTILE3_PER_RADIUS,
        float(o.weight), o.tie_break == "deep", int(o.max_expansions), g, parent, cell_bits(n), tie_scale(n))
    t_search = time.perf_counter()
    vol = g.reshape(zs + 2, ys + 2, xs + 2)[1:-1, 1:-1, 1:-1]
    layer = np.where(np.isfinite(vol), vol, np.nan)  # reached voxels; the closed ones are a subset
    summary = {"expanded": int(expanded), "pushed": int(pushed)}
    timings = {"plan_s": 0.0, "search_s": t_search - t0}
    if outcome == kva.EXHAUSTED:
        timings["plan_s"] = time.perf_counter() - t0
        return PlanResult("astar", FAILED, "unreachable", np.array([start]), start, start, params, timings,
                          layers={"expanded": layer}, summary=summary)
    path = padded_voxels(kva.walk_parents(parent, end), dims)
    status, reason = (SOLVED, "goal") if outcome == kva.FOUND else (APPROXIMATE, "budget")
    moves = len(path) - 1
    if problem.given_step_limit is not None:
        limit = problem.given_step_limit
    else:  # the default limit is at least this without the goal distance (which would search the volume)
        limit = moves if moves <= default_step_limit(grid, float("inf")) else problem.step_limit
    if moves > limit:
        path = path[: limit + 1]
        status, reason = APPROXIMATE, "step_limit"
    timings["plan_s"] = time.perf_counter() - t0
    end_cell = tuple(int(v) for v in path[-1])
    return PlanResult("astar", status, reason, path, start, end_cell, params, timings, layers={"expanded": layer},
                      summary=summary)


def _plan3d(problem: Problem, options, rng: np.random.Generator, *, recording=None, stop=None) -> PlanResult:
    """The registered 3D form: one search or descent (a stop is checked around it)."""
    return plan_voxels_astar(problem, options)


register_3d("astar", _plan3d)
