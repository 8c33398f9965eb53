"""The one simulation loop of the swarm in a voxel world, with either engine.

``engine="fast"`` (or ``"table"``, the same here) steps with the compiled step of any dimension
(:mod:`swarmpath.kernels.table_swarm`, which also runs 2D grids), ``"reference"`` with
:func:`swarmpath.swarm.voxel.step3`; both draw the same random
numbers (:func:`~swarmpath.swarm.voxel.draws3`) and give the same run. The loop is the
2D one (:func:`swarmpath.swarm.simulate.run_steps`, any dimension): it records the
leader of every step (``trail``, ``leader``), the voxels any robot visited, and the
frames :class:`~swarmpath.swarm.simulate.Recording` keeps; it stops when the leader is
within the goal tolerance or at the step limit.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from ..stop import NEVER, Stop
from ..kernels.grids import legal_move_bits
from .params import SwarmParams
from .simulate import Recording, Simulation, check_engine, run_steps
from .table import TableWorld
from .table_engine import TableEngine
from .voxel import SwarmState3, World3D, draws3, step3


#: What a run of the swarm produced in a voxel world: the 2D :class:`~swarmpath.swarm.simulate.Simulation`
#: with three coordinates (``trail`` ``(steps + 1, 3)``, ``visited`` ``(Z, Y, X)``, ``frames`` ``(F, n, 3)``).
Simulation3 = Simulation


def simulate3(world: World3D, state: SwarmState3, params: SwarmParams, rng: np.random.Generator, *,
              step_limit: int, at_goal: Callable[[np.ndarray], bool], recording: Recording = Recording(),
              engine: str = "fast", on_step: Callable[[SwarmState3], None] | None = None,
              stop: Stop = NEVER) -> Simulation3:
    """Step the swarm until the leader is at the goal or ``step_limit`` steps were made
    (the loop of :func:`swarmpath.swarm.simulate.run_steps`, ``stop`` checked every step)."""
    check_engine(engine)
    n = len(state.positions)
    if engine == "reference":
        legal = legal_move_bits(world.blocked)

        def advance(st):
            return step3(st, world, params, *draws3(rng, n), legal)
    else:
        fast = TableEngine(TableWorld.of_volume(world), state.positions)

        def advance(st):
            return fast.step(st, params, *draws3(rng, n))
    return run_steps(world.power, world.goal_cell, state, advance, step_limit=step_limit, at_goal=at_goal,
                     recording=recording, on_step=on_step, stop=stop)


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
