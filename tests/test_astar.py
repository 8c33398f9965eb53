"""A*: shortest paths (the lengths of the bucket-queue Dijkstra), the kernel against a plain
heapq A*, weighted A*'s bound, the budget, the goal tolerance and the step limit."""

from __future__ import annotations

import heapq
import math

import numpy as np
import pytest
from conftest import reachable_pairs
from hypothesis import given
from hypothesis import strategies as st

from swarmpath.cells import MOVE_COST, MOVES, SQRT2
from swarmpath.errors import InputError
from swarmpath.kernels import astar as ka
from swarmpath.path import is_valid_path
from swarmpath.planners import get_spec, make_planner
from swarmpath.planners.solve import solve
from swarmpath.problem import problem_from_blocked
from swarmpath.search.geodesic import geodesic_distance


def plan(problem, seed=0, **options):
    return make_planner("astar", options).plan(problem, np.random.default_rng(seed))


def reference_astar(blocked, start, goal, kind="octile", weight=1.0, deep=True):
    """A plain heapq A* with the kernel's keys ``(f, tie << shift | cell)``: ``(length or None, expanded)``."""
    h, w = blocked.shape
    gx, gy = goal
    shift, scale = ka.cell_bits(h * w), ka.tie_scale(h * w)
    tie_max = (1 << (53 - shift)) - 1

    def key(gv, cell):
        t = min(int(gv * scale + 0.5), tie_max)
        return ((tie_max - t) if deep else t) << shift | cell

    def est(x, y):
        dx, dy = float(abs(x - gx)), float(abs(y - gy))
        if kind == "octile":
            lo = min(dx, dy)
            return max(0.0, max(dx, dy) - lo + SQRT2 * lo)
        return math.sqrt(dx * dx + dy * dy) if kind == "euclidean" else 0.0

    def legal(x, y, dx, dy):
        nx, ny = x + dx, y + dy
        if not (0 <= nx < w and 0 <= ny < h) or blocked[ny, nx]:
            return False
        return dx == 0 or dy == 0 or (not blocked[y, nx] and not blocked[ny, x])

    src = start[1] * w + start[0]
    g = {src: 0.0}
    closed = set()
    heap = [(weight * est(*start), key(0.0, src))]
    while heap:
        _, k = heapq.heappop(heap)
        v = k & ((1 << shift) - 1)
        if v in closed:
            continue
        closed.add(v)
        x, y = v % w, v // w
        if (x, y) == tuple(goal):
            return g[v], len(closed)
        for m in range(1, 9):
            dx, dy = int(MOVES[m, 0]), int(MOVES[m, 1])
            u = v + dy * w + dx
            if not legal(x, y, dx, dy) or u in closed:
                continue
            gu = g[v] + float(MOVE_COST[m])
            if gu < g.get(u, math.inf):
                g[u] = gu
                heapq.heappush(heap, (gu + weight * est(x + dx, y + dy), key(gu, u)))
    return None, len(closed)


@given(reachable_pairs(max_side=20, max_density=0.4))
def test_solved_paths_are_shortest_valid_and_from_start_to_goal(case):
    blocked, start, goal, _ = case
    p = problem_from_blocked(blocked, start, goal, goal_tolerance=0.0)
    res = plan(p)
    assert res.status == "solved" and res.reason == "goal"
    assert is_valid_path(res.path, blocked)
    assert tuple(res.path[0]) == start and tuple(res.path[-1]) == goal
    assert res.path_length == pytest.approx(geodesic_distance(blocked, start)[goal[1], goal[0]], abs=1e-9)


@given(reachable_pairs(max_side=14, max_density=0.4), st.sampled_from(["octile", "euclidean", "zero"]),
       st.sampled_from([1.0, 1.5, 3.0]), st.booleans())
