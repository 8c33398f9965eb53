"""The simulator behind the environments: every robot's state as arrays, one step for all of them.

:class:`SwarmCore` holds an episode in a grid or a voxel world, its dimension the world's
(:attr:`~swarmpath.world.grid.Grid.dims`): the problem (map, start, goal, sensor, movers),
the robots' cells ``(n, D)``, the occupancy grid, the known map and its goal distance, and
steps all robots at once from an action array ``(n,)`` of indices into the move table
:func:`swarmpath.cells.move_table` (``D`` 2: 0 stay, then N, NE, E, SE, S, SW, W, NW, clockwise
on screen from north; ``D`` 3: 0 stay, then the 26 neighbours, ``dz`` slowest, then ``dy``,
then ``dx``). The environments of :mod:`swarmpath.env.parallel` and :mod:`swarmpath.env.gym`
are thin views of it.

*A step*, in the order of :class:`~swarmpath.sensing.LocalWorld`:

1. the moves each robot may take now: the static legal-move bits of the map
   (:func:`~swarmpath.kernels.grids.legal_move_bits`: every cell of the box a move spans free),
   or, with sensing or movers, :meth:`LocalWorld.legal_bits_at` (believed free, sensed at this
   step, free of movers);
2. the moves are resolved for all robots at once on flat cells
   (:func:`swarmpath.kernels.env_moves.resolve_moves_flat`: lowest index first on a shared
   target, chains followed, swaps, rotations and moves that meet refused); a refused move
   leaves the robot where it is, and is reported;
3. the movers move around the robots' new cells; the robots sense; the known map's
   fields are repaired (:class:`~swarmpath.sensing.RepairableGeodesic`);
4. rewards (:mod:`.rewards`; computed in one compiled pass, :func:`~swarmpath.kernels.env_moves.settle_rewards`),
   arrivals, terminations and truncation.

Full knowledge of a static map needs no LocalWorld: the goal distance is the problem's and
the legal bits are the map's, computed once. A voxel world is known and static (no sensing, no
movers); its leader is the robot nearest the goal along the goal distance (its power is the
distance negated), a grid's the robot on the highest power of the ``field``.

In the tasks with own goals (``mapf``, ``lifelong``; :mod:`.tasks`) the robots start on drawn
cells, each reads its own goal distance (:class:`~swarmpath.env.tasks.GoalDistances`) for its
reward and its window, arrives on its goal cell, and in ``lifelong`` is given a new goal there.
"""

from __future__ import annotations

import os

import numpy as np

from ..cells import STAY, move_table
from ..errors import InputError
from ..fields import FieldParams, build_guided_field
from ..kernels.env_moves import (
    BLOCKED_ROBOT,
    BLOCKED_RULE,
    MOVED,
    STAYED,
    leader_of_cells,
    move_tables,
    resolve_moves,
    settle_rewards,
)
from ..kernels.grids import legal_move_bits
from ..problem import Problem, problem_from_arena, problem_from_blocked
from ..sensing.fields import RepairableGeodesic, RepairableRing
from ..sensing.setup import local_problem
from ..sensing.world import FullSight, LocalWorld
from ..swarm.state import formation, formation3
from ..world.arena import Arena
from ..world.generate import GENERATORS, VOXEL_FAMILIES, generate_voxels
from ..world.grid import check_blocked, rasterise
from ..world.sources import Source, load_source
from .options import EnvOptions
from .rewards import StepOutcome
from .tasks import GoalDistances, default_own_step_limit, draw_cells, draw_goal, episode_metrics, largest_region, task_rng

#: What ``infos[agent]["outcome"]`` says, by outcome code.
OUTCOMES = {STAYED: "stayed", MOVED: "moved", BLOCKED_RULE: "blocked_rule", BLOCKED_ROBOT: "blocked_robot"}


