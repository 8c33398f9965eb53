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
from functools import cached_property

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


#: Largest voxel count of a 3D grid (512^3).
MAX_VOXELS = 512**3
#: Largest side of a 3D grid, voxels.
MAX_VOXEL_SIDE = 4096


@dataclass(frozen=True, eq=False)
class Grid:
    """The rasterised configuration space, in 2 or 3 dimensions: every array has shape
    ``(H, W)`` (cells ``(x, y)``) or ``(Z, Y, X)`` (voxels ``(x, y, z)``), and the number of
    axes is the dimension (:attr:`dims`). The moves, their costs and the no-corner-cutting
    rule follow from it (:func:`swarmpath.cells.move_table`,
    :func:`swarmpath.kernels.grids.legal_move_bits`).

    Attributes
    ----------
    blocked : bool array
        True on obstacle cells (no robot may be there).
    vicinity : bool array
        True on passable cells within ``values.vicinity_depth`` of an obstacle.
    start, goal : bool array
        The start and goal zone cells (never blocked).
    goal_cell : tuple of int
        ``(x, y)`` or ``(x, y, z)``, the goal point: the goal cell nearest the zone centre.
    matrix : float array
        The obstacle matrix values.
    resolution : float
        Cells per unit of the arena it came from.
    """

    blocked: np.ndarray
    start: np.ndarray
    goal: np.ndarray
    goal_cell: tuple[int, ...]
    values: MatrixValues
    resolution: float = 1.0

    @cached_property
    def vicinity(self) -> np.ndarray:
        """The vicinity layer, made when first read (a planner that reads only the obstacles, such
        as A*, never pays for it)."""
        vic = vicinity_mask(self.blocked, self.values.vicinity_depth)
        vic.setflags(write=False)
        return vic

    @cached_property
    def matrix(self) -> np.ndarray:
        """The obstacle matrix, made when first read (see :func:`matrix_values`)."""
        return matrix_values(self.blocked, self.start, self.goal, self.vicinity, self.values)

    @property
    def shape(self) -> tuple[int, ...]:
        return self.blocked.shape

    @property
    def dims(self) -> int:
        """The dimension: 2 (a grid of cells) or 3 (a volume of voxels)."""
        return self.blocked.ndim

    @property
    def size(self) -> tuple[int, ...]:
        """``(W, H)`` or ``(X, Y, Z)``: the number of cells along each axis, in cell order."""
        return self.blocked.shape[::-1]

    @property
    def unit(self) -> str:
        """What a cell is called in messages: ``cell`` or ``voxel``."""
        return cell_word(self.dims)

    @property
    def free(self) -> np.ndarray:
        return ~self.blocked

    @property
    def diagonal(self) -> float:
        """Length of the grid's (space) diagonal, in cells."""
        return math.sqrt(sum(s * s for s in self.shape))


def cell_word(dims: int) -> str:
    """``cell`` in 2D, ``voxel`` in 3D: the word messages use."""
    return "voxel" if dims == 3 else "cell"


def check_blocked(blocked, name: str = "blocked", source: str | None = None, dims: int | None = None) -> np.ndarray:
    """``blocked`` as a C-contiguous bool array of ``dims`` axes (2 or 3 when None): 0/1 integers
    are taken as booleans, and a volume is held to :data:`MAX_VOXELS` and :data:`MAX_VOXEL_SIDE`;
    one clear error otherwise."""
    b = np.asarray(blocked)
    allowed = (2, 3) if dims is None else (dims,)
    if b.ndim not in allowed or min(b.shape, default=0) < 1:
        want = " or ".join({2: "a 2-D array of shape (H, W)", 3: "a 3-D array of shape (Z, Y, X)"}[d]
                           for d in allowed)
        raise InputError(f"must be {want} with every side >= 1, got shape {b.shape}", source=source, field=name)
    if b.dtype != bool:
        if b.dtype.kind not in "biu" or not np.isin(b, (0, 1)).all():
            raise InputError(f"must hold only booleans (True = blocked), got dtype {b.dtype}", source=source,
                             field=name)
        b = b.astype(bool)
    if b.ndim == 3:
        check_volume_size(b.shape[2], b.shape[1], b.shape[0], source, name)
    return np.ascontiguousarray(b)


def check_volume_size(x: int, y: int, z: int, source: str | None, field: str) -> None:
    if max(x, y, z) > MAX_VOXEL_SIDE or x * y * z > MAX_VOXELS:
        raise InputError(f"the volume has {x} x {y} x {z} = {x * y * z} voxels; at most {MAX_VOXELS} voxels "
                         f"and {MAX_VOXEL_SIDE} per side are allowed", source=source, field=field)


def check_cell(cell, blocked: np.ndarray, name: str, source: str | None = None) -> tuple[int, ...]:
    """``cell`` as ``(x, y)`` or ``(x, y, z)`` ints (as many as ``blocked`` has axes) inside the
    grid and free; one clear error otherwise."""
    dims = blocked.ndim
    unit, where = cell_word(dims), "volume" if dims == 3 else "grid"
    try:
        c = tuple(int(v) for v in cell)
        if len(c) != dims:
            raise ValueError
    except (TypeError, ValueError):
        want = "X,Y,Z of three integers" if dims == 3 else "X,Y of two integers"
        raise InputError(f"expected a {unit} {want}, got {cell!r}", source=source, field=name) from None
    size = blocked.shape[::-1]
    if not all(0 <= v < n for v, n in zip(c, size)):
        allowed = ", ".join(f"{a} 0..{n - 1}" for a, n in zip("xyz", size))
        raise InputError(f"{unit} {c} is outside the {where}; allowed {allowed}", source=source, field=name)
    if blocked[c[::-1]]:
        raise InputError(f"{unit} {c} is blocked; choose a free {unit}", source=source, field=name)
    return c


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


