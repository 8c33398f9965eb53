"""The swarm step, compiled: one kernel for one thread, one for several (see :mod:`swarmpath.swarm.fast`).

Both kernels run :func:`swarmpath.swarm.table.table_step` bit for bit, up to
``max_steps`` steps in place, and share every rule of it: the draws
(:mod:`.swarm_draws`), the leader's move
(:func:`leader_step`), a robot's velocity and decision
(:mod:`.swarm_decide`), the claims' outcomes, moves and wake-ups
(:mod:`.swarm_claim`) and the bookkeeping of a step (:func:`record_step`).
They differ only in how claims meet:

* :func:`swarm_steps_serial` (one thread) claims in index order and knows the
  outcome at once (:func:`.swarm_claim.claim`): one pass a round;
* :func:`swarm_steps` (``nt`` threads, each running it with its ``tid``)
  splits the robots between the threads, stakes every claim of a round as an
  atomic minimum (:func:`.swarm_claim.stake`), resolves them after a barrier
  (:func:`.swarm_claim.resolve`), and merges what depends on the robots'
  order (the leader, the trail) on thread 0.

The result does not depend on the kernel or on ``nt``: every robot's draws
and decision are its own and read only what the round started with, a cell
goes to the least claim whatever the order of the claims, a robot decides at
most once a round (``taken``, taken atomically), and the next leader is merged
in index order. Both leave the same state after a step (the same stamps and
grids: see the encodings of :mod:`.swarm_state`), so a call may switch
between them at a step boundary.

A step:

1. the draws: ``u`` for the leader, then ``r1`` ``(n, 2)``, then ``r2``
   ``(n, 2)``, each robot's reached by jumping ahead (:mod:`.swarm_draws`; the
   threads each jump to their robots' in both streams);
2. the leader's move (5.3 STEP 1-6), its personal best and velocity;
3. round 1: every other robot's personal best, velocity (Eq. 5.4, clipped)
   and decision, each claim made at once;
4. later rounds (up to ``rounds``) re-decide only the robots whose decision
   can change: those that lost a claim, and the robots waiting beside a cell
   vacated in the round before for a move onto it they rated better than
   staying (``wgrid``); a cell that became held or crossed only adds to what
   blocks a waiting robot, and a crossing lasts the step;
5. the next leader (highest power; ties: the nearest the goal, then the
   lowest index), the trail, frames, and the stop on the goal.

Every shared part is an ``inline="always"`` function, inlined in numba's IR,
so that a kernel compiles to what it would be written out in one function.
Measured (valgrind's instruction counts of the same steps, and the benchmark):

* the kernels compile without numba's reference counting (``_nrt=False``, as
  numba's own string helpers do): they allocate nothing and every array they
  touch is held by the caller for the call. With it, each helper's references
  to its arrays are counted, and where LLVM merged the releases of two
  branches it could not pair them with the acquires: two atomic operations
  per array and robot stayed in the loops (the personal-best update written
  as a helper with a branch ran 2.6 times slower so, a 24-array named tuple
  passed to helpers far worse), and the threads contended for the counts;
* plain ``@njit`` helpers are inlined by LLVM too, except the larger ones (the
  leader's move, the wake-ups), which stay calls;
* the generator is called through :mod:`.swarm_draws` (see there why).

numba's cache keys a kernel on this file only: after editing
:mod:`.swarm_decide`, :mod:`.swarm_claim`, :mod:`.swarm_draws` or
:mod:`.swarm_state`, clear this folder's ``__pycache__``.
"""

from __future__ import annotations

from numba import njit

from .swarm_draws import draw_ahead, gen_at, gen_load, gen_save, gen_skip, gen_words, robot_draws
from .swarm_claim import apply_winners, claim, file_outcome, move_robot, resolve, stake, wake_waiters
from .swarm_decide import best_leader, better_leader, choose, leader_choice, pso_velocity, wait
from .swarm_state import (
    ASK_GOAL,
    DX,
    DY,
    FRAMES_FULL,
    GOAL,
    GOAL_CELL,
    L_NEXT,
    L_NOW,
    L_WON,
    RAN,
    UNKNOWN_CELL,
    wait_key,
)
from .sync import _cycles, barrier, in_order

