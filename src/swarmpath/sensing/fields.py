"""Power fields on the believed map, repaired as cells become known.

A swarm that senses (:mod:`swarmpath.sensing.belief`) plans on its believed
map: unknown cells are free. :class:`RepairableGeodesic` and
:class:`RepairableRing` hold the ``geodesic`` and ``ring`` fields of that map
and repair them from each step's :class:`~swarmpath.sensing.belief.Changes`;
after every complete repair they equal, bit for bit, a full build on the
believed map: :func:`swarmpath.search.geodesic.geodesic_distance` from the goal
cell over the believed blocked mask, and :func:`swarmpath.fields.geodesic_field`
/ :func:`swarmpath.fields.ring_field` of ``make_grid(believed_blocked, start,
goal, goal_cell=..., values=...)`` (the problem's zones and matrix values; the
vicinity layer lies around known obstacles). ``tests/test_repair.py`` checks it
after every repair.

*The repair* (:mod:`swarmpath.kernels.repair`) is Lifelong Planning A* without
a heuristic, on distances kept as exact counts of straight and diagonal moves:
a cell that becomes blocked or free changes the one-step look-ahead of its
neighbours only, and the inconsistent cells are taken in order of distance
from a bucket queue; a cell's distance is rewritten only when it changes.
Nothing known needs no search at all: the distance is then the octile
distance to the goal, written as counts in one pass. The ``ring`` field
ignores obstacles: a change rewrites only the cells within the vicinity depth.

*Scheduling.* A repair is due whenever a step changed what the swarm
believes: the owner calls ``apply(belief.update(...))`` once a step, after
sensing and before the robots decide (a step that changed nothing, with no
work queued, returns at once). The changes of one step are repaired together,
so the work is that of the cells whose distance changes, however many robots
sensed them. Two schedules:

* ``apply(changes)`` (*complete*): the whole field is exact on return;
* ``apply(changes, watch=positions)`` (*bounded*): the repair stops as soon as
  the watched cells (the robots') and every cell one legal move from them are
  exact, and leaves the rest queued (:attr:`RepairableGeodesic.pending`); the
  cells farther from the goal than the swarm are where a discovery changes the
  most values (a shortest-path tie family behind the robots), and nobody reads
  them. Every cell whose distance is below the queue's lowest key is exact too.
  A later repair resumes the queue as far as it needs; :meth:`~RepairableGeodesic.settle`
  (or a complete ``apply``) empties it, and the field is then a full rebuild's.

Changes must be applied in the order they were made (cells already in the
state a change asks for are skipped, so applying one twice is harmless).

*Personal bests stay comparable.* A robot's personal best is a cell; the
power it remembers was read from an older field. After a repair whoever uses
the field re-reads the power of every robot's personal-best cell
(:meth:`RepairableGeodesic.power_at`, ``n`` reads), so all powers compared are
of one and the same field. The ``version`` counter grows with every repair
that changed a value, and ``changed`` lists the flat cells whose distance or
power changed in the last one: a copy of the power (a compiled engine's) is
patched with ``copy.flat[changed] = field.power.flat[changed]``, and a
personal best need be re-read only when its cell is in ``changed``. Under the
bounded schedule, pass the personal-best cells in ``watch`` too, so that the
powers they are compared by are exact.

The arrays :attr:`~RepairableGeodesic.distance` and ``power`` are updated in
place (read-only views, C-contiguous), so the :class:`~swarmpath.fields.LeaderGuide`
of :attr:`RepairableGeodesic.guide` stays current and the leader's shortest
climb works unchanged (under the bounded schedule it reads only exact cells:
the leader is watched).
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
from scipy import ndimage

from ..stop import current_stop
from ..errors import InputError, PlannerNotFoundError
from ..fields.params import FieldParams, LeaderGuide
from ..kernels import fields as field_kernels
from ..kernels import repair as kr
from ..kernels.grids import padded
from ..kernels.rows import by_rows
from ..kernels.search import run_octile_search
from ..problem import Problem
from ..world.grid import MatrixValues
from .belief import Belief, Changes, read_only
from .sensors import robot_cells


@dataclass(frozen=True)
class RepairStats:
    """What one repair did.

    Attributes
    ----------
    changed : int
        Cells whose distance or power changed (the length of ``field.changed``).
    touched : int
        The repair's work: cells it took from the queue or looked at again (the ring
        field: the cells whose power changed).
    seconds : float
        Wall time of the repair, s.
    version : int
        The field's version after it.
    """

    changed: int
    touched: int
    seconds: float
    version: int


_EMPTY = np.zeros(0, dtype=np.int64)
_EMPTY.setflags(write=False)
_NO_CELLS = np.zeros((0, 2), dtype=np.int64)


def _zone(mask, shape: tuple[int, int], name: str, default_cell=None) -> np.ndarray:
    if mask is None:
        z = np.zeros(shape, dtype=bool)
        if default_cell is not None:
            z[default_cell[1], default_cell[0]] = True
        return z
    z = np.ascontiguousarray(mask, dtype=bool)
    if z.shape != shape:
        raise InputError(f"has shape {z.shape}, the map {shape}", field=name)
    return z.copy()


def _goal_cell(goal_cell, shape: tuple[int, int]) -> tuple[int, int]:
    h, w = shape
    x, y = int(goal_cell[0]), int(goal_cell[1])
    if not (0 <= x < w and 0 <= y < h):
        raise InputError(f"cell ({x}, {y}) is outside the {w} x {h} grid", field="goal")
    return x, y


def _blocked_mask(blocked, shape: tuple[int, int]) -> np.ndarray | None:
    if blocked is None:
        return None
    b = np.ascontiguousarray(blocked, dtype=bool)
    if b.shape != shape:
        raise InputError(f"has shape {b.shape}, the map {shape}", field="blocked")
    return b if b.any() else None


class _BelievedField:
    """What both repairable fields show of themselves: their power and the believed map it is of,
    both kept in ``_power`` and ``_blocked`` and updated in place by the repairs."""

    _power: np.ndarray
    _blocked: np.ndarray

    @property
    def power(self) -> np.ndarray:
        """float64 ``(H, W)`` (read-only, updated in place): the field's power over the believed map."""
        return read_only(self._power)

    @property
    def believed_blocked(self) -> np.ndarray:
        """bool ``(H, W)`` (read-only): the believed map the field is of."""
        return read_only(self._blocked)

    def power_at(self, cells: np.ndarray) -> np.ndarray:
        """float64 ``(n,)``: the power at cells ``(n, 2)`` ``(x, y)`` (re-reading personal bests)."""
        c = np.asarray(cells, dtype=np.int64).reshape(-1, 2)
        return self._power[c[:, 1], c[:, 0]]


