"""``sa``: simulated annealing over one path (Kirkpatrick, Gelatt & Vecchi 1983), for the paper's future work.

The state is one valid path from the start to the goal cell (cells,
8-connected, no corner cut); its energy is its octile length up to its first
cell within the goal tolerance (where the result cuts it), cells.

1. **Start.** One path by a randomised greedy best-first route
   (:func:`swarmpath.kernels.path_moves.construct`, no waypoint), pulled taut.
2. **Initial temperature** (the rule of Kirkpatrick et al. 1983 and Johnson
   et al. 1989, "Optimization by simulated annealing: an experimental
   evaluation", Operations Research 37): ``probes`` neighbours of the start
   are measured and ``T0 = -mean(delta+) / ln(initial_acceptance)``, so that
   an average lengthening move is first accepted with probability
   ``initial_acceptance`` (``delta+`` the increases among them; when no
   neighbour is longer, ``T0`` is 1 cell).
3. **Cooling schedule.** ``temperatures`` steps; at step ``k`` (0-based)
   ``T_k = T0 cooling^k`` (geometric, Kirkpatrick et al. 1983) or
   ``T_k = T0 (1 - k / temperatures)`` (linear); ``moves`` moves at each
   (:func:`swarmpath.kernels.sa.anneal`).
4. **A move** re-routes a segment of at most ``window`` steps through a
   random waypoint inside the segment's box grown by ``margin`` cells
   (:func:`swarmpath.kernels.path_moves.reroute`), pulled taut, and is
   accepted by the Metropolis rule (Metropolis et al. 1953): always when it is
   no longer, else with probability ``exp(-delta / T)``.
5. It stops after the last temperature, or earlier once the chain is
   *frozen* (Johnson et al. 1989): ``patience`` temperature steps in a row
   in which at most ``frozen_acceptance`` of the moves changed the length
   and the best path did not get shorter. The result is the shortest path
   seen.

``stats``: ``iterations`` (temperature steps run), ``evaluations`` (paths
evaluated: probes and moves), ``history`` (the best length after each
temperature step, cells), ``temperatures`` (each step's ``T``), ``accepted``
(moves that changed the length, per step), ``initial`` (the start's length).
Layer ``visits``: how many temperature steps ended with the current path on
each cell.

Fair play: ``knowledge="grid"``; the routes are greedy best-first, not
shortest-path searches, and the goal distance is never asked for (see
:mod:`swarmpath.kernels.path_moves`).

*In a voxel world* (:func:`plan_voxels_sa`, the registered 3D form) the same options and steps run on the 26-neighbour moves.
It takes the ``sa`` planner's options (:class:`~swarmpath.planners.sa.SAOptions`) and
follows the same steps: one randomised greedy best-first route pulled taut, the
initial temperature from ``probes`` neighbours, the cooling schedule, Metropolis
moves that re-route a segment in a bounded box, the frozen rule; the result is
the shortest path seen. The operators are those on flat padded cells
(:mod:`swarmpath.kernels.flat_path_moves`: moves 1, sqrt 2, sqrt 3, no corner
cutting). Fair play as in 2D: the goal distance is never asked for. One robot
walks the result; ``stats`` and the layer ``visits`` as in 2D.
"""

from __future__ import annotations

import math
import time
from typing import Literal

import numpy as np
from pydantic import Field

from ..kernels import sa as ksa
from ..kernels import flat_path_moves as kv
from ..kernels.path_moves import construct, goal_length
from ..problem import Problem
from ..stop import Chunks
from .base import PlanHooks, PlanResult
from .path_moves import (WAYPOINT_TRIES, RouteOptions, Stream, finish, path_task, unreachable, voxel_counts,
                         voxel_finish, voxel_task)
from .registry import PlannerSpec, register, register_3d


