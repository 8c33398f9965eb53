"""What each robot observes: an egocentric window of the known map, and the goal's direction.

A robot at cell ``(x, y)`` sees the ``(C, 2R + 1, 2R + 1)`` float32 window ``window[c, v, u]``
of cell ``(x + u - R, y + v - R)`` (its own cell at the centre ``[R, R]``, rows downwards as
on the map), ``R`` the ``view`` option. Channels (:data:`CHANNELS`):

=====  ============  =====================================================================
index  name          value
=====  ============  =====================================================================
0      ``walls``     1 on a known obstacle (believed blocked, no mover seen on it), and off the grid
1      ``unknown``   1 on a cell no robot has sensed (always 0 with full knowledge)
2      ``robots``    1 on a cell another robot stands on (every robot's cell is shared)
3      ``movers``    1 where the swarm last saw a moving obstacle (believed blocked, a mover seen there)
4      ``field``     ``(d(robot) - d(cell)) / (R sqrt 2)`` clipped to [-1, 1]: positive towards the goal;
                     ``d`` the goal distance on the known map; -1 on cells it cannot reach and off the grid
=====  ============  =====================================================================

The ``vector`` is 4 float32: the goal cell's offset ``(gx - x, gy - y) / max(H, W)`` and the
field's direction, the unit vector ``(dx, dy)`` towards the neighbour of least ``d`` (no corner
cut; ``(0, 0)`` when no neighbour is nearer the goal).

Layouts (the ``observation`` option): ``dict``, a ``Dict(window=Box(C, S, S), vector=Box(4))``;
``flat``, one ``Box(C * S * S + 4)``: the window flattened in C order (channel, row, column),
then the vector. The windows of every robot are gathered in one compiled pass
(:func:`swarmpath.kernels.env_windows.gather_windows`), equal to :func:`windows_reference`.

:func:`global_state` is the centralised critic's view: ``(6, H, W)`` float32, channels 0-3 as
above over the whole map, 4 the known-map distance ``d / max finite d`` (1 where infinite),
5 the goal region. In the tasks with own goals (``mapf``, ``lifelong``) the ``field`` channel and
the vector read the robot's own goal distance and goal cell; channel 4 of the state holds, at
each robot's cell, its own goal distance over the largest of them, and channel 5 every robot's
goal cell.
"""

from __future__ import annotations

import numpy as np
from gymnasium import spaces

from ..kernels.env_moves import MOVED
from ..kernels.env_windows import CHANNELS as _C
from ..kernels.env_windows import gather_windows, mark_moves, refresh_planes

#: The window's channels, in order.
CHANNELS = ("walls", "unknown", "robots", "movers", "field")
assert len(CHANNELS) == _C
#: Length of the vector part.
VECTOR = 4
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
    goal distance: built once, then rewritten only at the cells that changed (what a robot
    sensed, what a mover or a repair touched, where robots moved). Kept by the core
    (:meth:`swarmpath.env.core.SwarmCore.window_planes`)."""

    def __init__(self, core):
        r = self.r = int(core.options.view)
        h, w = self.shape = core.shape
        self.walls = np.ones((h + 2 * r, w + 2 * r), dtype=np.float32)
        self.unknown = np.zeros_like(self.walls)
        self.robots = np.zeros_like(self.walls)
        self.movers = np.zeros_like(self.walls)
        self.dist = np.full(self.walls.shape, np.inf, dtype=np.float32)
        self.sparse = core.all_known and core.local is None
        self.refresh(core, None)
        pos = core.positions
        self.robots[pos[:, 1] + r, pos[:, 0] + r] = 1.0

    def refresh(self, core, flat: np.ndarray | None) -> None:
        """Rewrite the map's channels at flat cells ``flat`` (None: everywhere)."""
        r = self.r
        h, w = self.shape
        if flat is None:
            inner = (slice(r, r + h), slice(r, r + w))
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
            refresh_planes(self.walls, self.unknown, self.movers, self.dist, r, flat, core._known, core.all_known,
                           core._believed, core._mover_seen, core.distance.reshape(-1))

    def move(self, before: np.ndarray, after: np.ndarray, outcome: np.ndarray) -> None:
        """The robots whose ``outcome`` is ``MOVED`` went from cells ``before`` to ``after`` ``(n, 2)``."""
        mark_moves(self.robots, self.r, before, after, outcome, MOVED)


