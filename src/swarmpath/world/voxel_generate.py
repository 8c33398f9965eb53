"""Generated voxel worlds: the four families of the 3D benchmarks, from a seed.

Each generator takes a side ``n`` (voxels) and a ``np.random.Generator`` and returns
``(blocked, start, goal)``: a bool volume ``(n, n, n)`` indexed ``[z, y, x]`` and two
free voxels ``(x, y, z)`` that are connected (every family leaves a way through).

* ``cup``: an upturned cup (a cubic shell one voxel thick, one face open) around the
  start, opening away from the goal: the field's straight climb hits the cup's
  bottom, the way out leads away from the goal first (the 3D form of the 2D trap);
* ``floors``: horizontal floors stacked between a start below and a goal above, one
  hole in each, the holes on alternating sides;
* ``pillars``: random vertical pillars of random square section;
* ``blobs``: random solid spheres.

>>> import numpy as np
>>> b, s, g = generate_voxels("floors", 16, np.random.default_rng(0))
>>> b.shape, bool(b[s[2], s[1], s[0]]), bool(b[g[2], g[1], g[0]])
((16, 16, 16), False, False)
"""

from __future__ import annotations

import numpy as np

from ..errors import InputError

#: The families, in the order the benchmarks list them.
VOXEL_FAMILIES = ("cup", "floors", "pillars", "blobs")


def _clear(b: np.ndarray, cell, r: int = 1) -> None:
    x, y, z = cell
    b[max(z - r, 0):z + r + 1, max(y - r, 0):y + r + 1, max(x - r, 0):x + r + 1] = False


def cup(n: int, rng: np.random.Generator):
    """An upturned cup around the start, open on the side away from the goal (module notes)."""
    b = np.zeros((n, n, n), dtype=bool)
    r = max(2, n // 6 + int(rng.integers(0, max(n // 12, 1) + 1)))
    c = int(rng.integers(r + 2, n // 2))
    sx = sy = sz = c
    start = (sx, sy, sz)
    goal = (n - 1 - int(rng.integers(1, max(n // 8, 2))), n - 1 - int(rng.integers(1, max(n // 8, 2))),
            n - 1 - int(rng.integers(1, max(n // 8, 2))))
    lo, hi = c - r, c + r
    b[lo:hi + 1, lo:hi + 1, lo:hi + 1] = True
    b[lo + 1:hi, lo + 1:hi, lo + 1:hi] = False
    axis = int(rng.integers(0, 3))  # open the face on the low side of one axis: away from the goal
    sl = [slice(lo + 1, hi), slice(lo + 1, hi), slice(lo + 1, hi)]
    sl[2 - axis] = slice(lo, lo + 1)
    b[tuple(sl)] = False
    return b, start, goal


def floors(n: int, rng: np.random.Generator):
    """Floors stacked in ``z``, each with one hole, the holes on alternating sides in ``x``."""
    b = np.zeros((n, n, n), dtype=bool)
    gap = max(3, n // 5)
    hole = max(2, n // 8)
    side = int(rng.integers(0, 2))
    for k, z in enumerate(range(gap, n - 2, gap)):
        b[z] = True
        y0 = int(rng.integers(0, n - hole + 1))
        x0 = 0 if (k + side) % 2 == 0 else n - hole
        b[z, y0:y0 + hole, x0:x0 + hole] = False
    start = (n // 2, n // 2, 0)
    goal = (n // 2, n // 2, n - 1)
    if b[n - 1].any():
        b[n - 1] = False
    return b, start, goal


def pillars(n: int, rng: np.random.Generator, density: float = 0.15):
    """Vertical pillars of random square section 1..n/8 until ``density`` of the columns is covered."""
    b = np.zeros((n, n, n), dtype=bool)
    cover = np.zeros((n, n), dtype=bool)
    while cover.mean() < density:
        w = int(rng.integers(1, max(n // 8, 1) + 1))
        x, y = (int(v) for v in rng.integers(0, n - w + 1, size=2))
        cover[y:y + w, x:x + w] = True
    b[:] = cover[None]
    start, goal = (1, 1, int(rng.integers(0, n))), (n - 2, n - 2, int(rng.integers(0, n)))
    _clear(b, start)
    _clear(b, goal)
    return b, start, goal


def blobs(n: int, rng: np.random.Generator, density: float = 0.2):
    """Solid spheres of radius 1..n/6 at random centres until ``density`` of the volume is blocked."""
    b = np.zeros((n, n, n), dtype=bool)
    z, y, x = np.ogrid[:n, :n, :n]
    while b.mean() < density:
        r = float(rng.uniform(1, max(n / 6, 1.5)))
        cx, cy, cz = (float(v) for v in rng.uniform(0, n, size=3))
        b |= (x - cx) ** 2 + (y - cy) ** 2 + (z - cz) ** 2 <= r * r
    start, goal = (1, 1, 1), (n - 2, n - 2, n - 2)
    _clear(b, start)
    _clear(b, goal)
    return b, start, goal


_MAKERS = {"cup": cup, "floors": floors, "pillars": pillars, "blobs": blobs}


def generate_voxels(family: str, n: int, rng: np.random.Generator):
    """``(blocked, start, goal)`` of ``family`` with side ``n`` (>= 12), connected start and goal.

    A draw whose start and goal are not connected (rare: blobs) is redrawn from the same stream.
    """
    from scipy import ndimage

    if family not in _MAKERS:
        raise InputError(f"unknown voxel family {family!r}; allowed: {', '.join(VOXEL_FAMILIES)}", field="family")
    if not (isinstance(n, int) and 12 <= n <= 512):
        raise InputError(f"must be an integer 12..512, got {n!r}", field="size")
    for _ in range(100):
        b, s, g = _MAKERS[family](n, rng)
        labels, _ = ndimage.label(~b)
        if labels[s[2], s[1], s[0]] and labels[s[2], s[1], s[0]] == labels[g[2], g[1], g[0]]:
            return b, tuple(int(v) for v in s), tuple(int(v) for v in g)
    raise RuntimeError(f"no connected {family} world in 100 draws")  # pragma: no cover
