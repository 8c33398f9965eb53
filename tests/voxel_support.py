"""Helpers the voxel-world tests share: random worlds, the legal-walk check, a stop after n checks."""

from __future__ import annotations

import numpy as np

from swarmpath.cells import MOVES3
from swarmpath.stop import Stop
from swarmpath.swarm.motion import legal_move_bits_reference

_INDEX = {tuple(m): k for k, m in enumerate(MOVES3.tolist())}


def random_world(seed: int, shape, density: float) -> np.ndarray:
    """A random blocked volume ``(Z, Y, X)`` with the first and the last voxel free."""
    b = np.random.default_rng(seed).random(shape) < density
    b[0, 0, 0] = False
    b[-1, -1, -1] = False
    return b


def legal_walk(b: np.ndarray, path: np.ndarray) -> bool:
    """Whether ``path`` ``(k, 3)`` moves one voxel a step, never staying, every move's box free."""
    bits = legal_move_bits_reference(b)
    for p, q in zip(path[:-1], path[1:]):
        m = _INDEX.get(tuple((q - p).tolist()))
        if m is None or m == 0 or not (int(bits[p[2], p[1], p[0]]) >> m) & 1:
            return False
    return True


class StopAfter(Stop):
    """A stop asked for at the ``n``-th check."""

    def __init__(self, n):
        super().__init__()
        self.n, self.checks = n, 0

    def check(self):
        self.checks += 1
        if self.checks >= self.n:
            self.cancel()
        super().check()
