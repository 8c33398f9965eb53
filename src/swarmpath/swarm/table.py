"""The swarm step of any dimension, read off a move table: the rules once, for grids and volumes.

A world is a :class:`TableWorld`: the power, the legal move bits and the guide's
distances as arrays of the grid's shape (``(H, W)`` or ``(Z, Y, X)``), and the
move table of :func:`~swarmpath.cells.move_table` (staying first, then the 8 or
26 neighbours). A cell is ``(x, y)`` or ``(x, y, z)``; an array is indexed by the
cell reversed. :func:`table_step` is one step, the paper's sections 5.3-5.4 in
any dimension, and is the rule the compiled step
(:mod:`swarmpath.kernels.table_swarm`) is held to, bit for bit:

1. every robot reads the power of its cell; personal bests update;
2. the robot of highest power leads (ties: nearest the goal, then lowest index);
3. the leader takes, among its legal unoccupied neighbours, the first in table
   order of highest power above 0 (with a guide: of least ``cost (+ extra here
   + extra there) + distance`` among those of more power than its own cell);
   if none beats its own cell it moves to a random legal free neighbour (``u``);
4. followers update ``v <- w v + C1 r1 (pbest - x) + C2 r2 (gbest - x)`` per
   axis, speed clipped to ``v_max``;
5. followers move in up to ``rounds`` rounds of claims. In a round every robot
   not yet settled chooses, against the cells as they were when the round
   began, the legal neighbour (or staying) nearest ``x + v`` that is empty and
   whose move meets no move made before in the step; a cell goes to the lowest
   index claiming it, and of the winners whose moves meet each other, the lowest
   index moves. A robot that lost a claim, or stays although a cell it rated
   better was held, chooses again next round (a file of robots advances
   together); the others are settled.

Two moves meet (swap or cross) exactly when their doubled midpoints ``p + q``
coincide: in 2D that is a swap or the two diagonals of one 2 x 2 block, in 3D
also two face diagonals of one square or two space diagonals of one cube.

This is the one reference step: the optimised 2D engine (:mod:`swarmpath.swarm.fast`)
and the compiled step of any dimension (:mod:`swarmpath.kernels.table_swarm`) are held
to it bit for bit by differential tests. ``cap`` is the one rule that is not the 2D one: with a guide in
3D no follower enters a cell of as much power as the leader's new cell or more
(a follower's space diagonal gains up to sqrt 3 on a leader's face move, and
would take the lead off the shortest climb, on a tie too, the tie going to the
robot nearer the goal; see below).

*The guide's cap in a volume.* With a guide (the ``geodesic`` field) in a volume
no follower enters a voxel of as much power as the leader's new one or more: a
follower's space diagonal gains up to sqrt 3 on a leader's face move and would take
the lead off the shortest climb, and with it the path; so would a tie, the lead
going to the robot nearer the goal. With a guide the formation lies behind the start
(:func:`~swarmpath.swarm.state.formation3` with the power): the robot on the start
voxel leads from step 0, every follower has less power than the leader, the leader's
next voxel on a shortest path is therefore free, and the leader's trail is a shortest
path from the start.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from ..cells import STAY, move_table
from ..kernels.grids import legal_bits_any
from .params import SwarmParams
from .state import leader_of


@dataclass(frozen=True, eq=False)
class TableWorld:
    """What a step needs of a grid or volume; the arrays have the grid's shape."""

    power: np.ndarray  # float64
    blocked: np.ndarray  # bool
    goal_cell: tuple[int, ...]
    distance: np.ndarray | None = None  # the guide's distance to the goal (None: the plain climb)
    extra: np.ndarray | None = None  # the guide's extra cost of a cell (2D sensing fields)
    cap: bool = False  # with a guide, no follower enters a cell of the leader's power or more
    bits: np.ndarray | None = None  # the legal move bits, when the caller has them

    @cached_property
    def legal(self) -> np.ndarray:
        """Bit ``m``: move ``m`` of :attr:`moves` is legal from the cell (:func:`~swarmpath.kernels.grids.legal_bits_any`)."""
        return self.bits if self.bits is not None else legal_bits_any(self.blocked)

    @property
    def dim(self) -> int:
        return self.power.ndim

    @property
    def moves(self) -> tuple[np.ndarray, np.ndarray]:
        """``(moves, cost)``: the move table of the world's dimension."""
        return move_table(self.dim)

    @classmethod
    def of_arena(cls, arena) -> "TableWorld":
        """The world of a 2D :class:`~swarmpath.swarm.state.Arena2D`."""
        g = arena.guide
        blocked = (arena.legal & 1) == 0  # staying is legal on every free cell
        return cls(arena.power, blocked, tuple(arena.goal_cell), None if g is None else g.distance,
                   None if g is None else g.extra, False, arena.legal)

    @classmethod
    def of_volume(cls, power: np.ndarray, blocked: np.ndarray, goal_cell, distance: np.ndarray | None = None
                  ) -> "TableWorld":
        """The world of a volume: its power and blocked voxels ``(Z, Y, X)``, the goal voxel and the
        guide's distances (None: the plain climb). With a guide no follower enters a voxel of the
        leader's new power or more (``cap``, :mod:`swarmpath.swarm.table`)."""
        return cls(power, blocked, tuple(goal_cell), distance, None, distance is not None)


