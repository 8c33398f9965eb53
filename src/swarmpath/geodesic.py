"""Shortest 8-connected paths on a grid: the one graph search of swarmpath.

Moves cost 1 straight and sqrt 2 diagonal; a diagonal move is allowed only when
both orthogonal cells it passes are free (no corner cutting), the rule of the
MovingAI benchmarks and of the swarm's motion. Used by the ``geodesic`` field,
by the path retrace and by the tests as the optimal-length oracle.
"""

from __future__ import annotations

import numpy as np
from scipy import sparse
from scipy.sparse import csgraph

from .cells import SQRT2

# Half of the eight moves: the graph is undirected.
_HALF = ((1, 0), (0, 1), (1, 1), (-1, 1))


def grid_graph(
    passable: np.ndarray,
    vicinity: np.ndarray | None = None,
    vicinity_cost: float = 0.0,
    corners: np.ndarray | None = None,
) -> sparse.csr_matrix:
    """The undirected move graph over cells ``y * W + x`` of a passable mask ``(H, W)``.

    ``corners`` (default ``passable``) is the mask of cells a diagonal move may
    pass beside: a path restricted to some cells may still cut past free ones.
    """
    h, w = passable.shape
    if corners is None:
        corners = passable
    idx = np.arange(h * w).reshape(h, w)
    rows, cols, costs = [], [], []
    for dx, dy in _HALF:
        ys0, ys1 = max(0, -dy), h - max(0, dy)
        xs0, xs1 = max(0, -dx), w - max(0, dx)
        a = passable[ys0:ys1, xs0:xs1]
        b = passable[ys0 + dy : ys1 + dy, xs0 + dx : xs1 + dx]
        ok = a & b
        if dx and dy:
            ok &= corners[ys0:ys1, xs0 + dx : xs1 + dx] & corners[ys0 + dy : ys1 + dy, xs0:xs1]
        base = SQRT2 if (dx and dy) else 1.0
        u = idx[ys0:ys1, xs0:xs1][ok]
        v = idx[ys0 + dy : ys1 + dy, xs0 + dx : xs1 + dx][ok]
        c = np.full(u.shape, base)
        if vicinity is not None and vicinity_cost > 0:
            va = vicinity[ys0:ys1, xs0:xs1][ok].astype(float)
            vb = vicinity[ys0 + dy : ys1 + dy, xs0 + dx : xs1 + dx][ok].astype(float)
            c = c + vicinity_cost * (va + vb) / 2
        rows.append(u)
        cols.append(v)
        costs.append(c)
    r = np.concatenate(rows)
    c = np.concatenate(cols)
    d = np.concatenate(costs)
    return sparse.csr_matrix((d, (r, c)), shape=(h * w, h * w))


def _dijkstra(passable, source, vicinity=None, vicinity_cost=0.0, predecessors=False, corners=None):
    h, w = passable.shape
    x, y = source
    g = grid_graph(passable, vicinity, vicinity_cost, corners)
    return csgraph.dijkstra(g, directed=False, indices=y * w + x, return_predecessors=predecessors)


def geodesic_distance(
    blocked: np.ndarray,
    source: tuple[int, int],
    *,
    vicinity: np.ndarray | None = None,
    vicinity_cost: float = 0.0,
) -> np.ndarray:
    """Shortest path length ``(H, W)`` float from ``source`` ``(x, y)`` to every cell.

    Blocked and unreachable cells get ``inf``.

    >>> b = np.zeros((3, 3), bool); b[1, 1] = True
    >>> geodesic_distance(b, (0, 0))[2, 2]
    4.0
    """
    passable = ~np.asarray(blocked, dtype=bool)
    h, w = passable.shape
    x, y = source
    if not passable[y, x]:
        return np.full((h, w), np.inf)
    dist = _dijkstra(passable, source, vicinity, vicinity_cost)
    return dist.reshape(h, w)


def shortest_path(
    passable: np.ndarray, start: tuple[int, int], end: tuple[int, int], *, corners: np.ndarray | None = None
) -> np.ndarray | None:
    """The shortest legal path ``(k, 2)`` of cells from ``start`` to ``end`` over
    ``passable`` cells, or ``None`` when there is none. Diagonal moves need both
    orthogonal cells in ``corners`` (default ``passable``)."""
    passable = np.asarray(passable, dtype=bool)
    h, w = passable.shape
    if not (passable[start[1], start[0]] and passable[end[1], end[0]]):
        return None
    if tuple(start) == tuple(end):
        return np.array([start], dtype=np.int64)
    dist, pred = _dijkstra(passable, start, predecessors=True, corners=corners)
    target = end[1] * w + end[0]
    if not np.isfinite(dist[target]):
        return None
    out = [target]
    while out[-1] != start[1] * w + start[0]:
        out.append(int(pred[out[-1]]))
    cells = np.array(out[::-1], dtype=np.int64)
    return np.stack([cells % w, cells // w], axis=1)
