"""The compiled swarm step of any dimension: :func:`swarmpath.swarm.table.table_step`, bit for bit.

One kernel for grids and volumes, written once over the move table
(:func:`swarmpath.cells.move_table`): cells are flat indices ``x + X (y + Y z)`` of
the grid, a move is a flat offset, and the static rules (on the grid, free, no
corner cut) are the legal move bits of the cell a robot stands on, so no step
tests a bound. The bits are worked out the first time a robot stands on a cell
(:func:`swarmpath.kernels.grids.cell_bits`, on the free cells padded by a wall)
and kept: a swarm visits a sliver of a volume, and the whole volume's bits cost
more than a 30-robot run on 128^3 (93 of 135 ms). It runs
the 3D swarm (:func:`swarmpath.swarm.simulate.simulate` of a volume) and the 2D one with
``engine="table"`` (:func:`swarmpath.swarm.simulate.simulate`); in 2D the optimised
kernels of :mod:`swarmpath.kernels.swarm_step` (8 unrolled moves, 2 x 2 blocks,
several threads, many steps a call) are the default, and equal to this one.

A round of claims (the reference's step 5) is two passes over the robots not yet
settled, in index order: each chooses against the cells as the round began (the
occupancy is not written in the first pass), then the claims are settled in
index order, each winner moving at once. Marks carry a stamp, ``clock << 32 |
robot``, with ``clock`` counting rounds over the run, so nothing is cleared
between rounds or steps:

* ``left[c]``: the robot that left cell ``c`` in this step (from the step's first
  stamp on). Two moves meet when their doubled midpoints agree; a move that meets
  ``p -> q`` has both ends in the box ``p`` and ``q`` span (each coordinate of its
  midpoint is within 1/2 of that of ``p -> q``), so the choice reads the at most
  ``2**dim - 1`` other cells of the box, and compares the midpoints of the robots
  that left them (scanning every move made would make a step quadratic in the
  swarm: 3 000 robots in 3D took 39 ms a step so);
* ``mark[c]``: in this round, the winning claim on cell ``c`` (a target) or the
  claim of the robot on ``c`` (a start; targets were empty when the round began,
  so the two never share a cell). A claim loses when its target is marked, and
  when a lower claim that won its target meets it: such a claim has an end in the
  box, and its midpoint is compared.

A choice scores every legal move, then tests them for the cap, held cells and
meeting moves in order of score (the least first, the first move on ties: the
reference's choice) and stops at the first open one, so the tests run on 2-3
moves a choice rather than on every move. A robot that waits (it stays, and a
cell it rated better was held) chooses again only when one of those cells was left
in the round before: otherwise cells have only become held or crossed since, and
it would wait again.
"""

from __future__ import annotations

from collections import namedtuple

import numpy as np
from numba import njit

from ..cells import move_table
from .grids import box_offsets, cell_bits, move_tables, padded_free
from .sync import _ctz

#: The world as the kernel reads it; every array is flat over the grid's cells. ``legal`` uint32
#: move bits, :data:`UNKNOWN` until worked out from ``free`` (padded, ``pstrides``, ``poffset``,
#: ``order``, ``needs``: :func:`~swarmpath.kernels.grids.move_tables`); ``dist`` / ``extra`` the
#: guide's (length 1 when absent: ``guided``, ``has_extra``);
#: ``cap``: with a guide no follower reaches the leader's power; ``moves`` (M, dim) and ``cost`` the
#: move table, ``offset`` its flat steps, ``box[m, :box_len[m]]`` the flat offsets of the other
#: corners of move ``m``'s box; ``strides`` (dim,), ``goal`` (dim,); ``occ`` int32 robot or -1;
#: ``left`` and ``mark`` int64 stamps (module notes); ``clock`` int64 (1,).
StepWorld = namedtuple("StepWorld", "power legal free pstrides poffset order needs dist extra guided has_extra "
                                      "cap moves cost offset box box_len strides goal occ left mark clock")

#: ``legal`` of a cell whose bits are not worked out yet (above every move's bit).
UNKNOWN = np.uint32(1 << 31)


def make_world(power: np.ndarray, blocked: np.ndarray, goal_cell, distance: np.ndarray | None = None,
               extra: np.ndarray | None = None, cap: bool = False) -> StepWorld:
    """The :class:`StepWorld` of arrays of the grid's shape (``(H, W)`` or ``(Z, Y, X)``)."""
    blocked = np.ascontiguousarray(blocked, dtype=bool)
    shape = blocked.shape
    dim = len(shape)
    moves, cost = move_table(dim)
    strides = np.cumprod((1,) + tuple(shape[::-1]))[:dim].astype(np.int64)  # x, then y, then z
    box, box_len = box_offsets(moves, strides)
    pstrides, poffset, order, needs = move_tables(shape)
    size = blocked.size

    def flat(a):  # writeable contiguous float64: a read-only array would be another type to compile
        return np.require(a, np.float64, ["C", "W"]).reshape(-1) if a is not None else np.zeros(1)

    return StepWorld(flat(power), np.full(size, UNKNOWN, dtype=np.uint32), padded_free(blocked), pstrides,
                      poffset, order, needs, flat(distance), flat(extra), distance is not None, extra is not None,
                      bool(cap and distance is not None), np.ascontiguousarray(moves), np.ascontiguousarray(cost),
                      moves @ strides, box, box_len, strides, np.asarray(goal_cell, dtype=np.int64),
                      np.full(size, -1, dtype=np.int32), np.full(size, -1, dtype=np.int64),
                      np.full(size, -1, dtype=np.int64), np.zeros(1, dtype=np.int64))


