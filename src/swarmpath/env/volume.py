"""The simulator behind the environments in a voxel world ``(Z, Y, X)``: 27 actions.

:class:`VolumeCore` is :class:`~swarmpath.env.core.SwarmCore` for 3D worlds, with the same
attributes and methods the environments read. Robots stand on voxels ``(x, y, z)``; an
action is an index into :data:`swarmpath.cells.MOVES3` (0 stay, then the 26 neighbours, ``dz``
slowest, then ``dy``, then ``dx``, each -1, 0, 1). The motion rules are those of
:func:`swarmpath.swarm.motion.check_transition`: one voxel a step onto a free voxel, every
voxel of the box the move spans free (:func:`~swarmpath.kernels.grids.legal_move_bits`), no two
robots on one voxel, no swap and no two moves that meet. The moves are resolved by the kernel of
any dimension, :func:`swarmpath.kernels.env_moves.resolve_moves_flat`, under the rule of 2D
(lowest index first on a shared target, chains followed, cycles and meeting moves refused).

Rewards are those of :mod:`.rewards` (:func:`~swarmpath.env.rewards.step_rewards`), the
distance the 26-neighbour geodesic one (:func:`swarmpath.search.geodesic.voxel_distance`, moves
cost 1, sqrt 2, sqrt 3). The leader is the robot nearest the goal along it (ties: nearest the
goal cell, then lowest index). Observations: ``(5, S, S, S)`` windows ``window[c, w, v, u]`` of
voxel ``(x + u - R, y + v - R, z + w - R)`` (the channels of :mod:`.observations`; ``unknown``
and ``movers`` are 0: a voxel world is known and static) and a vector of 6, the goal's offset
``(gx - x, gy - y, gz - z) / max(X, Y, Z)`` and the unit direction of the legal neighbour of
least distance. Tasks: ``swarm``, ``mapf`` and ``lifelong``; no sensing and no movers.
"""

from __future__ import annotations

import math

import numpy as np

from ..cells import MOVES3
from ..errors import InputError
from ..kernels.env_moves import move_tables, resolve_moves_flat
from ..search.geodesic import voxel_distance
from ..swarm.state import formation3
from ..problem import problem_from_arena, problem_from_blocked
from ..kernels.grids import legal_move_bits
from ..world.grid import check_blocked
from ..world.generate import generate_voxels
from .rewards import StepOutcome, step_rewards
from .tasks import draw_cells, episode_metrics, largest_region, task_rng

#: Robots' observation vector length in a voxel world.
VECTOR3 = 6
_NORM = np.sqrt((MOVES3 ** 2).sum(axis=1).astype(np.float64))
_UNIT = (MOVES3 / np.maximum(_NORM, 1.0)[:, None]).astype(np.float32)


def volume_of(source) -> bool:
    """Whether a :class:`~swarmpath.world.sources.Source` holds a voxel world."""
    return source is not None and np.asarray(source.blocked).ndim == 3


def _voxel(value, name: str) -> tuple[int, int, int]:
    if not (isinstance(value, (tuple, list, np.ndarray)) and len(value) == 3 and all(
            isinstance(c, (int, np.integer)) and not isinstance(c, bool) for c in value)):
        raise InputError(f"in a voxel world must be a voxel (x, y, z) of three integers, got {value!r}", field=name)
    return int(value[0]), int(value[1]), int(value[2])


