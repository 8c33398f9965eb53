"""D* Lite in a voxel world: one robot that senses in 3D and replans (the 3D form of ``dstar-lite``).

It takes the options of the 2D planner (:class:`~swarmpath.planners.dstar_lite.DStarLiteOptions`;
``octile`` is the exact distance on an empty 26-connected volume here) and runs the 2D
planner's step over the voxels, with the search of :mod:`swarmpath.kernels.dstar_lite3d`
(26 neighbours, moves 1, sqrt 2, sqrt 3, every voxel of a move's box free):

1. *sense*: the robot senses from its voxel (``problem.sensor``: the ball of radius ``R``,
   ``disc``, or the voxels in line of sight in it, ``los``; :mod:`swarmpath.sensing.voxels`;
   without a sensor, the whole map), and the voxels it sensed blocked for the first time are
   the map's changes. Unknown voxels are believed free;
2. *replan*: the search updates the voxels those changes touch and computes the shortest path
   on the believed map again (step 0: the first search);
3. *move*: among the moves allowed now (every voxel of the move's box sensed at this step and
   free, :meth:`~swarmpath.sensing.voxels.VoxelBelief.legal_bits`), the one of least ``c + g``
   (ties: fewer changed axes first, or more with ``tie_break`` diagonal, then :data:`MOVES3`
   order). A robot of ``R < sqrt 2`` senses only its face neighbours and plans straight moves
   only; one of ``R < sqrt 3`` plans no space diagonals.

The world is static, so a believed map that cuts the goal off proves it unreachable
(``failed`` / ``unreachable``). Results: ``solved`` / ``goal`` where ``problem.at_goal``
holds; ``approximate`` / ``step_limit`` at the budget (the smaller of the problem's step
limit, with sensing at least the number of free voxels, and ``max_steps``). The path is the
walk without its loops; the frames are the walk itself. ``summary``: ``sensing``,
``sensor_model``, ``first_arrival_step``, ``distance_travelled`` ``{"first", "total"}``,
``known_fraction``, ``repairs``, ``repair_time_s``, ``iterations`` and ``expanded``. The
layer ``expanded`` is the believed distance to the goal of every voxel the search expanded
and believes free (NaN elsewhere). It draws no random numbers; the stop is checked every
step and between chunks of a search.
"""

from __future__ import annotations

import math
import time

import numpy as np

from ..cells import MOVES3, octile_length
from ..errors import InputError
from ..kernels import dstar_lite3d as kd
from ..kernels.paths import remove_loops
from ..search.geodesic import padded_index
from ..sensing.voxels import VoxelBelief
from ..stop import NEVER, Chunks
from ..problem import Problem
from .dstar_lite import DStarLiteOptions
from ..swarm.simulate import Recording
from .base import APPROXIMATE, FAILED, SOLVED, AgentRecord, PlanResult
from .registry import register_3d


def _padded(mask: np.ndarray) -> np.ndarray:
    zs, ys, xs = mask.shape
    out = np.zeros((zs + 2, ys + 2, xs + 2), dtype=np.uint8)
    out[1:-1, 1:-1, 1:-1] = mask
    return out


def max_axes(sensor) -> int:
    """The most axes a planned move changes: those whose voxels the sensor always reaches
    (``R**2 >= 1, 2, 3``); 3 without a sensor."""
    if sensor is None:
        return 3
    r2 = sensor.radius**2 + 1e-9
    return 3 if r2 >= 3 else (2 if r2 >= 2 else 1)


def budget3(problem: Problem, options: DStarLiteOptions) -> int:
    """The step budget of a run (see the module docstring)."""
    if problem.given_step_limit is not None:
        limit = problem.given_step_limit
    else:
        limit = problem.step_limit
        if problem.sensor is not None:  # an explorer may need to look into every free voxel
            limit = max(limit, int((~problem.grid.blocked).sum()))
    return min(limit, options.max_steps) if options.max_steps else limit


