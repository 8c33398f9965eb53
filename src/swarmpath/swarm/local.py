"""The sensing swarm (issue 14): the paper's swarm moving in a :class:`~swarmpath.sensing.LocalWorld`.

The robots know only what any of them has sensed (the shared map of the
world's :class:`~swarmpath.sensing.Belief`, unknown cells free); the power
field is a :class:`~swarmpath.sensing.RepairableGeodesic` (or ``ring``) of
that map, repaired every step from what changed. The swarm steps as in full
knowledge (:func:`swarmpath.swarm.step`, or :class:`~swarmpath.swarm.fast.FastSwarm`
bit for bit), on an :class:`~swarmpath.swarm.Arena2D` whose arrays this loop
keeps current. *A step* ``t = 0, 1, ...``::

    changes = world.sense(pos)                 # 1. every robot senses; the shared map takes it
    field.apply(changes, watch=pos + pbest)    # 2. the field is repaired (bounded: exact where read)
    power.flat[changed] = field.power...       #    the arena's copies patched where values changed
    refresh                                    # 3. the powers the swarm remembers, re-read
    legal[pos] = world.legal_bits_at(pos)      # 4. the moves allowed now, at the robots' cells
    followers' attractors (FOLLOWERS)          # 5. the follower rule
    swarm step (fast or reference)             # 6. leader and followers move (motion rules)
    world.move_movers(pos, new)                # 7. the movers move; records grow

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

*Follower rules* (:data:`FOLLOWERS`, the ``followers`` option of ``pso``):

``paper``
    Eq. 5.4 unchanged: the cognitive term pulls towards the robot's personal
    best, the social term towards the leader.
``frontier``
    The cognitive term pulls towards a *frontier cell*: a known free cell next
    to an unknown one. Every ``FRONTIER_EVERY`` steps the frontier cells are
    ranked by the believed goal distance plus the path distance from the leader
    (their cost), and follower ``k`` (in index order) is given one of the
    ``followers`` cheapest, spread out so that no two share a neighbourhood of
    ``FRONTIER_SPACING`` cells; its personal best becomes that cell (the power
    it is compared by is that cell's, in the same field). Followers so go and
    sense the most promising unknown cells around the leader's route: a dead
    end is found before the leader walks into it, and a robot that finds the
    better way becomes the leader (highest power). The leader climbs the
    repaired field as in ``paper``. Only what the robots sensed is used (the
    belief's known cells and the repaired field). It costs a search of the
    believed map from the leader every ``FRONTIER_EVERY`` steps (on a
    1024 x 1024 map, tens of ms): a rule for the maps of the benchmarks, not
    for the largest.

Results (:class:`LocalRun`): stops when the first robot stands where
``problem.at_goal`` holds (``goal``; the first arrival counts: leader or
follower), at the step limit (``step_limit``), or, with the ``geodesic``
field, when no robot has a finite believed distance and the known walls alone
cut the goal off (``unreachable``: the believed walls are real, the unknown
cells optimistic, so that is a proof).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np

from ..errors import InputError
from ..fields.params import FieldParams, LeaderGuide
from ..problem import Problem
from ..search.geodesic import geodesic_distance
from ..sensing.belief import Changes
from ..sensing.fields import RepairableGeodesic, repairable_field
from ..sensing.world import LocalWorld
from .fast import FastSwarm
from .params import SwarmParams
from .reference import step as reference_step
from .simulate import Recording, check_engine

#: The engines of the sensing swarm: the compiled 2D engine (patched in place as the map is
#: learnt) or the reference step.
LOCAL_ENGINES = ("fast", "reference")
from .state import Arena2D, SwarmState, init_swarm, leader_of

#: The follower rules (see the module docstring).
FOLLOWERS = ("paper", "frontier")
#: ``frontier``: steps between two assignments of frontier cells to the followers.
FRONTIER_EVERY = 4
#: ``frontier``: two followers' frontier cells are at least this far apart (Chebyshev, cells).
FRONTIER_SPACING = 3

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
                 followers: str = "paper", validate: bool = False):
        check_engine(engine, LOCAL_ENGINES, "with sensing or movers")
        if followers not in FOLLOWERS:
            raise InputError(f"must be one of {', '.join(FOLLOWERS)}, got {followers!r}", field="followers")
        self.problem, self.params, self.rng = problem, params, rng
        self.engine, self.followers = engine, followers
        pos = np.asarray(cells, dtype=np.int64).reshape(-1, 2).copy()
        self.world = LocalWorld(problem, pos, validate=validate)
        self.field = repairable_field(field, problem, field_params)
        self.guided = isinstance(self.field, RepairableGeodesic)
        h, w = self.shape = problem.grid.shape
        self.goal_cell = tuple(problem.grid.goal_cell)
        # the arena's arrays: copies of the field's, patched where a repair changed a value
        self.power = np.array(self.field.power, dtype=np.float64, order="C")
        self.distance = np.array(self.field.distance, dtype=np.float64, order="C") if self.guided else None
        self.legal = np.zeros((h, w), dtype=np.uint16)
        guide = LeaderGuide(self.distance) if self.guided else None
        self.arena = Arena2D(self.power, self.legal, self.goal_cell, guide)
        self.repair_seconds: list[float] = []
        #: seconds spent, by part of the step: ``sense`` (the world's sensing), ``repair`` (the field's
        #: repairs and the arena's patches), ``prepare`` (re-reading powers, legal bits, attractors),
        #: ``step`` (the swarm's step) and ``movers`` (the movers and the world's records)
        self.seconds = {"sense": 0.0, "repair": 0.0, "prepare": 0.0, "step": 0.0, "movers": 0.0}
        self.step = 0
        self._watch_pbest = pos  # before the swarm exists, the personal bests are the start cells
        self._sense_and_repair(pos)
        state = init_swarm(pos, self.arena, params, rng)
        self.fast = FastSwarm(self.arena, state, params) if engine == "fast" else None
        self.state = state
        self._occ = None
        if self.fast is None:
            self._occ = np.full((h, w), -1, dtype=np.int32)
            self._occ[pos[:, 1], pos[:, 0]] = np.arange(len(pos), dtype=np.int32)
        self._buf_trail = np.zeros((1, 2), dtype=np.int64)
        self._buf_lead = np.zeros(1, dtype=np.int64)
        self._frontier_at = -FRONTIER_EVERY
        self._targets: np.ndarray | None = None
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
        if self.followers == "frontier":
            self._assign_frontier()
            if self.guided and self.field.pending:  # the frontier cells' power exact too (they are read now)
                self._repair(Changes(_NONE, _NONE, self.shape), pos)
        pnow = self.power[pos[:, 1], pos[:, 0]]
        pbp = self.power[self.pbest[:, 1], self.pbest[:, 0]]
        self._leader = leader_of(pnow, pos, self.goal_cell)
        self.legal[pos[:, 1], pos[:, 0]] = self.world.legal_bits_at(pos)
        if self.fast is not None:
            self.fast.pnow[:] = pnow
            self.fast.pbp[:] = pbp
            self.fast.scalars[0]["leader"] = self._leader
        else:
            self.state = replace(self.state, pbest_power=pbp)

    def _assign_frontier(self) -> None:
        """``frontier``: each follower's personal best becomes a frontier cell (module docstring)."""
        if self.step - self._frontier_at < FRONTIER_EVERY and self._targets is not None:
            self._set_targets(self._targets)
            return
        self._frontier_at = self.step
        pos = self.positions
        lead = leader_of(self.power[pos[:, 1], pos[:, 0]], pos, self.goal_cell)
        targets = frontier_targets(self.world, self.distance if self.guided else None, pos, lead,
                                   self.goal_cell)
        if targets is None:
            self._targets = None
            return
        self._targets = targets
        self._set_targets(targets)

    def _set_targets(self, targets: np.ndarray) -> None:
        pos = self.positions
        lead = leader_of(self.power[pos[:, 1], pos[:, 0]], pos, self.goal_cell)
        pb = self.pbest.copy()
        mask = np.arange(len(pos)) != lead
        pb[mask] = targets[mask]
        if self.fast is not None:
            self.fast.pbest[:] = pb
        else:
            self.state = replace(self.state, pbest=pb)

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
        if self.fast is not None:
            self.fast.advance(self.rng, 1, trail=self._buf_trail, leaders=self._buf_lead, visited=visited)
        else:
            self.state = reference_step(self.state, self.arena, self.params, self.rng, self._occ)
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


