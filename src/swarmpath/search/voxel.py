"""Shortest 26-connected paths in a voxel volume, and the independent oracle.

Moves cost 1, sqrt 2 and sqrt 3 (:data:`swarmpath.cells.MOVE_COST3`); a move is
allowed only when every voxel of the box it spans is free (no corner cutting,
the rule of the voxel benchmarks' reference code and of the 3D swarm).

* :func:`voxel_distance` and :func:`voxel_path` use the compiled bucket-queue
  Dijkstra of :mod:`swarmpath.kernels.voxel_search`.
* :func:`voxel_distance_oracle` is scipy's :func:`scipy.sparse.csgraph.dijkstra`
  on the move graph built in numpy from :func:`~swarmpath.kernels.grids.legal_move_bits`:
  independent of the kernel, it gives the benchmarks' optimal lengths and is
  what the tests hold the kernel against.
"""

from __future__ import annotations

import threading

import numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra

from ..cells import MOVE_COST3, MOVES3
from ..kernels import voxel_search as kv
from ..kernels.rows import by_rows, team_threads
from ..kernels.grids import legal_move_bits
from ..world.grid import check_blocked


def _source(blocked: np.ndarray, cell) -> tuple[int, int, int]:
    zs, ys, xs = blocked.shape
    x, y, z = (int(v) for v in cell)
    if not (0 <= x < xs and 0 <= y < ys and 0 <= z < zs):
        raise IndexError(f"voxel {(x, y, z)} is outside the {xs} x {ys} x {zs} volume")
    return x, y, z


def padded_index(cell, dims) -> int:
    """The flat index of voxel ``cell`` ``(x, y, z)`` in the volume of ``dims`` ``(X, Y, Z)`` padded by
    one voxel of wall (the kernels' cells)."""
    x, y, z = cell
    return ((z + 1) * (dims[1] + 2) + y + 1) * (dims[0] + 2) + x + 1


def padded_voxels(flat: np.ndarray, dims) -> np.ndarray:
    """The voxels ``(k, 3)`` ``(x, y, z)`` of flat padded indices ``flat``: :func:`padded_index` undone."""
    x2, y2 = dims[0] + 2, dims[1] + 2
    z, rest = np.divmod(np.asarray(flat, dtype=np.int64), x2 * y2)
    y, x = np.divmod(rest, x2)
    return np.stack([x - 1, y - 1, z - 1], axis=1).astype(np.int64)


#: Volumes of at least this many voxels get their whole-volume search from a team of
#: threads (:func:`~swarmpath.kernels.voxel_search.voxel_search_team`); below, one thread.
PARALLEL_VOXELS = 1 << 21


def _padded(b: np.ndarray, corners: np.ndarray | None, marks: bool = True):
    """``(dims, dist, cor, state)``: the flat padded arrays of :func:`kv.init_padded`, filled by rows
    (``cor`` and ``state`` empty without ``marks``: the threads' search keeps neither)."""
    zs, ys, xs = b.shape
    n = (zs + 2) * (ys + 2) * (xs + 2)
    dist = np.empty(n)
    cor = np.empty(n if marks else 0, dtype=np.uint8)
    state = np.empty(n if marks else 0, dtype=np.uint8)
    free = ~b
    by_rows(kv.init_padded_planes, zs, b.size, free,
            free if corners is None else np.ascontiguousarray(corners, dtype=bool), dist, cor, state)
    return (xs, ys, zs), dist, cor, state


def _capacity(dims) -> int:
    xs, ys, zs = dims
    return 64 * (xs * ys + ys * zs + xs * zs) + 4096


def _search(blocked: np.ndarray, src, target=None, corners: np.ndarray | None = None):
    b = check_blocked(blocked, dims=3)
    dims, dist, cor, state = _padded(b, corners)
    table = kv.move_offsets(dims)
    s = padded_index(src, dims)
    t = -1 if target is None else padded_index(target, dims)
    kv.voxel_search(dist, cor, state, s, t, *table, _capacity(dims))
    return dims, state, dist, table, s, t, cor


