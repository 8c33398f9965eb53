"""Power matrices (paper section 4.2, figure 3): the potential field the leader climbs.

A field takes a :class:`~swarmpath.grid.Grid` and returns the power matrix, a
float ``(H, W)`` array: the obstacle matrix with power added. Fields are
registered by name in :data:`FIELDS`.

``ring`` — the paper's field
    Concentric circles of radius ``r_k = k * spacing`` (cells, ``k >= 1``) around
    the goal point. A cell at Euclidean distance ``d`` from the goal point lies
    between circle ``k = floor(d / spacing)`` and ``k + 1`` and takes the power of
    the smaller one, ``P0 / r_k**2`` (inverse square law); cells inside the first
    circle (``k = 0``) take the source power ``P0``. The power is added to free
    cells only: obstacle, vicinity, start and goal cells keep their obstacle
    matrix values. The field ignores obstacles, so the leader can be trapped in
    cavities (the paper's section 7).

``geodesic`` — the obstacle-aware field the paper's conclusion asks for
    The power of a passable cell is ``P0 / (1 + g)**2`` where ``g`` is its
    shortest 8-connected path length to the goal point around obstacles (cost 1
    straight, sqrt 2 diagonal, no corner cutting; moves touching vicinity cells
    cost ``vicinity_cost`` more per vicinity end). Goal cells keep the goal value;
    cells that cannot reach the goal get 0.

    *No local minima.* Let ``c`` be a passable cell with ``0 < g(c) < inf``. Its
    distance is realised by a shortest path ``c = p0, p1, ..., pk = goal`` whose
    first move is a legal move of positive cost, so ``g(p1) = g(c) - cost(c, p1)
    < g(c)``. ``P0 / (1 + g)**2`` is strictly decreasing in ``g >= 0``, hence
    ``power(p1) > power(c)``: every cell that can reach the goal has a legal
    neighbour of strictly higher power. (``tests/test_field.py`` checks it on
    random grids.)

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

import math
from dataclasses import dataclass
from typing import Callable

import numpy as np

from .errors import InputError, PlannerNotFoundError
from .geodesic import geodesic_distance
from .grid import Grid


@dataclass(frozen=True)
class FieldParams:
    """Parameters of the power fields.

    Parameters
    ----------
    source_power : float
        ``P0``, power of the source at the goal (> 0).
    ring_spacing : float
        Distance between the concentric circles of the ``ring`` field, in cells (>= 1).
    vicinity_cost : float
        Extra path cost of touching a vicinity cell for the ``geodesic`` field (>= 0).
    """

    source_power: float = 1e5
    ring_spacing: float = 1.0
    vicinity_cost: float = 0.0

    def __post_init__(self) -> None:
        if not (math.isfinite(self.source_power) and self.source_power > 0):
            raise InputError(f"must be > 0, got {self.source_power!r}", field="source_power")
        if not (math.isfinite(self.ring_spacing) and self.ring_spacing >= 1):
            raise InputError(f"must be >= 1 cell, got {self.ring_spacing!r}", field="ring_spacing")
        if not (math.isfinite(self.vicinity_cost) and self.vicinity_cost >= 0):
            raise InputError(f"must be >= 0, got {self.vicinity_cost!r}", field="vicinity_cost")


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
    (one compiled pass, equal bit for bit to :func:`ring_field_reference`)."""
    from . import engine

    return engine.ring_field(grid.matrix, grid.goal_cell, params.source_power, params.ring_spacing)


def geodesic_power(distance: np.ndarray, params: FieldParams = FieldParams()) -> np.ndarray:
    """``P0 / (1 + g)**2`` for geodesic distances ``g`` (cells); 0 where ``g`` is inf."""
    g = np.asarray(distance, dtype=np.float64)
    with np.errstate(over="ignore"):
        p = params.source_power / (1.0 + g) ** 2
    return np.where(np.isfinite(g), p, 0.0)


@dataclass(frozen=True, eq=False)
class LeaderGuide:
    """How the leader climbs a field that knows its distances to the goal.

    The leader moves to the neighbour ``n`` of higher power with the least
    ``move_cost + extra[c] + extra[n] + distance[n]``, where ``move_cost`` is 1
    straight and sqrt 2 diagonal, ``c`` its own cell (see ``geodesic`` in the
    module docstring). Both arrays are ``(H, W)`` float64, in cells; ``extra``
    is None when moves cost nothing extra (``vicinity_cost`` 0).
    """

    distance: np.ndarray
    extra: np.ndarray | None = None


def geodesic_guided(grid: Grid, params: FieldParams = FieldParams()) -> tuple[np.ndarray, LeaderGuide]:
    """The geodesic power matrix and the guide of a shortest climb, from one search."""
    from . import engine

    dist = geodesic_distance(grid.blocked, grid.goal_cell, vicinity=grid.vicinity, vicinity_cost=params.vicinity_cost)
    power = engine.geodesic_field(dist, grid.goal, grid.blocked, params.source_power, grid.values.goal,
                                  grid.values.obstacle)
    # a move costs vicinity_cost / 2 more for each of its ends in the vicinity (geodesic.grid_graph)
    extra = np.where(grid.vicinity, params.vicinity_cost / 2, 0.0) if params.vicinity_cost > 0 else None
    return power, LeaderGuide(dist, extra)


def geodesic_field(grid: Grid, params: FieldParams = FieldParams()) -> np.ndarray:
    """The obstacle-aware power matrix (see the module docstring)."""
    return geodesic_guided(grid, params)[0]


def geodesic_field_reference(grid: Grid, params: FieldParams = FieldParams()) -> np.ndarray:
    """:func:`geodesic_field` in plain numpy: the reference the compiled kernel is tested against."""
    dist = geodesic_distance(grid.blocked, grid.goal_cell, vicinity=grid.vicinity, vicinity_cost=params.vicinity_cost)
    power = geodesic_power(dist, params)
    power[grid.goal] = grid.values.goal
    power[grid.blocked] = grid.values.obstacle
    return power


FieldFn = Callable[[Grid, FieldParams], np.ndarray]
FIELDS: dict[str, FieldFn] = {"ring": ring_field, "geodesic": geodesic_field}
DEFAULT_FIELD = "geodesic"


#: fields that also guide the leader's climb
GUIDED: dict[str, Callable[[Grid, FieldParams], tuple[np.ndarray, LeaderGuide]]] = {"geodesic": geodesic_guided}


def build_field(grid: Grid, name: str = DEFAULT_FIELD, params: FieldParams = FieldParams()) -> np.ndarray:
    """The power matrix of field ``name`` over ``grid``."""
    return build_guided_field(grid, name, params)[0]


def build_guided_field(
    grid: Grid, name: str = DEFAULT_FIELD, params: FieldParams = FieldParams()
) -> tuple[np.ndarray, LeaderGuide | None]:
    """The power matrix of field ``name`` and its :class:`LeaderGuide` (None for
    fields the leader climbs by the paper's rule, such as ``ring``)."""
    if name not in FIELDS:
        raise PlannerNotFoundError(f"unknown field {name!r}; allowed: {', '.join(FIELDS)}", field="field")
    if name in GUIDED:
        power, guide = GUIDED[name](grid, params)
    else:
        power, guide = FIELDS[name](grid, params), None
    power.setflags(write=False)
    return power, guide
