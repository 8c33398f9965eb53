"""The team rules of the sensing swarm: their searches against the oracle, and many robots beating one."""

from __future__ import annotations

import math

import numpy as np
import pytest
from conftest import reachable_pairs
from hypothesis import given
from hypothesis import strategies as st

from swarmpath.errors import InputError
from swarmpath.kernels.team_search import descend, team_search
from swarmpath.planners import PlanHooks
from swarmpath.planners.solve import solve
from swarmpath.problem import problem_from_blocked
from swarmpath.search.geodesic import geodesic_distance
from swarmpath.sensing import SensorModel
from swarmpath.swarm.local import LocalSwarm
from swarmpath.swarm.params import SwarmParams
from swarmpath.swarm.simulate import Recording
from swarmpath.swarm.team import frontier_mask
from swarmpath.world.generate import comb, office

NONE = Recording("none")


def search(blocked, sources, offsets, stop=-1, bound=math.inf, aim=False, marks=None, need=0):
    h, w = blocked.shape
    d = np.full(h * w, np.inf)
    t = np.empty(h * w, dtype=np.int64)
    m = np.zeros(h * w, dtype=bool) if marks is None else marks.reshape(-1)
    n = team_search(blocked, np.asarray(sources, np.int64), np.asarray(offsets, float), stop, bound, aim, m, need,
                    d, t)
    assert set(t[:n].tolist()) == set(np.flatnonzero(np.isfinite(d)).tolist())  # every cell written is listed
    return d.reshape(h, w)