def as_source(world) -> Source:
    """The :class:`Source` of a ``world`` option (a path is read, an arena rasterised, a volume checked)."""
    if isinstance(world, Source):
        return world
    if isinstance(world, Arena):
        return Source("", "arena", rasterise(world)[0], world, world.resolution)
    if isinstance(world, (str, os.PathLike)):
        return load_source(world)
    if isinstance(world, np.ndarray) and world.ndim == 3:
        return Source("", "volume", check_blocked(world, name="world", dims=3), None, 1.0)
    raise InputError(f"must be a path, an Arena, a Source or a blocked volume (Z, Y, X), got "
                     f"{type(world).__name__}{getattr(world, 'shape', '')}", field="world")


def make_core(options: EnvOptions) -> SwarmCore:
    """The simulator of ``options`` (:class:`SwarmCore`; 27 actions in a voxel world)."""
    return SwarmCore(options)


def generated_world(options: EnvOptions, seed: int) -> tuple[np.ndarray, tuple, tuple, str]:
    """``(blocked, start, goal, name)`` of the family's world of ``seed``: an arena of
    :data:`~swarmpath.world.generate.GENERATORS`, or a volume of a voxel family."""
    if options.family in VOXEL_FAMILIES:
        b, s, g = generate_voxels(options.family, int(options.family_size["n"]), np.random.default_rng(seed))
        return b, s, g, options.family
    arena = GENERATORS[options.family](int(seed), **options.family_size)
    return arena.blocked, arena.start, arena.goal, arena.name


def episode_problem(options: EnvOptions, source: Source | None, seed: int) -> Problem:
    """The problem of an episode of ``seed``: the source's (as ``swarmpath run`` makes it), or a new
    world of the family; with its world (sensor, movers placed from ``seed``'s movers' stream)."""
    o = options
    arena_movers: tuple = ()
    if source is None:
        blocked, start, goal, name = generated_world(o, seed)
        problem = problem_from_blocked(blocked, o.start if o.start is not None else start,
                                       o.goal if o.goal is not None else goal, goal_tolerance=o.goal_tolerance,
                                       step_limit=o.max_steps, source=name)
    elif source.arena is not None:
        problem = problem_from_arena(source.arena, robots=o.robots if o.start is None else None, start=o.start,
                                     goal=o.goal, goal_tolerance=o.goal_tolerance, step_limit=o.max_steps,
                                     source=source.path)
        arena_movers = source.arena.mover_specs()
    else:
        problem = problem_from_blocked(source.blocked, o.start, o.goal, goal_tolerance=o.goal_tolerance,
                                       step_limit=o.max_steps, resolution=source.resolution, source=source.path)
    return local_problem(problem, sensing=o.sensing, sensor_model=o.sensor_model, movers=o.movers,
                         arena_movers=arena_movers, seed=int(seed))


def own_goal_episode(options: EnvOptions, source: Source | None, seed: int):
    """An episode of a task with own goals (``mapf``, ``lifelong``) of ``seed``: ``(problem, starts,
    goals, region, rng)``, the starts and goals ``(n, D)`` drawn in the map's largest free region by
    :func:`~swarmpath.env.tasks.draw_cells` from the task's stream ``rng`` (which then draws the
    lifelong task's new goals); the problem's start and goal are robot 0's."""
    o = options
    if source is None:
        blocked, _, _, name = generated_world(o, seed)
        resolution = 1.0
    else:
        blocked, name, resolution = source.blocked, source.path, source.resolution
    rng = task_rng(seed)
    region = largest_region(blocked)
    starts, goals = draw_cells(region, o.robots, rng)
    problem = problem_from_blocked(blocked, tuple(starts[0].tolist()), tuple(goals[0].tolist()), goal_tolerance=0.0,
                                   step_limit=o.max_steps, resolution=resolution, source=name)
    return problem, starts, goals, region, rng


def start_cells(problem: Problem, n: int) -> np.ndarray:
    """The robots' cells at reset ``(n, D)``: the formation round the start point, as the ``pso`` planner places them."""
    grid = problem.grid
    if grid.dims == 3:
        return formation3(grid.blocked, problem.start_cell, n)
    candidates = ~grid.blocked if problem.start_cell is not None else grid.start
    return formation(candidates, problem.start_point, n, grid.blocked)


