"""The path (paper section 6, figure 7): the leaders' trail retraced into a solution.

The momentary leader's cell is recorded at every step (the *leaders' trail*).
Because leadership passes between robots, the trail itself can jump. The final
path is retraced from what the swarm explored: the shortest legal 8-connected
path from the start cell to the cell where the last leader ended that uses only
cells some robot occupied during the run.
"""

from __future__ import annotations

import numpy as np

from .cells import octile_length
from .kernels.paths import remove_loops, shortcut
from .search.geodesic import shortest_path, voxel_path


def retrace(visited: np.ndarray, start: tuple[int, ...], end: tuple[int, ...], blocked: np.ndarray) -> np.ndarray:
    """The shortest legal path ``(k, 2)`` of cells from ``start`` to ``end`` through
    ``visited`` cells (bool ``(H, W)``); diagonal moves may pass any cell that
    is not ``blocked``, as the robots' own moves do. In a volume, the path ``(k, 3)``
    of voxels, searched in the bounding box of the visited voxels (a path through them
    stays inside it).

    The visited cells of a run always connect the two (every robot's track is a
    legal path and the formation is connected), so an empty result means the
    inputs were inconsistent.

    >>> v = np.zeros((3, 3), bool); v[0, :] = True; v[1, 2] = True
    >>> retrace(v, (0, 0), (2, 1), np.zeros((3, 3), bool)).tolist()
    [[0, 0], [1, 0], [2, 1]]
    """
    if np.ndim(visited) == 3:
        return _retrace3(visited, start, end, blocked)
    path = shortest_path(visited, tuple(start), tuple(end), corners=~np.asarray(blocked, dtype=bool))
    if path is None:
        raise ValueError(f"no path from {start} to {end} through the visited cells")
    return path


def _retrace3(visited: np.ndarray, start, end, blocked: np.ndarray) -> np.ndarray:
    visited = np.asarray(visited, dtype=bool)
    zs, ys, xs = np.nonzero(visited)
    lo = np.array([xs.min(), ys.min(), zs.min()])
    hi = np.array([xs.max(), ys.max(), zs.max()]) + 1
    box = (slice(lo[2], hi[2]), slice(lo[1], hi[1]), slice(lo[0], hi[0]))
    path = voxel_path(~visited[box], tuple(np.asarray(start) - lo), tuple(np.asarray(end) - lo),
                      corners=~np.asarray(blocked)[box])
    if path is None:
        raise ValueError(f"no path from {start} to {end} through the visited voxels")
    return path + lo


def is_valid_path(path: np.ndarray, blocked: np.ndarray) -> bool:
    """True when ``path`` ``(k, 2)`` moves one cell at a time over free cells without cutting corners."""
    p = np.asarray(path, dtype=np.int64).reshape(-1, 2)
    h, w = blocked.shape
    if len(p) == 0:
        return False
    if (p[:, 0] < 0).any() or (p[:, 0] >= w).any() or (p[:, 1] < 0).any() or (p[:, 1] >= h).any():
        return False
    if blocked[p[:, 1], p[:, 0]].any():
        return False
    d = np.diff(p, axis=0)
    if (np.abs(d).max(axis=1, initial=0) != 1).any() if len(d) else False:
        return False
    diag = (d[:, 0] != 0) & (d[:, 1] != 0)
    a, b = p[:-1][diag], p[1:][diag]
    return not (blocked[a[:, 1], b[:, 0]].any() or blocked[b[:, 1], a[:, 0]].any())


def tidy(path: np.ndarray, blocked: np.ndarray, *, window: int = 64) -> np.ndarray:
    """A found path without its loops and pulled taut (:func:`~swarmpath.kernels.paths.remove_loops`,
    :func:`~swarmpath.kernels.paths.shortcut`): never longer, the same ends, every move legal.
    Not a shortest-path search: planners that may not search one may tidy their own paths.

    >>> b = np.zeros((3, 5), bool)
    >>> tidy(np.array([[0, 0], [1, 1], [2, 2], [3, 1], [4, 0]]), b).tolist()  # the dip is pulled straight
    [[0, 0], [1, 0], [2, 0], [3, 0], [4, 0]]
    """
    return shortcut(remove_loops(path, np.shape(blocked)), blocked, window=window)


__all__ = ["retrace", "is_valid_path", "path_length", "remove_loops", "shortcut", "tidy"]

path_length = octile_length
