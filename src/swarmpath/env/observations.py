"""What each robot observes: an egocentric window of the known map, and the goal's direction.

A robot at cell ``(x, y)`` sees the ``(C, 2R + 1, 2R + 1)`` float32 window ``window[c, v, u]``
of cell ``(x + u - R, y + v - R)`` (its own cell at the centre ``[R, R]``, rows downwards as
on the map), ``R`` the ``view`` option; in a voxel world a robot at ``(x, y, z)`` sees the
``(C, S, S, S)`` window ``window[c, w, v, u]`` of voxel ``(x + u - R, y + v - R, z + w - R)``.
Channels (:data:`CHANNELS`):

=====  ============  =====================================================================
index  name          value
=====  ============  =====================================================================
0      ``walls``     1 on a known obstacle (believed blocked, no mover seen on it), and off the grid
1      ``unknown``   1 on a cell no robot has sensed (always 0 with full knowledge)
2      ``robots``    1 on a cell another robot stands on (every robot's cell is shared)
3      ``movers``    1 where the swarm last saw a moving obstacle (believed blocked, a mover seen there)
4      ``field``     ``(d(robot) - d(cell)) / (R sqrt D)`` clipped to [-1, 1]: positive towards the goal;
                     ``d`` the goal distance on the known map; -1 on cells it cannot reach and off the grid
=====  ============  =====================================================================

The ``vector`` is ``2 D`` float32 (4 in 2D, 6 in 3D): the goal cell's offset
``(gx - x, gy - y) / max(H, W)`` (``(gx - x, gy - y, gz - z) / max(X, Y, Z)``) and the field's
direction, the unit vector towards the neighbour of least ``d`` (no corner cut: every cell of
the box the move spans reachable; 0 when no neighbour is nearer the goal).

Layouts (the ``observation`` option): ``dict``, a ``Dict(window=Box(C, S, S), vector=Box(4))``;
``flat``, one ``Box(C * S * S + 4)``: the window flattened in C order (channel, row, column),
then the vector. The windows of every robot are gathered in one compiled pass for either
dimension (:func:`swarmpath.kernels.env_windows.gather_windows`), equal to :func:`windows_reference`.

:func:`global_state` is the centralised critic's view: ``(6, H, W)`` (``(6, Z, Y, X)``) float32,
channels 0-3 as above over the whole map, 4 the known-map distance ``d / max finite d`` (1 where
infinite), 5 the goal region. In the tasks with own goals (``mapf``, ``lifelong``) the ``field``
channel and the vector read the robot's own goal distance and goal cell; channel 4 of the state
holds, at each robot's cell, its own goal distance over the largest of them, and channel 5 every
robot's goal cell.
"""

from __future__ import annotations

import itertools

import numpy as np
from gymnasium import spaces

from ..kernels.env_moves import MOVED
from ..kernels.env_windows import CHANNELS as _C
from ..kernels.env_windows import gather_windows, mark_moves, refresh_planes, window_tables

#: The window's channels, in order.
CHANNELS = ("walls", "unknown", "robots", "movers", "field")
assert len(CHANNELS) == _C
#: Channels of :func:`global_state`.
STATE_CHANNELS = ("walls", "unknown", "robots", "movers", "distance", "goal")


def window_side(view: int) -> int:
    return 2 * int(view) + 1


def vector_length(dims: int = 2) -> int:
    """Length of the vector part in a world of ``dims`` dimensions (the goal's offset and the
    field's direction: 4 in 2D, 6 in 3D)."""
    return 2 * int(dims)


def observation_shapes(view: int, dims: int = 2) -> tuple[tuple[int, ...], int]:
    """``(window shape, vector length)`` of one robot: ``(C, S, S)`` in 2D, ``(C, S, S, S)`` in 3D."""
    s = window_side(view)
    return (len(CHANNELS), *([s] * int(dims))), vector_length(dims)


def observation_space(view: int, layout: str, dims: int = 2) -> spaces.Space:
    """The space of one robot's observation (in a world of ``dims`` dimensions)."""
    shape, k = observation_shapes(view, dims)
    window = spaces.Box(-1.0, 1.0, shape, np.float32)
    vector = spaces.Box(-1.0, 1.0, (k,), np.float32)
    if layout == "dict":
        return spaces.Dict({"window": window, "vector": vector})
    return spaces.Box(-1.0, 1.0, (int(np.prod(shape)) + k,), np.float32)