class SwarmCore:
    """One episode of ``n`` robots (see the module docstring); ``reset`` starts one.

    Attributes (after :meth:`reset`)
    ----------
    dims : int
        The world's dimension, 2 or 3 (known on construction).
    moves : int64 (3**dims, dims)
        The move table the actions index.
    problem : Problem
    positions : int64 (n, D)
        Cells ``(x, y)`` or voxels ``(x, y, z)``, updated in place by :meth:`step`.
    active : bool (n,)
        Robots still acting (False: parked on arrival, ``terminate="each"``).
    arrived : bool (n,)
        Robots that have been in the goal region.
    t : int
        Steps taken.
    trail : list of int64 (D,)
        The leader's cell at every step, 0..t (the path a frame draws).
    """

    def __init__(self, options: EnvOptions, source: Source | None = None):
        self.options = o = options
        self.source = src = source if source is not None else None if o.world is None else as_source(o.world)
        self.dims = dims = np.ndim(src.blocked) if src is not None else 3 if o.family in VOXEL_FAMILIES else 2
        if dims not in (2, 3):
            raise InputError(f"must be a grid (H, W) or a volume (Z, Y, X), got {dims} axes", field="world")
        self.moves = move_table(dims)[0]
        coords = "(x, y)" if dims == 2 else "(x, y, z)"
        unit = ("a cell " if dims == 2 else "a voxel ") + coords
        for name in ("start", "goal"):
            if getattr(o, name) is not None and len(getattr(o, name)) != dims:
                raise InputError(f"in a {dims}D world must be {unit}, got {getattr(o, name)!r}", field=name)
        if dims == 3 and (o.sensing is not None or o.movers):
            raise InputError("a voxel world is known and static: leave sensing unset and movers 0",
                             field="sensing" if o.sensing is not None else "movers")
        if src is not None and src.arena is None and not o.own_goals and (o.start is None or o.goal is None):
            raise InputError(f"a {src.kind} map has no start or goal zone; give both start and goal {coords}",
                             source=src.path or None, field="start" if o.start is None else "goal")
        self.problem: Problem | None = None
        self.local = None
        self.own_goals = o.own_goals
        if src is not None:
            self.map_shape = tuple(src.blocked.shape)
        elif dims == 3:
            self.map_shape = (o.family_size["n"],) * 3
        else:  # a family's arenas have the shape its sizes give, whatever the seed
            self.map_shape = tuple(GENERATORS[o.family](0, **o.family_size).blocked.shape)

    # -- the episode -------------------------------------------------------------------------
    def reset(self, seed: int) -> None:
        """Start an episode; ``seed`` sets the generated world (a family), the movers' stream and
        the tasks' draws."""
        o = self.options
        self.seed = int(seed)
        n = self.n = o.robots
        if self.own_goals:
            problem, starts, goals, region, self._task_rng = own_goal_episode(o, self.source, self.seed)
            self._region_flat = np.flatnonzero(region.reshape(-1))
            self.positions = starts
            self.goals = goals
            self.goal_distances = GoalDistances(problem.grid.blocked, goals, o.view)
        else:
            problem = episode_problem(o, self.source, self.seed)
            self.positions = start_cells(problem, n).astype(np.int64)
            self.goals = np.tile(np.asarray(problem.goal_cell, dtype=np.int64), (n, 1))
            self.goal_distances = None
        self.problem = problem
        grid = problem.grid
        self.shape = grid.shape
        size = grid.blocked.size
        self.strides = np.cumprod([1, *self.shape[:0:-1]]).astype(np.int64)  # x first
        self._tables = move_tables(self.moves, self.strides)
        self.slot = np.arange(n, dtype=np.int64) if self.own_goals else np.zeros(n, dtype=np.int64)
        self.occ = np.full(size, -1, dtype=np.int32)
        self.occ[self.flat()] = np.arange(n, dtype=np.int32)
        self._claim = np.full(size, -1, dtype=np.int32)
        self._scratch = (np.zeros(n, np.int64), np.zeros(n, bool), np.zeros(n, np.int8), np.zeros(n, np.int64))
        self.outcome = np.zeros(n, dtype=np.int8)
        self.active = np.ones(n, dtype=bool)
        self.goal_mask = problem.goal_mask()
        self._goal_flat = self.goal_mask.reshape(-1)
        self.arrived = self.in_goal()
        self.t = 0
        self.entered_at = np.zeros(n, dtype=np.int64)  # the step a robot last entered its goal region
        self.goals_reached = np.zeros(n, dtype=np.int64)  # lifelong: goals each robot reached
        self.first_goal_at = np.full(n, -1, dtype=np.int64)  # lifelong: the step of its first goal
        if o.max_steps is not None:
            self.step_limit = o.max_steps
        elif self.own_goals:
            self.step_limit = default_own_step_limit(o.task, self.shape, self.goal_distances.at(self.positions))
        else:
            self.step_limit = problem.step_limit
        rw = o.rewards
        self._weights = np.array([rw.progress, rw.arrival, rw.step, rw.blocked], dtype=np.float64)
        self.done = False
        params = FieldParams()
        self.planes = None
        if problem.local:
            self.local = LocalWorld(problem, self.positions)
            self.geodesic = RepairableGeodesic.for_problem(problem, params)
            self.ring = RepairableRing.for_problem(problem, params) if o.field == "ring" else None
            self._sense()
            self.legal = None
        else:
            self.local = None
            self.geodesic = self.ring = None
            self.distance = np.ascontiguousarray(problem.goal_distance)  # flat views need no copy
            if self.own_goals:  # no shared field: every robot reads its own goal distance
                self.power = self.guide = None
            elif self.dims == 3:
                self.power, self.guide = -self.distance, None
            else:
                self.power, self.guide = build_guided_field(grid, o.field, params, problem.goal_distance)
            self.legal = legal_move_bits(grid.blocked).reshape(-1)
            self._believed = np.ascontiguousarray(grid.blocked).reshape(-1)
            self._mover_seen = np.zeros(size, dtype=bool)
            self._known = self._mover_seen
            self.all_known = True
        self._goal = self.goals[0]
        self._fields_changed()
        self.leader = self.leader_index()
        self.trail = [self.positions[self.leader].copy()]

    def _fields_changed(self) -> None:
        """The flat views the kernels read of the goal distances and the power, after a reset or a repair."""
        g = self.goal_distances
        self._reward_distance = (g.flat, g.strides, g.r) if g is not None else (self.distance.reshape(1, -1),
                                                                                self.strides, 0)
        self._power_flat = None if self.power is None else self.power.reshape(-1)

    def in_goal(self) -> np.ndarray:
        """bool ``(n,)``: the robots in their goal region now (``mapf``, ``lifelong``: on their goal cell)."""
        if self.own_goals:
            return np.all(self.positions == self.goals, axis=1)
        return self._goal_flat[self.flat()]

    def metrics(self) -> dict:
        """The episode's figures so far (:func:`~swarmpath.env.tasks.episode_metrics`): ``isr``,
        ``csr``, ``soc``, ``makespan``, ``steps``; ``lifelong`` adds ``throughput``."""
        t = self.t
        if self.options.task == "lifelong":
            success = self.goals_reached > 0
            cost = np.where(success, self.first_goal_at, t)
            return episode_metrics("lifelong", t, success, cost, int(self.goals_reached.sum()))
        success = self.in_goal()
        return episode_metrics(self.options.task, t, success, np.where(success, self.entered_at, t))

    def window_planes(self):
        """The padded planes the observation windows are copied from (built on first use, then
        kept up to date by :meth:`step`)."""
        if self.planes is None:
            from .observations import Planes

            self.planes = Planes(self)
        return self.planes

    def _sense(self) -> np.ndarray:
        """Sense, repair the fields; the flat cells whose map channels may have changed."""
        changes = self.local.sense(self.positions)
        self.geodesic.apply(changes)
        if self.ring is not None:
            self.ring.apply(changes)
        self.distance = self.geodesic.distance
        self.power = (self.ring or self.geodesic).power
        self.guide = self.geodesic.guide if self.ring is None else None
        self._fields_changed()
        belief = self.local.belief
        self.all_known = isinstance(belief, FullSight)
        self._believed = belief.believed_blocked.reshape(-1)
        self._mover_seen = self.local.mover_seen.reshape(-1)
        self._known = self._mover_seen if self.all_known else belief.known.reshape(-1)
        if self.planes is None and self.t > 0:
            return None
        seen = self.local.movers.covered_flat() if self.all_known and self.local.movers is not None \
            else (belief.sensed_now if not self.all_known else np.zeros(0, np.int64))
        return np.concatenate([changes.blocked, changes.freed, seen, self.geodesic.changed])

    # -- reading the state ---------------------------------------------------------------------
    def flat(self, cells: np.ndarray | None = None) -> np.ndarray:
        """Flat indices ``y * W + x`` (``(z * Y + y) * X + x``) of ``cells`` (default the robots')."""
        c = self.positions if cells is None else cells
        return c @ self.strides

    def legal_bits(self) -> np.ndarray:
        """uint16 (uint32 in 3D) ``(n,)``: bit ``m`` set when move ``m`` is allowed now by the map's
        rules (not other robots)."""
        if self.local is None:
            return self.legal[self.flat()]
        return self.local.legal_bits_at(self.positions)

    def leader_index(self) -> int:
        """The leader: the robot on the highest power, ties nearest the goal, then lowest index
        (:func:`swarmpath.swarm.state.leader_of`, compiled: a test says they agree)."""
        if self.own_goals:
            return 0
        return int(leader_of_cells(self._power_flat, self.positions, self.strides, self._goal))

    @property
    def known(self) -> np.ndarray:
        """bool ``(H, W)`` (``(Z, Y, X)``): the cells the swarm knows (all of them without sensing)."""
        if self.all_known:
            return np.ones(self.shape, dtype=bool)
        return self._known.reshape(self.shape)

    @property
    def believed_blocked(self) -> np.ndarray:
        """bool ``(H, W)`` (``(Z, Y, X)``): the known map (unknown cells free; movers' cells blocked where last seen)."""
        return self._believed.reshape(self.shape)

    @property
    def mover_seen(self) -> np.ndarray:
        """bool ``(H, W)`` (``(Z, Y, X)``): cells a mover was seen on."""
        return self._mover_seen.reshape(self.shape)

    # -- the step --------------------------------------------------------------------------------
    def step(self, actions: np.ndarray) -> StepOutcome:
        """Move every robot by ``actions`` (n,) (indices into ``moves``; parked robots' are ignored)."""
        if self.done:
            raise RuntimeError("the episode is over: call reset()")
        a = np.ascontiguousarray(actions, dtype=np.int64).reshape(-1)
        if a.shape != (self.n,):
            raise InputError(f"must be {self.n} move indices 0..{len(self.moves) - 1}", field="actions")
        grid_bits = self.local is None
        bits = self.legal if grid_bits else self.local.legal_bits_at(self.positions)
        before = self.positions.copy()
        active_before = self.active.copy()
        in_goal_before = self.in_goal()
        tgt, want, state, stack = self._scratch
        if resolve_moves(self.positions, a, self.active, bits, grid_bits, self.occ, self._claim, self.strides,
                         self.moves, *self._tables, self.outcome, tgt, want, state, stack) < 0:
            raise InputError(f"must be {self.n} move indices 0..{len(self.moves) - 1}", field="actions")
        # rewards on the field the moves were chosen on: before this step's sensing repairs it
        rewards = np.empty(self.n)
        arrived_now = np.empty(self.n, dtype=bool)
        settle_rewards(before, self.positions, *self._reward_distance, self.slot, self._goal_flat, self.strides,
                       self.goals, self.own_goals, self.arrived, active_before, self.outcome, self._weights, rewards,
                       arrived_now)
        if self.planes is not None:
            self.planes.move(before, self.positions, self.outcome)
        if self.local is not None:
            self.local.move_movers(before, self.positions)
            dirty = self._sense()
            if self.planes is not None:
                self.planes.refresh(self, dirty)
        self.t += 1
        in_goal = self.in_goal()
        self.entered_at[in_goal & ~in_goal_before] = self.t
        if self.options.task == "lifelong":
            self._next_goals(np.flatnonzero(arrived_now))
        self.leader = self.leader_index()
        self.trail.append(self.positions[self.leader].copy())
        mode = self.options.terminate
        if mode == "each":  # in the goal region after the step (arrived now, or placed there at reset)
            terminated = active_before & in_goal
            self.active &= ~terminated
        elif mode == "all":  # mapf: all on their goal cells at once
            terminated = np.full(self.n, bool(in_goal.all() if self.own_goals else self.arrived.all()))
        elif mode == "never":
            terminated = np.zeros(self.n, dtype=bool)
        else:
            terminated = np.full(self.n, bool(self.problem.at_goal(self.positions[self.leader])))
        over = self.t >= self.step_limit
        truncated = np.full(self.n, over) & ~terminated & active_before
        if mode != "each":
            self.active &= ~terminated
        self.active &= ~truncated
        self.done = not self.active.any()
        return StepOutcome(self.outcome.copy(), rewards, arrived_now, terminated, truncated)

    def _next_goals(self, reached: np.ndarray) -> None:
        """``lifelong``: the robots ``reached`` (indices, ascending) reached their goals at this
        step; each is given a new goal from the task's stream, in robot order."""
        if not len(reached):
            return
        self.goals_reached[reached] += 1
        first = reached[self.first_goal_at[reached] < 0]
        self.first_goal_at[first] = self.t
        for i in reached.tolist():
            self.goals[i] = draw_goal(self._region_flat, self.shape, self.positions[i], self._task_rng)
            self.goal_distances.assign(i, self.goals[i])
        self.arrived[reached] = False


