"""The ant colony, compiled: ants shuttling between the start and the goal under the motion rules.

One call of :func:`colony_steps` runs up to ``max_steps`` steps of the whole
colony (see :mod:`swarmpath.planners.aco` for the algorithm and its
sources). A step moves every ant once, in index order (a lower index decides
first and sees where the lower ones went): an ant stays, moves to a free
neighbour without cutting a corner, or steps back along its own walk; it may
not enter a cell held by another ant (so no two share a cell and none swap)
nor cross the diagonal another ant took this step in the same box (2 x 2 cells,
or 2 x 2 x 2 voxels). Cells are flat indices and moves come from the colony's
move table (:mod:`.aco_state`), so one kernel runs 2D grids and voxel worlds.

An ant walks towards its *target* (the goal cells, or the start cell) as a
depth-first walk with a tabu list (Trémaux's rule for mazes): it never
re-enters a cell of its own walk, and at a dead end (every neighbour tabu or
blocked) it steps back along the walk, the cell it leaves staying tabu. A
target cell in sight (a free neighbour) is taken. Otherwise the next cell is
drawn with probability ``tau^alpha * eta^beta`` (``eta = 1 / (1 + detour)``)
among the free cells not tabu, or with probability ``q0`` the best of them
is taken; but when the best cell is held and outweighs the best free one
:data:`WAIT_FOR` times, the ant waits for it up to ``patience`` steps (unless
the two ants wait for each other's cells and the other has the right of way,
:func:`outranks`: then it steps aside at once, next to that cell if it can).
When every cell it may take is held by an ant, it waits; it gives way (steps
back, the cell it leaves leaving its tabu list so that it may come back) at
once when an ant with the right of way in one of those cells waits to come
into its own, and otherwise with probability ``yield_p`` a step once it has waited
``patience`` steps in a row. An ant that should give way but cannot step
back, or that cannot step back out of a dead end, squeezes out after
``patience`` waits with probability ``yield_p`` a step: onto any free
neighbour, tabu or not (its walk then has a loop, cut when the tour is
counted). A walk that began at the start cell or at a goal cell is a *tour*.

The state and its encodings are :mod:`.aco_state`'s; tours and pheromone
:mod:`.aco_tours`'s.

numba's cache keys a kernel on its own file only: after editing
:mod:`.aco_state`, :mod:`.aco_tours`, :mod:`.paths` or :mod:`.flat_path_moves`,
clear this folder's ``__pycache__``.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from .aco_state import (
    ARRIVED,
    DONE_CAP,
    DONE_STEPS,
    EMPTY,
    EXHAUSTED,
    GAVE_UP,
    RUNNING,
    T_BACK,
    T_EXHAUSTED,
    T_FORWARD,
    T_GAVE_UP,
    T_GIVE_WAY,
    T_SQUEEZE,
    T_WAIT,
    TO_GOAL,
    cell_xyz,
)
from .aco_tours import settle
from .rng import rng_draw, rng_load, rng_save

#: An ant waits (up to ``patience`` steps) for a held cell whose weight is this many times that of
#: the best free one, rather than step aside (off a trail, an ant may be lost for long).
WAIT_FOR = 4.0


@njit(cache=True, nogil=True)
def crosses(occ, moved, src, box, nbox, step, f, m, nb):
    """Whether the diagonal move ``m`` from cell ``f`` to ``nb`` meets a move made in ``step``
    through the same box: two moves meet when their midpoints coincide (two face diagonals of
    one square, two space diagonals of one cube), that is when an ant in a corner ``b`` of the
    box came from the corner ``f + nb - b``."""
    s = f + nb
    for k in range(nbox[m]):
        b = f + box[m, k]
        j = occ[b]
        if j != EMPTY and moved[j] == step and src[j] == s - b:
            return True
    return False


@njit(cache=True, nogil=True)
def step_to(occ, pos, src, moved, visits, i, step, nb):
    """Ant ``i`` moves to cell ``nb`` in ``step``."""
    f = pos[i]
    occ[f] = EMPTY
    occ[nb] = i
    src[i] = f
    moved[i] = step
    pos[i] = nb
    visits[nb] += 1


@njit(cache=True, nogil=True)
def step_back(occ, pos, src, moved, visits, stack, depth, mark, off, box, nbox, i, step, untabu):
    """Ant ``i`` steps back along its walk if that cell is free and the move crosses none
    (``untabu``: the cell it leaves leaves its tabu list); returns whether it moved."""
    k = depth[i]
    if k < 2:
        return False
    f = pos[i]
    p = stack[i, k - 2]
    m = 0
    for mm in range(1, off.shape[0]):
        if off[mm] == p - f:
            m = mm
    if occ[p] != EMPTY or crosses(occ, moved, src, box, nbox, step, f, m, p):
        return False
    if untabu:
        mark[i, f] = 0
    depth[i] = k - 1
    step_to(occ, pos, src, moved, visits, i, step, p)
    return True


@njit(cache=True, nogil=True)
def squeeze(occ, moved, src, legal, off, box, nbox, step, f, st):
    """A move to a free neighbour of cell ``f`` drawn uniformly, tabu or not, crossing no move of
    ``step`` (an ant held up too long squeezes out; its walk gets a loop, cut at the end); -1
    when there is none. Returns the generator state and the move."""
    bits = legal[f]
    nq = 0
    for m in range(1, off.shape[0]):
        if (bits >> m) & 1 != 0 and occ[f + off[m]] == EMPTY and not crosses(
                occ, moved, src, box, nbox, step, f, m, f + off[m]):
            nq += 1
    if nq == 0:
        return st, -1
    st, u = rng_draw(st)
    pick = min(int(u * nq), nq - 1)
    for m in range(1, off.shape[0]):
        if (bits >> m) & 1 != 0 and occ[f + off[m]] == EMPTY and not crosses(
                occ, moved, src, box, nbox, step, f, m, f + off[m]):
            if pick == 0:
                return st, m
            pick -= 1
    return st, -1


@njit(cache=True, nogil=True)
def outranks(depth, a, b):
    """Whether ant ``a`` has the right of way over ant ``b`` when each waits for the other's cell:
    the one whose walk is shorter (it has just left an end: an ant backing out of a goal cell
    in a dead end must not be pushed back by those that come to it), then the lower index."""
    return depth[a] < depth[b] or (depth[a] == depth[b] and a < b)


@njit(cache=True, nogil=True)
def draw_among(weight, busy, k, u, free_only):
    """Roulette over the first ``k`` candidates by ``weight`` (``free_only``: those not ``busy``)
    with the uniform draw ``u``; -1 when none qualifies."""
    total = 0.0
    last = -1
    for j in range(k):
        if free_only and busy[j]:
            continue
        total += weight[j]
        last = j
    if last < 0:
        return -1
    r = u * total
    acc = 0.0
    for j in range(k):
        if free_only and busy[j]:
            continue
        acc += weight[j]
        if r < acc:
            return j
    return last


@njit(cache=True, nogil=True)
def log_cell(row, sv, f):
    """Write the coordinates of flat cell ``f`` into ``row`` (``(dims,)``)."""
    x, y, z = cell_xyz(sv.stride_y, sv.stride_z, f)
    row[0] = x
    row[1] = y
    if row.shape[0] == 3:
        row[2] = z


@njit(cache=True, nogil=True)
def leader_of(c):
    """The ant nearest the goal cell (octile); ties: the lowest index."""
    best = 0
    bd = np.inf
    for i in range(c.pos.shape[0]):
        d = c.hdist[TO_GOAL, c.pos[i]]
        if d < bd:
            bd = d
            best = i
    return best


@njit(cache=True, nogil=True)
def colony_steps(c, log, rs, max_steps, until_event):
    """Run up to ``max_steps`` steps of the colony ``c`` (a :class:`Colony`), writing a row of
    ``log`` (an :class:`AntLog`) per step, drawing from ``rs`` (a PCG64 state array or a
    Generator); stops early when the scalars' ``status`` leaves :data:`RUNNING`, and with
    ``until_event`` after a step with events (tidying a tour and laying pheromone are the long
    steps). Returns the steps run; a colony run in calls of any length does the same steps.

    A step moves every ant once, in index order (see the module docstring), and notes the
    events: :data:`ARRIVED` (the ant stands on its target), :data:`GAVE_UP` (its walk is too
    long; it stayed), :data:`EXHAUSTED` (every cell around where its walk began is tabu; it
    stayed); then :func:`settle` deals with them in that order (the events of a step after the
    budget ran out are dropped).

    The step is written out in this one body over local arrays, calling only small functions
    of a few arrays: numba counts the references to the arrays of a structure bound in a
    function (two atomic operations an array), and cannot prove them useless in a body this
    size; a call with ``c`` in every ant's step made the walk ten times slower.
    """
    sv = c.scalars[0]
    legal, goal, occ, mark, stack, depth = c.legal, c.goal, c.occ, c.mark, c.stack, c.depth
    pos, src, moved, heading, counted, trip = c.pos, c.src, c.moved, c.heading, c.counted, c.trip
    tsteps, waited, taua, visits, part, events = c.tsteps, c.waited, c.taua, c.visits, c.part, c.events
    cand, weight, busy, want, tally = c.cand, c.weight, c.busy, c.want, c.tally
    off, cost, box, nbox, cheb, hdist = c.off, c.cost, c.box, c.nbox, c.cheb, c.hdist
    nm = off.shape[0]
    n = pos.shape[0]
    st = rng_load(rs)
    done = 0
    while done < max_steps and sv.status == RUNNING:
        sv.step += 1
        step = sv.step
        beta = sv.beta
        ne = 0
        for i in range(n):
            if tsteps[i] >= sv.walk_limit:
                events[ne, 0] = i
                events[ne, 1] = GAVE_UP
                tally[T_GAVE_UP] += 1
                ne += 1
                continue
            tsteps[i] += 1
            f = pos[i]
            hd = heading[i]
            tgt = sv.goal if hd == TO_GOAL else sv.start
            here = hdist[hd, f]
            bits = legal[f]
            tr = trip[i]
            k = 0
            direct = -1
            for m in range(1, nm):
                if (bits >> m) & 1 == 0:
                    continue
                nb = f + off[m]
                if mark[i, nb] == tr:
                    continue
                b = occ[nb] != EMPTY or crosses(occ, moved, src, box, nbox, step, f, m, nb)
                if not b and (goal[nb] != 0 if hd == TO_GOAL else nb == tgt):
                    direct = m
                detour = cost[m] + hdist[hd, nb] - here
                detour = max(detour, 0.0)
                cand[k] = m
                weight[k] = taua[nb] * (1.0 + detour) ** (-beta)
                busy[k] = b
                k += 1
            mv = direct  # the target in sight: take it
            if mv >= 0:
                tally[T_FORWARD] += 1
            elif k == 0:  # a dead end: step back (the cell stays tabu)
                if depth[i] < 2:  # back where the walk began, every cell tabu
                    events[ne, 0] = i
                    events[ne, 1] = EXHAUSTED
                    ne += 1
                    tally[T_EXHAUSTED] += 1
                    continue
                if step_back(occ, pos, src, moved, visits, stack, depth, mark, off, box, nbox, i, step, False):
                    waited[i] = 0
                    want[i] = EMPTY
                    tally[T_BACK] += 1
                    continue
                if waited[i] >= sv.patience:  # held up: squeeze out, maybe
                    st, u = rng_draw(st)
                    if u < sv.yield_p:
                        st, mv = squeeze(occ, moved, src, legal, off, box, nbox, step, f, st)
                if mv < 0:
                    waited[i] += 1
                    want[i] = stack[i, depth[i] - 2]
                    tally[T_WAIT] += 1
                    continue
                tally[T_SQUEEZE] += 1
            else:
                nfree = 0
                pushed = False  # an ant with the right of way waits to come into this cell from one it would take
                best_busy = -1
                best_free = 0.0
                occ_best = 0  # the ant on the best held cell (0 when a crossing holds it: no matter)
                for jj in range(k):
                    if not busy[jj]:
                        nfree += 1
                        best_free = max(best_free, weight[jj])
                        continue
                    q = occ[f + off[cand[jj]]]
                    if q != EMPTY and want[q] == f and outranks(depth, q, i):
                        pushed = True
                    if best_busy < 0 or weight[jj] > weight[best_busy]:
                        best_busy = jj
                        occ_best = q if q != EMPTY else 0
                if nfree == 0:  # every cell it may take is held: wait, or give way
                    give_way = pushed
                    if not give_way and waited[i] >= sv.patience:
                        st, u = rng_draw(st)
                        give_way = u < sv.yield_p
                    if give_way:
                        if step_back(occ, pos, src, moved, visits, stack, depth, mark, off, box, nbox, i, step,
                                     True):
                            waited[i] = 0
                            want[i] = EMPTY
                            tally[T_GIVE_WAY] += 1
                            continue
                        st, mv = squeeze(occ, moved, src, legal, off, box, nbox, step, f, st)
                    if mv < 0:
                        waited[i] += 1
                        tally[T_WAIT] += 1
                        if give_way and depth[i] >= 2:  # it would step back: into that cell
                            want[i] = stack[i, depth[i] - 2]
                        else:
                            want[i] = f + off[cand[best_busy]]
                        continue
                    tally[T_SQUEEZE] += 1
                elif (best_busy >= 0 and waited[i] < sv.patience and weight[best_busy] > WAIT_FOR * best_free
                      and not (want[occ_best] == f and outranks(depth, occ_best, i))):
                    # the best cell by far is held: wait for it (its ant will likely move on), unless the
                    # two wait for each other's cells and the other has the right of way
                    waited[i] += 1
                    tally[T_WAIT] += 1
                    want[i] = f + off[cand[best_busy]]
                    continue
                else:
                    if best_busy >= 0 and weight[best_busy] > WAIT_FOR * best_free:
                        # stepping aside from a trail: to a cell beside the held one if there is one,
                        # so that the ant can come back onto the trail once the other has passed
                        mb = cand[best_busy]
                        beside = 0
                        for jj in range(k):
                            if not busy[jj] and cheb[cand[jj], mb] == 1:
                                beside += 1
                        if beside > 0:
                            for jj in range(k):
                                if not busy[jj] and cheb[cand[jj], mb] > 1:
                                    busy[jj] = True
                    j = -1
                    if sv.q0 > 0.0:
                        st, u = rng_draw(st)
                        if u < sv.q0:  # Ant Colony System: the best free candidate
                            for jj in range(k):
                                if not busy[jj] and (j < 0 or weight[jj] > weight[j]):
                                    j = jj
                    if j < 0:
                        st, u = rng_draw(st)
                        j = draw_among(weight, busy, k, u, True)
                    mv = cand[j]
                    tally[T_FORWARD] += 1
            nb = f + off[mv]
            step_to(occ, pos, src, moved, visits, i, step, nb)
            want[i] = EMPTY
            stack[i, depth[i]] = nb
            depth[i] += 1
            mark[i, nb] = tr
            waited[i] = 0
            if goal[nb] != 0 if hd == TO_GOAL else nb == tgt:
                events[ne, 0] = i
                events[ne, 1] = ARRIVED
                ne += 1
            elif counted[i] and hd == TO_GOAL and sv.found == 0:
                d = hdist[TO_GOAL, nb]
                if d < sv.part_dist:  # the walk from the start nearest the goal so far (an approximate answer)
                    kk = depth[i]
                    for t in range(kk):
                        part[t] = stack[i, t]
                    sv.part_n = kk
                    sv.part_dist = d
        for e in range(ne):
            if sv.status == RUNNING:
                settle(c, events[e, 0], events[e, 1])
        lead = 0
        bd = np.inf
        for i in range(n):  # the leader: the ant nearest the goal cell; ties: the lowest index
            d = hdist[TO_GOAL, pos[i]]
            if d < bd:
                bd = d
                lead = i
        sv.leader = lead
        log_cell(log.trail[done], sv, pos[lead])
        log.leaders[done] = lead
        if sv.log_frames:
            for i in range(n):
                log_cell(log.frames[done, i], sv, pos[i])
        done += 1
        if sv.status == RUNNING:
            if sv.step_limit > 0 and sv.step >= sv.step_limit:
                sv.status = DONE_STEPS
            elif sv.step >= sv.step_cap:
                sv.status = DONE_CAP
        if until_event and ne > 0:
            break
    rng_save(st, rs)
    return done