def test_the_kernel_expands_what_a_plain_astar_expands(case, heuristic, weight, deep):
    blocked, start, goal, _ = case
    p = problem_from_blocked(blocked, start, goal, goal_tolerance=0.0)
    res = plan(p, heuristic=heuristic, weight=weight, tie_break="deep" if deep else "shallow", expand="cells")
    length, expanded = reference_astar(blocked, start, goal, heuristic, weight, deep)
    assert res.stats["expanded"] == expanded
    assert res.path_length == pytest.approx(length, abs=1e-9)
    assert np.isfinite(res.layers["expanded"]).sum() == expanded


@given(reachable_pairs(max_side=20, max_density=0.35), st.floats(1.0, 5.0))
def test_weighted_astar_is_within_its_weight_of_the_shortest(case, weight):
    blocked, start, goal, _ = case
    p = problem_from_blocked(blocked, start, goal, goal_tolerance=0.0)
    res = plan(p, weight=weight, expand="cells")  # jump points: tests/test_jps.py
    best = geodesic_distance(blocked, start)[goal[1], goal[0]]
    assert res.success and is_valid_path(res.path, blocked)
    assert best - 1e-9 <= res.path_length <= weight * best + 1e-9


@given(reachable_pairs(max_side=16, max_density=0.3), st.floats(0.0, 4.0))
def test_with_a_goal_tolerance_it_reaches_the_nearest_cell_of_the_goal_disc(case, tol):
    blocked, start, goal, _ = case
    p = problem_from_blocked(blocked, start, goal, goal_tolerance=tol)
    res = plan(p)
    from_start = geodesic_distance(blocked, start)
    assert res.success and p.at_goal(res.path[-1]) and is_valid_path(res.path, blocked)
    assert res.path_length == pytest.approx(from_start[p.goal_mask()].min(), abs=1e-9)


def test_the_octile_heuristic_expands_fewer_cells_than_weaker_ones():
    blocked = np.zeros((40, 60), bool)
    blocked[5:35, 30] = True
    p = problem_from_blocked(blocked, (5, 20), (55, 20), goal_tolerance=0.0)
    expanded = {h: plan(p, heuristic=h, expand="cells").stats["expanded"] for h in ("octile", "euclidean", "zero")}
    assert expanded["octile"] < expanded["euclidean"] < expanded["zero"]
    lengths = {h: plan(p, heuristic=h).path_length for h in ("octile", "euclidean", "zero")}
    assert len({round(v, 9) for v in lengths.values()}) == 1


def test_an_unreachable_goal_fails_after_the_search_runs_out():
    blocked = np.zeros((9, 9), bool)
    blocked[3:6, 3] = blocked[3:6, 5] = blocked[3, 3:6] = blocked[5, 3:6] = True
    p = problem_from_blocked(blocked, (0, 0), (4, 4), goal_tolerance=0.0, check_reachable=False)
    res = plan(p, expand="cells")
    assert res.status == "failed" and res.reason == "unreachable" and res.path.tolist() == [[0, 0]]
    assert res.stats["expanded"] == int((~blocked).sum()) - 1  # every cell outside the box
    jumps = plan(p)
    assert jumps.status == "failed" and jumps.reason == "unreachable" and jumps.path.tolist() == [[0, 0]]
    assert 0 < jumps.stats["expanded"] < res.stats["expanded"]


def test_out_of_expansions_it_returns_the_path_to_the_cell_nearest_the_goal():
    p = problem_from_blocked(np.zeros((10, 30), bool), (1, 5), (28, 5), goal_tolerance=0.0)
    res = plan(p, max_expansions=6, expand="cells")
    assert res.status == "approximate" and res.reason == "budget" and res.stats["expanded"] == 6
    assert is_valid_path(res.path, p.grid.blocked) and res.path[-1].tolist() == [6, 5]


