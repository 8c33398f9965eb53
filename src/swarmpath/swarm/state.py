"""The swarm as arrays (paper sections 4.3 and 5.1): state, world view, formation, leader.

The state is a structure of arrays (:class:`SwarmState`): positions ``(n, 2)``
int cells, velocities ``(n, 2)`` float cells/step, personal bests ``(n, 2)`` and
their power ``(n,)``. A robot is an index. :class:`Arena2D` is what a step
needs of the world, precomputed once per run.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from ..errors import InputError
from .motion import legal_move_bits
from .params import SwarmParams


@dataclass(frozen=True, eq=False)
class SwarmState:
    """The swarm at one step; every array has one row per robot."""

    positions: np.ndarray  # (n, dim) int64 cells (x, y) or voxels (x, y, z)
    velocities: np.ndarray  # (n, dim) float64 cells/step
    pbest: np.ndarray  # (n, dim) int64 cells
    pbest_power: np.ndarray  # (n,) float64
    leader: int
    step: int = 0


@dataclass(frozen=True, eq=False)
class Arena2D:
    """What a step needs to know of the world, precomputed once per run.

    ``guide`` (a :class:`~swarmpath.field.LeaderGuide`, or None) makes the
    leader take the shortest climb of a field that knows its distances.
    """

    power: np.ndarray  # (H, W) float64 power matrix
    legal: np.ndarray  # (H, W) uint16 legal move bits
    goal_cell: tuple[int, int]
    guide: object | None = None

    @classmethod
    def create(cls, power: np.ndarray, blocked: np.ndarray, goal_cell: tuple[int, int],
               guide=None) -> "Arena2D":
        return cls(np.asarray(power, dtype=np.float64), legal_move_bits(blocked), tuple(goal_cell), guide)

    @property
    def shape(self) -> tuple[int, int]:
        return self.power.shape


def formation(candidates: np.ndarray, first: tuple[int, int], n: int, blocked: np.ndarray) -> np.ndarray:
    """The pre-aligned formation: ``n`` cells ``(n, 2)`` of ``candidates`` (bool ``(H, W)``)
    nearest ``first`` by path length inside ``candidates``, ``first`` itself first.

    Being a ball of path distance, the formation is connected. Ties in path
    length (exact: lengths are counted moves) go to the lower row, then column.
    Only the cells up to the ``n``-th nearest are searched.
    """
    from ..search.geodesic import geodesic_ball_cells

    allowed = candidates & ~blocked
    xs, ys, d = geodesic_ball_cells(~allowed, first, n)
    if len(xs) < n:
        raise InputError(
            f"only {len(xs)} free cells are connected to the start cell {first}; {n} robots need {n}",
            field="start",
        )
    order = np.lexsort((xs, ys, d))[:n]
    return np.stack([xs[order], ys[order]], axis=1).astype(np.int64)


def leader_of(power_at: np.ndarray, positions: np.ndarray, goal_cell: tuple[int, ...]) -> int:
    """Index of the robot with the highest power; ties: nearest the goal (squared distance), then
    lowest index. Any dimension: ``positions`` ``(n, dim)``, ``goal_cell`` of ``dim`` coordinates."""
    best = power_at.max()
    cand = np.flatnonzero(power_at == best)
    if len(cand) == 1:
        return int(cand[0])
    d = ((positions[cand] - np.asarray(goal_cell)) ** 2).sum(axis=1)
    return int(cand[np.argmin(d)])


def init_swarm(cells: np.ndarray, world: Arena2D, params: SwarmParams, rng: np.random.Generator) -> SwarmState:
    """Robots on ``cells`` ``(n, 2)`` with random initial velocities (paper 5.1)."""
    pos = np.asarray(cells, dtype=np.int64).copy()
    vel = rng.uniform(-params.init_speed, params.init_speed, size=pos.shape)
    p = world.power[pos[:, 1], pos[:, 0]]
    return SwarmState(pos, vel, pos.copy(), p.copy(), leader_of(p, pos, world.goal_cell), 0)



def with_step(state: SwarmState, k: int) -> SwarmState:
    return replace(state, step=k)