@njit(cache=True, nogil=True, inline="always")
def _bits(world, pos, i, f):
    """The legal move bits of robot ``i``'s cell (flat ``f``), worked out once a cell."""
    b = world.legal[f]
    if b == UNKNOWN:
        pf = 0
        for a in range(pos.shape[1]):
            pf += (pos[i, a] + 1) * world.pstrides[a]
        b = np.uint32(cell_bits(world.free, pf, world.poffset, world.order, world.needs))
        world.legal[f] = b
    return np.int64(b)


@njit(cache=True, nogil=True, inline="always")
def _flat(world, pos, i):
    f = 0
    for a in range(pos.shape[1]):
        f += pos[i, a] * world.strides[a]
    return f


@njit(cache=True, nogil=True)
def place(world, pos):
    """Mark robots ``pos`` ``(n, dim)`` in ``world.occ`` (after clearing it)."""
    world.occ[:] = -1
    for i in range(pos.shape[0]):
        world.occ[_flat(world, pos, i)] = i


@njit(cache=True, nogil=True, inline="always")
def _same_mid(pos, i, di, k, dk, moves):
    """Whether robot ``i``'s move by ``moves[di]`` and robot ``k``'s by ``moves[dk]`` have one midpoint."""
    for a in range(pos.shape[1]):
        if 2 * pos[i, a] + moves[di, a] != 2 * pos[k, a] + moves[dk, a]:
            return False
    return True


@njit(cache=True, nogil=True, inline="always")
def _woken(world, f, wants):
    """Whether a robot on flat cell ``f``, waiting for the cells of the moves ``wants`` (bits), may
    choose otherwise now: one of them was left in the round before (cells only get held, or
    crossed, otherwise; so without that it waits again)."""
    before = world.clock[0] - 1
    w = np.uint64(wants)
    while w != 0:
        m = _ctz(w)
        w &= w - np.uint64(1)
        if (world.left[f + world.offset[m]] >> 32) == before:
            return True
    return False


@njit(cache=True, nogil=True)
def _leader(world, p, pos):
    n = pos.shape[0]
    best = p[0]
    for i in range(1, n):
        best = max(best, p[i])
    lead = -1
    dmin = 0
    for i in range(n):
        if p[i] == best:
            d = 0
            for a in range(pos.shape[1]):
                e = pos[i, a] - world.goal[a]
                d += e * e
            if lead < 0 or d < dmin:
                lead, dmin = i, d
    return lead


@njit(cache=True, nogil=True)
def _leader_move(world, f, bits, own, u, ok):
    """The leader's move from flat cell ``f`` (legal ``bits``, power ``own``; 5.3 STEP 1-6); ``ok`` is scratch."""
    best = 0
    pow_max = 0.0
    cost_min = np.inf
    nok = 0
    for m in range(1, world.moves.shape[0]):
        t = f + world.offset[m]
        if (bits >> m) & 1 == 0 or world.occ[t] >= 0:
            continue
        ok[nok] = m
        nok += 1
        pt = world.power[t]
        if world.guided:
            if pt > own:
                c = world.cost[m]
                if world.has_extra:
                    c = c + world.extra[f] + world.extra[t]
                c = c + world.dist[t]
                if c < cost_min:
                    cost_min, pow_max, best = c, pt, m
        elif pt > pow_max:
            pow_max, best = pt, m
    if not (best != 0 and pow_max > own):
        best = ok[min(int(u * nok), nok - 1)] if nok > 0 else 0
    return best


