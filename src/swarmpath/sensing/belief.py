"""The swarm's shared map of what any robot has sensed (local planning).

Every step each robot senses the cells its :class:`~.sensors.SensorModel`
gives it; the swarm pools them into one :class:`Belief`:

* ``known`` (H, W) bool: the cell was sensed at some step;
* ``believed_blocked`` (H, W) bool: the status it had when last sensed
  (blocked on the true map, or under a moving obstacle then); unknown cells
  count as free (the freespace assumption: the field built on this map is
  optimistic, and a planner on it complete on a static map);
* ``known_at`` (H, W) int32: the step the cell became known, -1 never;
* ``sensed_now``: the cells sensed at the last step.

:meth:`Belief.update` returns the step's :class:`Changes`: the cells now
believed blocked that were not, and those now believed free that were not
(a cell a mover has left becomes free again once it is sensed). A field
repairs itself from exactly these (:mod:`swarmpath.sensing.fields`); a new
cell sensed free changes nothing anyone believes and is not listed.

A step costs the cells sensed (a few hundred a robot, each tested once
however many robots see it), never a pass over the grid: the sensed cells
are marked in a small window around the robots (or stamped) instead of a
cleared mask.

*The true map is static*; what moves comes as ``movers``. Pass the same
``true_blocked`` array every step: a Belief then remembers, for the last
few thousand cells robots stood on (:data:`FOOTPRINT_SLOTS`), which cells of
the footprint were seen from there, and a robot on such a cell in a step
without movers reads that instead of casting its rays again (robots walk
where others stood: on a 30-robot walk most robots do). A new array, or
movers, and the rays are cast; after writing into the array in place, call
:meth:`Belief.forget_footprints`.

*In a voxel world* :class:`VoxelBelief` is the robots' map: unknown voxels are believed free (the
freespace assumption of D* Lite); a sensed voxel is believed as it truly is (the
world is static). The tables are built once per ``(R, model)`` in numpy; a step
reads them with array operations over the few thousand offsets.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..cells import MOVES3
from ..errors import InputError
from ..kernels.belief import BeliefArrays, observe
from ..kernels.sensing import new_footprint_cache
from .sensors import SensorModel, map_arrays, outside, robot_cells, sense3

_TICK_LIMIT = (1 << 31) - 2
#: Robot cells whose footprint a Belief remembers (a power of 2; a slot is 40 bytes at R = 8).
FOOTPRINT_SLOTS = 4096


@dataclass(frozen=True, eq=False)
class Changes:
    """The cells whose believed status changed at one step.

    Attributes
    ----------
    blocked : int64 (k,)
        Flat cells ``y * W + x`` believed blocked from this step (were believed free, or unknown).
    freed : int64 (j,)
        Flat cells believed free from this step (were believed blocked: a mover left).
    shape : tuple of int
        ``(H, W)`` of the map.
    step : int
        The step they were sensed at.
    """

    blocked: np.ndarray
    freed: np.ndarray
    shape: tuple[int, int]
    step: int = 0

    def __post_init__(self) -> None:
        for name in ("blocked", "freed"):
            a = np.ascontiguousarray(getattr(self, name), dtype=np.int64).reshape(-1)
            if a.size and (a.min() < 0 or a.max() >= self.shape[0] * self.shape[1]):
                raise InputError(f"flat cells must lie in 0..{self.shape[0] * self.shape[1] - 1}", field=name)
            a.setflags(write=False)
            object.__setattr__(self, name, a)

    @classmethod
    def from_cells(cls, shape: tuple[int, int], blocked=(), freed=(), step: int = 0) -> Changes:
        """Changes from cells ``(k, 2)`` ``(x, y)``: for tests and hand-made maps."""
        w = shape[1]

        def flat(cells):
            c = np.asarray(cells, dtype=np.int64).reshape(-1, 2)
            return c[:, 1] * w + c[:, 0]

        return cls(flat(blocked), flat(freed), tuple(shape), step)

    @property
    def blocked_cells(self) -> np.ndarray:
        """int64 ``(k, 2)``: :attr:`blocked` as cells ``(x, y)``."""
        return _cells(self.blocked, self.shape[1])

    def __bool__(self) -> bool:
        return bool(self.blocked.size or self.freed.size)

    def __len__(self) -> int:
        return int(self.blocked.size + self.freed.size)


def _cells(flat: np.ndarray, w: int) -> np.ndarray:
    return np.stack([flat % w, flat // w], axis=1)


class Belief:
    """The shared map of a swarm over an ``(H, W)`` grid; nothing known at first.

    Parameters
    ----------
    shape : tuple of int
        ``(H, W)``, cells.
    sensor : SensorModel
        What every robot senses.

    Examples
    --------
    >>> truth = np.zeros((5, 9), bool); truth[:, 4] = True   # a wall at x = 4
    >>> b = Belief(truth.shape, SensorModel(8, "los"))
    >>> ch = b.update(np.array([[1, 2]]), truth)
    >>> ch.blocked_cells[:, 0].tolist()    # the wall is seen ...
    [4, 4, 4, 4, 4]
    >>> bool(b.known[:, 5:].any())         # ... and nothing behind it
    False
    """

    def __init__(self, shape: tuple[int, int], sensor: SensorModel):
        h, w = int(shape[0]), int(shape[1])
        if h < 1 or w < 1:
            raise InputError(f"the map must have at least one cell, got shape {shape}", field="shape")
        self.shape = (h, w)
        self.sensor = sensor
        self._table = sensor.table(w)
        self._known = np.zeros((h, w), dtype=bool)
        self._blocked = np.zeros((h, w), dtype=bool)
        self._known_at = np.full((h, w), -1, dtype=np.int32)
        self._arrays = self._with_capacity(0)
        self._tick = 0
        self._no_movers = np.zeros(1, dtype=bool)
        self._truth: tuple[object, np.ndarray] | None = None
        self._cache = new_footprint_cache(FOOTPRINT_SLOTS, len(self._table.dx))
        self.step = -1

    def _with_capacity(self, n: int, old: BeliefArrays | None = None) -> BeliefArrays:
        h, w = self.shape
        stamp = np.zeros(h * w, dtype=np.int32) if old is None else old.stamp
        counts = np.zeros(2, dtype=np.int64) if old is None else old.counts
        state = np.zeros(h * w, dtype=np.uint8) if old is None else old.state
        return BeliefArrays(state, self._known.reshape(-1), self._blocked.reshape(-1), self._known_at.reshape(-1), stamp,
                            np.empty(max(n, 1) * len(self._table.dx), dtype=np.int64), counts)

    def _flat_truth(self, true_blocked: np.ndarray) -> tuple[np.ndarray, bool]:
        """The map's flat view, and whether it is the array the footprint cache was filled on."""
        if self._truth is not None and self._truth[0] is true_blocked:
            return self._truth[1], True
        tb, _, _ = map_arrays(true_blocked, None)
        if tb.shape != self.shape:
            raise InputError(f"has shape {tb.shape}, the belief {self.shape}", field="true_blocked")
        flat = tb.reshape(-1)
        self.forget_footprints()
        if tb is true_blocked:  # a view, kept; a converted copy is not (nor cached on)
            self._truth = (true_blocked, flat)
        return flat, tb is true_blocked

    def forget_footprints(self) -> None:
        """Forget what was seen from the cells stood on (after writing into the true map in place)."""
        self._cache.keys[:] = -1

    def update(self, positions: np.ndarray, true_blocked: np.ndarray, movers: np.ndarray | None = None,
               step: int | None = None) -> Changes:
        """Sense from the robots' cells and pool what they see into the map.

        Parameters
        ----------
        positions : int (n, 2)
            The robots' cells ``(x, y)``.
        true_blocked : bool (H, W)
            The true map (what the sensors measure; never read beyond the cells sensed).
        movers : bool (H, W), optional
            Cells occupied by moving obstacles now: blocked for this step, as
            obstacles seen and as occluders.
        step : int, optional
            The step (default: one more than the last, starting at 0), stamped
            into :attr:`known_at` for cells known from now on.

        Returns
        -------
        Changes
            The cells whose believed status changed.
        """
        tb, same_map = self._flat_truth(true_blocked)
        if movers is None:
            mv, has_mv = self._no_movers, False
        else:
            _, m, _ = map_arrays(true_blocked, movers)
            mv, has_mv = m.reshape(-1), True
        pos = robot_cells(positions)
        a = self._arrays
        if len(pos) * len(self._table.dx) > len(a.sensed):
            a = self._arrays = self._with_capacity(len(pos), a)
        if self._tick >= _TICK_LIMIT:  # once in two billion steps: stamps start again
            a.stamp[:] = 0
            self._tick = 0
        self._tick += 1
        step = self.step + 1 if step is None else int(step)
        h, w = self.shape
        blocked, freed = observe(a, self._table, tb, mv, has_mv, w, h, pos, self._tick, step, self._cache,
                                 same_map and not has_mv)
        if a.counts[1] < 0:
            raise outside(pos, int(-1 - a.counts[1]), self.shape)
        self.step = step
        return _changes(blocked, freed, self.shape, step)

    @property
    def known(self) -> np.ndarray:
        """bool ``(H, W)`` (read-only view): cells ever sensed."""
        return read_only(self._known)

    @property
    def believed_blocked(self) -> np.ndarray:
        """bool ``(H, W)`` (read-only view): the last sensed status, False while unknown."""
        return read_only(self._blocked)

    @property
    def known_at(self) -> np.ndarray:
        """int32 ``(H, W)`` (read-only view): the step each cell became known, -1 never."""
        return read_only(self._known_at)

    @property
    def sensed_now(self) -> np.ndarray:
        """int64 ``(k,)`` (read-only view): the flat cells ``y * W + x`` sensed at the last step, each once."""
        return read_only(self._arrays.sensed[: max(int(self._arrays.counts[1]), 0)])

    def sensed_now_mask(self) -> np.ndarray:
        """bool ``(H, W)``: :attr:`sensed_now` as a mask (a pass over the grid, for figures)."""
        mask = np.zeros(self.shape, dtype=bool)
        mask.reshape(-1)[self.sensed_now] = True
        return mask

    @property
    def known_count(self) -> int:
        """The number of known cells."""
        return int(self._arrays.counts[0])

    @property
    def known_fraction(self) -> float:
        """The fraction of the grid's cells known, 0..1."""
        return self.known_count / (self.shape[0] * self.shape[1])