def frontier_targets(world: LocalWorld, distance: np.ndarray | None, pos: np.ndarray, lead: int,
                     goal_cell: tuple[int, int]) -> np.ndarray | None:
    """``frontier``: a frontier cell ``(x, y)`` for every robot, int64 ``(n, 2)`` (row ``lead`` unused).

    Frontier cells are known, believed free cells with an unknown 4-neighbour, reachable from
    the leader over believed-free cells. Each is ranked by its path distance from the leader plus its believed goal distance (``distance``; without it, the octile distance);
    the cheapest are taken greedily, no two within :data:`FRONTIER_SPACING` (Chebyshev), and
    dealt to the followers in index order, round robin. None when there is no frontier."""
    known = world.belief.known
    blocked = world.believed_blocked
    h, w = known.shape
    free_known = known & ~blocked
    unknown = ~known
    near_unknown = np.zeros_like(known)
    near_unknown[1:, :] |= unknown[:-1, :]
    near_unknown[:-1, :] |= unknown[1:, :]
    near_unknown[:, 1:] |= unknown[:, :-1]
    near_unknown[:, :-1] |= unknown[:, 1:]
    frontier = free_known & near_unknown
    if not frontier.any():
        return None
    reach = geodesic_distance(blocked, tuple(int(v) for v in pos[lead]))
    fy, fx = np.nonzero(frontier & np.isfinite(reach))
    if len(fx) == 0:
        return None
    if distance is not None:
        togo = distance[fy, fx]
    else:
        dx, dy = np.abs(fx - goal_cell[0]), np.abs(fy - goal_cell[1])
        togo = np.maximum(dx, dy) + (math.sqrt(2) - 1) * np.minimum(dx, dy)
    cost = reach[fy, fx] + togo
    ok = np.isfinite(cost)
    fx, fy, cost = fx[ok], fy[ok], cost[ok]
    if len(fx) == 0:
        return None
    order = np.lexsort((fx, fy, cost))
    n = len(pos)
    want = max(n - 1, 1)
    taken: list[int] = []
    taken_mask = np.zeros((h, w), dtype=bool)
    s = FRONTIER_SPACING
    for j in order.tolist():
        x, y = int(fx[j]), int(fy[j])
        if taken_mask[max(y - s + 1, 0):y + s, max(x - s + 1, 0):x + s].any():
            continue
        taken.append(j)
        taken_mask[y, x] = True
        if len(taken) >= want:
            break
    cells = np.stack([fx[taken], fy[taken]], axis=1).astype(np.int64)
    out = np.repeat(cells[:1], n, axis=0)
    k = 0
    for i in range(n):
        if i == lead:
            continue
        out[i] = cells[k % len(cells)]
        k += 1
    return out


