"""A*: the optimal baseline (Hart, Nilsson and Raphael 1968).

A best-first search over the 8-connected grid of the simulator (moves 1 and
sqrt 2 cells, no corner cutting, the border a wall) from the start cell,
ordered by ``f = g + w h``: ``g`` the path length found so far and ``h`` the
octile distance to the goal (the exact distance on an empty grid, so
admissible and consistent), cells. Each cell is expanded at most once; the
search stops when it expands a goal cell (within the goal tolerance) and the
path is walked back through the predecessors. With ``w = 1`` the path is a
shortest one; ``w > 1`` is weighted A* (Pohl 1970), at most ``w`` times the
shortest, usually with fewer expansions. Equal ``f`` go to the deeper cell
(larger ``g``, compared to 1/2048 of a cell on a 1024 x 1024 grid: see
:mod:`swarmpath.kernels.astar`), then the lower cell index: the usual
tie-break that keeps A* from expanding whole plateaus in open space. With a goal tolerance ``r`` the heuristic aims at the goal disc:
``max(0, octile - r sqrt(1 + (sqrt 2 - 1)^2))``, still admissible and
consistent (a disc of Euclidean radius ``r`` reaches octile ``1.082 r``).

The planner has ``knowledge="full"``: an exact search of the problem is what
it is. It draws no random numbers (the same result for every seed). By default
(``expand="jump_points"``) the search is jump point search,
:func:`swarmpath.kernels.jps.jump_point_search` (Harabor and Grastien 2011, the
variant without corner cutting): the same ordering over the jump points of
the grid only, with the same path length (another path of that length may
come out) and far fewer nodes expanded; ``expand="cells"`` is the cell-by-cell
kernel :func:`swarmpath.kernels.astar.astar`. See the kernels' modules for
why they are hand-written.

Results: ``solved`` with the path; ``failed`` / ``unreachable`` when the
search runs out of cells; ``approximate`` / ``budget`` when ``max_expansions``
runs out (the path to the expanded node nearest the goal by the heuristic) and
``approximate`` / ``step_limit`` when the path has more moves than the
problem's step limit (cut there, as the robot walking it would stop). The
layer ``expanded`` is the path length from the start of every expanded node,
cells (NaN elsewhere): the search's footprint, the jump points alone by default (made from
the list of expanded jump points when first read, as ``explored`` is).
The stats count the nodes ``expanded`` and ``pushed``, and with jump points the
moves ``scanned`` by the jumps that reached one. ``explored`` is the order of the search:
the rank in which each node was expanded.

*In a voxel world* (:func:`plan_voxels_astar`, the planner's registered 3D form) the search is
:func:`swarmpath.kernels.astar.voxel_astar` on the same 26-neighbour moves as the swarm (1,
sqrt 2, sqrt 3, no corner cutting: every voxel of a move's box free), with the same options and
results; its ``expanded`` layer is the path length from the start of every voxel it reached (NaN
elsewhere).
"""

from __future__ import annotations

import threading
import time
from contextlib import contextmanager
from typing import Literal, NamedTuple

import numpy as np
from pydantic import Field

from ..cells import octile_length
from ..errors import InputError
from ..kernels import astar as ka
from ..kernels import jps as kj
from ..kernels.astar import cell_bits, tie_scale
from ..kernels.bucket_search import move_offsets
from ..search.geodesic import padded_index, padded_cells
from ..kernels.grids import legal_bits
from ..problem import Problem, default_step_limit, disc_cells, disc_mask
from ..stop import NEVER, Chunks
from .base import APPROXIMATE, FAILED, SOLVED, Later, Layers, PlanHooks, PlanResult
from .options import PlannerOptions
from .registry import PlannerSpec, register, register_3d


