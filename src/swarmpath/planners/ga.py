"""``ga``: a genetic algorithm over paths (Holland 1975; Goldberg 1989), for the paper's future work.

An individual is a whole valid path from the start to the goal cell (cells,
8-connected, no corner cut), its fitness its octile length up to its first
cell within the goal tolerance (where the result cuts it; shorter is
fitter). Every operator maps valid paths to valid paths, so no repair and no
penalty is needed. Variable-length paths of grid cells evolved by operators
that know the grid are the representation of Hu & Yang 2004 ("A knowledge
based genetic algorithm for path planning of a mobile robot", ICRA); crossing
two paths at a cell they share is the usual crossover of such planners.

1. **First generation.** ``population`` paths by randomised greedy
   best-first routes, ``waypoint_rate`` of them through a random waypoint
   (:func:`swarmpath.kernels.path_moves.construct`), each pulled taut.
2. **Each generation** (:func:`swarmpath.kernels.ga.next_generation`): the
   ``elites`` shortest pass unchanged (elitism, De Jong 1975); every other
   child has a parent chosen by tournament selection (``tournament``
   individuals drawn, the shortest wins; Goldberg & Deb 1991), is crossed
   with probability ``crossover_rate`` with a second parent at a cell they
   share (head of one, tail of the other), and with probability
   ``mutation_rate`` has a segment of at most ``window`` steps re-routed
   through a random waypoint inside the segment's box grown by ``margin``
   cells (:func:`swarmpath.kernels.path_moves.reroute`); the changed part is
   pulled taut and its loops cut.
3. It stops after ``generations``, or earlier after ``patience`` generations
   without a shorter best path. The result is the shortest path found.

``stats``: ``iterations`` (generations run), ``evaluations`` (paths evaluated,
the first generation included), ``history`` (the best length after each
generation, cells), ``initial`` (the best of the first generation). The
shortest path found is kept even when ``elites`` is 0. Layer
``population``: how many paths of the last generation pass each cell.

Fair play: ``knowledge="grid"``. The routes are greedy best-first (ordered by
the octile distance to the target alone, never reopened), not shortest-path
searches, and the goal distance is never asked for (see
:mod:`swarmpath.kernels.path_moves`).

Why not DEAP: DEAP's operators and loops (``tools.selTournament``,
``algorithms.eaSimple``...) draw from Python's global :mod:`random` module;
no generator can be passed in (DEAP tracker items #75 and #349, open), so a run
would not depend on the ``rng`` it is given alone, breaking the rule that one
seed gives one result whatever else runs in the process. Its machinery is
also a Python call per individual and operator, while the individuals here
are variable-length arrays whose operators are compiled: a generation is one
compiled call (:mod:`swarmpath.kernels.ga`). What DEAP would give (tournament
selection, elitism, the generational loop) is twenty lines here.

*In a voxel world* (:func:`plan_voxels_ga`, the registered 3D form) the same options and steps run on the 26-neighbour moves.
It takes the ``ga`` planner's options (:class:`~swarmpath.planners.ga.GAOptions`), so
``swarmpath run WORLD.3dmap --planner ga`` and ``swarmpath bench *.3dscen --planner ga``
take the 2D flags, and follows the same steps: a first generation of randomised
greedy best-first routes (some through a random waypoint) pulled taut, then
generations of elitism, tournament selection, crossover at a shared voxel and
segment re-routing in a bounded box, until ``generations`` or ``patience``. The
operators are those on flat padded cells (:mod:`swarmpath.kernels.flat_path_moves`: moves
1, sqrt 2, sqrt 3, no corner cutting). Fair play as in 2D: greedy routes, octile
distances and a labelling of the connected voxels; the goal distance is never
asked for. One robot walks the result; ``stats`` and the layer ``population`` as in 2D.
"""

from __future__ import annotations

import time

import numpy as np
from numba.typed import List
from pydantic import Field

from ..kernels import ga as kga
from ..kernels import flat_path_moves as kv
from ..problem import Problem
from ..stop import Chunks
from .base import PlanHooks, PlanResult
from .path_moves import (WAYPOINT_TRIES, RouteOptions, Stream, cell_counts, finish, path_task, unreachable,
                         voxel_counts, voxel_finish, voxel_task)
