"""Shortest 8-connected paths on a grid: the one graph search of swarmpath.

Moves cost 1 straight and sqrt 2 diagonal; a diagonal move is allowed only when
both orthogonal cells it passes are free (no corner cutting), the rule of the
MovingAI benchmarks and of the swarm's motion. Used by the ``geodesic`` field,
by the path retrace and by the tests as the optimal-length oracle.

The search is Dijkstra's algorithm with a bucket queue of bucket width 1
(:func:`swarmpath.engine.octile_search`): every move costs at least 1, so the
cells of the lowest non-empty bucket already have their final distances and
are settled in one sweep, without a heap. Unweighted distances are exact path
counts ``a + b * sqrt 2`` rounded once, so equal lengths are equal floats.
:func:`scipy_geodesic_distance` and :func:`scipy_shortest_path` (scipy's
general Dijkstra on the same graph, :func:`grid_graph`) are kept as the test
oracle; both agree to 1e-9.
"""

from __future__ import annotations

import numpy as np

from .cells import SQRT2

# Half of the eight moves: the graph is undirected.
_HALF = ((1, 0), (0, 1), (1, 1), (-1, 1))


def grid_graph(
    passable: np.ndarray,
    vicinity: np.ndarray | None = None,
    vicinity_cost: float = 0.0,
    corners: np.ndarray | None = None,
):
    """The undirected move graph (scipy CSR) over cells ``y * W + x`` of a passable mask ``(H, W)``.

    ``corners`` (default ``passable``) is the mask of cells a diagonal move may
    pass beside: a path restricted to some cells may still cut past free ones.
    """
    from scipy import sparse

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


def _scipy_dijkstra(passable, source, vicinity=None, vicinity_cost=0.0, predecessors=False, corners=None):
    from scipy.sparse import csgraph

    h, w = passable.shape
    x, y = source
    g = grid_graph(passable, vicinity, vicinity_cost, corners)
    return csgraph.dijkstra(g, directed=False, indices=y * w + x, return_predecessors=predecessors)


def scipy_geodesic_distance(blocked, source, *, vicinity=None, vicinity_cost=0.0) -> np.ndarray:
    """:func:`geodesic_distance` by scipy's general Dijkstra (the test oracle; slow)."""
    passable = ~np.asarray(blocked, dtype=bool)
    h, w = passable.shape
    x, y = source
    if not passable[y, x]:
        return np.full((h, w), np.inf)
    return _scipy_dijkstra(passable, source, vicinity, vicinity_cost).reshape(h, w)


def _trivial_path(passable: np.ndarray, start, end) -> tuple[bool, np.ndarray | None]:
    """``(True, answer)`` when no search is needed (an end blocked, or start == end)."""
    if not (passable[start[1], start[0]] and passable[end[1], end[0]]):
        return True, None
    if tuple(start) == tuple(end):
        return True, np.array([start], dtype=np.int64)
    return False, None