class AStarOptions(PlannerOptions):
    """Options of A*: the heuristic, its weight, the tie-break and the expansion budget."""

    heuristic: Literal["octile", "euclidean", "zero"] = Field(
        "octile", description="Estimate of the distance left, cells: octile (exact on an empty 8-connected grid), "
                              "euclidean (weaker), zero (Dijkstra's algorithm). All admissible.")
    weight: float = Field(1.0, ge=1.0, le=10.0,
                          description="Heuristic weight w of f = g + w h (Pohl 1970): 1 gives shortest paths; "
                                      "w > 1 paths at most w times the shortest, in fewer expansions.")
    tie_break: Literal["deep", "shallow"] = Field(
        "deep", description="Equal f go to the cell of larger g (deep, the usual choice: fewer expansions) "
                            "or smaller g (shallow).")
    max_expansions: int = Field(0, ge=0, le=1_000_000_000,
                                description="Budget: nodes expanded at most, cells or jump points (0: no limit; "
                                            "every node is expanded at most once, so the search always ends).")
    expand: Literal["jump_points", "cells"] = Field(
        "jump_points", description="What the search expands: jump_points (jump point search, Harabor and "
                                   "Grastien 2011: the same path lengths, far fewer nodes; expanded and "
                                   "max_expansions count jump points) or cells (every cell it reaches). "
                                   "Voxel worlds expand voxels either way.")


#: The node records of jump point search kept for the next search of the thread, up to this many
#: cells (64 MiB): a search then touches only the records of the nodes it reaches, memory
#: already mapped, where fresh records would cost a page fault on each page first written.
KEEP_RECORDS = 1 << 22
_kept = threading.local()


@contextmanager
def _records(cells: int):
    """``(rec, gen, closed)`` for :func:`swarmpath.kernels.jps.jps_begin`: node records of at least
    ``cells`` rows (the thread's kept ones when large enough), a stamp none of them holds, and
    room for the list of expanded nodes. They are the caller's until the block ends (a search
    nested in a hook gets its own)."""
    if cells >= kj.NO_PARENT:
        raise InputError(f"a grid of {cells} padded cells is too large for jump point search (at most "
                         f"{kj.NO_PARENT - 1}); use expand=cells", field="expand")
    rec, gen, closed = getattr(_kept, "records", None) or (None, 0, None)
    _kept.records = None
    if rec is None or rec.shape[0] < cells or gen >= kj.MAX_STAMP:
        rec, gen = np.zeros((cells, 2), dtype=np.uint64), 0
    index = np.int32 if cells < 2**31 else np.int64
    if closed is None or closed.shape[0] < cells or closed.dtype != index:
        closed = np.empty(cells, dtype=index)
    gen += 1
    try:
        yield rec, gen, closed
    finally:
        if rec.shape[0] <= KEEP_RECORDS:
            _kept.records = (rec, gen, closed)


@contextmanager
def _boards(shape: tuple[int, int]):
    """Arrays for the :class:`~swarmpath.kernels.jps.Boards` of a grid of ``shape`` (the thread's kept
    ones when of that shape, else new ones, kept afterwards up to :data:`KEEP_RECORDS` cells):
    the caller's until the block ends."""
    b = getattr(_kept, "boards", None)
    _kept.boards = None
    rows, cols = kj.board_shapes(shape)
    if b is None or b.row_words.shape != rows or b.col_words.shape != cols:
        b = kj.Boards(np.empty(rows, dtype=np.uint64), np.empty(cols, dtype=np.uint64))
    try:
        yield b
    finally:
        if shape[0] * shape[1] <= KEEP_RECORDS:
            _kept.boards = b


class _Footprint(NamedTuple):
    """What a jump point search expanded: the nodes in order (flat indices of the grid padded by one
    cell) and their path lengths, cells; the layer and the order over the grid are made from it
    when read (two arrays the size of the grid, which would cost more than the search)."""

    nodes: np.ndarray
    g: np.ndarray
    shape: tuple[int, int]

    def _cells(self) -> tuple[np.ndarray, np.ndarray]:
        w2 = self.shape[1] + 2
        return self.nodes // w2 - 1, self.nodes % w2 - 1

    def layer(self) -> np.ndarray:
        """float ``(H, W)``: the path length of each expanded node, NaN elsewhere."""
        out = np.full(self.shape, np.nan)
        out[self._cells()] = self.g
        return out

    def order(self) -> np.ndarray:
        """int ``(H, W)``: the rank (1, 2, ...) in which each node was expanded, 0 elsewhere."""
        h, w = self.shape
        out = np.zeros(self.shape, dtype=np.int32 if (h + 2) * (w + 2) < 2**31 else np.int64)
        out[self._cells()] = np.arange(1, len(self.nodes) + 1, dtype=out.dtype)
        return out