@njit(cache=True, nogil=True)
def step(world, pos, vel, pbest, pbest_power, inertia, c1, c2, v_max, rounds, u, r, new, new_vel, move):
    """One step; writes ``new`` and ``new_vel`` ``(n, dim)`` and each robot's move index to ``move``
    ``(n,)``, updates ``pbest``/``pbest_power`` in place and ``world.occ`` to the new positions;
    returns the leader of the step."""
    n, dim = pos.shape
    nm = world.moves.shape[0]
    moves = world.moves
    p = np.empty(n)
    here = np.empty(n, dtype=np.int64)
    for i in range(n):
        here[i] = _flat(world, pos, i)
        p[i] = world.power[here[i]]
        if p[i] > pbest_power[i]:
            pbest_power[i] = p[i]
            for a in range(dim):
                pbest[i, a] = pos[i, a]
    lead = _leader(world, p, pos)
    new[:, :] = pos
    move[:] = 0
    world.clock[0] += 1
    first = world.clock[0]  # the step's first stamp: the leader's

    # the leader
    f = here[lead]
    ok = np.empty(nm, dtype=np.int64)
    best = _leader_move(world, f, _bits(world, pos, lead, f), p[lead], u, ok)
    if best != 0:
        world.occ[f] = -1
        world.occ[f + world.offset[best]] = lead
        world.left[f] = (first << 32) | lead
        move[lead] = best
        for a in range(dim):
            new[lead, a] = pos[lead, a] + moves[best, a]
    cap = np.inf
    if world.cap:
        cap = world.power[f + world.offset[best]]

    # velocities
    for i in range(n):
        s2 = 0.0
        for a in range(dim):
            v = (inertia * vel[i, a] + c1 * r[0, i, a] * float(pbest[i, a] - pos[i, a])
                 + c2 * r[1, i, a] * float(new[lead, a] - pos[i, a]))
            new_vel[i, a] = v
            s2 += v * v
        speed = np.sqrt(s2)
        if speed > v_max:
            fct = v_max / speed
            for a in range(dim):
                new_vel[i, a] = new_vel[i, a] * fct
    for a in range(dim):
        new_vel[lead, a] = float(new[lead, a] - pos[lead, a])

    # followers, in rounds of claims
    active = np.empty(n, dtype=np.int64)
    chosen = np.empty(n, dtype=np.int64)  # per active slot: the move, 0 to wait, -1 settled
    claim = np.zeros(n, dtype=np.int64)  # per robot: the move of its claim that won its target
    better = np.zeros(n, dtype=np.int64)  # per waiting robot: its held moves it rated above staying
    score = np.empty(nm)
    na = 0
    for i in range(n):
        if i != lead:
            active[na] = i
            chosen[na] = -2
            na += 1
    for _ in range(rounds):
        if na == 0:
            break
        world.clock[0] += 1
        stamp = world.clock[0] << 32
        any_move = False
        for q in range(na):  # choose, against the cells as the round began
            i = active[q]
            f = here[i]
            if chosen[q] == 0 and not _woken(world, f, better[i]):
                continue  # waiting, and no cell it waits for was left: it waits again
            bits = _bits(world, pos, i, f)
            for m in range(nm):  # every legal move's score; then the tests in order of score
                s = np.inf
                if m == 0 or (bits >> m) & 1 != 0:
                    s = 0.0
                    for a in range(dim):
                        d = float(pos[i, a] + moves[m, a]) - (pos[i, a] + new_vel[i, a])
                        s += d * d
                score[m] = s
            best_s = np.inf
            best_m = -1
            held_s = np.inf
            wants = 0
            while best_m < 0:
                m = 0  # the least score left, the first move on ties (the reference's argmin)
                for k in range(1, nm):
                    if score[k] < score[m]:
                        m = k
                s = score[m]
                score[m] = np.inf
                if m == 0:  # staying is always open: every move before it was held or capped
                    best_s, best_m = s, 0
                    break
                t = f + world.offset[m]
                if world.power[t] >= cap:
                    continue
                held = world.occ[t] >= 0
                if not held:
                    for j in range(world.box_len[m]):
                        rec = world.left[f + world.box[m, j]]
                        if (rec >> 32) >= first and _same_mid(pos, i, m, rec & 0xFFFFFFFF,
                                                               move[rec & 0xFFFFFFFF], moves):
                            held = True
                            break
                if held:
                    held_s = min(held_s, s)
                    wants |= 1 << m  # held, and rated above staying (it comes before it)
                    continue
                best_s, best_m = s, m
            if best_m != 0:
                chosen[q] = best_m
                any_move = True
            elif held_s < best_s:
                chosen[q] = 0
                better[i] = wants
            else:
                chosen[q] = -1
        if not any_move:
            break
        nk = 0
        for q in range(na):  # settle the claims in index order; a winner moves at once
            i = active[q]
            m = chosen[q]
            if m < 0:
                continue
            if m == 0:
                active[nk] = i
                chosen[nk] = 0
                nk += 1
                continue
            f = here[i]
            t = f + world.offset[m]
            won = (world.mark[t] >> 32) != world.clock[0]
            if won:
                world.mark[t] = stamp | i
                claim[i] = m
                for j in range(world.box_len[m] - 1):  # the target, last, is this claim's own mark
                    rec = world.mark[f + world.box[m, j]]
                    if (rec >> 32) == world.clock[0] and _same_mid(pos, i, m, rec & 0xFFFFFFFF,
                                                                    claim[rec & 0xFFFFFFFF], moves):
                        won = False
                        break
            if not won:
                active[nk] = i
                chosen[nk] = -2  # to choose again
                nk += 1
                continue
            world.mark[f] = stamp | i
            world.occ[f] = -1
            world.occ[t] = i
            world.left[f] = stamp | i
            move[i] = m
            for a in range(dim):
                new[i, a] = pos[i, a] + moves[m, a]
        na = nk
    return lead
