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

In a volume the moves are the 26 neighbours (cost 1, sqrt 2, sqrt 3), a move allowed
only when every voxel of the box it spans is free (the rule of the voxel benchmarks'
reference code and of the 3D swarm): :func:`voxel_distance` and :func:`voxel_path`, the
compiled bucket-queue Dijkstra of :mod:`swarmpath.kernels.bucket_search` (written for any
dimension, its moves from the move table), which :func:`geodesic_distance` and
:func:`shortest_path` hand a volume to.
"""

from __future__ import annotations

import threading

import numpy as np

from ..kernels import search as ks
from ..kernels import bucket_search as kb
from ..kernels.rows import by_rows, team_threads
from ..world.grid import check_blocked
from ..kernels.grids import padded, padded_strides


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
    ``(Z, Y, X)`` from voxel ``(x, y, z)`` in a volume (:func:`swarmpath.search.geodesic.voxel_distance`).

    Blocked and unreachable cells get ``inf``. Moves touching ``vicinity`` cells
    cost ``vicinity_cost`` more per vicinity end (half each; 2D grids).

    >>> b = np.zeros((3, 3), bool); b[1, 1] = True
    >>> float(geodesic_distance(b, (0, 0))[2, 2])
    4.0
    """
    if np.ndim(blocked) == 3:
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


# --------------------------------------------------------------------------- volumes


def _source(blocked: np.ndarray, cell) -> tuple[int, int, int]:
    zs, ys, xs = blocked.shape
    x, y, z = (int(v) for v in cell)
    if not (0 <= x < xs and 0 <= y < ys and 0 <= z < zs):
        raise IndexError(f"voxel {(x, y, z)} is outside the {xs} x {ys} x {zs} volume")
    return x, y, z


def padded_index(cell, dims) -> int:
    """The flat index of cell ``cell`` (``(x, y)`` or voxel ``(x, y, z)``) in the array of ``dims``
    (``(X, Y)`` or ``(X, Y, Z)``) padded by one cell of wall (the kernels' cells).

    >>> padded_index((0, 0, 0), (4, 3, 2)), padded_index((1, 2), (4, 3))
    (37, 20)
    """
    flat, step = 0, 1
    for c, d in zip(cell, dims):
        flat += (int(c) + 1) * step
        step *= int(d) + 2
    return flat


def padded_cells(flat: np.ndarray, dims) -> np.ndarray:
    """The cells ``(k, len(dims))`` (``(x, y)`` or ``(x, y, z)``) of flat padded indices ``flat``:
    :func:`padded_index` undone."""
    rest = np.asarray(flat, dtype=np.int64)
    out = np.empty((rest.size, len(dims)), dtype=np.int64)
    for a, s in reversed(list(enumerate(padded_strides(dims).tolist()))):
        out[:, a], rest = np.divmod(rest, s)
    return out - 1


#: Volumes of at least this many voxels get their whole-volume search from a team of
#: threads (:func:`~swarmpath.kernels.bucket_search.search_team`); below, one thread.
PARALLEL_VOXELS = 1 << 21


def _padded(b: np.ndarray, corners: np.ndarray | None, marks: bool = True):
    """``(dims, dist, cor, state)``: the flat padded arrays of :func:`kb.init_padded` for ``b`` of any
    dimension (``dims`` in cell order), filled by slabs of its outermost axis (``cor`` and ``state``
    empty without ``marks``: the threads' search keeps neither)."""
    n = int(np.prod([s + 2 for s in b.shape]))
    dist = np.empty(n)
    cor = np.empty(n if marks else 0, dtype=np.uint8)
    state = np.empty(n if marks else 0, dtype=np.uint8)
    free = ~b
    by_rows(kb.init_padded_slabs, b.shape[0], b.size, free,
            free if corners is None else np.ascontiguousarray(corners, dtype=bool), dist, cor, state)
    return b.shape[::-1], dist, cor, state