class RepairableGeodesic(_BelievedField):
    """The ``geodesic`` field (goal distance and power) of a believed map, repaired in place.

    Parameters
    ----------
    shape : tuple of int
        ``(H, W)``, cells.
    goal_cell : tuple of int
        ``(x, y)``, the goal point the distance is measured from.
    goal_zone : bool (H, W), optional
        The goal zone (those cells take ``values.goal`` when free); default the goal cell alone.
    values : MatrixValues
        The obstacle and goal values.
    params : FieldParams
        ``source_power`` ``P0``; ``vicinity_cost`` must be 0 (a cost of the
        vicinity of known obstacles is not repaired).
    blocked : bool (H, W), optional
        The believed blocked mask to start from (one full search); default nothing known
        (the octile distance, no search).

    Examples
    --------
    >>> f = RepairableGeodesic((3, 5), (4, 1))
    >>> float(f.distance[1, 0])
    4.0
    >>> f.apply(Changes.from_cells((3, 5), blocked=[(2, 0), (2, 1)])).changed
    6
    >>> float(f.distance[1, 0])  # around the wall's end, through (2, 2)
    4.82842712474619
    """

    name = "geodesic"

    def __init__(self, shape: tuple[int, int], goal_cell: tuple[int, int], *, goal_zone: np.ndarray | None = None,
                 values: MatrixValues = MatrixValues(), params: FieldParams = FieldParams(),
                 blocked: np.ndarray | None = None):
        if params.vicinity_cost != 0:
            raise InputError(f"a repaired geodesic field takes vicinity_cost 0 only, got {params.vicinity_cost:g}",
                             field="vicinity_cost")
        h, w = self.shape = (int(shape[0]), int(shape[1]))
        self.goal_cell = _goal_cell(goal_cell, self.shape)
        self.params = params
        self.values = values
        self._arrays = kr.new_geodesic_arrays(self.shape, self.goal_cell,
                                              _zone(goal_zone, self.shape, "goal_zone", self.goal_cell),
                                              params.source_power, values.goal, values.obstacle)
        self._distance = self._arrays.distance.reshape(h, w)
        self._power = self._arrays.power.reshape(h, w)
        self._blocked = self._arrays.blocked.reshape(h, w)
        self.version = 0
        self.changed = _EMPTY
        self.guide = LeaderGuide(read_only(self._distance))
        current_stop().check()  # whole-map passes: a run's stop is checked between them
        self.rebuild(blocked)

    @classmethod
    def for_problem(cls, problem: Problem, params: FieldParams = FieldParams(),
                    belief: Belief | None = None) -> RepairableGeodesic:
        """The field of ``problem``'s goal, zones and matrix values over what ``belief`` knows
        (default nothing). The problem's true obstacles are not read."""
        g = problem.grid
        return cls(g.shape, g.goal_cell, goal_zone=g.goal, values=g.values, params=params,
                   blocked=None if belief is None else belief.believed_blocked)

    def rebuild(self, blocked: np.ndarray | None = None) -> None:
        """Rebuild from a believed blocked mask ``(H, W)`` (None or all False: the octile
        distance, no search; else one full search). Counts as a change (``version`` grows)."""
        a = self._arrays
        h, w = self.shape
        if a.scalars[0]["queued"]:
            a.heads[:] = -1
        a.scalars[0]["queued"] = 0
        a.scalars[0]["low"] = len(a.heads) - 1
        b = _blocked_mask(blocked, self.shape)
        if b is None:  # nothing known: the octile distance, no search
            free, dist, diag = np.ones(1, dtype=np.uint8), np.zeros(1), np.zeros(1, dtype=np.int32)
        else:
            free = padded(~b).reshape(-1)
            gx, gy = self.goal_cell
            if b[gy, gx]:
                dist, diag = np.zeros(free.shape), np.zeros(free.shape, dtype=np.int32)
            else:
                dist, diag, _ = run_octile_search(~b, (gy + 1) * (w + 2) + gx + 1)
        current_stop().check()
        by_rows(kr.init_rows, h, h * w, a, free, dist, diag)
        self.version += 1
        self.changed = np.arange(h * w, dtype=np.int64)
        self.changed.setflags(write=False)

    def apply(self, changes: Changes, watch: np.ndarray | None = None) -> RepairStats:
        """Repair the field after one step's changes of the believed map (see the module docstring).

        Parameters
        ----------
        changes : Changes
            The step's changes (:meth:`swarmpath.sensing.Belief.update`).
        watch : int (n, 2), optional
            Cells ``(x, y)`` (the robots') whose distance, and their neighbours', must be
            exact: the repair stops there, the rest stays :attr:`pending`. Default: the
            whole field exact.
        """
        t = time.perf_counter()
        a = self._arrays
        bounded = watch is not None
        if not changes and not a.scalars[0]["queued"]:
            self.changed = _EMPTY
            return RepairStats(0, 0, time.perf_counter() - t, self.version)
        if tuple(changes.shape) != self.shape:
            raise InputError(f"changes of a {changes.shape} map, the field's is {self.shape}", field="changes")
        cells = robot_cells(watch) if bounded else _NO_CELLS
        changed, work = kr.repair(a, changes.blocked, changes.freed, cells, bounded)
        if work < 0:
            i = -1 - work
            raise InputError(f"watched cell {i} at ({cells[i, 0]}, {cells[i, 1]}) is outside the grid", field="watch")
        if len(changed):
            self.version += 1
        changed.setflags(write=False)
        self.changed = changed
        return RepairStats(len(changed), int(work), time.perf_counter() - t, self.version)

    def settle(self) -> RepairStats:
        """Finish the work a bounded :meth:`apply` left :attr:`pending`: the whole field exact."""
        return self.apply(Changes(_EMPTY, _EMPTY, self.shape))

    @property
    def pending(self) -> int:
        """Cells still queued by bounded repairs (0: the whole field is exact)."""
        return int(self._arrays.scalars[0]["queued"])

    @property
    def distance(self) -> np.ndarray:
        """float64 ``(H, W)`` (read-only, updated in place): the goal distance over the believed
        map, cells; inf on blocked and cut-off cells."""
        return self.guide.distance


