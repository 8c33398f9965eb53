"""What the path planners ``ga`` and ``sa`` share: their route options, the problem as their
operators see it, and the result they return.

Both search over valid paths with the compiled operators of
:mod:`swarmpath.kernels.path_moves` (randomised greedy routes, segment
re-routing in a bounded window, crossover at a shared cell, tidying); this
module is their Python side:

* :class:`RouteOptions`, the options of the operators (both planners' options
  derive from it);
* :func:`path_task`, the problem as the operators see it (a
  :class:`~swarmpath.kernels.path_moves.Scratch` over the grid, the start and
  goal cells, the free cells connected to the start, from which waypoints are
  drawn);
* :class:`Stream`, the caller's generator lent to the kernels and its state
  written back;
* :func:`finish`, the :class:`~swarmpath.planners.base.PlanResult` of a path.

Nothing here searches shortest paths: the connected cells come from
:func:`swarmpath.problem.reachable_cells` (a labelling of the 4-connected free
cells, no distances), and the goal distance of the problem is never asked for
(the planners have ``knowledge="grid"``).
"""

from __future__ import annotations

import time
from collections.abc import Iterable
from dataclasses import dataclass
from typing import Literal

import numpy as np
from pydantic import Field

from ..kernels import path_moves as kp
from ..kernels import flat_path_moves as kv
from ..kernels.rng import RngLink
from ..problem import Problem, reachable_cells
from .base import APPROXIMATE, SOLVED, PlanResult, failed
from .options import PlannerOptions

#: Draws at most to find a free waypoint in a box.
WAYPOINT_TRIES = 16


class RouteOptions(PlannerOptions):
    """The options of the path operators (:mod:`swarmpath.kernels.path_moves`), shared by ``ga`` and ``sa``."""

    noise: float = Field(0.5, ge=0, le=10,
                         description="Randomness of the greedy routes: a cell's key is its octile distance to the "
                                     "target times 1 + noise u, u uniform in [0, 1) (0: plain greedy best-first "
                                     "search; larger spreads the routes wider).")
    window: int = Field(32, ge=2, le=1_000_000,
                        description="Largest segment a move re-routes, steps along the path (longer "
                                    "moves reach further, at more cost).")
    spans: Literal["uniform", "log"] = Field(
        "uniform", description="How a move's segment length is drawn in 2..window: uniform, or log-uniform "
                               "(as many short as long moves per doubling of the length).")
    margin: int = Field(8, ge=0, le=1_000_000,
                        description="A re-routed segment's waypoint and new route stay in its bounding box grown "
                                    "by margin + margin_per_step * (segment steps) cells: the bounded window.")
    margin_per_step: float = Field(0.0, ge=0, le=100,
                                   description="Cells of margin added per step of the re-routed segment (long "
                                               "segments get room to pass an obstacle on its other side).")
    tidy_window: int = Field(64, ge=2, le=100_000,
                             description="Cells looked ahead when a re-routed part is pulled taut "
                                         "(swarmpath.path.tidy's default; a new first path always uses 64).")

    def move_args(self) -> tuple:
        """The arguments of :func:`~swarmpath.kernels.path_moves.reroute` after the path, in order."""
        return (self.window, self.spans == "log", self.margin, self.margin_per_step, self.noise, self.tidy_window,
                WAYPOINT_TRIES)


@dataclass(frozen=True)
class PathTask:
    """A problem as the path operators see it.

    Attributes
    ----------
    scratch : Scratch
        The operators' working arrays over the grid; its region is the free
        cells connected to the start, its goal the cells within the goal
        tolerance (lengths are measured up to the first of them).
    start, goal : tuple of int
        The start cell (``problem.start_point``) and the goal cell, ``(x, y)``.
    shape : tuple of int
        ``(H, W)`` of the grid.
    """

    scratch: kp.Scratch
    start: tuple[int, int]
    goal: tuple[int, int]
    shape: tuple[int, int]


def path_task(problem: Problem) -> PathTask | None:
    """The problem as the operators see it, or None when the goal is not connected to the start."""
    blocked = problem.grid.blocked
    start = tuple(int(v) for v in problem.start_point)
    goal = tuple(int(v) for v in problem.goal_cell)
    region = reachable_cells(blocked, start)
    if not region[goal[1], goal[0]]:
        return None
    return PathTask(kp.make_scratch(blocked, region, problem.goal_mask()), start, goal, blocked.shape)


class Stream:
    """The caller's generator as the kernels draw from it: ``with Stream(rng) as rs: kernel(rs, ...)``;
    on leaving, the generator's state is where the kernels left it (the same seed, the same draws)."""

    def __init__(self, rng: np.random.Generator):
        self._link = RngLink(rng)

    def __enter__(self):
        self.state = self._link.load()
        return self.state

    def __exit__(self, *exc) -> None:
        self._link.store(self.state)


