"""D* Lite: one robot that senses, the baseline of local planning (Koenig and Likhachev 2002).

The robot plans under the *freespace assumption*: cells it has not sensed are
free. It keeps a D* Lite search (:mod:`swarmpath.kernels.dstar_lite`, the
optimised version with the key modifier ``k_m``) of the goal distance over the
believed map of a :class:`~swarmpath.sensing.world.LocalWorld`, 8-connected
with moves of 1 and sqrt 2 and no corner cutting. A step, in the world's order:

1. *sense*: the robot senses from its cell (``problem.sensor``; without one,
   the whole map at every step: a full-knowledge problem is planned once and
   walked); the world reports the cells whose believed status changed (newly
   blocked, or freed where a mover has left);
2. *replan*: the search updates the vertices those changes touch and computes
   the shortest path again, reusing every distance that did not change (step 0:
   the first search);
3. *move*: the robot takes, among the moves the world allows now (every cell
   the move touches sensed at this step and free of movers now,
   :meth:`~swarmpath.sensing.world.LocalWorld.legal_bits_at`), the one of least
   ``c + g`` (ties: straight or diagonal first, by ``tie_break``, then in
   :data:`~swarmpath.cells.MOVES` order). A mover's cells in range are believed
   blocked, so the best neighbour is never one a mover holds: the robot takes
   the next best, or waits when no allowed move leads anywhere;
4. the movers move, around the robot's new cell.

*When the believed map cuts the goal off*: without movers the believed
obstacles are real and the unknown cells optimistic, so the goal is proven
unreachable: status ``failed`` / ``unreachable``. With movers the cut may be a
mover's cells (seen now, or remembered where one was: the shared map frees
them only once sensed again), so the map of known walls alone decides
(:meth:`~swarmpath.sensing.world.LocalWorld.known_walls`): no way there either
is the same proof; otherwise the robot takes one move towards the goal on the
walls' map (a full search, counted in ``stats["wall_steps"]``), or waits when
that move is not allowed now (a mover is in the way), and senses again.

Results: ``solved`` / ``goal`` when the robot stands where ``problem.at_goal``
holds; ``approximate`` / ``step_limit`` at the step budget (the smaller of the
problem's step limit and ``max_steps``; a problem that may not know its goal
distance and gives no limit has :func:`~swarmpath.problem.default_step_limit`
without one). The path is the robot's walk without its loops
(:func:`swarmpath.path.remove_loops`); the agent record is the walk itself, with
``known_at`` and the movers' cells when the problem is local. ``summary`` holds the
``result.json`` keys of local planning: ``sensing``, ``sensor_model``,
``first_arrival_step``, ``distance_travelled`` ``{"first", "total"}``,
``known_fraction``, ``repairs`` (replans after a change of the map) and
``repair_time_s`` ``{"total", "max"}`` (seconds: timings, so they differ from run
to run). ``stats``: ``iterations`` (searches: the first and every replan),
``evaluations`` (vertices expanded), ``history`` (the believed distance to the goal
at every step, None while there is none). The layer ``expanded`` is the believed
distance to the goal of every cell the search has expanded and believes free, cells (NaN elsewhere):
the search's footprint; live frames carry it too, as it grows. The planner draws no random numbers;
the movers draw from their own stream (``problem.mover_seed``).

*In a voxel world* (:func:`plan_dstar_lite3`, the registered 3D form) one robot plans with D* Lite on the 26-neighbour moves, with the same options.
It takes the options of the 2D planner (:class:`~swarmpath.planners.dstar_lite.DStarLiteOptions`;
``octile`` is the exact distance on an empty 26-connected volume here) and runs the 2D
planner's step over the voxels, with the search of :mod:`swarmpath.kernels.dstar_lite` (its volume part)
(26 neighbours, moves 1, sqrt 2, sqrt 3, every voxel of a move's box free):

1. *sense*: the robot senses from its voxel (``problem.sensor``: the ball of radius ``R``,
   ``disc``, or the voxels in line of sight in it, ``los``; :func:`swarmpath.sensing.sensors.sense3`;
   without a sensor, the whole map), and the voxels it sensed blocked for the first time are
   the map's changes. Unknown voxels are believed free;
2. *replan*: the search updates the voxels those changes touch and computes the shortest path
   on the believed map again (step 0: the first search);
3. *move*: among the moves allowed now (every voxel of the move's box sensed at this step and
   free, :meth:`~swarmpath.sensing.belief.VoxelBelief.legal_bits`), the one of least ``c + g``
   (ties: fewer changed axes first, or more with ``tie_break`` diagonal, then :data:`MOVES3`
   order). A robot of ``R < sqrt 2`` senses only its face neighbours and plans straight moves
   only; one of ``R < sqrt 3`` plans no space diagonals.

*Movers* (the problem's ``movers`` on tracks and ``walkers`` random walkers, placed away from the
start and the goal from the movers' own stream ``problem.mover_seed``:
:func:`swarmpath.world.movers.run_movers`) move once a step after the robot, around it, as in 2D: the robot senses a voxel a mover covers as
blocked (a mover hides what is behind it) until it senses it free again, the search repairs both
kinds of change, the robot never enters a voxel a mover covers now, and a believed map that cuts
the goal off is decided on the known walls alone (the voxels believed blocked but for those a mover
was seen on): no way there either is ``failed`` / ``unreachable``, else the robot takes one move
towards the goal on the walls' map when it is allowed now, or waits (``stats["wall_steps"]``). The
agent record's ``movers`` is every mover's anchor voxel at every step. Without movers the world is
static, so a believed map that cuts the goal off proves it unreachable. Results: ``solved`` /
``goal`` where ``problem.at_goal`` holds; ``approximate`` / ``step_limit`` at the budget (the smaller of the problem's step
limit, with sensing at least the number of free voxels, and ``max_steps``). The path is the
walk without its loops; the frames are the walk itself. ``summary``: ``sensing``,
``sensor_model``, ``first_arrival_step``, ``distance_travelled`` ``{"first", "total"}``,
``known_fraction``, ``repairs``, ``repair_time_s`` and ``movers`` (the random walkers). The
layer ``expanded`` is the believed distance to the goal of every voxel the search expanded
and believes free (NaN elsewhere). It draws no random numbers; the stop is checked every
step and between chunks of a search.
"""

