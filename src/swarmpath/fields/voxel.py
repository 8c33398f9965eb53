"""Power fields of a voxel world: ``ring`` as concentric spheres, ``geodesic`` as the 26-neighbour distance.

* ``ring``: spheres of radius ``r_k = k * spacing`` voxels around the goal point; a
  voxel at Euclidean distance ``d`` takes ``P0 / r_k**2`` for ``k = floor(d / spacing)``
  (inverse square law), ``P0`` inside the first sphere, added to the free voxels of
  the obstacle matrix only (:func:`swarmpath.fields.ring.ring_power`, the 2D rule).
* ``geodesic``: ``P0 / (1 + g)**2`` with ``g`` the shortest 26-neighbour path length
  to the goal around obstacles (moves 1, sqrt 2, sqrt 3 whose box is free); goal
  voxels keep the goal value, blocked voxels the obstacle value, voxels that cannot
  reach the goal get 0.

*No local minima in 3D.* Let ``c`` be a free voxel with ``0 < g(c) < inf``. ``g(c)``
is realised by a shortest legal path ``c = p0, p1, ..., pk = goal`` (Dijkstra's
distances on a finite graph with positive move costs are attained by a path).
Its first move is legal, of cost at least 1, and ``g(p1) = g(c) - cost(c, p1) <
g(c)``. ``P0 / (1 + g)**2`` is strictly decreasing in ``g >= 0``, so ``p1``, a legal
neighbour, has strictly higher power than ``c``. The argument uses only that
moves have positive cost and that distance is realised along legal moves, so it
holds for the 26-neighbourhood and the box rule as for the 8-neighbourhood. The
leader's guide (:class:`~swarmpath.fields.params.LeaderGuide`, no vicinity cost in
3D) makes it take, among the neighbours of higher power, the one of least
``cost + g``: the next voxel of a shortest path.
"""

from __future__ import annotations

import numpy as np

from ..world.grid import Grid
from .params import FieldParams, LeaderGuide
from .ring import ring_power

#: The fields of a voxel world.
VOXEL_FIELDS = ("geodesic", "ring")


def ring_field3(grid: Grid, params: FieldParams = FieldParams()) -> np.ndarray:
    """The ring power ``(Z, Y, X)``: concentric spheres around the goal on the free voxels."""
    zs, ys, xs = grid.shape
    gx, gy, gz = grid.goal_cell
    z, y, x = np.ogrid[:zs, :ys, :xs]
    d = np.sqrt(((x - gx) ** 2 + (y - gy) ** 2 + (z - gz) ** 2).astype(np.float64))
    power = grid.matrix.copy()
    free = grid.matrix == 0
    power[free] += ring_power(d[free], params)
    return power


def geodesic_field3(grid: Grid, distance: np.ndarray, params: FieldParams = FieldParams(),
                    out: np.ndarray | None = None) -> np.ndarray:
    """The geodesic power ``(Z, Y, X)`` from the goal distances ``distance`` (voxels), in one
    compiled pass (:func:`swarmpath.kernels.voxel_fields.geodesic_power3`), equal to
    :func:`geodesic_field3_reference`; written into ``out`` (float64 ``(Z, Y, X)``) when given."""
    from ..kernels.rows import by_rows
    from ..kernels.voxel_fields import geodesic_power3_planes

    if out is None:
        out = np.empty(grid.shape, dtype=np.float64)
    by_rows(geodesic_power3_planes, grid.shape[0], out.size, np.ascontiguousarray(distance, dtype=np.float64),
            grid.goal, grid.blocked, float(params.source_power), float(grid.values.goal),
            float(grid.values.obstacle), out)
    return out


def geodesic_field3_reference(grid: Grid, distance: np.ndarray, params: FieldParams = FieldParams()
                              ) -> np.ndarray:
    """:func:`geodesic_field3` in numpy: the reference the kernel is tested against."""
    g = np.asarray(distance, dtype=np.float64)
    with np.errstate(over="ignore"):
        power = params.source_power / (1.0 + g) ** 2
    power = np.where(np.isfinite(g), power, 0.0)
    power[grid.goal] = grid.values.goal
    power[grid.blocked] = grid.values.obstacle
    return power


def build_voxel_field(grid: Grid, name: str, params: FieldParams, distance: np.ndarray | None = None
                      ) -> tuple[np.ndarray, LeaderGuide | None]:
    """``(power, guide)`` of field ``name`` (``geodesic`` hands the leader a guide)."""
    from ..errors import InputError

    if name == "ring":
        return ring_field3(grid, params), None
    if name != "geodesic":
        raise InputError(f"unknown field {name!r} for a voxel world; allowed: {', '.join(VOXEL_FIELDS)}",
                         field="field")
    if params.vicinity_cost != 0:
        raise InputError("vicinity_cost is not supported in voxel worlds; allowed: 0", field="vicinity_cost")
    out = None
    if distance is None:
        from ..kernels.rows import by_rows
        from ..kernels.voxel_fields import touch_planes
        from ..search.voxel import voxel_distance

        # the power's pages are touched before the search, while the memory a process freed
        # lately is still there to reuse: a virtual machine may hand memory left free for a
        # second or two back to its host, and touching it again then costs far more
        out = np.empty(grid.shape, dtype=np.float64)
        by_rows(touch_planes, grid.shape[0], out.size, out)
        distance = voxel_distance(grid.blocked, grid.goal_cell)
    return geodesic_field3(grid, distance, params, out), LeaderGuide(np.asarray(distance, dtype=np.float64), None)
