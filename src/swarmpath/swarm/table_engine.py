"""The compiled step of any dimension (:mod:`swarmpath.kernels.table_swarm`) as a step function.

:class:`TableEngine` holds the kernel's world and scratch for one run and steps a
state as :func:`swarmpath.swarm.table.table_step` does, bit for bit. The 3D loop
(:func:`swarmpath.swarm.simulate.simulate` of a :class:`~swarmpath.swarm.table.TableWorld`) steps with it; the 2D loop
(:func:`swarmpath.swarm.simulate.simulate`) with ``engine="table"``.
"""

from __future__ import annotations

import numpy as np

from ..kernels import table_swarm as kts
from .params import SwarmParams
from .table import TableWorld


class TableEngine:
    """The compiled step on ``world`` for a swarm now at ``positions`` ``(n, dim)``."""

    def __init__(self, world: TableWorld, positions: np.ndarray):
        self.kernel = kts.make_world(world.power, world.blocked, world.goal_cell, world.distance, world.extra,
                                     world.cap)
        pos = np.ascontiguousarray(positions, dtype=np.int64)
        kts.place(self.kernel, pos)
        self._move = np.empty(len(pos), dtype=np.int64)

    def step(self, state, params: SwarmParams, u: float, r: np.ndarray):
        """The state after one step with the draws ``u``, ``r`` ``(2, n, dim)``; of the type of ``state``."""
        pos = np.ascontiguousarray(state.positions, dtype=np.int64)
        new, new_vel = np.empty_like(pos), np.empty(pos.shape)
        pbest = np.array(state.pbest, dtype=np.int64)
        pbest_power = np.array(state.pbest_power, dtype=np.float64)
        lead = kts.step(self.kernel, pos, np.ascontiguousarray(state.velocities, dtype=np.float64), pbest,
                        pbest_power, params.inertia, params.c1, params.c2, params.v_max, params.rounds, u,
                        np.ascontiguousarray(r), new, new_vel, self._move)
        return type(state)(new, new_vel, pbest, pbest_power, int(lead), state.step + 1)
