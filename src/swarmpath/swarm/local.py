"""The sensing swarm: the robots move in a :class:`~swarmpath.sensing.LocalWorld`.

The robots know only what any of them has sensed (the shared map of the
world's :class:`~swarmpath.sensing.Belief`, unknown cells free); the power
field is a :class:`~swarmpath.sensing.RepairableGeodesic` (or ``ring``) of
that map, repaired every step from what changed. With the paper's rule the
swarm steps as in full knowledge (:class:`~swarmpath.swarm.fast.FastSwarm`, or the
reference :func:`~swarmpath.swarm.table.table_step` bit for bit), on an
:class:`~swarmpath.swarm.Arena2D` whose arrays this loop keeps current; with a
team rule (:mod:`.team`) every robot walks the ways of the shared map. *A step*
``t = 0, 1, ...``::

    changes = world.sense(pos)                 # 1. every robot senses; the shared map takes it
    field.apply(changes, watch=pos + pbest)    # 2. the field is repaired (bounded: exact where read)
    power.flat[changed] = field.power...       #    the arena's copies patched where values changed
    refresh                                    # 3. the powers the swarm remembers, re-read; the leader
    legal[pos] = world.legal_bits_at(pos)      # 4. the moves allowed now, at the robots' cells
    step (FOLLOWERS)                           # 5. the robots move (motion rules): a team rule, or the
                                               #    paper's leader and PSO followers (fast or reference)
    world.move_movers(pos, new)                # 6. the movers move; records grow

*One field for every comparison* (step 3). A robot's personal best is a cell
and a power read from the field of an earlier step; the leader rule compares
the powers of the robots' cells now. After every repair the loop re-reads,
from the one repaired field, the power of every personal-best cell
(``pbest_power = power[pbest]``) and of every robot's cell, and picks the
leader from those (:func:`~swarmpath.swarm.leader_of`): a personal best
improves only on a cell of higher power *in this field*, and the leader is the
robot of highest power *in this field*. Under the bounded repair the cells
read are exact: the robots' and the personal bests' cells are watched (the
repair makes them and their neighbours exact, so the leader's look at its
neighbours' power and distance is exact too). ``tests/test_local_swarm.py``
checks after every step that the remembered powers equal a full rebuild's.

*The moves allowed* (step 4): the arena's legal bits are written at the
robots' cells from :meth:`~swarmpath.sensing.LocalWorld.legal_bits_at` (a move
only onto cells sensed at this step, believed free and free of movers now);
the swarm reads legal bits only at its robots' cells, so no other cell needs
them. The swarm's own rules keep robots apart. So every motion rule holds
against the true map and the movers, and no robot enters an unsensed cell.

*The robots' rules* (:data:`FOLLOWERS`, the ``followers`` option of ``pso``):
``frontier`` (the default), ``dstar`` and ``nearest`` are the team rules of
:mod:`.team` (the leader, or every robot, walks down the repaired goal field;
the others go to frontier cells of the shared map); ``paper`` is Eq. 5.4
unchanged: the cognitive term pulls towards the robot's personal best, the
social term towards the leader, and the leader climbs the repaired field. The
team rules keep no personal bests and draw no random numbers; they need the
``geodesic`` field.

Results (:class:`LocalRun`): stops when the first robot stands where
``problem.at_goal`` holds (``goal``; the first arrival counts: leader or
follower), at the step limit (``step_limit``), or, with the ``geodesic``
field, when no robot has a finite believed distance and the known walls alone
cut the goal off (``unreachable``: the believed walls are real, the unknown
cells optimistic, so that is a proof).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np

from ..errors import InputError
from ..fields.params import FieldParams, LeaderGuide
from ..problem import Problem
from ..search.geodesic import geodesic_distance
from ..stop import NEVER, Stop, current_stop
from ..sensing.belief import Changes
from ..sensing.fields import RepairableGeodesic, repairable_field
from ..sensing.world import LocalWorld
from .fast import FastSwarm
from .params import SwarmParams
from .simulate import Recording, Stepwise, check_engine, run_engine
from .table import TableWorld, draws, table_step

#: The engines of the sensing swarm: the compiled 2D engine (patched in place as the map is
#: learnt) or the reference step.
LOCAL_ENGINES = ("fast", "reference")
from .state import Arena2D, SwarmState, init_swarm, leader_of
from .team import TEAM_RULES, Team

#: The follower rules (see the module docstring): the team rules of :mod:`.team` first (the
#: first is the default), then the paper's.
FOLLOWERS = (*TEAM_RULES, "paper")

_FIELD = FieldParams()
_NONE = np.zeros(0, dtype=np.int64)
_ALL = Recording()


@dataclass(frozen=True, eq=False)
class LocalRun:
    """What a sensing swarm's run produced.

    Attributes
    ----------
    reason : str
        ``goal``, ``step_limit`` or ``unreachable``.
    steps : int
        Steps run.
    trail : int64 ``(steps + 1, 2)``
        The leader's cell at every step (the robot of highest power after the step's repair;
        the last entry: after the last step).
    leader : int64 ``(steps + 1,)``
        The leader's index at every step.
    visited : bool ``(H, W)``
        Cells some robot stood on.
    frames : int32 ``(F, n, 2)`` or None
        Recorded positions; ``frame_steps`` ``(F,)`` says at which steps.
    frame_steps : int64 ``(F,)``
    world : LocalWorld
        The world after the run (its records: first arrival, distances, known cells, movers).
    repair_seconds : list of float
        Seconds of every repair that had changes to repair (the first sensing's included).
    final : SwarmState
        The swarm after the last step.
    power : float64 ``(H, W)``
        The field's power after the last repair (the shared map's field).
    seconds : dict
        Seconds by part of the step (:attr:`LocalSwarm.seconds`).
    """

    reason: str
    steps: int
    trail: np.ndarray
    leader: np.ndarray
    visited: np.ndarray
    frames: np.ndarray | None
    frame_steps: np.ndarray
    world: LocalWorld
    repair_seconds: list
    final: SwarmState
    power: np.ndarray
    seconds: dict

    @property
    def arrival(self) -> tuple[int, int] | None:
        """``(step, robot)`` of the first arrival at the goal, None when no robot arrived."""
        return self.world.first_arrival


class LocalSwarm:
    """The swarm, its world and its repaired field: the loop of the module docstring, a step at a time.

    Parameters
    ----------
    problem : Problem
        A local problem (its ``sensor`` and ``movers``; the true map is only the world's).
    cells : int (n, 2)
        The robots' start cells ``(x, y)``.
    params : SwarmParams
    rng : np.random.Generator
        The swarm's stream (the movers draw from their own, ``problem.mover_seed``).
    field : {"geodesic", "ring"}
    field_params : FieldParams
        ``vicinity_cost`` must be 0 for ``geodesic``.
    engine : {"fast", "reference"}
        The compiled engine or the numpy reference step: the same trajectories.
    followers : {"paper", "frontier"}
    validate : bool
        The world checks every step against every motion rule (``world.violations``).
    """

    def __init__(self, problem: Problem, cells: np.ndarray, params: SwarmParams, rng: np.random.Generator, *,
                 field: str = "geodesic", field_params: FieldParams = _FIELD, engine: str = "fast",
                 followers: str = FOLLOWERS[0], validate: bool = False):
        check_engine(engine, LOCAL_ENGINES, "with sensing or movers")
        if followers not in FOLLOWERS:
            raise InputError(f"must be one of {', '.join(FOLLOWERS)}, got {followers!r}", field="followers")
        self.problem, self.params, self.rng = problem, params, rng
        self.engine, self.followers = engine, followers
        pos = np.asarray(cells, dtype=np.int64).reshape(-1, 2).copy()
        stop = current_stop()  # the set-up is a few whole-map passes: the run's stop checked between them
        self.world = LocalWorld(problem, pos, validate=validate)
        stop.check()
        if followers in TEAM_RULES and field != "geodesic":
            raise InputError(f"{followers!r} walks the ways of the geodesic field (--field geodesic); with the "
                             f"{field!r} field use --followers paper", field="followers")
        self.field = repairable_field(field, problem, field_params)
        stop.check()
        self.guided = isinstance(self.field, RepairableGeodesic)
        h, w = self.shape = problem.grid.shape
        self.goal_cell = tuple(problem.grid.goal_cell)
        # the arena's arrays: copies of the field's, patched where a repair changed a value
        self.power = np.array(self.field.power, dtype=np.float64, order="C")
        self.distance = np.array(self.field.distance, dtype=np.float64, order="C") if self.guided else None
        self.legal = np.zeros((h, w), dtype=np.uint16)
        guide = LeaderGuide(self.distance) if self.guided else None
        self.arena = Arena2D(self.power, self.legal, self.goal_cell, guide)
        stop.check()
        self.repair_seconds: list[float] = []
        #: seconds spent, by part of the step: ``sense`` (the world's sensing), ``repair`` (the field's
        #: repairs and the arena's patches), ``prepare`` (re-reading powers, legal bits, attractors),
        #: ``step`` (the swarm's step) and ``movers`` (the movers and the world's records)
        self.seconds = {"sense": 0.0, "repair": 0.0, "prepare": 0.0, "step": 0.0, "movers": 0.0}
        self.step = 0
        self._watch_pbest = pos  # before the swarm exists, the personal bests are the start cells
        self.team = Team(followers, self.shape, len(pos), params.rounds) if followers in TEAM_RULES else None
        stop.check()
        self._sense_and_repair(pos)
        stop.check()
        state = init_swarm(pos, self.arena, params, rng)
        self.fast = FastSwarm(self.arena, state, params) if engine == "fast" and self.team is None else None
        self.state = state
        self._buf_trail = np.zeros((1, 2), dtype=np.int64)
        self._buf_lead = np.zeros(1, dtype=np.int64)
        self._watch_pbest = None
        self._prepare()

    # --- the arrays the swarm reads ---------------------------------------------------------
    @property
    def positions(self) -> np.ndarray:
        return self.fast.pos if self.fast is not None else self.state.positions

    @property
    def pbest(self) -> np.ndarray:
        return self.fast.pbest if self.fast is not None else self.state.pbest

    @property
    def pbest_power(self) -> np.ndarray:
        return self.fast.pbp if self.fast is not None else self.state.pbest_power

    @property
    def leader(self) -> int:
        """The leader of the next step (highest power in the current field)."""
        return self._leader

    def swarm_state(self) -> SwarmState:
        if self.fast is not None:
            return self.fast.state()
        return self.state

    def _sense_and_repair(self, pos: np.ndarray) -> None:
        """Steps 1-2: sense from ``pos``, repair the field, patch the arena's copies."""
        t0 = time.perf_counter()
        changes = self.world.sense(pos, self.step)
        belief = self.world.belief
        if self.team is not None and self.world.sensor is not None:
            self.team.observe(belief.known, belief.believed_blocked, belief.sensed_now)
        t1 = time.perf_counter()
        self._repair(changes, pos)
        self.seconds["sense"] += t1 - t0
        self.seconds["repair"] += time.perf_counter() - t1

    def _repair(self, changes: Changes, pos: np.ndarray) -> None:
        f = self.field
        if not changes and not (self.guided and f.pending):
            return
        if self.guided:
            pbest = self.pbest if self._watch_pbest is None else self._watch_pbest
            stats = f.apply(changes, watch=np.concatenate([pos, pbest]))
        else:
            stats = f.apply(changes)
        if changes:
            self.repair_seconds.append(stats.seconds)
        ch = f.changed
        if len(ch):
            self.power.reshape(-1)[ch] = f.power.reshape(-1)[ch]
            if self.guided:
                self.distance.reshape(-1)[ch] = f.distance.reshape(-1)[ch]

    def _prepare(self) -> None:
        """Steps 3-5: re-read the remembered powers from the field, the leader, the legal bits, the attractors."""
        pos = self.positions
        pnow = self.power[pos[:, 1], pos[:, 0]]
        pbp = self.power[self.pbest[:, 1], self.pbest[:, 0]]
        self._leader = leader_of(pnow, pos, self.goal_cell)
        self.legal[pos[:, 1], pos[:, 0]] = self.world.legal_bits_at(pos)
        if self.team is not None:
            return
        if self.fast is not None:
            self.fast.pnow[:] = pnow
            self.fast.pbp[:] = pbp
            self.fast.scalars[0]["leader"] = self._leader
        else:
            self.state = replace(self.state, pbest_power=pbp)

    def _team_step(self, pos: np.ndarray) -> np.ndarray:
        """A team rule's step (:mod:`.team`): the robots' new cells."""
        gx, gy = self.goal_cell
        bits = self.legal[pos[:, 1], pos[:, 0]]
        goal_known = self.world.sensor is None or bool(self.world.belief.known[gy, gx])
        score = self.team.scores(pos, self._leader, bits, self.distance, self.world.believed_blocked, goal_known,
                                 self.step)
        return self.team.step(pos, self._leader, score, self.distance)

    def unreachable(self) -> bool:
        """Whether the known walls alone cut the goal off from every robot (a proof: the walls are
        real, unknown cells optimistic); looked at only when no robot has a finite believed distance."""
        if not self.guided:
            return False
        pos = self.positions
        if np.isfinite(self.distance[pos[:, 1], pos[:, 0]]).any():
            return False
        if self.world.movers is None:
            return True
        dist = geodesic_distance(self.world.known_walls(), self.goal_cell)
        return not np.isfinite(dist[pos[:, 1], pos[:, 0]]).any()

    def advance(self, visited: np.ndarray | None = None) -> np.ndarray:
        """Steps 6-7 and the next step's 1-5; returns the new positions (a copy)."""
        t0 = time.perf_counter()
        before = self.positions.copy()
        if self.team is not None:
            self.state = replace(self.state, positions=self._team_step(before))
        elif self.fast is not None:
            self.fast.advance(self.rng, 1, trail=self._buf_trail, leaders=self._buf_lead, visited=visited)
        else:
            n = len(before)
            self.state = table_step(self.state, TableWorld.of_arena(self.arena), self.params, *draws(self.rng, n, 2))
        after = self.positions.copy()
        if visited is not None and self.fast is None:
            visited[after[:, 1], after[:, 0]] = True
        t1 = time.perf_counter()
        self.world.move_movers(before, after)
        self.step += 1
        t2 = time.perf_counter()
        self._sense_and_repair(after)
        t3 = time.perf_counter()
        self._prepare()
        s = self.seconds
        s["step"] += t1 - t0
        s["movers"] += t2 - t1
        s["prepare"] += time.perf_counter() - t3
        return after


def run_local_swarm(problem: Problem, cells: np.ndarray, params: SwarmParams, rng: np.random.Generator, *,
                    field: str = "geodesic", field_params: FieldParams = _FIELD, engine: str = "fast",
                    followers: str = FOLLOWERS[0], recording: Recording = _ALL, validate: bool = False,
                    on_step: Callable[[int, np.ndarray, int, LocalWorld], None] | None = None,
                    progress: Callable[[int], None] | None = None, stop: Stop = NEVER) -> LocalRun:
    """Run the sensing swarm on ``problem`` from ``cells`` until the first arrival or the step limit.

    Parameters as :class:`LocalSwarm`, plus ``recording`` (the frames kept), ``on_step(step,
    positions, leader, world)`` after every step (and at step 0), ``progress(step)`` every 64 steps
    and ``stop`` (:mod:`swarmpath.stop`), checked before every step (its sensing and field repair).
    The step limit is ``problem.step_limit``.
    """
    swarm = LocalSwarm(problem, cells, params, rng, field=field, field_params=field_params, engine=engine,
                       followers=followers, validate=validate)
    world = swarm.world
    if on_step is not None:
        on_step(0, swarm.positions.copy(), swarm.leader, world)

    def step_once(_rng):
        pos = swarm.advance()
        return pos, swarm.leader

    engine_ = Stepwise(step_once, swarm.swarm_state, arrived=lambda: world.first_arrival is not None,
                       unreachable=swarm.unreachable)
    report = None if on_step is None else (lambda k: on_step(k, engine_.pos, swarm.leader, world))
    sim = run_engine(engine_, replace(swarm.swarm_state(), leader=swarm.leader), rng, problem.grid.shape, step_limit=problem.step_limit,
                     at_goal=None, goal_at_start=world.first_arrival is not None, recording=recording,
                     progress=progress, on_step=report, stop=stop)
    return LocalRun(
        reason=sim.reason, steps=sim.steps, trail=sim.trail, leader=sim.leader, visited=sim.visited,
        frames=sim.frames, frame_steps=sim.frame_steps, world=world,
        repair_seconds=list(swarm.repair_seconds), final=swarm.swarm_state(),
        power=swarm.power.copy(), seconds=dict(swarm.seconds))


__all__ = ["FOLLOWERS", "LocalRun", "LocalSwarm", "run_local_swarm"]
