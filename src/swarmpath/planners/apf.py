"""The classic artificial potential field (Khatib 1986), with random-walk escapes from its minima.

One robot descends a potential ``U = U_att + U_rep`` over the grid, all
distances in cells (cell centre to cell centre):

* attraction to the goal cell, quadratic near it and conic (linear) beyond
  ``d*`` cells (Choset et al., *Principles of Robot Motion*, 2005, section 4.1):
  ``U_att = xi d^2 / 2`` for ``d <= d*``, else ``xi d* d - xi d*^2 / 2``, with
  ``d`` the straight-line distance to the goal;
* repulsion from obstacles within ``rho0`` cells (Khatib 1986):
  ``U_rep = eta (1 / rho - 1 / rho0)^2 / 2 * d^n`` for ``rho <= rho0``, else 0,
  with ``rho`` the distance to the nearest blocked cell (the border is a
  wall: the distance transform of the free cells). The factor ``d^n`` is
  Ge and Cui's (2000) cure for goals near obstacles ("goals non-reachable
  with obstacles nearby"): with ``n > 0`` the goal is the only cell where
  ``U = 0``, so it is the global minimum whatever the walls around it.

The robot moves to its legal neighbour of least potential while that is
lower (steepest descent, :func:`swarmpath.kernels.descent.descend`). The
classic method stops at the first local minimum (``escape="none"``: status
``approximate``, reason ``local_minimum``). With ``escape="random_walk"`` (the
default) it leaves a minimum as Barraquand and Latombe's randomized path
planner (RPP, 1991) does: a random walk from the lowest minimum found so far
(the anchor), then a descent again; the walk and the descent are kept when
they end at the goal or lower than the anchor, which they then replace, and
thrown away otherwise, so the path grows through ever lower minima. The
first walk from an anchor makes ``walk_moves`` moves and each failed one
makes the next ``walk_growth`` times longer (RPP draws its walks' lengths at
random; longer ones are what a deep trap needs). Every move tried, kept or
not, counts against ``max_moves``, and at most ``max_escapes`` walks are
made, so every run ends (reason ``budget`` when they run out).

The path is the kept moves from the start, its loops cut and pulled taut
over free cells (:func:`swarmpath.path.tidy` with ``tidy_window``); a run that
ends elsewhere returns the path to the anchor (``approximate``). A path with
more moves than the run's explicit step limit is cut there (``step_limit``);
without one it is not cut, since the default limit derives from the goal
distance. The planner has ``knowledge="grid"``: it sees the occupancy grid,
the goal cell and straight-line distances only (whether the goal can be
reached at all is the problem's connected-component test, no search).
Randomness (the walks) comes only from the ``rng`` given to
:meth:`APFPlanner.plan`.

Layers: ``potential`` (``U``, NaN on blocked cells) and ``visits`` (how many
times the robot entered each cell, all tries included). ``stats``:
``iterations`` descents, ``evaluations`` neighbour potentials read,
``escapes`` walks, ``moves`` moves tried, ``history`` one entry a descent:
None, and the path length at the last once the goal is reached.

Defaults. ``xi = 1`` (only ``eta / xi`` matters); ``eta = 2``, ``rho0 = 2``,
``n = 2``, ``d* = 10`` are plain round values: on a grid, with moves that
are legal by construction, the escapes matter and the shape of the potential
hardly does. The walk is 32 moves with growth 1.1, the move budget at least 3
million and 300 moves a cell, the tidy window 256; how these values were
chosen is recorded in ``docs/history/tuning.md``.

Written by hand: the descent and the walk are short sequential loops
(:mod:`swarmpath.kernels.descent`); the potential is numpy and scipy's
distance transform.

*In a voxel world* (:func:`plan_voxels_apf`, the registered 3D form) the same rules run with the
dimension a parameter: the potential is built by the same functions over the volume (scipy's 3D
distance transform for the obstacles), the descents and escapes are the same kernels and the same
run, reading the 26-move table's flat steps and the legal move bits. With ``tidy_window`` above 0
the path is the shortest legal path through the voxels the kept walk visited (the window of
:func:`swarmpath.path.tidy` is 2D only); with 0, the walk as made.
"""

from __future__ import annotations

import math
import time
from typing import Literal