def test_out_of_jump_points_it_returns_the_path_to_the_jump_point_nearest_the_goal():
    blocked = np.zeros((30, 40), bool)
    blocked[5:25, 10] = blocked[5:25, 20] = blocked[5:25, 30] = True
    p = problem_from_blocked(blocked, (1, 15), (38, 15), goal_tolerance=0.0)
    res = plan(p, max_expansions=3)
    assert res.status == "approximate" and res.reason == "budget" and res.stats["expanded"] == 3
    assert is_valid_path(res.path, blocked) and tuple(res.path[0]) == (1, 15)
    reached = res.layers["expanded"]
    assert np.isfinite(reached).sum() == 3 and np.isfinite(reached[res.path[-1][1], res.path[-1][0]])


def test_a_path_longer_than_the_step_limit_is_cut_there():
    p = problem_from_blocked(np.zeros((10, 40), bool), (1, 5), (38, 5), goal_tolerance=0, step_limit=5)
    res = plan(p)
    assert res.status == "approximate" and res.reason == "step_limit" and len(res.path) == 6
    assert res.path[-1].tolist() == [6, 5]


def test_it_plans_from_a_start_zone_and_ignores_the_seed():
    from swarmpath.planners.check import check_problems

    p = check_problems()["start zone"]
    a, b = plan(p, seed=1), plan(p, seed=99)
    assert a.success and p.grid.start[a.start[1], a.start[0]] and p.at_goal(a.path[-1])
    assert np.array_equal(a.path, b.path) and a.stats == b.stats


def test_it_runs_through_solve_with_the_full_problem():
    assert get_spec("astar").knowledge == "full" and not get_spec("astar").moves_agents
    blocked = np.zeros((12, 20), bool)
    blocked[2:10, 8] = True
    p = problem_from_blocked(blocked, (2, 6), (18, 3), goal_tolerance=0.0)
    res = solve(p, "astar", rng=3)
    assert res.success and res.agents is not None and res.robots == 1
    assert res.stats["iterations"] == 1 and res.stats["history"] == [pytest.approx(res.path_length)]
    assert res.stats["evaluations"] >= res.stats["expanded"] > 0


def test_options_are_checked_against_their_ranges():
    with pytest.raises(InputError, match=r"weight: must be in \[1, 10\], got 0.5"):
        make_planner("astar", {"weight": 0.5})
    with pytest.raises(InputError, match="one of octile, euclidean, zero"):
        make_planner("astar", {"heuristic": "manhattan"})


def test_the_disc_allowance_bounds_the_octile_distance_of_a_unit_circle():
    angles = np.linspace(0, np.pi / 2, 10001)
    octile = np.maximum(np.cos(angles), np.sin(angles)) + (SQRT2 - 1) * np.minimum(np.cos(angles), np.sin(angles))
    assert octile.max() == pytest.approx(ka.OCTILE_PER_RADIUS, abs=1e-7) and octile.max() <= ka.OCTILE_PER_RADIUS


@given(reachable_pairs(max_side=30, max_density=0.35))
def test_the_footprint_is_made_when_read_once_and_kept_by_the_walk_and_a_copy(case):
    """The ``expanded`` layer and ``explored`` of jump point search are made from the expanded
    nodes when read: each once, the same for the result with its walk and for a pickled copy."""
    import pickle

    blocked, start, goal, _ = case
    res = plan(problem_from_blocked(blocked, start, goal, goal_tolerance=0.0))
    walked = res.with_walk()
    copy = pickle.loads(pickle.dumps(walked))
    order, layer = res.explored, res.layers["expanded"]
    assert res.explored is order and res.layers["expanded"] is layer and walked.explored is order
    assert order.shape == layer.shape == blocked.shape and (order > 0).sum() == res.stats["expanded"]
    assert np.array_equal(np.isfinite(layer), order > 0) and sorted(order[order > 0]) == list(
        range(1, res.stats["expanded"] + 1))
    assert np.array_equal(copy.explored, order) and np.array_equal(copy.layers["expanded"], layer, equal_nan=True)
    assert dict(res.layers).keys() == {"expanded"} and layer[start[1], start[0]] == 0.0