# --- the parts of a step both kernels share ----------------------------------------------------


@njit(cache=True, nogil=True, inline="always")
def leader_step(s, log, lead, u, stamp, guided, has_extra, track):
    """The leader ``lead`` moves (:func:`.swarm_decide.leader_choice`, ``u`` its draw) in step
    ``stamp``; its personal best (its cell before the move) and velocity (its move) follow,
    and ``pnow``; with ``track`` the cell entered is marked in ``log.visited``. Returns its
    new cell ``(gbx, gby)``. Writes what :func:`.swarm_claim.move_robot` writes, ``pbp``,
    ``pbest``, ``vel``, ``pnow``."""
    pos = s.pos
    pnow = s.pnow
    pbp = s.pbp
    pbest = s.pbest
    vel = s.vel
    visited = log.visited
    lx = pos[lead, 0]
    ly = pos[lead, 1]
    best = leader_choice(s, lx, ly, u, guided, has_extra)
    gbx = lx + DX[best]
    gby = ly + DY[best]
    if pnow[lead] > pbp[lead]:
        pbp[lead] = pnow[lead]
        pbest[lead, 0] = lx
        pbest[lead, 1] = ly
    vel[lead, 0] = float(gbx - lx)
    vel[lead, 1] = float(gby - ly)
    if best != 0:
        move_robot(s, lead, lx, ly, gbx, gby, stamp)
        if track:
            visited[gby, gbx] = True
    pnow[lead] = s.power[gby, gbx]  # (unchanged when it stays)
    return gbx, gby


@njit(cache=True, nogil=True, inline="always")
def record_step(s, log, used, lead, done, k, nf, every, check_goal):
    """The bookkeeping after the engine's step ``k``, the ``done``-th of the call (from 0):
    ``used`` led it, ``lead`` leads the next one. Writes ``log.trail[done]``,
    ``log.leaders[done]``, the positions to ``log.frames[nf]`` every ``every``-th step
    (0: never) and ``used`` to the scalars. Returns ``(nf, stop)``: the frames written and
    :data:`RAN`, or why the call stops (:data:`GOAL`, :data:`ASK_GOAL`, :data:`FRAMES_FULL`)."""
    pos = s.pos
    trail = log.trail
    frames = log.frames
    goal_status = log.goal_status
    tx = pos[lead, 0]
    ty = pos[lead, 1]
    trail[done, 0] = tx
    trail[done, 1] = ty
    log.leaders[done] = lead
    if every > 0 and k % every == 0:
        for i in range(pos.shape[0]):
            frames[nf, i, 0] = pos[i, 0]
            frames[nf, i, 1] = pos[i, 1]
        nf += 1
    s.scalars[0].used = used
    stop = RAN
    if check_goal:
        g = goal_status[ty, tx]
        if g == GOAL_CELL:
            stop = GOAL
        elif g <= UNKNOWN_CELL:  # (any negative status)
            stop = ASK_GOAL
    if stop == RAN and every > 0 and nf == frames.shape[0]:
        stop = FRAMES_FULL
    return nf, stop


# --- one thread ------------------------------------------------------------------------------


@njit(cache=True, nogil=True, inline="always")
def claim_now(s, i, n, px, py, wx, wy, stamp, key, rstamp, won, nw, nxt, na):
    """The one-thread kernel's decision of robot ``i`` (of ``n``) on ``(px, py)`` aiming at
    ``(wx, wy)`` in round ``rstamp``: its move (:func:`.swarm_decide.choose`), and either it
    waits for its better moves (:func:`.swarm_decide.wait`) or it claims the move's cell at
    once, in index order (:func:`.swarm_claim.claim`), the outcome filed into ``won[:nw]`` /
    ``nxt[:na]`` (:func:`.swarm_claim.file_outcome`). Returns ``(nw, na)``.

    (One branch on the move: a helper that wrote the wait and returned the move, with the
    claim behind a second test of it in the kernel, ran 1.9% more instructions in 200
    steps of 1,000 robots, counted by valgrind.)"""
    c, better = choose(s, px, py, wx, wy, stamp)
    if c == 0:
        wait(s, px, py, key, better)
    else:
        res = claim(s, i, n, px, py, c, rstamp)
        nw, na = file_outcome(s, i, res, rstamp + 1, won, nw, nxt, na)
    return nw, na


