"""A robot's decision in the compiled swarm step: velocity, move, the leader's move, the next leader.

Each function is one rule of :func:`swarmpath.swarm.table.table_step` for one
robot, with its floating point operations in the reference's order (the
results are the reference's bit for bit), inlined into the kernels of
:mod:`.swarm_step` at numba's IR level (``inline="always"``). The kernels'
state is a :class:`.swarm_state.SwarmArrays` ``s`` (numba passes a named tuple
as its fields, so reading ``s.pos`` costs nothing); a function reads and
writes only the fields its docstring names.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .swarm_state import COST, DX, DY, EMPTY, wait_entry


@njit(cache=True, nogil=True, inline="always")
def choose(s, px, py, wx, wy, stamp):
    """The move of the robot on ``(px, py)`` aiming at ``(wx, wy)`` (cells, float).

    Parameters
    ----------
    s : SwarmArrays
        Reads ``legal``, ``rmap``, ``occ``, ``moved``, ``src``.
    px, py : int
        The robot's cell.
    wx, wy : float
        Its aim, the cell plus its velocity.
    stamp : int
        The step stamp (``moved == stamp``: moved this step).

    Returns
    -------
    choice : int
        Index into ``MOVES``: of the legal moves nearer the aim than staying, the
        nearest (ties: the lowest index) whose cell holds no robot (``rmap``) and
        whose diagonal does not cross a robot that moved this step along the other
        diagonal (``moved``, ``src``); 0 to stay.
    better : int
        The legal moves nearer the aim than staying (bit ``m``: ``MOVES[m]``).

    Notes
    -----
    The nine squared distances are the sums of three squares across and three
    down, each formed as ``ex * ex + ey * ey`` like the reference; a robot hemmed
    in (the usual case in a crowd) is decided without a branch per move.
    """
    rmap = s.rmap
    occ = s.occ
    moved = s.moved
    src = s.src
    bits = np.int64(s.legal[py, px])
    ddx = float(px) - wx
    ddy = float(py) - wy
    exm = float(px - 1) - wx
    exp = float(px + 1) - wx
    eym = float(py - 1) - wy
    eyp = float(py + 1) - wy
    am = exm * exm
    a0 = ddx * ddx
    ap = exp * exp
    bm = eym * eym
    b0 = ddy * ddy
    bp = eyp * eyp
    s0 = a0 + b0
    s1 = a0 + bm  # MOVES[1] = (0, -1), clockwise from north
    s2 = ap + bm
    s3 = ap + b0
    s4 = ap + bp
    s5 = a0 + bp
    s6 = am + bp
    s7 = am + b0
    s8 = am + bm
    better = 0
    if s1 < s0:
        better |= 2
    if s2 < s0:
        better |= 4
    if s3 < s0:
        better |= 8
    if s4 < s0:
        better |= 16
    if s5 < s0:
        better |= 32
    if s6 < s0:
        better |= 64
    if s7 < s0:
        better |= 128
    if s8 < s0:
        better |= 256
    better &= bits
    # the robot's 3 x 3 block is rmap[py:py + 3, px:px + 3] (RMAP_PAD = 1)
    held = ((np.int64(rmap[py, px + 1]) << 1) | (np.int64(rmap[py, px + 2]) << 2)
            | (np.int64(rmap[py + 1, px + 2]) << 3) | (np.int64(rmap[py + 2, px + 2]) << 4)
            | (np.int64(rmap[py + 2, px + 1]) << 5) | (np.int64(rmap[py + 2, px]) << 6)
            | (np.int64(rmap[py + 1, px]) << 7) | (np.int64(rmap[py, px]) << 8))
    cand = better & ~held
    while cand != 0:
        best = s0
        choice = 0
        if (cand & 2) != 0 and s1 < best:
            best = s1
            choice = 1
        if (cand & 4) != 0 and s2 < best:
            best = s2
            choice = 2
        if (cand & 8) != 0 and s3 < best:
            best = s3
            choice = 3
        if (cand & 16) != 0 and s4 < best:
            best = s4
            choice = 4
        if (cand & 32) != 0 and s5 < best:
            best = s5
            choice = 5
        if (cand & 64) != 0 and s6 < best:
            best = s6
            choice = 6
        if (cand & 128) != 0 and s7 < best:
            best = s7
            choice = 7
        if (cand & 256) != 0 and s8 < best:
            choice = 8
        if (choice & 1) == 1:
            return choice, better
        # a diagonal: not across a robot that moved this step along the other one
        cx = px + DX[choice]
        cy = py + DY[choice]
        j = occ[py, cx]
        if not (j >= 0 and moved[j] == stamp and src[j, 0] == px and src[j, 1] == cy):
            j = occ[cy, px]
            if not (j >= 0 and moved[j] == stamp and src[j, 0] == cx and src[j, 1] == py):
                return choice, better
        cand &= ~(1 << choice)
    return 0, better


@njit(cache=True, nogil=True, inline="always")
def wait(s, px, py, key, better):
    """The robot on ``(px, py)`` stays although the moves of ``better`` (bits 1..8) were
    better than staying: it waits for them, its ``wgrid`` cell gets ``wait_entry(key,
    better)`` (``key``: :func:`.swarm_state.wait_key` of the step); nothing when ``better``
    is 0. Writes ``s.wgrid``."""
    if better != 0:
        s.wgrid[py, px] = wait_entry(key, better)


@njit(cache=True, nogil=True, inline="always")
def pso_velocity(s, i, px, py, gbx, gby, a0, a1, b0, b1, inertia, c1, c2, vmax):
    """Robot ``i`` on ``(px, py)``: its personal best, then its velocity (Eq. 5.4, 5.3 Steps 2, 4, 5).

    The personal best moves to the robot's cell when the power there (``pnow``)
    beats it (``pbp``); the velocity is ``inertia * v + c1 * r1 * (pbest - p) + c2
    * r2 * (g - p)`` (``r1 = (a0, a1)``, ``r2 = (b0, b1)``, ``g = (gbx, gby)`` the
    leader's new cell), scaled down to ``vmax`` cells per step when faster.
    Reads ``pnow``; writes ``pbp``, ``pbest``, ``vel``; returns ``(vx, vy)``.
    """
    pnow = s.pnow
    pbp = s.pbp
    pbest = s.pbest
    vel = s.vel
    p = pnow[i]
    if p > pbp[i]:
        pbp[i] = p
        pbest[i, 0] = px
        pbest[i, 1] = py
    vx = inertia * vel[i, 0] + c1 * a0 * (pbest[i, 0] - px) + c2 * b0 * (gbx - px)
    vy = inertia * vel[i, 1] + c1 * a1 * (pbest[i, 1] - py) + c2 * b1 * (gby - py)
    sp = math.sqrt(vx * vx + vy * vy)
    if sp > vmax:
        f = vmax / sp
        vx = vx * f
        vy = vy * f
    vel[i, 0] = vx
    vel[i, 1] = vy
    return vx, vy


@njit(cache=True, nogil=True, inline="always")
def leader_choice(s, lx, ly, u, guided, has_extra):
    """The leader's move from ``(lx, ly)`` (5.3 STEP 1-6); 0 to stay.

    To the free neighbour of highest power above its own, else a random free one
    (the ``int(u * free)``-th, ``u`` uniform in [0, 1)); ``guided``: of the
    neighbours of higher power, the one of least move length plus ``gdist`` (and
    ``gextra`` when ``has_extra``): the shortest climb of
    the leader rule of :func:`swarmpath.swarm.table.table_step`. Reads ``legal``, ``power``,
    ``occ``, ``gdist``, ``gextra``; uses ``free`` as scratch.
    """
    legal = s.legal
    power = s.power
    occ = s.occ
    gdist = s.gdist
    gextra = s.gextra
    free = s.free
    bits = np.int64(legal[ly, lx])
    own = power[ly, lx]
    pmax = 0.0
    best = 0
    nfree = 0
    cmin = np.inf
    for m in range(1, 9):
        if (bits >> m) & 1 == 0:
            continue
        cx = lx + DX[m]
        cy = ly + DY[m]
        if occ[cy, cx] != EMPTY:
            continue
        free[nfree] = m
        nfree += 1
        p = power[cy, cx]
        if guided:
            if p > own:
                c = COST[m]
                if has_extra:
                    c = c + gextra[ly, lx] + gextra[cy, cx]
                c = c + gdist[cy, cx]
                if c < cmin:
                    cmin = c
                    pmax = p
                    best = m
        elif p > pmax:
            pmax = p
            best = m
    if not (best != 0 and pmax > own):
        if nfree == 0:
            best = 0
        else:
            j = int(u * nfree)
            if j > nfree - 1:
                j = nfree - 1
            best = free[j]
    return best


@njit(cache=True, nogil=True, inline="always")
def better_leader(p, i, q, j, pos, gx, gy):
    """True if robot ``i`` (power ``p``) beats robot ``j`` (power ``q``) as leader, ``j < i``:
    higher power, then nearer the goal ``(gx, gy)`` (squared cell distance); else the lower
    index. ``pos``: int64 (n, 2) cells."""
    if p != q:
        return p > q
    ex = pos[i, 0] - gx
    ey = pos[i, 1] - gy
    fx = pos[j, 0] - gx
    fy = pos[j, 1] - gy
    return ex * ex + ey * ey < fx * fx + fy * fy


@njit(cache=True, nogil=True, inline="always")
def best_leader(s, lo, hi, gx, gy):
    """The best leader (:func:`better_leader`) of robots ``lo .. hi - 1`` (``lo`` when none):
    highest ``pnow``, then nearest the goal ``(gx, gy)``, then lowest index. Reads ``pnow``,
    ``pos``; the lead's distance is computed once per lead, on the first tie."""
    pnow = s.pnow
    pos = s.pos
    lead = lo
    bestp = pnow[lo] if lo < hi else 0.0
    bd = -1
    for i in range(lo + 1, hi):
        p = pnow[i]
        if p > bestp:
            bestp = p
            lead = i
            bd = -1
        elif p == bestp:
            if bd < 0:
                ex = pos[lead, 0] - gx
                ey = pos[lead, 1] - gy
                bd = ex * ex + ey * ey
            ex = pos[i, 0] - gx
            ey = pos[i, 1] - gy
            d2 = ex * ex + ey * ey
            if d2 < bd:
                lead = i
                bd = d2
    return lead
