"""A* in voxel worlds (the 3D baseline): shortest legal paths against scipy's Dijkstra, the
options of the 2D planner, its outcomes, and the run and bench shells."""

from __future__ import annotations

import json

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from swarmpath.planners import get_spec
from swarmpath.planners.solve import solve
from swarmpath.search.oracle import voxel_distance_oracle
from swarmpath.swarm.motion import count_violations as count_violations3
from swarmpath.problem import problem_from_blocked

from voxel_support import random_world as _world, legal_walk as _legal_walk


def _plan(b, start, goal, tolerance=0.0, **options):
    problem = problem_from_blocked(b, start, goal, goal_tolerance=tolerance, check_reachable=False)
    res = solve(problem, "astar", get_spec("astar").parse(options), rng=np.random.default_rng(0))
    return problem, res


@settings(max_examples=60, deadline=None)
@given(st.integers(0, 2**31), st.floats(0.0, 0.4), st.sampled_from(["octile", "euclidean", "zero"]),
       st.sampled_from(["deep", "shallow"]))
def test_shortest_and_legal(seed, density, heuristic, tie):
    b = _world(seed, (5, 6, 7), density)
    goal = (6, 5, 4)
    oracle = voxel_distance_oracle(b, (0, 0, 0))[4, 5, 6]
    _, res = _plan(b, (0, 0, 0), goal, heuristic=heuristic, tie_break=tie)
    if not np.isfinite(oracle):
        assert res.status == "failed" and res.reason == "unreachable"
        return
    assert res.success and res.reason == "goal"
    assert tuple(res.path[0]) == (0, 0, 0) and tuple(res.path[-1]) == goal
    assert abs(res.path_length - oracle) < 1e-9
    assert _legal_walk(b, res.path)
    assert count_violations3(b, res.frames) == 0
    assert res.frames.shape == (len(res.path), 1, 3) and res.steps == len(res.path) - 1


@settings(max_examples=30, deadline=None)
@given(st.integers(0, 2**31), st.floats(0.0, 0.35), st.floats(1.0, 3.0))
def test_weighted_is_bounded(seed, density, weight):
    b = _world(seed, (6, 6, 6), density)
    oracle = voxel_distance_oracle(b, (0, 0, 0))[5, 5, 5]
    _, res = _plan(b, (0, 0, 0), (5, 5, 5), weight=weight)
    if np.isfinite(oracle):
        assert res.success and res.path_length <= weight * oracle + 1e-9 and _legal_walk(b, res.path)


@settings(max_examples=30, deadline=None)
@given(st.integers(0, 2**31), st.floats(0.0, 0.3), st.floats(0.5, 3.0))
def test_goal_ball_is_reached_by_a_shortest_path(seed, density, tolerance):
    """With a goal tolerance the search ends in the ball, by the shortest path to any voxel of it."""
    b = _world(seed, (6, 7, 8), density)
    problem, res = _plan(b, (0, 0, 0), (7, 6, 5), tolerance)
    d = voxel_distance_oracle(b, (0, 0, 0))
    best = float(np.min(np.where(problem.goal_mask(), d, np.inf)))
    if not np.isfinite(best):
        assert not res.success
        return
    assert res.success and problem.at_goal(res.path[-1]) and abs(res.path_length - best) < 1e-9


def test_budget_and_step_limit():
    b = np.zeros((10, 10, 10), bool)
    _, res = _plan(b, (0, 0, 0), (9, 9, 9), max_expansions=3)
    assert res.status == "approximate" and res.reason == "budget" and _legal_walk(b, res.path)
    problem = problem_from_blocked(b, (0, 0, 0), (9, 9, 9), goal_tolerance=0.0, step_limit=4)
    res = solve(problem, "astar", get_spec("astar").parse({}), rng=np.random.default_rng(0))
    assert res.reason == "step_limit" and len(res.path) == 5


def test_same_result_whatever_the_seed():
    b = _world(3, (8, 8, 8), 0.25)
    problem = problem_from_blocked(b, (0, 0, 0), (7, 7, 7), goal_tolerance=0.0, check_reachable=False)
    opts = get_spec("astar").parse({})
    a = solve(problem, "astar", opts, rng=np.random.default_rng(1))
    c = solve(problem, "astar", opts, rng=np.random.default_rng(2))
    assert np.array_equal(a.path, c.path) and a.summary == c.summary


def test_no_corner_cutting():
    b = np.zeros((2, 2, 2), bool)
    b[0, 0, 1] = True  # (x=1, y=0, z=0): the face diagonal to (1, 1, 0) spans it
    _, res = _plan(b, (0, 0, 0), (1, 1, 0))
    assert res.path_length == 2.0 and _legal_walk(b, res.path)