@njit(cache=True, _nrt=False)
def swarm_steps_serial(s, log, rs, max_steps):
    """Up to ``max_steps`` steps of the swarm on one thread, in place: the fused kernel.

    Parameters
    ----------
    s : SwarmArrays
        The swarm, its world and scratch (row 0 of ``lists`` and ``bitmap``);
        ``s.scalars`` is read and left as after the last step.
    log : StepLog
        Step ``d`` of the call writes the leader's cell to ``log.trail[d]`` and its
        index to ``log.leaders[d]``; frames, visited cells and the goal status as
        the scalars' ``frame_every``, ``track`` and ``check_goal`` say.
    rs : uint64 (4,) or float64 (m,)
        A PCG64 state (read and written back), or the call's next ``m`` draws of
        another generator, ``m >= max_steps * (1 + 4 * n)`` (:mod:`.swarm_draws`).
    max_steps : int
        Steps at most.

    Returns
    -------
    steps : int
        Steps run.
    status : int
        :data:`RAN` (all steps run), :data:`GOAL` (the leader reached a cell of
        goal status 1), :data:`ASK_GOAL` (the leader is on a cell of unknown
        status: the caller decides) or :data:`FRAMES_FULL`.
    """
    pos = s.pos
    vel = s.vel
    n = pos.shape[0]
    sv = s.scalars[0]
    gx = sv.gx
    gy = sv.gy
    rounds = sv.rounds
    guided = sv.guided
    has_extra = s.gextra.shape[0] == s.occ.shape[0] and s.gextra.shape[1] == s.occ.shape[1]
    check_goal = sv.check_goal
    track = sv.track
    every = sv.frame_every
    inertia, c1, c2, vmax = sv.inertia, sv.c1, sv.c2, sv.v_max
    lead = sv.leader
    k = sv.step
    stamp = sv.stamp
    rstamp = sv.round_stamp
    nf = sv.frames
    bitmap = s.bitmap[0]
    act = s.lists[0, L_NOW]  # this round's deciders
    nxt = s.lists[0, L_NEXT]  # the next round's
    won = s.lists[0, L_WON]  # this round's winners
    st = gen_load(rs)
    status = RAN
    done = 0
    for _ in range(max_steps):
        k += 1
        stamp += 1
        key = wait_key(stamp)
        used = lead
        st, u, sa = draw_ahead(st, 2 * n)
        sb = st  # r2 follows r1 (jumped over): drawn beside it, robot by robot
        gbx, gby = leader_step(s, log, used, u, stamp, guided, has_extra, track)
        # round 1, fused with personal bests and velocities
        rstamp += 1
        na = 0
        nw = 0
        for i in range(n):
            sa, sb, a0, a1, b0, b1 = robot_draws(sa, sb)
            if i == used:
                continue
            px = pos[i, 0]
            py = pos[i, 1]
            vx, vy = pso_velocity(s, i, px, py, gbx, gby, a0, a1, b0, b1, inertia, c1, c2, vmax)
            nw, na = claim_now(s, i, n, px, py, px + vx, py + vy, stamp, key, rstamp, won, nw, nxt, na)
        st = sb
        r = 1
        while True:
            apply_winners(s, log, won, nw, stamp, track)
            if r >= rounds:
                break
            na = wake_waiters(s, won, nw, key, rstamp + 1, nxt, na, 1)
            if na == 0:
                break
            in_order(nxt, na, bitmap)  # (each once: the losers and the woken are taken)
            r += 1
            rstamp += 1
            act, nxt = nxt, act
            count = na
            na = 0
            nw = 0
            for t in range(count):
                i = act[t]
                px = pos[i, 0]
                py = pos[i, 1]
                nw, na = claim_now(s, i, n, px, py, px + vel[i, 0], py + vel[i, 1], stamp, key, rstamp, won, nw,
                                   nxt, na)
        lead = best_leader(s, 0, n, gx, gy)
        nf, stop = record_step(s, log, used, lead, done, k, nf, every, check_goal)
        done += 1
        if stop != RAN:
            status = stop
            break
    gen_save(st, rs)
    sv.leader = lead
    sv.step = k
    sv.stamp = stamp
    sv.round_stamp = rstamp
    sv.frames = nf
    return done, status