def state_space(shape: tuple[int, ...]) -> spaces.Box:
    return spaces.Box(-1.0, 1.0, (len(STATE_CHANNELS), *shape), np.float32)


class Planes:
    """The map's channels of every window as float32 planes padded by ``R`` cells, and the padded
    goal distance (float32 on a grid, float64 in a volume): built once, then rewritten only at the
    cells that changed (what a robot sensed, what a mover or a repair touched, where robots
    moved). Kept by the core (:meth:`swarmpath.env.core.SwarmCore.window_planes`); the flat
    views and the :class:`~swarmpath.kernels.env_windows.WindowTables` are what the kernels read."""

    def __init__(self, core):
        r = self.r = int(core.options.view)
        self.shape = core.shape
        padded = tuple(n + 2 * r for n in core.shape)
        self.inner = tuple(slice(r, r + n) for n in core.shape)
        self.walls = np.ones(padded, dtype=np.float32)
        self.unknown = np.zeros_like(self.walls)
        self.robots = np.zeros_like(self.walls)
        self.movers = np.zeros_like(self.walls)
        self.dist = np.full(padded, np.inf, dtype=np.float32 if core.dims == 2 else np.float64)
        self.tables = window_tables(core.shape, r)
        self.window, self.vector = observation_shapes(r, core.dims)
        self.size = int(np.prod(self.window))
        #: the planes flat (views): walls, unknown, robots, movers, and the distance as one row ``(1, P)``
        self.flat = (*(a.reshape(-1) for a in (self.walls, self.unknown, self.robots, self.movers)),
                     self.dist.reshape(1, -1))
        self._sizes = np.array(core.shape[::-1], dtype=np.int64)
        self.sparse = core.all_known and core.local is None
        self.refresh(core, None)
        self.robots.reshape(-1)[(core.positions + r) @ self.tables.pstrides] = 1.0

    def refresh(self, core, flat: np.ndarray | None) -> None:
        """Rewrite the map's channels at flat cells ``flat`` (None: everywhere)."""
        if flat is None:
            inner = self.inner
            known = core.known
            believed = core.believed_blocked & known
            seen = core.mover_seen
            self.walls[inner] = believed & ~seen
            self.unknown[inner] = ~known
            self.movers[inner] = believed & seen
            self.dist[inner] = core.distance
            return
        flat = np.ascontiguousarray(flat, dtype=np.int64)
        if flat.size:
            w, u, _, m, d = self.flat
            refresh_planes(w, u, m, d[0], self.r, self.tables.pstrides, self._sizes, flat, core._known, core.all_known,
                           core._believed, core._mover_seen, core.distance.reshape(-1))

    def move(self, before: np.ndarray, after: np.ndarray, outcome: np.ndarray) -> None:
        """The robots whose ``outcome`` is ``MOVED`` went from cells ``before`` to ``after`` ``(n, D)``."""
        mark_moves(self.flat[2], self.r, self.tables.pstrides, before, after, outcome, MOVED)