class SAOptions(RouteOptions):
    """Options of simulated annealing (and of its path operators, :class:`RouteOptions`; the annealer's
    defaults differ: one path must find the other side of an obstacle by itself, so its moves reach far)."""

    window: int = Field(1024, ge=2, le=1_000_000,
                        description="Largest segment a move re-routes, steps along the path (long "
                                    "moves let the one path reach the other side of a wall).")
    spans: Literal["uniform", "log"] = Field(
        "log", description="How a move's segment length is drawn in 2..window: uniform, or log-uniform "
                           "(as many short as long moves per doubling of the length). Log: most moves polish, "
                           "a few re-route far.")
    margin_per_step: float = Field(0.25, ge=0, le=100,
                                   description="Cells of margin added per step of the re-routed segment (long "
                                               "segments get room to pass an obstacle on its other side; "
                                               "larger is dearer).")
    tidy_window: int = Field(16, ge=2, le=100_000,
                             description="Cells looked ahead when a re-routed part is pulled taut (smaller is cheaper: "
                                         "16 makes a move about 4 times cheaper than swarmpath.path.tidy's 64).")

    temperatures: int = Field(60, ge=1, le=1_000_000,
                              description="Budget: temperature steps at most (each run ends); 60 steps of cooling "
                                          "0.9 take T0 down 500-fold.")
    moves: int = Field(40, ge=1, le=1_000_000,
                       description="Moves tried at each temperature (the Markov chain's length).")
    schedule: Literal["geometric", "linear"] = Field(
        "geometric", description="Cooling schedule: geometric T_k = T0 cooling^k (Kirkpatrick et al. 1983) or "
                                 "linear T_k = T0 (1 - k / temperatures).")
    cooling: float = Field(0.9, gt=0, lt=1,
                           description="Factor of the geometric schedule (Johnson et al. 1989 use 0.95; closer "
                                       "to 1 cools more slowly).")
    initial_acceptance: float = Field(0.3, gt=0, lt=1,
                                      description="Probability an average lengthening move is accepted at the "
                                                  "first temperature, which sets T0 (Johnson et al. 1989 use 0.4; "
                                                  "lower is cheaper).")
    probes: int = Field(20, ge=1, le=100_000,
                        description="Neighbours of the start measured to set T0 (their mean increase).")
    patience: int = Field(5, ge=0, le=1_000_000,
                          description="Stop once this many temperature steps in a row were frozen (0: never; run "
                                      "every temperature). Johnson et al. 1989 use 5.")
    frozen_acceptance: float = Field(0.02, ge=0, le=1,
                                     description="A temperature step is frozen when at most this share of its moves "
                                                 "changed the length and the best path did not get shorter "
                                                 "(Johnson et al. 1989's MINPERCENT, 2%).")


class SAPlanner:
    """Simulated annealing over one path (see the module docstring).

    Parameters
    ----------
    options : SAOptions
    hooks : PlanHooks, optional
        ``progress(step, temperatures)`` after each temperature step; ``stop`` checked
        between chunks of moves.
    """

    name = "sa"

    def __init__(self, options: SAOptions | None = None, hooks: PlanHooks | None = None):
        self.options = options or SAOptions()
        self.hooks = hooks or PlanHooks()

    def temperature(self, t0: float, k: int) -> float:
        """The temperature of step ``k`` (0-based) of the schedule, cells."""
        o = self.options
        if o.schedule == "geometric":
            return t0 * o.cooling**k
        return t0 * (1.0 - k / o.temperatures)

    def plan(self, problem: Problem, rng: np.random.Generator) -> PlanResult:
        o = self.options
        params = o.to_dict()
        t0 = time.perf_counter()
        task = path_task(problem)
        if task is None:
            return unreachable(self.name, problem, params, t0)
        (sx, sy), (gx, gy) = task.start, task.goal
        scr = task.scratch
        move = o.move_args()
        history: list[float | None] = []
        temps: list[float] = []
        accepted: list[int] = []
        visits = np.zeros(task.shape, dtype=np.float64)
        with Stream(rng) as rs:
            current = construct(scr, rs, sx, sy, gx, gy, o.noise, 0.0, 0.0, WAYPOINT_TRIES)
            if len(current) == 0:  # pragma: no cover - the region says the goal is connected
                return unreachable(self.name, problem, params, t0)
            best = current
            initial = best_len = _length(scr, current)
            self.hooks.stop.check()
            deltas = ksa.probe(scr, rs, current, o.probes, *move)
            evaluations = 1 + o.probes
            worse = deltas[deltas > 1e-9]
            start_t = float(-worse.mean() / math.log(o.initial_acceptance)) if len(worse) else 1.0
            t_init = time.perf_counter()
            stall = 0
            chunks = Chunks(first=min(o.moves, 64))
            for k in range(o.temperatures):
                temp = self.temperature(start_t, k)
                n, left = 0, o.moves
                while left:  # the chain in chunks, a stop check between (the same chain as in one call)
                    self.hooks.stop.check()
                    size, t = min(left, chunks.size), time.perf_counter()
                    current, best, a = ksa.anneal(scr, rs, current, best, temp, size, *move)
                    n, left = n + a, left - size
                    chunks.done(size, time.perf_counter() - t)
                evaluations += o.moves
                np.add.at(visits, (current[:, 1], current[:, 0]), 1.0)
                now = _length(scr, best)
                improved = now < best_len - 1e-9
                best_len = min(best_len, now)
                stall = 0 if improved or n > o.frozen_acceptance * o.moves else stall + 1
                history.append(best_len)
                temps.append(temp)
                accepted.append(int(n))
                if self.hooks.progress is not None:
                    self.hooks.progress(k + 1, o.temperatures)
                if o.patience and stall >= o.patience:
                    break
        t_end = time.perf_counter()
        stats = {"iterations": len(history), "evaluations": int(evaluations), "history": history,
                 "temperatures": temps, "accepted": accepted, "initial": initial, "initial_temperature": start_t}
        return finish(self.name, problem, best, params, stats=stats, layers={"visits": visits},
                      timings={"plan_s": t_end - t0, "initial_s": t_init - t0, "anneal_s": t_end - t_init})