class _Task(NamedTuple):
    """What the search reads of a problem: the obstacles, the start and goal cells ``(x, y)``, and the
    goal tolerance (cells)."""

    blocked: np.ndarray
    start: tuple[int, int]
    goal: tuple[int, int]
    tolerance: float


class AStarPlanner:
    """A* on the problem's grid (see the module docstring).

    Parameters
    ----------
    options : AStarOptions
    hooks : PlanHooks, optional
        ``progress`` is called once, ``(1, 1)``, when the search ends; ``stop`` is checked between
        chunks of expansions.
    """

    name = "astar"

    def __init__(self, options: AStarOptions | None = None, hooks: PlanHooks | None = None):
        self.options = options or AStarOptions()
        self.hooks = hooks or PlanHooks()

    def plan(self, problem: Problem, rng: np.random.Generator) -> PlanResult:
        task = _Task(problem.grid.blocked, problem.start_point, problem.goal_cell, problem.goal_tolerance)
        return self._plan(task, lambda moves: self._step_limit(problem, moves))

    def _plan(self, task: "_Task", step_limit) -> PlanResult:
        o = self.options
        params = o.to_dict()
        t0 = time.perf_counter()
        search = self._jump_points if o.expand == "jump_points" else self._cells
        outcome, path, layer, stats, order = search(task)
        t_search = time.perf_counter()
        if self.hooks.progress is not None:
            self.hooks.progress(1, 1)
        stats = {"iterations": 1, "evaluations": stats["pushed"], **stats, "history": [None]}
        sx, sy = (int(v) for v in task.start)
        if outcome == ka.EXHAUSTED:
            return PlanResult(planner=self.name, status=FAILED, reason="unreachable",
                              path=np.array([(sx, sy)], dtype=np.int64), start=(sx, sy), end=(sx, sy),
                              parameters=params, layers=Layers({"expanded": layer}), stats=stats,
                              timings={"plan_s": time.perf_counter() - t0, "search_s": t_search - t0}, explored=order)
        status, reason = (SOLVED, "goal") if outcome == ka.FOUND else (APPROXIMATE, "budget")
        limit = step_limit(len(path) - 1)
        if len(path) - 1 > limit:
            path = path[: limit + 1]
            status, reason = APPROXIMATE, "step_limit"
        stats["history"] = [octile_length(path) if status == SOLVED else None]
        return PlanResult(planner=self.name, status=status, reason=reason, path=path, start=(sx, sy),
                          end=tuple(path[-1]), parameters=params, layers=Layers({"expanded": layer}), stats=stats,
                          timings={"plan_s": time.perf_counter() - t0, "search_s": t_search - t0}, explored=order)

    def _cells(self, task: "_Task") -> tuple[int, np.ndarray | None, np.ndarray, dict, np.ndarray]:
        """A* cell by cell (:func:`swarmpath.kernels.astar.astar`): ``(outcome, path, layer, stats,
        order)``, ``order`` the rank in which each cell was expanded (0: never)."""
        o = self.options
        h, w = task.blocked.shape
        sx, sy = task.start
        gx, gy = task.goal
        legal = legal_bits(task.blocked).reshape(-1)
        mask = disc_mask((h, w), task.goal, task.tolerance).astype(np.uint8).reshape(-1)
        g = np.full(h * w, np.inf)
        index = np.int32 if h * w < 2**31 else np.int64  # half the memory the search walks: 0.9 of the time
        parent = np.full(h * w, -1, dtype=index)
        order = np.zeros(h * w, dtype=index)
        slack = task.tolerance * ka.OCTILE_PER_RADIUS
        kind, deep = ka.HEURISTICS[o.heuristic], o.tie_break == "deep"
        shift, scale = ka.cell_bits(h * w), ka.tie_scale(h * w)
        heap, counts, best_h = ka.astar_begin(w, sy * w + sx, gy * w + gx, kind, slack, float(o.weight), deep, g,
                                              shift, scale)

        def resume(heap, pause):
            return ka.astar_resume(legal, w, gy * w + gx, mask, kind, slack, float(o.weight), deep,
                                   int(o.max_expansions), g, parent, order, shift, scale, heap, counts, best_h, pause)

        outcome = self._search(resume, heap)
        end, expanded, pushed = counts[3], counts[2], counts[1]
        layer = np.where(order.reshape(h, w) > 0, g.reshape(h, w), np.nan)
        path = None if outcome == ka.EXHAUSTED else ka.walk_back(parent, w, end)
        return outcome, path, layer, {"expanded": int(expanded), "pushed": int(pushed)}, order.reshape(h, w)

    def _jump_points(self, task: "_Task") -> tuple[int, np.ndarray | None, np.ndarray, dict, np.ndarray]:
        """Jump point search (:func:`swarmpath.kernels.jps.jump_point_search`): ``(outcome, path,
        layer, stats, order)``; the layer (the path length of the expanded jump points) and
        ``order`` (the rank in which each was expanded, 0: not a jump point expanded) as
        :class:`~swarmpath.planners.base.Later`, made from the expanded nodes when read."""
        o = self.options
        h, w = task.blocked.shape
        w2 = w + 2
        n = (h + 2) * w2
        sx, sy = task.start
        gx, gy = task.goal
        slack = task.tolerance * ka.OCTILE_PER_RADIUS
        src, goal = (sy + 1) * w2 + sx + 1, (gy + 1) * w2 + gx + 1
        kind, deep, shift, scale = ka.HEURISTICS[o.heuristic], o.tie_break == "deep", ka.cell_bits(n), ka.tie_scale(n)
        with _records(n) as (rec, gen, closed), _boards((h, w)) as kept:
            bits = kj.boards(task.blocked, disc_cells((h, w), task.goal, task.tolerance), out=kept)
            heap, counts, best_h = kj.jps_begin(w2, src, goal, kind, slack, float(o.weight), deep, rec, gen, shift,
                                                scale)

            def resume(heap, pause):
                return kj.jps_resume(bits, w2, goal, kind, slack, float(o.weight), deep, int(o.max_expansions), rec,
                                     gen, closed, shift, scale, heap, counts, best_h, pause)

            outcome = self._search(resume, heap)
            end, expanded, pushed, scanned = counts[4], counts[2], counts[1], counts[3]
            footprint = _Footprint(closed[:expanded].copy(), kj.jps_expanded(rec, closed, expanded), (h, w))
            path = None if outcome == ka.EXHAUSTED else kj.jps_walk_back(rec, w2, end)
        stats = {"expanded": int(expanded), "pushed": int(pushed), "scanned": int(scanned)}
        return outcome, path, Later(footprint.layer), stats, Later(footprint.order)

    def _search(self, resume, heap) -> int:
        """Run a search to its end by ``resume(heap, pause) -> (outcome, heap)``: in chunks of
        expansions with the run's stop checked between two (one call when nothing can stop it)."""
        stop = self.hooks.stop
        if stop is NEVER:
            return int(resume(heap, 0)[0])
        chunks = Chunks(first=16384)
        while True:
            size, t = chunks.size, time.perf_counter()
            outcome, heap = resume(heap, size)
            if outcome != ka.PAUSED:
                return int(outcome)
            chunks.done(size, time.perf_counter() - t)
            stop.check()

    @staticmethod
    def _step_limit(problem: Problem, moves: int) -> int:
        """The problem's step limit, or ``moves`` when it is surely no smaller: the default limit is at
        least :func:`~swarmpath.problem.default_step_limit` without a distance, and asking for
        the limit itself would search the goal distance of the whole grid."""
        if problem.given_step_limit is not None:
            return problem.given_step_limit
        if moves <= default_step_limit(problem.grid, float("inf")):
            return moves
        return problem.step_limit