def observe_all(core, out: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Every robot's window ``(n, C, S, S)`` and vector ``(n, 4)`` (float32), in one pass; in a
    voxel world ``(n, C, S, S, S)`` and ``(n, 6)``.

    With ``out`` (float32 ``(n, C * S**D + 2 D)``, C-contiguous) the flat layout is written into
    it; the two returned arrays are views of it."""
    n = core.n
    p = core.window_planes()
    size = p.size
    if out is None:
        out = np.empty((n, size + p.vector), dtype=np.float32)
    win = out[:, :size].reshape(n, *p.window)
    vec = out[:, size:]
    walls, unknown, robots, movers, dist = p.flat
    gather_windows(core.positions, p.r, walls, unknown, robots, movers,
                   core.goal_distances.flat if core.own_goals else dist, core.slot, core.goals, out, p.sparse, *p.tables)
    return win, vec


def windows_reference(core) -> tuple[np.ndarray, np.ndarray]:
    """:func:`observe_all` with numpy padding and fancy indexing (the tests' reference)."""
    r = int(core.options.view)
    s = window_side(r)
    dims = core.dims
    known = core.known
    believed = core.believed_blocked & known
    seen = core.mover_seen
    pos = core.positions
    n = len(pos)
    # every robot's goal distance (as the planes keep it): the shared one, or its own
    inner = tuple(slice(r, r + k) for k in core.shape)
    ds = (np.stack([core.goal_distances.planes[(i, *inner)] for i in range(n)]) if core.own_goals
          else np.broadcast_to(core.distance.astype(np.float32 if dims == 2 else np.float64), (n, *core.shape)))
    dp = np.pad(ds, ((0, 0), *[(r, r)] * dims), constant_values=np.inf)
    # the padded index of every window cell, by axis in array order: (n, S, ..., S) each
    off = np.arange(s)
    idx = tuple(pos[:, dims - 1 - a].reshape(-1, *[1] * dims) + off.reshape([s if b == a else 1 for b in range(dims)])
                for a in range(dims))
    rows = np.arange(n).reshape(-1, *[1] * dims)
    centre = tuple(pos[:, ::-1].T + r)
    d0 = dp[(np.arange(n), *centre)].astype(np.float32).reshape(-1, *[1] * dims)
    dc = dp[(rows, *idx)].astype(np.float32)
    with np.errstate(invalid="ignore"):
        field = np.clip((d0 - dc) * np.float32(1.0 / (r * np.sqrt(dims))), -1.0, 1.0)
    field = np.where(np.isinf(dc) | np.isinf(d0), -1.0, field)
    occ = np.pad(core.occ.reshape(core.shape), r, constant_values=-1)[idx]
    robots = (occ >= 0) & (occ != rows)

    def plane(a, value):
        return np.pad(a.astype(np.float32), r, constant_values=value)[idx]

    win = np.stack([plane(believed & ~seen, 1.0), plane(~known, 0.0), robots, plane(believed & seen, 0.0), field],
                   axis=1).astype(np.float32)
    vec = np.zeros((n, vector_length(dims)), dtype=np.float32)
    vec[:, :dims] = (core.goals - pos) / max(core.shape)
    moves = core.moves
    for i, p in enumerate(pos.tolist()):
        d = dp[i]
        here = tuple(c + r for c in p[::-1])
        best, bm = d[here], 0
        for m in range(1, len(moves)):
            axes = np.flatnonzero(moves[m])
            # every cell of the box the move spans at a finite distance (no corner cut)
            box = [np.where(np.isin(np.arange(dims), sub), moves[m], 0) for k in range(1, len(axes) + 1)
                   for sub in itertools.combinations(axes, k)]
            if any(np.isinf(d[tuple(c + r for c in (np.array(p) + b)[::-1])]) for b in box):
                continue
            t = d[tuple(c + r for c in (np.array(p) + moves[m])[::-1])]
            if t < best:
                best, bm = t, m
        if bm:
            vec[i, dims:] = moves[bm] / np.linalg.norm(moves[bm])
    return win, vec


def global_state(core) -> np.ndarray:
    """The ``(6, H, W)`` float32 state of the whole swarm (module docstring); ``(6, Z, Y, X)`` in a voxel world."""
    known = core.known
    believed = core.believed_blocked & known
    seen = core.mover_seen
    out = np.zeros((len(STATE_CHANNELS), *core.shape), dtype=np.float32)
    out[0] = believed & ~seen
    out[1] = ~known
    out[2].reshape(-1)[core.flat()] = 1.0
    out[3] = believed & seen
    if core.own_goals:  # at every robot's cell its own goal distance; the robots' goal cells
        d = core.goal_distances.at(core.positions).astype(np.float64)
        finite = np.isfinite(d)
        top = float(d[finite].max()) if finite.any() else 1.0
        out[4].reshape(-1)[core.flat()] = np.where(finite, d / max(top, 1e-12), 1.0)
        out[5].reshape(-1)[core.flat(core.goals)] = 1.0
        return out
    d = core.distance
    finite = np.isfinite(d)
    top = float(d[finite].max()) if finite.any() else 1.0
    out[4] = np.where(finite, d / max(top, 1e-12), 1.0)
    out[5] = core.goal_mask
    return out
