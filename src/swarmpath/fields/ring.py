"""The ``ring`` field, the paper's power matrix (section 4.2, figure 3).

Concentric circles of radius ``r_k = k * spacing`` (cells, ``k >= 1``) around
the goal point. A cell at Euclidean distance ``d`` from the goal point lies
between circle ``k = floor(d / spacing)`` and ``k + 1`` and takes the power of
the smaller one, ``P0 / r_k**2`` (inverse square law); cells inside the first
circle (``k = 0``) take the source power ``P0``. The power is added to free
cells only: obstacle, vicinity, start and goal cells keep their obstacle
matrix values. The field ignores obstacles, so the leader can be trapped in
cavities (the paper's section 7). In a volume the circles are spheres.
"""

from __future__ import annotations

import numpy as np

from ..kernels import fields as kernels
from ..world.grid import Grid
from .params import FieldParams


def ring_power(distance: np.ndarray, params: FieldParams = FieldParams()) -> np.ndarray:
    """Power of the ring field at Euclidean ``distance`` (cells) from the goal.

    >>> ring_power(np.array([0.0, 0.5, 1.0, 1.9, 2.0, 3.5]), FieldParams(source_power=100)).tolist()
    [100.0, 100.0, 100.0, 100.0, 25.0, 11.11111111111111]
    """
    k = np.floor(np.asarray(distance, dtype=float) / params.ring_spacing)
    r = np.where(k >= 1, k * params.ring_spacing, 1.0)
    return np.where(k >= 1, params.source_power / (r * r), params.source_power)


def ring_field_reference(grid: Grid, params: FieldParams = FieldParams()) -> np.ndarray:
    """:func:`ring_field` in plain numpy: the reference the compiled kernel is tested against."""
    if grid.dims == 3:
        zs, ys, xs = grid.shape
        gx, gy, gz = grid.goal_cell
        z, y, x = np.ogrid[:zs, :ys, :xs]
        dist = np.sqrt(((x - gx) ** 2 + (y - gy) ** 2 + (z - gz) ** 2).astype(np.float64))
        power = grid.matrix.copy()
        free = grid.matrix == 0
        power[free] += ring_power(dist[free], params)
        return power
    h, w = grid.shape
    gx, gy = grid.goal_cell
    ys = (np.arange(h, dtype=np.float64) - gy) ** 2
    xs = (np.arange(w, dtype=np.float64) - gx) ** 2
    dist = np.sqrt(ys[:, None] + xs[None, :])
    power = grid.matrix.copy()
    free = grid.matrix == 0
    power[free] += ring_power(dist[free], params)
    return power


def ring_field(grid: Grid, params: FieldParams = FieldParams()) -> np.ndarray:
    """The paper's power matrix: ring power added to the free cells of the obstacle matrix
    (one compiled pass, equal bit for bit to :func:`ring_field_reference`); in a volume the
    rings are concentric spheres (numpy)."""
    if grid.dims == 3:
        return ring_field_reference(grid, params)
    return kernels.ring_field(grid.matrix, grid.goal_cell, params.source_power, params.ring_spacing)