from __future__ import annotations

import math
import time
from dataclasses import replace
from itertools import product
from typing import Literal

import numpy as np
from pydantic import Field

from ..cells import MOVE_COST, MOVE_COST3, MOVES, MOVES3, STAY, octile_length
from ..errors import InputError
from ..kernels import dstar_lite as kd
from ..kernels.grids import padded
from ..path import remove_loops
from ..problem import Problem, default_step_limit
from ..search.geodesic import geodesic_distance, padded_index
from ..sensing.belief import VoxelBelief
from ..sensing.world import LocalWorld
from ..stop import NEVER, Chunks
from ..swarm.simulate import Recording
from ..world.movers import run_movers
from .base import (
    APPROXIMATE,
    FAILED,
    SOLVED,
    AgentFrame,
    AgentRecord,
    PlanHooks,
    PlanResult,
)
from .options import PlannerOptions
from .registry import PlannerSpec, register, register_3d

_NONE = np.zeros(0, dtype=np.int64)
_AXES = (MOVES3 != 0).sum(axis=1)



def compute_in_chunks(compute, search, chunks: Chunks, stop) -> None:
    """Make ``search`` consistent with ``compute(search, size)`` (a kernel that expands at most
    ``size`` nodes and returns how many it expanded) in chunks of expansions sized by ``chunks``,
    ``stop`` checked between two."""
    while True:
        size, t = chunks.size, time.perf_counter()
        done = int(compute(search, size))
        if done < size:
            return
        chunks.done(done, time.perf_counter() - t)
        stop.check()

class DStarLiteOptions(PlannerOptions):
    """Options of D* Lite: the heuristic, the tie-break of the robot's moves, a step budget."""

    heuristic: Literal["octile", "zero"] = Field(
        "octile", description="Estimate h of the distance from the robot to a cell: octile (exact on an empty "
                              "8-connected grid) or zero (no heuristic: more cells expanded). Both admissible and "
                              "consistent, as the key modifier needs, and counts of moves, as the exact keys need.")
    tie_break: Literal["straight", "diagonal"] = Field(
        "straight", description="Among the robot's moves of equal c + g (exact: distances are counts of moves), "
                                "take a straight one first or a diagonal one first.")
    max_steps: int = Field(0, ge=0, le=1_000_000_000,
                           description="Step budget: the robot stops after this many steps (0: the problem's step "
                                       "limit alone; else the smaller of the two).")


