"""The genetic algorithm over paths in a voxel world: :mod:`swarmpath.planners.ga` on the 26-neighbour moves.

It takes the ``ga`` planner's options (:class:`~swarmpath.planners.ga.GAOptions`), so
``swarmpath run WORLD.3dmap --planner ga`` and ``swarmpath bench *.3dscen --planner ga``
take the 2D flags, and follows the same steps: a first generation of randomised
greedy best-first routes (some through a random waypoint) pulled taut, then
generations of elitism, tournament selection, crossover at a shared voxel and
segment re-routing in a bounded box, until ``generations`` or ``patience``. The
operators are the voxel ones (:mod:`swarmpath.kernels.voxel_path_moves`: moves 1,
sqrt 2, sqrt 3, no corner cutting). Fair play as in 2D: greedy routes, octile
distances and a labelling of the connected voxels; the goal distance is never
asked for. One robot walks the result; ``stats`` and the layer ``population`` as in 2D.
"""

from __future__ import annotations

import time

import numpy as np
from numba.typed import List

from ..kernels import ga as kga
from ..kernels import voxel_path_moves as kv
from ..problem import Problem
from .ga import GAOptions
from .path_moves import WAYPOINT_TRIES, Stream, voxel_counts, voxel_finish, voxel_task, unreachable
from .registry import register_3d


def plan_voxels_ga(problem: Problem, options: GAOptions, rng: np.random.Generator, *, stop=None):
    """The genetic algorithm on ``problem`` with the ``ga`` planner's ``options`` (``stop`` checked
    every generation)."""
    o = options
    params = o.to_dict()
    t0 = time.perf_counter()
    task = voxel_task(problem)
    if task is None:
        return unreachable("ga", problem, params, t0)
    scr = task.scratch
    history: list[float] = []
    move = (o.tournament, o.crossover_rate, o.mutation_rate, *o.move_args())
    with Stream(rng) as rs:
        pop = List()
        lengths = np.empty(o.population, dtype=np.float64)
        for i in range(o.population):  # the first without a waypoint, as in 2D
            path = kv.construct(scr, rs, task.start, task.goal, o.noise, 0.0 if i == 0 else o.waypoint_rate,
                                o.spread, WAYPOINT_TRIES)
            pop.append(path)
            lengths[i] = kv.goal_length(scr, path)
        t_init = time.perf_counter()
        evaluations = o.population
        initial = best = float(lengths.min())
        winner = pop[int(np.argmin(lengths))]
        stall = 0
        for _ in range(o.generations):
            if stop is not None:
                stop.check()
            order = np.argsort(lengths, kind="mergesort")
            new = List()
            new_len = np.empty(o.population, dtype=np.float64)
            for e in range(min(o.elites, o.population)):
                new.append(pop[order[e]])
                new_len[e] = lengths[order[e]]
            n = kga.more_children(scr, rs, pop, lengths, new, new_len, o.population, *move)
            pop, lengths = new, new_len
            evaluations += n
            now = float(lengths.min())
            stall += 1
            if now < best - 1e-9:
                best, winner, stall = now, pop[int(np.argmin(lengths))], 0
            history.append(best)
            if o.patience and stall >= o.patience:
                break
    t_end = time.perf_counter()
    stats = {"iterations": len(history), "evaluations": int(evaluations), "history": history, "initial": initial}
    return voxel_finish("ga", problem, task, winner, params, stats=stats,
                        layers={"population": voxel_counts(pop, task)},
                        timings={"plan_s": t_end - t0, "initial_s": t_init - t0, "evolve_s": t_end - t_init})


def _plan3d(problem: Problem, options, rng: np.random.Generator, *, recording=None, stop=None):
    """The registered 3D form (a stop is checked every generation)."""
    return plan_voxels_ga(problem, options, rng, stop=stop)


register_3d("ga", _plan3d)
