"""Generated hard arenas: deterministic from a seed, problem-ready, and hard for an obstacle-blind field."""

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from swarmpath.cells import octile_distance
from swarmpath.errors import InputError
from swarmpath.planners import get_planner
from swarmpath.problem import problem_from_arena
from swarmpath.search.geodesic import geodesic_distance
from swarmpath.swarm.params import SwarmParams
from swarmpath.swarm.simulate import Recording
from swarmpath.world import generate
from swarmpath.world.grid import rasterise

FAMILIES = tuple(generate.GENERATORS)
#: the smallest sizes, for fast planner runs
SMALL = {"cavity": {"size": 24}, "wall_gap": {"size": 16}, "rings": {"size": 21}, "comb": {"width": 24, "height": 20},
         "rooms": {"rooms_x": 2, "rooms_y": 2, "room": 4}, "maze": {"cells": 3}, "cups": {"width": 40, "height": 30},
         "office": {"rooms": 3, "room": 3, "floors": 2}, "spiral": {"size": 21}}
#: every family's optimal path is at least this many times the octile distance (the smallest seen on 600
#: seeds: cavity 2.20, wall_gap 1.22, rings 4.01, comb 2.62, maze 1.23, office 3.19, spiral > 9); rooms and
#: cups promise no detour: doors may happen to line up, cups may stand beside the straight line
DETOUR = {"cavity": 2.0, "wall_gap": 1.15, "rings": 3.5, "comb": 2.3, "rooms": 1.0, "maze": 1.1, "cups": 1.0,
          "office": 3.0, "spiral": 5.0}


def test_the_families_are_registered():
    assert FAMILIES == ("cavity", "wall_gap", "rings", "comb", "rooms", "maze", "cups", "office", "spiral")


@pytest.mark.parametrize("family", FAMILIES)
@given(seed=st.integers(0, 2**31 - 1))
def test_problem_ready_and_deterministic(family, seed):
    a = generate.GENERATORS[family](seed)
    b = generate.GENERATORS[family](seed)
    assert a.family == family and a.seed == seed
    assert a.blocked.dtype == bool and a.blocked.ndim == 2 and not a.blocked.flags.writeable
    assert (a.blocked == b.blocked).all() and a.start == b.start and a.goal == b.goal
    h, w = a.shape
    for x, y in (a.start, a.goal):
        assert 0 <= x < w and 0 <= y < h and not a.blocked[y, x]
    assert a.start != a.goal
    assert math.isfinite(a.optimal)
    assert a.optimal == pytest.approx(float(geodesic_distance(a.blocked, a.start)[a.goal[1], a.goal[0]]))
    # hard: the shortest way is a real detour from the straight line
    straight = float(octile_distance(np.array(a.start), np.array(a.goal)))
    assert a.optimal >= DETOUR[family] * straight


@pytest.mark.parametrize("family", FAMILIES)
def test_seeds_give_different_arenas(family):
    arenas = [generate.GENERATORS[family](s) for s in range(6)]
    keys = {(a.blocked.tobytes(), a.start, a.goal) for a in arenas}
    assert len(keys) >= 4


def test_maze_is_perfect():
    # a perfect maze of m x m cells is a tree: walls removed = m*m - 1
    a = generate.maze(5, cells=6, corridor=1)
    p = 2
    n = 6 * p + 1
    assert a.shape == (n, n)
    openings = sum(int(not a.blocked[r * p + 1, q * p + 2]) for r in range(6) for q in range(5))
    openings += sum(int(not a.blocked[r * p + 2, q * p + 1]) for r in range(5) for q in range(6))
    assert openings == 6 * 6 - 1
    # every corridor cell can be reached
    d = geodesic_distance(a.blocked, a.start)
    assert np.isfinite(d[~a.blocked]).all()


def test_a_branching_maze_is_perfect_too():
    a = generate.maze(5, cells=6, corridor=1, branching=True)
    p = 2
    openings = sum(int(not a.blocked[r * p + 1, q * p + 2]) for r in range(6) for q in range(5))
    openings += sum(int(not a.blocked[r * p + 2, q * p + 1]) for r in range(5) for q in range(6))
    assert openings == 6 * 6 - 1
    assert np.isfinite(geodesic_distance(a.blocked, a.start)[~a.blocked]).all()
    # a spanning tree with many dead ends: more cells with one way out than the depth-first maze's
    def dead_ends(m):
        free = ~m.blocked
        ways = sum(np.roll(free, s, axis=ax) for s in (1, -1) for ax in (0, 1))
        return int((free & (ways == 1)).sum())
    assert dead_ends(a) > dead_ends(generate.maze(5, cells=6, corridor=1))