# --- threads -------------------------------------------------------------------------------------


@njit(cache=True, nogil=True, inline="always")
def stake_now(s, i, n, nt, px, py, wx, wy, stamp, key, rstamp, claims, ncl):
    """The threads' decision of robot ``i`` (of ``n``) on ``(px, py)`` aiming at ``(wx, wy)`` in
    round ``rstamp``: as :func:`claim_now`, but the claim is staked (:func:`.swarm_claim.stake`,
    resolved once every thread has staked its own) and listed in ``claims[:ncl]``. Returns
    the new ``ncl``."""
    c, better = choose(s, px, py, wx, wy, stamp)
    if c == 0:
        wait(s, px, py, key, better)
    else:
        ncl = stake(s, i, n, nt, px, py, c, rstamp, claims, ncl)
    return ncl


@njit(cache=True, nogil=True, inline="always")
def span(t, nt, m):
    """The part ``[lo, hi)`` of ``range(m)`` that thread ``t`` of ``nt`` takes."""
    return t * m // nt, (t + 1) * m // nt


@njit(cache=True, nogil=True, _nrt=False)
def swarm_steps(tid, nt, team, s, log, rs, max_steps):
    """Up to ``max_steps`` steps of the swarm in place, run by ``nt`` threads at once.

    Parameters
    ----------
    tid, nt : int
        This thread (``0 <= tid < nt``) and the number of threads; all run with the
        same arguments (:class:`swarmpath.swarm.fast.FastSwarm` starts them).
    team : Team
        The threads' barrier, broadcast and counts (fresh for the call), and the
        cuts of round 1 (thread 0 rebalances them after every step; the result does
        not depend on them).
    s, log, rs, max_steps
        As :func:`swarm_steps_serial` (``s.lists`` and ``s.bitmap`` with a row per
        thread).

    Returns
    -------
    steps, status : int
        As :func:`swarm_steps_serial`.

    Notes
    -----
    Each thread makes round 1 for its robots ``cuts[tid]:cuts[tid + 1]``; in a later
    round each thread's deciders are its losers and the robots it woke (in index
    order, for the memory's sake), and the threads split the concatenated lists
    evenly (the crowd's front, where robots move and lose, is often one thread's):
    no merge, four barriers a round.
    """
    pos = s.pos
    vel = s.vel
    pnow = s.pnow
    lists = s.lists
    n = pos.shape[0]
    bar = team.bar
    sh = team.shared[0]
    counts = team.counts
    cuts = team.cuts
    sv = s.scalars[0]
    gx = sv.gx
    gy = sv.gy
    rounds = sv.rounds
    guided = sv.guided
    has_extra = s.gextra.shape[0] == s.occ.shape[0] and s.gextra.shape[1] == s.occ.shape[1]
    check_goal = sv.check_goal
    track = sv.track
    every = sv.frame_every
    inertia, c1, c2, vmax = sv.inertia, sv.c1, sv.c2, sv.v_max
    lead = sv.leader
    k = sv.step
    stamp = sv.stamp
    rstamp = sv.round_stamp
    nf = sv.frames
    bitmap = s.bitmap[tid]
    claims = lists[tid, L_NOW]  # this thread's claims of the round
    won = lists[tid, L_WON]  # its winners
    nxt = lists[tid, L_NEXT]  # its deciders of the next round
    st = gen_load(rs)
    status = RAN
    done = 0
    for _ in range(max_steps):
        k += 1
        stamp += 1
        key = wait_key(stamp)
        if tid == 0:
            used = lead
            st, u, base = draw_ahead(st, 4 * n)
            sh.rng_hi, sh.rng_lo = gen_words(base)
            gbx, gby = leader_step(s, log, used, u, stamp, guided, has_extra, track)
            sh.leader = used
            sh.gbx = gbx
            sh.gby = gby
        barrier(bar, nt)
        used = sh.leader
        gbx = sh.gbx
        gby = sh.gby
        lo_i = cuts[tid]  # this thread's robots in round 1
        hi_i = cuts[tid + 1]
        # round 1, fused with personal bests and velocities
        rstamp += 1
        base = gen_at(st, sh.rng_hi, sh.rng_lo)
        sa = gen_skip(base, 2 * lo_i)
        sb = gen_skip(base, 2 * n + 2 * lo_i)
        ncl = 0
        t_dec = _cycles()
        for i in range(lo_i, hi_i):
            sa, sb, a0, a1, b0, b1 = robot_draws(sa, sb)
            if i == used:
                continue
            px = pos[i, 0]
            py = pos[i, 1]
            vx, vy = pso_velocity(s, i, px, py, gbx, gby, a0, a1, b0, b1, inertia, c1, c2, vmax)
            ncl = stake_now(s, i, n, nt, px, py, px + vx, py + vy, stamp, key, rstamp, claims, ncl)
        counts[tid].time = _cycles() - t_dec
        barrier(bar, nt)
        r = 1
        while True:
            # each thread resolves its claims, then applies its winners (distinct cells);
            # its losers are the first of its deciders of the next round
            next_round = rstamp + 1
            nwin = 0
            nact = 0
            for q in range(ncl):
                i = claims[q]
                res = resolve(s, i, n, rstamp)
                # (taken is seen by the other threads' wake-ups after the barrier)
                nwin, nact = file_outcome(s, i, res, next_round, won, nwin, nxt, nact)
            barrier(bar, nt)
            apply_winners(s, log, won, nwin, stamp, track)
            if r >= rounds:
                break
            barrier(bar, nt)
            nact = wake_waiters(s, won, nwin, key, next_round, nxt, nact, nt)
            in_order(nxt, nact, bitmap)
            counts[tid].act = nact
            barrier(bar, nt)
            total = 0
            for t in range(nt):
                total += counts[t].act
            if total == 0:
                break
            r += 1
            rstamp += 1
            ncl = 0
            q0, q1 = span(tid, nt, total)
            before = 0  # the deciders listed by the threads before thread t
            for t in range(nt):
                cnt = counts[t].act
                for q in range(max(q0 - before, 0), min(q1 - before, cnt)):
                    i = lists[t, L_NEXT, q]
                    px = pos[i, 0]
                    py = pos[i, 1]
                    ncl = stake_now(s, i, n, nt, px, py, px + vel[i, 0], py + vel[i, 1], stamp, key, rstamp,
                                    claims, ncl)
                before += cnt
            barrier(bar, nt)
        barrier(bar, nt)
        counts[tid].best = best_leader(s, lo_i, hi_i, gx, gy)
        barrier(bar, nt)
        if tid == 0:
            lead = counts[0].best
            for t in range(1, nt):
                j = counts[t].best
                if j < n and better_leader(pnow[j], j, pnow[lead], lead, pos, gx, gy):
                    lead = j
            nf, stop = record_step(s, log, used, lead, done, k, nf, every, check_goal)
            sh.stop = stop
            if nt > 1:
                rebalance(nt, n, cuts, counts, team.new_cuts)
        done += 1
        barrier(bar, nt)
        if sh.stop != RAN:
            status = sh.stop
            break
    if tid == 0:
        gen_save(st, rs)
        sv.leader = lead
        sv.step = k
        sv.stamp = stamp
        sv.round_stamp = rstamp
        sv.frames = nf
    return done, status


@njit(cache=True, nogil=True)
def rebalance(nt, n, cuts, counts, new):
    """Thread 0: move the cuts between the threads' robots of round 1 (int64 ``(nt + 1,)``)
    so that each would have taken the same time in the last step (``counts[t].time``, cycles;
    cost per robot taken constant over each thread's part; half way there, against jitter).
    ``new`` (int64 ``(nt + 1,)``) is scratch. Only the work's split changes, never a result."""
    total = 0.0
    for t in range(nt):
        if counts[t].time <= 0 or cuts[t + 1] <= cuts[t]:
            return
        total += counts[t].time
    t = 0
    acc = 0.0  # time of the parts before part t
    for c in range(1, nt):
        goal = total * c / nt
        while acc + counts[t].time < goal:
            acc += counts[t].time
            t += 1
        rate = counts[t].time / (cuts[t + 1] - cuts[t])
        new[c] = cuts[t] + int((goal - acc) / rate)
    for c in range(1, nt):
        cut = (cuts[c] + new[c]) // 2
        cuts[c] = min(max(cut, cuts[c - 1]), n)
