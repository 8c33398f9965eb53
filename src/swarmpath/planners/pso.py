"""The paper's planner: PSO on a potential field, with a leader (sections 5.3-5.4).

The swarm of :mod:`swarmpath.swarm` climbs a power field of
:mod:`swarmpath.fields`: the leader takes the best neighbour of the field, the
followers move by PSO towards their personal best and the leader; the path is
retraced over the cells the swarm visited (:mod:`swarmpath.path`).

*Local planning* (the planner is ``local=True``): with a sensor or movers in
the problem the swarm runs in a :class:`~swarmpath.sensing.LocalWorld` on a
field repaired as the robots sense (:func:`swarmpath.swarm.local.run_local_swarm`,
whose docstring is the step; the ``followers`` rules are there and in
:mod:`swarmpath.swarm.team`: by default the leader walks down the repaired
field and the other robots spread over the frontier of the shared map). The run stops at the
first robot that arrives; the path is retraced over the visited cells to that
robot's cell, corners judged on the known walls (the robots never saw the true
map). Without a sensor or movers, exactly the full-knowledge code path.
``summary`` then adds the ``result.json`` keys of local planning: ``sensing``,
``sensor_model``, ``first_arrival_step``, ``distance_travelled``
``{"first", "total"}``, ``known_fraction``, ``repairs`` (steps whose sensing
changed the shared map: the field was repaired) and ``repair_time_s``
``{"total", "max"}`` (seconds of those repairs: timings, they differ from run to run).

*In a voxel world* (:func:`plan_voxels`, the planner's registered 3D form) the same options run
the swarm on the 26-neighbour moves: the leader climbs the 3D field, the followers move by the
step of any dimension, and the path is the shortest legal path from the start to the last
leader's voxel through the voxels some robot visited. With a sensor (``--sensing R``) the robots
know only what they sensed: the sensing swarm of :mod:`swarmpath.swarm.local_voxels` with the
``followers`` rule (``frontier``, ``dstar`` or ``nearest``, on the ``geodesic`` field). Its path
runs to the first robot at the goal through the visited voxels, its moves spanning voxels known
free (the true map where those leave the start unconnected); ``summary`` adds the keys of local
planning (``sensing``, ``sensor_model``, ``first_arrival_step``, ``distance_travelled``,
``known_fraction``), ``searches`` and ``movers`` (the random walkers among the robots, ``--movers
K``; their voxels at every step are the agent record's ``movers``).
"""

from __future__ import annotations

import time
from dataclasses import asdict, dataclass, replace
from dataclasses import field as dc_field
from typing import Literal

import numpy as np
from pydantic import Field, field_validator

from ..errors import InputError
from ..fields import DEFAULT_FIELD, FIELDS, FieldParams, build_guided_field
from ..path import retrace
from ..problem import Problem
from ..stop import NEVER, Stop
from ..swarm.local import FOLLOWERS, run_local_swarm
from ..swarm.local_voxels import run_voxel_team
from ..swarm.params import SwarmParams
from ..swarm.simulate import DEFAULT_ENGINE, Recording, check_engine, simulate
from ..swarm.state import Arena2D, formation, formation3, init_swarm, leader_of
from ..swarm.table import TableWorld
from ..swarm.team import TEAM_RULES
from .base import (
    APPROXIMATE,
    FAILED,
    SOLVED,
    AgentFrame,
    AgentRecord,
    PlanHooks,
    PlanResult,
    failed,
)
from .options import PlannerOptions
from .registry import PlannerSpec, register, register_3d

_S = SwarmParams()
_F = FieldParams()


class PSOOptions(PlannerOptions):
    """Options of the paper's planner: the swarm's PSO parameters and the power field."""

    robots: int = Field(_S.robots, ge=1, le=1_000_000, description="Number of robots (paper: 30).")
    inertia: float = Field(_S.inertia, ge=0, le=1, description="PSO inertia weight w.")
    c1: float = Field(_S.c1, ge=1, le=4, description="PSO cognitive factor C1 (paper section 5.1).")
    c2: float = Field(_S.c2, ge=1, le=4, description="PSO social factor C2 (paper section 5.1).")
    v_max: float = Field(_S.v_max, gt=0, le=1000, description="Largest PSO speed, cells/step.")
    init_speed: float = Field(_S.init_speed, ge=0, le=1000,
                              description="Initial velocities are uniform in [-init_speed, init_speed] per axis, cells/step.")
    rounds: int = Field(_S.rounds, ge=1, le=16, description="Conflict resolution rounds per step.")
    field: str = Field(DEFAULT_FIELD, description="Power field: geodesic (obstacle-aware) or ring (the paper's).",
                       json_schema_extra={"enum": list(FIELDS)})
    source_power: float = Field(_F.source_power, gt=0, le=1e12, description="Power P0 of the goal source.")
    ring_spacing: float = Field(_F.ring_spacing, ge=1, le=1e6, description="Spacing of the ring field's circles, cells.")
    vicinity_cost: float = Field(_F.vicinity_cost, ge=0, le=1e6,
                                 description="Extra path cost of a move touching a vicinity cell (geodesic field).")
    engine: Literal["fast", "table", "reference"] = Field(
        DEFAULT_ENGINE, description="The compiled engine, the compiled step of any dimension (the 3D engine; "
                                    "without sensing) or the numpy reference step (the same results).")
    followers: Literal[FOLLOWERS] = Field(
        FOLLOWERS[0], description="The robots' rule with sensing (--sensing or movers): frontier (the leader walks "
                                  "down the repaired field, every other robot to a frontier cell of the shared map "
                                  "of its own, the most promising first), dstar (every robot walks down the field: "
                                  "D* Lite robots sharing one map), nearest (every robot to its nearest frontier "
                                  "cell until the goal is sensed: Yamauchi's exploration) or paper (Eq. 5.4: PSO "
                                  "followers towards the personal best and the leader); all but paper need the "
                                  "geodesic field.")

    @field_validator("field")
    @classmethod
    def _known_field(cls, v: str) -> str:
        if v not in FIELDS:
            raise ValueError(f"unknown field {v!r}; allowed: {', '.join(FIELDS)}")
        return v