class DStarLitePlanner:
    """D* Lite with one sensing robot (see the module docstring).

    Parameters
    ----------
    options : DStarLiteOptions
    hooks : PlanHooks, optional
        ``recording`` (the frames kept), ``progress(step, budget)`` and ``on_step(frame)`` every step.
    """

    name = "dstar-lite"

    def __init__(self, options: DStarLiteOptions | None = None, hooks: PlanHooks | None = None):
        self.options = options or DStarLiteOptions()
        self.hooks = hooks or PlanHooks()

    def budget(self, problem: Problem) -> int:
        """The step budget on ``problem`` (see the module docstring)."""
        if problem.given_step_limit is not None:
            limit = problem.given_step_limit
        elif problem.knows_distance:
            limit = problem.step_limit
        else:
            limit = default_step_limit(problem.grid, math.inf)
        return min(limit, self.options.max_steps) if self.options.max_steps else limit

    def plan(self, problem: Problem, rng: np.random.Generator) -> PlanResult:
        o, hooks = self.options, self.hooks
        t0 = time.perf_counter()
        pos = np.array([problem.start_point], dtype=np.int64)
        world = LocalWorld(problem, pos)
        limit = self.budget(problem)
        walk, history = [pos[0].copy()], []
        search = None
        repairs, repair_s, wall_steps, status = [], 0.0, 0, None
        chunks = Chunks(first=4096)
        if hooks.on_step is not None:
            hooks.on_step(AgentFrame.local(0, pos, 0, world))
        while True:
            hooks.stop.check()
            step = len(walk) - 1
            changes = world.sense(pos, step)
            if problem.at_goal(pos[0]):
                status, reason = SOLVED, "goal"
                break
            if step >= limit:
                status, reason = APPROXIMATE, "step_limit"
                break
            t = time.perf_counter()
            if search is None:
                search = self._start(problem, world, pos[0])
                self._compute(search, chunks)
                repair_s = time.perf_counter() - t
            elif changes:
                kd.update_cells(search, changes.blocked, changes.freed, int(pos[0, 0]), int(pos[0, 1]))
                self._compute(search, chunks)
                repairs.append(time.perf_counter() - t)
            elif not kd.start_consistent(search):  # a safeguard: the paper's walk never enters such a cell
                kd.update_cells(search, _NONE, _NONE, int(pos[0, 0]), int(pos[0, 1]))
                self._compute(search, chunks)
            g = float(kd.start_distance(search))
            history.append(g if math.isfinite(g) else None)
            bits = world.legal_bits_at(pos)
            if math.isfinite(g):
                m = int(kd.best_move(search, int(bits[0]), o.tie_break == "diagonal"))
            else:
                m = self._wall_move(problem, world, pos[0], int(bits[0])) if problem.movers else None
                wall_steps += 1
                if m is None:
                    status, reason = FAILED, "unreachable"
                    break
            new = pos + MOVES[max(m, STAY)]
            world.move_movers(pos, new)
            pos = new
            if m > STAY:
                kd.move_start(search, int(pos[0, 0]), int(pos[0, 1]))
            walk.append(pos[0].copy())
            if hooks.progress is not None:
                hooks.progress(step + 1, limit)
            if hooks.on_step is not None:
                hooks.on_step(AgentFrame.local(step + 1, pos, 0, world, layers={"expanded": expanded_layer(search)}))
        if len(history) < len(walk):
            history.append(None if status != SOLVED else 0.0)
        trail = np.array(walk, dtype=np.int64)
        params = o.to_dict()
        stats = {"iterations": 1 + len(repairs) if search is not None else 0,
                 "evaluations": int(search.scalars[0]["expanded"]) if search is not None else 0,
                 "wall_steps": wall_steps, "history": history}
        summary = {**world.summary(), "repairs": len(repairs),
                   "repair_time_s": {"total": float(sum(repairs)), "max": float(max(repairs, default=0.0))}}
        agents = self._record(problem, world, trail)
        timings = {"plan_s": time.perf_counter() - t0, "search_s": repair_s + float(sum(repairs))}
        start = tuple(int(v) for v in trail[0])
        if status == FAILED:
            path = trail[:1]
        else:
            path = remove_loops(trail, problem.grid.shape)
        layers = {"expanded": expanded_layer(search)} if search is not None else {}
        return PlanResult(planner=self.name, status=status, reason=reason, path=path, start=start,
                          end=tuple(int(v) for v in path[-1]), parameters=params, timings=timings, agents=agents,
                          layers=layers, stats=stats, summary=summary)

    def _compute(self, search: kd.DStarArrays, chunks: Chunks) -> None:
        """The search made consistent (:func:`swarmpath.kernels.dstar_lite.compute`)."""
        compute_in_chunks(kd.compute, search, chunks, self.hooks.stop)

    def _start(self, problem: Problem, world: LocalWorld, cell: np.ndarray) -> kd.DStarArrays:
        """The search over the believed map after the first sensing, the robot at ``cell``."""
        free = padded(~world.believed_blocked)
        goal = padded(problem.goal_mask())
        search = kd.new_arrays(free, goal, kd.HEURISTICS[self.options.heuristic], diagonal=self.diagonal(problem))
        kd.start_search(search, int(cell[0]), int(cell[1]))
        return search

    @staticmethod
    def diagonal(problem: Problem) -> bool:
        """Whether the robot plans diagonal moves: a sensor of ``R < sqrt 2`` never senses the diagonal
        neighbours, so the world never allows those moves, and the search is 4-connected."""
        return problem.sensor is None or problem.sensor.radius**2 >= 2 - 1e-9

    @staticmethod
    def _wall_move(problem: Problem, world: LocalWorld, cell: np.ndarray, bits: int) -> int | None:
        """The move towards the goal on the map of known walls (STAY when it is not allowed now);
        None when the walls alone cut the goal off."""
        walls = world.known_walls()
        dist = geodesic_distance(walls, problem.goal_cell)
        x, y = int(cell[0]), int(cell[1])
        if not math.isfinite(dist[y, x]):
            return None
        h, w = walls.shape
        best, move = math.inf, STAY
        for m in range(1, 9):
            dx, dy = int(MOVES[m, 0]), int(MOVES[m, 1])
            nx, ny = x + dx, y + dy
            if not (0 <= nx < w and 0 <= ny < h) or walls[ny, nx] or (dx and dy and (walls[y, nx] or walls[ny, x])):
                continue
            if dx and dy and not DStarLitePlanner.diagonal(problem):
                continue
            if MOVE_COST[m] + dist[ny, nx] < best - 1e-9:
                best, move = MOVE_COST[m] + dist[ny, nx], m
        return move if (bits >> move) & 1 else STAY

    def _record(self, problem: Problem, world: LocalWorld, trail: np.ndarray) -> AgentRecord:
        walked = AgentRecord.walk(trail, self.hooks.recording)
        visited = np.zeros(problem.grid.shape, dtype=bool)
        visited[trail[:, 1], trail[:, 0]] = True
        local = problem.local
        return replace(walked, visited=visited, known_at=np.array(world.known_at, dtype=np.int32) if local else None,
                       movers=world.mover_track())