from .registry import PlannerSpec, register, register_3d


class GAOptions(RouteOptions):
    """Options of the genetic algorithm (and of its path operators, :class:`RouteOptions`)."""

    waypoint_rate: float = Field(0.5, ge=0, le=1,
                                 description="Share of the first generation routed through a random waypoint (the "
                                             "waypoint picks the side of the obstacles a path passes).")
    spread: float = Field(0.5, ge=0, le=10,
                          description="A first path's waypoint is drawn in the box of start and goal grown by "
                                      "spread times their octile distance (+2 cells) on every side.")

    population: int = Field(24, ge=2, le=10_000,
                            description="Paths in a generation (Grefenstette 1986 found 30 best for online "
                                        "performance).")
    generations: int = Field(40, ge=1, le=1_000_000,
                             description="Budget: generations at most (each run ends); patience usually "
                                         "stops a run earlier.")
    patience: int = Field(10, ge=0, le=1_000_000,
                          description="Stop after this many generations without a shorter best path (0: never; "
                                      "run every generation).")
    crossover_rate: float = Field(0.8, ge=0, le=1,
                                  description="Probability a child is crossed with a second parent at a shared "
                                              "cell (0.6 in De Jong 1975, 0.95 in Grefenstette 1986).")
    mutation_rate: float = Field(0.6, ge=0, le=1,
                                 description="Probability a child has a segment re-routed (per child, not per "
                                             "cell: one move changes a whole segment).")
    tournament: int = Field(2, ge=1, le=100,
                            description="Individuals drawn per tournament, the shortest wins (binary tournament, "
                                        "Goldberg & Deb 1991).")
    elites: int = Field(2, ge=0, le=10_000,
                        description="Shortest paths passed on unchanged to the next generation (De Jong 1975's "
                                    "elitist model; with 0 the shortest path found is still the result).")


class GAPlanner:
    """The genetic algorithm over paths (see the module docstring).

    Parameters
    ----------
    options : GAOptions
    hooks : PlanHooks, optional
        ``progress(generation, generations)`` after each generation; ``stop`` checked before each.
    """

    name = "ga"

    def __init__(self, options: GAOptions | None = None, hooks: PlanHooks | None = None):
        self.options = options or GAOptions()
        self.hooks = hooks or PlanHooks()

    def plan(self, problem: Problem, rng: np.random.Generator) -> PlanResult:
        o = self.options
        params = o.to_dict()
        t0 = time.perf_counter()
        task = path_task(problem)
        if task is None:
            return unreachable(self.name, problem, params, t0)
        (sx, sy), (gx, gy) = task.start, task.goal
        scr = task.scratch
        history: list[float | None] = []
        stop = self.hooks.stop
        chunks = Chunks(first=2)  # paths a call of a kernel makes: a fraction of a second between two stop checks
        with Stream(rng) as rs:
            t = time.perf_counter()
            pop, lengths = kga.first_generation(scr, rs, o.population, chunks.size, sx, sy, gx, gy, o.noise,
                                                o.waypoint_rate, o.spread, WAYPOINT_TRIES)
            chunks.done(len(pop), time.perf_counter() - t)
            while len(lengths) and len(pop) < o.population:  # the rest of the first generation in chunks
                stop.check()
                t, lo = time.perf_counter(), len(pop)
                hi = min(o.population, lo + chunks.size)
                if not kga.more_paths(scr, rs, pop, lengths, lo, hi, sx, sy, gx, gy, o.noise, o.waypoint_rate,
                                      o.spread, WAYPOINT_TRIES):
                    lengths = lengths[:0]
                chunks.done(hi - lo, time.perf_counter() - t)
            if len(lengths) == 0:  # pragma: no cover - the region says the goal is connected
                return unreachable(self.name, problem, params, t0)
            t_init = time.perf_counter()
            evaluations = len(lengths)
            initial = best = float(lengths.min())
            winner = pop[int(np.argmin(lengths))]
            stall = 0
            move = (o.tournament, o.crossover_rate, o.mutation_rate, *o.move_args())
            for g in range(o.generations):
                stop.check()
                t = time.perf_counter()
                pop2, lengths2, n = kga.next_generation(scr, rs, pop, lengths, o.elites, chunks.size, *move)
                chunks.done(n, time.perf_counter() - t)
                while len(pop2) < len(pop):  # the rest of the generation in chunks (the same children)
                    stop.check()
                    t = time.perf_counter()
                    k = kga.more_children(scr, rs, pop, lengths, pop2, lengths2, chunks.size, *move)
                    chunks.done(k, time.perf_counter() - t)
                    n += k
                pop, lengths = pop2, lengths2
                evaluations += n
                now = float(lengths.min())
                stall = stall + 1
                if now < best - 1e-9:
                    best, winner, stall = now, pop[int(np.argmin(lengths))], 0
                history.append(best)
                if self.hooks.progress is not None:
                    self.hooks.progress(g + 1, o.generations)
                if o.patience and stall >= o.patience:
                    break
        t_end = time.perf_counter()
        stats = {"iterations": len(history), "evaluations": int(evaluations), "history": history,
                 "initial": initial}
        return finish(self.name, problem, winner, params, stats=stats,
                      layers={"population": cell_counts(pop, task.shape)},
                      timings={"plan_s": t_end - t0, "initial_s": t_init - t0, "evolve_s": t_end - t_init})


