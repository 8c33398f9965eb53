"""The one coordinate convention of swarmpath, and the only world <-> cell conversion.

* A **cell** is ``(x, y) = (column, row)`` of the occupancy grid, row 0 first
  (drawn at the top). Arrays over the grid have shape ``(H, W)`` and are indexed
  ``[y, x]``.
* **World** coordinates are in arena units, with the same orientation: ``x`` grows
  to the right, ``y`` grows downwards (towards higher rows). An arena of
  ``width x height`` units at ``resolution`` cells per unit has
  ``W = round(width * resolution)`` columns and ``H = round(height * resolution)`` rows.
* Cell ``(x, y)`` covers the world square ``[x, x+1) / r  x  [y, y+1) / r`` and its
  centre is at ``((x + 0.5) / r, (y + 0.5) / r)``.

The eight neighbour offsets are listed clockwise on screen starting from north
(the paper's "first surrounding coordinate"), see :data:`NEIGHBOURS`.
"""

from __future__ import annotations

import numpy as np

#: Offsets ``(dx, dy)`` of the eight neighbours, clockwise on screen from north.
NEIGHBOURS = np.array(
    [(0, -1), (1, -1), (1, 0), (1, 1), (0, 1), (-1, 1), (-1, 0), (-1, -1)], dtype=np.int64
)
#: ``STAY`` followed by the eight neighbours: the nine moves a robot may make.
MOVES = np.vstack([np.zeros((1, 2), dtype=np.int64), NEIGHBOURS])
SQRT2 = float(np.sqrt(2.0))
#: Index of staying put in :data:`MOVES`.
STAY = 0
#: Length of each move of :data:`MOVES`, in cells: 0, then 1 straight and sqrt 2 diagonal.
MOVE_COST = np.where((MOVES[:, 0] != 0) & (MOVES[:, 1] != 0), SQRT2, 1.0)
MOVE_COST[0] = 0.0
MOVE_COST.setflags(write=False)

SQRT3 = float(np.sqrt(3.0))


def move_table(dim: int) -> tuple[np.ndarray, np.ndarray]:
    """``(moves, cost)`` of a ``dim``-dimensional grid: ``STAY`` then the ``3**dim - 1`` neighbours.

    ``moves`` is int64 ``(3**dim, dim)`` of offsets in cell order (``(dx, dy)`` or
    ``(dx, dy, dz)``), ``cost`` float64 ``(3**dim,)`` their Euclidean lengths (0, 1,
    sqrt 2, sqrt 3). In 2D it is :data:`MOVES` / :data:`MOVE_COST` (clockwise from
    north); in 3D the 26 neighbours run with ``dz`` slowest, then ``dy``, then ``dx``,
    each from -1 to 1.

    >>> m, c = move_table(3)
    >>> m.shape, float(c.max()) == SQRT3, m[0].tolist()
    ((27, 3), True, [0, 0, 0])
    """
    if dim == 2:
        return MOVES.copy(), MOVE_COST.copy()
    if dim != 3:
        raise ValueError(f"grids have 2 or 3 dimensions, got {dim}")
    rng = (-1, 0, 1)
    nb = [(dx, dy, dz) for dz in rng for dy in rng for dx in rng if (dx, dy, dz) != (0, 0, 0)]
    moves = np.array([(0, 0, 0), *nb], dtype=np.int64)
    cost = np.sqrt((moves * moves).sum(axis=1).astype(np.float64))
    return moves, cost


def move_index(offset) -> int:
    """The index in :func:`move_table` of the move ``offset`` ``(dx, dy)`` or ``(dx, dy, dz)``.

    >>> move_index((1, 0)), move_index((0, 0, 0))
    (3, 0)
    """
    d = [int(v) for v in offset]
    return [tuple(m) for m in move_table(len(d))[0].tolist()].index(tuple(d))


#: ``STAY`` followed by the 26 neighbours of a voxel: the moves of a 3D robot, ``(27, 3)``.
MOVES3, MOVE_COST3 = move_table(3)
MOVES3.setflags(write=False)
MOVE_COST3.setflags(write=False)


