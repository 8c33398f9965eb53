"""The compiled swarm engine: :class:`FastSwarm` steps the swarm as
:func:`swarmpath.swarm.table.table_step` does on a grid, bit for bit.

The same random draws in the same order (``u`` for the leader, then ``r1``
``(n, 2)``, then ``r2`` ``(n, 2)``), the same floating point operations in the
same order, the same tie-breaking and the same rounds of conflict resolution.
The kernels are in :mod:`swarmpath.kernels.swarm_step`; they take the swarm as
the named structures of :mod:`swarmpath.kernels.swarm_state`
(:class:`~swarmpath.kernels.swarm_state.SwarmArrays`, built here once, a
:class:`~swarmpath.kernels.swarm_state.StepLog` per call) with its scalars in
one record (:data:`~swarmpath.kernels.swarm_state.SCALARS`).

Threads never change a result. Swarms of :data:`PARALLEL_ROBOTS` robots or
more are stepped by ``swarm_steps`` on one thread per core (at most two):
the robots are split between the threads, every robot's draws and decision are
its own, claims are an atomic minimum of the robot index on the target cell
(so the lowest index wins whatever the threads' order), and what depends on
the robots' order is merged by thread 0; the threads meet at a spin barrier.
Smaller swarms run ``swarm_steps_serial``, the same step fused for one thread;
both kernels share every rule of the step. Both kinds of threads are plain
Python threads, so forking is safe.
"""

from __future__ import annotations

import threading
import time

import numpy as np

from ..kernels.rng import RngLink
from ..kernels.rows import one_thread_per_run, team_threads, threads_override
from ..kernels.swarm_state import (
    ASK_GOAL,
    FRAMES_FULL,
    GOAL,
    RAN,
    SCALARS,
    StepLog,
    SwarmArrays,
    new_team,
)
from ..kernels.swarm_step import swarm_steps, swarm_steps_serial
from .state import SwarmState, leader_of

__all__ = ["FastSwarm", "fast_step", "swarm_threads", "one_thread_per_run", "PARALLEL_ROBOTS", "RAN", "GOAL",
           "ASK_GOAL", "FRAMES_FULL"]


