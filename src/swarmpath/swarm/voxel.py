"""The swarm in a voxel world: state, world view, formation, the reference step and the motion rules.

The 3D form of :mod:`swarmpath.swarm.reference` and :mod:`swarmpath.swarm.motion`,
read from the move table :data:`swarmpath.cells.MOVES3` (stay and 26 neighbours).
The state is arrays: positions ``(n, 3)`` int voxels ``(x, y, z)``, velocities
``(n, 3)`` float voxels/step, personal bests ``(n, 3)`` and their power ``(n,)``.

**The motion rules** (:func:`check_transition3`): a robot stays or moves to one of
its 26 neighbours; every voxel of the box the move spans is free (no corner
cutting); no two robots share a voxel; no two moves meet other than where one robot
enters the voxel another leaves (so no swap, and no crossing: two face diagonals of
one square, or two space diagonals of one cube, meet at its centre).

**One step** (:func:`step3`), the paper's sections 5.3-5.4 as in 2D:

1. every robot reads the power of its voxel; personal bests update;
2. the robot of highest power leads (ties: nearest the goal, then lowest index);
3. the leader takes, among its legal unoccupied neighbours, the first (in
   :data:`MOVES3` order) of highest power above 0 (with a guide: of least
   ``cost + distance`` among those of higher power than its own voxel); if none
   beats its own voxel it moves to a random legal free neighbour (draw ``u``);
4. followers update ``v <- w v + C1 r1 (pbest - x) + C2 r2 (gbest - x)`` per axis,
   speed clipped to ``v_max``;
5. followers move in up to ``rounds`` rounds of claims, as in 2D: each chooses,
   against the voxels as the round began, the legal neighbour (or staying) nearest
   ``x + v`` that is empty and whose move meets no move made before in the step; a
   voxel goes to the lowest index claiming it, and of winners whose moves meet, the
   lowest index moves; a robot that lost, or waits for a voxel it rated better,
   chooses again next round. Two moves meet exactly when their midpoints coincide
   (``p + q`` doubled), which is how both engines test it. With a guide (the
   ``geodesic`` field) no follower enters a voxel of as much power as the leader's
   new one or more: a follower's space diagonal gains up to sqrt 3 on a leader's
   face move and would take the lead off the shortest climb, and with it the path;
   so would a tie, the lead going to the robot nearer the goal (seen on a cup of
   side 64: a follower's space diagonal met the leader's straight step at one
   distance, and the path came out 2 sqrt 2 where sqrt 3 + 1 was shortest).

With a guide the formation lies behind the start (:func:`formation3` with the power):
the robot on the start voxel leads from step 0, every follower has less power than
the leader, the leader's next voxel on a shortest path is therefore free, and the
leader's trail is a shortest path from the start; the retraced path, the shortest
path through the visited voxels, is no longer.

The step is :func:`swarmpath.swarm.table.table_step`, the rules written once for
any dimension (plain Python over the robots, for clarity); the compiled step of any
dimension (:mod:`swarmpath.kernels.table_swarm`) is tested equal to it, here and in 2D.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from fractions import Fraction

import numpy as np

from ..cells import MOVES3
from ..errors import InputError
from ..world.voxel import legal_move_bits3
from .params import SwarmParams
from .state import SwarmState, leader_of
from .table import TableWorld, draws, table_step

_INDEX = {tuple(m): k for k, m in enumerate(MOVES3.tolist())}


#: The swarm at one step: :class:`~swarmpath.swarm.state.SwarmState` with positions ``(n, 3)``
#: int voxels ``(x, y, z)``, velocities ``(n, 3)``, personal bests ``(n, 3)`` and their power.
SwarmState3 = SwarmState


@dataclass(frozen=True, eq=False)
class World3D:
    """What a step needs of the voxel world: ``power`` and ``blocked`` ``(Z, Y, X)``, the
    goal voxel, and the guide's distances ``(Z, Y, X)`` (or None: the plain climb)."""

    power: np.ndarray
    blocked: np.ndarray
    goal_cell: tuple[int, int, int]
    distance: np.ndarray | None = None

    @property
    def shape(self) -> tuple[int, int, int]:
        return self.power.shape


