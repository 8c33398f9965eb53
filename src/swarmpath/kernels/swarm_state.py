"""The swarm step's state as its kernels take it: named arrays, named scalars, named encodings.

The kernels of :mod:`.swarm_step` take three structures, each a
``typing.NamedTuple`` of arrays defined here (numba types a named tuple of
arrays as a record of its fields, so the kernels read ``s.pos`` at no cost, and
caches the kernels that take it, the class being importable):

* :class:`SwarmArrays`: the world, the robots, the cell bookkeeping of the
  conflict rounds and the kernels' scratch, built once by
  :class:`swarmpath.swarm.fast.FastSwarm`; its ``scalars`` field is a
  one-record structured array of dtype :data:`SCALARS` (goal cell, leader,
  stamps, PSO coefficients, the flags of a call), read and written by name;
* :class:`StepLog`: what one call records (the leader trail, frames, visited
  cells) and the goal status it stops on;
* :class:`Team`: what the threads of :func:`.swarm_step.swarm_steps` share: a
  spin barrier, thread 0's broadcast (dtype :data:`TEAM_SHARED`), the threads'
  counts (dtype :data:`THREAD_COUNTS`) and the cuts of round 1.

Every array is the caller's and stays alive for the whole call (the
kernels compile without reference counting, see :mod:`.swarm_step`).

Encodings (each is read and written only through the name given here):

* occupancy ``occ`` int32 ``(H, W)``: the robot index on the cell, or
  :data:`EMPTY`; while a round's claims are being made, a claimed cell holds
  :func:`claim_code` of the claimer, ``i - n - 2`` (between ``-n - 2`` and
  ``-3``): below :data:`EMPTY`, so that the least value on a cell is the
  lowest claimer (an atomic minimum when threads claim together), and never
  a robot index. Every claim is settled (replaced by the winner's index, or
  :data:`EMPTY` again) before the round ends.
* robot map ``rmap`` uint8 ``(H + 2, W + 2)``: 1 where a robot is, padded by
  :data:`RMAP_PAD` cell on every side, so the 3 x 3 block around cell ``(x, y)``
  is ``rmap[y:y + 3, x:x + 3]`` without a bounds test.
* wait grid ``wgrid`` int32 ``(H, W)``: under a robot that stays although
  some moves looked better than staying, :func:`wait_entry` ``= key | better
  >> 1``: ``key`` (:func:`wait_key`) is the step stamp modulo 2**23 shifted
  above the low byte, the low byte the better moves (bit ``m - 1``: move
  ``MOVES[m]``). An entry counts only in the step of its key
  (:func:`waits_for`); a robot clears its entry when it leaves the cell.
* step stamps: ``stamp`` grows by one a step; ``moved[i] == stamp``: robot
  ``i`` moved this step, from ``src[i]``.
* round stamps: ``rstamp`` grows by one a conflict round, across steps and
  calls (both kernels use the same stamps, so a call may switch kernels at a
  step boundary); ``rwin[i] == rstamp``: robot ``i`` claims ``tgt[i]`` in this
  round (the one-thread kernel: and won it); ``taken[i] == rstamp``: robot
  ``i`` is listed to decide in round ``rstamp``.
* a claim's outcome: :data:`LOST`, :data:`WON`, :data:`CROSSED` (0, 1, 2, so
  that it is computed without a branch as ``won * (1 + crosses)``).
* a call's status: :data:`RAN`, :data:`GOAL`, :data:`ASK_GOAL`,
  :data:`FRAMES_FULL`; ``goal_status`` cells: :data:`GOAL_CELL`,
  :data:`NOT_GOAL`, :data:`UNKNOWN_CELL`.
* ``legal[y, x]`` (uint16): bit ``m`` set when move ``MOVES[m]`` is legal from
  the cell (:func:`swarmpath.kernels.grids.legal_bits`); a decision's
  ``better`` moves use the same bits.
* the rows :data:`L_NEXT`, :data:`L_WON`, :data:`L_NOW` of each thread's robot
  lists ``lists[t]``.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit

from ..cells import MOVE_COST, MOVES

#: ``DX[m], DY[m]``: the offset of move ``MOVES[m]`` (0: stay, then clockwise from north).
DX = np.ascontiguousarray(MOVES[:, 0])
DY = np.ascontiguousarray(MOVES[:, 1])
#: ``OPP[m]``: the move back from ``MOVES[m]`` (N <-> S, NE <-> SW, ...).
OPP = np.array([0, 5, 6, 7, 8, 1, 2, 3, 4], dtype=np.int64)
#: ``COST[m]``: the length of move ``MOVES[m]``, cells (:data:`swarmpath.cells.MOVE_COST`).
COST = np.ascontiguousarray(MOVE_COST)

# --- encodings ------------------------------------------------------------------------

#: ``occ``: no robot on the cell (claims are below it, robot indices above).
EMPTY = -1
#: ``rmap``: cells of padding on every side (``rmap[y + RMAP_PAD, x + RMAP_PAD]`` is cell ``(x, y)``).
RMAP_PAD = 1
#: Step stamps live in ``wgrid`` modulo 2**23, above the byte of better moves.
_WAIT_STAMP_MASK = 0x7FFFFF
_WAIT_MOVES = 0xFF

#: Outcome of a claim: lost the cell to a lower index; won it; won it but crosses a lower-index winner.
LOST, WON, CROSSED = 0, 1, 2
#: Status of a call: all steps run; the leader reached a goal cell; it is on a cell of unknown
#: goal status (the caller decides); the frame buffer is full.
RAN, GOAL, ASK_GOAL, FRAMES_FULL = 0, 1, 2, 3
#: ``goal_status`` of a cell: a goal cell, not one, not known yet (:data:`ASK_GOAL`).
GOAL_CELL, NOT_GOAL, UNKNOWN_CELL = 1, 0, -1
#: Rows of ``lists[t]`` (each ``(n,)`` robot indices of thread ``t``): the deciders of the next round
#: (a round's losers, then the robots it woke); the round's winners; the threads' claims of the round,
#: or the one-thread kernel's deciders of the round (it swaps this row with ``L_NEXT`` each round).
L_NEXT, L_WON, L_NOW = range(3)


@njit(cache=True, nogil=True, inline="always")
def claim_code(i, n):
    """The ``occ`` value of a claim of robot ``i`` (of ``n``): ``i - n - 2`` (int64, at most -3)."""
    return i - n - 2


@njit(cache=True, nogil=True, inline="always")
def wait_key(stamp):
    """The ``wgrid`` key of step ``stamp``: ``(stamp mod 2**23) << 8`` (int32)."""
    return np.int32((stamp & _WAIT_STAMP_MASK) << 8)


@njit(cache=True, nogil=True, inline="always")
def wait_entry(key, better):
    """The ``wgrid`` entry of a robot that stays in the step of ``key`` although the moves of
    ``better`` (bits 1..8: ``MOVES[1..8]``) were better than staying: ``key | better >> 1``."""
    return key | np.int32(better >> 1)


@njit(cache=True, nogil=True, inline="always")
def waits_for(entry, key, m):
    """Whether ``entry`` (of ``wgrid``) says: waiting in the step of ``key``, move ``MOVES[m]`` better."""
    return (entry & ~_WAIT_MOVES) == key and (entry >> (m - 1)) & 1 != 0


# --- the structures ------------------------------------------------------------------------

#: The scalar state of a swarm (``SwarmArrays.scalars``, one record): what persists between calls,
#: then what one call sets (``check_goal`` .. ``frames``).
SCALARS = np.dtype([
    ("gx", np.int64), ("gy", np.int64),  # the goal cell (x, y)
    ("leader", np.int64),  # the leader of the next step (robot index)
    ("used", np.int64),  # the leader of the last step (SwarmState.leader)
    ("step", np.int64),  # steps run by this engine
    ("stamp", np.int64),  # the step stamp of the last step
    ("round_stamp", np.int64),  # the round stamp of the last round
    ("rounds", np.int64),  # conflict rounds a step at most (SwarmParams.rounds)
    ("guided", np.bool_),  # the leader takes the guide's shortest climb (gdist, gextra)
    ("check_goal", np.bool_),  # this call stops on StepLog.goal_status
    ("track", np.bool_),  # this call marks the cells entered in StepLog.visited
    ("frame_every", np.int64),  # this call records the positions every k-th step (0: never)
    ("frames", np.int64),  # frames this call wrote
    ("inertia", np.float64), ("c1", np.float64), ("c2", np.float64),  # Eq. 5.4: w, c1, c2
    ("v_max", np.float64),  # speed limit, cells per step
], align=True)


class SwarmArrays(NamedTuple):
    """Every array of a swarm and its world, as the kernels take them (``n`` robots, ``(H, W)`` grid).

    Cells are ``(x, y)``, grids are indexed ``[y, x]``; ``(n, 2)`` arrays hold ``x, y`` columns.
    """

    power: np.ndarray  #: float64 (H, W): the power field
    legal: np.ndarray  #: uint16 (H, W): legal move bits (bit m: MOVES[m])
    gdist: np.ndarray  #: float64 (H, W), (1, 1) unguided: the guide's distance to the goal, cells
    gextra: np.ndarray  #: float64 (H, W), (1, 1) none: the guide's extra cost per cell
    pos: np.ndarray  #: int64 (n, 2): the robots' cells
    vel: np.ndarray  #: float64 (n, 2): velocities, cells per step
    pbest: np.ndarray  #: int64 (n, 2): personal best cells
    pbp: np.ndarray  #: float64 (n,): the power at the personal bests
    pnow: np.ndarray  #: float64 (n,): the power at the robots' cells
    occ: np.ndarray  #: int32 (H, W): robot index, EMPTY or claim_code
    rmap: np.ndarray  #: uint8 (H + 2, W + 2): 1 under a robot, padded by RMAP_PAD
    wgrid: np.ndarray  #: int32 (H, W): wait_entry of a waiting robot
    src: np.ndarray  #: int64 (n, 2): the cell a robot moved from (this step if moved == stamp)
    moved: np.ndarray  #: int64 (n,): step stamp of the robot's last move
    rwin: np.ndarray  #: int64 (n,): round stamp of the robot's last claim
    tgt: np.ndarray  #: int64 (n, 2): the cell of the robot's last claim
    clash: np.ndarray  #: bool (n,): the robot won its claim but crosses (it stays)
    taken: np.ndarray  #: int64 (n,): round stamp the robot was last listed to decide in
    choice: np.ndarray  #: int64 (n,): threads: the move of the robot's claim this round
    lists: np.ndarray  #: int64 (T, 3, n): per thread, rows L_NEXT, L_WON, L_NOW
    bitmap: np.ndarray  #: uint64 (T, n // 64 + 1): per thread, zeros: sorts robot lists (sync.in_order)
    free: np.ndarray  #: int64 (8,): the leader's free moves (scratch)
    scalars: np.ndarray  #: SCALARS (1,): the scalar state


class StepLog(NamedTuple):
    """What one call records, and the goal status it stops on."""

    goal_status: np.ndarray  #: int8 (H, W), (1, 1) when not checked: GOAL_CELL, NOT_GOAL or UNKNOWN_CELL
    visited: np.ndarray  #: bool (H, W), (1, 1) when not tracked: set on every cell entered
    trail: np.ndarray  #: int64 (>= steps, 2): the leader's cell after step s of the call
    leaders: np.ndarray  #: int64 (>= steps,): the leader after step s
    frames: np.ndarray  #: int32 (F, n, 2): positions every frame_every-th step


#: Thread 0's broadcast to the team (one record): the step's leader, its cell before and after its
#: move, the call's stop status, the generator state after the leader's draw (PCG64 hi, lo words).
TEAM_SHARED = np.dtype([("leader", np.int64), ("lx", np.int64), ("ly", np.int64), ("gbx", np.int64),
                        ("gby", np.int64), ("stop", np.int64), ("rng_hi", np.int64), ("rng_lo", np.int64)])
#: Per thread (one record each): its deciders of the next round, its best leader candidate, the
#: cycles its round 1 took (to rebalance the cuts).
THREAD_COUNTS = np.dtype([("act", np.int64), ("best", np.int64), ("time", np.int64)])


class Team(NamedTuple):
    """What the ``T`` threads of one :func:`.swarm_step.swarm_steps` call share."""

    bar: np.ndarray  #: int64 (16,), zeros: the spin barrier (:func:`.sync.barrier`)
    shared: np.ndarray  #: TEAM_SHARED (1,): written by thread 0
    counts: np.ndarray  #: THREAD_COUNTS (T,): written by each thread
    cuts: np.ndarray  #: int64 (T + 1,): thread t takes robots cuts[t]:cuts[t + 1] in round 1
    new_cuts: np.ndarray  #: int64 (T + 1,): thread 0's scratch for the next cuts


def new_team(cuts: np.ndarray) -> Team:
    """A fresh :class:`Team` for ``len(cuts) - 1`` threads (``cuts`` is kept, it persists between calls)."""
    nt = len(cuts) - 1
    return Team(np.zeros(16, dtype=np.int64), np.zeros(1, dtype=TEAM_SHARED), np.zeros(nt, dtype=THREAD_COUNTS),
                cuts, np.zeros(nt + 1, dtype=np.int64))
