"""The potential field planner: the potential, the descent and walk kernels against plain Python
walks, the classic method's local minima, the random-walk escapes, budgets and fair play."""

from __future__ import annotations

from importlib import import_module

import numpy as np
import pytest
from conftest import reachable_pairs
from hypothesis import given
from hypothesis import strategies as st

from swarmpath.cells import MOVES
from swarmpath.errors import InputError
from swarmpath.kernels import descent as kd
from swarmpath.kernels.grids import legal_bits
from swarmpath.path import is_valid_path
from swarmpath.planners import get_spec, make_planner
from swarmpath.planners.solve import solve
from swarmpath.problem import problem_from_blocked
from swarmpath.search.geodesic import geodesic_distance

# the module through the registry, which imports every planner in its order (importing the
# module first would register apf before pso and change the registry's listing)
apf = import_module(get_spec("apf").factory.__module__)
APFOptions, potential_field = apf.APFOptions, apf.potential_field


def plan(problem, seed=0, **options):
    return make_planner("apf", options).plan(problem.blind(), np.random.default_rng(seed))


def cavity():
    """A U open to the west around the start, the goal to the east: the classic local minimum."""
    blocked = np.zeros((21, 40), bool)
    blocked[4, 8:20] = blocked[16, 8:20] = True
    blocked[4:17, 19] = True
    return problem_from_blocked(blocked, (15, 10), (35, 10), goal_tolerance=0.0)


def legal_neighbours(blocked, x, y):
    h, w = blocked.shape
    for m in range(1, 9):
        dx, dy = int(MOVES[m, 0]), int(MOVES[m, 1])
        nx, ny = x + dx, y + dy
        if 0 <= nx < w and 0 <= ny < h and not blocked[ny, nx] and (
                dx == 0 or dy == 0 or (not blocked[y, nx] and not blocked[ny, x])):
            yield nx, ny


def reference_descent(u, blocked, start, goal):
    """Steepest descent in plain Python: the cells entered, and whether it ended at the goal."""
    cells, (x, y) = [], start
    while (x, y) != goal:
        best = min(legal_neighbours(blocked, x, y), key=lambda c: u[c[1], c[0]], default=None)
        if best is None or not u[best[1], best[0]] < u[y, x]:
            return cells, False
        x, y = best
        cells.append(best)
    return cells, True