def expanded_layer(search: kd.DStarArrays | None) -> np.ndarray | None:
    """float ``(H, W)``: the believed distance to the goal of the cells ``search`` has expanded
    (those with a finite ``g``) and believes free, cells; NaN elsewhere (a cell sensed blocked
    may keep the ``g`` of before). None before the first search."""
    if search is None:
        return None
    sc = search.scalars[0]
    shape = (int(sc["h"]) + 2, int(sc["w"]) + 2)
    g = search.g.reshape(shape)[1:-1, 1:-1]
    out = np.full(g.shape, np.nan)
    done = (g < kd.NO_PATH) & (search.free.reshape(shape)[1:-1, 1:-1] != 0)
    out[done] = (g[done] >> 32).astype(np.float64) + (g[done] & ((1 << 32) - 1)).astype(np.float64) * math.sqrt(2)
    return out


SPEC = register(PlannerSpec(
    name="dstar-lite",
    options=DStarLiteOptions,
    factory=DStarLitePlanner,
    description="D* Lite: one robot that senses, replanning under the freespace assumption (Koenig, Likhachev 2002).",
    knowledge="full",
    moves_agents=True,
    local=True,
))


# --------------------------------------------------------------------------- voxel worlds


def _padded(mask: np.ndarray) -> np.ndarray:
    zs, ys, xs = mask.shape
    out = np.zeros((zs + 2, ys + 2, xs + 2), dtype=np.uint8)
    out[1:-1, 1:-1, 1:-1] = mask
    return out


