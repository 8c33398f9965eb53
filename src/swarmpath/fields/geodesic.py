"""The ``geodesic`` field: the obstacle-aware power matrix the paper's conclusion asks for.

The power of a passable cell is ``P0 / (1 + g)**2`` where ``g`` is its
shortest 8-connected path length to the goal point around obstacles (cost 1
straight, sqrt 2 diagonal, no corner cutting; moves touching vicinity cells
cost ``vicinity_cost`` more per vicinity end). Goal cells keep the goal value;
cells that cannot reach the goal get 0. In a volume ``g`` is the 26-neighbour
path length (moves 1, sqrt 2, sqrt 3 whose box is free; no vicinity cost).

*No local minima.* Let ``c`` be a passable cell with ``0 < g(c) < inf``. Its
distance is realised by a shortest path ``c = p0, p1, ..., pk = goal`` whose
first move is a legal move of positive cost, so ``g(p1) = g(c) - cost(c, p1)
< g(c)``. ``P0 / (1 + g)**2`` is strictly decreasing in ``g >= 0``, hence
``power(p1) > power(c)``: every cell that can reach the goal has a legal
neighbour of strictly higher power. (``tests/test_field.py`` checks it on
random grids.) The argument uses only that moves have positive cost and that a
distance is realised along legal moves, so it holds for the 26-neighbourhood
and the box rule as for the 8-neighbourhood.

*A shortest climb.* The neighbour of highest power is the one of least
``g``, which beside a corner need not be on a shortest path (a diagonal step
to a cell of smaller ``g`` can cost more than a straight one). So the field
also hands the leader a :class:`LeaderGuide`: among the neighbours of higher
power it takes the one of least ``cost(c, n) + g(n)``. That minimum is
``g(c)``, reached exactly by the next cell of a shortest path, so the
leader's climb from any cell is a shortest path. No robot can stand on that
cell: its power beats the leader's, and the leader is the robot of highest
power.
"""

from __future__ import annotations

import numpy as np

from ..kernels import fields as kernels
from ..search.geodesic import geodesic_distance
from ..world.grid import Grid
from .params import FieldParams, LeaderGuide


def goal_distance(grid: Grid, params: FieldParams, distance: np.ndarray | None = None) -> np.ndarray:
    """The distances ``(H, W)`` the field is built on: ``distance`` when it applies
    (given, and no vicinity cost), else one search from the goal cell."""
    if distance is not None and params.vicinity_cost == 0:
        if np.shape(distance) != grid.shape:
            raise ValueError(f"distance has shape {np.shape(distance)}, the grid {grid.shape}")
        return distance
    return geodesic_distance(grid.blocked, grid.goal_cell, vicinity=grid.vicinity, vicinity_cost=params.vicinity_cost)


def geodesic_power(distance: np.ndarray, params: FieldParams = FieldParams()) -> np.ndarray:
    """``P0 / (1 + g)**2`` for geodesic distances ``g`` (cells); 0 where ``g`` is inf."""
    g = np.asarray(distance, dtype=np.float64)
    with np.errstate(over="ignore"):
        p = params.source_power / (1.0 + g) ** 2
    return np.where(np.isfinite(g), p, 0.0)


def geodesic_guided(grid: Grid, params: FieldParams = FieldParams(),
                    distance: np.ndarray | None = None) -> tuple[np.ndarray, LeaderGuide]:
    """The geodesic power matrix and the guide of a shortest climb, from one search.

    ``distance`` (the grid's shape), when given, is the grid's goal distance without
    vicinity costs (:attr:`swarmpath.problem.Problem.goal_distance`): it is used
    instead of searching again whenever ``params.vicinity_cost`` is 0.
    """
    if grid.dims == 3:
        return _geodesic_guided3(grid, params, distance)
    dist = goal_distance(grid, params, distance)
    power = kernels.geodesic_field(dist, grid.goal, grid.blocked, params.source_power, grid.values.goal,
                                  grid.values.obstacle)
    # a move costs vicinity_cost / 2 more for each of its ends in the vicinity (geodesic.grid_graph)
    extra = np.where(grid.vicinity, params.vicinity_cost / 2, 0.0) if params.vicinity_cost > 0 else None
    return power, LeaderGuide(dist, extra)


def geodesic_field(grid: Grid, params: FieldParams = FieldParams(), distance: np.ndarray | None = None) -> np.ndarray:
    """The obstacle-aware power matrix (see the module docstring)."""
    return geodesic_guided(grid, params, distance)[0]


def geodesic_field_reference(grid: Grid, params: FieldParams = FieldParams(),
                             distance: np.ndarray | None = None) -> np.ndarray:
    """:func:`geodesic_field` in plain numpy: the reference the compiled kernels are tested against
    (``distance``: the goal distance, searched when None)."""
    dist = distance if distance is not None else geodesic_distance(
        grid.blocked, grid.goal_cell, vicinity=grid.vicinity, vicinity_cost=params.vicinity_cost)
    power = geodesic_power(dist, params)
    power[grid.goal] = grid.values.goal
    power[grid.blocked] = grid.values.obstacle
    return power


def _geodesic_guided3(grid: Grid, params: FieldParams, distance: np.ndarray | None) -> tuple[np.ndarray, LeaderGuide]:
    """:func:`geodesic_guided` in a volume: the 26-neighbour distance, the power in one compiled
    pass over the planes (:func:`swarmpath.kernels.fields.geodesic_power3_planes`, equal to
    :func:`geodesic_field_reference`), no vicinity cost."""
    from ..errors import InputError
    from ..kernels.rows import by_rows
    from ..kernels.fields import geodesic_power3_planes, touch_planes

    if params.vicinity_cost != 0:
        raise InputError("vicinity_cost is not supported in voxel worlds; allowed: 0", field="vicinity_cost")
    out = np.empty(grid.shape, dtype=np.float64)
    if distance is None:
        # the power's pages are touched before the search, while the memory a process freed
        # lately is still there to reuse: a virtual machine may hand memory left free for a
        # second or two back to its host, and touching it again then costs far more
        by_rows(touch_planes, grid.shape[0], out.size, out)
        distance = geodesic_distance(grid.blocked, grid.goal_cell)
    distance = np.ascontiguousarray(distance, dtype=np.float64)
    by_rows(geodesic_power3_planes, grid.shape[0], out.size, distance, grid.goal, grid.blocked,
            float(params.source_power), float(grid.values.goal), float(grid.values.obstacle), out)
    return out, LeaderGuide(distance, None)