class VolumeCore:
    """One episode of ``n`` robots in a voxel world (module docstring); ``reset`` starts one.

    ``positions`` int64 ``(n, 3)`` voxels ``(x, y, z)``; the other attributes as in
    :class:`~swarmpath.env.core.SwarmCore`."""

    dims = 3
    moves = MOVES3
    vector = VECTOR3

    def __init__(self, options, source):
        o = self.options = options
        self.source = source
        if o.sensing is not None or o.movers:
            raise InputError("a voxel world is known and static: leave sensing unset and movers 0",
                             field="sensing" if o.sensing is not None else "movers")
        self.start = None if o.start is None else _voxel(o.start, "start")
        self.goal = None if o.goal is None else _voxel(o.goal, "goal")
        if source is not None and source.arena is None and not o.own_goals and (self.start is None or
                                                                               self.goal is None):
            raise InputError(f"a {source.kind} map has no start or goal zone; give both start and goal (x, y, z)",
                             source=source.path or None, field="start" if self.start is None else "goal")
        self.problem = None
        self.local = None
        self.own_goals = o.own_goals
        if source is not None:
            self.map_shape = tuple(source.blocked.shape)
        else:
            self.map_shape = (o.family_size["n"],) * 3

    # -- the episode -------------------------------------------------------------------------
    def _world(self, seed: int):
        """``(blocked, start, goal, name, arena)`` of the episode of ``seed``."""
        o, src = self.options, self.source
        if src is None:
            b, s, g = generate_voxels(o.family, int(o.family_size["n"]), np.random.default_rng(seed))
            return b, self.start or s, self.goal or g, o.family, None
        return check_blocked(src.blocked, source=src.path or None, dims=3), self.start, self.goal, src.path, src.arena

    def reset(self, seed: int) -> None:
        """Start an episode; ``seed`` sets the generated world (a family) and the tasks' draws."""
        o = self.options
        self.seed = int(seed)
        n = self.n = o.robots
        blocked, start, goal, name, arena = self._world(self.seed)
        if self.own_goals:
            rng = self._task_rng = task_rng(self.seed)
            region = largest_region(blocked)
            self._region_flat = np.flatnonzero(region.reshape(-1))
            starts, goals = draw_cells(region, n, rng)
            self.positions, self.goals = starts, goals
            problem = problem_from_blocked(blocked, tuple(starts[0].tolist()), tuple(goals[0].tolist()),
                                          goal_tolerance=0.0, step_limit=o.max_steps, source=name)
        else:
            if arena is not None:
                problem = problem_from_arena(arena, robots=n if start is None else None, start=start, goal=goal,
                                               goal_tolerance=o.goal_tolerance, step_limit=o.max_steps, source=name)
            else:
                problem = problem_from_blocked(blocked, start, goal, goal_tolerance=o.goal_tolerance,
                                              step_limit=o.max_steps, source=name)
            self.positions = formation3(problem.grid.blocked, problem.start_cell, n).astype(np.int64)
            self.goals = np.tile(np.asarray(problem.goal_cell, dtype=np.int64), (n, 1))
        self.problem = problem
        b = problem.grid.blocked
        self.shape = b.shape
        zs, ys, xs = b.shape
        self._strides = np.array([1, xs, xs * ys], dtype=np.int64)
        self._offset, self._meet_from, self._meet_to = move_tables(MOVES3, (1, xs, xs * ys))
        self.legal = legal_move_bits(b).reshape(-1)
        self.slot = np.arange(n, dtype=np.int64) if self.own_goals else np.zeros(n, dtype=np.int64)
        if self.own_goals:
            self.dists = np.stack([voxel_distance(b, tuple(g.tolist())) for g in self.goals]).reshape(n, -1)
        else:
            self.dists = np.ascontiguousarray(problem.goal_distance).reshape(1, -1)
        self.distance = self.dists[0].reshape(self.shape)
        self.cells = self.flat()
        self.occ = np.full(b.size, -1, dtype=np.int32)
        self.occ[self.cells] = np.arange(n, dtype=np.int32)
        self._claim = np.full(b.size, -1, dtype=np.int32)
        self._scratch = (np.zeros(n, np.int64), np.zeros(n, bool), np.zeros(n, np.int8), np.zeros(n, np.int64))
        self.outcome = np.zeros(n, dtype=np.int8)
        self.active = np.ones(n, dtype=bool)
        self.goal_mask = problem.goal_mask()
        self._goal_flat = self.goal_mask.reshape(-1)
        self.arrived = self.in_goal()
        self.t = 0
        self.entered_at = np.zeros(n, dtype=np.int64)
        self.goals_reached = np.zeros(n, dtype=np.int64)
        self.first_goal_at = np.full(n, -1, dtype=np.int64)
        if o.max_steps is not None:
            self.step_limit = o.max_steps
        elif self.own_goals:
            if o.task == "lifelong":
                self.step_limit = 4 * sum(self.shape)
            else:
                d = self.goal_distance_at(self.positions)
                finite = d[np.isfinite(d)]
                self.step_limit = max(64, int(math.ceil(3 * float(finite.max())))) if finite.size else 64
        else:
            self.step_limit = problem.step_limit
        self.done = False
        self.all_known = True
        self.leader = self.leader_index()
        self.trail = [self.positions[self.leader].copy()]

    # -- reading the state ---------------------------------------------------------------------
    def flat(self, cells: np.ndarray | None = None) -> np.ndarray:
        """Flat indices ``(z * Y + y) * X + x`` of ``cells`` (default the robots')."""
        c = self.positions if cells is None else cells
        return c @ self._strides

    def voxels(self, flat: np.ndarray) -> np.ndarray:
        """The voxels ``(k, 3)`` ``(x, y, z)`` of flat indices: :meth:`flat` undone."""
        z, y, x = np.unravel_index(np.asarray(flat, dtype=np.int64), self.shape)
        return np.stack([x, y, z], axis=1).astype(np.int64)

    def goal_distance_at(self, cells: np.ndarray) -> np.ndarray:
        """float64 ``(n,)``: robot ``i``'s goal distance at ``cells[i]``."""
        return self.dists[self.slot, self.flat(cells)]

    def in_goal(self) -> np.ndarray:
        if self.own_goals:
            return np.all(self.positions == self.goals, axis=1)
        return self._goal_flat[self.flat()]

    def legal_bits(self) -> np.ndarray:
        """uint32 ``(n,)``: bit ``m`` set when ``MOVES3[m]`` is allowed by the world (not other robots)."""
        return self.legal[self.flat()]

    def leader_index(self) -> int:
        if self.own_goals:
            return 0
        d = self.dists[0, self.flat()]
        g = np.asarray(self.problem.goal_cell, dtype=np.int64)
        sq = ((self.positions - g) ** 2).sum(axis=1)
        return int(np.lexsort((np.arange(self.n), sq, d))[0])

    @property
    def known(self) -> np.ndarray:
        return np.ones(self.shape, dtype=bool)

    @property
    def believed_blocked(self) -> np.ndarray:
        return self.problem.grid.blocked

    @property
    def mover_seen(self) -> np.ndarray:
        return np.zeros(self.shape, dtype=bool)

    def metrics(self) -> dict:
        t = self.t
        if self.options.task == "lifelong":
            success = self.goals_reached > 0
            return episode_metrics("lifelong", t, success, np.where(success, self.first_goal_at, t),
                                   int(self.goals_reached.sum()))
        success = self.in_goal()
        return episode_metrics(self.options.task, t, success, np.where(success, self.entered_at, t))

    # -- the step --------------------------------------------------------------------------------
    def step(self, actions: np.ndarray):
        """Move every robot by ``actions`` (n,) (indices into ``MOVES3``; parked robots' are ignored)."""
        if self.done:
            raise RuntimeError("the episode is over: call reset()")
        a = np.ascontiguousarray(actions, dtype=np.int64).reshape(-1)
        if a.shape != (self.n,) or (a.size and (a.min() < 0 or a.max() >= len(MOVES3))):
            raise InputError(f"must be {self.n} move indices 0..{len(MOVES3) - 1}", field="actions")
        before = self.positions.copy()
        active_before = self.active.copy()
        in_goal_before = self.in_goal()
        d_before = self.goal_distance_at(before)
        tgt, want, state, stack = self._scratch
        cells = self.flat()
        resolve_moves_flat(cells, a, self.active, self.legal, True, self.occ, self._claim, self._offset,
                           self._meet_from, self._meet_to, self.outcome, tgt, want, state, stack)
        self.positions = self.voxels(cells)
        in_goal = self.in_goal()
        arrived_now = in_goal & ~self.arrived
        paying = ~self.arrived
        rewards = step_rewards(self.options.rewards, d_before, self.goal_distance_at(self.positions), arrived_now,
                               paying, self.outcome)
        rewards[~active_before] = 0.0
        self.arrived |= in_goal
        self.t += 1
        self.entered_at[in_goal & ~in_goal_before] = self.t
        if self.options.task == "lifelong":
            self._next_goals(np.flatnonzero(arrived_now))
        self.leader = self.leader_index()
        self.trail.append(self.positions[self.leader].copy())
        mode = self.options.terminate
        if mode == "each":
            terminated = active_before & in_goal
            self.active &= ~terminated
        elif mode == "all":
            terminated = np.full(self.n, bool(in_goal.all() if self.own_goals else self.arrived.all()))
        elif mode == "never":
            terminated = np.zeros(self.n, dtype=bool)
        else:
            terminated = np.full(self.n, bool(self.problem.at_goal(self.positions[self.leader])))
        truncated = np.full(self.n, self.t >= self.step_limit) & ~terminated & active_before
        if mode != "each":
            self.active &= ~terminated
        self.active &= ~truncated
        self.done = not self.active.any()
        return StepOutcome(self.outcome.copy(), rewards, arrived_now, terminated, truncated)

    def _next_goals(self, reached: np.ndarray) -> None:
        """``lifelong``: a new goal from the task's stream for every robot of ``reached``, in order."""
        if not len(reached):
            return
        self.goals_reached[reached] += 1
        first = reached[self.first_goal_at[reached] < 0]
        self.first_goal_at[first] = self.t
        here = self.flat()
        b = self.problem.grid.blocked
        for i in reached.tolist():
            while True:
                g = int(self._region_flat[self._task_rng.integers(len(self._region_flat))])
                if g != here[i]:
                    break
            self.goals[i] = self.voxels([g])[0]
            self.dists[i] = voxel_distance(b, tuple(self.goals[i].tolist())).reshape(-1)
        self.arrived[reached] = False

    # -- what the robots see -------------------------------------------------------------------
    def observe(self, out: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Every robot's window ``(n, 5, S, S, S)`` and vector ``(n, 6)`` float32 (module docstring);
        with ``out`` (float32 ``(n, 5 S^3 + 6)``) written into it, the two returned arrays views of it."""
        r = int(self.options.view)
        s = 2 * r + 1
        n = self.n
        size = 5 * s ** 3
        if out is None:
            out = np.empty((n, size + VECTOR3), dtype=np.float32)
        win = out[:, :size].reshape(n, 5, s, s, s)
        vec = out[:, size:]
        zs, ys, xs = self.shape
        blocked = self.problem.grid.blocked
        walls = np.pad(blocked.astype(np.float32), r, constant_values=1.0)
        occ = np.pad(self.occ.reshape(self.shape), r, constant_values=-1)
        off = np.arange(s)
        p = self.positions
        zi = p[:, 2, None, None, None] + off[None, :, None, None]
        yi = p[:, 1, None, None, None] + off[None, None, :, None]
        xi = p[:, 0, None, None, None] + off[None, None, None, :]
        win[:, 0] = walls[zi, yi, xi]
        win[:, 1] = 0.0
        o = occ[zi, yi, xi]
        win[:, 2] = (o >= 0) & (o != np.arange(n)[:, None, None, None])
        win[:, 3] = 0.0
        k = len(self.dists)
        dp = np.pad(self.dists.reshape(k, zs, ys, xs).astype(np.float32), ((0, 0), (r, r), (r, r), (r, r)),
                    constant_values=np.inf)
        rows = self.slot[:, None, None, None]
        dc = dp[rows, zi, yi, xi]
        d0 = self.goal_distance_at(p).astype(np.float32)[:, None, None, None]
        with np.errstate(invalid="ignore"):
            field = np.clip((d0 - dc) * np.float32(1.0 / (r * math.sqrt(3.0))), -1.0, 1.0)
        win[:, 4] = np.where(np.isinf(dc) | np.isinf(d0), -1.0, field)
        vec[:, :3] = (self.goals - p) / max(self.shape)
        # the field's descent: the legal neighbour of least distance, first in MOVES3 order on ties
        flat = self.flat()
        bits = self.legal[flat].astype(np.int64)
        nb = flat[:, None] + self._offset[None, 1:]
        ok = (bits[:, None] >> np.arange(1, len(MOVES3))[None, :]) & 1 == 1
        d_nb = np.where(ok, self.dists[self.slot[:, None], np.where(ok, nb, 0)], np.inf)
        best = np.argmin(d_nb, axis=1)
        lower = d_nb[np.arange(n), best] < self.dists[self.slot, flat]
        vec[:, 3:] = np.where(lower[:, None], _UNIT[best + 1], 0.0)
        return win, vec

    def state(self) -> np.ndarray:
        """The ``(6, Z, Y, X)`` float32 state of the swarm (the channels of
        :func:`~swarmpath.env.observations.global_state`)."""
        out = np.zeros((6, *self.shape), dtype=np.float32)
        out[0] = self.problem.grid.blocked
        out[2].reshape(-1)[self.flat()] = 1.0
        if self.own_goals:
            d = self.goal_distance_at(self.positions)
            finite = np.isfinite(d)
            top = float(d[finite].max()) if finite.any() else 1.0
            out[4].reshape(-1)[self.flat()] = np.where(finite, d / max(top, 1e-12), 1.0)
            out[5].reshape(-1)[self.flat(self.goals)] = 1.0
            return out
        d = self.distance
        finite = np.isfinite(d)
        top = float(d[finite].max()) if finite.any() else 1.0
        out[4] = np.where(finite, d / max(top, 1e-12), 1.0)
        out[5] = self.goal_mask
        return out
