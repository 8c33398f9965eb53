"""Resolving the moves every robot asks for at once (the environment's step), in a grid or a volume.

One compiled pass over flat cells (:func:`resolve_moves_flat`, the move table's flat offsets)
computes what :func:`swarmpath.env.core.resolve_moves_reference` computes in plain Python on a
grid (``tests/test_env.py`` says so on random swarms; ``tests/test_env3d.py`` holds the voxel
moves to :func:`swarmpath.swarm.motion.check_transition`). The rule, in order:

1. a robot that stays, is parked (``active`` False), or asks for a move whose
   bit is not set in its ``bits`` (a wall, the grid's edge, a cut corner, an
   unsensed cell or a mover's) does not move; the last is *blocked by a rule*;
2. of the robots asking for one target cell, the lowest index claims it; the
   others are *blocked by a robot*;
3. a claimant moves when its target is empty now, or when the robot on it moves
   (chains, followed to their end); a chain that ends at a robot that does not
   move, or closes on itself (a swap, a rotation), does not move at all;
4. of two moving robots whose moves meet (their doubled midpoints coincide: two diagonals
   crossing in one 2 x 2 block; in 3D also two face diagonals of one square or two space
   diagonals of one cube, :func:`move_tables`), the higher index is blocked, and step 3 runs
   again, until no two meet.

A robot thus only ever enters a cell that is empty, or left in the same step by
a robot that does not come back through it: no shared cell, no swap, no
crossing (the rules of :func:`swarmpath.swarm.motion.check_transition`).

Outcome codes (:data:`STAYED` ...) are what ``infos`` report. The rewards of a step
(:func:`settle_rewards`) and the leader (:func:`leader_of_cells`) are read from the same
cells, for either dimension.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

#: The robot chose to stay (or is parked).
STAYED = 0
#: The robot made its move.
MOVED = 1
#: The move broke a rule of the map (wall, edge, corner, unsensed cell, mover).
BLOCKED_RULE = 2
#: Another robot held or claimed the target, or the move would swap or cross.
BLOCKED_ROBOT = 3


@njit(cache=True, nogil=True)
def _chains(n, want, tgt, occ, state, stack):
    # state of a claimant: 0 unknown, 1 moves, 2 does not, 3 on the path followed, 4 lost a crossing
    for i in range(n):
        if want[i] and state[i] != 4:
            state[i] = 0
    for i in range(n):
        if not want[i] or state[i] != 0:
            continue
        k = 0
        j = i
        res = 2
        while True:
            stack[k] = j
            k += 1
            state[j] = 3
            o = occ[tgt[j]]
            if o < 0:
                res = 1
                break
            if not want[o]:
                res = 2
                break
            s = state[o]
            if s == 1:
                res = 1
                break
            if s != 0:  # a robot that does not move, or a cycle
                res = 2
                break
            j = o
        for q in range(k):
            state[stack[q]] = res


@njit(cache=True, nogil=True)
def resolve_moves(pos, actions, active, bits, grid_bits, occ, claim, strides, moves, offset, meet_from, meet_to,
                  outcome, tgt, want, state, stack):
    """Apply the moves ``actions`` (n,) int64 (indices into the move table ``moves`` (M, D)) to the
    robots' cells ``pos`` (n, D) int64 in place: :func:`resolve_moves_flat` on their flat cells
    ``sum(pos[:, k] * strides[k])`` (``strides`` (D,) int64, x first), then each robot that moved
    by its move. The other arguments are :func:`resolve_moves_flat`'s; returns the number of
    robots that moved, or -1, nothing changed, when an action is not an index of the table."""
    n, dims = pos.shape
    for i in range(n):
        if actions[i] < 0 or actions[i] >= offset.shape[0]:
            return -1
    cells = np.empty(n, dtype=np.int64)
    for i in range(n):
        c = 0
        for k in range(dims):
            c += pos[i, k] * strides[k]
        cells[i] = c
    moved = resolve_moves_flat(cells, actions, active, bits, grid_bits, occ, claim, offset, meet_from, meet_to,
                               outcome, tgt, want, state, stack)
    for i in range(n):
        if outcome[i] == MOVED:
            for k in range(dims):
                pos[i, k] += moves[actions[i], k]
    return moved


@njit(cache=True, nogil=True, inline="always")
def _reward(gain, now, arrived, outcome, wp, wa, ws, wb):
    """One robot's reward of a step: ``wp`` times its gain in goal distance (0 when not finite),
    ``wa`` on arriving, ``-ws`` while not arrived, ``-wb`` when its move was refused."""
    if not math.isfinite(gain):
        gain = 0.0
    r = wp * gain
    if now:
        r += wa
    if not arrived:
        r -= ws
    if outcome == BLOCKED_RULE or outcome == BLOCKED_ROBOT:
        r -= wb
    return r


@njit(cache=True, nogil=True)
def settle_rewards(before, pos, dists, dstrides, pad, slot, goal, strides, goals, own, arrived, active, outcome,
                   weights, rewards, arrived_now):
    """Every robot's reward of the step from cells ``before`` to ``pos`` (n, D), as
    :func:`swarmpath.env.rewards.step_rewards` computes it (a test says so), in one pass.

    Robot ``i`` reads the goal distance ``dists[slot[i]]`` (flat, float32 or float64) at the
    flat index ``sum((cell[k] + pad) * dstrides[k])`` (a distance padded by ``pad`` cells, or
    ``pad`` 0); its goal region is the flat bool ``goal`` at ``sum(cell[k] * strides[k])``, or
    with ``own`` its one goal cell ``goals[i]``. ``arrived`` (n,) bool is updated in place,
    ``active`` (n,) the robots acting this step (others get 0), ``weights`` float64
    ``(progress, arrival, step, blocked)``; ``rewards`` (n,) float64 and ``arrived_now`` (n,)
    bool are written.
    """
    wp, wa, ws, wb = weights[0], weights[1], weights[2], weights[3]
    dims = pos.shape[1]
    for i in range(pos.shape[0]):
        fb = 0
        fa = 0
        f = 0
        at = True
        for k in range(dims):
            fb += (before[i, k] + pad) * dstrides[k]
            fa += (pos[i, k] + pad) * dstrides[k]
            f += pos[i, k] * strides[k]
            at = at and pos[i, k] == goals[i, k]
        now = (at if own else goal[f]) and not arrived[i]
        arrived_now[i] = now
        if not active[i]:
            rewards[i] = 0.0
            if now:
                arrived[i] = True
            continue
        d = dists[slot[i]]
        gain = np.float64(d[fb]) - np.float64(d[fa])
        rewards[i] = _reward(gain, now, arrived[i], outcome[i], wp, wa, ws, wb)
        if now:
            arrived[i] = True


@njit(cache=True, nogil=True)
def leader_of_cells(power, pos, strides, goal):
    """:func:`swarmpath.swarm.state.leader_of` of the power (flat) at the cells ``pos`` (n, D)
    (flat index ``sum(pos[:, k] * strides[k])``): the highest power, ties nearest the goal cell
    ``goal`` (D,) (squared distance), then lowest index."""
    lead = 0
    best = 0.0
    dbest = 0
    for i in range(pos.shape[0]):
        f = 0
        d = 0
        for k in range(pos.shape[1]):
            f += pos[i, k] * strides[k]
            d += (pos[i, k] - goal[k]) * (pos[i, k] - goal[k])
        p = power[f]
        if i == 0 or p > best or (p == best and d < dbest):
            best = p
            lead = i
            dbest = d
    return lead


def move_tables(moves: np.ndarray, strides: tuple[int, ...]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The tables :func:`resolve_moves_flat` reads for the move table ``moves`` ``(M, D)`` (columns
    ``x, y, ...``) on a grid whose flat index is ``sum(c[k] * strides[k])``: ``(offset (M,),
    meet_from (M, K), meet_to (M, K))`` int64.

    Move ``m`` from cell ``p`` and a move ``a -> b`` of another robot *meet* (their doubled
    midpoints coincide: two face diagonals of one square, two space diagonals of one cube)
    exactly when ``a = p + d_S`` and ``b = p + d - d_S`` for ``d_S`` the move ``d`` kept on a
    proper non-empty subset ``S`` of its non-zero axes (the whole set is the swap, which the
    chains refuse). ``meet_from[m, k]`` and ``meet_to[m, k]`` are those offsets of ``a`` and ``b``
    from ``p``, one pair a subset, padded with ``meet_from == meet_to == 0`` (never matched:
    ``b`` is never ``a``)."""
    moves = np.asarray(moves, dtype=np.int64)
    st = np.asarray(strides, dtype=np.int64)
    offset = moves @ st
    pairs = []
    for d in moves.tolist():
        axes = [k for k, v in enumerate(d) if v]
        row = []
        for mask in range(1, (1 << len(axes)) - 1):
            part = [0] * len(d)
            for bit, k in enumerate(axes):
                if mask >> bit & 1:
                    part[k] = d[k]
            a = int(np.dot(part, st))
            row.append((a, int(np.dot(d, st)) - a))
        pairs.append(row)
    k = max(1, max(len(r) for r in pairs))
    meet_from = np.zeros((len(moves), k), dtype=np.int64)
    meet_to = np.zeros((len(moves), k), dtype=np.int64)
    for m, row in enumerate(pairs):
        for j, (a, b) in enumerate(row):
            meet_from[m, j] = a
            meet_to[m, j] = b
    return offset, meet_from, meet_to


