"""What the robots of an episode are asked to do, and how well they did it.

Tasks (the ``task`` option, :data:`TASKS`):

``swarm``
    Every robot goes to the one goal region of the problem (the paper's problem).
``mapf``
    Multi-agent path finding: robot ``i`` has its own start cell and its own goal cell,
    drawn from the episode's seed (:func:`draw_cells`); it arrives when it stands on its goal
    cell. The motion rules are the simulator's (no shared cell, no swap, no crossing, no
    corner cutting).
``lifelong``
    As ``mapf``, but a robot that reaches its goal is given a new one (drawn from the
    episode's stream, in robot order), and the episode only ends at its step limit.

:class:`GoalDistances` keeps each robot's goal distance for the tasks with own goals;
:func:`episode_metrics` measures an episode: ``isr``, ``csr``, ``soc``, ``makespan`` and, in
``lifelong``, ``throughput``.
"""

from __future__ import annotations

import math

import numpy as np
from scipy import ndimage

from ..errors import InputError
from ..search.geodesic import geodesic_distance

#: The tasks an environment can pose.
TASKS = ("swarm", "mapf", "lifelong")
#: Tasks in which every robot has its own goal cell.
OWN_GOALS = ("mapf", "lifelong")
#: ``spawn_key`` of the streams drawn from an episode's seed for the starts and goals.
TASK_STREAM = 28


def task_rng(seed: int) -> np.random.Generator:
    """The generator of an episode's starts and goals: a child stream of ``seed``
    (independent of the movers' stream, which the same seed sets)."""
    return np.random.default_rng(np.random.SeedSequence(int(seed), spawn_key=(TASK_STREAM,)))


def largest_region(blocked: np.ndarray) -> np.ndarray:
    """bool ``(H, W)`` (or ``(Z, Y, X)``): the largest set of free cells a robot can move between.

    Moves never cut a corner, so a diagonal move needs the cells beside it free: the regions
    are the face-connected (4 in 2D, 6 in 3D) components of the free cells."""
    labels, count = ndimage.label(~np.asarray(blocked, dtype=bool))
    if count == 0:
        return np.zeros(blocked.shape, dtype=bool)
    sizes = np.bincount(labels.reshape(-1))[1:]
    return labels == 1 + int(np.argmax(sizes))


