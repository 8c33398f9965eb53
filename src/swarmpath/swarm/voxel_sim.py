"""The one simulation loop of the swarm in a voxel world, with either engine.

``engine="fast"`` (or ``"table"``, the same here) steps with the compiled step of any dimension
(:mod:`swarmpath.kernels.table_swarm`, which also runs 2D grids), ``"reference"`` with
:func:`swarmpath.swarm.voxel.step3`; both draw the same random
numbers (:func:`~swarmpath.swarm.voxel.draws3`) and give the same run. The loop
records the leader of every step (``trail``, ``leader``), the voxels any robot
visited, and the frames :class:`~swarmpath.swarm.simulate.Recording` keeps; it stops
when the leader is within the goal tolerance or at the step limit.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ..world.voxel import legal_move_bits3
from .params import SwarmParams
from .simulate import Recording, check_engine
from .table import TableWorld
from .table_engine import TableEngine
from .voxel import SwarmState3, World3D, draws3, leader_of3, power_at, step3


@dataclass(frozen=True, eq=False)
class Simulation3:
    """What a run of the swarm produced in a voxel world."""

    reason: str  # "goal" or "step_limit"
    steps: int
    trail: np.ndarray  # (steps + 1, 3) the leader's voxel at each step
    leader: np.ndarray  # (steps + 1,) the leader's index at each step
    visited: np.ndarray  # (Z, Y, X) bool
    frames: np.ndarray | None  # (F, n, 3)
    frame_steps: np.ndarray  # (F,)
    final: SwarmState3


def simulate3(world: World3D, state: SwarmState3, params: SwarmParams, rng: np.random.Generator, *,
              step_limit: int, at_goal: Callable[[np.ndarray], bool], recording: Recording = Recording(),
              engine: str = "fast", on_step: Callable[[SwarmState3], None] | None = None) -> Simulation3:
    """Step the swarm until the leader is at the goal or ``step_limit`` steps were made."""
    check_engine(engine)
    pos = state.positions.copy()
    vel = state.velocities.copy()
    pbest = state.pbest.copy()
    pbest_power = state.pbest_power.copy()
    n = len(pos)
    visited = np.zeros(world.shape, dtype=bool)
    visited[pos[:, 2], pos[:, 1], pos[:, 0]] = True
    frames, frame_steps = [], []
    lead = leader_of3(power_at(world.power, pos), pos, world.goal_cell)
    trail, leaders = [pos[lead].copy()], [lead]
    if recording.mode in ("all", "every"):
        frames.append(pos.copy())
        frame_steps.append(0)
    fast = TableEngine(TableWorld.of_volume(world), pos) if engine != "reference" else None
    legal = legal_move_bits3(world.blocked) if fast is None else None
    cur = SwarmState3(pos, vel, pbest, pbest_power, lead, 0)
    reason, k = "step_limit", 0
    if at_goal(pos[lead]):
        reason = "goal"
    while reason != "goal" and k < step_limit:
        u, r = draws3(rng, n)
        nxt = fast.step(cur, params, u, r) if fast is not None else step3(cur, world, params, u, r, legal)
        pos, vel, pbest, pbest_power = nxt.positions, nxt.velocities, nxt.pbest, nxt.pbest_power
        k += 1
        visited[pos[:, 2], pos[:, 1], pos[:, 0]] = True
        lead = leader_of3(power_at(world.power, pos), pos, world.goal_cell)
        trail.append(pos[lead].copy())
        leaders.append(lead)
        cur = SwarmState3(pos, vel, pbest, pbest_power, lead, k)
        if at_goal(pos[lead]):
            reason = "goal"
        if on_step is not None:
            on_step(cur)
        if recording.keeps(k, reason == "goal" or k == step_limit):
            frames.append(pos.copy())
            frame_steps.append(k)
    frames_arr = np.stack(frames).astype(np.int32) if frames else None
    return Simulation3(reason, k, np.stack(trail).astype(np.int64), np.asarray(leaders, dtype=np.int64), visited,
                       frames_arr, np.asarray(frame_steps, dtype=np.int64),
                       SwarmState3(pos.copy(), vel.copy(), pbest.copy(), pbest_power.copy(), lead, k))


def walk_simulation(path: np.ndarray, shape, reason: str) -> Simulation3:
    """The run of one robot walking ``path`` ``(k, 3)``, a move a step (the baselines' runs:
    ``astar``, ``apf``), as :func:`simulate3` reports a swarm's: frames ``(k, 1, 3)``."""
    path = np.asarray(path, dtype=np.int64).reshape(-1, 3)
    visited = np.zeros(shape, dtype=bool)
    visited[path[:, 2], path[:, 1], path[:, 0]] = True
    steps = len(path) - 1
    last = path[-1:].copy()
    final = SwarmState3(last, np.zeros((1, 3)), last.copy(), np.zeros(1), 0, steps)
    return Simulation3(reason, steps, path.copy(), np.zeros(len(path), dtype=np.int64), visited,
                       path[:, None, :].astype(np.int32), np.arange(len(path), dtype=np.int64), final)
