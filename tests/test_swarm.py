"""The swarm's invariants (paper section 5), checked at every step of random runs.

Every robot, every step: stays on a free cell of the grid, moves at most one
cell, never cuts a blocked corner, never shares a cell, never swaps or crosses
another robot. The leader follows the paper's scan (5.3 STEP 1-6).
"""

import numpy as np
import pytest
from conftest import reachable_pairs
from conftest import reference_step as step
from hypothesis import given
from hypothesis import strategies as st

from swarmpath.cells import MOVES, octile_length
from swarmpath.path import is_valid_path
from swarmpath.planners import get_planner
from swarmpath.problem import problem_from_blocked
from swarmpath.search.geodesic import geodesic_distance
from swarmpath.swarm.motion import (
    check_transition,
    legal_move_bits,
    legal_move_bits_reference,
)
from swarmpath.swarm.params import SwarmParams
from swarmpath.swarm.table import TableWorld
from swarmpath.swarm.table import leader_move as table_leader_move
from swarmpath.swarm.state import Arena2D, init_swarm
from swarmpath.world.grid import MatrixValues


@st.composite
def problems(draw, max_side=16):
    blocked, start, goal, reachable = draw(reachable_pairs(4, max_side, 0.35))
    robots = draw(st.integers(1, min(40, reachable)))
    tol = draw(st.sampled_from([0.0, 1.5, None]))
    problem = problem_from_blocked(blocked, start, goal, goal_tolerance=tol,
                                   step_limit=draw(st.integers(1, 120)),
                                   values=MatrixValues(vicinity_depth=draw(st.integers(0, 2))))
    return problem, robots


PSO = st.builds(dict, inertia=st.floats(0, 1), c1=st.floats(1, 4), c2=st.floats(1, 4),
                v_max=st.floats(0.5, 4), rounds=st.integers(1, 4))


@given(problems(), st.sampled_from(["ring", "geodesic"]), PSO, st.integers(0, 2**32 - 1))
def test_every_motion_rule_at_every_step(pr, field, pso, seed):
    problem, robots = pr
    planner = get_planner("pso", swarm=SwarmParams(robots=robots, **pso), field=field)
    res = planner.plan(problem, np.random.default_rng(seed))
    frames = res.frames
    blocked = problem.grid.blocked
    assert frames.shape == (res.steps + 1, robots, 2)
    for k in range(len(frames)):
        pos = frames[k]
        assert not blocked[pos[:, 1], pos[:, 0]].any()
        assert len({tuple(p) for p in pos.tolist()}) == robots
        if k:
            assert check_transition(blocked, frames[k - 1], pos) == [], f"step {k}"
    # the leader's trail is what the frames say
    assert (res.trail == frames[np.arange(len(frames)), res.leader]).all()
    # the path: valid, continuous, from the start cell to the last leader, over visited cells
    assert is_valid_path(res.path, blocked)
    assert tuple(res.path[0]) == problem.start_cell and tuple(res.path[-1]) == tuple(res.trail[-1])
    visited = np.zeros(blocked.shape, bool)
    visited[frames[..., 1].ravel(), frames[..., 0].ravel()] = True
    assert visited[res.path[:, 1], res.path[:, 0]].all()
    steps = np.abs(np.diff(res.path, axis=0))
    assert res.path_length == pytest.approx(steps.max(axis=1).sum() + (np.sqrt(2) - 1) * steps.min(axis=1).sum())
    # success means the leader ended within the tolerance
    assert res.success == problem.at_goal(res.trail[-1])
    if not res.success:
        assert res.steps == problem.step_limit


@given(problems(max_side=12), st.integers(0, 2**32 - 1))
def test_same_seed_same_trajectory(pr, seed):
    problem, robots = pr
    a = get_planner("pso", swarm=SwarmParams(robots=robots)).plan(problem, np.random.default_rng(seed))
    b = get_planner("pso", swarm=SwarmParams(robots=robots)).plan(problem, np.random.default_rng(seed))
    assert (a.frames == b.frames).all() and (a.path == b.path).all() and a.steps == b.steps


