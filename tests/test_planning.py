"""swarmpath.plan: one call from a world (array, map file, arena; 2D and 3D) to the planner's result,
and one clear InputError naming the argument for bad input."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from conftest import reachable_pairs
from hypothesis import given

import swarmpath
from swarmpath.errors import InputError, UnreachableGoalError
from swarmpath.path import is_valid_path
from swarmpath.planners import make_planner
from swarmpath.problem import problem_from_blocked
from swarmpath.search.geodesic import geodesic_distance
from swarmpath.world.maps import write_movingai

ROOT = Path(__file__).resolve().parents[1]


@given(reachable_pairs(max_side=24, max_density=0.4))
def test_an_array_gives_the_shortest_path_from_start_to_goal(case):
    blocked, start, goal, _ = case
    res = swarmpath.plan(blocked, start, goal)
    assert res.success and res.planner == "astar" and is_valid_path(res.path, blocked)
    assert tuple(res.path[0]) == start and tuple(res.path[-1]) == goal
    assert res.path_length == pytest.approx(geodesic_distance(blocked, start)[goal[1], goal[0]], abs=1e-9)


def test_it_is_the_planners_own_result_with_its_options():
    blocked = np.zeros((20, 30), bool)
    blocked[3:17, 12] = True
    direct = make_planner("astar", {"expand": "cells", "weight": 2.0}).plan(
        problem_from_blocked(blocked, (2, 10), (27, 4), goal_tolerance=0.0), np.random.default_rng(0))
    res = swarmpath.plan(blocked, (2, 10), (27, 4), expand="cells", weight=2.0)
    assert np.array_equal(res.path, direct.path) and res.stats["expanded"] == direct.stats["expanded"]
    assert res.parameters["weight"] == 2.0 and res.parameters["expand"] == "cells"


@given(reachable_pairs(max_side=24, max_density=0.4))
def test_astar_on_an_array_is_the_result_of_its_problem(case):
    blocked, start, goal, _ = case
    direct = make_planner("astar", {}).plan(problem_from_blocked(blocked, start, goal, goal_tolerance=0.0),
                                            np.random.default_rng(0)).with_walk()
    res = swarmpath.plan(blocked, start, goal)
    assert res.status == direct.status and np.array_equal(res.path, direct.path) and res.stats == direct.stats
    assert np.array_equal(res.explored, direct.explored) and np.array_equal(res.agents.trail, direct.agents.trail)
    assert np.array_equal(res.layers["expanded"], direct.layers["expanded"], equal_nan=True)


def test_any_registered_planner_plans_and_the_same_seed_gives_the_same_path():
    blocked = np.zeros((24, 24), bool)
    blocked[4:20, 11] = True
    a = swarmpath.plan(blocked, (2, 12), (21, 12), "pso", robots=8, seed=3, goal_tolerance=None)
    b = swarmpath.plan(blocked, (2, 12), (21, 12), "pso", robots=8, seed=3, goal_tolerance=None)
    assert a.planner == "pso" and a.robots == 8 and np.array_equal(a.path, b.path)
    assert is_valid_path(a.path, blocked) and tuple(a.path[0]) == (2, 12)


def test_a_goal_out_of_reach_is_a_failed_result():
    blocked = np.zeros((9, 9), bool)
    blocked[:, 4] = True
    res = swarmpath.plan(blocked, (1, 1), (7, 7))
    assert not res.success and res.status == "failed" and res.reason == "unreachable"


def test_a_map_file_and_0_1_integers_plan_as_the_array_does(tmp_path):
    blocked = np.zeros((12, 16), bool)
    blocked[2:10, 7] = True
    path = write_movingai(tmp_path / "m.map", blocked)
    from_file = swarmpath.plan(path, (1, 6), (14, 6))
    from_str = swarmpath.plan(str(path), (1, 6), (14, 6))
    from_ints = swarmpath.plan(blocked.astype(np.uint8), (1, 6), (14, 6))
    from_array = swarmpath.plan(blocked, (1, 6), (14, 6))
    for r in (from_file, from_str, from_ints):
        assert np.array_equal(r.path, from_array.path)


def test_an_arena_plans_between_its_zones_or_the_cells_given():
    arena = swarmpath.load_arena(ROOT / "examples/arenas/cavity.toml")
    res = swarmpath.plan(arena)
    assert res.success and is_valid_path(res.path, res_grid(arena))
    again = swarmpath.plan(ROOT / "examples/arenas/cavity.toml")
    assert np.array_equal(again.path, res.path)
    cells = swarmpath.plan(arena, tuple(res.path[0]), tuple(res.path[-1]))
    assert cells.path_length == pytest.approx(res.path_length, abs=1e-9)


def res_grid(arena):
    from swarmpath.world.grid import rasterise

    return rasterise(arena)[0]


def test_a_volume_plans_in_3d():
    blocked = np.zeros((6, 10, 12), bool)
    blocked[:, 2:8, 5] = True
    res = swarmpath.plan(blocked, (1, 4, 2), (10, 4, 3))
    assert res.success and res.path.shape[1] == 3
    assert tuple(res.path[0]) == (1, 4, 2) and tuple(res.path[-1]) == (10, 4, 3)
    assert not blocked[res.path[:, 2], res.path[:, 1], res.path[:, 0]].any()
    assert np.abs(np.diff(res.path, axis=0)).max() == 1


def test_an_arena_whose_goal_is_out_of_reach_says_so():
    arena = (swarmpath.ArenaBuilder(30, 20).rectangle(14, 0, 2, 20).start_rect(1, 1, 4, 4)
             .goal_circle(25, 10, 2).build())
    with pytest.raises(UnreachableGoalError):
        swarmpath.plan(arena)


@pytest.mark.parametrize("args, kwargs, field, words", [
    (("no such world", (0, 0), (1, 1)), {}, None, "no such file"),
    ((np.zeros((4, 4), float) + 0.5, (0, 0), (1, 1)), {}, "world", "dtype float64"),
    ((np.zeros(7, bool), (0, 0), (1, 1)), {}, "world", "shape (7,)"),
    ((42, (0, 0), (1, 1)), {}, "world", "shape ()"),
    ((np.zeros((4, 4), bool), None, (1, 1)), {}, "start", "is required"),
    ((np.zeros((4, 4), bool), (0, 0, 0), (1, 1)), {}, "start", "2 integers"),
    ((np.zeros((4, 4), bool), (0, 0), (1.5, 1)), {}, "goal", "2 integers"),
    ((np.zeros((4, 4), bool), (0, 0), (9, 1)), {}, "goal", "outside the grid"),
    ((np.zeros((4, 4), bool), (0, 0), (1, 1)), {"planner": "dijkstra9"}, "planner", "allowed"),
    ((np.zeros((4, 4), bool), (0, 0), (1, 1)), {"weight": 0.2}, None, "weight"),
    ((np.zeros((4, 4), bool), (0, 0), (1, 1)), {"colour": "red"}, None, "colour"),
    ((np.zeros((4, 4), bool), (0, 0), (1, 1)), {"seed": -1}, "seed", ">= 0"),
    ((np.zeros((4, 4), bool), (0, 0), (1, 1)), {"goal_tolerance": -1.0}, "goal_tolerance", ">= 0"),
    ((np.zeros((3, 4, 4), bool), (0, 0, 0), (1, 1, 1)), {"planner": "flat-2d"}, "planner", "no 3D form"),
])
def test_bad_input_is_one_clear_error_naming_the_argument(args, kwargs, field, words, flat_planner):
    with pytest.raises(InputError) as err:
        swarmpath.plan(*args, **kwargs)
    if field is not None:
        assert err.value.field == field
    assert words in str(err.value)
