"""Simulated annealing over one path in a voxel world: :mod:`swarmpath.planners.sa` on the 26-neighbour moves.

It takes the ``sa`` planner's options (:class:`~swarmpath.planners.sa.SAOptions`) and
follows the same steps: one randomised greedy best-first route pulled taut, the
initial temperature from ``probes`` neighbours, the cooling schedule, Metropolis
moves that re-route a segment in a bounded box, the frozen rule; the result is
the shortest path seen. The operators are the voxel ones
(:mod:`swarmpath.kernels.voxel_path_moves`: moves 1, sqrt 2, sqrt 3, no corner
cutting). Fair play as in 2D: the goal distance is never asked for. One robot
walks the result; ``stats`` and the layer ``visits`` as in 2D.
"""

from __future__ import annotations

import math
import time

import numpy as np

from ..kernels import sa as ksa
from ..kernels import voxel_path_moves as kv
from ..problem import Problem
from .path_moves import WAYPOINT_TRIES, Stream, voxel_counts, voxel_finish, voxel_task, unreachable
from .registry import register_3d
from .sa import SAOptions, SAPlanner


def plan_voxels_sa(problem: Problem, options: SAOptions, rng: np.random.Generator, *, stop=None):
    """Simulated annealing on ``problem`` with the ``sa`` planner's ``options`` (``stop`` checked
    every temperature step)."""
    o = options
    params = o.to_dict()
    t0 = time.perf_counter()
    task = voxel_task(problem)
    if task is None:
        return unreachable("sa", problem, params, t0)
    scr = task.scratch
    move = o.move_args()
    schedule = SAPlanner(o)
    history: list[float] = []
    temps: list[float] = []
    accepted: list[int] = []
    visits = []
    with Stream(rng) as rs:
        current = kv.construct(scr, rs, task.start, task.goal, o.noise, 0.0, 0.0, WAYPOINT_TRIES)
        best = current
        initial = best_len = float(kv.goal_length(scr, current))
        deltas = ksa.probe(scr, rs, current, o.probes, *move)
        evaluations = 1 + o.probes
        worse = deltas[deltas > 1e-9]
        start_t = float(-worse.mean() / math.log(o.initial_acceptance)) if len(worse) else 1.0
        t_init = time.perf_counter()
        stall = 0
        for k in range(o.temperatures):
            if stop is not None:
                stop.check()
            temp = schedule.temperature(start_t, k)
            current, best, n = ksa.anneal(scr, rs, current, best, temp, o.moves, *move)
            evaluations += o.moves
            visits.append(current)
            now = float(kv.goal_length(scr, best))
            improved = now < best_len - 1e-9
            best_len = min(best_len, now)
            stall = 0 if improved or n > o.frozen_acceptance * o.moves else stall + 1
            history.append(best_len)
            temps.append(temp)
            accepted.append(int(n))
            if o.patience and stall >= o.patience:
                break
    t_end = time.perf_counter()
    stats = {"iterations": len(history), "evaluations": int(evaluations), "history": history,
             "temperatures": temps, "accepted": accepted, "initial": initial, "initial_temperature": start_t}
    return voxel_finish("sa", problem, task, best, params, stats=stats, layers={"visits": voxel_counts(visits, task)},
                        timings={"plan_s": t_end - t0, "initial_s": t_init - t0, "anneal_s": t_end - t_init})


def _plan3d(problem: Problem, options, rng: np.random.Generator, *, recording=None, stop=None):
    """The registered 3D form (a stop is checked every temperature step)."""
    return plan_voxels_sa(problem, options, rng, stop=stop)


register_3d("sa", _plan3d)