def power_at(power: np.ndarray, pos: np.ndarray) -> np.ndarray:
    return power[pos[:, 2], pos[:, 1], pos[:, 0]]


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
    from ..search.voxel import voxel_distance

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


def init_swarm3(cells: np.ndarray, world: World3D, params: SwarmParams, rng: np.random.Generator) -> SwarmState3:
    """Robots on ``cells`` ``(n, 3)`` with velocities uniform in ``[-init_speed, init_speed]`` per axis."""
    pos = np.asarray(cells, dtype=np.int64).copy()
    vel = rng.uniform(-params.init_speed, params.init_speed, size=pos.shape)
    p = power_at(world.power, pos)
    return SwarmState3(pos, vel, pos.copy(), p.copy(), leader_of(p, pos, world.goal_cell), 0)


def draws3(rng: np.random.Generator, n: int) -> tuple[float, np.ndarray]:
    """The random numbers of one step, in a fixed order and amount: ``u`` and ``r`` ``(2, n, 3)``."""
    return draws(rng, n, 3)


# --------------------------------------------------------------------------- the reference step


def step3(state: SwarmState3, world: World3D, params: SwarmParams, u: float, r: np.ndarray,
          legal: np.ndarray | None = None) -> SwarmState3:
    """One step of the swarm (module notes) given the step's draws ``u``, ``r`` ``(2, n, 3)``:
    :func:`swarmpath.swarm.table.table_step` on the volume.

    ``legal`` is :func:`~swarmpath.world.voxel.legal_move_bits3` of ``world.blocked``
    (computed when not given; pass it to step many times).
    """
    if legal is None:
        legal = legal_move_bits3(world.blocked)
    return table_step(state, TableWorld.of_volume(world, legal), params, u, r)


# --------------------------------------------------------------------------- the motion rules


def meet3(p, q, a, b) -> Fraction | None:
    """Whether segments ``p -> q`` and ``a -> b`` (integer points) meet other than where one ends
    and the other begins; exact, in rationals. Returns a witness ``t`` along ``p -> q`` or None."""
    d1 = [Fraction(q[k] - p[k]) for k in range(3)]
    d2 = [Fraction(b[k] - a[k]) for k in range(3)]
    w = [Fraction(a[k] - p[k]) for k in range(3)]

    def cross(u, v):
        return [u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]]

    def dot(u, v):
        return sum(x * y for x, y in zip(u, v))

    n = cross(d1, d2)
    nn = dot(n, n)
    if nn == 0:  # parallel
        if any(cross(w, d1)):
            return None
        dd = dot(d1, d1)
        s0, s1 = dot(w, d1) / dd, (dot(w, d1) + dot(d2, d1)) / dd  # the ends of a -> b along p -> q
        lo, hi = max(min(s0, s1), 0), min(max(s0, s1), 1)
        if lo > hi:
            return None
        if lo == hi and ((lo == 0 and tuple(b) == tuple(p)) or (lo == 1 and tuple(a) == tuple(q))):
            return None  # one enters where the other leaves
        return lo
    if dot(w, n) != 0:
        return None
    t = dot(cross(w, d2), n) / nn
    s = dot(cross(w, d1), n) / nn
    if not (0 <= t <= 1 and 0 <= s <= 1):
        return None
    if (t == 0 and s == 1) or (t == 1 and s == 0):
        return None  # one enters where the other leaves
    return t


