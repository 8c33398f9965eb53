"""The paper's planner in a voxel world: the leader climbs a 3D power field, PSO followers, the retraced path.

It takes the options of the ``pso`` planner (:class:`~swarmpath.planners.pso.PSOOptions`):
the same declaration gives the same flags on ``swarmpath run`` for a 2D map and a
voxel map. The path is the shortest legal 26-connected path from the start to the
last leader's voxel through the voxels some robot visited (moves may span any voxel
that is not blocked, as the robots' own moves do).

With a sensor (``--sensing R``) the robots know only what they sensed: the sensing swarm of
:mod:`swarmpath.swarm.local_voxels` with the ``followers`` rule (``frontier``, ``dstar`` or
``nearest``, on the ``geodesic`` field). Its path runs to the first robot at the goal through
the visited voxels, its moves spanning voxels known free (the true map where those leave the
start unconnected); ``summary`` adds the keys of local planning (``sensing``, ``sensor_model``,
``first_arrival_step``, ``distance_travelled``, ``known_fraction``), ``searches`` and ``movers``
(the random walkers among the robots, ``--movers K``; their voxels at every step are ``movers``).
"""

from __future__ import annotations

import time
from dataclasses import asdict, replace

import numpy as np

from ..errors import InputError
from ..stop import NEVER, Stop
from ..fields.params import FieldParams
from ..fields import build_guided_field
from ..path import retrace
from ..swarm.params import SwarmParams
from ..swarm.simulate import Recording
from ..swarm.local_voxels import run_voxel_team
from ..swarm.simulate import simulate
from ..swarm.state import formation3, init_swarm
from ..swarm.table import TableWorld
from ..swarm.team import TEAM_RULES
from ..problem import Problem
from .base import APPROXIMATE, FAILED, SOLVED, AgentRecord, PlanResult
from .pso import PSOOptions
from .registry import register_3d


def plan_voxels(problem: Problem, options: PSOOptions, rng: np.random.Generator, *,
                recording: Recording = Recording(), stop: Stop = NEVER) -> PlanResult:
    """Run the swarm on ``problem`` with the ``pso`` planner's ``options`` (``stop`` checked every step)."""
    o = options
    if problem.sensor is not None:
        return plan_sensing3(problem, o, recording=recording, stop=stop)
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


def plan_sensing3(problem: Problem, options: PSOOptions, *, recording: Recording = Recording(),
                  stop: Stop = NEVER) -> PlanResult:
    """The sensing swarm on ``problem`` (it has a ``sensor``; see the module docstring)."""
    o = options
    if o.followers not in TEAM_RULES:
        raise InputError(f"{o.followers!r} does not run with --sensing in a voxel world; --followers there: "
                         f"{', '.join(TEAM_RULES)}", field="followers")
    if o.field != "geodesic":
        raise InputError(f"--followers {o.followers} walks the ways of the geodesic field (--field geodesic) "
                         f"with --sensing in a voxel world, got {o.field!r}", field="field")
    t0 = time.perf_counter()
    grid = problem.grid
    start = tuple(int(v) for v in problem.start_cell)
    cells = formation3(grid.blocked, start, o.robots)
    if problem.given_step_limit is not None:
        limit = problem.given_step_limit
    else:  # explorers may need to look into every free voxel
        limit = max(problem.step_limit, int((~grid.blocked).sum()))
    run = run_voxel_team(problem, cells, followers=o.followers, rounds=o.rounds, step_limit=limit,
                         recording=recording, stop=stop)
    t_sim = time.perf_counter()
    sim, belief = run.sim, run.belief
    end = tuple(int(v) for v in (sim.final.positions[run.arrival[1]] if run.arrival else sim.trail[-1]))
    try:
        path = retrace(sim.visited, start, end, belief.believed_blocked | ~belief.known)
    except ValueError:
        path = retrace(sim.visited, start, end, grid.blocked)
    status = {"goal": SOLVED, "unreachable": FAILED}.get(sim.reason, APPROXIMATE)
    if status == FAILED:
        path, end = path[:1], start
    first = None if run.arrival is None else float(run.travelled[run.arrival[1]])
    summary = {"field": o.field, "followers": o.followers, "sensing": problem.sensor.radius,
               "sensor_model": problem.sensor.model,
               "first_arrival_step": None if run.arrival is None else run.arrival[0],
               "distance_travelled": {"first": first, "total": float(run.travelled.sum())},
               "known_fraction": belief.known_fraction, "searches": run.searches, "movers": problem.walkers}
    params = {"robots": o.robots, "rounds": o.rounds, "field": o.field, "followers": o.followers,
              "record": str(recording)}
    d = run.goal_distance
    t_end = time.perf_counter()
    agents = replace(AgentRecord.of(sim, o.robots), movers=run.movers)
    return PlanResult(
        "pso", status, sim.reason, path, start, end, params,
        {"plan_s": t_end - t0, "swarm_s": t_sim - t0, "path_s": t_end - t_sim,
         **{f"{k}_s": v for k, v in run.seconds.items()}},
        agents=agents, layers={"believed_distance": np.where(np.isfinite(d), d, np.nan)}, summary=summary)


register_3d("pso", plan_voxels, senses=True)