def test_rooms_with_far_doors_open_next_to_a_corner():
    a = generate.rooms(4, rooms_x=3, rooms_y=3, room=6, far_doors=True)
    p = 7
    for r in range(3):
        for c in range(2):  # the wall column between rooms (r, c) and (r, c + 1)
            door = np.flatnonzero(~a.blocked[r * p:r * p + 6, c * p + 6])
            assert len(door) in (0, 2) and (len(door) == 0 or door[0] in (0, 4))


def test_office_rooms_have_one_door_and_the_goal_is_behind_the_spine():
    a = generate.office(2, rooms=4, room=5, floors=3)
    d = geodesic_distance(a.blocked, a.start)
    assert np.isfinite(d[~a.blocked]).all()  # every room is reachable through its door
    # start and goal at the same end: the way runs to the spine at the other end and back
    assert a.optimal > 1.5 * a.shape[1]


def test_spiral_pockets_are_dead_ends_pointing_at_the_centre():
    plain = generate.spiral(3, size=61, corridor=3)
    combed = generate.spiral(3, size=61, corridor=3, pockets=4)
    def tips(a):  # wall cells with one wall 4-neighbour: the ends of walls, so the teeth's tips
        b = np.pad(a.blocked, 1)
        n = b[:-2, 1:-1].astype(int) + b[2:, 1:-1] + b[1:-1, :-2] + b[1:-1, 2:]
        return int((a.blocked & (n == 1)).sum())
    assert tips(plain) <= 2 and tips(combed) >= 20
    assert np.isfinite(geodesic_distance(combed.blocked, combed.goal)[~combed.blocked]).all()
    # the teeth stand on the wall's outer side: no tooth cell touches the next turn (the corridor stays open)
    assert math.isfinite(combed.optimal) and combed.optimal > plain.optimal / 2


def test_wall_gap_has_one_gap_near_an_end():
    for seed in range(10):
        a = generate.wall_gap(seed, size=40)
        cols = np.flatnonzero(a.blocked.sum(axis=0) > 0)
        assert len(cols) == 1
        free = np.flatnonzero(~a.blocked[:, cols[0]])
        assert 2 <= len(free) <= 3 and (free.max() <= 4 or free.min() >= 40 - 5)
        assert (np.diff(free) == 1).all()


def test_rings_surround_the_goal():
    a = generate.rings(1, size=41, count=3)
    gx, gy = a.goal
    assert (gx, gy) == (20, 20)
    # leaving the centre takes longer than straight out: the openings alternate
    assert a.optimal > 3 * 15


def test_to_arena_round_trips():
    a = generate.rooms(4, rooms_x=3, rooms_y=2, room=5)
    arena = a.to_arena()
    blocked, szone, gzone = rasterise(arena)
    assert (blocked == a.blocked).all()
    assert np.argwhere(szone).tolist() == [[a.start[1], a.start[0]]]
    assert np.argwhere(gzone).tolist() == [[a.goal[1], a.goal[0]]]
    p = problem_from_arena(arena, start=a.start, goal=a.goal, goal_tolerance=0)
    assert p.goal_cell == a.goal and p.start_cell == a.start


def test_suite_names_and_seeds():
    arenas = generate.suite(3, seed=2, families=("maze", "comb"), sizes={"maze": {"cells": 4}})
    assert [a.name for a in arenas] == ["maze-00", "maze-01", "maze-02", "comb-00", "comb-01", "comb-02"]
    for a in arenas:
        again = generate.GENERATORS[a.family](a.seed, **({"cells": 4} if a.family == "maze" else {}))
        assert (again.blocked == a.blocked).all() and again.start == a.start
    assert arenas[0].shape == (13, 13)


@pytest.mark.parametrize("call, field", [
    (lambda: generate.maze(-1), "seed"),
    (lambda: generate.maze(1.5), "seed"),
    (lambda: generate.maze(0, cells=1), "cells"),
    (lambda: generate.cavity(0, size=10), "size"),
    (lambda: generate.rings(0, size=21, count=9), "count"),
    (lambda: generate.rooms(0, room=2), "room"),
    (lambda: generate.suite(0), "instances"),
    (lambda: generate.suite(1, families=("helix",)), "families"),
    (lambda: generate.office(0, floors=1), "floors"),
    (lambda: generate.spiral(0, pockets=99), "pockets"),
    (lambda: generate.cups(0, width=10), "width"),
])
def test_bad_parameters(call, field):
    with pytest.raises(InputError) as info:
        call()
    assert info.value.field == field


@pytest.mark.parametrize("family", FAMILIES)
def test_geodesic_swarm_finds_the_optimal_path(family):
    a = generate.GENERATORS[family](7, **SMALL[family])
    planner = get_planner("pso", swarm=SwarmParams(robots=10), field="geodesic", recording=Recording("none"))
    r = planner.plan(a.problem(goal_tolerance=0), np.random.default_rng(0))
    assert r.success
    assert r.path_length == pytest.approx(a.optimal, abs=1e-9)
