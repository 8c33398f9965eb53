"""Ant colony optimisation: the swarm's robots are ants foraging between the start and the goal.

The ants are the robots: they move under the motion rules of
:mod:`swarmpath.swarm.motion` at every step (one cell, free cells, no corner
cut, no shared cell, no swap, no crossing). The colony runs in the compiled
kernels :mod:`swarmpath.kernels.aco` (the ants' steps),
:mod:`swarmpath.kernels.aco_tours` (tours and pheromone) and
:mod:`swarmpath.kernels.aco_state` (the state and its encodings).

**The nest and the shuttle.** The ants begin on the ``ants`` free cells
nearest the start (octile distance, among the cells connected to it; in the
start zone when the problem has one), ant 0 on the start cell. As the ants of
Goss et al.'s double-bridge experiment (1989) forage back and forth between
nest and food, each ant shuttles between the start cell and the goal: a walk
that begins at one end (the start cell or a goal cell) and reaches the other
is a *tour*, and the ant turns back at once. The other ants first walk to the
goal (not a tour: it did not begin at an end), so that the colony leaves the
nest as it forages rather than crowding the start cell. A tour back from the
goal, reversed, is a path from the start like any other. Every robot is on
the grid at every step; none leaves it.

**A walk** is Ant System's tour construction (Dorigo, Maniezzo and Colorni
1996) on the grid: from cell ``c`` the next cell ``j`` is drawn with
probability proportional to ``tau_j^alpha * eta_j^beta`` among the free
neighbours the ant may enter and has not visited on this walk (its tabu
list), or, with probability ``q0``, the best of them is taken (the
pseudo-random proportional rule of Ant Colony System, Dorigo and Gambardella
1997). Pheromone lies on cells, so it serves both directions of the shuttle.
The heuristic is ``eta_j = 1 / (1 + detour)``, ``detour = |c j| + h(j) - h(c)
>= 0``, ``h`` the octile distance to the walk's target: 0 for a move that
keeps to a shortest line in open space, up to ``2 + 2 sqrt 2`` for the
diagonal straight back. The usual ``eta = 1 / h(j)`` of grid ACO fades with
distance (100 cells from the goal, neighbours differ by 1%); the detour does
not, so ``beta`` means the same on every map. A free neighbour that is the
target is always taken.

**Dead ends** follow Trémaux's rule for mazes (Lucas 1882), a depth-first
walk: an ant whose neighbours are all tabu or blocked steps back along its
walk, the cell it leaves staying tabu, so a walk never loops and always
arrives. **Other ants.** An ant waits (up to ``patience`` steps) when the best
cell is held by another ant and is worth four times the best free one (an
ant pushed off a trail may be lost for long: the heuristic draws it back into
the trap the trail leads out of); otherwise it draws among the free cells.
When every cell it may take is held, it waits; it gives way (one step back,
the cell it leaves leaving its tabu list) at once when an ant in one of those
cells waits to come into its own, and otherwise with probability
``give_way`` a step once it has waited ``patience`` steps. An ant that should
give way but cannot step back, or is held in a dead end, squeezes out onto
any free neighbour, tabu or not (its walk gets a loop, cut when the tour is
counted). These rules break the jams of robots that block each other (face
to face in a corridor one cell wide, a queue backing out of a dead end); the
draws come from the run's generator, so a seed gives one result. A walk
longer than ``walk_steps`` steps is given up (a failed tour; the ant walks on
towards the same end with an empty tabu list).

**Pheromone.** Each tour is tidied (loops cut, pulled taut over free cells
with :func:`swarmpath.kernels.paths.shortcut_kernel` looking ``tidy_window``
cells ahead; a new best tour again with ``best_window``) and its length ``L``
is its quality. Every ``ants`` tours make an iteration, after which pheromone
evaporates, ``tau <- (1 - rho) tau``, and is laid once on each cell of a tour
(``variant``):

* ``as``: Ant System, every tour of the iteration lays ``Q / L``; the first
  update sets every cell to ``m Q / (rho L)`` (Dorigo and Stützle 2004, 3.4.1);
* ``elitist``: AS plus ``e Q / L_best`` on the best tour so far (Dorigo et al. 1996);
* ``mmas``: MAX-MIN Ant System (Stützle and Hoos 2000): one tour lays ``Q /
  L``, the best so far every ``best_every``-th iteration and the iteration's
  best otherwise, and ``tau`` stays in ``[tau_min, tau_max]``, ``tau_max = Q /
  (rho L_best)``, ``tau_min = tau_max (1 - p_dec) / ((avg - 1) p_dec)``,
  ``p_dec = p_best^(1 / n)`` with ``n`` the moves of the best tour and ``avg =
  4`` (about half of the 8 neighbours lie ahead). Stützle and Hoos set every
  cell to ``tau_max`` first and let evaporation bring out the trails
  (``first_trail="max"``); here, by default, the first update lays the best
  tour at ``tau_max`` and every other cell at ``tau_min`` (``first_trail="best"``):
  the first tours are long depth-first walks (a trap is filled before it is
  left), and the next ones follow the trail at once instead of after the
  ``log(tau_max / tau_min) / rho`` iterations the trail takes to stand out.

Before the first tour every cell has the same pheromone, so ``Q`` only scales
the pheromone layer.

**When the ants cannot pass.** Robots cannot pass each other in a corridor one
cell wide: with no passing place between the start and the goal, the ants
keep their order along it for ever, and no ant can walk from one end to the
other. When a colony of several ants ends its budget without a single tour,
the run is repeated with one ant (ant 0, from the start), which always arrives
(its walk is depth-first); ``stats.fallback`` in ``result.json`` says so, with
the first colony's ants and steps, and the trajectory is the lone ant's.

**Budgets.** The run stops after ``iterations`` iterations (``iterations
* ants`` tours, failed ones included), at the run's step limit when it sets
one, and in any case after ``(iterations + 2) * walk_steps`` steps. The path
is the best tour (reason ``goal``); with none, the walk from the start that
came nearest the goal, tidied (``approximate``, reason ``step_limit`` or
``budget``). The memory is ``O(ants * cells)`` (each ant's tabu list and walk).

**In voxel worlds** (``swarmpath run WORLD.3dmap --planner aco``) the colony is the same:
the same kernel, options, rules and stats, on the 26 moves of a voxel (cost 1, sqrt 2,
sqrt 3; every voxel of a move's box free; no two moves through one square or cube
crossing), the 3D octile distance for ``h`` and the voxel string pulling
(:func:`swarmpath.kernels.flat_path_moves.shortcut`) for tidying; ``avg`` stays 4. The
kernels index flat padded cells through a move table (:mod:`swarmpath.kernels.aco_state`),
so only the table, the distance and the tidying tell the dimensions apart. The result
is a voxel result whose simulation is the ants' run (every ant's frames); its
``summary`` holds the stats. The connectivity test is the 6-connected labelling.

**Fair play.** ``knowledge="grid"``: the colony sees the occupancy grid, the
goal cells and octile distances; whether the goal can be reached at all is the
problem's connected-component test, no search. Nothing here searches a
shortest path; tidying only shortens the ants' own walks.

Why it is hand-written: the ants' walks under the motion rules, their
conflicts and the pheromone update run in one compiled loop
(:func:`swarmpath.kernels.aco.colony_steps`), as no library has ants that are
robots under these rules. Defaults: ``p_best`` is Stützle and Hoos's, ``e``
Dorigo et al.'s order of magnitude, ``tidy_window`` that of
:func:`swarmpath.path.tidy`; how the others were chosen is recorded in
``docs/history/tuning.md``.

Layers: ``pheromone`` (NaN on blocked cells) and ``visits`` (ant entries a
cell); live frames carry the pheromone as it is laid (on blocked cells too). ``stats``: ``iterations``, ``evaluations`` (tours ended),
``tours_found`` (tours that reached their end), ``steps``, ``history`` (best
tour length after each iteration, None before one), ``ant_steps`` (how many
ant-steps went forward, back, giving way, squeezing, waiting, and how many
walks were given up or exhausted).
"""