import numpy as np
from pydantic import Field
from scipy import ndimage

from ..cells import octile_length
from ..kernels import descent as kd
from ..kernels.grids import legal_bits, legal_move_bits
from ..path import retrace, tidy
from ..problem import Problem
from ..stop import NEVER, Stop, current_stop
from .base import APPROXIMATE, FAILED, SOLVED, PlanHooks, PlanResult, failed
from .options import PlannerOptions
from .registry import PlannerSpec, register, register_3d

#: The default move budget: this many per cell of the grid, and at least ``MIN_MOVES``.
MOVES_PER_CELL, MIN_MOVES = 300, 3_000_000


class APFOptions(PlannerOptions):
    """Options of the potential field planner: the potential, the escape, the budgets."""

    attractive_gain: float = Field(1.0, gt=0, le=1e6,
                                   description="Attractive gain xi, per cell^2 (only repulsive_gain / "
                                               "attractive_gain matters).")
    conic_distance: float = Field(10.0, gt=0, le=1e6,
                                  description="d*: attraction is quadratic within this distance of the goal and "
                                              "conic beyond, cells (Choset et al. 2005).")
    repulsive_gain: float = Field(2.0, ge=0, le=1e6,
                                  description="Repulsive gain eta, cells^2 (0: no repulsion).")
    influence: float = Field(2.0, ge=1, le=1000,
                             description="rho0: obstacles repel within this distance, cells (cells next to a wall "
                                         "are at 1, diagonal ones at 1.41).")
    goal_power: float = Field(2.0, ge=0, le=4,
                              description="n of Ge and Cui's factor d^n on the repulsion (0: Khatib's original; "
                                          "> 0 makes the goal the global minimum).")
    escape: Literal["random_walk", "none"] = Field(
        "random_walk", description="At a local minimum: random walks and descents (Barraquand and Latombe's RPP), "
                                   "or stop there (none: the classic method).")
    walk_moves: int = Field(32, ge=1, le=1_000_000,
                            description="Moves of the first random walk from a minimum.")
    walk_growth: float = Field(1.1, ge=1, le=4,
                               description="Each walk that fails to leave a minimum makes the next one from it "
                                           "this many times longer (1: all walks walk_moves long).")
    max_escapes: int = Field(100_000, ge=0, le=100_000_000,
                             description="Random walks at most (a second bound that ends every run; "
                                         "max_moves is usually reached first).")
    max_moves: int = Field(0, ge=0, le=1_000_000_000,
                           description="Budget: moves tried at most, walks and thrown-away tries included "
                                       "(0: max(3 000 000, 300 H W)).")
    tidy_window: int = Field(256, ge=0, le=1_000_000,
                             description="Cut the path's loops and pull it taut over free cells, looking this many "
                                         "cells ahead (0: the path as walked, loops included).")


