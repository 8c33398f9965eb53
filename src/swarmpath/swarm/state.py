"""The swarm as arrays (paper sections 4.3 and 5.1): state, world view, formation, leader.

The state is a structure of arrays (:class:`SwarmState`): positions ``(n, dims)``
int cells, velocities ``(n, dims)`` float cells/step, personal bests ``(n, dims)`` and
their power ``(n,)``. A robot is an index. :class:`Arena2D` is what the optimised 2D
engine's step needs of the world, precomputed once per run; the step of any dimension
reads a :class:`~swarmpath.swarm.table.TableWorld`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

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


def formation3(blocked: np.ndarray, first: tuple[int, int, int], n: int, power: np.ndarray | None = None
               ) -> np.ndarray:
    """``n`` free voxels ``(n, 3)`` nearest ``first`` by 26-neighbour path length, ``first`` first.

    With ``power`` ``(Z, Y, X)``, the robots besides the first take voxels of lower power
    than ``first`` when enough of them are connected to it (else any free voxels): the
    robot on the start voxel then leads from the first step, and the leader's trail,
    which the path is retraced along, begins at the start. Searched in a box around
    ``first`` grown until it holds ``n`` voxels reachable inside it; ties go to the lower
    ``z``, then ``y``, then ``x``. Being a ball of path length, the formation is connected.
    """
    x, y, z = first
    if power is not None:
        behind = np.asarray(power) < power[z, y, x]
        behind[z, y, x] = True
        cells = _ball(blocked | ~behind, first, n)
        if len(cells) >= n:
            return cells[:n]
    cells = _ball(blocked, first, n)
    if len(cells) < n:
        raise InputError(f"only {len(cells)} free voxels are connected to the start voxel {tuple(first)}; "
                         f"{n} robots need {n}", field="start")
    return cells[:n]


def _ball(blocked: np.ndarray, first, n: int) -> np.ndarray:
    """The up to ``n`` voxels nearest ``first`` over free voxels, nearest first (see :func:`formation3`)."""
    from ..search.geodesic import voxel_distance

    zs, ys, xs = blocked.shape
    x, y, z = first
    r = int(math.ceil(n ** (1 / 3))) + 1
    while True:
        lo = (max(x - r, 0), max(y - r, 0), max(z - r, 0))
        hi = (min(x + r + 1, xs), min(y + r + 1, ys), min(z + r + 1, zs))
        sub = blocked[lo[2]:hi[2], lo[1]:hi[1], lo[0]:hi[0]]
        d = voxel_distance(sub, (x - lo[0], y - lo[1], z - lo[2]))
        whole = lo == (0, 0, 0) and hi == (xs, ys, zs)
        if np.isfinite(d).sum() >= n or whole:
            break
        r *= 2
    cz, cy, cx = np.nonzero(np.isfinite(d))
    order = np.lexsort((cx, cy, cz, d[cz, cy, cx]))[:n]
    return np.stack([cx[order] + lo[0], cy[order] + lo[1], cz[order] + lo[2]], axis=1).astype(np.int64)


def leader_of(power_at: np.ndarray, positions: np.ndarray, goal_cell: tuple[int, ...]) -> int:
    """Index of the robot with the highest power; ties: nearest the goal (squared distance), then
    lowest index. Any dimension: ``positions`` ``(n, dim)``, ``goal_cell`` of ``dim`` coordinates."""
    best = power_at.max()
    cand = np.flatnonzero(power_at == best)
    if len(cand) == 1:
        return int(cand[0])
    d = ((positions[cand] - np.asarray(goal_cell)) ** 2).sum(axis=1)
    return int(cand[np.argmin(d)])


def init_swarm(cells: np.ndarray, world, params: SwarmParams, rng: np.random.Generator) -> SwarmState:
    """Robots on ``cells`` ``(n, dims)`` with random initial velocities (paper 5.1), uniform in
    ``[-init_speed, init_speed]`` per axis; ``world`` has the ``power`` and the ``goal_cell``."""
    pos = np.asarray(cells, dtype=np.int64).copy()
    vel = rng.uniform(-params.init_speed, params.init_speed, size=pos.shape)
    p = world.power[tuple(pos[:, a] for a in range(pos.shape[1] - 1, -1, -1))]
    return SwarmState(pos, vel, pos.copy(), p.copy(), leader_of(p, pos, world.goal_cell), 0)