SPEC = register(PlannerSpec(
    name="astar",
    bytes_per_cell=48,
    options=AStarOptions,
    factory=AStarPlanner,
    description="A* with the octile heuristic: shortest paths, the optimal baseline (Hart, Nilsson, Raphael 1968).",
    knowledge="full",
))


# --------------------------------------------------------------------------- voxel worlds


def _padded_flags(mask: np.ndarray) -> np.ndarray:
    zs, ys, xs = mask.shape
    out = np.zeros((zs + 2, ys + 2, xs + 2), dtype=np.uint8)
    out[1:-1, 1:-1, 1:-1] = mask
    return out.reshape(-1)


def plan_voxels_astar(problem: Problem, options: AStarOptions) -> PlanResult:
    """A* on ``problem`` with the ``astar`` planner's ``options``."""
    o = options
    params = o.to_dict()
    t0 = time.perf_counter()
    grid = problem.grid
    zs, ys, xs = grid.shape
    start = tuple(int(v) for v in problem.start_cell)
    corners = _padded_flags(~grid.blocked)
    mask = _padded_flags(problem.goal_mask())
    n = corners.shape[0]
    g = np.full(n, np.inf)
    parent = np.full(n, -1, dtype=np.int64)
    dims = (xs, ys, zs)
    offset, cost, box, box_len = move_offsets(dims)
    outcome, end, expanded, pushed = ka.voxel_astar(
        corners, mask, padded_index(start, dims), padded_index(problem.goal_cell, dims),
        np.array(dims, dtype=np.int64), offset, cost,
        box, box_len, ka.HEURISTICS3[o.heuristic], problem.goal_tolerance * ka.OCTILE3_PER_RADIUS,
        float(o.weight), o.tie_break == "deep", int(o.max_expansions), g, parent, cell_bits(n), tie_scale(n))
    t_search = time.perf_counter()
    vol = g.reshape(zs + 2, ys + 2, xs + 2)[1:-1, 1:-1, 1:-1]
    layer = np.where(np.isfinite(vol), vol, np.nan)  # reached voxels; the closed ones are a subset
    summary = {"expanded": int(expanded), "pushed": int(pushed)}
    timings = {"plan_s": 0.0, "search_s": t_search - t0}
    if outcome == ka.EXHAUSTED:
        timings["plan_s"] = time.perf_counter() - t0
        return PlanResult("astar", FAILED, "unreachable", np.array([start]), start, start, params, timings,
                          layers={"expanded": layer}, summary=summary)
    path = padded_cells(ka.walk_parents(parent, end), dims)
    status, reason = (SOLVED, "goal") if outcome == ka.FOUND else (APPROXIMATE, "budget")
    moves = len(path) - 1
    if problem.given_step_limit is not None:
        limit = problem.given_step_limit
    else:  # the default limit is at least this without the goal distance (which would search the volume)
        limit = moves if moves <= default_step_limit(grid, float("inf")) else problem.step_limit
    if moves > limit:
        path = path[: limit + 1]
        status, reason = APPROXIMATE, "step_limit"
    timings["plan_s"] = time.perf_counter() - t0
    end_cell = tuple(int(v) for v in path[-1])
    return PlanResult("astar", status, reason, path, start, end_cell, params, timings, layers={"expanded": layer},
                      summary=summary)


def _plan3d(problem: Problem, options, rng: np.random.Generator, *, recording=None, stop=None) -> PlanResult:
    """The registered 3D form: one search or descent (a stop is checked around it)."""
    return plan_voxels_astar(problem, options)


register_3d("astar", _plan3d)