def zone_layers(blocked: np.ndarray, start: np.ndarray, goal: np.ndarray, goal_cell, cell: str = "cell"):
    """The read-only zone layers of a grid or volume: ``(start, goal, goal_cell)``.

    ``start`` and ``goal`` lose their blocked cells; ``goal_cell`` (None: the goal cell nearest
    the goal layer's centroid) is a tuple of ints. ``cell`` names a cell in the message of an
    empty goal zone (``cell`` or ``voxel``)."""
    start = np.asarray(start, dtype=bool) & ~blocked
    goal = np.asarray(goal, dtype=bool) & ~blocked
    if not goal.any():
        raise InputError(f"the goal zone covers no free {cell}", field="goal")
    if goal_cell is None:
        goal_cell = zone_cell_nearest(goal, tuple(c.mean() + 0.5 for c in np.nonzero(goal)[::-1]))
    for a in (blocked, start, goal):
        a.setflags(write=False)
    return start, goal, tuple(int(v) for v in goal_cell)


def matrix_values(blocked: np.ndarray, start: np.ndarray, goal: np.ndarray, vicinity: np.ndarray,
                  values: MatrixValues) -> np.ndarray:
    """The read-only obstacle matrix: the ``values`` of each cell's layer, blocked over goal over start
    over vicinity."""
    # each cell's layers as 4 bits, then the value of the highest layer set: one pass over the cells
    # instead of four masked assignments (which took 8 ms on a 768 x 768 cave map)
    code = (vicinity.view(np.uint8) | start.view(np.uint8) << 1 | goal.view(np.uint8) << 2
            | blocked.view(np.uint8) << 3)
    table = np.array([values.obstacle if c & 8 else values.goal if c & 4 else values.start if c & 2
                      else values.vicinity if c & 1 else 0.0 for c in range(16)], dtype=np.float64)
    matrix = table[code]
    matrix.setflags(write=False)
    return matrix


def make_grid(
    blocked: np.ndarray,
    start: np.ndarray,
    goal: np.ndarray,
    *,
    goal_cell: tuple[int, ...] | None = None,
    values: MatrixValues = MatrixValues(),
    resolution: float = 1.0,
) -> Grid:
    """Assemble a :class:`Grid` from boolean layers ``(H, W)`` or ``(Z, Y, X)``.

    ``goal_cell`` defaults to the goal cell nearest the centroid of the goal layer; the
    vicinity grows the blocked cells by ``values.vicinity_depth`` along every axis.
    """
    blocked = np.ascontiguousarray(blocked, dtype=bool) if np.ndim(blocked) == 2 else check_blocked(blocked, dims=3)
    blocked = blocked.view()  # read-only below, without changing the flags of the caller's array
    start, goal, goal_cell = zone_layers(blocked, start, goal, goal_cell, cell_word(blocked.ndim))
    return Grid(blocked, start, goal, goal_cell, values, resolution)


def rasterise(arena) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(blocked, start, goal)`` boolean masks of an arena, ``(H, W)``, or ``(Z, Y, X)`` for a 3D
    arena (its solids' masks take the same arguments)."""
    shape = arena.grid_shape
    blocked = np.zeros(shape, dtype=bool)
    for ob in arena.obstacles:
        blocked |= ob.mask(shape, arena.resolution)
    return blocked, arena.start.mask(shape, arena.resolution), arena.goal.mask(shape, arena.resolution)


def build_grid(arena: Arena, values: MatrixValues = MatrixValues(), *, robots: int | None = None) -> Grid:
    """Rasterise and check an arena (2D or 3D) into its obstacle matrix.

    Raises :class:`~swarmpath.errors.InputError` when a zone covers no cell or
    overlaps an obstacle, when the start zone has fewer free cells than
    ``robots``, or when two separate obstacles are closer than ``arena.min_gap``.
    """
    blocked, start, goal = rasterise(arena)
    more = "" if arena.dims == 3 else ("; enlarge the zone, use fewer robots, or give a start cell (--start X,Y) "
                                       "to place them around")
    check_zones(blocked, start, goal, robots, cell_word(arena.dims), more)
    check_min_gap(arena, blocked)
    centre = arena.goal.centre()
    goal_cell = zone_cell_nearest(goal, tuple(c * arena.resolution for c in centre))
    return make_grid(blocked, start, goal, goal_cell=goal_cell, values=values, resolution=arena.resolution)


def zone_cell(arena: Arena, which: str) -> tuple[int, ...]:
    """The free cell of zone ``which`` (``start`` or ``goal``) nearest the zone's centre."""
    blocked, start, goal = rasterise(arena)
    mask = (start if which == "start" else goal) & ~blocked
    if not mask.any():
        raise InputError(f"the zone covers no free {cell_word(arena.dims)}", field=which)
    return zone_cell_nearest(mask, tuple(c * arena.resolution for c in getattr(arena, which).centre()))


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
        gap, cell = found
        raise InputError(
            f"two obstacles are {gap / arena.resolution:g} units apart near {cell_word(blocked.ndim)} "
            f"{cell}; min_gap requires at least {arena.min_gap:g} "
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
