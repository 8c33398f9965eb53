"""The reference swarm step (paper sections 4.3 and 5): a leader and PSO followers, in numpy.

The state is a structure of arrays (:class:`SwarmState`): positions ``(n, 2)``
int cells, velocities ``(n, 2)`` float cells/step, personal bests ``(n, 2)`` and
their power ``(n,)``. A robot is an index. :func:`step` is the vectorised
transition ``state -> state`` of one time step:

1. every robot reads the power of its cell; personal bests update (5.4 Step 2);
2. the robot with the highest power is the leader (gbest); ties go to the robot
   nearest the goal point, then to the lowest index;
3. the leader scans its 8 neighbours clockwise from north and keeps the first
   with the highest power above ``POWmax = 0`` among those it may legally enter;
   if none beats the power of its own cell it moves to a random legal free
   neighbour (5.3 STEP 1-6);
4. followers update ``v <- w v + C1 r1 (pbest - x) + C2 r2 (gbest - x)`` (per
   axis random ``r1, r2`` in [0, 1), speed clipped to ``v_max``) and move to
   the legal, unoccupied neighbour, or stay, whose cell is nearest ``x + v``
   (5.4 Steps 4-5, S.H.1-3).

Moves are resolved in up to ``rounds`` rounds: in each round every robot not
yet settled proposes its best cell that is free right now; conflicts go to the
leader, then the lowest index; winners move; a robot whose better cell was held
by another robot tries again next round (so a file of robots can advance
together). A robot only ever enters a cell that is empty at that moment, so no
two robots share a cell or swap; diagonal moves across a move already made in
the same 2 x 2 block are refused, so none cross. The rules are those of
:mod:`swarmpath.motion`.
"""

from __future__ import annotations

import math

import numpy as np

from ..cells import MOVE_COST, MOVES, STAY
from .params import SwarmParams
from .state import Arena2D, SwarmState, leader_of
from .table import draws


def _legal_matrix(world: Arena2D, pos: np.ndarray) -> np.ndarray:
    bits = world.legal[pos[:, 1], pos[:, 0]].astype(np.int32)
    return ((bits[:, None] >> np.arange(9)) & 1).astype(bool)


def leader_move(world: Arena2D, pos: np.ndarray, leader: int, occupied: np.ndarray, u: float) -> int:
    """The move index (into :data:`~swarmpath.cells.MOVES`) the leader takes (5.3 STEP 1-6).

    ``occupied`` is the ``(H, W)`` bool grid of robot cells; ``u`` a uniform draw
    in [0, 1) used only for the random move. With a ``world.guide`` the leader
    takes, of the neighbours of higher power than its own cell, the one of least
    ``MOVE_COST[m] + extra[here] + extra[there] + distance[there]`` (first in
    scan order on ties): the next cell of a shortest path.
    """
    x, y = pos[leader]
    legal = _legal_matrix(world, pos[leader : leader + 1])[0]
    h, w = world.shape
    guide = world.guide
    own = world.power[y, x]
    pow_max, best = 0.0, STAY  # STEP 1: POWmax = 0, (Px, Py) = (0, 0)
    cost_min = math.inf
    ok = np.zeros(9, dtype=bool)
    for m in range(1, 9):  # STEP 2-4: the eight neighbours clockwise from north
        if not legal[m]:
            continue
        cx, cy = x + MOVES[m, 0], y + MOVES[m, 1]
        if occupied[cy, cx]:
            continue
        ok[m] = True
        p = world.power[cy, cx]
        if guide is not None:
            if p > own:
                c = MOVE_COST[m]
                if guide.extra is not None:
                    c = c + guide.extra[y, x] + guide.extra[cy, cx]
                c = c + guide.distance[cy, cx]
                if c < cost_min:
                    cost_min, pow_max, best = c, p, m
        elif p > pow_max:
            pow_max, best = p, m
    if best != STAY and pow_max > own:
        return best
    # STEP 5: nothing better: a random direction among the free ones
    free = np.flatnonzero(ok)
    if len(free) == 0:
        return STAY
    return int(free[min(int(u * len(free)), len(free) - 1)])