def _changes(blocked: np.ndarray, freed: np.ndarray, shape: tuple[int, int], step: int) -> Changes:
    """A :class:`Changes` of arrays a kernel made (fresh, int64, in range): no checks, no copies."""
    out = object.__new__(Changes)
    for name, value in (("blocked", blocked), ("freed", freed), ("shape", shape), ("step", step)):
        object.__setattr__(out, name, value)
    blocked.setflags(write=False)
    freed.setflags(write=False)
    return out


def read_only(a: np.ndarray) -> np.ndarray:
    """A view of ``a`` that cannot be written through (the owner keeps updating ``a`` in place)."""
    v = a.view()
    v.flags.writeable = False
    return v


# --------------------------------------------------------------------------- voxel worlds


class VoxelBelief:
    """The map a robot believes in a voxel world, from what it sensed (see the module docstring).

    Parameters
    ----------
    blocked : bool (Z, Y, X)
        The true map (read only to sense).
    sensor : SensorModel or None
        None: every voxel is sensed at every step (full knowledge).
    """

    def __init__(self, blocked: np.ndarray, sensor: SensorModel | None):
        self._true = np.ascontiguousarray(blocked, dtype=bool)
        self.sensor = sensor
        self.shape = self._true.shape
        self.believed_blocked = np.zeros(self.shape, dtype=bool)
        self.known_at = np.full(self.shape, -1, dtype=np.int32)
        self._sensed_at = np.full(self.shape, -1, dtype=np.int64)
        self.step = -1

    def sense(self, cell, step: int, movers: np.ndarray | None = None) -> np.ndarray:
        """Sense from voxel ``cell`` ``(x, y, z)`` at ``step``; returns the flat voxels whose belief changed
        (newly believed blocked; with moving obstacles, also those believed free again).

        ``movers`` (bool ``(Z, Y, X)``, optional) are the voxels moving obstacles cover now: they hide
        what is behind them and are believed blocked while they are sensed covered."""
        self.step = int(step)
        flat_b = self.believed_blocked.reshape(-1)
        now = self._true if movers is None else self._true | movers
        if self.sensor is None:
            seen = np.arange(flat_b.size)
            self._sensed_at[:] = step
            self.known_at[self.known_at < 0] = step
        else:
            seen = sense3(self.sensor, cell, now)
            self._sensed_at.reshape(-1)[seen] = step
            ka = self.known_at.reshape(-1)
            ka[seen[ka[seen] < 0]] = step
        b = now.reshape(-1)[seen]
        changed = seen[b != flat_b[seen]]
        flat_b[changed] = ~flat_b[changed]
        return changed

    def legal_bits(self, cell) -> int:
        """Bit ``m`` set when move :data:`MOVES3` ``[m]`` from ``cell`` is allowed now: every voxel of its
        box (the target included) inside the volume, sensed at this step and free (of walls and of the
        moving obstacles sensed on it). Staying always is."""
        return int(self.legal_bits_at(np.asarray(cell, dtype=np.int64).reshape(1, 3))[0])

    def legal_bits_at(self, cells: np.ndarray) -> np.ndarray:
        """uint32 ``(n,)``: :meth:`legal_bits` of every voxel of ``cells`` ``(n, 3)`` at once."""
        c = np.asarray(cells, dtype=np.int64).reshape(-1, 3)
        v = c[:, None, None, :] + _BOXES[None]  # (n, 27, 7, 3): every voxel of every move's box
        inside = ((v >= 0) & (v < np.array(self.shape[::-1]))).all(axis=3)
        zs, ys, xs = self.shape
        x, y, z = np.clip(v[..., 0], 0, xs - 1), np.clip(v[..., 1], 0, ys - 1), np.clip(v[..., 2], 0, zs - 1)
        ok = (inside & ~self.believed_blocked[z, y, x] & (self._sensed_at[z, y, x] == self.step)).all(axis=2)
        ok[:, 0] = True
        return (ok.astype(np.uint32) << np.arange(len(MOVES3), dtype=np.uint32)).sum(axis=1, dtype=np.uint32)

    @property
    def sensed_now(self) -> np.ndarray:
        """bool ``(Z, Y, X)``: the voxels sensed at the last step sensed."""
        return self._sensed_at == self.step

    @property
    def known(self) -> np.ndarray:
        return self.known_at >= 0

    @property
    def known_fraction(self) -> float:
        return float(self.known.mean())


def _box_of(move) -> list[tuple[int, int, int]]:
    """The voxels of the box a move spans besides its start (the target included)."""
    dx, dy, dz = (int(v) for v in move)
    return [(ex, ey, ez) for ez in {0, dz} for ey in {0, dy} for ex in {0, dx} if (ex, ey, ez) != (0, 0, 0)]


def _box_table() -> np.ndarray:
    """int64 ``(27, 7, 3)``: the voxels of each move's box besides its start (:func:`_box_of`), the
    last repeated to seven (staying: the start itself)."""
    out = np.zeros((len(MOVES3), 7, 3), dtype=np.int64)
    for m, move in enumerate(MOVES3):
        box = _box_of(move) or [(0, 0, 0)]
        out[m] = box + [box[-1]] * (7 - len(box))
    return out


_BOXES = _box_table()