from __future__ import annotations

import time
from typing import Literal

import numpy as np
from pydantic import Field
from scipy import ndimage

from ..errors import InputError
from ..kernels import aco as ka
from ..kernels import aco_state as ks
from ..kernels.aco_tours import new_walk
from ..kernels.grids import legal_bits, legal_move_bits
from ..kernels.rng import RngLink
from ..kernels.flat_path_moves import make_scratch
from ..path import tidy
from ..problem import Problem
from ..stop import NEVER, Chunks, Stop
from ..swarm.simulate import Recording
from .base import (
    APPROXIMATE,
    SOLVED,
    AgentFrame,
    AgentRecord,
    PlanHooks,
    PlanResult,
    failed,
)
from .options import PlannerOptions
from .registry import PlannerSpec, register, register_3d

#: Steps a call of the kernel runs at most between two returns to Python.
BLOCK_STEPS = 4096
#: Bytes of logged frames a call of the kernel writes at most.
FRAME_BLOCK_BYTES = 16 << 20
#: The most memory the ants' tabu lists and walks may take, bytes.
MAX_STATE_BYTES = 2 << 30
#: The automatic walk limit, per free cell connected to the start: a depth-first walk enters
#: every cell at most twice (once forward, once back), and waiting for other ants takes the rest.
WALK_STEPS_PER_CELL = 4