def plan_dstar_lite3(problem: Problem, options: DStarLiteOptions, *, stop=NEVER,
                     recording: Recording = Recording()) -> PlanResult:
    """D* Lite with one sensing robot on ``problem`` (see the module docstring)."""
    o = options
    if problem.walkers:
        raise InputError("dstar-lite meets no random walkers in a voxel world; pso with --sensing does",
                         field="movers")
    t0 = time.perf_counter()
    grid = problem.grid
    zs, ys, xs = grid.shape
    dims = (xs, ys, zs)
    belief = VoxelBelief(grid.blocked, problem.sensor)
    limit = budget3(problem, o)
    pos = np.array(problem.start_cell, dtype=np.int64)
    walk = [pos.copy()]
    search = None
    repairs: list[float] = []
    first_s = 0.0
    chunks = Chunks(first=4096)
    status = reason = None

    def compute():
        while True:
            size, t = chunks.size, time.perf_counter()
            done = int(kd.compute3(search, size))
            if done < size:
                return
            chunks.done(done, time.perf_counter() - t)
            stop.check()

    while True:
        stop.check()
        step = len(walk) - 1
        new = belief.sense(pos, step)
        if problem.at_goal(pos):
            status, reason = SOLVED, "goal"
            break
        if step >= limit:
            status, reason = APPROXIMATE, "step_limit"
            break
        s = padded_index(pos, dims)
        t = time.perf_counter()
        if search is None:
            search = kd.new_arrays3(_padded(~belief.believed_blocked), _padded(problem.goal_mask()),
                                    kd.HEURISTICS3[o.heuristic], max_axes(problem.sensor))
            kd.start_search3(search, s)
            compute()
            first_s = time.perf_counter() - t
        elif len(new):
            z, rest = np.divmod(new, xs * ys)
            y, x = np.divmod(rest, xs)
            kd.update_cells3(search, ((z + 1) * (ys + 2) + y + 1) * (xs + 2) + x + 1, np.zeros(0, np.int64), s)
            compute()
            repairs.append(time.perf_counter() - t)
        elif not kd.start_consistent3(search):  # a safeguard, as in 2D
            kd.update_cells3(search, np.zeros(0, np.int64), np.zeros(0, np.int64), s)
            compute()
        if not math.isfinite(kd.start_distance3(search)):
            status, reason = FAILED, "unreachable"
            break
        m = int(kd.best_move3(search, belief.legal_bits(pos), o.tie_break == "diagonal"))
        if m > 0:
            pos = pos + MOVES3[m]
            kd.move_start3(search, padded_index(pos, dims))
        walk.append(pos.copy())
    trail = np.array(walk, dtype=np.int64)
    path = trail[:1] if status == FAILED else remove_loops(trail, grid.shape)
    travelled = octile_length(trail)
    summary = {
        "sensing": None if problem.sensor is None else problem.sensor.radius,
        "sensor_model": None if problem.sensor is None else problem.sensor.model,
        "first_arrival_step": len(trail) - 1 if status == SOLVED else None,
        "distance_travelled": {"first": travelled if status == SOLVED else None, "total": travelled},
        "known_fraction": belief.known_fraction,
        "repairs": len(repairs),
        "repair_time_s": {"total": float(sum(repairs)), "max": float(max(repairs, default=0.0))},
        "iterations": 1 + len(repairs) if search is not None else 0,
        "expanded": int(search.scalars[0]["expanded"]) if search is not None else 0,
    }
    layers = {"expanded": expanded_layer3(search, grid.shape)} if search is not None else {}
    timings = {"plan_s": time.perf_counter() - t0, "search_s": first_s + float(sum(repairs))}
    start = tuple(int(v) for v in trail[0])
    return PlanResult("dstar-lite", status, reason, path, start, tuple(int(v) for v in path[-1]), o.to_dict(),
                      timings, agents=AgentRecord.walk(trail, recording), layers=layers, summary=summary)


def expanded_layer3(search: kd.DStar3Arrays, shape) -> np.ndarray:
    """float ``(Z, Y, X)``: the believed distance to the goal of the voxels ``search`` expanded and
    believes free; NaN elsewhere."""
    zs, ys, xs = shape
    g = search.g.reshape(zs + 2, ys + 2, xs + 2)[1:-1, 1:-1, 1:-1]
    free = search.free.reshape(zs + 2, ys + 2, xs + 2)[1:-1, 1:-1, 1:-1] != 0
    out = np.full(g.shape, np.nan)
    done = (g < kd.NO_PATH3) & free
    v = g[done]
    out[done] = (v >> 42) + ((v >> 21) & ((1 << 21) - 1)) * math.sqrt(2) + (v & ((1 << 21) - 1)) * math.sqrt(3)
    return out


def _plan3d(problem: Problem, options, rng: np.random.Generator, *, recording=Recording(), stop=NEVER) -> PlanResult:
    """The registered 3D form (draws nothing from ``rng``)."""
    return plan_dstar_lite3(problem, options, stop=stop, recording=recording)


register_3d("dstar-lite", _plan3d, senses=True)