@njit(cache=True, nogil=True)
def resolve_moves_flat(cells, actions, active, bits, grid_bits, occ, claim, offset, meet_from, meet_to, outcome,
                       tgt, want, state, stack):
    """:func:`resolve_moves` on flat cells of a grid of any dimension (the rule of the module
    docstring, with step 4 read as "two moving robots whose moves meet", the tables of
    :func:`move_tables`).

    ``cells`` (n,) int64 flat cells, updated in place; ``bits`` (n,) or, with ``grid_bits``,
    the static map's flat legal bits (uint16 or uint32) read at each robot's cell; the rest as
    in :func:`resolve_moves`. Returns the number of robots that moved.
    """
    n = cells.shape[0]
    for i in range(n):
        c = cells[i]
        want[i] = False
        state[i] = 0
        a = actions[i]
        if not active[i] or a == 0:
            outcome[i] = STAYED
            continue
        b = bits[c] if grid_bits else bits[i]
        if (b >> a) & 1 == 0:
            outcome[i] = BLOCKED_RULE
            continue
        t = c + offset[a]
        if claim[t] >= 0:
            outcome[i] = BLOCKED_ROBOT
            continue
        claim[t] = i
        tgt[i] = t
        want[i] = True
    k_meet = meet_from.shape[1]
    while True:
        _chains(n, want, tgt, occ, state, stack)
        crossed = False
        for i in range(n):
            if not want[i] or state[i] != 1:
                continue
            a = actions[i]
            c = cells[i]
            for k in range(k_meet):
                fa = meet_from[a, k]
                fb = meet_to[a, k]
                if fa == fb:
                    continue
                j = occ[c + fa]
                if j >= 0 and want[j] and state[j] == 1 and tgt[j] == c + fb:
                    state[max(i, j)] = 4
                    crossed = True
                    if state[i] != 1:
                        break
        if not crossed:
            break
    moved = 0
    for i in range(n):
        if want[i] and state[i] == 1:
            occ[cells[i]] = -1
    for i in range(n):
        if not want[i]:
            continue
        t = tgt[i]
        claim[t] = -1
        if state[i] == 1:
            cells[i] = t
            occ[t] = i
            outcome[i] = MOVED
            moved += 1
        else:
            outcome[i] = BLOCKED_ROBOT
    return moved