def run_descent(u, blocked, start, goal, budget=10**6):
    h, w = blocked.shape
    mask = np.zeros(h * w, np.uint8)
    mask[goal[1] * w + goal[0]] = 1
    out = np.empty(h * w, np.int64)
    how, n, _ = kd.descend(u.reshape(-1), legal_bits(blocked).reshape(-1), kd.move_steps(blocked.shape),
                           start[1] * w + start[0], mask, budget, out)
    return [(int(c % w), int(c // w)) for c in out[:n]], how


@given(reachable_pairs(max_side=14, max_density=0.35), st.integers(0, 2**32 - 1))
def test_the_descent_kernel_walks_as_a_plain_descent_does(case, seed):
    blocked, start, goal, _ = case
    u = np.random.default_rng(seed).random(blocked.shape)  # any potential: ties aside, one descent
    u[goal[1], goal[0]] = -1.0
    cells, reached = reference_descent(u, blocked, start, goal)
    got, how = run_descent(u, blocked, start, goal)
    assert got == cells and (how == kd.GOAL) == reached
    if len(cells) > 2:
        short, how = run_descent(u, blocked, start, goal, budget=2)
        assert short == cells[:2] and how == kd.BUDGET


@given(reachable_pairs(max_side=12, max_density=0.35), st.integers(0, 2**32 - 1))
def test_the_walk_kernel_takes_the_drawn_legal_move(case, seed):
    blocked, start, goal, _ = case
    h, w = blocked.shape
    draws = np.random.default_rng(seed).random(40)
    out = np.empty(40, np.int64)
    mask = np.zeros(h * w, np.uint8)
    mask[goal[1] * w + goal[0]] = 1
    n = kd.random_walk(legal_bits(blocked).reshape(-1), kd.move_steps(blocked.shape), start[1] * w + start[0],
                       mask, draws, out)
    x, y = start
    expect = []
    for t in range(40):
        if (x, y) == goal:
            break
        moves = list(legal_neighbours(blocked, x, y))
        x, y = moves[int(draws[t] * len(moves))]
        expect.append((x, y))
    assert [(int(c % w), int(c // w)) for c in out[:n]] == expect


@given(reachable_pairs(max_side=16, max_density=0.35), st.integers(0, 1000))
def test_paths_are_valid_from_the_start_and_solved_ones_end_at_the_goal(case, seed):
    blocked, start, goal, _ = case
    p = problem_from_blocked(blocked, start, goal, goal_tolerance=0.0)
    res = plan(p, seed)
    assert res.status in ("solved", "approximate") and is_valid_path(res.path, blocked)
    assert tuple(res.path[0]) == start == res.start and tuple(res.path[-1]) == res.end
    if res.success:
        assert res.reason == "goal" and tuple(res.path[-1]) == goal
        assert res.path_length >= geodesic_distance(blocked, start)[goal[1], goal[0]] - 1e-9
        assert res.stats["history"][-1] == pytest.approx(res.path_length)
    assert len(res.stats["history"]) == res.stats["iterations"]


@given(reachable_pairs(max_side=16, max_density=0.3), st.integers(0, 1000))
def test_the_same_seed_gives_the_same_result(case, seed):
    blocked, start, goal, _ = case
    p = problem_from_blocked(blocked, start, goal, goal_tolerance=0.0)
    a, b = plan(p, seed), plan(p, seed)
    assert a.status == b.status and a.reason == b.reason and np.array_equal(a.path, b.path)
    assert a.stats == b.stats and np.array_equal(a.layers["visits"], b.layers["visits"])


def test_the_goal_is_the_only_zero_of_the_potential():
    p = cavity()
    u = potential_field(p.grid.blocked, p.goal_cell, APFOptions())
    free = ~p.grid.blocked
    gx, gy = p.goal_cell
    assert u[gy, gx] == 0 and (u[free] >= 0).all() and np.count_nonzero(u[free] == 0) == 1
    assert np.isinf(u[p.grid.blocked]).all()
    # beside a wall the goal stays the minimum (Ge and Cui's factor); without it, it may not
    blocked = np.zeros((7, 7), bool)
    blocked[:, 4] = True
    near = APFOptions(repulsive_gain=50.0, influence=3.0)
    assert potential_field(blocked, (3, 3), near)[3, 2] > potential_field(blocked, (3, 3), near)[3, 3] == 0
    assert (potential_field(blocked, (3, 3), near.model_copy(update={"goal_power": 0.0}))[3, 3]
            > potential_field(blocked, (3, 3), near.model_copy(update={"goal_power": 0.0}))[3, 2])


def test_the_attraction_turns_conic_continuously_and_obstacles_are_measured_from_walls():
    u = apf.attractive_potential((1, 200), (0, 0), 2.0, 10.0)[0]
    step = np.diff(u)
    assert u[10] == pytest.approx(100.0) and step[10:] == pytest.approx(np.full(189, 20.0))  # xi d* per cell
    assert step[9] == pytest.approx(19.0)
    blocked = np.zeros((5, 9), bool)
    blocked[2, 4] = True
    rho = apf.obstacle_distance(blocked)
    assert rho[2, 4] == 0 and rho[2, 3] == 1 and rho[2, 2] == 2 and rho[0, 0] == 1  # the border is a wall


def test_the_classic_method_stops_in_the_cavity_at_a_local_minimum():
    p = cavity()
    res = plan(p, escape="none")
    assert res.status == "approximate" and res.reason == "local_minimum" and is_valid_path(res.path, p.grid.blocked)
    u = res.layers["potential"]
    x, y = res.end
    assert 15 <= x <= 18 and 5 <= y <= 15  # inside the U
    assert all(u[ny, nx] >= u[y, x] for nx, ny in legal_neighbours(p.grid.blocked, x, y))
    assert res.stats["iterations"] == 1 and res.stats["escapes"] == 0 and res.stats["history"] == [None]


def test_random_walks_leave_the_cavity_for_every_seed():
    p = cavity()
    for seed in range(10):
        res = plan(p, seed)
        assert res.success and res.stats["escapes"] >= 1 and is_valid_path(res.path, p.grid.blocked)
        assert res.stats["iterations"] == res.stats["escapes"] + 1
        assert res.layers["visits"].sum() == res.stats["moves"] + 1


def test_budgets_end_the_run():
    p = cavity()
    res = plan(p, max_escapes=3)
    assert res.status == "approximate" and res.reason == "budget" and res.stats["escapes"] == 3
    res = plan(p, max_moves=40)
    assert res.status == "approximate" and res.reason == "budget" and res.stats["moves"] <= 40
    assert is_valid_path(res.path, p.grid.blocked)


def test_a_path_longer_than_an_explicit_step_limit_is_cut_there():
    p = problem_from_blocked(np.zeros((10, 40), bool), (1, 5), (38, 5), goal_tolerance=0, step_limit=5)
    res = plan(p)
    assert res.status == "approximate" and res.reason == "step_limit" and res.path.tolist()[-1] == [6, 5]
    free = problem_from_blocked(np.zeros((10, 40), bool), (1, 5), (38, 5), goal_tolerance=0)
    assert plan(free).success and plan(free).path_length == 37


def test_an_unreachable_goal_fails_without_a_walk():
    blocked = np.zeros((9, 9), bool)
    blocked[3:6, 3] = blocked[3:6, 5] = blocked[3, 3:6] = blocked[5, 3:6] = True
    p = problem_from_blocked(blocked, (0, 0), (4, 4), goal_tolerance=0.0, check_reachable=False)
    res = plan(p)
    assert res.status == "failed" and res.reason == "unreachable" and res.path.tolist() == [[0, 0]]


def test_a_goal_tolerance_ends_the_descent_at_the_disc():
    p = problem_from_blocked(np.zeros((10, 40), bool), (1, 5), (38, 5), goal_tolerance=3.0)
    res = plan(p)
    assert res.success and res.end == (35, 5) and res.path_length == 34


def test_untidied_paths_are_the_moves_kept():
    p = cavity()
    raw, tidy = plan(p, 4, tidy_window=0), plan(p, 4)
    assert raw.success and tidy.success and tidy.path_length <= raw.path_length
    assert is_valid_path(raw.path, p.grid.blocked) and len(raw.path) - 1 <= raw.stats["moves"]


def test_it_plans_blind_through_solve():
    spec = get_spec("apf")
    assert spec.knowledge == "grid" and not spec.moves_agents
    res = solve(cavity(), "apf", rng=2)
    assert res.success and res.robots == 1 and set(res.layers) == {"potential", "visits"}
    assert res.stats["evaluations"] > 0 and res.stats["moves"] >= len(res.path) - 1


def test_options_are_checked_against_their_ranges():
    with pytest.raises(InputError, match=r"influence: must be in \[1, 1000\], got 0.5"):
        make_planner("apf", {"influence": 0.5})
    with pytest.raises(InputError, match="one of random_walk, none"):
        make_planner("apf", {"escape": "bug2"})