@dataclass
class PSOPlanner:
    """Particle swarm with a leader climbing the power field.

    Parameters
    ----------
    swarm : SwarmParams
        Robot count and PSO parameters.
    field : str
        Name of the power field (see :data:`swarmpath.fields.FIELDS`).
    field_params : FieldParams
        Parameters of the field.
    recording : Recording
        Which frames of robot positions to keep.
    engine : {"fast", "table", "reference"}
        The compiled swarm engine, the compiled step of any dimension (the 3D engine;
        not with sensing) or the numpy reference step (the same results).
    hooks : PlanHooks or None
        Progress and live-step callbacks.
    """

    swarm: SwarmParams = dc_field(default_factory=SwarmParams)
    field: str = DEFAULT_FIELD
    field_params: FieldParams = dc_field(default_factory=FieldParams)
    recording: Recording = dc_field(default_factory=Recording)
    engine: str = DEFAULT_ENGINE
    hooks: PlanHooks | None = None
    followers: str = FOLLOWERS[0]
    name: str = "pso"

    def __post_init__(self) -> None:
        check_engine(self.engine)

    @classmethod
    def from_options(cls, options: PSOOptions, hooks: PlanHooks | None = None) -> PSOPlanner:
        o = options
        hooks = hooks or PlanHooks()
        return cls(
            swarm=SwarmParams(robots=o.robots, inertia=o.inertia, c1=o.c1, c2=o.c2, v_max=o.v_max,
                              init_speed=o.init_speed, rounds=o.rounds),
            field=o.field,
            field_params=FieldParams(source_power=o.source_power, ring_spacing=o.ring_spacing,
                                     vicinity_cost=o.vicinity_cost),
            recording=hooks.recording, engine=o.engine, hooks=hooks, followers=o.followers,
        )

    def parameters(self) -> dict:
        return {
            **asdict(self.swarm),
            "field": self.field,
            **asdict(self.field_params),
            "engine": self.engine,
            "record": str(self.recording),
        }

    def initial_cells(self, problem: Problem) -> np.ndarray:
        """The robots' start cells ``(n, 2)``: the formation around the start point."""
        grid = problem.grid
        n = self.swarm.robots
        candidates = ~grid.blocked if problem.start_cell is not None else grid.start
        return formation(candidates, problem.start_point, n, grid.blocked)

    def _callbacks(self, problem: Problem, power: np.ndarray):
        hooks = self.hooks or PlanHooks()
        progress = (lambda k: hooks.progress(k, problem.step_limit)) if hooks.progress else None
        on_step = None
        if hooks.on_step is not None:
            gx, gy = problem.goal_cell

            def on_step(state):
                pos = state.positions
                hooks.on_step(AgentFrame(int(state.step), pos, leader_of(power[pos[:, 1], pos[:, 0]], pos, (gx, gy))))
        return progress, on_step

    def plan(self, problem: Problem, rng: np.random.Generator) -> PlanResult:
        if problem.local:
            return self.plan_local(problem, rng)
        t0 = time.perf_counter()
        grid = problem.grid
        power, guide = build_guided_field(grid, self.field, self.field_params, problem.goal_distance)
        t_field = time.perf_counter()
        cells = self.initial_cells(problem)
        if guide is not None and not np.isfinite(guide.distance[cells[:, 1], cells[:, 0]]).any():
            # the field knows every distance: no robot can reach the goal
            return failed(self.name, problem, "unreachable", self.parameters(), layers={"power": power},
                          timings={"plan_s": time.perf_counter() - t0, "field_s": t_field - t0})
        world = Arena2D.create(power, grid.blocked, grid.goal_cell, guide)
        state = init_swarm(cells, world, self.swarm, rng)
        progress, on_step = self._callbacks(problem, power)
        if on_step is not None:
            on_step(state)
        sim = simulate(
            world, state, self.swarm, rng,
            step_limit=problem.step_limit, at_goal=problem.at_goal, recording=self.recording,
            progress=progress, on_step=on_step, engine=self.engine, goal_mask=problem.goal_mask(),
            stop=(self.hooks or PlanHooks()).stop,
        )
        t_sim = time.perf_counter()
        start = tuple(int(v) for v in problem.start_point)  # every planner's start cell (Problem.start_point)
        end = tuple(int(v) for v in sim.trail[-1])
        path = retrace(sim.visited, start, end, grid.blocked)
        t_end = time.perf_counter()
        agents = AgentRecord.of(sim, self.swarm.robots)
        return PlanResult(
            planner=self.name,
            status=SOLVED if sim.reason == "goal" else APPROXIMATE,
            reason=sim.reason,
            path=path,
            start=start,
            end=end,
            parameters=self.parameters(),
            timings={"plan_s": t_end - t0, "field_s": t_field - t0, "swarm_s": t_sim - t_field,
                     "path_s": t_end - t_sim},
            agents=agents,
            layers={"power": power},
            summary={"field": self.field},
        )


    def plan_local(self, problem: Problem, rng: np.random.Generator) -> PlanResult:
        """The sensing swarm (see the module docstring): ``problem`` has a sensor or movers."""
        t0 = time.perf_counter()
        hooks = self.hooks or PlanHooks()
        cells = self.initial_cells(problem)
        params = {**self.parameters(), "followers": self.followers}
        progress = (lambda k: hooks.progress(k, problem.step_limit)) if hooks.progress else None
        on_step = None
        if hooks.on_step is not None:
            def on_step(k, pos, lead, world):  # with what is known and the movers: the web app's fog
                hooks.on_step(AgentFrame.local(k, pos, lead, world))
        run = run_local_swarm(problem, cells, self.swarm, rng, field=self.field, field_params=self.field_params,
                              engine=self.engine, followers=self.followers, recording=self.recording,
                              on_step=on_step, progress=progress, stop=hooks.stop)
        t_sim = time.perf_counter()
        world = run.world
        start = tuple(int(v) for v in problem.start_point)
        if run.reason == "goal":
            _, robot = run.arrival
            end = tuple(int(v) for v in run.final.positions[robot])
        else:
            end = tuple(int(v) for v in run.trail[-1])
        walls = world.known_walls()
        path = retrace(run.visited, start, end, walls)
        t_end = time.perf_counter()
        agents = AgentRecord(trail=run.trail, leader=run.leader, robots=self.swarm.robots, frames=run.frames,
                             frame_steps=run.frame_steps, visited=run.visited,
                             known_at=np.array(world.known_at, dtype=np.int32), movers=world.mover_track())
        rep = run.repair_seconds
        summary = {"field": self.field, **world.summary(), "repairs": len(rep),
                   "repair_time_s": {"total": float(sum(rep)), "max": float(max(rep, default=0.0))}}
        status = {"goal": SOLVED, "unreachable": FAILED}.get(run.reason, APPROXIMATE)
        if status == FAILED:
            path, end = path[:1], start
        return PlanResult(
            planner=self.name, status=status, reason=run.reason, path=path, start=start, end=end,
            parameters=params,
            timings={"plan_s": t_end - t0, "swarm_s": t_sim - t0, "path_s": t_end - t_sim,
                     **{f"{k}_s": v for k, v in run.seconds.items()}},
            agents=agents, layers={"power": run.power}, summary=summary,
            stats={"steps": run.steps},
        )