#: The names of the kernel's tally (``stats["ant_steps"]``), in its order.
TALLY = ("forward", "back", "give_way", "squeeze", "wait", "gave_up", "exhausted")
_VARIANTS = {"as": ks.AS, "elitist": ks.ELITIST, "mmas": ks.MMAS}


class ACOOptions(PlannerOptions):
    """Options of the ant colony: the colony, its budget, the choice rule and the pheromone rule."""

    ants: int = Field(10, ge=1, le=1000,
                      description="Number of ants (robots); also the tours of an iteration. More ants explore "
                                  "more per iteration, in proportionally more time.")
    iterations: int = Field(20, ge=1, le=100_000,
                            description="Budget: iterations of `ants` tours each (failed tours included).")
    variant: Literal["mmas", "elitist", "as"] = Field(
        "mmas", description="Pheromone rule: MAX-MIN Ant System (Stuetzle and Hoos 2000), elitist Ant System or "
                            "Ant System (Dorigo, Maniezzo and Colorni 1996).")
    alpha: float = Field(2.0, ge=0, le=10,
                         description="Weight alpha of the pheromone in the choice (literature: 1); larger follows "
                                     "trails more strictly. A trail that leads away from the goal must outweigh the "
                                     "heuristic's 3^beta.")
    beta: float = Field(3.0, ge=0, le=50,
                        description="Weight beta of the heuristic 1 / (1 + detour of the move, cells); larger "
                                    "keeps the ants nearer a shortest line.")
    rho: float = Field(0.3, gt=0, le=1,
                       description="Evaporation rate rho per iteration (literature: 0.02-0.2 for MMAS over long "
                                   "runs, 0.5 for AS); larger forgets old trails faster, as a "
                                   "budget of some tens of iterations needs.")
    deposit: float = Field(1.0, gt=0, le=1e9,
                           description="Deposit constant Q: a tour of length L lays Q / L on its cells (with the "
                                       "automatic initial pheromone it only scales the layer).")
    q0: float = Field(0.5, ge=0, le=1,
                      description="Probability of taking the best free candidate outright (Ant Colony System's "
                                  "q0; 0: always the proportional draw).")
    elitist_weight: float = Field(5.0, ge=0, le=1e6,
                                  description="elitist: weight e of the best tour's deposit (Dorigo et al. 1996 used "
                                              "a few elitist ants).")
    p_best: float = Field(0.05, gt=0, lt=1,
                          description="mmas: probability of building the best tour again at convergence, which "
                                      "sets tau_min / tau_max (Stuetzle and Hoos 2000: 0.05).")
    first_trail: Literal["best", "max"] = Field(
        "best", description="mmas: the first update lays the best tour at tau_max and every other cell at tau_min "
                            "(best), or sets every cell to tau_max to evaporate from there (max: Stuetzle and Hoos "
                            "2000). The first tours are long depth-first walks; best lets the next ones follow "
                            "the trail at once.")
    best_every: int = Field(1, ge=0, le=100_000,
                            description="mmas: the best tour so far lays pheromone every k-th iteration, the "
                                        "iteration's best otherwise (1: always the best so far, which keeps one "
                                        "sharp trail; 0: always the iteration's).")
    walk_steps: int = Field(0, ge=0, le=1_000_000_000,
                            description="Steps a walk may take before it is given up (0: 4 per free cell "
                                        "connected to the start plus 4 times the sum of the sides, 4 (W + H) on a "
                                        "grid: a depth-first walk enters a cell at most twice).")
    patience: int = Field(2, ge=0, le=1000,
                          description="Steps an ant waits for a cell held by another ant before it may give way "
                                      "or step aside.")
    give_way: float = Field(0.5, gt=0, le=1,
                            description="Probability a step that an ant held up `patience` steps gives way "
                                        "(a random back-off breaks every deadlock).")
    tidy_window: int = Field(64, ge=0, le=1_000_000,
                             description="Every tour is pulled taut over free cells looking this many cells ahead "
                                         "(0: only its loops are cut), as swarmpath.path.tidy does by default.")
    best_window: int = Field(256, ge=0, le=1_000_000,
                             description="A new best tour is pulled taut again looking this many cells ahead "
                                         "(larger straightens more, in more time).")


