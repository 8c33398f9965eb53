"""The world a local planner moves in: the true map, the movers, and what robots sense.

Every local planner (D* Lite, the sensing swarm) runs its robots in a
:class:`LocalWorld`: it holds the true map (never shown to the planner), the
moving obstacles (:class:`~swarmpath.world.movers.Movers`) and the shared map
of what the robots sensed (:class:`~swarmpath.sensing.Belief` over the problem's
sensor). A problem with movers but no sensor is full knowledge of a changing
map: every cell is sensed at every step (:class:`FullSight`, which costs the
cells the movers cover, not a pass over the grid).

*A step*, ``t = 0, 1, ...``, in this order::

    changes = world.sense(positions)           # 1. sense: the movers where step t - 1 left them
    ...                                        # 2. the planner repairs / replans from changes
    bits = world.legal_bits_at(positions)      # 3. robots move: robot i takes a move m whose
    new = positions + MOVES[m]                 #    bit m is set in bits[i]
    world.move_movers(positions, new)          # 4. movers move around the robots' new cells;
                                               #    the records grow, t becomes t + 1

*The moves allowed* (:meth:`LocalWorld.legal_bits_at`): bit ``m`` is set when
``MOVES[m]`` is legal on the believed map (the target on the grid and believed
free; a diagonal also needs both orthogonal cells believed free) and the target
cell, and for a diagonal both orthogonal cells, were *sensed at this step* and
are *free of movers now*. A cell sensed now is believed as it truly is, so a
robot never enters a cell blocked on the true map, whatever it believes of
unsensed ones; and it never enters a cell a mover covers now (not even one the
mover is about to leave: the movers move after the robots). Staying is always
allowed. Other robots are not looked at (their rules are
:func:`swarmpath.swarm.motion.check_transition`'s). With ``R >= 1`` the four
orthogonal neighbours are always sensed (in range, nothing between), so a
robot can always take a straight move to a free cell; diagonal moves need
``R >= sqrt 2``.

*Walls and movers.* A robot tells a wall from a moving obstacle (it sees it
move): :attr:`LocalWorld.mover_seen` marks the cells a mover was seen on, and
:meth:`LocalWorld.known_walls` is the believed map without them. The shared map
itself keeps a mover's cells blocked until they are sensed again (a cell a
mover has left becomes free once it is sensed); on a map of known walls alone,
with unknown cells free, a goal that cannot be reached truly cannot be.
"""

from __future__ import annotations

import numpy as np

from ..cells import MOVES
from ..errors import InputError
from ..problem import Problem
from ..swarm.motion import check_transition, check_transition_with_movers
from ..world.movers import Movers
from .belief import Belief, Changes, read_only
from .sensors import SensorModel, robot_cells

_EMPTY = np.zeros(0, dtype=np.int64)
_DX, _DY = MOVES[1:, 0].astype(np.int64), MOVES[1:, 1].astype(np.int64)  # moves 1..8
_AFTER = np.array([2, 4, 6, 0])  # the orthogonal move after each diagonal (columns of moves 1..8)


class FullSight:
    """Every cell sensed at every step: the :class:`~swarmpath.sensing.Belief` of a problem without a sensor.

    The first :meth:`update` reports every blocked cell (true map and movers); later ones
    only the cells movers entered or left since (given as ``covered``, the cells they cover).
    """

    def __init__(self, shape: tuple[int, int]):
        h, w = self.shape = (int(shape[0]), int(shape[1]))
        self._blocked = np.zeros((h, w), dtype=bool)
        self._known_at = np.full((h, w), -1, dtype=np.int32)
        self._last = _EMPTY
        self.sensor = None
        self.step = -1

    def update(self, positions, true_blocked: np.ndarray, movers: np.ndarray | None = None, step: int | None = None,
               covered: np.ndarray = _EMPTY) -> Changes:
        """What changed since the last call (the cells ``covered`` by movers now, flat; ``movers`` their mask)."""
        step = self.step + 1 if step is None else int(step)
        flat = self._blocked.reshape(-1)
        if self.step < 0:
            now = np.asarray(true_blocked, dtype=bool) | (False if movers is None else movers)
            self._blocked[:] = now
            self._known_at[:] = step
            self._last = np.unique(covered)
            self.step = step
            return Changes(np.flatnonzero(now), _EMPTY, self.shape, step)
        cand = np.union1d(self._last, covered)
        now = true_blocked.reshape(-1)[cand] | (movers.reshape(-1)[cand] if movers is not None else False)
        changed = now != flat[cand]
        flat[cand] = now
        self._last = np.unique(covered)
        self.step = step
        return Changes(cand[changed & now], cand[changed & ~now], self.shape, step)

    @property
    def known(self) -> np.ndarray:
        return np.ones(self.shape, dtype=bool) if self.step >= 0 else np.zeros(self.shape, dtype=bool)

    @property
    def believed_blocked(self) -> np.ndarray:
        return read_only(self._blocked)

    @property
    def known_at(self) -> np.ndarray:
        return read_only(self._known_at)

    @property
    def known_fraction(self) -> float:
        return 1.0 if self.step >= 0 else 0.0