def draw_cells(region: np.ndarray, n: int, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """``(starts, goals)``, int64 ``(n, 2)`` cells ``(x, y)`` of ``region`` (``(n, 3)`` voxels ``(x, y, z)``
    of a voxel region ``(Z, Y, X)``): the starts distinct,
    the goals distinct, no robot's goal its own start.

    Raises :class:`~swarmpath.errors.InputError` (field ``robots``) when the region has fewer
    than ``n + 1`` cells."""
    flat = np.flatnonzero(region.reshape(-1))
    if len(flat) < n + 1:
        raise InputError(f"at most {len(flat) - 1} robots fit the largest free region of this map "
                         f"({len(flat)} cells), got {n}", field="robots")
    starts = rng.choice(flat, size=n, replace=False)
    goals = rng.choice(flat, size=n, replace=False)
    same = np.flatnonzero(goals == starts)
    while len(same):  # swap a goal equal to its own start with another robot's goal
        i = int(same[0])
        j = (i + 1 + int(rng.integers(n - 1))) % n if n > 1 else i
        if n == 1:
            goals[i] = flat[(int(np.searchsorted(flat, starts[i])) + 1) % len(flat)]
        else:
            goals[i], goals[j] = goals[j], goals[i]
        same = np.flatnonzero(goals == starts)

    def to_cells(f):  # (x, y) or (x, y, z): the flat index's axes, last first
        return np.stack(np.unravel_index(f, region.shape)[::-1], axis=1).astype(np.int64)

    return to_cells(starts), to_cells(goals)


def draw_goal(region_flat: np.ndarray, shape: tuple[int, ...], here: np.ndarray, rng: np.random.Generator
              ) -> np.ndarray:
    """A new goal cell ``(x, y)`` (voxel ``(x, y, z)``) of a grid of ``shape`` drawn uniformly from
    ``region_flat`` (flat indices), not ``here``."""
    f = int(np.ravel_multi_index(tuple(int(c) for c in here[::-1]), shape))
    while True:
        g = int(region_flat[rng.integers(len(region_flat))])
        if g != f:
            return np.array(np.unravel_index(g, shape)[::-1], dtype=np.int64)


class GoalDistances:
    """Each robot's goal distance ``(n, H + 2R, W + 2R)`` (``(n, Z + 2R, Y + 2R, X + 2R)`` in a
    volume), padded by ``R`` with inf: what the rewards and the observation windows read (row
    ``i`` is robot ``i``'s). float32 on a grid, float64 in a volume.

    Parameters
    ----------
    blocked : bool (H, W) or (Z, Y, X)
    goals : int64 (n, D)
        Goal cells ``(x, y)`` or voxels ``(x, y, z)``.
    r : int
        The padding, the observation window's radius.
    """

    def __init__(self, blocked: np.ndarray, goals: np.ndarray, r: int):
        self.blocked = np.asarray(blocked, dtype=bool)
        self.r = int(r)
        self.inner = tuple(slice(self.r, self.r + n) for n in self.blocked.shape)
        dtype = np.float32 if self.blocked.ndim == 2 else np.float64
        shape = tuple(n + 2 * self.r for n in self.blocked.shape)
        self.planes = np.full((len(goals), *shape), np.inf, dtype=dtype)
        #: the planes flat ``(n, P)`` (a view), and their flat strides, x first
        self.flat = self.planes.reshape(len(goals), -1)
        self.strides = np.cumprod([1, *shape[:0:-1]]).astype(np.int64)
        for i, g in enumerate(goals):
            self.assign(i, g)

    def assign(self, i: int, goal: np.ndarray) -> None:
        """Robot ``i``'s goal is now ``goal`` ``(x, y)`` or ``(x, y, z)``."""
        self.planes[(i, *self.inner)] = geodesic_distance(self.blocked, tuple(int(c) for c in goal))

    def at(self, cells: np.ndarray) -> np.ndarray:
        """``(n,)``: robot ``i``'s goal distance at ``cells[i]``."""
        return self.planes[(np.arange(len(cells)), *(cells[:, ::-1] + self.r).T)]


def default_own_step_limit(task: str, shape: tuple[int, ...], start_distances: np.ndarray) -> int:
    """The step limit of a task with own goals: ``mapf`` three times the longest start-goal
    distance and at least 64; ``lifelong`` four times the sum of the sides (``4 (W + H)``)."""
    if task == "lifelong":
        return 4 * sum(shape)
    finite = start_distances[np.isfinite(start_distances)]
    longest = float(finite.max()) if finite.size else 0.0
    return max(64, int(math.ceil(3 * longest)))


def episode_metrics(task: str, t: int, success: np.ndarray, cost: np.ndarray, goals_reached: int = 0) -> dict:
    """The figures of an episode of ``t`` steps.

    Parameters
    ----------
    task : str
    t : int
        Steps taken.
    success : bool (n,)
        ``swarm`` and ``mapf``: the robot is in its goal region (parked there, or standing on
        its goal cell) at the end; ``lifelong``: it reached at least one goal.
    cost : int (n,)
        Steps until the robot last entered its goal region and stayed (``lifelong``: until its
        first goal), ``t`` for a robot without success.
    goals_reached : int
        ``lifelong``: goals reached by all robots together.

    Returns
    -------
    dict
        ``isr`` (the share of robots with success), ``csr`` (1.0 when every robot has it,
        else 0.0), ``soc`` (the sum of costs), ``makespan`` (the largest cost), ``steps``;
        ``lifelong`` adds ``throughput``, goals reached per step.

    Examples
    --------
    >>> episode_metrics("mapf", 10, np.array([True, False]), np.array([4, 10]))
    {'isr': 0.5, 'csr': 0.0, 'soc': 14, 'makespan': 10, 'steps': 10}
    """
    n = len(success)
    out = {"isr": float(success.mean()) if n else 0.0, "csr": float(bool(success.all())),
           "soc": int(cost.sum()), "makespan": int(cost.max()) if n else 0, "steps": int(t)}
    if task == "lifelong":
        out["throughput"] = goals_reached / t if t else 0.0
        out["goals_reached"] = int(goals_reached)
    return out