def test_geodesic_leader_climbs_a_shortest_path():
    blocked = np.zeros((20, 30), bool)
    blocked[3:17, 12] = True
    p = problem_from_blocked(blocked, (2, 10), (25, 10), goal_tolerance=0)
    res = get_planner("pso", swarm=SwarmParams(robots=1), field="geodesic").plan(p, np.random.default_rng(0))
    optimal = p.goal_distance[10, 2]
    assert res.success and res.path_length == pytest.approx(optimal)
    assert octile_length(res.trail) == pytest.approx(optimal)


@given(problems(), st.integers(0, 2**32 - 1), st.floats(0, 2))
def test_geodesic_leader_climbs_shortest_paths_on_random_grids(pr, seed, vcost):
    from swarmpath.fields import FieldParams

    problem, robots = pr
    p = problem_from_blocked(problem.grid.blocked, problem.start_cell, problem.goal_cell, goal_tolerance=0,
                             values=problem.grid.values)
    params = FieldParams(vicinity_cost=vcost)
    alone = get_planner("pso", swarm=SwarmParams(robots=1), field="geodesic", field_params=params)
    res = alone.plan(p, np.random.default_rng(seed))
    optimal = geodesic_distance(p.grid.blocked, p.goal_cell, vicinity=p.grid.vicinity,
                                vicinity_cost=vcost)[p.start_cell[1], p.start_cell[0]]
    assert res.success
    # the climb is a shortest path under the field's own costs
    moves = np.abs(np.diff(res.trail, axis=0))
    diag = (moves == 1).all(axis=1)
    ends = p.grid.vicinity[res.trail[:, 1], res.trail[:, 0]].astype(float)
    cost = np.where(diag, np.sqrt(2), 1.0) + vcost * (ends[:-1] + ends[1:]) / 2
    assert cost.sum() == pytest.approx(optimal, abs=1e-9)
    crowd = get_planner("pso", swarm=SwarmParams(robots=robots), field="geodesic")
    assert crowd.plan(p, np.random.default_rng(seed)).success


def test_geodesic_leader_takes_the_shortest_climb_not_the_nearest_cell():
    # the neighbour nearest the goal is not always on a shortest path (rmtst01 row 371
    # in small): the climb of highest power costs 3 sqrt 2 + 3 here, the shortest 7
    rows = ["##...",
            "....#",
            "..#..",
            ".....",
            "#....",
            "....."]
    blocked = np.array([[c == "#" for c in r] for r in rows])
    p = problem_from_blocked(blocked, (2, 0), (0, 5), goal_tolerance=0)
    assert p.goal_distance[0, 2] == pytest.approx(7.0)
    res = get_planner("pso", swarm=SwarmParams(robots=1)).plan(p, np.random.default_rng(0))
    assert res.success and res.path_length == pytest.approx(7.0)
    assert octile_length(res.trail) == pytest.approx(7.0)


# --- the leader rule against the paper's step list, on hand-made grids -----

def leader_move(arena, pos, i, occupied, u):
    """The leader rule of the reference step for robot ``i`` at ``pos[i]``, the cells ``occupied`` (H, W) held."""
    held = {tuple(c) for c in np.argwhere(occupied)[:, ::-1].tolist()}
    return table_leader_move(TableWorld.of_arena(arena), tuple(int(v) for v in pos[i]), u, held)


def world(power, blocked=None):
    power = np.asarray(power, dtype=float)
    if blocked is None:
        blocked = power < -100
    return Arena2D.create(power, np.asarray(blocked, bool), (0, 0))


def test_leader_takes_highest_neighbour_clockwise_first():
    # STEP 2-4: the scan goes N, NE, E, SE, S, SW, W, NW and keeps the first maximum
    power = [[1, 5, 9],
             [1, 2, 9],
             [1, 1, 1]]
    w = world(power)
    pos = np.array([[1, 1]])
    m = leader_move(w, pos, 0, np.zeros((3, 3), bool), 0.0)
    assert tuple(MOVES[m]) == (1, -1)  # NE (9) comes before E (9)