class LocalWorld:
    """The true map, the movers and the robots' shared map of a local run (see the module docstring).

    Parameters
    ----------
    problem : Problem
        Its grid (the true map), ``sensor`` (None: every cell sensed every step), ``movers``
        and ``mover_seed``; ``at_goal`` for the first arrival.
    starts : int (n, 2)
        The robots' cells ``(x, y)`` at step 0.
    validate : bool
        Check every step against every motion rule (:func:`~swarmpath.swarm.motion.check_transition`,
        :func:`~swarmpath.swarm.motion.check_transition_with_movers`, and that every move was
        allowed by :meth:`legal_bits_at`); what is broken is listed in :attr:`violations`.

    Raises
    ------
    InputError
        When a mover's track is not on free cells (``movers[i]``), or a mover covers a robot's
        start cell at step 0.
    """

    def __init__(self, problem: Problem, starts: np.ndarray, *, validate: bool = False):
        self.problem = problem
        self.truth = np.ascontiguousarray(problem.grid.blocked, dtype=bool)  # one array: the belief caches on it
        h, w = self.shape = self.truth.shape
        start = robot_cells(np.asarray(starts, dtype=np.int64).reshape(-1, 2)).copy()
        self.movers = Movers(problem.movers, self.truth, seed=problem.mover_seed) if problem.movers else None
        if self.movers is not None:
            taken = {tuple(c) for c in start.tolist()}
            for i, cells in enumerate(self.movers.footprints()):
                hit = [tuple(c) for c in cells.tolist() if tuple(c) in taken]
                if hit:
                    raise InputError(f"covers a robot's start cell {hit[0]} at step 0", field=f"movers[{i}]")
        sensor = problem.sensor
        if sensor is not None and not isinstance(sensor, SensorModel):
            raise InputError(f"must be a SensorModel, got {type(sensor).__name__}", field="sensing")
        self.sensor: SensorModel | None = sensor
        self.belief: Belief | FullSight = Belief((h, w), sensor) if sensor is not None else FullSight((h, w))
        self._sensed_at = np.full(h * w, -1, dtype=np.int64)
        self._mover_seen = np.zeros((h, w), dtype=bool)
        self._goal = problem.goal_mask()
        self.step = 0
        self.sensed_step = -1
        self.distance = np.zeros(len(start))
        self.first_arrival: tuple[int, int] | None = None  # (step, robot)
        self.first_distance: float | None = None
        self._track = [self.movers.cells] if self.movers is not None else []
        self.validate = validate
        self.violations: list[str] = []
        self._arrive(start)

    # 1. sense
    def sense(self, positions: np.ndarray, step: int | None = None) -> Changes:
        """Every robot senses from its cell (``positions`` int ``(n, 2)``) at ``step`` (default
        :attr:`step`); the shared map takes it. Returns the cells whose believed status changed."""
        step = self.step if step is None else int(step)
        mask = self.movers.mask if self.movers is not None else None
        if isinstance(self.belief, FullSight):
            covered = self.movers.covered_flat() if self.movers is not None else _EMPTY
            changes = self.belief.update(positions, self.truth, mask, step, covered=covered)
            self._mover_seen.reshape(-1)[covered] = True
        else:
            changes = self.belief.update(positions, self.truth, mask, step)
            sensed = self.belief.sensed_now
            self._sensed_at[sensed] = step
            if mask is not None:
                seen = sensed[mask.reshape(-1)[sensed]]
                self._mover_seen.reshape(-1)[seen] = True
        self.sensed_step = step
        return changes

    # 3. which moves robots may take
    def legal_bits_at(self, cells: np.ndarray) -> np.ndarray:
        """uint16 ``(n,)``: bit ``m`` set when ``MOVES[m]`` from each cell ``(n, 2)`` is allowed now (the
        module docstring's rule: legal on the believed map, every cell it touches sensed at this
        step and free of movers now; bit 0, staying, always)."""
        c = robot_cells(np.asarray(cells, dtype=np.int64).reshape(-1, 2))
        h, w = self.shape
        px = c[:, :1] + _DX  # (n, 8): the eight moves at once (one numpy call each, whatever n)
        py = c[:, 1:] + _DY
        inside = (px >= 0) & (px < w) & (py >= 0) & (py < h)
        flat = np.where(inside, py * w + px, 0)
        good = inside & ~self.belief.believed_blocked.reshape(-1)[flat]
        if not isinstance(self.belief, FullSight):
            good &= self._sensed_at[flat] == self.sensed_step
        if self.movers is not None:
            good &= ~self.movers.mask.reshape(-1)[flat]
        # a diagonal (MOVES is N, NE, E, ...: columns 1, 3, 5, 7) needs both orthogonal neighbours beside it
        good[:, 1::2] &= good[:, 0::2] & good[:, _AFTER]
        # column j is bit j + 1 (bit 0, staying, always set)
        return (np.packbits(good, axis=1, bitorder="little")[:, 0].astype(np.uint16) << 1) | np.uint16(1)

    # 4. movers move, records grow
    def move_movers(self, robots_before: np.ndarray, robots_after: np.ndarray) -> int:
        """End the step: the movers move once around the robots' new cells, the records grow
        (:attr:`distance`, :attr:`first_arrival`, :meth:`mover_track`) and :attr:`step` advances.
        Returns how many movers moved."""
        before = np.asarray(robots_before, dtype=np.int64).reshape(-1, 2)
        after = np.asarray(robots_after, dtype=np.int64).reshape(-1, 2)
        if self.validate:
            self._check_robots(before, after)
        moved = 0
        if self.movers is not None:
            cells_before = self.movers.footprints() if self.validate else None
            moved = self.movers.step(before, after)
            self._track.append(self.movers.cells)
            if self.validate:
                bad = check_transition_with_movers(self.truth, before, after, cells_before, self.movers.footprints())
                self.violations += [f"step {self.step}: {b}" for b in bad]
        d = np.abs(after - before)
        self.distance += np.where((d[:, 0] > 0) & (d[:, 1] > 0), np.sqrt(2.0), d.sum(axis=1))
        self.step += 1
        self._arrive(after)
        return moved

    def _check_robots(self, before: np.ndarray, after: np.ndarray) -> None:
        bad = check_transition(self.truth, before, after)
        d = after - before
        if np.abs(d).max(initial=0) <= 1:
            m = np.array([int(np.flatnonzero((MOVES == dd).all(axis=1))[0]) for dd in d.tolist()], dtype=np.int64)
            bits = self.legal_bits_at(before)
            for i in np.flatnonzero(((bits >> m) & 1) == 0).tolist():
                bad.append(f"robot {i} took move {tuple(d[i])} from {tuple(before[i])}, not allowed now "
                           "(an unsensed cell, a believed obstacle or a mover)")
        self.violations += [f"step {self.step}: {b}" for b in bad]

    def _arrive(self, cells: np.ndarray) -> None:
        if self.first_arrival is not None:
            return
        at = np.flatnonzero(self._goal[cells[:, 1], cells[:, 0]])
        if len(at):
            self.first_arrival = (self.step, int(at[0]))
            self.first_distance = float(self.distance[at[0]])

    # what the planner reads
    @property
    def believed_blocked(self) -> np.ndarray:
        """bool ``(H, W)`` (read-only): the shared map; unknown cells free."""
        return self.belief.believed_blocked

    @property
    def known_at(self) -> np.ndarray:
        """int32 ``(H, W)`` (read-only): the step each cell became known, -1 never."""
        return self.belief.known_at

    @property
    def known_fraction(self) -> float:
        return float(self.belief.known_fraction)

    @property
    def mover_seen(self) -> np.ndarray:
        """bool ``(H, W)`` (read-only): cells a mover was seen on (never walls)."""
        return read_only(self._mover_seen)

    def known_walls(self) -> np.ndarray:
        """bool ``(H, W)``: the cells believed blocked that are not movers' (static, and truly blocked)."""
        return self.belief.believed_blocked & ~self._mover_seen

    def mover_track(self) -> np.ndarray | None:
        """int64 ``(T + 1, K, 2)``: every mover's anchor cell at steps 0..T; None without movers."""
        if self.movers is None:
            return None
        return np.stack(self._track).astype(np.int64)

    def summary(self) -> dict:
        """The ``result.json`` keys of local planning the world knows: ``sensing`` (R, cells, or None),
        ``sensor_model``, ``first_arrival_step`` (None: no robot arrived), ``distance_travelled``
        (``first``: of the robot that arrived first, at its arrival; ``total``: every robot's, cells)
        and ``known_fraction``."""
        return {
            "sensing": None if self.sensor is None else self.sensor.radius,
            "sensor_model": None if self.sensor is None else self.sensor.model,
            "first_arrival_step": None if self.first_arrival is None else self.first_arrival[0],
            "distance_travelled": {"first": self.first_distance, "total": float(self.distance.sum())},
            "known_fraction": self.known_fraction,
        }


__all__ = ["FullSight", "LocalWorld"]