def _capacity(dims) -> int:
    """The first bucket capacity of a search of an array of ``dims``: 64 faces' worth of cells."""
    size = int(np.prod(dims))
    return 64 * sum(size // int(d) for d in dims) + 4096


def _search(blocked: np.ndarray, src, target=None, corners: np.ndarray | None = None):
    """The one-thread search of a grid or volume from cell ``src`` (to ``target``, if given)."""
    b = np.ascontiguousarray(blocked, dtype=bool)
    dims, dist, cor, state = _padded(b, corners)
    table = kb.move_offsets(dims)
    s = padded_index(src, dims)
    t = -1 if target is None else padded_index(target, dims)
    kb.search(dist, cor, state, s, t, *table, _capacity(dims))
    return dims, state, dist, table, s, t, cor


def compile_team_search() -> None:
    """Compile the team kernel on one thread first: threads that meet an uncompiled
    kernel compile it side by side and can hang on numba's cache."""
    if not kb.search_team.signatures:
        _team_search(np.zeros((1, 1, 1), dtype=bool), (0, 0, 0), 1)


def _team_search(b: np.ndarray, src, nt: int, chunk: int = kb.TEAM_CHUNK) -> np.ndarray | None:
    """The padded distances from cell ``src`` of ``b`` (a grid or volume) by :func:`kb.search_team` on
    ``nt`` threads taking ``chunk`` cells at a time, or None when a thread's bucket list ran full (the
    caller then searches on one thread)."""
    dims, dist, _, _ = _padded(b, None, marks=False)
    table = kb.move_offsets(dims)
    buckets = np.empty((nt, kb.NBUCKETS, _capacity(dims)), dtype=np.int32)
    count = np.zeros((nt, kb.TEAM_ROW), dtype=np.int64)
    take = np.zeros(16 * nt, dtype=np.int64)
    bar = np.zeros(16, dtype=np.int64)
    over = np.zeros(8 * nt, dtype=np.int64)
    args = (dist, dist.view(np.int64), padded_index(src, dims), table[0], table[1], kb.box_moves(len(dims)),
            buckets, count, take, bar, over, int(chunk))
    helpers = [threading.Thread(target=kb.search_team, args=(t, nt, *args), daemon=True,
                                name=f"swarmpath-bucket-{t}") for t in range(1, nt)]
    for h in helpers:
        h.start()
    try:
        kb.search_team(0, nt, *args)
    finally:
        for h in helpers:
            h.join()
    return None if over.any() else dist


def voxel_distance(blocked: np.ndarray, source: tuple[int, int, int], *, threads: int | None = None) -> np.ndarray:
    """Shortest path length ``(Z, Y, X)`` float from ``source`` ``(x, y, z)`` to every voxel.

    Blocked and unreachable voxels get ``inf``. Volumes of :data:`PARALLEL_VOXELS` voxels
    or more are searched by a team of ``threads`` (None: :func:`~swarmpath.kernels.rows.team_threads`),
    smaller ones by the same kernel on one thread; the distances are the same bit for bit, and
    those of the one-thread :func:`~swarmpath.kernels.bucket_search.search` (taken when a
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
    return kb.compact(dist, b.shape[::-1])  # walls hold WALL_DIST: inf


def voxel_path(blocked: np.ndarray, start, goal, *, corners: np.ndarray | None = None) -> np.ndarray | None:
    """A shortest legal path ``(k, 3)`` of voxels from ``start`` to ``goal``, or None when there is none.

    ``corners`` (bool ``(Z, Y, X)``, default the free voxels) are the voxels a move's
    box may span: a path through some voxels only may pass beside other free ones.
    Walking back from ``goal`` it takes the first neighbour in :func:`~swarmpath.cells.move_table` order
    that is one move nearer ``start``.
    """
    b = check_blocked(blocked, dims=3)
    s, g = _source(b, start), _source(b, goal)
    if b[s[2], s[1], s[0]] or b[g[2], g[1], g[0]]:
        return None
    if s == g:
        return np.array([s], dtype=np.int64)
    dims, state, dist, table, fs, ft, cor = _search(b, s, g, corners)
    if state[ft] != kb.SETTLED:
        return None
    return padded_cells(kb.walk_back(dist, cor, state, *table, fs, ft), dims)