def test_leader_ignores_occupied_and_blocked_cells():
    power = [[1, 5, -1e6],
             [1, 2, 9],
             [1, 1, 1]]
    occupied = np.zeros((3, 3), bool)
    occupied[1, 2] = True  # E, the best, holds a robot
    m = leader_move(world(power), np.array([[1, 1]]), 0, occupied, 0.0)
    assert tuple(MOVES[m]) == (0, -1)  # N: 5 > 2


def test_leader_moves_randomly_when_nothing_is_better():
    # STEP 5: every neighbour lower or equal: a random one of the free ones
    power = [[1, 1, 1],
             [1, 3, 1],
             [1, -1e6, 1]]
    w = world(power)
    seen = {tuple(MOVES[leader_move(w, np.array([[1, 1]]), 0, np.zeros((3, 3), bool), u)])
            for u in np.linspace(0, 0.999, 50)}
    # S is blocked and SW/SE would cut its corner
    assert seen == {(0, -1), (1, -1), (1, 0), (-1, 0), (-1, -1)}


def test_leader_powmax_starts_at_zero():
    # STEP 1: POWmax = 0, so neighbours of power <= 0 are never "best"
    power = [[-1, -1, -1],
             [-1, -5, -1],
             [-1, -1, -1]]
    w = world(power)
    m1 = leader_move(w, np.array([[1, 1]]), 0, np.zeros((3, 3), bool), 0.0)
    m2 = leader_move(w, np.array([[1, 1]]), 0, np.zeros((3, 3), bool), 0.9)
    assert m1 != m2  # random, not the scan


def test_followers_head_for_x_plus_v():
    power = np.ones((7, 7))
    w = world(power, np.zeros((7, 7), bool))
    params = SwarmParams(robots=2, inertia=1.0, c1=1.0, c2=1.0, init_speed=0.0)
    st0 = init_swarm(np.array([[3, 3], [0, 0]]), w, params, np.random.default_rng(0))
    st1 = step(st0, w, params, np.random.default_rng(1))
    # the follower (1) moves towards the leader, never away
    assert np.abs(st1.positions[1] - [0, 0]).max() <= 1
    assert ((st1.positions[1] - [0, 0]) >= 0).all()


def test_checker_catches_each_rule():
    b = np.zeros((3, 3), bool)
    b[0, 1] = True
    assert check_transition(b, [[0, 0]], [[2, 0]])  # jump
    assert check_transition(b, [[0, 0]], [[1, 0]])  # blocked
    assert check_transition(b, [[0, 1]], [[1, 0]])  # corner... and blocked
    assert check_transition(b, [[0, 0], [1, 1]], [[1, 1], [0, 0]])  # cut corner + swap
    assert check_transition(np.zeros((2, 2), bool), [[0, 0], [1, 0]], [[1, 1], [0, 1]])  # cross
    assert check_transition(np.zeros((2, 2), bool), [[0, 0], [1, 0]], [[0, 1], [0, 1]])  # share
    assert check_transition(np.zeros((2, 2), bool), [[0, 0], [1, 0]], [[1, 0], [1, 1]]) == []  # a train


@given(st.integers(1, 40), st.integers(1, 40), st.floats(0, 1), st.integers(0, 2**32 - 1))
def test_compiled_legal_move_bits_are_the_numpy_ones(w, h, density, seed):
    blocked = np.random.default_rng(seed).random((h, w)) < density
    bits = legal_move_bits(blocked)
    assert bits.dtype == np.uint16 and np.array_equal(bits, legal_move_bits_reference(blocked))
    # and what they say: bit m set exactly when the move is on the grid, to a free cell, no corner cut
    for y, x in zip(*np.nonzero(~blocked)):
        for m, (dx, dy) in enumerate(MOVES):
            tx, ty = x + dx, y + dy
            ok = 0 <= tx < w and 0 <= ty < h and not blocked[ty, tx]
            if ok and dx and dy:
                ok = not blocked[y, tx] and not blocked[ty, x]
            assert bool(bits[y, x] >> m & 1) == ok