def compile_team_search() -> None:
    """Compile the team kernel on one thread first: threads that meet an uncompiled
    kernel compile it side by side and can hang on numba's cache."""
    if not kv.voxel_search_team.signatures:
        _team_search(np.zeros((1, 1, 1), dtype=bool), (0, 0, 0), 1)


def _team_search(b: np.ndarray, src, nt: int, chunk: int = kv.TEAM_CHUNK) -> np.ndarray | None:
    """The padded distances from ``src`` by :func:`kv.voxel_search_team` on ``nt`` threads taking
    ``chunk`` voxels at a time, or None when a thread's bucket list ran full (the caller then
    searches on one thread)."""
    dims, dist, _, _ = _padded(b, None, marks=False)
    table = kv.move_offsets(dims)
    buckets = np.empty((nt, kv.NBUCKETS, _capacity(dims)), dtype=np.int32)
    count = np.zeros((nt, kv.TEAM_ROW), dtype=np.int64)
    take = np.zeros(16 * nt, dtype=np.int64)
    bar = np.zeros(16, dtype=np.int64)
    over = np.zeros(8 * nt, dtype=np.int64)
    args = (dist, dist.view(np.int64), padded_index(src, dims), table[0], table[1], kv.box_moves(), buckets, count,
            take, bar, over, int(chunk))
    helpers = [threading.Thread(target=kv.voxel_search_team, args=(t, nt, *args), daemon=True,
                                name=f"swarmpath-voxel-{t}") for t in range(1, nt)]
    for h in helpers:
        h.start()
    try:
        kv.voxel_search_team(0, nt, *args)
    finally:
        for h in helpers:
            h.join()
    return None if over.any() else dist


def voxel_distance(blocked: np.ndarray, source: tuple[int, int, int], *, threads: int | None = None) -> np.ndarray:
    """Shortest path length ``(Z, Y, X)`` float from ``source`` ``(x, y, z)`` to every voxel.

    Blocked and unreachable voxels get ``inf``. Volumes of :data:`PARALLEL_VOXELS` voxels
    or more are searched by a team of ``threads`` (None: :func:`~swarmpath.kernels.rows.team_threads`),
    smaller ones by the same kernel on one thread; the distances are the same bit for bit, and
    those of the one-thread :func:`~swarmpath.kernels.voxel_search.voxel_search` (taken when a
    thread's bucket list runs full).

    >>> b = np.zeros((1, 3, 3), bool); b[0, 1, 1] = True
    >>> float(voxel_distance(b, (0, 0, 0))[0, 2, 2])
    4.0
    """
    b = check_blocked(blocked, dims=3)
    src = _source(b, source)
    if b[src[2], src[1], src[0]]:
        return np.full(b.shape, np.inf)
    nt = (team_threads() if threads is None else int(threads)) if b.size >= PARALLEL_VOXELS else 1
    compile_team_search()
    dist = _team_search(b, src, nt)
    if dist is None:
        dist = _search(b, src)[2]
    return kv.compact(dist, b.shape[::-1])  # walls hold WALL_DIST: inf


def voxel_path(blocked: np.ndarray, start, goal, *, corners: np.ndarray | None = None) -> np.ndarray | None:
    """A shortest legal path ``(k, 3)`` of voxels from ``start`` to ``goal``, or None when there is none.

    ``corners`` (bool ``(Z, Y, X)``, default the free voxels) are the voxels a move's
    box may span: a path through some voxels only may pass beside other free ones.
    Walking back from ``goal`` it takes the first neighbour in :data:`MOVES3` order
    that is one move nearer ``start``.
    """
    b = check_blocked(blocked, dims=3)
    s, g = _source(b, start), _source(b, goal)
    if b[s[2], s[1], s[0]] or b[g[2], g[1], g[0]]:
        return None
    if s == g:
        return np.array([s], dtype=np.int64)
    dims, state, dist, table, fs, ft, cor = _search(b, s, g, corners)
    if state[ft] != kv.SETTLED:
        return None
    return padded_voxels(kv.walk_back(dist, cor, state, *table, fs, ft), dims)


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