SPEC = register(PlannerSpec(
    name="ga",
    bytes_per_cell=72,
    options=GAOptions,
    factory=GAPlanner,
    description="A genetic algorithm over paths: crossover at shared cells, segment re-routing, tournaments, "
                "elitism.",
    knowledge="grid",
))


# --------------------------------------------------------------------------- voxel worlds


def plan_voxels_ga(problem: Problem, options: GAOptions, rng: np.random.Generator, *, stop=None):
    """The genetic algorithm on ``problem`` with the ``ga`` planner's ``options`` (``stop`` checked
    every generation)."""
    o = options
    params = o.to_dict()
    t0 = time.perf_counter()
    task = voxel_task(problem)
    if task is None:
        return unreachable("ga", problem, params, t0)
    scr = task.scratch
    history: list[float] = []
    move = (o.tournament, o.crossover_rate, o.mutation_rate, *o.move_args())
    with Stream(rng) as rs:
        pop = List()
        lengths = np.empty(o.population, dtype=np.float64)
        for i in range(o.population):  # the first without a waypoint, as in 2D
            path = kv.construct(scr, rs, task.start, task.goal, o.noise, 0.0 if i == 0 else o.waypoint_rate,
                                o.spread, WAYPOINT_TRIES)
            pop.append(path)
            lengths[i] = kv.goal_length(scr, path)
        t_init = time.perf_counter()
        evaluations = o.population
        initial = best = float(lengths.min())
        winner = pop[int(np.argmin(lengths))]
        stall = 0
        for _ in range(o.generations):
            if stop is not None:
                stop.check()
            order = np.argsort(lengths, kind="mergesort")
            new = List()
            new_len = np.empty(o.population, dtype=np.float64)
            for e in range(min(o.elites, o.population)):
                new.append(pop[order[e]])
                new_len[e] = lengths[order[e]]
            n = kga.more_children(scr, rs, pop, lengths, new, new_len, o.population, *move)
            pop, lengths = new, new_len
            evaluations += n
            now = float(lengths.min())
            stall += 1
            if now < best - 1e-9:
                best, winner, stall = now, pop[int(np.argmin(lengths))], 0
            history.append(best)
            if o.patience and stall >= o.patience:
                break
    t_end = time.perf_counter()
    stats = {"iterations": len(history), "evaluations": int(evaluations), "history": history, "initial": initial}
    return voxel_finish("ga", problem, task, winner, params, stats=stats,
                        layers={"population": voxel_counts(pop, task)},
                        timings={"plan_s": t_end - t0, "initial_s": t_init - t0, "evolve_s": t_end - t_init})


def _plan3d(problem: Problem, options, rng: np.random.Generator, *, recording=None, stop=None):
    """The registered 3D form (a stop is checked every generation)."""
    return plan_voxels_ga(problem, options, rng, stop=stop)


register_3d("ga", _plan3d)
