"""The obstacle matrix of a voxel world: the 3D form of :mod:`swarmpath.world.grid`.

A **voxel** (cell) is ``(x, y, z)``; arrays over the world have shape ``(Z, Y, X)``
and are indexed ``[z, y, x]``. The layers and their values are those of the 2D
obstacle matrix (:class:`~swarmpath.world.grid.MatrixValues`): obstacle, vicinity
shells of ``vicinity_depth`` voxels (Chebyshev distance, the 26-neighbourhood
grown), free, start and goal. The boundary of the volume is a wall.

The moves are :data:`swarmpath.cells.MOVES3` (stay and 26 neighbours, costs 1,
sqrt 2, sqrt 3); a move is legal when every voxel of the box it spans is free
(no corner cutting, the rule of the voxel benchmarks' reference code):
:func:`legal_move_bits3` packs that into one ``uint32`` per voxel.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..cells import MOVES3
from ..errors import InputError
from ..kernels.grids import legal_bits_any
from .grid import MatrixValues, matrix_layers, zone_cell_nearest

#: Largest voxel count of a world (512^3).
MAX_VOXELS = 512**3
#: Largest side of a world, voxels.
MAX_VOXEL_SIDE = 4096


@dataclass(frozen=True, eq=False)
class VoxelGrid:
    """The rasterised 3D configuration space. Every array has shape ``(Z, Y, X)``.

    Attributes
    ----------
    blocked, vicinity, start, goal : bool array
        The layers, as in :class:`~swarmpath.world.grid.Grid`.
    goal_cell : tuple of int
        ``(x, y, z)``, the goal point.
    matrix : float array
        The obstacle matrix values.
    values : MatrixValues
        The layer values and the vicinity depth.
    resolution : float
        Voxels per unit of the arena it came from.
    """

    blocked: np.ndarray
    vicinity: np.ndarray
    start: np.ndarray
    goal: np.ndarray
    goal_cell: tuple[int, int, int]
    matrix: np.ndarray
    values: MatrixValues
    resolution: float = 1.0

    @property
    def shape(self) -> tuple[int, int, int]:
        return self.blocked.shape

    @property
    def dims(self) -> tuple[int, int, int]:
        """``(X, Y, Z)``, the size in voxels along each axis."""
        z, y, x = self.blocked.shape
        return x, y, z

    @property
    def diagonal(self) -> float:
        """Length of the volume's space diagonal, voxels."""
        return math.sqrt(sum(s * s for s in self.shape))


def check_volume(blocked, name: str = "blocked", source: str | None = None) -> np.ndarray:
    """``blocked`` as a C-contiguous bool ``(Z, Y, X)`` array; one clear error otherwise."""
    b = np.asarray(blocked)
    if b.ndim != 3 or min(b.shape) < 1:
        raise InputError(f"must be a 3-D array of shape (Z, Y, X) with every side >= 1, got shape {b.shape}",
                         source=source, field=name)
    if b.dtype != bool:
        if b.dtype.kind not in "biu" or not np.isin(b, (0, 1)).all():
            raise InputError(f"must hold only booleans (True = blocked), got dtype {b.dtype}", source=source,
                             field=name)
        b = b.astype(bool)
    check_volume_size(b.shape[2], b.shape[1], b.shape[0], source, name)
    return np.ascontiguousarray(b)


def check_volume_size(x: int, y: int, z: int, source: str | None, field: str) -> None:
    if max(x, y, z) > MAX_VOXEL_SIDE or x * y * z > MAX_VOXELS:
        raise InputError(f"the volume has {x} x {y} x {z} = {x * y * z} voxels; at most {MAX_VOXELS} voxels "
                         f"and {MAX_VOXEL_SIDE} per side are allowed", source=source, field=field)


def check_voxel(cell, blocked: np.ndarray, name: str, source: str | None = None) -> tuple[int, int, int]:
    """``cell`` as ``(x, y, z)`` ints inside the volume and free; one clear error otherwise."""
    zs, ys, xs = blocked.shape
    try:
        x, y, z = (int(v) for v in cell)
    except (TypeError, ValueError):
        raise InputError(f"expected a voxel X,Y,Z of three integers, got {cell!r}", source=source,
                         field=name) from None
    if not (0 <= x < xs and 0 <= y < ys and 0 <= z < zs):
        raise InputError(f"voxel ({x}, {y}, {z}) is outside the volume; allowed x 0..{xs - 1}, y 0..{ys - 1}, "
                         f"z 0..{zs - 1}", source=source, field=name)
    if blocked[z, y, x]:
        raise InputError(f"voxel ({x}, {y}, {z}) is blocked; choose a free voxel", source=source, field=name)
    return x, y, z


#: The voxel ``(x, y, z)`` of a mask whose centre is nearest a point (voxels).
nearest_voxel = zone_cell_nearest


def make_voxel_grid(blocked: np.ndarray, start: np.ndarray, goal: np.ndarray, *,
                    goal_cell: tuple[int, int, int] | None = None, values: MatrixValues = MatrixValues(),
                    resolution: float = 1.0) -> VoxelGrid:
    """Assemble a :class:`VoxelGrid` from boolean layers ``(Z, Y, X)``.

    ``goal_cell`` defaults to the goal voxel nearest the centroid of the goal layer.
    ``vicinity`` is :func:`~swarmpath.world.grid.vicinity_mask`, which grows the
    blocked voxels by ``values.vicinity_depth`` in every axis (the shells).
    """
    blocked = check_volume(blocked)
    start, goal, vic, matrix, goal_cell = matrix_layers(blocked, start, goal, goal_cell, values, "voxel")
    return VoxelGrid(blocked, vic, start, goal, goal_cell, matrix, values, resolution)


def legal_move_bits3(blocked: np.ndarray) -> np.ndarray:
    """``(Z, Y, X)`` uint32: bit ``m`` is set when move ``MOVES3[m]`` from the voxel is legal
    (every voxel of the box it spans on the volume and free). Blocked voxels get 0.

    One compiled pass (:func:`swarmpath.kernels.grids.legal_bits_any`, the kernel of 2D
    grids' bits too), equal to :func:`legal_move_bits3_reference`.

    >>> b = np.zeros((1, 2, 2), bool); b[0, 0, 1] = True
    >>> bits = int(legal_move_bits3(b)[0, 1, 0])
    >>> [m for m in range(27) if bits >> m & 1]   # stay, north (0,-1,0), east (1,0,0); not north-east
    [0, 11, 14]
    """
    return legal_bits_any(check_volume(blocked))


def legal_move_bits3_reference(blocked: np.ndarray) -> np.ndarray:
    """:func:`legal_move_bits3` in plain numpy, one pass per move and corner of its box: what
    the tests hold the compiled bits, search and swarm step (which test boxes inline) against."""
    blocked = check_volume(blocked)
    zs, ys, xs = blocked.shape
    free = np.zeros((zs + 2, ys + 2, xs + 2), dtype=bool)
    free[1:-1, 1:-1, 1:-1] = ~blocked
    bits = np.zeros(blocked.shape, dtype=np.uint32)

    def shifted(dx, dy, dz):
        return free[1 + dz: zs + 1 + dz, 1 + dy: ys + 1 + dy, 1 + dx: xs + 1 + dx]

    for m, (dx, dy, dz) in enumerate(MOVES3.tolist()):
        ok = shifted(0, 0, 0).copy()
        for ex in {0, dx}:
            for ey in {0, dy}:
                for ez in {0, dz}:
                    ok &= shifted(ex, ey, ez)
        bits |= ok.astype(np.uint32) << np.uint32(m)
    return bits