def step(state: SwarmState, world: Arena2D, params: SwarmParams, rng: np.random.Generator,
         occupancy: np.ndarray | None = None, steer: int | None = None) -> SwarmState:
    """One time step of the swarm; returns the new state.

    ``occupancy`` is an optional ``(H, W)`` int32 scratch grid of robot indices
    (-1 where empty) kept between steps to avoid reallocating it; it must match
    ``state.positions`` on entry and matches the new positions on return.
    ``steer`` (an index of ``MOVES``) replaces the leader's rule by that move
    (staying when it is illegal or onto a robot), with the same draws and the
    same followers' rule: a learner steering the leader (:mod:`swarmpath.env`).
    """
    pos = state.positions
    n = len(pos)
    h, w = world.shape
    if occupancy is None:
        occupancy = np.full((h, w), -1, dtype=np.int32)
        occupancy[pos[:, 1], pos[:, 0]] = np.arange(n, dtype=np.int32)

    # Step 2: personal bests and the leader
    p = world.power[pos[:, 1], pos[:, 0]]
    improved = p > state.pbest_power
    pbest = np.where(improved[:, None], pos, state.pbest)
    pbest_power = np.where(improved, p, state.pbest_power)
    leader = leader_of(p, pos, world.goal_cell)

    # random numbers, always drawn in the same order and amount
    u_leader, r = draws(rng, n, 2)

    # Step 3: the leader moves first
    m = (leader_move(world, pos, leader, occupancy >= 0, u_leader) if steer is None
         else _steered_move(world, pos, leader, occupancy, steer))
    new = pos.copy()
    moved = np.zeros(n, dtype=bool)
    if m != STAY:
        new[leader] = pos[leader] + MOVES[m]
        occupancy[pos[leader, 1], pos[leader, 0]] = -1
        occupancy[new[leader, 1], new[leader, 0]] = leader
        moved[leader] = True
    gbest = new[leader]

    # Step 4: follower velocities (Eq. 5.4)
    vel = (
        params.inertia * state.velocities
        + params.c1 * r[0] * (pbest - pos)
        + params.c2 * r[1] * (gbest - pos)
    )
    speed = np.sqrt((vel * vel).sum(axis=1))
    over = speed > params.v_max
    vel[over] *= (params.v_max / speed[over])[:, None]
    vel[leader] = new[leader] - pos[leader]

    # Step 5: heading, the neighbour nearest x + v (S.H.1-3)
    followers = np.flatnonzero(np.arange(n) != leader)
    if len(followers):
        cand = pos[followers, None, :] + MOVES[None, :, :]  # (k, 9, 2)
        want = pos[followers] + vel[followers]
        score = ((cand - want[:, None, :]) ** 2).sum(axis=2)
        score[~_legal_matrix(world, pos[followers])] = np.inf
        resolve(followers, cand, score, pos, new, moved, occupancy, params.rounds)

    return SwarmState(new, vel, pbest, pbest_power, leader, state.step + 1)


def _steered_move(world: Arena2D, pos: np.ndarray, leader: int, occupancy: np.ndarray, move: int) -> int:
    """``move`` for the leader when it is a move of ``MOVES`` that is legal and onto no robot, else STAY."""
    m = move if 0 <= move < len(MOVES) else STAY
    if m != STAY:
        legal = _legal_matrix(world, pos[leader:leader + 1])[0]
        tx, ty = pos[leader] + MOVES[m]
        if not legal[m] or occupancy[ty, tx] >= 0:
            m = STAY
    return m


