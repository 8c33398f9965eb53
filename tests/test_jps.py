"""Jump point search: the bit boards against the grid they pack, the path lengths against the
cell-by-cell A* and the bucket-queue Dijkstra (random grids, goal discs, weights), and the optimal
lengths of MovingAI scenarios (shipped small maps; the shared benchmark map when present)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from conftest import SHARED_MAPS, reachable_pairs
from hypothesis import given
from hypothesis import strategies as st

from swarmpath.kernels import jps as kj
from swarmpath.path import is_valid_path
from swarmpath.planners import make_planner
from swarmpath.problem import problem_from_blocked
from swarmpath.search.geodesic import geodesic_distance
from swarmpath.world.maps import read_movingai, read_scen

DATA = Path(__file__).parent / "data"


def plan(problem, **options):
    return make_planner("astar", options).plan(problem, np.random.default_rng(0))


def board_bit(board, line, pos):
    return bool((int(board[line, pos // 64]) >> (pos % 64)) & 1)


@given(st.integers(1, 70), st.integers(1, 140), st.integers(0, 2**32 - 1), st.floats(0.0, 0.6))
def test_the_boards_hold_the_padded_grid_its_transpose_and_the_stops_of_every_straight_jump(h, w, seed, density):
    rng = np.random.default_rng(seed)
    blocked = rng.random((h, w)) < density
    goal = (int(rng.integers(w)), int(rng.integers(h)))
    b = kj.boards(blocked, (np.array([goal[1]]), np.array([goal[0]])))
    free = np.zeros((h + 2, w + 2), bool)
    free[1:-1, 1:-1] = ~blocked
    goals = np.zeros_like(free)
    goals[goal[1] + 1, goal[0] + 1] = True
    for y in range(h + 2):
        for x in range(w + 2):
            assert board_bit(b.rows, y, x) == free[y, x] and board_bit(b.cols, x, y) == free[y, x]
    for y in range(1, h + 1):
        for x in range(1, w + 1):
            def stop(nx, ny, cx, cy, sx, sy):  # stepping from (cx, cy) to (nx, ny), sides (sx, sy)
                forced = any(free[ny + s * sy, nx + s * sx] and not free[cy + s * sy, cx + s * sx] for s in (-1, 1))
                return (not free[ny, nx]) or goals[ny, nx] or forced
            assert board_bit(b.east, y, x) == stop(x, y, x - 1, y, 0, 1)
            assert board_bit(b.west, y, x) == stop(x, y, x + 1, y, 0, 1)
            assert board_bit(b.south, x, y) == stop(x, y, x, y - 1, 1, 0)
            assert board_bit(b.north, x, y) == stop(x, y, x, y + 1, 1, 0)


@given(reachable_pairs(max_side=48, max_density=0.45))
def test_jump_points_give_the_shortest_length_of_a_valid_path_from_start_to_goal(case):
    blocked, start, goal, _ = case
    p = problem_from_blocked(blocked, start, goal, goal_tolerance=0.0)
    res = plan(p)
    cells = plan(p, expand="cells")
    assert res.status == "solved" and res.reason == "goal"
    assert is_valid_path(res.path, blocked) and tuple(res.path[0]) == start and tuple(res.path[-1]) == goal
    best = geodesic_distance(blocked, start)[goal[1], goal[0]]
    assert res.path_length == pytest.approx(best, abs=1e-9) and cells.path_length == pytest.approx(best, abs=1e-9)
    # (fewer nodes is the rule on real maps, not a law: on a few tiny mazes the jump points
    # outnumber the cells the cell-by-cell search expands; test_rooms_expand_far_fewer checks the rule)
    assert np.isfinite(res.layers["expanded"]).sum() == res.stats["expanded"]


@given(reachable_pairs(max_side=30, max_density=0.4), st.floats(0.0, 5.0),
       st.sampled_from(["octile", "euclidean", "zero"]), st.booleans())
def test_with_any_heuristic_tie_break_and_goal_disc_the_length_is_the_cell_searchs(case, tol, heuristic, deep):
    blocked, start, goal, _ = case
    p = problem_from_blocked(blocked, start, goal, goal_tolerance=tol)
    tie = "deep" if deep else "shallow"
    res = plan(p, heuristic=heuristic, tie_break=tie)
    cells = plan(p, heuristic=heuristic, tie_break=tie, expand="cells")
    assert res.success and p.at_goal(res.path[-1]) and is_valid_path(res.path, blocked)
    assert res.path_length == pytest.approx(cells.path_length, abs=1e-9)
    assert res.path_length == pytest.approx(geodesic_distance(blocked, start)[p.goal_mask()].min(), abs=1e-9)


@given(reachable_pairs(max_side=30, max_density=0.35), st.floats(1.0, 5.0))
def test_weighted_jump_point_search_is_within_its_weight_of_the_shortest(case, weight):
    blocked, start, goal, _ = case
    p = problem_from_blocked(blocked, start, goal, goal_tolerance=0.0)
    res = plan(p, weight=weight)
    best = geodesic_distance(blocked, start)[goal[1], goal[0]]
    assert res.success and is_valid_path(res.path, blocked)
    assert best - 1e-9 <= res.path_length <= weight * best + 1e-9


def test_open_space_needs_few_jump_points():
    p = problem_from_blocked(np.zeros((200, 300), bool), (3, 7), (290, 180), goal_tolerance=0.0)
    res, cells = plan(p), plan(p, expand="cells")
    assert res.path_length == pytest.approx(cells.path_length, abs=1e-9)
    assert res.stats["expanded"] <= 3 < cells.stats["expanded"]


def test_the_jump_points_of_a_diagonal_towards_the_goal_are_expanded_on_the_spot():
    # short walls beside the diagonal from (0, 0) to (59, 59) make a jump point of every fifth cell on it
    blocked = np.zeros((60, 60), bool)
    for k in range(5, 55, 5):
        blocked[k - 2:k + 1, k + 2] = True
    p = problem_from_blocked(blocked, (0, 0), (59, 59), goal_tolerance=0.0)
    res, cells = plan(p), plan(p, expand="cells")
    assert res.success and is_valid_path(res.path, blocked)
    assert res.path_length == pytest.approx(59 * np.sqrt(2), abs=1e-9) == cells.path_length
    # A* with a weight over 1 expands them one by one
    stepwise = plan(p, weight=1.0 + 1e-6)
    assert stepwise.path_length == pytest.approx(res.path_length, abs=1e-9)
    assert res.stats["expanded"] <= 2 < 10 <= stepwise.stats["expanded"]


def scenario_files():
    files = sorted(DATA.glob("*.map.scen"))
    files = [f for f in files if f.name != "tiny.map.scen"]
    shared = SHARED_MAPS / "rmtst01.map.scen"
    return files + ([shared] if shared.exists() else [])


@pytest.mark.parametrize("scen", scenario_files(), ids=lambda p: p.name)
def test_every_movingai_row_gets_its_optimal_length(scen):
    blocked = read_movingai(scen.with_suffix(""))
    rows = read_scen(scen)
    assert len(rows) >= 10
    for row in rows:
        p = problem_from_blocked(blocked, row.start, row.goal, goal_tolerance=0.0, step_limit=10**6,
                                 check_reachable=False)
        res = plan(p)
        if row.optimal == 0 and row.start != row.goal:  # the files' mark of a goal that cannot be reached
            assert res.status == "failed" and res.reason == "unreachable", row
            continue
        assert res.success and is_valid_path(res.path, blocked), row
        assert res.path_length == pytest.approx(row.optimal, abs=5.01e-4), row  # printed to 3 (or 8) decimals


def test_rooms_expand_far_fewer_jump_points_than_cells():
    from swarmpath.world.generate import rooms

    arena = rooms(2, rooms_x=8, rooms_y=6, room=14)
    p = problem_from_blocked(arena.blocked, arena.start, arena.goal, goal_tolerance=0.0)
    res, cells = plan(p), plan(p, expand="cells")
    assert res.path_length == pytest.approx(cells.path_length, abs=1e-9)
    assert res.stats["expanded"] * 4 < cells.stats["expanded"]


def _same_search(a, b):
    assert a.status == b.status and a.reason == b.reason and np.array_equal(a.path, b.path)
    assert a.stats == b.stats and np.array_equal(a.explored, b.explored)
    assert np.array_equal(a.layers["expanded"], b.layers["expanded"], equal_nan=True)


@given(reachable_pairs(max_side=40, max_density=0.4), st.integers(1, 3))
def test_the_kept_node_records_give_every_later_search_the_result_of_fresh_ones(case, wrap):
    """The records a search leaves (their stamps) do not leak into the next one: after searches
    on a larger grid, and across the stamps' wrap, the result is that of fresh records."""
    from swarmpath.planners import astar

    blocked, start, goal, _ = case
    p = problem_from_blocked(blocked, start, goal, goal_tolerance=0.0)
    astar._kept.records = None
    fresh = plan(p)
    big = np.zeros((60, 60), bool)
    plan(problem_from_blocked(big, (0, 0), (59, 59), goal_tolerance=0.0))
    _same_search(plan(p), fresh)
    rec, _, closed = astar._kept.records
    astar._kept.records = (rec, kj.MAX_STAMP - wrap + 1, closed)  # the next searches take the last stamps, then wrap
    for _ in range(wrap + 1):
        _same_search(plan(p), fresh)