def draws(rng: np.random.Generator, n: int, dim: int) -> tuple[float, np.ndarray]:
    """The random numbers of one step, in a fixed order and amount: ``u``, then ``r`` ``(2, n, dim)``."""
    u = float(rng.random())
    return u, rng.random((2, n, dim))


def _free_moves(world: TableWorld, here: tuple, occupied) -> list[int]:
    """The moves of the table (staying aside) that are legal from ``here`` and onto no robot."""
    moves, _ = world.moves
    bits = int(world.legal[here[::-1]])
    return [m for m in range(1, len(moves)) if bits >> m & 1
            and tuple(here[a] + int(moves[m, a]) for a in range(len(here))) not in occupied]


def leader_move(world: TableWorld, here: tuple, u: float, occupied) -> int:
    """The move (an index of the move table) the leader takes from the cell ``here`` (5.3 STEP 1-6):
    among the legal neighbours not in ``occupied`` (a set or mapping of cells), the first in table
    order of highest power above 0 (with a guide: of least ``cost (+ extra here + extra there) +
    distance`` among those of more power than ``here``); if none beats ``here``, a random one of
    them by the uniform draw ``u``; staying if there is none."""
    moves, cost = world.moves
    own = float(world.power[here[::-1]])
    best, pow_max, cost_min = STAY, 0.0, math.inf
    ok = _free_moves(world, here, occupied)
    for m in ok:
        t = tuple(here[a] + int(moves[m, a]) for a in range(len(here)))
        pt = float(world.power[t[::-1]])
        if world.distance is not None:
            if pt > own:
                c = float(cost[m])
                if world.extra is not None:
                    c = c + float(world.extra[here[::-1]]) + float(world.extra[t[::-1]])
                c = c + float(world.distance[t[::-1]])
                if c < cost_min:
                    cost_min, pow_max, best = c, pt, m
        elif pt > pow_max:
            pow_max, best = pt, m
    if not (best != STAY and pow_max > own):
        best = ok[min(int(u * len(ok)), len(ok) - 1)] if ok else STAY
    return best