def cell_counts(paths: Iterable[np.ndarray], shape: tuple[int, int]) -> np.ndarray:
    """float ``(H, W)``: how many of ``paths`` (each ``(k, 2)`` cells ``(x, y)``) pass each cell."""
    out = np.zeros(shape, dtype=np.float64)
    for p in paths:
        np.add.at(out, (p[:, 1], p[:, 0]), 1.0)
    return out


def unreachable(name: str, problem: Problem, parameters: dict, t0: float) -> PlanResult:
    """The failed result of a goal not connected to the start."""
    stats = {"iterations": 0, "evaluations": 0, "history": []}
    return failed(name, problem, "unreachable", parameters, stats=stats,
                  timings={"plan_s": time.perf_counter() - t0})


def finish(name: str, problem: Problem, path: np.ndarray, parameters: dict, *, stats: dict,
           layers: dict[str, np.ndarray], timings: dict[str, float]) -> PlanResult:
    """The result of a path found from the start to the goal cell.

    The path ends at its first cell within the goal tolerance (``solved``,
    reason ``goal``); with more moves than an explicit step limit of the problem
    it is cut there (``approximate``, reason ``step_limit``), as the robot
    walking it would stop. Without an explicit limit it is not cut: the default
    limit derives from the goal distance, which these planners may not see,
    and a path without loops has fewer moves than the grid has free cells.
    """
    path = np.asarray(path, dtype=np.int64).reshape(-1, problem.dims)
    mask = problem.goal_mask()
    hit = np.flatnonzero(mask[tuple(path[:, ::-1].T)])
    path = path[: int(hit[0]) + 1]
    status, reason = SOLVED, "goal"
    limit = problem.given_step_limit
    if limit is not None and len(path) - 1 > limit:
        path = path[: limit + 1]
        status, reason = APPROXIMATE, "step_limit"
    return PlanResult(planner=name, status=status, reason=reason, path=path, start=tuple(path[0]),
                      end=tuple(path[-1]), parameters=parameters, timings=timings, layers=layers, stats=stats)


@dataclass(frozen=True)
class VoxelTask:
    """A voxel problem as the operators on flat cells (:mod:`swarmpath.kernels.flat_path_moves`) see it.

    Attributes
    ----------
    scratch : FlatScratch
        Over the volume; its region the free voxels 6-connected to the start (a labelling, no
        distances), its goal the voxels within the goal tolerance.
    start, goal : int
        Flat padded indices of the start voxel and the goal voxel.
    dims : tuple of int
        ``(X, Y, Z)``.
    """

    scratch: kv.FlatScratch
    start: int
    goal: int
    dims: tuple[int, int, int]


def voxel_task(problem) -> VoxelTask | None:
    """The voxel ``problem`` (a :class:`~swarmpath.problem.Problem`) as the 3D operators see
    it, or None when the goal is not connected to the start."""
    from scipy import ndimage

    from ..search.geodesic import padded_index

    blocked = problem.grid.blocked
    zs, ys, xs = blocked.shape
    dims = (xs, ys, zs)
    sx, sy, sz = (int(v) for v in problem.start_cell)
    gx, gy, gz = (int(v) for v in problem.goal_cell)
    labels, _ = ndimage.label(~blocked)
    if labels[sz, sy, sx] == 0 or labels[gz, gy, gx] != labels[sz, sy, sx]:
        return None
    region = labels == labels[sz, sy, sx]
    scratch = kv.make_scratch(blocked, region, problem.goal_mask())
    return VoxelTask(scratch, padded_index((sx, sy, sz), dims), padded_index((gx, gy, gz), dims), dims)


def voxel_counts(paths: Iterable[np.ndarray], task: VoxelTask) -> np.ndarray:
    """float ``(Z, Y, X)``: how many of ``paths`` (flat padded indices) pass each voxel."""
    xs, ys, zs = task.dims
    out = np.zeros((zs + 2) * (ys + 2) * (xs + 2), dtype=np.float64)
    for p in paths:
        np.add.at(out, p, 1.0)
    return out.reshape(zs + 2, ys + 2, xs + 2)[1:-1, 1:-1, 1:-1].copy()


def voxel_finish(name: str, problem, task: VoxelTask, flat: np.ndarray, parameters: dict, *, stats: dict,
                 layers: dict[str, np.ndarray], timings: dict[str, float]) -> PlanResult:
    """:func:`finish` of a path of flat padded voxels (the 3D operators' paths)."""
    from ..search.geodesic import padded_cells

    return finish(name, problem, padded_cells(flat, task.dims), parameters, stats=stats, layers=layers,
                  timings=timings)