def observe_all(core, out: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Every robot's window ``(n, C, S, S)`` and vector ``(n, 4)`` (float32), in one pass.

    With ``out`` (float32 ``(n, C * S * S + 4)``, C-contiguous) the flat layout is written into
    it; the two returned arrays are views of it. In a voxel world: ``(n, C, S, S, S)`` and ``(n, 6)``
    (:meth:`swarmpath.env.volume.VolumeCore.observe`)."""
    if core.dims != 2:
        return core.observe(out)
    n = core.n
    s = window_side(core.options.view)
    size = len(CHANNELS) * s * s
    if out is None:
        out = np.empty((n, size + VECTOR), dtype=np.float32)
    win = out[:, :size].reshape(n, len(CHANNELS), s, s)
    vec = out[:, size:]
    p = core.window_planes()
    dists = core.goal_distances.planes if core.own_goals else p.dist[None]
    gather_windows(core.positions, p.r, p.walls, p.unknown, p.robots, p.movers, dists, core.slot, core.goals, out,
                   p.sparse)
    return win, vec


def windows_reference(core) -> tuple[np.ndarray, np.ndarray]:
    """:func:`observe_all` with numpy padding and fancy indexing (the tests' reference)."""
    r = int(core.options.view)
    s = window_side(r)
    h, w = core.shape
    known = core.known
    believed = core.believed_blocked & known
    seen = core.mover_seen
    occ = core.occ.reshape(h, w)
    d = core.distance

    def pad(a, value):
        return np.pad(a, r, constant_values=value)

    walls = pad((believed & ~seen).astype(np.float32), 1.0)
    unknown = pad((~known).astype(np.float32), 0.0)
    movers = pad((believed & seen).astype(np.float32), 0.0)
    occp = pad(occ, -1)
    pos = core.positions
    n = len(pos)
    # every robot's goal distance (float32, as the planes keep it): the shared one, or its own
    ds = (np.stack([core.goal_distances.planes[i, r:r + h, r:r + w] for i in range(n)]) if core.own_goals
          else np.broadcast_to(d.astype(np.float32), (n, h, w)))
    dp = np.pad(ds, ((0, 0), (r, r), (r, r)), constant_values=np.inf)
    off = np.arange(s)
    ys = pos[:, 1, None, None] + off[None, :, None]  # padded rows of each window
    xs = pos[:, 0, None, None] + off[None, None, :]
    rows = np.arange(n)
    d0 = ds[rows, pos[:, 1], pos[:, 0]][:, None, None]
    dc = dp[rows[:, None, None], ys, xs]
    with np.errstate(invalid="ignore"):
        field = np.clip((d0 - dc) * np.float32(1.0 / (r * np.sqrt(2.0))), -1.0, 1.0)
    field = np.where(np.isinf(dc) | np.isinf(d0), -1.0, field)
    robots = (occp[ys, xs] >= 0) & (occp[ys, xs] != np.arange(len(pos))[:, None, None])
    win = np.stack([walls[ys, xs], unknown[ys, xs], robots, movers[ys, xs], field], axis=1).astype(np.float32)
    big = max(h, w)
    vec = np.zeros((len(pos), VECTOR), dtype=np.float32)
    vec[:, 0] = (core.goals[:, 0] - pos[:, 0]) / big
    vec[:, 1] = (core.goals[:, 1] - pos[:, 1]) / big
    from ..cells import MOVES

    for i, (x, y) in enumerate(pos.tolist()):
        d = ds[i]
        best, bm = d[y, x], 0
        for m in range(1, 9):
            dx, dy = MOVES[m]
            px, py = x + dx, y + dy
            if not (0 <= px < w and 0 <= py < h):
                continue
            if dx and dy and (np.isinf(d[y, px]) or np.isinf(d[py, x])):
                continue
            if d[py, px] < best:
                best, bm = d[py, px], m
        if bm:
            v = MOVES[bm] / np.hypot(*MOVES[bm])
            vec[i, 2:] = v
    return win, vec


def global_state(core) -> np.ndarray:
    """The ``(6, H, W)`` float32 state of the whole swarm (module docstring); ``(6, Z, Y, X)`` in a voxel world."""
    if core.dims != 2:
        return core.state()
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
        out[5][core.goals[:, 1], core.goals[:, 0]] = 1.0
        return out
    d = core.distance
    finite = np.isfinite(d)
    top = float(d[finite].max()) if finite.any() else 1.0
    out[4] = np.where(finite, d / max(top, 1e-12), 1.0)
    out[5] = core.goal_mask
    return out
