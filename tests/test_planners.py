"""The conformance suite every registered planner must pass."""

import numpy as np
import pytest

from swarmpath.errors import PlannerNotFoundError, UnreachableGoalError
from swarmpath.path import is_valid_path
from swarmpath.planners import PLANNERS, Planner, get_planner
from swarmpath.problem import problem_from_blocked


def corridor_problem(tol=0.0):
    blocked = np.zeros((12, 20), bool)
    blocked[2:10, 8] = True
    blocked[0:6, 14] = True
    return problem_from_blocked(blocked, (2, 6), (18, 3), goal_tolerance=tol)


@pytest.fixture(params=sorted(PLANNERS))
def name(request):
    return request.param


def test_follows_the_protocol(name):
    planner = get_planner(name)
    assert isinstance(planner, Planner) and planner.name == name


def test_solves_with_a_valid_path_from_start_to_goal(name):
    p = corridor_problem()
    res = get_planner(name).plan(p, np.random.default_rng(0))
    assert res.status == "solved" and res.success and res.reason == "goal"
    assert is_valid_path(res.path, p.grid.blocked)
    assert tuple(res.path[0]) == p.start_cell and tuple(res.path[-1]) == p.goal_cell
    assert res.path_length >= p.goal_distance[p.start_cell[1], p.start_cell[0]] - 1e-9


def test_deterministic_under_a_seed(name):
    p = corridor_problem(tol=2.0)
    a = get_planner(name).plan(p, np.random.default_rng(5))
    b = get_planner(name).plan(p, np.random.default_rng(5))
    assert (a.path == b.path).all() and a.steps == b.steps and (a.trail == b.trail).all()


def test_approximate_when_out_of_steps(name):
    blocked = np.zeros((10, 40), bool)
    p = problem_from_blocked(blocked, (1, 5), (38, 5), goal_tolerance=0, step_limit=5)
    res = get_planner(name).plan(p, np.random.default_rng(0))
    assert res.status == "approximate" and res.reason == "step_limit" and not res.success
    assert is_valid_path(res.path, blocked)


def test_impossible_problem_is_a_clear_error():
    blocked = np.zeros((5, 9), bool)
    blocked[:, 4] = True
    with pytest.raises(UnreachableGoalError, match="cannot be reached"):
        problem_from_blocked(blocked, (0, 0), (8, 4))


def test_unknown_planner():
    with pytest.raises(PlannerNotFoundError, match="allowed: pso"):
        get_planner("ants")