def max_axes(sensor) -> int:
    """The most axes a planned move changes: those whose voxels the sensor always reaches
    (``R**2 >= 1, 2, 3``); 3 without a sensor."""
    if sensor is None:
        return 3
    r2 = sensor.radius**2 + 1e-9
    return 3 if r2 >= 3 else (2 if r2 >= 2 else 1)


def budget3(problem: Problem, options: DStarLiteOptions) -> int:
    """The step budget of a run (see the module docstring)."""
    if problem.given_step_limit is not None:
        limit = problem.given_step_limit
    else:
        limit = problem.step_limit
        if problem.sensor is not None:  # an explorer may need to look into every free voxel
            limit = max(limit, int((~problem.grid.blocked).sum()))
    return min(limit, options.max_steps) if options.max_steps else limit


def plan_dstar_lite3(problem: Problem, options: DStarLiteOptions, *, stop=NEVER,
                     recording: Recording = Recording()) -> PlanResult:
    """D* Lite with one sensing robot on ``problem`` (see the module docstring)."""
    o = options
    t0 = time.perf_counter()
    grid = problem.grid
    zs, ys, xs = grid.shape
    dims = (xs, ys, zs)
    belief = VoxelBelief(grid.blocked, problem.sensor)
    limit = budget3(problem, o)
    pos = np.array(problem.start_cell, dtype=np.int64)
    walk = [pos.copy()]
    movers = run_movers(problem.movers, problem.walkers, grid.blocked, [pos, grid.goal_cell], problem.mover_seed)
    mask = None if movers is None else movers.mask  # a read-only view the movers update in place
    if mask is not None and mask[pos[2], pos[1], pos[0]]:
        i = next(i for i, c in enumerate(movers.footprints()) if (c == pos).all(axis=1).any())
        raise InputError(f"covers the robot's start voxel {tuple(pos.tolist())} at step 0", field=f"movers[{i}]")
    track = [] if movers is None else [movers.cells]
    mover_seen = np.zeros(grid.shape, dtype=bool)
    wall_steps = 0
    search = None
    repairs: list[float] = []
    first_s = 0.0
    chunks = Chunks(first=4096)
    status = reason = None

    def compute():
        compute_in_chunks(kd.compute3, search, chunks, stop)

    while True:
        stop.check()
        step = len(walk) - 1
        new = belief.sense(pos, step, mask)
        if mask is not None:
            mover_seen |= mask & belief.sensed_now  # a voxel a mover was seen on is no wall
        if problem.at_goal(pos):
            status, reason = SOLVED, "goal"
            break
        if step >= limit:
            status, reason = APPROXIMATE, "step_limit"
            break
        s = padded_index(pos, dims)
        t = time.perf_counter()
        if search is None:
            search = kd.new_arrays3(_padded(~belief.believed_blocked), _padded(problem.goal_mask()),
                                    kd.HEURISTICS3[o.heuristic], max_axes(problem.sensor))
            kd.start_search3(search, s)
            compute()
            first_s = time.perf_counter() - t
        elif len(new):
            z, rest = np.divmod(new, xs * ys)
            y, x = np.divmod(rest, xs)
            p = ((z + 1) * (ys + 2) + y + 1) * (xs + 2) + x + 1
            now = belief.believed_blocked.reshape(-1)[new]
            kd.update_cells3(search, p[now], p[~now], s)
            compute()
            repairs.append(time.perf_counter() - t)
        elif not kd.start_consistent3(search):  # a safeguard, as in 2D
            kd.update_cells3(search, np.zeros(0, np.int64), np.zeros(0, np.int64), s)
            compute()
        bits = belief.legal_bits(pos)
        if math.isfinite(kd.start_distance3(search)):
            m = int(kd.best_move3(search, bits, o.tie_break == "diagonal"))
        else:
            m = None if movers is None else _wall_move3(problem, belief.believed_blocked & ~mover_seen, pos, bits)
            wall_steps += 1
            if m is None:
                status, reason = FAILED, "unreachable"
                break
        new_pos = pos + MOVES3[max(m, 0)]
        if movers is not None:
            movers.step(pos, new_pos)
            track.append(movers.cells)
        pos = new_pos
        if m > 0:
            kd.move_start3(search, padded_index(pos, dims))
        walk.append(pos.copy())
    trail = np.array(walk, dtype=np.int64)
    path = trail[:1] if status == FAILED else remove_loops(trail, grid.shape)
    travelled = octile_length(trail)
    summary = {
        "sensing": None if problem.sensor is None else problem.sensor.radius,
        "sensor_model": None if problem.sensor is None else problem.sensor.model,
        "first_arrival_step": len(trail) - 1 if status == SOLVED else None,
        "distance_travelled": {"first": travelled if status == SOLVED else None, "total": travelled},
        "known_fraction": belief.known_fraction,
        "repairs": len(repairs),
        "repair_time_s": {"total": float(sum(repairs)), "max": float(max(repairs, default=0.0))},
        "movers": len(problem.movers) + problem.walkers,
    }
    stats = {"iterations": 1 + len(repairs) if search is not None else 0,  # as the 2D planner counts them
             "evaluations": int(search.scalars[0]["expanded"]) if search is not None else 0,
             "wall_steps": wall_steps}
    layers = {"expanded": expanded_layer3(search, grid.shape)} if search is not None else {}
    timings = {"plan_s": time.perf_counter() - t0, "search_s": first_s + float(sum(repairs))}
    start = tuple(int(v) for v in trail[0])
    return PlanResult("dstar-lite", status, reason, path, start, tuple(int(v) for v in path[-1]), o.to_dict(),
                      timings, agents=replace(AgentRecord.walk(trail, recording),
                                              movers=np.stack(track) if track else None),
                      layers=layers, stats=stats, summary=summary)


