"""The obstacle matrix (paper section 4.1, figure 2): the arena as an occupancy grid.

Each cell gets one value of :class:`MatrixValues`:

==========  =========================  ==========================================
layer       default value              meaning
==========  =========================  ==========================================
obstacle    ``-1e6`` (very low)        blocked: no robot may be there
vicinity    ``-1.0`` (low negative)    passable, within ``vicinity_depth`` cells
                                       of an obstacle (Chebyshev distance)
free        ``0``                      passable, later given power by the field
start       ``1e-3`` (low positive)    the start zone
goal        ``1e6`` (very high)        the goal zone
==========  =========================  ==========================================

The boundary of the grid is a wall: moves off the grid are never allowed.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import InitVar, dataclass

import numpy as np
from scipy import ndimage

from ..errors import InputError
from .arena import Arena


@dataclass(frozen=True)
class MatrixValues:
    """Values of the obstacle matrix layers and the vicinity depth.

    Parameters
    ----------
    obstacle, vicinity, start, goal : float
        Cell values; they must satisfy ``obstacle < vicinity <= 0 < start < goal``.
    vicinity_depth : int
        Depth of the vicinity layers around obstacles, in cells (0..64). The paper
        makes it "proportional to the range of the sensors" (section 4.1); it is
        not how far robots sense.
    sensor_range : int, optional
        The old name of ``vicinity_depth``, kept for one release: it warns
        (``DeprecationWarning``) and sets ``vicinity_depth``.
    """

    obstacle: float = -1e6
    vicinity: float = -1.0
    start: float = 1e-3
    goal: float = 1e6
    vicinity_depth: int = 1
    sensor_range: InitVar[int | None] = None

    def __post_init__(self, sensor_range: int | None = None) -> None:
        if sensor_range is not None:
            warnings.warn("MatrixValues(sensor_range=...) is deprecated: the vicinity depth is called "
                          "vicinity_depth now", DeprecationWarning, stacklevel=3)
            object.__setattr__(self, "vicinity_depth", sensor_range)
        for name in ("obstacle", "vicinity", "start", "goal"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v)):
                raise InputError(f"must be a finite number, got {v!r}", field=name)
        if not (self.obstacle < self.vicinity <= 0 < self.start < self.goal):
            raise InputError(
                "values must satisfy obstacle < vicinity <= 0 < start < goal, got "
                f"{self.obstacle:g}, {self.vicinity:g}, {self.start:g}, {self.goal:g}",
                field="matrix values",
            )
        d = self.vicinity_depth
        if not (isinstance(d, (int, np.integer)) and not isinstance(d, bool) and 0 <= d <= 64):
            raise InputError(f"must be an integer 0..64, got {d!r}", field="vicinity_depth")
        object.__setattr__(self, "vicinity_depth", int(d))


@dataclass(frozen=True, eq=False)
class Grid:
    """The rasterised configuration space. All arrays have shape ``(H, W)``.

    Attributes
    ----------
    blocked : bool array
        True on obstacle cells (no robot may be there).
    vicinity : bool array
        True on passable cells within ``values.vicinity_depth`` of an obstacle.
    start, goal : bool array
        The start and goal zone cells (never blocked).
    goal_cell : tuple of int
        ``(x, y)``, the goal point: the goal cell nearest the zone centre.
    matrix : float array
        The obstacle matrix values.
    resolution : float
        Cells per unit of the arena it came from.
    """

    blocked: np.ndarray
    vicinity: np.ndarray
    start: np.ndarray
    goal: np.ndarray
    goal_cell: tuple[int, int]
    matrix: np.ndarray
    values: MatrixValues
    resolution: float = 1.0

    @property
    def shape(self) -> tuple[int, int]:
        return self.blocked.shape

    @property
    def free(self) -> np.ndarray:
        return ~self.blocked

    @property
    def diagonal(self) -> float:
        """Length of the grid diagonal, in cells."""
        h, w = self.shape
        return math.hypot(w, h)


def vicinity_mask(blocked: np.ndarray, depth: int) -> np.ndarray:
    """Passable cells within ``depth`` cells (Chebyshev) of a blocked cell.

    >>> b = np.zeros((5, 5), bool); b[2, 2] = True
    >>> vicinity_mask(b, 1).astype(int)[1:4, 1:4].tolist()
    [[1, 1, 1], [1, 0, 1], [1, 1, 1]]
    """
    blocked = np.asarray(blocked, dtype=bool)
    if depth <= 0 or not blocked.any():
        return np.zeros_like(blocked, dtype=bool)
    near = blocked
    for axis in range(blocked.ndim):
        near = _widen(near, depth, axis)
    return near & ~blocked


def _widen(mask: np.ndarray, radius: int, axis: int) -> np.ndarray:
    """``mask`` OR-ed over a window of ``radius`` cells either side along ``axis`` (the box
    dilation of :func:`vicinity_mask`, an axis at a time: a few shifted ORs of a copy padded
    by ``radius`` cells, the window doubling each time, instead of
    ``scipy.ndimage.maximum_filter``, which took ten times as long on 1024 x 1024)."""
    n = mask.shape[axis]
    radius = min(radius, n)
    pad = [(0, 0)] * mask.ndim
    pad[axis] = (radius, radius)
    out = np.pad(mask, pad)
    m = out.shape[axis]
    span = 0  # out[i] is the OR of the padded mask over [i - span, i + span]
    while span < radius:
        step = min(2 * span + 1, radius - span)
        lo = [slice(None)] * mask.ndim
        hi = [slice(None)] * mask.ndim
        lo[axis], hi[axis] = slice(0, m - step), slice(step, m)
        grown = out.copy()
        grown[tuple(hi)] |= out[tuple(lo)]
        grown[tuple(lo)] |= out[tuple(hi)]
        out = grown
        span += step
    keep = [slice(None)] * mask.ndim
    keep[axis] = slice(radius, radius + n)
    return np.ascontiguousarray(out[tuple(keep)])


def zone_cell_nearest(mask: np.ndarray, point: tuple[float, ...]) -> tuple[int, ...]:
    """The cell ``(x, y)`` (or voxel ``(x, y, z)``) of ``mask`` whose centre is nearest ``point`` (cells)."""
    cells = np.nonzero(mask)[::-1]
    d = sum((c + 0.5 - point[a]) ** 2 for a, c in enumerate(cells))
    i = int(np.argmin(d))
    return tuple(int(c[i]) for c in cells)


def matrix_layers(blocked: np.ndarray, start: np.ndarray, goal: np.ndarray, goal_cell, values: MatrixValues,
                  cell: str = "cell"):
    """The read-only layers of a grid or volume: ``(start, goal, vicinity, matrix, goal_cell)``.

    ``start`` and ``goal`` lose their blocked cells; ``goal_cell`` (None: the goal cell nearest
    the goal layer's centroid) is a tuple of ints; the obstacle matrix has the ``values`` of
    each layer, blocked over goal over start over vicinity. ``cell`` names a cell in the message
    of an empty goal zone (``cell`` or ``voxel``)."""
    start = np.asarray(start, dtype=bool) & ~blocked
    goal = np.asarray(goal, dtype=bool) & ~blocked
    if not goal.any():
        raise InputError(f"the goal zone covers no free {cell}", field="goal")
    if goal_cell is None:
        goal_cell = zone_cell_nearest(goal, tuple(c.mean() + 0.5 for c in np.nonzero(goal)[::-1]))
    vic = vicinity_mask(blocked, values.vicinity_depth)
    # each cell's layers as 4 bits, then the value of the highest layer set: one pass over the cells
    # instead of four masked assignments (which took 8 ms on a 768 x 768 cave map)
    code = vic.view(np.uint8) | start.view(np.uint8) << 1 | goal.view(np.uint8) << 2 | blocked.view(np.uint8) << 3
    table = np.array([values.obstacle if c & 8 else values.goal if c & 4 else values.start if c & 2
                      else values.vicinity if c & 1 else 0.0 for c in range(16)], dtype=np.float64)
    matrix = table[code]
    for a in (blocked, vic, start, goal, matrix):
        a.setflags(write=False)
    return start, goal, vic, matrix, tuple(int(v) for v in goal_cell)


def make_grid(
    blocked: np.ndarray,
    start: np.ndarray,
    goal: np.ndarray,
    *,
    goal_cell: tuple[int, int] | None = None,
    values: MatrixValues = MatrixValues(),
    resolution: float = 1.0,
) -> Grid:
    """Assemble a :class:`Grid` from boolean layers ``(H, W)``.

    ``goal_cell`` defaults to the goal cell nearest the centroid of the goal layer.
    """
    blocked = np.ascontiguousarray(blocked, dtype=bool)
    start, goal, vic, matrix, goal_cell = matrix_layers(blocked, start, goal, goal_cell, values)
    return Grid(blocked, vic, start, goal, goal_cell, matrix, values, resolution)


def rasterise(arena) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(blocked, start, goal)`` boolean masks of an arena, ``(H, W)``, or ``(Z, Y, X)`` for a 3D
    arena (:class:`~swarmpath.world.arena3d.Arena3D`: its shapes' masks take the same arguments)."""
    shape = arena.grid_shape
    blocked = np.zeros(shape, dtype=bool)
    for ob in arena.obstacles:
        blocked |= ob.mask(shape, arena.resolution)
    return blocked, arena.start.mask(shape, arena.resolution), arena.goal.mask(shape, arena.resolution)


def build_grid(arena: Arena, values: MatrixValues = MatrixValues(), *, robots: int | None = None) -> Grid:
    """Rasterise and check an arena into its obstacle matrix.

    Raises :class:`~swarmpath.errors.InputError` when a zone covers no cell or
    overlaps an obstacle, when the start zone has fewer free cells than
    ``robots``, or when two separate obstacles are closer than ``arena.min_gap``.
    """
    blocked, start, goal = rasterise(arena)
    check_zones(blocked, start, goal, robots, "cell", "; enlarge the zone, use fewer robots, or give a start cell "
                "(--start X,Y) to place them around")
    check_min_gap(arena, blocked)
    gx, gy = arena.goal.centre()
    goal_cell = zone_cell_nearest(goal, (gx * arena.resolution, gy * arena.resolution))
    return make_grid(blocked, start, goal, goal_cell=goal_cell, values=values, resolution=arena.resolution)


def check_zones(blocked: np.ndarray, start: np.ndarray, goal: np.ndarray, robots: int | None, unit: str,
                more: str = "") -> None:
    """Raise when a zone covers no ``unit`` (cell or voxel) centre or overlaps an obstacle, or when the
    start zone has fewer free ones than ``robots`` (``more`` ends that message)."""
    for name, zone in (("start", start), ("goal", goal)):
        if not zone.any():
            raise InputError(f"the zone covers no {unit} centre; make it larger or raise the resolution", field=name)
        overlap = int(np.count_nonzero(zone & blocked))
        if overlap:
            raise InputError(f"the zone overlaps an obstacle on {overlap} {unit}s; zones must lie in free space",
                             field=name)
    if robots is not None and int(start.sum()) < robots:
        raise InputError(f"the start zone has {int(start.sum())} free {unit}s, fewer than the {robots} robots{more}",
                         field="start")


def check_min_gap(arena: Arena, blocked: np.ndarray) -> None:
    """Raise if two separate obstacles are closer than ``arena.min_gap``.

    Overlapping or touching shapes form one (irregular) obstacle. The gap between
    two obstacles is the distance between their nearest cell centres less one
    cell, in units.
    """
    found = too_close(blocked, arena.min_gap * arena.resolution)
    if found is not None:
        gap, (x, y) = found
        raise InputError(
            f"two obstacles are {gap / arena.resolution:g} units apart near cell "
            f"({x}, {y}); min_gap requires at least {arena.min_gap:g} "
            "(overlap them to make one obstacle, move them apart, or lower min_gap)",
            field="obstacles",
        )


def too_close(blocked: np.ndarray, need: float) -> tuple[float, tuple[int, ...]] | None:
    """The first pair of separate obstacles (8- or 26-connected: any dimension) nearer than ``need``
    cells: ``(gap, cell)``, the gap (distance between nearest centres less one cell) and the cell
    ``(x, y[, z])`` of the other obstacle nearest the first; None when every gap is at least ``need``."""
    if need <= 0:
        return None
    labels, n = ndimage.label(blocked, structure=np.ones((3,) * blocked.ndim, dtype=bool))
    if n < 2:
        return None
    pad = int(math.ceil(need)) + 1
    for k, sl in enumerate(ndimage.find_objects(labels), start=1):
        win_sl = tuple(slice(max(s.start - pad, 0), min(s.stop + pad, size)) for s, size in zip(sl, blocked.shape))
        win = labels[win_sl]
        others = (win != 0) & (win != k)
        if not others.any():
            continue
        dist = ndimage.distance_transform_edt(win != k)
        gap = dist[others].min() - 1.0
        if gap < need - 1e-9:
            at = np.unravel_index(int(np.argmin(np.where(others, dist, np.inf))), win.shape)
            return gap, tuple(int(i + w.start) for i, w in zip(at, win_sl))[::-1]
    return None