def unused_options(o: PSOOptions, problem: Problem) -> dict[str, str]:
    """The options a run of ``o`` on ``problem`` does not use, and why."""
    idle = {}
    if o.field != "ring":
        idle["ring_spacing"] = "used only with {field} ring"
    if o.field != "geodesic":
        idle["vicinity_cost"] = "used only with {field} geodesic"
    if not problem.local:
        idle["followers"] = "used only with {sensing} R or moving obstacles (robots that sense)"
    elif o.followers != "paper":
        why = (f"with {{followers}} {o.followers} the robots walk the shared map, not by PSO; "
               "used only with {followers} paper or without sensing")
        idle.update(dict.fromkeys(("inertia", "c1", "c2", "v_max", "init_speed", "engine"), why))
    return idle


SPEC = register(PlannerSpec(
    name="pso",
    bytes_per_cell=72,
    options=PSOOptions,
    factory=PSOPlanner.from_options,
    description="The paper's swarm: a leader climbing a power field, PSO followers (Sarma, Lohit, Jayaraj).",
    knowledge="full",
    moves_agents=True,
    agents_option="robots",
    local=True,
    unused=unused_options,
))


# --------------------------------------------------------------------------- voxel worlds


def plan_voxels(problem: Problem, options: PSOOptions, rng: np.random.Generator, *,
                recording: Recording = Recording(), stop: Stop = NEVER) -> PlanResult:
    """Run the swarm on ``problem`` with the ``pso`` planner's ``options`` (``stop`` checked every step)."""
    o = options
    if problem.sensor is not None:
        return plan_sensing3(problem, o, recording=recording, stop=stop)
    if problem.movers or problem.walkers:
        raise InputError("movers in a voxel world meet the sensing swarm only; give --sensing R", field="movers")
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
               "known_fraction": belief.known_fraction, "searches": run.searches,
               "movers": len(problem.movers) + problem.walkers}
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