class Cells:
    """The flat padded cells of a grid of array shape ``shape`` (``(H, W)`` or ``(Z, Y, X)``) as
    the colony's kernels index them (:mod:`swarmpath.kernels.aco_state`)."""

    def __init__(self, shape: tuple[int, ...]):
        self.dims = len(shape)
        self.padded = tuple(int(v) + 2 for v in shape)
        self.size = int(np.prod(self.padded))
        self.strides = tuple(int(v) for v in np.cumprod((1,) + self.padded[::-1][:-1]))  # x, y[, z]
        self._inner = (slice(1, -1),) * self.dims

    def flat(self, coords: np.ndarray) -> np.ndarray:
        """int64: the flat cells of ``coords`` ``(k, dims)`` ``(x, y[, z])``."""
        return ((np.asarray(coords, dtype=np.int64) + 1) @ np.array(self.strides, dtype=np.int64)).astype(np.int64)

    def coords(self, flat: np.ndarray) -> np.ndarray:
        """int64 ``(..., dims)``: the coordinates ``(x, y[, z])`` of flat cells (any shape)."""
        return np.stack(np.unravel_index(np.asarray(flat, dtype=np.int64), self.padded)[::-1], axis=-1) - 1

    def pad(self, a: np.ndarray) -> np.ndarray:
        """``a`` (the grid's shape) flat, with a border of zeros."""
        out = np.zeros(self.padded, dtype=a.dtype)
        out[self._inner] = a
        return out.reshape(-1)

    def inner(self, flat: np.ndarray) -> np.ndarray:
        """A view of a flat padded array as the grid's shape, without its border."""
        return flat.reshape(self.padded)[self._inner]


def connected(blocked: np.ndarray, cell) -> np.ndarray:
    """bool, the grid's shape: the free cells connected to ``cell`` ``(x, y[, z])``, in 2D or 3D (the
    face-connected labelling of :func:`swarmpath.problem.reachable_cells`: without corner cutting a
    diagonal move is two straight ones)."""
    free = ~np.asarray(blocked, dtype=bool)
    labels, _ = ndimage.label(free)
    lab = labels[tuple(int(v) for v in cell)[::-1]]
    return labels == lab if lab else np.zeros(free.shape, dtype=bool)