def _search_in_pauses(blocked, start, goal, pause, weight):
    """Jump point search on fresh records, resumed every ``pause`` expansions (0: one call):
    the outcome, counts, expanded nodes and path."""
    from swarmpath.kernels import astar as ka
    from swarmpath.problem import disc_cells

    h, w = blocked.shape
    w2, n = w + 2, (h + 2) * (w + 2)
    b = kj.boards(blocked, disc_cells((h, w), goal, 0.0))
    rec, closed = np.zeros((n, 2), np.uint64), np.zeros(n, np.int64)
    src, dst = (start[1] + 1) * w2 + start[0] + 1, (goal[1] + 1) * w2 + goal[0] + 1
    shift, scale = ka.cell_bits(n), ka.tie_scale(n)
    heap, counts, best_h = kj.jps_begin(w2, src, dst, 0, 0.0, weight, True, rec, 1, shift, scale)
    outcome = ka.PAUSED
    while outcome == ka.PAUSED:
        outcome, heap = kj.jps_resume(b, w2, dst, 0, 0.0, weight, True, 0, rec, 1, closed, shift, scale, heap,
                                      counts, best_h, pause)
    return outcome, counts.tolist(), closed[: counts[2]].tolist(), kj.jps_walk_back(rec, w2, counts[4]).tolist()


@given(reachable_pairs(max_side=40, max_density=0.4), st.integers(1, 7), st.sampled_from([1.0, 1.5]))
def test_a_search_resumed_after_every_few_expansions_does_what_one_call_does(case, pause, weight):
    blocked, start, goal, _ = case
    assert _search_in_pauses(blocked, start, goal, pause, weight) == _search_in_pauses(blocked, start, goal, 0, weight)