def _wall_move3(problem: Problem, walls: np.ndarray, pos: np.ndarray, bits: int) -> int | None:
    """The move towards the goal on the map of known ``walls`` (0, staying, when it is not allowed
    now); None when the walls alone cut the goal off."""
    dist = geodesic_distance(walls, problem.goal_cell)
    if not math.isfinite(dist[pos[2], pos[1], pos[0]]):
        return None
    size = walls.shape[::-1]
    best, move = math.inf, 0
    for m in range(1, len(MOVES3)):
        box = [pos + e for e in product(*((0, d) for d in MOVES3[m].tolist()))]  # no corner or edge cut
        if _AXES[m] > max_axes(problem.sensor) or not all(
                all(0 <= v < n for v, n in zip(c, size)) and not walls[c[2], c[1], c[0]] for c in box):
            continue
        x, y, z = (pos + MOVES3[m]).tolist()
        if MOVE_COST3[m] + dist[z, y, x] < best - 1e-9:
            best, move = MOVE_COST3[m] + dist[z, y, x], m
    return move if (bits >> move) & 1 else 0


def expanded_layer3(search: kd.DStar3Arrays, shape) -> np.ndarray:
    """float ``(Z, Y, X)``: the believed distance to the goal of the voxels ``search`` expanded and
    believes free; NaN elsewhere."""
    zs, ys, xs = shape
    g = search.g.reshape(zs + 2, ys + 2, xs + 2)[1:-1, 1:-1, 1:-1]
    free = search.free.reshape(zs + 2, ys + 2, xs + 2)[1:-1, 1:-1, 1:-1] != 0
    out = np.full(g.shape, np.nan)
    done = (g < kd.NO_PATH3) & free
    v = g[done]
    out[done] = (v >> 42) + ((v >> 21) & ((1 << 21) - 1)) * math.sqrt(2) + (v & ((1 << 21) - 1)) * math.sqrt(3)
    return out


def _plan3d(problem: Problem, options, rng: np.random.Generator, *, recording=Recording(), stop=NEVER) -> PlanResult:
    """The registered 3D form (draws nothing from ``rng``)."""
    return plan_dstar_lite3(problem, options, stop=stop, recording=recording)


register_3d("dstar-lite", _plan3d, senses=True)