@given(reachable_pairs(max_side=14, max_density=0.4), st.data())
def test_the_team_search_is_the_geodesic_distance_from_its_nearest_source(case, data):
    blocked, start, goal, _ = case
    h, w = blocked.shape
    free = np.flatnonzero(~blocked.reshape(-1))
    k = data.draw(st.integers(1, min(4, len(free))))
    src = data.draw(st.lists(st.sampled_from(free.tolist()), min_size=k, max_size=k, unique=True))
    off = data.draw(st.lists(st.sampled_from([0.0, 1.0, 2.5]), min_size=k, max_size=k))
    want = np.min([o + geodesic_distance(blocked, (s % w, s // w)) for s, o in zip(src, off)], axis=0)
    got = search(blocked, src, off)
    fin = np.isfinite(want)
    assert np.array_equal(np.isfinite(got), fin) and np.allclose(got[fin], want[fin])


@given(reachable_pairs(max_side=14, max_density=0.4), st.booleans())
def test_stopping_early_keeps_the_stop_cell_and_its_shortest_way_exact(case, aim):
    blocked, start, goal, _ = case
    h, w = blocked.shape
    exact = geodesic_distance(blocked, goal)
    s, g = start[1] * w + start[0], goal[1] * w + goal[0]
    d = search(blocked, [g], [0.0], stop=s, aim=aim)
    assert d[start[1], start[0]] == pytest.approx(exact[start[1], start[0]])
    buf = np.empty(h * w, dtype=np.int64)
    k = descend(blocked, d.reshape(-1), s, h * w, buf)
    way = np.stack([buf[:k] % w, buf[:k] // w], axis=1)
    assert tuple(way[0]) == start and tuple(way[-1]) == goal
    steps = np.diff(way, axis=0)
    assert (np.abs(steps).max(axis=1) == 1).all()
    for (x0, y0), (dx, dy) in zip(way[:-1], steps):  # free cells, no corner cut
        assert not blocked[y0 + dy, x0 + dx]
        assert not (dx and dy and (blocked[y0, x0 + dx] or blocked[y0 + dy, x0]))
    length = float(np.where((steps != 0).all(axis=1), math.sqrt(2), 1.0).sum())
    assert length == pytest.approx(exact[start[1], start[0]])


@given(reachable_pairs(max_side=14, max_density=0.3), st.sampled_from([1.0, 2.5, 4.0]), st.integers(1, 6))
def test_bounds_and_counts_stop_the_search_after_every_nearer_cell(case, bound, need):
    blocked, start, _, _ = case
    h, w = blocked.shape
    exact = geodesic_distance(blocked, start)
    s = start[1] * w + start[0]
    d = search(blocked, [s], [0.0], bound=bound)
    near = exact <= bound
    assert np.allclose(d[near], exact[near])
    marks = ~blocked & (np.arange(h * w).reshape(h, w) % 3 == 0)
    d = search(blocked, [s], [0.0], marks=marks, need=need)
    settled = np.sort(exact[marks & np.isfinite(exact)])[:need]
    if len(settled):  # every marked cell up to the need-th nearest has its exact distance
        inside = marks & (exact <= settled[-1])
        assert np.allclose(d[inside], exact[inside])


def test_frontier_cells_are_known_free_cells_beside_unknown_ones():
    known = np.zeros((5, 6), bool)
    known[1:4, 1:4] = True
    blocked = np.zeros((5, 6), bool)
    blocked[2, 3] = True
    f = frontier_mask(known, blocked)
    assert f[1, 1] and f[3, 2] and not f[2, 2] and not f[2, 3] and not f[0, 0]


def arrival(problem, rule, robots):
    r = solve(problem, "pso" if rule else "dstar-lite", {"robots": robots, "followers": rule} if rule else {},
              rng=0, hooks=PlanHooks(recording=NONE))
    assert r.success
    return r.summary["first_arrival_step"]


@pytest.mark.parametrize("arena", [comb(0, width=60, height=40), office(1, rooms=5, room=6, floors=2)],
                         ids=["comb", "office"])
def test_thirty_robots_that_share_what_they_sense_arrive_before_one(arena):
    """On dead-end-rich maps the default rule is at least 10% earlier than one D* Lite robot."""
    q = arena.problem(goal_tolerance=0).with_world(sensor=SensorModel(4, "los"))
    one = arrival(q, None, 1)
    assert arrival(q, "frontier", 30) <= 0.9 * one


def test_followers_never_hold_the_leader_up_in_a_corridor():
    """A corridor one cell wide, the robots in a file: the team arrives as soon as its front robot would."""
    blocked = np.ones((3, 40), bool)
    blocked[1, :] = False
    q = problem_from_blocked(blocked, (5, 1), (38, 1), goal_tolerance=0).with_world(sensor=SensorModel(3, "los"))
    for rule in ("frontier", "dstar", "nearest"):
        s = arrival(q, rule, 6)
        assert s <= 38 - 5, rule  # the file's front robot starts ahead of the start cell


def test_with_a_sensor_the_default_step_limit_covers_every_free_cell():
    a = comb(1, width=120, height=80)
    p = a.problem(goal_tolerance=0)
    q = p.with_world(sensor=SensorModel(4, "los"))
    assert q.step_limit >= int(np.isfinite(p.goal_distance).sum()) > p.step_limit


def test_the_team_rules_need_the_geodesic_field():
    q = comb(0, width=40, height=30).problem(goal_tolerance=0).with_world(sensor=SensorModel(3, "los"))
    with pytest.raises(InputError, match="followers"):
        LocalSwarm(q, np.array([list(q.start_cell)]), SwarmParams(robots=1), np.random.default_rng(0),
                   field="ring", followers="frontier")


@given(reachable_pairs(max_side=14, max_density=0.35), st.sampled_from([1.5, 2.0, 3.0]), st.integers(2, 8),
       st.sampled_from(["frontier", "nearest"]))
def test_the_frontier_kept_step_by_step_is_the_frontier_of_the_shared_map(case, radius, robots, rule):
    blocked, start, goal, reach = case
    if reach < robots + 2:
        return
    q = problem_from_blocked(blocked, start, goal, goal_tolerance=0, step_limit=200)
    q = q.with_world(sensor=SensorModel(radius, "los"))
    from swarmpath.swarm.state import formation
    swarm = LocalSwarm(q, formation(~blocked, start, robots, blocked), SwarmParams(robots=robots),
                       np.random.default_rng(0), followers=rule)
    for _ in range(30):
        belief = swarm.world.belief
        assert np.array_equal(swarm.team.frontier.reshape(blocked.shape),
                              frontier_mask(belief.known, belief.believed_blocked))
        if swarm.world.first_arrival is not None:
            break
        swarm.advance()
