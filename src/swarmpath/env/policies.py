"""Policies to set beside a learner: the paper's leader + PSO rule, and a random policy.

:class:`PSOPolicy` runs the project's own swarm step (:func:`swarmpath.swarm.table.table_step`,
bit for bit the engine ``swarmpath run`` uses) on the environment's state and emits the
moves it makes as actions. Those moves obey every motion rule together, so the
environment applies them all: with the same seed and options an episode of the policy is
the run of the ``pso`` planner (``tests/test_env.py`` compares the trajectories). The
policy keeps the swarm's PSO state (velocities, personal bests) and its own random stream,
seeded as ``swarmpath run --seed`` seeds the planner's; it reads the robots' cells from the
environment at every step, so it also drives robots whose moves something else changed.
With sensing or movers it climbs the known map's field and takes only the moves the
:class:`~swarmpath.sensing.LocalWorld` allows now.

:class:`RandomPolicy` draws every robot's action uniformly from the world's moves (the nine
of a grid, the 27 of a voxel world), from its own seeded generator.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from ..cells import MOVES, STAY
from ..errors import InputError
from ..swarm.params import SwarmParams
from ..swarm.state import Arena2D, SwarmState, init_swarm
from ..swarm.table import TableWorld, draws, table_step

#: ``_MOVE_INDEX[dy + 1, dx + 1]``: the index in ``MOVES`` of the move ``(dx, dy)``.
_MOVE_INDEX = np.zeros((3, 3), dtype=np.int64)
_MOVE_INDEX[MOVES[:, 1] + 1, MOVES[:, 0] + 1] = np.arange(len(MOVES))


def move_indices(before: np.ndarray, after: np.ndarray) -> np.ndarray:
    """int64 ``(n,)``: the index in ``MOVES`` of each robot's move from ``before`` to ``after`` ``(n, 2)``."""
    d = np.asarray(after, dtype=np.int64) - np.asarray(before, dtype=np.int64)
    return _MOVE_INDEX[d[:, 1] + 1, d[:, 0] + 1]


class PSOPolicy:
    """The paper's leader + PSO followers as a policy (module docstring).

    Parameters
    ----------
    seed : int
        Seed of the policy's stream (``swarmpath run --seed``).
    **pso
        :class:`~swarmpath.swarm.params.SwarmParams` other than ``robots`` (``inertia``, ``c1``,
        ``c2``, ``v_max``, ``init_speed``, ``rounds``).
    """

    def __init__(self, seed: int = 0, **pso):
        self.seed = int(seed)
        self.pso = pso
        self.state: SwarmState | None = None

    def reset(self, core) -> None:
        """Start with the environment's episode (call after its ``reset``)."""
        if core.own_goals:
            raise InputError(f"the PSO rule climbs one shared field; it cannot play the {core.options.task} task, "
                             "whose robots have goals of their own", field="task")
        self.params = SwarmParams(robots=core.n, **self.pso)
        self.rng = np.random.default_rng(self.seed)
        h, w = core.shape
        self._legal = np.zeros((h, w), dtype=np.uint16)
        self._static = None
        if core.local is None:
            self._static = Arena2D.create(core.power, core.problem.grid.blocked, core.problem.goal_cell, core.guide)
            self._table = TableWorld.of_arena(self._static)
        self.state = init_swarm(core.positions, self._world(core), self.params, self.rng)

    def _world(self, core) -> Arena2D:
        if self._static is not None:
            return self._static
        # the step reads the legal bits at the robots' cells only: those of now
        self._legal[...] = 0
        pos = core.positions
        self._legal[pos[:, 1], pos[:, 0]] = core.legal_bits()
        return Arena2D(core.power, self._legal, tuple(core.problem.goal_cell), core.guide)

    def actions(self, core, leader_action: int | None = None) -> np.ndarray:
        """int64 ``(n,)``: every robot's move this step. ``leader_action`` replaces the leader's
        move by the rule (a learner steering the leader; an illegal one is taken as staying)."""
        if self.state is None:
            self.reset(core)
        st = self.state
        if not np.array_equal(st.positions, core.positions):  # something else moved the robots
            st = replace(st, positions=core.positions.copy())
        world = self._world(core)
        table = self._table if self._static is not None else TableWorld.of_arena(world)
        if core.local is not None:  # powers of one field: re-read the personal bests'
            st = replace(st, pbest_power=world.power[st.pbest[:, 1], st.pbest[:, 0]].copy())
        steer = None if leader_action is None else int(leader_action)
        new = table_step(st, table, self.params, *draws(self.rng, core.n, 2), steer=steer)
        self.state = new
        out = move_indices(st.positions, new.positions)
        out[~core.active] = STAY
        return out

    def act(self, env) -> dict:
        """The actions of a :class:`~swarmpath.env.parallel.SwarmParallelEnv`'s live agents."""
        a = self.actions(env.core)
        return {agent: int(a[env._index[agent]]) for agent in env.agents}


class RandomPolicy:
    """Every robot's action uniform over the world's moves (9, or 27 in a voxel world), from
    ``np.random.default_rng(seed)``."""

    def __init__(self, seed: int = 0):
        self.rng = np.random.default_rng(seed)

    def reset(self, core) -> None:
        pass

    def actions(self, core) -> np.ndarray:
        return self.rng.integers(0, len(core.moves), core.n)

    def act(self, env) -> dict:
        a = self.actions(env.core)
        return {agent: int(a[env._index[agent]]) for agent in env.agents}


def run_episode(env, policy, seed: int = 0) -> dict:
    """Run ``policy`` on a :class:`~swarmpath.env.parallel.SwarmParallelEnv` from ``reset(seed)`` to the
    end: ``{"success", "steps", "arrived", "return", "blocked", "episode"}``.

    ``success``: every agent terminated, none was truncated at the step limit (with
    ``terminate="each"``: every robot arrived; ``lifelong`` episodes only end by truncation, so
    they never succeed: read ``episode["throughput"]``); ``arrived``: robots that reached their
    goal region; ``blocked``: moves refused; ``episode``: the episode's figures
    (:meth:`~swarmpath.env.core.SwarmCore.metrics`).
    """
    env.reset(seed=seed)
    policy.reset(env.core)
    total, blocked, truncated = 0.0, 0, False
    while env.agents:
        _, rewards, _, truncs, infos = env.step(policy.act(env))
        total += sum(rewards.values())
        blocked += sum(i["outcome"].startswith("blocked") for i in infos.values())
        truncated |= any(truncs.values())
    return {"success": not truncated, "steps": env.core.t, "arrived": int(env.core.arrived.sum()),
            "return": total, "blocked": blocked, "episode": env.core.metrics()}