def test_run_and_bench_shells(tmp_path):
    from swarmpath.bench import bench, read_results
    from swarmpath.run import run
    from swarmpath.world.sources import load_source

    src = load_source("examples/voxels/cup32.3dmap")
    out = run(src, out=tmp_path / "run", planner="astar", start=(13, 13, 13), goal=(29, 30, 30),
                     goal_tolerance=0.0)
    doc = json.loads((tmp_path / "run" / "result.json").read_text())
    assert doc["planner"] == "astar" and doc["success"] and doc["robots"] == 1
    assert abs(doc["path_length"] - out.problem.start_distance) < 1e-9 and doc["dims"] == 3
    assert (tmp_path / "run" / "expanded_slices.png").exists() and not (tmp_path / "run" / "power_slices.png").exists()
    assert out.result.summary["expanded"] > 0
    summary = bench(["examples/voxels/cup32.3dmap.3dscen"], tmp_path / "b.csv", planners=["pso", "astar"], jobs=1)
    rows = read_results(tmp_path / "b.csv")
    assert len(rows) == 8 and {r.planner for r in rows} == {"pso", "astar"} and {r.dims for r in rows} == {3}
    assert summary.success_rate == 1.0


def test_planner_without_a_3d_form_is_one_clear_error(flat_planner):
    from swarmpath.errors import InputError
    from swarmpath.run import run
    from swarmpath.world.sources import load_source

    from swarmpath.planners.solve import dims_planners

    allowed = ", ".join(dims_planners(3))
    assert flat_planner not in allowed and {"pso", "astar", "apf", "aco"} <= set(dims_planners(3))
    with pytest.raises(InputError, match=f"'{flat_planner}' has no 3D form; allowed in voxel worlds: {allowed}$"):
        run(load_source("examples/voxels/cup32.3dmap"), planner=flat_planner, start=(13, 13, 13),
            goal=(29, 30, 30))


# ---------------------------------------------------------------- the classic potential field in 3D


def _apf(b, start, goal, seed=0, **options):
    problem = problem_from_blocked(b, start, goal, goal_tolerance=0.0, check_reachable=False)
    return solve(problem, "apf", get_spec("apf").parse(options), rng=np.random.default_rng(seed))


@settings(max_examples=25, deadline=None)
@given(st.integers(0, 2**31), st.floats(0.0, 0.3))
def test_apf_walks_legally_and_ends_at_the_goal(seed, density):
    """The 3D potential field: every move of its walk and of its tidied path is legal, it ends at
    the goal on a reachable volume, never shorter than the optimum."""
    b = _world(seed, (6, 7, 8), density)
    d = voxel_distance_oracle(b, (0, 0, 0))[5, 6, 7]
    if not np.isfinite(d):
        return
    res = _apf(b, (0, 0, 0), (7, 6, 5), seed)
    assert res.success and tuple(res.path[-1]) == (7, 6, 5) and tuple(res.path[0]) == (0, 0, 0)
    assert _legal_walk(b, res.path) and count_violations3(b, res.frames) == 0
    assert res.path_length >= d - 1e-9


def test_apf_straight_descent_in_open_space_and_its_trap():
    b = np.zeros((12, 12, 12), bool)
    res = _apf(b, (0, 0, 0), (11, 11, 11))
    assert res.success and res.summary["escapes"] == 0 and abs(res.path_length - 11 * np.sqrt(3)) < 1e-9
    from swarmpath.world.generate import generate_voxels

    cup, s, g = generate_voxels("cup", 24, np.random.default_rng(0))
    stuck = _apf(cup, s, g, escape="none")
    assert stuck.reason == "local_minimum" and not stuck.success
    out = _apf(cup, s, g)  # the random walks leave the cup
    assert out.success and out.summary["escapes"] > 0 and _legal_walk(cup, out.path)


def test_apf_same_seed_same_run_and_unreachable():
    from swarmpath.world.generate import generate_voxels

    cup, s, g = generate_voxels("cup", 24, np.random.default_rng(1))
    a, c = _apf(cup, s, g, seed=5), _apf(cup, s, g, seed=5)
    assert np.array_equal(a.path, c.path) and a.summary == c.summary
    assert set(a.layers) == {"potential", "visits"} and a.layers["potential"].shape == cup.shape
    b = np.ones((3, 3, 3), bool)
    b[0, 0, 0] = b[2, 2, 2] = False
    assert _apf(b, (0, 0, 0), (2, 2, 2)).reason == "unreachable"