def grid_shape(width: float, height: float, resolution: float) -> tuple[int, int]:
    """``(H, W)`` of the grid for an arena of ``width x height`` units.

    >>> grid_shape(10, 4, 2)
    (8, 20)
    """
    return int(round(height * resolution)), int(round(width * resolution))


def world_to_cell(points: np.ndarray, resolution: float) -> np.ndarray:
    """Cells ``(n, 2)`` int containing world points ``(n, 2)`` (units).

    >>> world_to_cell(np.array([[0.2, 1.7], [3.0, 0.0]]), 1.0).tolist()
    [[0, 1], [3, 0]]
    """
    pts = np.asarray(points, dtype=float)
    return np.floor(pts * resolution).astype(np.int64)


def cell_centres(cells: np.ndarray, resolution: float) -> np.ndarray:
    """World coordinates ``(n, 2)`` of the centres of cells ``(n, 2)``.

    >>> cell_centres(np.array([[0, 0], [2, 1]]), 2.0).tolist()
    [[0.25, 0.25], [1.25, 0.75]]
    """
    return (np.asarray(cells, dtype=float) + 0.5) / resolution


def centre_grid(shape: tuple[int, int], resolution: float) -> tuple[np.ndarray, np.ndarray]:
    """World ``(X, Y)`` of every cell centre, each of shape ``(H, W)``."""
    h, w = shape
    xs = (np.arange(w) + 0.5) / resolution
    ys = (np.arange(h) + 0.5) / resolution
    return np.meshgrid(xs, ys)


def octile_length(cells: np.ndarray) -> float:
    """Length of a path of cells ``(k, 2)``: 1 per straight move, sqrt 2 per diagonal; of a
    path of voxels ``(k, 3)``: 1, sqrt 2 or sqrt 3 per move.

    >>> octile_length(np.array([[0, 0], [1, 0], [2, 1]]))
    2.414213562373095
    >>> octile_length(np.array([[0, 0, 0], [1, 1, 1]])) == SQRT3
    True
    """
    c = np.asarray(cells, dtype=np.int64)
    if c.ndim == 2 and c.shape[1] == 3:
        if len(c) < 2:
            return 0.0
        k = np.abs(np.diff(c, axis=0)).sum(axis=1)
        return float(np.sqrt(k.astype(np.float64)).sum())
    c = c.reshape(-1, 2)
    if len(c) < 2:
        return 0.0
    d = np.abs(np.diff(c, axis=0))
    diag = int(np.count_nonzero((d[:, 0] == 1) & (d[:, 1] == 1)))
    straight = int(np.count_nonzero(d.sum(axis=1) == 1))
    return straight + diag * SQRT2


def octile_distance(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Octile distance between cells ``a`` and ``b`` (broadcast over leading axes)."""
    d = np.abs(np.asarray(a, dtype=float) - np.asarray(b, dtype=float))
    lo = np.minimum(d[..., 0], d[..., 1])
    hi = np.maximum(d[..., 0], d[..., 1])
    return hi - lo + SQRT2 * lo


def parse_point(text: str, *, source: str = "cell") -> tuple[int, ...]:
    """Parse ``"X,Y"`` or ``"X,Y,Z"`` into a 2D or 3D cell; :class:`~swarmpath.errors.InputError` if malformed.

    >>> parse_point("3,4,5")
    (3, 4, 5)
    """
    from .errors import InputError

    parts = text.replace(" ", "").split(",")
    try:
        if len(parts) not in (2, 3):
            raise ValueError
        return tuple(int(p) for p in parts)
    except ValueError:
        raise InputError(f"expected two integers X,Y (three, X,Y,Z, in a voxel world), got {text!r}",
                         source=source) from None


def parse_cell(text: str, *, source: str = "cell") -> tuple[int, int]:
    """Parse ``"X,Y"`` into a cell; raise :class:`~swarmpath.errors.InputError` if malformed.

    >>> parse_cell("3,4")
    (3, 4)
    """
    from .errors import InputError

    parts = text.replace(" ", "").split(",")
    try:
        if len(parts) != 2:
            raise ValueError
        return int(parts[0]), int(parts[1])
    except ValueError:
        raise InputError(f"expected two integers X,Y, got {text!r}", source=source) from None
