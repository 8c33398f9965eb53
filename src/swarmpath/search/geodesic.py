"""Shortest 8-connected paths on a grid: the one graph search of swarmpath.

Moves cost 1 straight and sqrt 2 diagonal; a diagonal move is allowed only when
both orthogonal cells it passes are free (no corner cutting), the rule of the
MovingAI benchmarks and of the swarm's motion. Used by the ``geodesic`` field,
by the path retrace and by the tests as the optimal-length oracle.

The search is Dijkstra's algorithm with a bucket queue of bucket width 1
(:func:`swarmpath.kernels.search.octile_search`): every move costs at least 1, so the
cells of the lowest non-empty bucket already have their final distances and
are settled in one sweep, without a heap. Unweighted distances are exact path
counts ``a + b * sqrt 2`` rounded once, so equal lengths are equal floats.
:mod:`swarmpath.search.oracle` (scipy's general Dijkstra on the same graph)
is kept as the test oracle; both agree to 1e-9.
"""

from __future__ import annotations

import numpy as np

from ..kernels import search as ks
from ..kernels.grids import padded


def _trivial_path(passable: np.ndarray, start, end) -> tuple[bool, np.ndarray | None]:
    """``(True, answer)`` when no search is needed (an end blocked, or start == end)."""
    if not (passable[start[1], start[0]] and passable[end[1], end[0]]):
        return True, None
    if tuple(start) == tuple(end):
        return True, np.array([start], dtype=np.int64)
    return False, None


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
    """Shortest path length ``(H, W)`` float from ``source`` ``(x, y)`` to every cell, or
    ``(Z, Y, X)`` from voxel ``(x, y, z)`` in a volume (:func:`swarmpath.search.voxel.voxel_distance`).

    Blocked and unreachable cells get ``inf``. Moves touching ``vicinity`` cells
    cost ``vicinity_cost`` more per vicinity end (half each; 2D grids).

    >>> b = np.zeros((3, 3), bool); b[1, 1] = True
    >>> float(geodesic_distance(b, (0, 0))[2, 2])
    4.0
    """
    if np.ndim(blocked) == 3:
        from .voxel import voxel_distance

        return voxel_distance(blocked, source)
    passable = ~np.asarray(blocked, dtype=bool)
    h, w = passable.shape
    x, y = _check_source(passable, source)
    if not passable[y, x]:
        return np.full((h, w), np.inf)
    src = (y + 1) * (w + 2) + x + 1
    if vicinity is not None and vicinity_cost > 0:
        state = (ks.WALL - ks.WALL * padded(passable)).reshape(-1)
        vic = padded(np.asarray(vicinity, dtype=bool)).reshape(-1)
        dist = np.empty(state.shape, dtype=np.float64)
        ks.weighted_search(state, vic, w + 2, src, float(vicinity_cost), dist)
        return ks.weighted_distances(state, dist, (h, w))
    dist, diag, _ = ks.run_octile_search(passable, src)
    return ks.octile_distances(dist, diag, (h, w))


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
    passable = ~np.asarray(blocked, dtype=bool)
    h, w = passable.shape
    x, y = _check_source(passable, source)
    if not passable[y, x]:
        empty = np.zeros(0, dtype=np.int64)
        return empty, empty, np.zeros(0)
    dist, diag, _ = ks.run_octile_search(passable, (y + 1) * (w + 2) + x + 1, min_count=max(int(count), 1))
    idx = np.flatnonzero(dist <= -1.0)  # settled cells (ks.settled_moves)
    ys, xs = np.divmod(idx, w + 2)
    return xs - 1, ys - 1, ks.settled_distances(dist, diag, idx)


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
    passable = np.asarray(passable, dtype=bool)
    h, w = passable.shape
    done, path = _trivial_path(passable, start, end)
    if done:
        return path
    w2 = w + 2
    src = (start[1] + 1) * w2 + start[0] + 1
    dst = (end[1] + 1) * w2 + end[0] + 1
    dist, diag, cor = ks.run_octile_search(passable, src, target=dst, corners=corners)
    if not dist[dst] <= -1.0:
        return None
    cells = ks.octile_walk_back(dist, cor, diag, w2, src, dst)
    return np.stack([cells % w2 - 1, cells // w2 - 1], axis=1).astype(np.int64)
