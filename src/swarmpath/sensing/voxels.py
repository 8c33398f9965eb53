"""Sensing in a voxel world: which voxels a robot senses, and the map it believes.

A robot at voxel ``r`` senses every voxel ``v`` whose centre lies within Euclidean
distance ``R`` of ``r``'s (``|v - r|**2 <= R**2``, voxels; ``R >= 1``, so the six face
neighbours are always in range, all 26 from ``R >= sqrt 3``), under the two models of
:class:`~swarmpath.sensing.sensors.SensorModel`:

* ``disc`` (the ball in 3D): every voxel in range;
* ``los`` (line of sight): a voxel in range is sensed when no voxel other than the two
  ends whose closed cube meets the segment between the two centres is blocked (the
  supercover of the segment, its touching voxels included). A blocked voxel that stops a
  ray is itself sensed (a robot sees the wall, not what is behind it). The rule is
  symmetric, and for a neighbour the voxels it tests are the others of the move's box:
  a neighbour is hidden only when the move to it cuts a blocked corner or edge, which is
  not allowed anyway. It is stricter than the 2D rule at exact corner crossings (a ray
  touching one blocked voxel is stopped there; in 2D it needs both).

:class:`VoxelBelief` is the robots' map: unknown voxels are believed free (the
freespace assumption of D* Lite); a sensed voxel is believed as it truly is (the
world is static). The tables are built once per ``(R, model)`` in numpy; a step
reads them with array operations over the few thousand offsets.
"""

from __future__ import annotations

import math
from functools import lru_cache
from typing import NamedTuple

import numpy as np

from ..cells import MOVES3
from .sensors import SensorModel


class Footprint3(NamedTuple):
    """The voxels a sensor senses around a robot, as offsets ``(dx, dy, dz)`` from it.

    Attributes
    ----------
    offsets : int64 (K, 3)
        Every offset in range, nearest first (the robot's own voxel first).
    start : int64 (K + 1,)
        Offset ``k``'s occluders are ``occluders[start[k]:start[k + 1]]``.
    occluders : int64 (M, 3)
        Offsets of the voxels whose being blocked hides offset ``k`` (``los``; none for ``disc``).
    """

    offsets: np.ndarray
    start: np.ndarray
    occluders: np.ndarray


def ray_voxels(d) -> np.ndarray:
    """int64 ``(k, 3)``: the voxels besides ``(0, 0, 0)`` and ``d`` whose closed cube meets the
    segment between the two centres (the line-of-sight occluders of offset ``d``).

    >>> ray_voxels((2, 0, 0)).tolist()
    [[1, 0, 0]]
    >>> sorted(ray_voxels((1, 1, 0)).tolist())
    [[0, 1, 0], [1, 0, 0]]
    """
    d = np.asarray(d, dtype=np.int64)
    axes = [np.arange(min(0, v), max(0, v) + 1) for v in d]
    cand = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
    lo = np.zeros(len(cand))
    hi = np.ones(len(cand))
    keep = np.ones(len(cand), dtype=bool)
    for a in range(3):
        if d[a] == 0:
            keep &= cand[:, a] == 0
            continue
        t0 = (cand[:, a] - 0.5) / d[a]
        t1 = (cand[:, a] + 0.5) / d[a]
        lo = np.maximum(lo, np.minimum(t0, t1))
        hi = np.minimum(hi, np.maximum(t0, t1))
    keep &= lo <= hi + 1e-9  # closed cubes: a touch counts (the times are fractions of denominator <= 2|d|)
    ends = (cand == 0).all(axis=1) | (cand == d).all(axis=1)
    return cand[keep & ~ends]


@lru_cache(maxsize=16)
def sensor_table3(radius: float, model: str) -> Footprint3:
    """The :class:`Footprint3` of a sensor of ``radius`` (voxels) and ``model``; cached, read-only.

    >>> t = sensor_table3(1.0, "los")
    >>> len(t.offsets), t.offsets[0].tolist(), len(t.occluders)
    (7, [0, 0, 0], 0)
    """
    SensorModel(radius, model)  # validates
    r = math.floor(radius)
    rng = np.arange(-r, r + 1)
    o = np.stack(np.meshgrid(rng, rng, rng, indexing="ij"), axis=-1).reshape(-1, 3)[:, ::-1]
    d2 = (o * o).sum(axis=1)
    o = o[d2 <= radius * radius + 1e-9]
    d2 = (o * o).sum(axis=1)
    order = np.lexsort((o[:, 0], o[:, 1], o[:, 2], d2))
    o = np.ascontiguousarray(o[order], dtype=np.int64)
    start = [0]
    occ = []
    for d in o:
        if model == "los":
            occ.append(ray_voxels(d))
            start.append(start[-1] + len(occ[-1]))
        else:
            start.append(0)
    out = Footprint3(o, np.array(start, dtype=np.int64),
                     np.concatenate(occ).astype(np.int64) if occ else np.zeros((0, 3), np.int64))
    for a in out:
        a.setflags(write=False)
    return out


def sense3(sensor: SensorModel, cell, blocked: np.ndarray) -> np.ndarray:
    """Flat indices (``(z * Y + y) * X + x`` of the ``(Z, Y, X)`` volume) of the voxels a robot at
    ``cell`` ``(x, y, z)`` senses on the true map ``blocked``, nearest first."""
    t = sensor_table3(sensor.radius, sensor.model)
    zs, ys, xs = blocked.shape
    dims = np.array([xs, ys, zs])
    v = t.offsets + np.asarray(cell, dtype=np.int64)
    inside = ((v >= 0) & (v < dims)).all(axis=1)
    if sensor.model == "los" and len(t.occluders):
        k = len(t.offsets)
        owner = np.repeat(np.arange(k), np.diff(t.start))
        occ = t.occluders + np.asarray(cell, dtype=np.int64)
        ok = inside[owner]  # an occluder lies in the box of its ray: inside when the target is
        c = np.clip(occ, 0, dims - 1)
        hit = blocked[c[:, 2], c[:, 1], c[:, 0]] & ok
        hidden = np.zeros(k, dtype=bool)
        hidden[owner[hit]] = True
        inside &= ~hidden
    v = v[inside]
    return (v[:, 2] * ys + v[:, 1]) * xs + v[:, 0]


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