def resolve(robots, cand, score, prev, new, moved, occupancy, rounds) -> None:
    """Move ``robots`` (sorted indices) to their best free candidates in rounds, in place.

    ``cand`` int ``(k, 9, 2)`` and ``score`` float ``(k, 9)`` (lower is better, inf: not
    allowed) are each robot's nine cells and their scores; ``prev`` ``(n, 2)`` the cells
    before the step, ``new`` ``(n, 2)`` and ``moved`` ``(n,)`` what this step has done so far,
    ``occupancy`` ``(H, W)`` the robot index on every cell now (-1: empty). A cell goes to
    the lowest index among the robots that want it; a robot whose better cell is held may
    wait for the next round; no two robots swap or cross diagonals."""
    h, w = occupancy.shape
    active = np.ones(len(robots), dtype=bool)
    diag = (MOVES[:, 0] != 0) & (MOVES[:, 1] != 0)
    for _ in range(rounds):
        idx = np.flatnonzero(active)
        if len(idx) == 0:
            break
        ids = robots[idx]
        c = cand[idx]  # (a, 9, 2)
        s = score[idx].copy()
        cx = np.clip(c[..., 0], 0, w - 1)
        cy = np.clip(c[..., 1], 0, h - 1)
        holder = occupancy[cy, cx]  # (a, 9)
        held = (holder >= 0) & (holder != ids[:, None])
        # crossing: the other diagonal of the block was travelled this step
        x0 = prev[ids, 0][:, None]
        y0 = prev[ids, 1][:, None]
        ax = np.broadcast_to(x0, cx.shape)
        ay = np.broadcast_to(y0, cy.shape)
        j1 = occupancy[ay, cx]  # robot now at (x+dx, y)
        j2 = occupancy[cy, ax]  # robot now at (x, y+dy)
        cross = np.zeros_like(held)
        for j, (tx, ty), (fx, fy) in ((j1, (cx, ay), (ax, cy)), (j2, (ax, cy), (cx, ay))):
            jj = np.where(j >= 0, j, 0)
            came = (j >= 0) & moved[jj] & (prev[jj, 0] == fx) & (prev[jj, 1] == fy)
            cross |= came
        cross &= diag[None, :]
        blocked_now = held | cross
        s_free = np.where(blocked_now, np.inf, s)
        choice = np.argmin(s_free, axis=1)
        # a robot whose better cell is held may wait for the next round
        stay_score = s[:, STAY]
        waiting = (choice == STAY) & (np.where(blocked_now, s, np.inf).min(axis=1) < stay_score)
        settle = (choice == STAY) & ~waiting
        active[idx[settle]] = False
        movers = np.flatnonzero(choice != STAY)
        if len(movers) == 0:
            if not waiting.any():
                break
            continue
        mc = choice[movers]
        tgt = c[movers, mc]  # (k, 2)
        key = tgt[:, 1] * w + tgt[:, 0]
        # one winner per target cell: the lowest robot index (robots is sorted)
        order = np.lexsort((ids[movers], key))
        first = np.ones(len(order), dtype=bool)
        first[1:] = key[order][1:] != key[order][:-1]
        win = np.zeros(len(movers), dtype=bool)
        win[order[first]] = True
        # two winners crossing each other in this round: the lower index goes
        dmask = win & diag[mc]
        if dmask.sum() > 1:
            src = prev[ids[movers]]
            # a diagonal move is identified by its 2x2 block and its orientation
            bx = np.minimum(src[:, 0], tgt[:, 0])
            by = np.minimum(src[:, 1], tgt[:, 1])
            slope = (tgt[:, 0] - src[:, 0]) * (tgt[:, 1] - src[:, 1])  # +1 or -1
            block = (by * w + bx) * 2
            k1 = np.where(dmask, block + (slope > 0), -1)
            k2 = np.where(dmask, block + (slope < 0), -2)
            # a winner loses when the opposite diagonal of its block is taken by a lower index
            srt = np.argsort(k1, kind="stable")
            pos_in = np.searchsorted(k1[srt], k2)
            pos_in = np.clip(pos_in, 0, len(srt) - 1)
            other = srt[pos_in]
            clash = dmask & (k1[other] == k2) & (ids[movers][other] < ids[movers])
            win &= ~clash
        wm = movers[win]
        wid = ids[wm]
        wt = tgt[win]
        occupancy[prev[wid, 1], prev[wid, 0]] = -1
        occupancy[wt[:, 1], wt[:, 0]] = wid
        new[wid] = wt
        moved[wid] = True
        active[idx[wm]] = False