def table_step(state, world: TableWorld, params: SwarmParams, u: float, r: np.ndarray, steer: int | None = None):
    """One step (module notes) given its draws ``u`` and ``r`` ``(2, n, dim)``; returns the
    new state, of the type of ``state``. ``steer`` (an index of the move table) replaces the
    leader's rule by that move, staying when it is illegal or onto a robot, with the same draws
    and the same followers' rule: a learner steering the leader (:mod:`swarmpath.env`)."""
    moves, cost = world.moves
    nm = len(moves)
    pos = np.asarray(state.positions, dtype=np.int64)
    n, dim = pos.shape
    cells = [tuple(int(v) for v in c) for c in pos]

    def at(a, c):
        return a[c[::-1]]

    def legal(c, m) -> bool:
        return bool(int(at(world.legal, c)) >> m & 1)

    def to(c, m):
        return tuple(c[a] + int(moves[m, a]) for a in range(dim))

    def mid(c, t):
        return tuple(c[a] + t[a] for a in range(dim))

    occupied = {c: i for i, c in enumerate(cells)}
    p = np.array([float(at(world.power, c)) for c in cells])
    improved = p > state.pbest_power
    pbest = np.where(improved[:, None], pos, state.pbest)
    pbest_power = np.where(improved, p, state.pbest_power)
    leader = leader_of(p, pos, world.goal_cell)
    new = [c for c in cells]
    met: set[tuple[int, ...]] = set()  # the doubled midpoints of the moves made in this step

    def move(i, t):
        del occupied[new[i]]
        occupied[t] = i
        met.add(mid(new[i], t))
        new[i] = t

    # the leader
    here = cells[leader]
    best = leader_move(world, here, u, occupied)
    if steer is not None:
        best = steer if steer in _free_moves(world, here, occupied) else STAY
    if best != STAY:
        move(leader, to(here, best))
    g = new[leader]
    cap = float(at(world.power, g)) if world.cap and world.distance is not None else math.inf

    # velocities, axis by axis
    vel = np.empty((n, dim))
    for i in range(n):
        for a in range(dim):
            vel[i, a] = (params.inertia * state.velocities[i, a]
                         + params.c1 * r[0, i, a] * float(pbest[i, a] - pos[i, a])
                         + params.c2 * r[1, i, a] * float(g[a] - pos[i, a]))
        speed = math.sqrt(sum(vel[i, a] * vel[i, a] for a in range(dim)))
        if speed > params.v_max:
            f = params.v_max / speed
            for a in range(dim):
                vel[i, a] = vel[i, a] * f
    vel[leader] = np.subtract(g, cells[leader]).astype(np.float64)

    # followers, in rounds of claims
    active = [i for i in range(n) if i != leader]
    for _ in range(params.rounds):
        chosen: dict[int, int] = {}
        again = []
        for i in active:  # every choice against the cells as the round began
            c = cells[i]
            want = [c[a] + vel[i, a] for a in range(dim)]
            best_s, best_m, held_s = math.inf, -1, math.inf
            for m in range(nm):
                if m != STAY and not legal(c, m):
                    continue
                t = to(c, m)
                if m != STAY and float(at(world.power, t)) >= cap:
                    continue
                s = 0.0
                for a in range(dim):
                    s = s + (t[a] - want[a]) ** 2
                if m != STAY and (t in occupied or mid(c, t) in met):
                    held_s = min(held_s, s)
                    continue
                if s < best_s:
                    best_s, best_m = s, m
            if best_m != STAY:
                chosen[i] = best_m
            elif held_s < best_s:
                again.append(i)
        if not chosen:
            break
        claimed, meeting, winners = set(), set(), []
        for i in sorted(chosen):  # a cell to the lowest index; of meeting winners, the lowest index
            t = to(cells[i], chosen[i])
            if t in claimed:
                again.append(i)
                continue
            claimed.add(t)
            if mid(cells[i], t) in meeting:
                again.append(i)
                continue
            meeting.add(mid(cells[i], t))
            winners.append((i, t))
        for i, t in winners:
            move(i, t)
        active = sorted(again)
        if not active:
            break
    out = np.array(new, dtype=np.int64).reshape(n, dim)
    return type(state)(out, vel, pbest, pbest_power, leader, state.step + 1)
