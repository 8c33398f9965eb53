"""Claims on cells in the compiled swarm step: staking, resolving, applying, waking the waiters.

A conflict round of :func:`swarmpath.swarm.table.table_step` gives a contested
cell to the lowest index among the robots that chose it, and a diagonal winner
that crosses a lower-index winner of the other diagonal of the same 2 x 2 block
stays where it is. Here a robot claims its target cell in the occupancy grid
itself, writing :func:`.swarm_state.claim_code` ``i - n - 2``, so that the least
value on the cell is the lowest claimer:

* one thread claims in index order and knows at once whether it won
  (:func:`claim`, the fused kernel);
* threads stake their claims together, an atomic minimum on the cell
  (:func:`stake`), and resolve them once all are staked (:func:`resolve`);

either way :func:`crosses` tells a crossing winner, :func:`file_outcome` files
the outcome (the winners are moved by :func:`apply_winners`, the losers decide
again in the next round), and :func:`wake_waiters` lists the robots waiting
beside a vacated cell for a move onto it. Claims are computed without a branch
on their outcome (about 40% of them lose, and a mispredicted branch threw away
the loads of the claims after it: the threads' resolution took 0.75 of the
time without branches, the one-thread step 0.9).

All functions are inlined into the kernels of :mod:`.swarm_step`
(``inline="always"``) and take the kernels' :class:`.swarm_state.SwarmArrays`
``s``; each docstring names the fields it reads and writes.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from .swarm_state import CROSSED, DX, DY, EMPTY, LOST, OPP, RMAP_PAD, WON, claim_code, waits_for
from .sync import _atomic_min2, _atomic_xchg


@njit(cache=True, nogil=True, inline="always")
def crosses(s, i, n, px, py, tx, ty, choice, rstamp):
    """Whether robot ``i``'s move ``choice`` from ``(px, py)`` to ``(tx, ty)`` is a diagonal
    that crosses a lower-index robot that won the other diagonal of the same 2 x 2 block in
    round ``rstamp`` (``rwin``, ``tgt``; its claim still on the cell). Reads ``occ``, ``rwin``,
    ``tgt``.

    Computed without branches, every load made (an orthogonal move's side cells
    are its own cell and its target, which never match).
    """
    occ = s.occ
    rwin = s.rwin
    tgt = s.tgt
    j1 = occ[py, tx]  # a robot on (tx, py) that won (px, ty)
    j2 = occ[ty, px]  # a robot on (px, ty) that won (tx, py)
    k1 = max(j1, 0)
    k2 = max(j2, 0)
    c1 = ((j1 >= 0) & (j1 < i) & (rwin[k1] == rstamp) & (tgt[k1, 0] == px) & (tgt[k1, 1] == ty)
          & (j2 == claim_code(j1, n)))
    c2 = ((j2 >= 0) & (j2 < i) & (rwin[k2] == rstamp) & (tgt[k2, 0] == tx) & (tgt[k2, 1] == py)
          & (j1 == claim_code(j2, n)))
    return ((choice & 1) == 0) & (c1 | c2)


@njit(cache=True, nogil=True, inline="always")
def claim(s, i, n, px, py, choice, rstamp):
    """Robot ``i`` (of ``n``) on ``(px, py)`` claims the target of move ``choice`` in round
    ``rstamp``, claims being made in index order: the cell is its if still :data:`EMPTY`.

    Returns :data:`LOST`, :data:`WON` or :data:`CROSSED` (:func:`crosses`). Writes
    ``occ`` (the claim), ``rwin`` (when won), ``tgt``. Without a branch on the outcome (a
    store that changes nothing writes the old value; ``tgt`` is read only where ``rwin``
    says the robot won).
    """
    occ = s.occ
    rwin = s.rwin
    tgt = s.tgt
    tx = px + DX[choice]
    ty = py + DY[choice]
    old = occ[ty, tx]
    free = old == EMPTY
    occ[ty, tx] = np.int32(claim_code(i, n)) if free else old
    rwin[i] = rstamp if free else rwin[i]
    tgt[i, 0] = tx
    tgt[i, 1] = ty
    return np.int64(free) * (WON + np.int64(crosses(s, i, n, px, py, tx, ty, choice, rstamp)))


@njit(cache=True, nogil=True, inline="always")
def stake(s, i, n, nt, px, py, choice, rstamp, claims, ncl):
    """Robot ``i`` (of ``n``) on ``(px, py)`` stakes a claim on the target of move ``choice``
    in round ``rstamp``, while the other threads (``nt`` in all) stake theirs: the cell keeps
    the least :func:`.swarm_state.claim_code` (atomically when ``nt > 1``); :func:`resolve`
    tells the outcome once all are staked. Lists ``i`` in ``claims[ncl]`` and returns
    ``ncl + 1``. Writes ``choice``, ``occ``, ``rwin``, ``tgt``."""
    occ = s.occ
    tgt = s.tgt
    s.choice[i] = choice
    tx = px + DX[choice]
    ty = py + DY[choice]
    tgt[i, 0] = tx
    tgt[i, 1] = ty
    s.rwin[i] = rstamp
    code = np.int32(claim_code(i, n))
    if nt == 1:
        if code < occ[ty, tx]:
            occ[ty, tx] = code
    else:
        _atomic_min2(occ, ty, tx, code)
    claims[ncl] = i
    return ncl + 1


@njit(cache=True, nogil=True, inline="always")
def resolve(s, i, n, rstamp):
    """Once every claim of round ``rstamp`` is staked: :data:`LOST` robot ``i`` (of ``n``)
    lost its target to a lower index, :data:`WON`, or :data:`CROSSED` (:func:`crosses`).
    Reads ``pos``, ``choice``, ``tgt``, ``occ``, ``rwin``. Without a branch on the outcome."""
    tgt = s.tgt
    tx = tgt[i, 0]
    ty = tgt[i, 1]
    won = s.occ[ty, tx] == claim_code(i, n)
    return np.int64(won) * (WON + np.int64(crosses(s, i, n, s.pos[i, 0], s.pos[i, 1], tx, ty, s.choice[i],
                                                    rstamp)))


@njit(cache=True, nogil=True, inline="always")
def file_outcome(s, i, res, next_round, won, nw, nxt, na):
    """File the outcome ``res`` of robot ``i``'s claim: a winner (:data:`WON` or
    :data:`CROSSED`) goes to ``won[nw]``, a robot that does not move (:data:`LOST` or
    :data:`CROSSED`) to ``nxt[na]`` and is taken for round ``next_round``. Writes ``clash``,
    ``taken``; returns the new ``(nw, na)``. Without a branch: every store is made, the
    counts say which ones are kept."""
    taken = s.taken
    won[nw] = i  # kept when res != LOST
    nw += res != LOST
    s.clash[i] = res == CROSSED
    nxt[na] = i  # kept when res != WON: taken (the next round's stamp), so not also woken
    stays = res != WON
    taken[i] = next_round if stays else taken[i]
    na += stays
    return nw, na


@njit(cache=True, nogil=True, inline="always")
def move_robot(s, i, px, py, tx, ty, stamp):
    """Robot ``i`` moves from ``(px, py)`` to ``(tx, ty)`` in step ``stamp``: the occupancy, its
    wait entry (cleared with the cell it leaves) and the robot map follow. Writes ``occ``,
    ``wgrid``, ``rmap``, ``pos``, ``src``, ``moved``."""
    occ = s.occ
    rmap = s.rmap
    pos = s.pos
    src = s.src
    occ[py, px] = EMPTY
    s.wgrid[py, px] = 0
    occ[ty, tx] = i
    rmap[py + RMAP_PAD, px + RMAP_PAD] = 0
    rmap[ty + RMAP_PAD, tx + RMAP_PAD] = 1
    pos[i, 0] = tx
    pos[i, 1] = ty
    src[i, 0] = px
    src[i, 1] = py
    s.moved[i] = stamp


@njit(cache=True, nogil=True, inline="always")
def apply_winners(s, log, won, nw, stamp, track):
    """Move the winners ``won[:nw]`` of a round to their targets (``tgt``), in step ``stamp``;
    a crossing winner (``clash``) stays and gives its target back. Writes what
    :func:`move_robot` writes, ``pnow`` and, with ``track``, ``log.visited``."""
    occ = s.occ
    tgt = s.tgt
    clash = s.clash
    pos = s.pos
    pnow = s.pnow
    power = s.power
    visited = log.visited
    for t in range(nw):
        i = won[t]
        tx = tgt[i, 0]
        ty = tgt[i, 1]
        if clash[i]:
            occ[ty, tx] = EMPTY
            continue
        move_robot(s, i, pos[i, 0], pos[i, 1], tx, ty, stamp)
        pnow[i] = power[ty, tx]
        if track:
            visited[ty, tx] = True


@njit(cache=True, nogil=True, inline="always")
def waiter(s, x, y, m, key):
    """The robot on the neighbour ``MOVES[m]`` of the vacated cell ``(x, y)`` when it waits in
    the step of ``key`` for a move onto ``(x, y)`` it rated better than staying; else -1.
    Reads ``wgrid``, ``occ``."""
    wgrid = s.wgrid
    occ = s.occ
    h, w = occ.shape
    qx = x + DX[m]
    qy = y + DY[m]
    if qx < 0 or qy < 0 or qx >= w or qy >= h:
        return -1
    if not waits_for(wgrid[qy, qx], key, OPP[m]):
        return -1
    return occ[qy, qx]


@njit(cache=True, nogil=True, inline="always")
def wake_waiters(s, won, nw, key, next_round, nxt, na, nt):
    """List in ``nxt[na:]`` the robots waiting (:func:`waiter`) beside the cells the winners
    ``won[:nw]`` vacated, each once: taken for round ``next_round`` by the first to see it
    (atomically when ``nt > 1`` threads wake robots together). Reads ``clash``, ``src``;
    writes ``taken``; returns the new count ``na``."""
    clash = s.clash
    src = s.src
    taken = s.taken
    for t in range(nw):
        i = won[t]
        if clash[i]:
            continue
        vx = src[i, 0]
        vy = src[i, 1]
        for m in range(1, 9):
            j = waiter(s, vx, vy, m, key)
            if j >= 0 and taken[j] != next_round:
                if nt == 1:
                    first = True
                    taken[j] = next_round
                else:
                    first = _atomic_xchg(taken, j, next_round) != next_round
                if first:
                    nxt[na] = j
                    na += 1
    return na