def attractive_potential(shape: tuple[int, ...], goal: tuple[int, ...], gain: float, conic: float) -> np.ndarray:
    """``U_att`` of every cell (``(H, W)``, or ``(Z, Y, X)`` with a voxel ``goal``): ``gain d^2 / 2``
    within ``conic`` cells of ``goal`` ``(x, y[, z])``, ``gain conic d - gain conic^2 / 2`` beyond
    (continuous, with a continuous gradient).

    >>> attractive_potential((1, 4), (0, 0), 1.0, 2.0).tolist()
    [[0.0, 0.5, 2.0, 4.0]]
    """
    out = np.empty(shape)
    stop = current_stop()
    band = max(1, (1 << 20) // max(1, math.prod(shape[1:])))  # about a million cells, then a stop check
    for a in range(0, shape[0], band):
        d = _goal_distance(shape, goal, a, min(a + band, shape[0]))
        out[a:a + band] = np.where(d <= conic, 0.5 * gain * d * d, gain * conic * d - 0.5 * gain * conic * conic)
        stop.check()
    return out


def obstacle_distance(blocked: np.ndarray) -> np.ndarray:
    """``rho``: the distance from every cell (or voxel) to the nearest blocked one or the outside
    of the grid, cells (0 on blocked cells, 1 next to a wall).

    >>> obstacle_distance(np.zeros((1, 3), bool)).tolist()
    [[1.0, 1.0, 1.0]]
    """
    blocked = np.asarray(blocked, dtype=bool)
    inner = (slice(1, -1),) * blocked.ndim
    free = np.zeros(tuple(n + 2 for n in blocked.shape), dtype=bool)
    free[inner] = ~blocked
    return ndimage.distance_transform_edt(free)[inner]


def repulsive_potential(blocked: np.ndarray, goal: tuple[int, ...], gain: float, influence: float,
                        goal_power: float) -> np.ndarray:
    """``U_rep`` (the shape of ``blocked``): ``gain (1 / rho - 1 / influence)^2 / 2 * d^goal_power`` where
    ``rho <= influence`` (see :func:`obstacle_distance`), 0 farther; ``inf`` on blocked cells."""
    stop = current_stop()  # whole-grid passes: a run's stop is checked between them
    rho = obstacle_distance(blocked)
    stop.check()
    with np.errstate(divide="ignore"):
        inv = np.where(rho > 0, 1.0 / np.maximum(rho, 1e-300), np.inf)
    core = np.where(rho <= influence, 0.5 * gain * (inv - 1.0 / influence) ** 2, 0.0)
    stop.check()
    if goal_power > 0:
        core = np.where(core > 0, core * _goal_distance(blocked.shape, goal) ** goal_power, core)
    return np.where(rho > 0, core, np.inf)


def potential_field(blocked: np.ndarray, goal: tuple[int, ...], options: APFOptions) -> np.ndarray:
    """``U = U_att + U_rep`` (the shape of ``blocked``, 2D or 3D) of ``options``; ``inf`` on blocked cells."""
    blocked = np.asarray(blocked, dtype=bool)
    o = options
    u = attractive_potential(blocked.shape, goal, o.attractive_gain, o.conic_distance)
    current_stop().check()
    if o.repulsive_gain > 0:
        u = u + repulsive_potential(blocked, goal, o.repulsive_gain, o.influence, o.goal_power)
    return np.where(blocked, np.inf, u)


def _goal_distance(shape: tuple[int, ...], goal: tuple[int, ...], first: int = 0, end: int | None = None) -> np.ndarray:
    """Straight-line distance (``shape``) of every cell centre to the goal cell's, cells; ``goal``
    is ``(x, y)`` or ``(x, y, z)``, ``shape`` ``(H, W)`` or ``(Z, Y, X)``; only the rows (or
    layers) ``first`` to ``end`` of the first axis when given."""
    spans = (slice(first, shape[0] if end is None else end), *(slice(0, n) for n in shape[1:]))
    axes = np.ogrid[spans]
    return np.sqrt(sum((a.astype(np.float64) - c) ** 2 for a, c in zip(axes, tuple(goal)[::-1])))


class APFPlanner:
    """Steepest descent on a potential field, with random-walk escapes (see the module docstring).

    Parameters
    ----------
    options : APFOptions
    hooks : PlanHooks, optional
        ``progress(moves tried, move budget)`` after every descent; ``stop`` checked before every
        random walk.
    """

    name = "apf"

    def __init__(self, options: APFOptions | None = None, hooks: PlanHooks | None = None):
        self.options = options or APFOptions()
        self.hooks = hooks or PlanHooks()

    def move_budget(self, problem: Problem) -> int:
        """Moves the robot may try, walks and thrown-away tries included: ``max_moves``, or
        ``max(MIN_MOVES, MOVES_PER_CELL H W)`` when it is 0."""
        return self.options.max_moves or max(MIN_MOVES, MOVES_PER_CELL * problem.grid.blocked.size)

    def plan(self, problem: Problem, rng: np.random.Generator) -> PlanResult:
        o = self.options
        params = o.to_dict()
        t0 = time.perf_counter()
        grid = problem.grid
        h, w = grid.shape
        sx, sy = problem.start_point
        u2 = potential_field(grid.blocked, problem.goal_cell, o)
        self.hooks.stop.check()
        layers = {"potential": np.where(grid.blocked, np.nan, u2)}
        if not problem.reachable:
            return failed(self.name, problem, "unreachable", params, layers=layers,
                          stats={"iterations": 0, "evaluations": 0, "history": []},
                          timings={"plan_s": time.perf_counter() - t0})
        u = u2.reshape(-1)
        legal = legal_bits(grid.blocked).reshape(-1)
        mask = problem.goal_mask().astype(np.uint8).reshape(-1)
        budget = self.move_budget(problem)
        t_field = time.perf_counter()
        run = _Run(u, legal, kd.move_steps(grid.shape), mask, budget, sy * w + sx, o.walk_moves)
        history: list[float | None] = [None]

        def after_escape():
            history.append(None)
            if self.hooks.progress is not None:
                self.hooks.progress(run.moves, budget)

        self.hooks.stop.check()
        reason = run.to_the_end(o, rng, after_escape, self.hooks.stop)
        t_walk = time.perf_counter()
        cells = np.concatenate(run.kept)
        path = np.stack([cells % w, cells // w], axis=1).astype(np.int64)
        self.hooks.stop.check()
        if o.tidy_window:
            path = tidy(path, grid.blocked, window=o.tidy_window)
        limit = problem.given_step_limit  # the default derives from the goal distance: not to be seen
        if limit is not None and len(path) - 1 > limit:
            path, reason = path[: limit + 1], "step_limit"
        status = SOLVED if reason == "goal" else APPROXIMATE
        if status == SOLVED:
            history[-1] = octile_length(path)
        layers["visits"] = run.visits.reshape(h, w).astype(np.float64)
        t_end = time.perf_counter()
        return PlanResult(
            planner=self.name, status=status, reason=reason, path=path, start=(sx, sy), end=tuple(path[-1]),
            parameters=params, layers=layers,
            stats={"iterations": run.descents, "evaluations": run.reads, "escapes": run.escapes,
                   "moves": run.moves, "history": history},
            timings={"plan_s": t_end - t0, "field_s": t_field - t0, "walk_s": t_walk - t_field,
                     "path_s": t_end - t_walk},
        )


class _Run:
    """The state of one robot's run: the kept cells from the start to the lowest minimum (the
    anchor), the moves tried and what is left of the budget."""

    def __init__(self, u, legal, offset, mask, budget, src, walk_moves):
        self.u, self.legal, self.offset, self.mask = u, legal, offset, mask
        self.budget = budget
        self.kept = [np.array([src], dtype=np.int64)]
        self.anchor = src
        self.visits = np.zeros(u.shape, dtype=np.int64)
        self.visits[src] = 1
        self.moves = self.descents = self.escapes = self.reads = self.fails = 0
        # a descent enters each cell at most once (the potential falls), a walk makes walk_moves moves
        self.buf = np.empty(max(min(budget, max(u.size, walk_moves)), 1), dtype=np.int64)

    @property
    def left(self) -> int:
        return self.budget - self.moves

    def _descend(self, src: int) -> tuple[str, np.ndarray]:
        how, n, reads = kd.descend(self.u, self.legal, self.offset, src, self.mask, min(self.left, len(self.buf)),
                                   self.buf)
        self.descents += 1
        self.reads += int(reads)
        cells = self.buf[:n].copy()
        self._count(cells)
        return {kd.GOAL: "goal", kd.MINIMUM: "local_minimum", kd.BUDGET: "budget"}[how], cells

    def _count(self, cells: np.ndarray) -> None:
        self.moves += len(cells)
        np.add.at(self.visits, cells, 1)

    def to_the_end(self, o: APFOptions, rng: np.random.Generator, after_escape=None, stop: Stop = NEVER) -> str:
        """The first descent, then (``escape="random_walk"``) walks and descents until the goal,
        the budget or ``max_escapes``; ``after_escape()`` after each walk, ``stop`` checked before
        each. Returns the reason."""
        reason = self.descend_from_anchor()
        while reason == "local_minimum" and o.escape == "random_walk" and self.escapes < o.max_escapes:
            stop.check()
            reason = self.escape(rng.random(self.walk_length(o.walk_moves, o.walk_growth)))
            if after_escape is not None:
                after_escape()
        if reason == "local_minimum" and o.escape == "random_walk":
            reason = "budget"  # every walk tried
        return reason

    def descend_from_anchor(self) -> str:
        """The first descent, from the start: all of it is kept."""
        reason, cells = self._descend(self.anchor)
        self._keep([cells])
        return reason

    def walk_length(self, first: int, growth: float) -> int:
        """Moves of the next walk: ``first`` times ``growth`` to the power of the tries that failed
        from the anchor, within what is left of the budget and of the buffer."""
        want = first * growth ** min(self.fails, 200)
        return int(max(1, min(want, self.left, len(self.buf))))

    def escape(self, draws: np.ndarray) -> str:
        """A random walk from the anchor and a descent from where it ends; kept when it ends at the
        goal or lower than the anchor. Returns why the run would stop now."""
        self.escapes += 1
        if self.left <= 0:
            return "budget"
        n = kd.random_walk(self.legal, self.offset, self.anchor, self.mask, draws, self.buf)
        walk = self.buf[:n].copy()
        self._count(walk)
        here = walk[-1] if n else self.anchor
        reason, cells = self._descend(here)
        end = cells[-1] if len(cells) else here
        if reason == "goal" or self.u[end] < self.u[self.anchor]:
            self._keep([walk, cells])
            self.fails = 0
            return reason
        self.fails += 1
        return "budget" if self.left <= 0 else "local_minimum"

    def _keep(self, pieces: list[np.ndarray]) -> None:
        for p in pieces:
            if len(p):
                self.kept.append(p)
                self.anchor = int(p[-1])


SPEC = register(PlannerSpec(
    name="apf",
    options=APFOptions,
    factory=APFPlanner,
    description="The classic potential field (Khatib 1986), steepest descent with random-walk escapes (RPP).",
    knowledge="grid",
))


# --------------------------------------------------------------------------- voxel worlds


def plan_voxels_apf(problem: Problem, options: APFOptions, rng: np.random.Generator) -> PlanResult:
    """The potential field planner on ``problem`` with the ``apf`` planner's ``options``."""
    o = options
    params = o.to_dict()
    t0 = time.perf_counter()
    grid = problem.grid
    _, ys, xs = grid.shape
    start = tuple(int(v) for v in problem.start_cell)
    u3 = potential_field(grid.blocked, problem.goal_cell, o)
    layers = {"potential": np.where(grid.blocked, np.nan, u3)}
    if not problem.connected():  # the connected-component test, no search
        return PlanResult("apf", FAILED, "unreachable", np.array([start]), start, start, params,
                          {"plan_s": time.perf_counter() - t0}, layers=layers)
    legal = legal_move_bits(grid.blocked).reshape(-1)
    mask = problem.goal_mask().astype(np.uint8).reshape(-1)
    budget = APFPlanner(o).move_budget(problem)
    t_field = time.perf_counter()
    x, y, z = start
    run = _Run(u3.reshape(-1), legal, kd.move_steps(grid.shape), mask, budget, (z * ys + y) * xs + x, o.walk_moves)
    reason = run.to_the_end(o, rng)
    t_walk = time.perf_counter()
    cells = np.concatenate(run.kept)
    z, rest = np.divmod(cells, xs * ys)
    y, x = np.divmod(rest, xs)
    path = np.stack([x, y, z], axis=1).astype(np.int64)
    if o.tidy_window and len(path) > 1:
        visited = np.zeros(grid.shape, dtype=bool)
        visited[path[:, 2], path[:, 1], path[:, 0]] = True
        path = retrace(visited, start, tuple(int(v) for v in path[-1]), grid.blocked)
    limit = problem.given_step_limit  # the default derives from the goal distance: not to be seen
    if limit is not None and len(path) - 1 > limit:
        path, reason = path[: limit + 1], "step_limit"
    status = SOLVED if reason == "goal" else APPROXIMATE
    layers["visits"] = run.visits.reshape(grid.shape).astype(np.float64)
    t_end = time.perf_counter()
    summary = {"descents": run.descents, "escapes": run.escapes, "moves": run.moves}
    return PlanResult("apf", status, reason, path, start, tuple(int(v) for v in path[-1]), params,
                      {"plan_s": t_end - t0, "field_s": t_field - t0, "walk_s": t_walk - t_field,
                       "path_s": t_end - t_walk}, layers=layers, summary=summary)


def _plan3d(problem: Problem, options, rng: np.random.Generator, *, recording=None, stop=None) -> PlanResult:
    """The registered 3D form: one search or descent (a stop is checked around it)."""
    return plan_voxels_apf(problem, options, rng)


register_3d("apf", _plan3d)