def nest_cells(problem, n: int) -> np.ndarray:
    """The ants' first cells ``(n, dims)``: the start point, then the free cells connected to it
    (in the start zone when the problem has one) nearest it by octile distance (ties: z, then
    row, then column). :class:`~swarmpath.errors.InputError` when there are fewer than ``n``."""
    start = tuple(int(v) for v in problem.start_point)
    cand = connected(problem.grid.blocked, start)
    if problem.start_cell is None:
        cand &= problem.grid.start
    cells = np.argwhere(cand)[:, ::-1]  # (x, y[, z])
    if len(cells) < n:
        where = "in the start zone" if problem.start_cell is None else "connected to the start cell"
        raise InputError(f"only {len(cells)} free cells are {where} {start}; {n} ants need {n}", field="ants")
    d = ks.octile_to(cells, start)
    near = np.flatnonzero(d <= np.partition(d, n - 1)[n - 1])  # only the n nearest (and their ties) are sorted
    order = near[np.lexsort((*cells[near].T, d[near]))]
    return cells[order[:n]].astype(np.int64)


class ACOPlanner:
    """Ant colony optimisation with the ants as robots (see the module docstring).

    Parameters
    ----------
    options : ACOOptions
    hooks : PlanHooks, optional
        ``recording`` (which frames to keep), ``progress(iterations done, iterations)``
        after every call of the kernel, ``on_step(AgentFrame)`` after every step; ``stop``
        checked between calls of the kernel (a fraction of a second each).
    """

    name = "aco"

    def __init__(self, options: ACOOptions | None = None, hooks: PlanHooks | None = None):
        self.options = options or ACOOptions()
        self.hooks = hooks or PlanHooks()

    @classmethod
    def from_options(cls, options: ACOOptions, hooks: PlanHooks | None = None) -> ACOPlanner:
        return cls(options, hooks)

    def colony(self, problem, nest: np.ndarray) -> ks.Colony:
        """The kernel's state: the ants on ``nest`` ``(n, dims)``, uniform pheromone, the budgets
        (``problem`` a 2D :class:`~swarmpath.problem.Problem` or a voxel problem)."""
        o = self.options
        blocked = problem.grid.blocked
        g = Cells(blocked.shape)
        n = len(nest)
        goal = g.pad(problem.goal_mask() & ~blocked).astype(np.uint8)
        need = n * blocked.size * 8  # each ant's tabu list and walk, int32 a cell each
        if need > MAX_STATE_BYTES:
            size = " x ".join(str(v) for v in blocked.shape[::-1])
            raise InputError(f"{n} ants on {size} cells need {need / 2**30:.1f} GiB for their tabu lists and "
                             f"walks; at most {MAX_STATE_BYTES / 2**30:.0f} GiB", field="ants")
        free_cells = int(connected(blocked, nest[0]).sum())
        walk = o.walk_steps or WALK_STEPS_PER_CELL * free_cells + 4 * sum(blocked.shape)
        at = g.flat(nest)
        occ = np.full(g.size, ks.EMPTY, dtype=np.int32)
        occ[at] = np.arange(n, dtype=np.int32)
        visits = np.zeros(g.size, dtype=np.int64)
        visits[at] = 1
        start, goal_cell = (g.flat(np.array([v]))[0] for v in (problem.start_point, problem.goal_cell))
        sc = np.zeros(1, dtype=ks.SCALARS)
        s = sc[0]
        s["start"], s["goal"], s["dims"] = start, goal_cell, g.dims
        s["stride_y"], s["stride_z"] = g.strides[1], g.strides[2] if g.dims == 3 else g.size
        s["iter_budget"], s["per_iter"] = o.iterations, o.ants
        s["step_limit"] = problem.given_step_limit or 0
        s["walk_limit"] = walk
        s["step_cap"] = (o.iterations + 2) * walk
        s["status"] = ks.RUNNING
        s["variant"], s["best_every"], s["patience"] = _VARIANTS[o.variant], o.best_every, o.patience
        s["window"], s["best_window"] = o.tidy_window, o.best_window
        s["trail_start"] = o.first_trail == "best"
        s["alpha"], s["beta"], s["rho"], s["q"], s["q0"] = o.alpha, o.beta, o.rho, o.deposit, o.q0
        s["elite"], s["p_best"], s["yield_p"] = o.elitist_weight, o.p_best, o.give_way
        s["best_len"] = s["ibest_len"] = s["part_dist"] = np.inf
        s["seen_token"] = 1
        off, cost, box, nbox, cheb = ks.move_tables(g.dims, g.strides)
        hdist = np.empty((2, g.size))
        axes = np.ogrid[tuple(slice(0, v) for v in g.padded)][::-1]  # x, y[, z], padded
        for row, target in ((ks.TO_GOAL, problem.goal_cell), (ks.TO_START, problem.start_point)):
            hdist[row] = ks.octile_gaps(*(np.abs(a - (int(t) + 1)) for a, t in zip(axes, target))).reshape(-1)
        if g.dims == 2:
            legal, scr = legal_bits(blocked), make_scratch(np.zeros((1, 1, 1), dtype=bool))
        else:
            legal, scr = legal_move_bits(blocked), make_scratch(blocked)
        tau = np.ones(g.size, dtype=np.float64)
        m = len(off)
        c = ks.Colony(
            legal=g.pad(legal.astype(np.uint32)), goal=goal, free=g.pad(~blocked).astype(np.uint8),
            off=off, cost=cost, box=box, nbox=nbox, cheb=cheb, hdist=hdist, scr=scr,
            tau=tau, taua=tau.copy(), dtau=np.zeros(g.size), occ=occ,
            mark=np.zeros((n, g.size), dtype=np.int32), stack=np.zeros((n, g.size), dtype=np.int32),
            depth=np.zeros(n, dtype=np.int64), pos=at.copy(), src=at.copy(),
            moved=np.zeros(n, dtype=np.int64), heading=np.zeros(n, dtype=np.int64),
            counted=np.zeros(n, dtype=np.bool_), trip=np.zeros(n, dtype=np.int32),
            tsteps=np.zeros(n, dtype=np.int64), waited=np.zeros(n, dtype=np.int64),
            want=np.full(n, ks.EMPTY, dtype=np.int64),
            best=np.zeros(g.size, dtype=np.int64), ibest=np.zeros(g.size, dtype=np.int64),
            part=np.zeros(g.size, dtype=np.int64), visits=visits, seen=np.zeros(g.size, dtype=np.int64),
            history=np.full(o.iterations, np.nan), cand=np.zeros(m, dtype=np.int64),
            weight=np.zeros(m), busy=np.zeros(m, dtype=np.bool_), events=np.zeros((n, 2), dtype=np.int64),
            tally=np.zeros(7, dtype=np.int64),
            scalars=sc,
        )
        for i in range(n):  # ant 0 stands on the start: its walk is a tour; the others first walk to the goal
            if i > 0 and goal[at[i]]:  # (one that stands on the goal already walks back)
                new_walk(c, i, ks.TO_START, True)
            else:
                new_walk(c, i, ks.TO_GOAL, i == 0)
        return c

    def plan(self, problem: Problem, rng: np.random.Generator) -> PlanResult:
        o = self.options
        params = o.to_dict()
        t0 = time.perf_counter()
        empty_stats = {"iterations": 0, "evaluations": 0, "tours_found": 0, "history": []}
        if not problem.connected():  # a labelling, never the goal distance
            return failed(self.name, problem, "unreachable", params, stats=empty_stats,
                          timings={"plan_s": time.perf_counter() - t0})
        nest = nest_cells(problem, o.ants)
        self.hooks.stop.check()
        start = tuple(int(v) for v in problem.start_point)
        c = self.colony(problem, nest)
        self.hooks.stop.check()
        if problem.at_goal(start):
            return self._result(problem, c, params, t0, t0, [], [], [], [], done=True)
        trails, leaders, frames, frame_steps = self._run(problem, c, rng)
        sv = c.scalars[0]
        if sv["best_n"] == 0 and len(nest) > 1 and sv["status"] != ks.DONE_STEPS:
            # no tour at all: the ants cannot get past each other (a corridor one cell wide with no
            # passing place between the ends keeps their order for ever); one ant always arrives
            tried = {"ants": len(nest), "steps": int(sv["step"]), "ant_steps": {k: int(v) for k, v in zip(TALLY, c.tally)}}
            c = self.colony(problem, nest[:1])
            trails, leaders, frames, frame_steps = self._run(problem, c, rng)
            res = self._result(problem, c, params, t0, time.perf_counter(), trails, leaders, frames, frame_steps)
            res.stats["fallback"] = {
                "reason": "the colony found no tour: its ants blocked each other", **tried}
            return res
        return self._result(problem, c, params, t0, time.perf_counter(), trails, leaders, frames, frame_steps)

    def _run(self, problem, c: ks.Colony, rng: np.random.Generator):
        """Run the kernel in blocks until the colony stops; returns the trail, leader, frame and
        frame-step pieces (cells flat)."""
        hooks = self.hooks
        rec = hooks.recording
        g = Cells(problem.grid.blocked.shape)
        n = len(c.pos)
        sv = c.scalars[0]
        keep_frames = rec.mode in ("all", "every")
        block = 1 if hooks.on_step is not None else BLOCK_STEPS
        if keep_frames:
            block = max(1, min(block, FRAME_BLOCK_BYTES // (4 * g.dims * n)))
        sv["log_frames"] = keep_frames
        log = ks.AntLog(np.zeros((block, g.dims), dtype=np.int64), np.zeros(block, dtype=np.int64),
                        np.zeros((block if keep_frames else 1, n, g.dims), dtype=np.int32))
        lead = int(ka.leader_of(c))
        sv["leader"] = lead
        at = g.coords(c.pos)
        trails, leaders = [at[lead:lead + 1]], [np.array([lead], dtype=np.int64)]
        frames, frame_steps = ([at.astype(np.int32)[None]], [np.zeros(1, dtype=np.int64)]) if keep_frames else ([], [])
        if hooks.on_step is not None:
            hooks.on_step(AgentFrame(0, at, lead))
        link = RngLink(rng)
        rs = link.load()
        every = rec.every if rec.mode == "every" else 1
        pending = None  # the last frame of a block, kept in case it is the run's last
        kept = sum(f.nbytes for f in frames)
        chunks = Chunks(first=min(block, 16), cap=block)  # calls a fraction of a second long
        while sv["status"] == ks.RUNNING:
            hooks.stop.check()
            first = int(sv["step"]) + 1
            t = time.perf_counter()
            if hooks.stop is NEVER:
                k = int(ka.colony_steps(c, log, rs, block, False))
            else:  # a stop check after every long step, and a fraction of a second of short ones
                k = int(ka.colony_steps(c, log, rs, chunks.size, True))
            chunks.done(k, time.perf_counter() - t)
            link.store(rs)
            trails.append(log.trail[:k].copy())
            leaders.append(log.leaders[:k].copy())
            if keep_frames and k:
                steps = np.arange(first, first + k, dtype=np.int64)
                keep = steps % every == 0
                frames.append(log.frames[:k][keep].copy())
                frame_steps.append(steps[keep])
                kept += frames[-1].nbytes
                rec.account(kept, int(steps[-1]))
                pending = None if keep[-1] else (log.frames[k - 1].copy(), steps[-1])
            if hooks.on_step is not None and k:
                hooks.on_step(AgentFrame(int(sv["step"]), g.coords(c.pos), int(sv["leader"]),
                                         layers={"pheromone": g.inner(c.tau)}))
            if hooks.progress is not None:
                hooks.progress(int(sv["iters"]), int(sv["iter_budget"]))
        if pending is not None:
            frames.append(pending[0][None])
            frame_steps.append(np.array([pending[1]], dtype=np.int64))
        return trails, leaders, frames, frame_steps

    def _result(self, problem, c: ks.Colony, params: dict, t0: float, t_run: float, trails, leaders,
                frames, frame_steps, done: bool = False) -> PlanResult:
        sv = c.scalars[0]
        blocked = problem.grid.blocked
        g = Cells(blocked.shape)
        start = tuple(int(v) for v in problem.start_point)
        n = len(c.pos)
        if done:  # the start is a goal cell
            path, status, reason = np.array([start], dtype=np.int64), SOLVED, "goal"
            lead = int(ka.leader_of(c))
            at = g.coords(c.pos)
            trails, leaders = [at[lead:lead + 1]], [np.array([lead])]
            if self.hooks.recording.mode in ("all", "every"):
                frames, frame_steps = [at.astype(np.int32)[None]], [np.zeros(1, dtype=np.int64)]
        elif sv["best_n"] > 0:
            path, status, reason = g.coords(c.best[: sv["best_n"]]), SOLVED, "goal"
        else:
            part = g.coords(c.part[: sv["part_n"]]) if sv["part_n"] > 0 else np.array([start], dtype=np.int64)
            path = tidy(part, blocked) if self.options.tidy_window and g.dims == 2 else part
            status = APPROXIMATE
            reason = "step_limit" if sv["status"] == ks.DONE_STEPS else "budget"
        trail = np.concatenate(trails).astype(np.int64)
        agents = AgentRecord(
            trail=trail, leader=np.concatenate(leaders).astype(np.int64), robots=n,
            frames=np.concatenate(frames).astype(np.int32) if frames else None,
            frame_steps=np.concatenate(frame_steps).astype(np.int64) if frame_steps else np.zeros(0, dtype=np.int64),
            visited=g.inner(c.visits) > 0,
        )
        history = [None if not np.isfinite(v) else float(v) for v in c.history[: int(sv["iters"])]]
        stats = {"iterations": int(sv["iters"]), "evaluations": int(sv["evals"]), "tours_found": int(sv["found"]),
                 "steps": int(sv["step"]), "history": history,
                 "ant_steps": {k: int(v) for k, v in zip(TALLY, c.tally)}}
        t_end = time.perf_counter()
        timings = {"plan_s": t_end - t0, "colony_s": t_run - t0}
        layers = {"pheromone": np.where(blocked, np.nan, g.inner(c.tau)), "visits": g.inner(c.visits).astype(np.float64)}
        end = tuple(int(v) for v in path[-1])
        return PlanResult(
            planner=self.name, status=status, reason=reason, path=path.astype(np.int64), start=start,
            end=end, parameters=params, timings=timings, agents=agents, layers=layers,
            stats=stats, summary={"variant": self.options.variant},
        )


def memory_needs(o: ACOOptions, problem) -> dict[str, int]:
    """The colony's part of a run's memory estimate: per cell of the grid grown by its border,
    96 bytes (136 in a voxel world, with the voxel string pulling's scratch) plus each ant's
    tabu list and walk (8 bytes a cell an ant); in a voxel world also the third coordinate of
    every recorded frame and trail step; and the steps of ``iterations`` tours of the
    depth-first walk through the free cells (at most the run's step limit, when it sets one)."""
    blocked = problem.grid.blocked
    cells = int(np.prod([v + 2 for v in blocked.shape]))
    steps = o.iterations * max(1, int((~blocked).sum()))
    if problem.given_step_limit is not None:
        steps = min(steps, int(problem.given_step_limit))
    if blocked.ndim == 2:
        return {"grid": cells * (96 + 8 * o.ants), "steps": steps}
    return {"grid": cells * (136 + 8 * o.ants) + (steps + 2) * (8 * o.ants + 8), "steps": steps}


def unused_options(o: ACOOptions, problem) -> dict[str, str]:
    """The options a run of ``o`` does not use, and why: each pheromone rule has its own."""
    idle = {}
    if o.variant != "elitist":
        idle["elitist_weight"] = "used only with {variant} elitist"
    if o.variant != "mmas":
        idle.update({k: "used only with {variant} mmas"
                     for k in ("p_best", "first_trail", "best_every")})
    return idle


SPEC = register(PlannerSpec(
    name="aco",
    memory=memory_needs,
    options=ACOOptions,
    factory=ACOPlanner.from_options,
    description="Ant colony optimisation: the robots are ants shuttling between start and goal under the motion "
                "rules (MAX-MIN Ant System).",
    knowledge="grid",
    moves_agents=True,
    agents_option="ants",
    unused=unused_options,
))


def plan_voxels_aco(problem, options: ACOOptions, rng: np.random.Generator, *, recording: Recording = Recording(),
                    stop: Stop = NEVER) -> PlanResult:
    """The colony in a voxel world (the registered 3D form): the same kernel, options and stats,
    the ants' frames as the simulation; ``stop`` checked as in 2D."""
    return ACOPlanner(options, PlanHooks(recording=recording, stop=stop)).plan(problem, rng)


register_3d("aco", plan_voxels_aco)
