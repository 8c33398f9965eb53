"""The paper's planner in a voxel world: the leader climbs a 3D power field, PSO followers, the retraced path.

It takes the options of the ``pso`` planner (:class:`~swarmpath.planners.pso.PSOOptions`):
the same declaration gives the same flags on ``swarmpath run`` for a 2D map and a
voxel map. The path is the shortest legal 26-connected path from the start to the
last leader's voxel through the voxels some robot visited (moves may span any voxel
that is not blocked, as the robots' own moves do).
"""

from __future__ import annotations

import time
from dataclasses import asdict

import numpy as np

from ..stop import NEVER, Stop
from ..fields.params import FieldParams
from ..fields import build_guided_field
from ..path import retrace
from ..swarm.params import SwarmParams
from ..swarm.simulate import Recording
from ..swarm.simulate import simulate
from ..swarm.state import formation3, init_swarm
from ..swarm.table import TableWorld
from ..problem import Problem
from .base import APPROXIMATE, FAILED, SOLVED, AgentRecord, PlanResult
from .pso import PSOOptions
from .registry import register_3d


def plan_voxels(problem: Problem, options: PSOOptions, rng: np.random.Generator, *,
                recording: Recording = Recording(), stop: Stop = NEVER) -> PlanResult:
    """Run the swarm on ``problem`` with the ``pso`` planner's ``options`` (``stop`` checked every step)."""
    o = options
    swarm = SwarmParams(robots=o.robots, inertia=o.inertia, c1=o.c1, c2=o.c2, v_max=o.v_max,
                        init_speed=o.init_speed, rounds=o.rounds)
    fparams = FieldParams(source_power=o.source_power, ring_spacing=o.ring_spacing, vicinity_cost=o.vicinity_cost)
    params = {**asdict(swarm), "field": o.field, **asdict(fparams), "engine": o.engine, "record": str(recording)}
    t0 = time.perf_counter()
    grid = problem.grid
    power, guide = build_guided_field(grid, o.field, fparams, problem.goal_distance)
    t_field = time.perf_counter()
    cells = formation3(grid.blocked, problem.start_cell, o.robots, power)
    start = tuple(int(v) for v in problem.start_cell)
    if not problem.reachable:
        return PlanResult("pso", FAILED, "unreachable", np.array([start]), start, start, params,
                          {"plan_s": time.perf_counter() - t0}, layers={"power": power}, summary={"field": o.field})
    world = TableWorld.of_volume(power, grid.blocked, grid.goal_cell, None if guide is None else guide.distance)
    state = init_swarm(cells, world, swarm, rng)
    sim = simulate(world, state, swarm, rng, step_limit=problem.step_limit, at_goal=problem.at_goal,
                    recording=recording, engine=o.engine, stop=stop)
    t_sim = time.perf_counter()
    end = tuple(int(v) for v in sim.trail[-1])
    path = retrace(sim.visited, start, end, grid.blocked)
    t_end = time.perf_counter()
    return PlanResult(
        "pso", SOLVED if sim.reason == "goal" else APPROXIMATE, sim.reason, path, start, end, params,
        {"plan_s": t_end - t0, "field_s": t_field - t0, "swarm_s": t_sim - t_field, "path_s": t_end - t_sim},
        agents=AgentRecord.of(sim, o.robots), layers={"power": power}, summary={"field": o.field},
    )


register_3d("pso", plan_voxels)