def _length(scr, path: np.ndarray) -> float:
    return float(goal_length(scr, path))


def unused_options(o: SAOptions, problem) -> dict[str, str]:
    """The options a run of ``o`` does not use, and why."""
    return {"cooling": "used only with {schedule} geometric"} if o.schedule != "geometric" else {}


SPEC = register(PlannerSpec(
    name="sa",
    bytes_per_cell=72,
    options=SAOptions,
    factory=SAPlanner,
    description="Simulated annealing over one path: segment re-routing, Metropolis acceptance, geometric cooling.",
    knowledge="grid",
    unused=unused_options,
))


# --------------------------------------------------------------------------- voxel worlds


def plan_voxels_sa(problem: Problem, options: SAOptions, rng: np.random.Generator, *, stop=None):
    """Simulated annealing on ``problem`` with the ``sa`` planner's ``options`` (``stop`` checked
    every temperature step)."""
    o = options
    params = o.to_dict()
    t0 = time.perf_counter()
    task = voxel_task(problem)
    if task is None:
        return unreachable("sa", problem, params, t0)
    scr = task.scratch
    move = o.move_args()
    schedule = SAPlanner(o)
    history: list[float] = []
    temps: list[float] = []
    accepted: list[int] = []
    visits = []
    with Stream(rng) as rs:
        current = kv.construct(scr, rs, task.start, task.goal, o.noise, 0.0, 0.0, WAYPOINT_TRIES)
        best = current
        initial = best_len = float(kv.goal_length(scr, current))
        deltas = ksa.probe(scr, rs, current, o.probes, *move)
        evaluations = 1 + o.probes
        worse = deltas[deltas > 1e-9]
        start_t = float(-worse.mean() / math.log(o.initial_acceptance)) if len(worse) else 1.0
        t_init = time.perf_counter()
        stall = 0
        for k in range(o.temperatures):
            if stop is not None:
                stop.check()
            temp = schedule.temperature(start_t, k)
            current, best, n = ksa.anneal(scr, rs, current, best, temp, o.moves, *move)
            evaluations += o.moves
            visits.append(current)
            now = float(kv.goal_length(scr, best))
            improved = now < best_len - 1e-9
            best_len = min(best_len, now)
            stall = 0 if improved or n > o.frozen_acceptance * o.moves else stall + 1
            history.append(best_len)
            temps.append(temp)
            accepted.append(int(n))
            if o.patience and stall >= o.patience:
                break
    t_end = time.perf_counter()
    stats = {"iterations": len(history), "evaluations": int(evaluations), "history": history,
             "temperatures": temps, "accepted": accepted, "initial": initial, "initial_temperature": start_t}
    return voxel_finish("sa", problem, task, best, params, stats=stats, layers={"visits": voxel_counts(visits, task)},
                        timings={"plan_s": t_end - t0, "initial_s": t_init - t0, "anneal_s": t_end - t_init})


def _plan3d(problem: Problem, options, rng: np.random.Generator, *, recording=None, stop=None):
    """The registered 3D form (a stop is checked every temperature step)."""
    return plan_voxels_sa(problem, options, rng, stop=stop)


register_3d("sa", _plan3d)