class FastSwarm:
    """The swarm's arrays for the compiled step; advances in place.

    Parameters
    ----------
    world : Arena2D
        Power, legal move bits, goal cell.
    state : SwarmState
        The start state (copied, never changed).
    params : SwarmParams
        PSO parameters.
    occupancy : int32 (H, W) or None
        Robot index per cell (-1 empty), matching ``state.positions``; used and
        updated in place when given.
    threads : int or None
        Threads that step the swarm together (None: :func:`swarm_threads`); the
        results are the same for any count. Other bit generators than PCG64 use one.
    """

    def __init__(self, world, state, params, occupancy: np.ndarray | None = None, threads: int | None = None):
        self.threads = threads
        self.world = world
        self.params = params
        self.power = np.ascontiguousarray(world.power, dtype=np.float64)
        self.legal = np.ascontiguousarray(world.legal, dtype=np.uint16)
        pos = np.array(state.positions, dtype=np.int64, order="C", copy=True)
        n = len(pos)
        h, w = self.power.shape
        if occupancy is None:
            occupancy = np.full((h, w), -1, dtype=np.int32)
            occupancy[pos[:, 1], pos[:, 0]] = np.arange(n, dtype=np.int32)
        self.occupancy = occupancy
        # 1 where a robot is, padded by one cell: rmap[y + 1, x + 1] for (x, y)
        self.rmap = np.zeros((h + 2, w + 2), dtype=np.uint8)
        self.rmap[pos[:, 1] + 1, pos[:, 0] + 1] = 1
        self.pos = pos
        self.vel = np.array(state.velocities, dtype=np.float64, order="C", copy=True)
        self.pbest = np.array(state.pbest, dtype=np.int64, order="C", copy=True)
        self.pbp = np.array(state.pbest_power, dtype=np.float64, order="C", copy=True)
        self.pnow = self.power[pos[:, 1], pos[:, 0]].copy()
        # the wait grid: (step stamp mod 2**23) << 8 | better moves >> 1 of the robot waiting on a cell
        self.wgrid = np.zeros((h, w), dtype=np.int32)
        self.lists = np.zeros((1, 3, n), dtype=np.int64)  # per thread: rows L_NEXT, L_WON, L_NOW
        self.bitmap = np.zeros((1, n // 64 + 1), dtype=np.uint64)  # per thread: a bit per robot
        self.cuts = np.array([0, n], dtype=np.int64)  # the threads' robots in round 1
        self._probe: dict[int, float] | None = None  # seconds per step by thread count, once measured
        self._since_probe = 0
        self.scalars = np.zeros(1, dtype=SCALARS)
        sc = self.scalars[0]  # (a view: writes go to the array)
        sc["gx"], sc["gy"] = world.goal_cell
        sc["leader"] = leader_of(self.pnow, pos, world.goal_cell)
        sc["used"] = state.leader
        sc["rounds"] = params.rounds
        sc["inertia"], sc["c1"], sc["c2"], sc["v_max"] = params.inertia, params.c1, params.c2, params.v_max
        self.step0 = int(state.step)
        guide = getattr(world, "guide", None)
        sc["guided"] = guide is not None
        if guide is None:
            self.gdist = self.gextra = np.zeros((1, 1), dtype=np.float64)
        else:
            self.gdist = np.ascontiguousarray(guide.distance, dtype=np.float64)
            self.gextra = (np.zeros((1, 1), dtype=np.float64) if guide.extra is None
                           else np.ascontiguousarray(guide.extra, dtype=np.float64))
        #: everything the kernels take, by name (the arrays above and the per-robot scratch)
        self.arrays = SwarmArrays(
            power=self.power, legal=self.legal, gdist=self.gdist, gextra=self.gextra, pos=pos, vel=self.vel,
            pbest=self.pbest, pbp=self.pbp, pnow=self.pnow, occ=occupancy, rmap=self.rmap, wgrid=self.wgrid,
            src=np.zeros((n, 2), dtype=np.int64), moved=np.zeros(n, dtype=np.int64),
            rwin=np.zeros(n, dtype=np.int64), tgt=np.zeros((n, 2), dtype=np.int64),
            clash=np.zeros(n, dtype=np.bool_), taken=np.zeros(n, dtype=np.int64),
            choice=np.zeros(n, dtype=np.int64), lists=self.lists,
            bitmap=self.bitmap, free=np.zeros(8, dtype=np.int64), scalars=self.scalars)
        self._none2 = np.zeros((1, 1), dtype=np.bool_)
        self._none_goal = np.zeros((1, 1), dtype=np.int8)
        self._no_frames = np.zeros((1, n, 2), dtype=np.int32)

    @property
    def steps(self) -> int:
        """Steps run so far by this engine."""
        return int(self.scalars["step"][0])

    @property
    def leader(self) -> int:
        """The leader of the next step (the robot of highest power now)."""
        return int(self.scalars["leader"][0])

    def advance(self, rng: np.random.Generator, max_steps: int, *, trail: np.ndarray, leaders: np.ndarray,
                goal_status: np.ndarray | None = None, visited: np.ndarray | None = None,
                frames: np.ndarray | None = None, frame_every: int = 0) -> tuple[int, int, int]:
        """Run up to ``max_steps`` steps; returns ``(steps, status, frames written)``.

        ``trail`` ``(>= max_steps, 2)`` and ``leaders`` receive the leader after
        each step; ``goal_status`` int8 ``(H, W)`` (1 goal, 0 not, -1 unknown) stops
        the run; ``visited`` bool ``(H, W)`` is marked with every cell entered;
        ``frames`` int32 ``(F, n, 2)`` receives the positions every
        ``frame_every``-th step.
        """
        sc = self.scalars[0]
        sc["check_goal"] = goal_status is not None
        sc["track"] = visited is not None
        sc["frame_every"] = frame_every if frames is not None else 0
        sc["frames"] = 0
        link = RngLink(rng)
        rs = link.load() if link.pcg else None
        goal = self._none_goal if goal_status is None else goal_status
        seen = self._none2 if visited is None else visited
        fbuf = self._no_frames if frames is None else frames
        nt = 1 if not link.pcg else (swarm_threads(len(self.pos)) if self.threads is None else int(self.threads))
        per_step = 1 + 4 * len(self.pos)  # draws: u, then r1 (n, 2) and r2 (n, 2)
        done, status = 0, RAN
        while done < max_steps and status == RAN:
            # both kernels leave the same state after every step, so a call may
            # switch between them at a step boundary: threads when they pay here
            use, block = self._plan_threads(nt, max_steps - done)
            if not link.pcg:  # any other generator: its next draws, drawn here (the same stream)
                block = min(block, max(1, self.DRAWS // per_step))
                before = rng.bit_generator.state
                rs = rng.random(block * per_step)
            log = StepLog(goal, seen, trail[done:], leaders[done:], fbuf)
            t = time.perf_counter()
            steps, status = self._run(use, rs, log, block)
            self._timed(use, steps, time.perf_counter() - t)
            if not link.pcg and steps < block:  # leave the generator after the draws used
                rng.bit_generator.state = before
                rng.random(steps * per_step)
            done += steps
        if link.pcg:
            link.store(rs)
        return int(done), int(status), int(sc["frames"])

    #: Draws a call takes at most from a generator other than PCG64 (drawn before the steps run).
    DRAWS = 1 << 20

    #: Steps each way when the threads are (re)measured, steps between measurements,
    #: and steps before the first (short runs trust the threads and never pay a probe).
    PROBE_STEPS, PROBE_EVERY, PROBE_FIRST = 16, 1024, 256
    #: One thread is taken instead only when the threads are this much slower (a busy
    #: machine makes them several times slower; short probes are noisy).
    PROBE_MARGIN = 1.3

    def _plan_threads(self, nt: int, left: int) -> tuple[int, int]:
        """``(threads, steps)`` for the next block: with ``nt > 1`` the threads are
        compared with one thread now and then on a few steps each (a shared or busy
        machine can make the threads' barriers cost more than they save)."""
        if nt == 1 or self.threads is not None or left < 4 * self.PROBE_STEPS:
            return nt, left
        if self._probe is None:  # not measured yet: the threads, up to the first measurement
            if self._since_probe < self.PROBE_FIRST:
                return nt, min(left, self.PROBE_FIRST - self._since_probe)
            self._since_probe = self.PROBE_EVERY
        if self._since_probe >= self.PROBE_EVERY:
            self._probe = {}
            self._since_probe = 0
        for mode in (nt, 1):
            if mode not in self._probe:
                return mode, self.PROBE_STEPS
        best = 1 if self._probe[nt] > self.PROBE_MARGIN * self._probe[1] else nt
        return best, min(left, self.PROBE_EVERY - self._since_probe)

    def _timed(self, use: int, steps: int, seconds: float) -> None:
        self._since_probe += steps
        if steps and self._probe is not None and use not in self._probe:
            self._probe[use] = seconds / steps

    def _run(self, nt: int, rs, log: StepLog, max_steps: int) -> tuple[int, int]:
        """Up to ``max_steps`` steps on ``nt`` threads (one: the fused kernel); ``(steps, status)``."""
        n = len(self.pos)
        if self.lists.shape[0] < nt:  # per-thread scratch; the one-thread kernel takes row 0
            self.lists = np.zeros((nt, 3, n), dtype=np.int64)
            self.bitmap = np.zeros((nt, n // 64 + 1), dtype=np.uint64)
            self.arrays = self.arrays._replace(lists=self.lists, bitmap=self.bitmap)
        if nt == 1:
            return swarm_steps_serial(self.arrays, log, rs, max_steps)
        if len(self.cuts) != nt + 1:
            self.cuts = (np.arange(nt + 1, dtype=np.int64) * n) // nt
        team = new_team(self.cuts)
        helpers = [threading.Thread(target=swarm_steps, args=(t, nt, team, self.arrays, log, rs, max_steps),
                                    daemon=True, name=f"swarmpath-step-{t}")
                   for t in range(1, nt)]
        for t in helpers:
            t.start()
        try:
            return swarm_steps(0, nt, team, self.arrays, log, rs, max_steps)
        finally:
            for t in helpers:
                t.join()

    def state(self):
        """The current :class:`~swarmpath.swarm.SwarmState` (copies), as
        :func:`~swarmpath.swarm.table.table_step` returns it: ``leader`` is the leader of the last step."""
        return SwarmState(self.pos.copy(), self.vel.copy(), self.pbest.copy(), self.pbp.copy(),
                          int(self.scalars["used"][0]), self.step0 + self.steps)


#: Swarms of at least this many robots are stepped by more than one thread.
PARALLEL_ROBOTS = 4096


def swarm_threads(n: int) -> int:
    """Threads :class:`FastSwarm` steps ``n`` robots with: 1 below :data:`PARALLEL_ROBOTS`
    or inside :func:`one_thread_per_run`, else one per core (at most 2; the results
    are the same whatever the count). ``SWARMPATH_THREADS`` overrides the count
    (1 turns the threads off)."""
    return 1 if n < PARALLEL_ROBOTS and threads_override() is None else team_threads()


def fast_step(state, world, params, rng: np.random.Generator, occupancy: np.ndarray | None = None,
              threads: int | None = None):
    """One step with the compiled engine (``occupancy`` updated in place), bit for bit
    :func:`~swarmpath.swarm.table.table_step` with the step's :func:`~swarmpath.swarm.table.draws`."""
    own = occupancy is None or occupancy.dtype != np.int32 or not occupancy.flags.c_contiguous
    occ = None if occupancy is None else (np.ascontiguousarray(occupancy, dtype=np.int32) if own else occupancy)
    eng = FastSwarm(world, state, params, occ, threads)
    trail = np.zeros((1, 2), dtype=np.int64)
    leaders = np.zeros(1, dtype=np.int64)
    eng.advance(rng, 1, trail=trail, leaders=leaders)
    if occupancy is not None and own:
        occupancy[...] = eng.occupancy
    return eng.state()
