"""scipy's general Dijkstra on the grid's move graph: the oracle the tests hold
:mod:`swarmpath.search.geodesic` against (slow, obviously right); in a volume on the
26-neighbour move graph built in numpy from :func:`~swarmpath.kernels.grids.legal_move_bits`,
independent of the kernel, which gives the voxel benchmarks' optimal lengths."""

from __future__ import annotations

import numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra

from ..cells import MOVE_COST3, MOVES3, SQRT2
from ..kernels.grids import legal_move_bits
from ..world.grid import check_blocked
from .geodesic import _source, _trivial_path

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


def voxel_graph(blocked: np.ndarray) -> csr_matrix:
    """The directed move graph (scipy CSR) over voxels ``(z * Y + y) * X + x``, edge weights the move costs.

    Built as CSR directly, without a list of all edges: a voxel's row holds its legal moves
    in :data:`MOVES3` order, so move ``m``'s edge sits at ``indptr[v]`` plus the voxel's
    legal moves below ``m``; indices are int32 when the volume allows (int64 beyond 2**31 voxels).
    """
    b = check_blocked(blocked, dims=3)
    bits = legal_move_bits(b).ravel() & ~np.uint32(1)  # (staying is no edge)
    itype = np.int32 if b.size < 2**31 else np.int64
    below = np.zeros(b.size, dtype=np.uint8)  # legal moves of each voxel before move m
    counts = np.zeros(b.size, dtype=np.uint8)
    for m in range(1, len(MOVES3)):
        counts += ((bits >> np.uint32(m)) & 1).astype(np.uint8)
    indptr = np.zeros(b.size + 1, dtype=np.int64)
    np.cumsum(counts, out=indptr[1:])
    indices = np.empty(int(indptr[-1]), dtype=itype)
    data = np.empty(int(indptr[-1]), dtype=np.float64)
    _, ys, xs = b.shape
    for m in range(1, len(MOVES3)):
        dx, dy, dz = (int(v) for v in MOVES3[m])
        ok = ((bits >> np.uint32(m)) & 1).astype(bool)
        v = np.flatnonzero(ok)
        at = indptr[v] + below[v]
        indices[at] = v + (dz * ys + dy) * xs + dx
        data[at] = MOVE_COST3[m]
        below += ok
    return csr_matrix((data, indices, indptr.astype(itype)), shape=(b.size, b.size))


def voxel_distance_oracle(blocked: np.ndarray, source: tuple[int, int, int]) -> np.ndarray:
    """:func:`voxel_distance` by scipy's Dijkstra on :func:`voxel_graph` (slow, independent)."""
    b = check_blocked(blocked, dims=3)
    x, y, z = _source(b, source)
    if b[z, y, x]:
        return np.full(b.shape, np.inf)
    _, ys, xs = b.shape
    d = dijkstra(voxel_graph(b), indices=(z * ys + y) * xs + x)
    return d.reshape(b.shape)