def scipy_shortest_path(passable, start, end, *, corners=None) -> np.ndarray | None:
    """:func:`shortest_path` by scipy's general Dijkstra (the test oracle; slow)."""
    passable = np.asarray(passable, dtype=bool)
    h, w = passable.shape
    done, path = _trivial_path(passable, start, end)
    if done:
        return path
    dist, pred = _scipy_dijkstra(passable, start, predecessors=True, corners=corners)
    target = end[1] * w + end[0]
    if not np.isfinite(dist[target]):
        return None
    out = [target]
    while out[-1] != start[1] * w + start[0]:
        out.append(int(pred[out[-1]]))
    cells = np.array(out[::-1], dtype=np.int64)
    return np.stack([cells % w, cells // w], axis=1)


def _check_source(passable: np.ndarray, source) -> tuple[int, int]:
    h, w = passable.shape
    x, y = int(source[0]), int(source[1])
    if not (0 <= x < w and 0 <= y < h):
        raise IndexError(f"source cell {(x, y)} is outside the {w} x {h} grid")
    return x, y


def geodesic_distance(
    blocked: np.ndarray,
    source: tuple[int, int],
    *,
    vicinity: np.ndarray | None = None,
    vicinity_cost: float = 0.0,
) -> np.ndarray:
    """Shortest path length ``(H, W)`` float from ``source`` ``(x, y)`` to every cell.

    Blocked and unreachable cells get ``inf``. Moves touching ``vicinity`` cells
    cost ``vicinity_cost`` more per vicinity end (half each).

    >>> b = np.zeros((3, 3), bool); b[1, 1] = True
    >>> geodesic_distance(b, (0, 0))[2, 2]
    4.0
    """
    from . import engine

    passable = ~np.asarray(blocked, dtype=bool)
    h, w = passable.shape
    x, y = _check_source(passable, source)
    if not passable[y, x]:
        return np.full((h, w), np.inf)
    src = (y + 1) * (w + 2) + x + 1
    if vicinity is not None and vicinity_cost > 0:
        state = (engine.WALL - engine.WALL * engine.padded(passable)).reshape(-1)
        vic = engine.padded(np.asarray(vicinity, dtype=bool)).reshape(-1)
        dist = np.empty(state.shape, dtype=np.float64)
        engine.weighted_search(state, vic, w + 2, src, float(vicinity_cost), dist)
        return engine.weighted_distances(state, dist, (h, w))
    dist, diag, _ = engine.run_octile_search(passable, src)
    return engine.octile_distances(dist, diag, (h, w))


def geodesic_ball(blocked: np.ndarray, source: tuple[int, int], count: int) -> np.ndarray:
    """Shortest path lengths ``(H, W)`` from ``source`` ``(x, y)`` to the cells nearest
    it: exact on at least the ``count`` nearest passable cells and on every cell
    nearer than those (ties included), inf on the cells the search did not settle.

    Fewer than ``count`` finite values means fewer cells are connected to ``source``.
    """
    xs, ys, d = geodesic_ball_cells(blocked, source, count)
    out = np.full(np.shape(blocked), np.inf)
    out[ys, xs] = d
    return out


def geodesic_ball_cells(blocked: np.ndarray, source: tuple[int, int], count: int) -> tuple[np.ndarray, ...]:
    """The settled cells of :func:`geodesic_ball` as ``(xs, ys, d)`` (row-major order),
    without converting the whole grid: for a small ball on a big map."""
    from . import engine

    passable = ~np.asarray(blocked, dtype=bool)
    h, w = passable.shape
    x, y = _check_source(passable, source)
    if not passable[y, x]:
        empty = np.zeros(0, dtype=np.int64)
        return empty, empty, np.zeros(0)
    dist, diag, _ = engine.run_octile_search(passable, (y + 1) * (w + 2) + x + 1, min_count=max(int(count), 1))
    idx = np.flatnonzero(dist <= -1.0)  # settled cells (engine.settled_moves)
    ys, xs = np.divmod(idx, w + 2)
    return xs - 1, ys - 1, engine.settled_distances(dist, diag, idx)


def shortest_path(
    passable: np.ndarray, start: tuple[int, int], end: tuple[int, int], *, corners: np.ndarray | None = None
) -> np.ndarray | None:
    """The shortest legal path ``(k, 2)`` of cells from ``start`` to ``end`` over
    ``passable`` cells, or ``None`` when there is none. Diagonal moves need both
    orthogonal cells in ``corners`` (default ``passable``).

    The search stops when ``end`` is settled, so a short path on a big grid is
    cheap. Among equally short paths it takes, walking back from ``end``, the
    first neighbour clockwise from north that is one move nearer ``start``.
    """
    from . import engine

    passable = np.asarray(passable, dtype=bool)
    h, w = passable.shape
    done, path = _trivial_path(passable, start, end)
    if done:
        return path
    w2 = w + 2
    src = (start[1] + 1) * w2 + start[0] + 1
    dst = (end[1] + 1) * w2 + end[0] + 1
    dist, diag, cor = engine.run_octile_search(passable, src, target=dst, corners=corners)
    if not dist[dst] <= -1.0:
        return None
    cells = engine.octile_walk_back(dist, cor, diag, w2, src, dst)
    return np.stack([cells % w2 - 1, cells // w2 - 1], axis=1).astype(np.int64)
