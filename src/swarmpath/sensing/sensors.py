"""Sensor models: which cells a robot senses from its cell.

A robot at cell ``r`` senses every cell ``c`` whose centre lies within
Euclidean distance ``R`` of the centre of ``r`` (``|c - r|**2 <= R**2``,
cells; ``R >= 1``, so the four orthogonal neighbours are always in range, and
all eight from ``R >= sqrt 2``). Two models:

* ``disc``: every cell in range;
* ``los`` (line of sight, as a lidar): a cell in range is sensed when the
  segment between the two cell centres passes through the interior of no
  cell that is blocked (on the true map, or under a moving obstacle now). The
  cell that stops a ray is itself sensed: a robot sees the wall, not what is
  behind it.

*Corners.* Cell centres are at integer points and cell borders at half
integers, so a segment between two centres never runs along a border; it
crosses borders at points, and at an exact corner point (a diagonal ray, or a
ray of slope 1/3, 3/5, ...) it enters the diagonally next cell and only
touches the other two cells meeting there. Such a ray is stopped when both
touched cells are blocked (sight, like motion, does not pass between two
diagonally adjacent blocked cells) and passes when at most one of them is. A
robot may thus miss a diagonal neighbour, but only when both cells beside the
move are blocked, when the move is not allowed anyway (no corner cutting).

The rule is symmetric (the segment from ``a`` to ``b`` is the one from ``b``
to ``a``), so ``a`` senses ``b`` exactly when ``b`` senses ``a`` (both free).

The tables (:func:`sensor_table`, cached per ``(R, model)``) are built in
plain Python here: they are a few hundred offsets, built once; the per-step
loop over them is the compiled :func:`swarmpath.kernels.sensing.sense`.

*In a voxel world* (:func:`sense3`, :func:`sensor_table3`):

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
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache
from typing import Literal, NamedTuple

import numpy as np

from ..errors import InputError
from ..kernels.sensing import SensorTable, flat_table, new_footprint_cache, sense

SENSOR_MODELS = ("los", "disc")
_NO_CACHE = new_footprint_cache(1, 1)
SensorKind = Literal["los", "disc"]


@dataclass(frozen=True)
class SensorModel:
    """How far and how robots sense.

    Parameters
    ----------
    radius : float
        ``R``, cells (finite, >= 1): cells whose centres are within ``R`` of the robot's centre.
    model : {"los", "disc"}
        ``los``: only cells in line of sight (see the module docstring); ``disc``: every cell in range.
    """

    radius: float
    model: SensorKind = "los"

    def __post_init__(self) -> None:
        r = self.radius
        if isinstance(r, bool) or not isinstance(r, (int, float, np.integer, np.floating)) or not (
                math.isfinite(r) and r >= 1):
            raise InputError(f"must be a number of cells >= 1, got {r!r}", field="sensing")
        if self.model not in SENSOR_MODELS:
            raise InputError(f"unknown sensor model {self.model!r}; allowed: {', '.join(SENSOR_MODELS)}",
                             field="sensor_model")
        object.__setattr__(self, "radius", float(r))

    @property
    def footprint(self) -> Footprint:
        """The offsets and occluders of this sensor (:func:`sensor_table`, cached)."""
        return sensor_table(self.radius, self.model)

    def table(self, width: int) -> SensorTable:
        """The footprint as flat steps on a grid ``width`` cells wide (what the kernels read; cached)."""
        return _flat(self.radius, self.model, int(width))

    def sense(self, positions: np.ndarray, true_blocked: np.ndarray, movers: np.ndarray | None = None) -> np.ndarray:
        """The cells the robots sense, flat ``y * W + x`` int64 ``(k,)``, each once.

        Parameters
        ----------
        positions : int (n, 2)
            Robot cells ``(x, y)``, inside the grid.
        true_blocked : bool (H, W)
            The true map.
        movers : bool (H, W), optional
            Cells occupied by moving obstacles now: blocked (seen, and hiding what is behind them).
        """
        tb, mv, has_mv = map_arrays(true_blocked, movers)
        h, w = tb.shape
        pos = robot_cells(positions)
        t = self.table(w)
        stamp = np.zeros(h * w, dtype=np.int32)
        out = np.empty(len(pos) * len(t.dx), dtype=np.int64)
        k = sense(t, tb.reshape(-1), mv.reshape(-1), has_mv, w, h, pos, stamp, 1, out, _NO_CACHE, False)
        if k < 0:
            raise outside(pos, -1 - k, (h, w))
        return out[:k].copy()

    def sensed_mask(self, positions: np.ndarray, true_blocked: np.ndarray,
                    movers: np.ndarray | None = None) -> np.ndarray:
        """bool ``(H, W)``: the cells :meth:`sense` lists (for tests and figures: a pass over the grid)."""
        tb = np.asarray(true_blocked, dtype=bool)
        mask = np.zeros(tb.shape, dtype=bool)
        mask.reshape(-1)[self.sense(positions, tb, movers)] = True
        return mask


class Footprint(NamedTuple):
    """Which cells a sensor senses around a robot, as offsets (cells) from it.

    Attributes
    ----------
    offsets : int64 (K, 2)
        ``(dx, dy)`` of every cell in range, nearest first (the robot's own cell first).
    start : int64 (K + 1,)
        Offset ``k``'s occluder pairs are ``occluders[start[k]:start[k + 1]]``.
    occluders : int64 (M, 4)
        ``(ax, ay, bx, by)``: the ray is stopped when both cells ``a`` and ``b`` are blocked
        (``a == b`` for a cell it passes through; see :func:`ray_occluders`).
    """

    offsets: np.ndarray
    start: np.ndarray
    occluders: np.ndarray


def map_arrays(true_blocked: np.ndarray, movers: np.ndarray | None) -> tuple[np.ndarray, np.ndarray, bool]:
    """``(tb, mv, has_mv)``: the true map and the movers' mask as C-contiguous bool arrays
    (``mv`` a ``(1, 1)`` placeholder when there are no movers); InputError on a shape mismatch."""
    tb = true_blocked
    if not (isinstance(tb, np.ndarray) and tb.dtype == np.bool_ and tb.flags.c_contiguous):
        tb = np.ascontiguousarray(tb, dtype=bool)
    if tb.ndim != 2:
        raise InputError(f"must be an (H, W) array, got shape {tb.shape}", field="true_blocked")
    if movers is None:
        return tb, np.zeros((1, 1), dtype=bool), False
    mv = movers
    if not (isinstance(mv, np.ndarray) and mv.dtype == np.bool_ and mv.flags.c_contiguous):
        mv = np.ascontiguousarray(mv, dtype=bool)
    if mv.shape != tb.shape:
        raise InputError(f"has shape {mv.shape}, the map {tb.shape}", field="movers")
    return tb, mv, True


def robot_cells(positions: np.ndarray) -> np.ndarray:
    """Robot cells as the kernels take them: C-contiguous int64 ``(n, 2)`` (a copy only when needed)."""
    p = positions
    if not (isinstance(p, np.ndarray) and p.dtype == np.int64 and p.flags.c_contiguous):
        p = np.ascontiguousarray(p, dtype=np.int64)
    if p.ndim != 2 or p.shape[1] != 2:
        raise InputError(f"must be an (n, 2) array of cells, got shape {p.shape}", field="positions")
    return p


def outside(pos: np.ndarray, i: int, shape: tuple[int, int]) -> InputError:
    """The error for robot ``i`` outside the grid."""
    h, w = shape
    return InputError(f"robot {i} at ({pos[i, 0]}, {pos[i, 1]}) is outside the {w} x {h} grid", field="positions")


def ray_occluders(dx: int, dy: int) -> list[tuple[tuple[int, int], tuple[int, int]]]:
    """The occluder pairs of the ray from ``(0, 0)`` to ``(dx, dy)``, nearest first.

    A cell the segment between the two centres enters (neither end) is the pair
    ``(c, c)``; an exact corner crossing gives the pair of the two cells that
    meet there without being entered (see the module docstring).

    >>> ray_occluders(2, 0)
    [((1, 0), (1, 0))]
    >>> ray_occluders(2, 2)
    [((1, 0), (0, 1)), ((1, 1), (1, 1)), ((2, 1), (1, 2))]
    >>> ray_occluders(2, 1)
    [((1, 0), (1, 0)), ((1, 1), (1, 1))]
    """
    sx = 1 if dx >= 0 else -1
    sy = 1 if dy >= 0 else -1
    ax, ay = abs(dx), abs(dy)
    i = j = 0
    out = []

    def put(a, b):
        out.append(((sx * a[0], sy * a[1]), (sx * b[0], sy * b[1])))

    # in the reflected frame the ray crosses x = i + 1/2 at t = (2i + 1) / (2 ax) and
    # y = j + 1/2 at t = (2j + 1) / (2 ay): compare them cross-multiplied, exactly
    while (i, j) != (ax, ay):
        tx = (2 * i + 1) * ay if i < ax else None
        ty = (2 * j + 1) * ax if j < ay else None
        if ty is None or (tx is not None and tx < ty):
            i += 1
        elif tx is None or ty < tx:
            j += 1
        else:  # through the corner: enter (i + 1, j + 1), touch (i + 1, j) and (i, j + 1)
            put((i + 1, j), (i, j + 1))
            i += 1
            j += 1
        if (i, j) != (ax, ay):
            put((i, j), (i, j))
    return out


@lru_cache(maxsize=32)
def sensor_table(radius: float, model: str) -> Footprint:
    """The :class:`Footprint` of a sensor of ``radius`` (cells) and ``model``, nearest offsets first.

    Offsets ``(dx, dy)`` with ``dx**2 + dy**2 <= radius**2`` (+1e-9, as
    :func:`swarmpath.problem.disc_mask`), the robot's own cell first; for
    ``los`` each with its :func:`ray_occluders`. Cached: one table per
    ``(radius, model)``, its arrays read-only.

    >>> t = sensor_table(1.5, "los")
    >>> len(t.offsets), t.offsets[0].tolist(), len(t.occluders)
    (9, [0, 0], 4)
    """
    SensorModel(radius, model)  # validates
    r = math.floor(radius)
    lim = radius * radius + 1e-9
    offs = [(dx, dy) for dy in range(-r, r + 1) for dx in range(-r, r + 1) if dx * dx + dy * dy <= lim]
    offs.sort(key=lambda o: (o[0] ** 2 + o[1] ** 2, math.atan2(o[1], o[0])))
    start = [0]
    pairs: list[tuple[int, int, int, int]] = []
    for dx, dy in offs:
        if model == "los":
            pairs.extend((a[0], a[1], b[0], b[1]) for a, b in ray_occluders(dx, dy))
        start.append(len(pairs))
    out = Footprint(np.array(offs, dtype=np.int64).reshape(-1, 2), np.array(start, dtype=np.int64),
                    np.array(pairs, dtype=np.int64).reshape(-1, 4))
    for a in out:
        a.setflags(write=False)
    return out


@lru_cache(maxsize=32)
def _flat(radius: float, model: str, width: int) -> SensorTable:
    f = sensor_table(radius, model)
    return flat_table(f.offsets[:, 0], f.offsets[:, 1], f.start, f.occluders, width)


# --------------------------------------------------------------------------- voxel worlds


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