def check_transition3(blocked: np.ndarray, before: np.ndarray, after: np.ndarray) -> list[str]:
    """Every 3D motion rule broken going from ``before`` to ``after`` ``(n, 3)``; empty when legal.

    Written for clarity, not speed: the box of every move voxel by voxel, and every pair
    of moves by exact segment geometry (independent of the engines' midpoint test).
    """
    blocked = np.asarray(blocked, dtype=bool)
    zs, ys, xs = blocked.shape
    b = np.asarray(before, dtype=np.int64).reshape(-1, 3).tolist()
    a = np.asarray(after, dtype=np.int64).reshape(-1, 3).tolist()
    problems: list[str] = []
    for i, (p, q) in enumerate(zip(b, a)):
        d = [q[k] - p[k] for k in range(3)]
        if max(abs(v) for v in d) > 1:
            problems.append(f"robot {i} jumped from {tuple(p)} to {tuple(q)}")
            continue
        if not (0 <= q[0] < xs and 0 <= q[1] < ys and 0 <= q[2] < zs):
            problems.append(f"robot {i} left the volume at {tuple(q)}")
            continue
        for ex in {0, d[0]}:
            for ey in {0, d[1]}:
                for ez in {0, d[2]}:
                    c = (p[0] + ex, p[1] + ey, p[2] + ez)
                    if blocked[c[2], c[1], c[0]]:
                        what = "entered blocked voxel" if c == tuple(q) else "cut past blocked voxel"
                        problems.append(f"robot {i} {what} {c} moving from {tuple(p)} to {tuple(q)}")
    seen: dict[tuple, int] = {}
    for i, c in enumerate(map(tuple, a)):
        if c in seen:
            problems.append(f"robots {seen[c]} and {i} share voxel {c}")
        seen[c] = i
    movers = [i for i in range(len(a)) if a[i] != b[i]]
    for k, i in enumerate(movers):
        for j in movers[k + 1:]:
            if a[i] == a[j]:
                continue  # said above
            if meet3(b[i], a[i], b[j], a[j]) is not None:
                kind = "swapped" if (b[i], a[i]) == (a[j], b[j]) else "crossed"
                problems.append(f"robots {i} and {j} {kind}: {tuple(b[i])}->{tuple(a[i])} meets "
                                f"{tuple(b[j])}->{tuple(a[j])}")
    return problems


def move_index3(d) -> int:
    """The index in :data:`MOVES3` of offset ``d`` ``(dx, dy, dz)``."""
    return _INDEX[tuple(int(v) for v in d)]


def count_violations3(blocked: np.ndarray, frames: np.ndarray, legal: np.ndarray | None = None) -> int:
    """The number of motion-rule breaks over consecutive ``frames`` ``(F, n, 3)``, vectorised.

    The same rules as :func:`check_transition3` (a test holds them equal): moves of one
    voxel whose box is free (``legal``, :func:`legal_move_bits3`), no shared voxel, and
    no two moves with the same doubled midpoint (which is when two unit moves meet).
    For benchmarks over thousands of steps, where the exact checker is too slow.
    """
    f = np.asarray(frames, dtype=np.int64)
    if len(f) < 2:
        return 0
    if legal is None:
        legal = legal_move_bits3(blocked)
    zs, ys, xs = np.shape(blocked)
    a, b = f[:-1], f[1:]
    d = b - a
    bad = int(np.count_nonzero(np.abs(d).max(axis=2) > 1))
    inside = ((b >= 0) & (b < np.array([xs, ys, zs]))).all(axis=2) & (np.abs(d).max(axis=2) <= 1)
    code = (d[..., 0] + 1) + 3 * (d[..., 1] + 1) + 9 * (d[..., 2] + 1)  # MOVES3 runs dx fastest
    table = np.full(27, -1, dtype=np.int64)
    for m, (dx, dy, dz) in enumerate(MOVES3.tolist()):
        table[(dx + 1) + 3 * (dy + 1) + 9 * (dz + 1)] = m
    m = table[np.clip(code, 0, 26)]
    bits = legal[a[..., 2].clip(0, zs - 1), a[..., 1].clip(0, ys - 1), a[..., 0].clip(0, xs - 1)].astype(np.int64)
    bad += int(np.count_nonzero(inside & ((bits >> np.maximum(m, 0)) & 1 == 0)))
    bad += int(np.count_nonzero(~inside & (np.abs(d).max(axis=2) <= 1)))
    for k in range(len(a)):
        cells = b[k]
        bad += len(cells) - len(np.unique(cells, axis=0))
        moving = (d[k] != 0).any(axis=1)
        mids = (a[k] + b[k])[moving]
        bad += len(mids) - len(np.unique(mids, axis=0))
    return bad