def run_local_swarm(problem: Problem, cells: np.ndarray, params: SwarmParams, rng: np.random.Generator, *,
                    field: str = "geodesic", field_params: FieldParams = _FIELD, engine: str = "fast",
                    followers: str = "paper", recording: Recording = _ALL, validate: bool = False,
                    on_step: Callable[[int, np.ndarray, int, LocalWorld], None] | None = None,
                    progress: Callable[[int], None] | None = None) -> LocalRun:
    """Run the sensing swarm on ``problem`` from ``cells`` until the first arrival or the step limit.

    Parameters as :class:`LocalSwarm`, plus ``recording`` (the frames kept), ``on_step(step,
    positions, leader, world)`` after every step (and at step 0) and ``progress(step)`` every 64 steps.
    The step limit is ``problem.step_limit``.
    """
    swarm = LocalSwarm(problem, cells, params, rng, field=field, field_params=field_params, engine=engine,
                       followers=followers, validate=validate)
    world = swarm.world
    h, w = problem.grid.shape
    pos = swarm.positions.copy()
    n = len(pos)
    visited = np.zeros((h, w), dtype=bool)
    visited[pos[:, 1], pos[:, 0]] = True
    trail, leaders = [pos[swarm.leader].copy()], [swarm.leader]
    frames, frame_steps = [], []
    if recording.keeps(0, False):
        frames.append(pos.astype(np.int32))
        frame_steps.append(0)
    if on_step is not None:
        on_step(0, pos, swarm.leader, world)
    limit = problem.step_limit
    reason = "goal" if world.first_arrival is not None else "step_limit"
    k = 0
    while reason != "goal" and k < limit:
        if swarm.unreachable():
            reason = "unreachable"
            break
        pos = swarm.advance(visited)
        k += 1
        trail.append(pos[swarm.leader].copy())
        leaders.append(swarm.leader)
        done = world.first_arrival is not None
        if done:
            reason = "goal"
        if recording.keeps(k, done or k == limit):
            frames.append(pos.astype(np.int32))
            frame_steps.append(k)
        if on_step is not None:
            on_step(k, pos, swarm.leader, world)
        if progress is not None and (k % 64 == 0 or done):
            progress(k)
    if recording.mode == "leader":
        frames = []
    return LocalRun(
        reason=reason, steps=k, trail=np.asarray(trail, dtype=np.int64).reshape(-1, 2),
        leader=np.asarray(leaders, dtype=np.int64), visited=visited,
        frames=np.asarray(frames, dtype=np.int32).reshape(-1, n, 2) if frames else None,
        frame_steps=np.asarray(frame_steps, dtype=np.int64), world=world,
        repair_seconds=list(swarm.repair_seconds), final=swarm.swarm_state(),
        power=swarm.power.copy(), seconds=dict(swarm.seconds))


__all__ = ["FOLLOWERS", "LocalRun", "LocalSwarm", "frontier_targets", "run_local_swarm"]
