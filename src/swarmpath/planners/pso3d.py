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
from dataclasses import asdict, dataclass, field

import numpy as np

from ..stop import NEVER, Stop
from ..errors import InputError
from ..fields.params import FieldParams
from ..fields.voxel import VOXEL_FIELDS, build_voxel_field
from ..search.voxel import voxel_path, voxel_path_length
from ..swarm.params import SwarmParams
from ..swarm.simulate import Recording
from ..swarm.voxel import World3D, formation3, init_swarm3
from ..swarm.local_voxels import run_voxel_team
from ..swarm.team import TEAM_RULES
from ..swarm.voxel_sim import Simulation3, simulate3
from ..voxel_problem import VoxelProblem
from .base import APPROXIMATE, FAILED, SOLVED
from .pso import PSOOptions
from .registry import register_3d


@dataclass(frozen=True, eq=False)
class VoxelPlanResult:
    """What a 3D planner produced: status, path ``(k, 3)``, the simulation (a walk of one robot
    for ``astar``), the power ``(Z, Y, X)`` (None without a field), volumes ``layers`` by name and
    the random walkers' voxels at every step ``movers`` ``(T + 1, K, 3)`` (None without)."""

    planner: str
    status: str
    reason: str
    path: np.ndarray
    start: tuple[int, int, int]
    end: tuple[int, int, int]
    parameters: dict
    timings: dict
    sim: Simulation3 | None
    power: np.ndarray | None
    robots: int
    summary: dict = field(default_factory=dict)
    layers: dict = field(default_factory=dict)
    movers: np.ndarray | None = None

    @property
    def success(self) -> bool:
        return self.status == SOLVED

    @property
    def path_length(self) -> float:
        return voxel_path_length(self.path)

    @property
    def steps(self) -> int:
        return self.sim.steps if self.sim is not None else 0


def retrace3(visited: np.ndarray, start, end, blocked: np.ndarray) -> np.ndarray:
    """The shortest legal path ``(k, 3)`` from ``start`` to ``end`` through ``visited`` voxels,
    searched in the bounding box of the visited voxels (a path through them stays inside it)."""
    visited = np.asarray(visited, dtype=bool)
    zs, ys, xs = np.nonzero(visited)
    lo = np.array([xs.min(), ys.min(), zs.min()])
    hi = np.array([xs.max(), ys.max(), zs.max()]) + 1
    box = (slice(lo[2], hi[2]), slice(lo[1], hi[1]), slice(lo[0], hi[0]))
    path = voxel_path(~visited[box], tuple(np.asarray(start) - lo), tuple(np.asarray(end) - lo),
                      corners=~np.asarray(blocked)[box])
    if path is None:
        raise ValueError(f"no path from {start} to {end} through the visited voxels")
    return path + lo


def plan_voxels(problem: VoxelProblem, options: PSOOptions, rng: np.random.Generator, *,
                recording: Recording = Recording(), stop: Stop = NEVER) -> VoxelPlanResult:
    """Run the swarm on ``problem`` with the ``pso`` planner's ``options`` (``stop`` checked every step)."""
    o = options
    if problem.sensor is not None:
        return plan_sensing3(problem, o, recording=recording, stop=stop)
    if o.field not in VOXEL_FIELDS:
        raise InputError(f"unknown field {o.field!r} for a voxel world; allowed: {', '.join(VOXEL_FIELDS)}",
                         field="field")
    swarm = SwarmParams(robots=o.robots, inertia=o.inertia, c1=o.c1, c2=o.c2, v_max=o.v_max,
                        init_speed=o.init_speed, rounds=o.rounds)
    fparams = FieldParams(source_power=o.source_power, ring_spacing=o.ring_spacing, vicinity_cost=o.vicinity_cost)
    params = {**asdict(swarm), "field": o.field, **asdict(fparams), "engine": o.engine, "record": str(recording)}
    t0 = time.perf_counter()
    grid = problem.grid
    power, guide = build_voxel_field(grid, o.field, fparams, problem.goal_distance)
    t_field = time.perf_counter()
    cells = formation3(grid.blocked, problem.start_cell, o.robots, power)
    start = tuple(int(v) for v in problem.start_cell)
    if not problem.reachable:
        return VoxelPlanResult("pso", FAILED, "unreachable", np.array([start]), start, start, params,
                               {"plan_s": time.perf_counter() - t0}, None, power, o.robots, {"field": o.field})
    world = World3D(power, grid.blocked, grid.goal_cell, None if guide is None else guide.distance)
    state = init_swarm3(cells, world, swarm, rng)
    sim = simulate3(world, state, swarm, rng, step_limit=problem.step_limit, at_goal=problem.at_goal,
                    recording=recording, engine=o.engine, stop=stop)
    t_sim = time.perf_counter()
    end = tuple(int(v) for v in sim.trail[-1])
    path = retrace3(sim.visited, start, end, grid.blocked)
    t_end = time.perf_counter()
    return VoxelPlanResult(
        "pso", SOLVED if sim.reason == "goal" else APPROXIMATE, sim.reason, path, start, end, params,
        {"plan_s": t_end - t0, "field_s": t_field - t0, "swarm_s": t_sim - t_field, "path_s": t_end - t_sim},
        sim, power, o.robots, {"field": o.field},
    )


def plan_sensing3(problem: VoxelProblem, options: PSOOptions, *, recording: Recording = Recording(),
                  stop: Stop = NEVER) -> VoxelPlanResult:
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
        path = retrace3(sim.visited, start, end, belief.believed_blocked | ~belief.known)
    except ValueError:
        path = retrace3(sim.visited, start, end, grid.blocked)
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
    return VoxelPlanResult(
        "pso", status, sim.reason, path, start, end, params,
        {"plan_s": t_end - t0, "swarm_s": t_sim - t0, "path_s": t_end - t_sim,
         **{f"{k}_s": v for k, v in run.seconds.items()}},
        sim, None, o.robots, summary, {"believed_distance": np.where(np.isfinite(d), d, np.nan)}, run.movers)


register_3d("pso", plan_voxels, senses=True)
