"""The ant colony's state as its kernels take it: named arrays, named scalars, named encodings.

The kernels of :mod:`.aco` (the ants' steps) and :mod:`.aco_tours` (tours and
pheromone) take a :class:`Colony`, a ``typing.NamedTuple`` of arrays (numba
types it as a record of its fields and caches the kernels that take it), and
write what a call records into an :class:`AntLog`. Its ``scalars`` field is a
one-record structured array of dtype :data:`SCALARS`, read and written by name.

The grid has 2 or 3 dimensions and the kernels do not ask which: a cell is a
**flat padded index** into the grid grown by a border of blocked cells (in 2D
``(y + 1) (W + 2) + x + 1``, in 3D ``((z + 1) (Y + 2) + y + 1) (X + 2) + x + 1``,
as :func:`swarmpath.search.geodesic.padded_index` gives it), and a move is one
addition from the colony's move table (``off``, from :func:`swarmpath.cells.move_table`:
the 8 moves of a 2D grid, the 26 of a voxel world, in that table's order). Only
the tidying of a tour (:func:`.aco_tours.tidy_path`) reads coordinates: the 2D
and the 3D string pulling differ. Per-cell arrays are ``(P,)``, ``P`` the padded
grid's cells.

Encodings (each is read and written only through the names given here):

* ``occ`` int32 ``(P,)``: the ant on the cell, or :data:`EMPTY`;
* ``mark[i]`` int32 ``(P,)``: the walk stamp ``trip[i]`` on the cells of ant
  ``i``'s current walk (its tabu list; stamps start at 1, so 0 is never tabu);
* ``stack[i, :depth[i]]`` int32: ant ``i``'s walk without the steps taken
  back, flat cells, from where the walk began;
* ``heading[i]``: :data:`TO_GOAL` or :data:`TO_START`; ``counted[i]``: the walk
  began at an end (the start cell or a goal cell), so it is a tour;
* ``moved[i] == step``: ant ``i`` moved in this step, from ``src[i]``;
* ``want[i]``: the flat cell ant ``i`` waits to enter, or :data:`EMPTY`;
* ``events[:k]`` rows ``(ant, event)``: what a step's moves led to,
  :data:`ARRIVED`, :data:`GAVE_UP`, :data:`EXHAUSTED`;
* ``tally``: counts of what the ants did, indexed by ``T_*``;
* paths ``best``/``ibest``/``part`` ``(P,)`` int64 flat cells from the start,
  their cells and lengths in the scalars (``best_n``, ``best_len``...);
* ``hdist[TO_GOAL]``, ``hdist[TO_START]`` float64 ``(P,)``: the octile distance of
  each cell to the goal cell and to the start cell (no search: the heuristic);
* ``seen`` int64 ``(P,)``: scratch of :func:`.aco_tours.cut_loops`, entries
  below the scalars' ``seen_token``;
* the run's status (scalars ``status``): :data:`RUNNING`, then why it ended,
  :data:`DONE_ITERS`, :data:`DONE_STEPS`, :data:`DONE_CAP`.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit

from ..cells import SQRT2, SQRT3, move_table
from .grids import box_offsets

#: ``occ``: no ant on the cell.
EMPTY = -1
#: ``heading``: towards the goal cells; towards the start cell.
TO_GOAL, TO_START = 0, 1
#: The pheromone rules (``variant`` of the scalars).
AS, ELITIST, MMAS = 0, 1, 2
#: What an ant's move leads to (``events`` rows): nothing; it reached its target; it gave its walk
#: up; its walk is exhausted.
NO_EVENT, ARRIVED, GAVE_UP, EXHAUSTED = 0, 1, 2, 3
#: ``tally`` entries: moves onto a cell not tabu, steps back at a dead end, steps back to give
#: way, squeezes onto a tabu cell, waits, walks given up, walks exhausted.
T_FORWARD, T_BACK, T_GIVE_WAY, T_SQUEEZE, T_WAIT, T_GAVE_UP, T_EXHAUSTED = range(7)
#: Status: still running; the iteration budget is spent; the step limit; the step cap.
RUNNING, DONE_ITERS, DONE_STEPS, DONE_CAP = 0, 1, 2, 3
#: Passes of string pulling over a tour (each pass pulls the whole path; it stops when one changes nothing).
TIDY_PASSES = 8
#: MAX-MIN AS: the mean number of choices of a decision (``avg`` of Stützle and Hoos 2000, eq. 11):
#: of the 8 neighbours about half lie ahead of an ant.
AVG_CHOICES = 4.0

SCALARS = np.dtype([
    ("start", np.int64), ("goal", np.int64),  # the start cell and the goal cell, flat
    ("dims", np.int64),  # 2 or 3
    ("stride_y", np.int64), ("stride_z", np.int64),  # the flat strides of y and z (z: the whole grid in 2D)
    ("step", np.int64),  # steps run
    ("evals", np.int64),  # tours ended, reaching the target or not
    ("found", np.int64),  # tours that reached their target
    ("iters", np.int64),  # iterations ended
    ("iter_budget", np.int64),  # iterations to run
    ("per_iter", np.int64),  # tours an iteration
    ("step_limit", np.int64),  # stop after this many steps (0: none)
    ("step_cap", np.int64),  # and after this many in any case
    ("walk_limit", np.int64),  # steps a walk may take before it is given up
    ("status", np.int64),  # RUNNING or DONE_*
    ("leader", np.int64),  # the ant nearest the goal after the last step
    ("variant", np.int64),  # AS, ELITIST or MMAS
    ("best_every", np.int64),  # MMAS: the best-so-far tour deposits every k-th iteration (0: never)
    ("patience", np.int64),  # waits in a row before an ant may give way
    ("window", np.int64),  # string pulling window, cells (0: tours are not tidied)
    ("best_window", np.int64),  # the same for a new best tour
    ("seeded", np.bool_),  # the pheromone was set from a first tour
    ("trail_start", np.bool_),  # MMAS: the first update lays the best tour at tau_max, the rest at tau_min
    ("log_frames", np.bool_),  # this call writes every step's positions to the log
    ("best_n", np.int64), ("ibest_n", np.int64), ("part_n", np.int64),  # cells of best, ibest, part
    ("alpha", np.float64), ("beta", np.float64), ("rho", np.float64), ("q", np.float64),
    ("q0", np.float64), ("elite", np.float64), ("p_best", np.float64), ("yield_p", np.float64),
    ("tau_max", np.float64), ("tau_min", np.float64),
    ("best_len", np.float64), ("ibest_len", np.float64),  # lengths of best, ibest, cells
    ("part_dist", np.float64),  # octile distance of part's end to the goal, cells
    ("seen_token", np.int64),  # cut_loops: above every entry of ``seen``
], align=True)


class Colony(NamedTuple):
    """Every array of a colony and its world (``n`` ants, ``P`` padded cells, ``M`` moves
    with staying); cells are flat padded indices."""

    legal: np.ndarray  #: uint32 (P,): legal move bits (bit m: move m of the table; 0 on the border)
    goal: np.ndarray  #: uint8 (P,): 1 on the goal cells
    free: np.ndarray  #: uint8 (P,): the free cells (0 on the border)
    off: np.ndarray  #: int64 (M,): the flat offset of each move (off[0] = 0: staying)
    cost: np.ndarray  #: float64 (M,): the length of each move (0, 1, sqrt 2, sqrt 3)
    box: np.ndarray  #: int64 (M, 2**dims - 1): offsets of the cells of a move's box, those besides its two ends first
    nbox: np.ndarray  #: int64 (M,): how many of them (0 for a straight move)
    cheb: np.ndarray  #: int64 (M, M): the Chebyshev distance between the cells two moves lead to
    hdist: np.ndarray  #: float64 (2, P): octile distance to the goal cell (row TO_GOAL) and the start
    scr: tuple  #: flat_path_moves.FlatScratch over the volume (3D tidying; a one-voxel stand-in in 2D)
    tau: np.ndarray  #: float64 (P,): pheromone
    taua: np.ndarray  #: float64 (P,): tau ** alpha
    dtau: np.ndarray  #: float64 (P,): the deposits of the running iteration (AS, elitist)
    occ: np.ndarray  #: int32 (P,): the ant on the cell or EMPTY
    mark: np.ndarray  #: int32 (n, P): walk stamps (the tabu lists)
    stack: np.ndarray  #: int32 (n, P): the walks, flat cells
    depth: np.ndarray  #: int64 (n,): cells of each walk
    pos: np.ndarray  #: int64 (n,): the ants' cells
    src: np.ndarray  #: int64 (n,): the cell an ant moved from (this step if moved == step)
    moved: np.ndarray  #: int64 (n,): the step of an ant's last move
    heading: np.ndarray  #: int64 (n,): TO_GOAL or TO_START
    counted: np.ndarray  #: bool (n,): the walk is a tour
    trip: np.ndarray  #: int32 (n,): the walk stamp of each ant
    tsteps: np.ndarray  #: int64 (n,): steps of the current walk
    waited: np.ndarray  #: int64 (n,): waits in a row
    want: np.ndarray  #: int64 (n,): the flat cell an ant waits to enter, or EMPTY
    best: np.ndarray  #: int64 (P,): the best tour, start to goal
    ibest: np.ndarray  #: int64 (P,): the best tour of the running iteration
    part: np.ndarray  #: int64 (P,): the walk from the start that came nearest the goal
    visits: np.ndarray  #: int64 (P,): entries of ants into each cell
    seen: np.ndarray  #: int64 (P,), zeros: scratch of cut_loops
    history: np.ndarray  #: float64 (iterations,): best length after each iteration (NaN: none yet)
    cand: np.ndarray  #: int64 (M,): scratch: candidate moves
    weight: np.ndarray  #: float64 (M,): scratch: their weights
    busy: np.ndarray  #: bool (M,): scratch: held by an ant, or crossing one
    events: np.ndarray  #: int64 (n, 2): scratch: the events of a step (ant, event)
    tally: np.ndarray  #: int64 (7,): what the ants did (T_FORWARD ...)
    scalars: np.ndarray  #: SCALARS (1,)


class AntLog(NamedTuple):
    """What one call records, a row per step of the call."""

    trail: np.ndarray  #: int64 (B, dims): the leader's cell (x, y[, z]) after each step
    leaders: np.ndarray  #: int64 (B,): the leader after each step
    frames: np.ndarray  #: int32 (B, n, dims) or (1, n, dims) when not logged: every ant's cell


# --- the move table ------------------------------------------------------------------------------

def move_tables(dims: int, strides) -> tuple[np.ndarray, ...]:
    """``(off, cost, box, nbox, cheb)`` of a grid of ``dims`` dimensions whose flat index has
    ``strides`` per axis ``(x, y[, z])`` (see :class:`Colony`)."""
    moves, cost = move_table(dims)
    strides = np.asarray(strides, dtype=np.int64)
    off = moves @ strides
    box, box_len = box_offsets(moves, strides)  # the corners of each move's box but the start, the target last
    nbox = np.maximum(box_len - 1, 0)  # without the target
    cheb = np.abs(moves[:, None, :] - moves[None, :, :]).max(axis=2)
    return off, np.ascontiguousarray(cost), box, nbox, cheb


def octile_to(coords: np.ndarray, target) -> np.ndarray:
    """float64: the octile distance from each of ``coords`` ``(k, dims)`` to ``target`` (see
    :func:`octile_gaps`)."""
    d = np.abs(np.asarray(coords, dtype=np.int64) - np.asarray(target, dtype=np.int64))
    return octile_gaps(*d.T)


def octile_gaps(*gaps: np.ndarray) -> np.ndarray:
    """float64: the octile distance of the axis gaps ``gaps`` (2 or 3 int arrays that broadcast),
    the length of a shortest path without obstacles: ``hi - lo + sqrt 2 lo`` in 2D,
    ``sqrt 3 lo + sqrt 2 (mid - lo) + hi - mid`` in 3D."""
    if len(gaps) == 2:
        lo = np.minimum(*gaps)
        return (np.maximum(*gaps) - lo) + SQRT2 * lo
    a, b, c = gaps
    lo = np.minimum(np.minimum(a, b), c)
    hi = np.maximum(np.maximum(a, b), c)
    mid = a + b + c - lo - hi
    return SQRT3 * lo + SQRT2 * (mid - lo) + (hi - mid)


# --- small pieces ---------------------------------------------------------------------------------

@njit(cache=True, nogil=True)
def cell_xyz(sy, sz, f):
    """The coordinates ``(x, y, z)`` of flat padded cell ``f`` for the strides ``sy`` and ``sz`` of
    ``y`` and ``z`` (in 2D ``sz`` is the whole padded grid and ``z`` comes out -1)."""
    z = f // sz
    r = f - z * sz
    y = r // sy
    return r - y * sy - 1, y - 1, z - 1


@njit(cache=True, nogil=True)
def path_length(sy, sz, path, k):
    """Length of the first ``k`` cells of ``path`` (flat, unit moves; strides ``sy``, ``sz``), cells."""
    acc = 0.0
    for t in range(1, k):
        ax, ay, az = cell_xyz(sy, sz, path[t - 1])
        bx, by, bz = cell_xyz(sy, sz, path[t])
        d = (ax != bx) + (ay != by) + (az != bz)
        acc += SQRT2 if d == 2 else (SQRT3 if d == 3 else float(d))
    return acc
