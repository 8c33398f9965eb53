"""Random walkers in a voxel world: moving obstacles of one voxel each.

The voxel form of :class:`swarmpath.world.movers.RandomWalker` (``--movers K`` in a voxel
world), with the 2D walkers' rule on the move table :data:`swarmpath.cells.MOVES3`: once a
step, after the robots moved, each walker in index order draws one number from the movers'
own generator and takes, uniformly, one of its legal moves (staying put included). A move is
legal when every voxel of its box is inside the volume and free on the true map (no corner
or edge cut), no robot holds its target after the robots' move, and it meets no robot's move
of this step (two unit moves meet, swap or cross, exactly when their doubled midpoints
``p + q`` coincide). Walkers do not block one another (two may cover one voxel), so they
never deadlock among themselves. A module of its own: the 2D movers' kernel
(:mod:`swarmpath.kernels.movers`) moves footprints of cells on tracks and unrolls the 8 moves.
"""

from __future__ import annotations

import numpy as np

from ..cells import MOVES3
from ..errors import InputError

_AXES = (MOVES3 != 0).sum(axis=1)


def random_walkers3(k: int, blocked: np.ndarray, avoid, rng: np.random.Generator, *, margin: int = 2) -> np.ndarray:
    """int64 ``(k, 3)``: ``k`` distinct free voxels ``(x, y, z)`` farther than ``margin`` voxels
    (Chebyshev) from every voxel of ``avoid`` ``(n, 3)``, every such voxel equally likely.

    >>> random_walkers3(2, np.zeros((5, 5, 5), bool), [(0, 0, 0)], np.random.default_rng(1)).shape
    (2, 3)
    """
    if isinstance(k, bool) or not isinstance(k, (int, np.integer)) or k < 0:
        raise InputError(f"must be an integer >= 0, got {k!r}", field="movers")
    near = np.asarray(blocked, dtype=bool).copy()
    for x, y, z in np.asarray(avoid, dtype=np.int64).reshape(-1, 3).tolist():
        near[max(z - margin, 0):z + margin + 1, max(y - margin, 0):y + margin + 1, max(x - margin, 0):x + margin + 1] = True
    free = np.argwhere(~near)[:, ::-1]
    if k > len(free):
        raise InputError(f"only {len(free)} free voxels lie more than {margin} voxels from the start and the goal; "
                         f"asked for {k} random walkers", field="movers")
    picked = np.sort(rng.choice(len(free), size=int(k), replace=False)) if k else np.zeros(0, dtype=np.int64)
    return free[picked].astype(np.int64)


class VoxelWalkers:
    """Random walkers on the true map ``blocked`` ``(Z, Y, X)`` from ``cells`` ``(k, 3)``, drawing
    from ``rng`` (the movers' own generator). :attr:`cells` is where they are now."""

    def __init__(self, cells: np.ndarray, blocked: np.ndarray, rng: np.random.Generator):
        self.blocked = np.asarray(blocked, dtype=bool)
        self.cells = np.asarray(cells, dtype=np.int64).reshape(-1, 3).copy()
        self.rng = rng
        zs, ys, xs = self.blocked.shape
        for c in self.cells.tolist():
            if not (0 <= c[0] < xs and 0 <= c[1] < ys and 0 <= c[2] < zs) or self.blocked[c[2], c[1], c[0]]:
                raise InputError(f"a random walker's voxel {tuple(c)} is not a free voxel", field="movers")

    @property
    def mask(self) -> np.ndarray:
        """bool ``(Z, Y, X)``: the voxels a walker covers now."""
        m = np.zeros(self.blocked.shape, dtype=bool)
        m[self.cells[:, 2], self.cells[:, 1], self.cells[:, 0]] = True
        return m

    def _box_free(self, c, d) -> bool:
        zs, ys, xs = self.blocked.shape
        for ez in {0, d[2]}:
            for ey in {0, d[1]}:
                for ex in {0, d[0]}:
                    x, y, z = c[0] + ex, c[1] + ey, c[2] + ez
                    if not (0 <= x < xs and 0 <= y < ys and 0 <= z < zs) or self.blocked[z, y, x]:
                        return False
        return True

    def step(self, robots_before: np.ndarray, robots_after: np.ndarray) -> int:
        """Every walker moves once around the robots' move ``robots_before -> robots_after`` ``(n, 3)``
        (module docstring); returns how many moved."""
        before = np.asarray(robots_before, dtype=np.int64).reshape(-1, 3)
        after = np.asarray(robots_after, dtype=np.int64).reshape(-1, 3)
        held = set(map(tuple, after.tolist()))
        meets = {tuple(m) for m, moved in zip((before + after).tolist(), (before != after).any(axis=1)) if moved}
        moved = 0
        for i in range(len(self.cells)):
            u = float(self.rng.random())
            c = self.cells[i].tolist()
            legal = [0]
            for m in range(1, len(MOVES3)):
                d = MOVES3[m].tolist()
                t = (c[0] + d[0], c[1] + d[1], c[2] + d[2])
                if t in held or (2 * c[0] + d[0], 2 * c[1] + d[1], 2 * c[2] + d[2]) in meets:
                    continue
                if self._box_free(c, d):
                    legal.append(m)
            m = legal[min(int(u * len(legal)), len(legal) - 1)]
            if m:
                self.cells[i] += MOVES3[m]
                moved += 1
        return moved