class RepairableRing(_BelievedField):
    """The paper's ``ring`` field over the believed map's obstacles, repaired in place.

    The ring power ignores obstacles; a known obstacle changes only its own
    cell and the vicinity layer around it (Chebyshev ``values.vicinity_depth``).
    Parameters as :class:`RepairableGeodesic`, plus ``start_zone`` (bool ``(H, W)``,
    optional: those cells keep ``values.start``). ``guide`` is None: the leader
    climbs the ring field by the paper's rule.
    """

    name = "ring"

    def __init__(self, shape: tuple[int, int], goal_cell: tuple[int, int], *, goal_zone: np.ndarray | None = None,
                 start_zone: np.ndarray | None = None, values: MatrixValues = MatrixValues(),
                 params: FieldParams = FieldParams(), blocked: np.ndarray | None = None):
        h, w = self.shape = (int(shape[0]), int(shape[1]))
        self.goal_cell = _goal_cell(goal_cell, self.shape)
        self.params = params
        self.values = values
        sc = np.zeros(1, dtype=kr.RING_SCALARS)
        sc[0]["w"], sc[0]["h"], sc[0]["depth"] = w, h, values.vicinity_depth
        sc[0]["obstacle"], sc[0]["vicinity"] = values.obstacle, values.vicinity
        sc[0]["start"], sc[0]["goal"] = values.start, values.goal
        # the ring power of every cell as a free cell: the fused kernel on an all-free matrix
        free_power = field_kernels.ring_field(np.zeros((h, w)), self.goal_cell, params.source_power,
                                              params.ring_spacing)
        self._power = np.empty((h, w), dtype=np.float64)
        self._blocked = np.zeros((h, w), dtype=bool)
        self._arrays = kr.RingArrays(
            self._blocked.reshape(-1), np.zeros(h * w, dtype=np.int32),
            _zone(start_zone, self.shape, "start_zone").reshape(-1),
            _zone(goal_zone, self.shape, "goal_zone", self.goal_cell).reshape(-1),
            free_power.reshape(-1), self._power.reshape(-1), np.zeros(h * w, dtype=np.int32), sc)
        self.version = 0
        self.changed = _EMPTY
        self.guide = None
        self.rebuild(blocked)

    @classmethod
    def for_problem(cls, problem: Problem, params: FieldParams = FieldParams(),
                    belief: Belief | None = None) -> RepairableRing:
        """The ring field of ``problem``'s goal, zones and values over what ``belief`` knows."""
        g = problem.grid
        return cls(g.shape, g.goal_cell, goal_zone=g.goal, start_zone=g.start, values=g.values, params=params,
                   blocked=None if belief is None else belief.believed_blocked)

    def rebuild(self, blocked: np.ndarray | None = None) -> None:
        """Rebuild from a believed blocked mask ``(H, W)`` (None: nothing known)."""
        a = self._arrays
        b = _blocked_mask(blocked, self.shape)
        if b is None:
            self._blocked[:] = False
            a.near[:] = 0
        else:
            self._blocked[:] = b
            d = self.values.vicinity_depth
            a.near[:] = ndimage.correlate(b.astype(np.int32), np.ones((2 * d + 1, 2 * d + 1), np.int32),
                                          mode="constant", cval=0).reshape(-1)
        h, w = self.shape
        self.changed = np.arange(h * w, dtype=np.int64)
        kr.ring_cells(a, self.changed)
        self.changed.setflags(write=False)
        self.version += 1

    def apply(self, changes: Changes) -> RepairStats:
        """Repair the field after one step's changes of the believed map."""
        t = time.perf_counter()
        if not changes:
            self.changed = _EMPTY
            return RepairStats(0, 0, time.perf_counter() - t, self.version)
        if tuple(changes.shape) != self.shape:
            raise InputError(f"changes of a {changes.shape} map, the field's is {self.shape}", field="changes")
        changed = kr.ring(self._arrays, changes.blocked, changes.freed)
        if len(changed):
            self.version += 1
        changed.setflags(write=False)
        self.changed = changed
        return RepairStats(len(changed), len(changed), time.perf_counter() - t, self.version)


RepairableField = RepairableGeodesic | RepairableRing
#: The fields that can be repaired, by name (as :data:`swarmpath.fields.FIELDS`).
REPAIRABLE: dict[str, type] = {"geodesic": RepairableGeodesic, "ring": RepairableRing}


def repairable_field(name: str, problem: Problem, params: FieldParams = FieldParams(),
                     belief: Belief | None = None) -> RepairableField:
    """The repairable field ``name`` of ``problem`` over what ``belief`` knows (default nothing)."""
    if name not in REPAIRABLE:
        raise PlannerNotFoundError(f"unknown field {name!r}; allowed: {', '.join(REPAIRABLE)}", field="field")
    return REPAIRABLE[name].for_problem(problem, params, belief)