def resolve_moves_reference(pos: np.ndarray, actions: np.ndarray, active: np.ndarray, bits: np.ndarray,
                            shape: tuple[int, ...]) -> tuple[np.ndarray, np.ndarray]:
    """:func:`swarmpath.kernels.env_moves.resolve_moves` in plain Python, written for clarity:
    ``(new positions (n, D), outcome codes (n,))`` (the tests' reference), in a grid or a volume of
    ``shape``. Two moves meet when their doubled midpoints ``p + q`` coincide (and they are no swap)."""
    n = len(pos)
    pos = np.asarray(pos, dtype=np.int64)
    table = move_table(len(shape))[0]
    here = {tuple(p): i for i, p in enumerate(pos.tolist())}
    outcome = np.full(n, STAYED, dtype=np.int8)
    target: dict[int, tuple[int, ...]] = {}
    claimed: set[tuple[int, ...]] = set()
    for i in range(n):
        m = int(actions[i])
        if not active[i] or m == STAY:
            continue
        if not (int(bits[i]) >> m) & 1:
            outcome[i] = BLOCKED_RULE
            continue
        t = tuple((pos[i] + table[m]).tolist())
        if t in claimed:
            outcome[i] = BLOCKED_ROBOT
            continue
        claimed.add(t)
        target[i] = t
    lost: set[int] = set()

    def goes(i: int, moves: dict[int, bool], seen: frozenset) -> bool:
        """Whether robot ``i``'s chain ends at an empty cell (``moves`` memoises, ``seen`` the path)."""
        if i in moves:
            return moves[i]
        if i in seen:
            return False  # a cycle
        j = here.get(target[i])
        ok = j is None or (j in target and j not in lost and goes(j, moves, seen | {i}))
        moves[i] = ok
        return ok

    while True:
        moves: dict[int, bool] = {}
        for i in target:
            if i not in lost:
                goes(i, moves, frozenset())
        movers = {i: (tuple(pos[i].tolist()), t) for i, t in target.items() if i not in lost and moves[i]}
        crossed = False
        for i, (p, q) in movers.items():  # by index: the lower of two that meet moves
            for j, (a, b) in movers.items():
                if j > i and i not in lost and j not in lost and (a, b) != (q, p) and \
                        all(x + y == u + v for x, y, u, v in zip(p, q, a, b)):
                    lost.add(j)
                    crossed = True
        if not crossed:
            break
    new = pos.copy()
    for i, t in target.items():
        if i not in lost and moves[i]:
            new[i] = t
            outcome[i] = MOVED
        else:
            outcome[i] = BLOCKED_ROBOT
    return new, outcome
