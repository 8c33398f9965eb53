"""The metaheuristics ``ga`` and ``sa`` in voxel worlds: legal 26-move paths from the start, at the
goal when solved, never shorter than the optimum (scipy's Dijkstra), one seed one result, the
operators' paths legal, and near-optimal paths on the generated worlds."""

from __future__ import annotations

import json

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from swarmpath.kernels import flat_path_moves as kv
from swarmpath.planners import get_spec
from swarmpath.planners.path_moves import Stream, voxel_task
from swarmpath.planners.solve import dims_planners, solve
from swarmpath.search.geodesic import padded_cells, voxel_distance
from swarmpath.search.oracle import voxel_distance_oracle
from swarmpath.swarm.motion import count_violations as count_violations3
from swarmpath.problem import problem_from_blocked
from swarmpath.world.generate import generate_voxels

from voxel_support import random_world as _world, legal_walk as _legal_walk

PLANNERS = ("ga", "sa")
#: Small budgets: the properties hold for any budget.
SMALL = {"ga": {"population": 6, "generations": 4}, "sa": {"temperatures": 4, "moves": 8, "probes": 4}}


def _plan(name, b, start, goal, seed=0, tolerance=0.0, steps=None, **options):
    problem = problem_from_blocked(b, start, goal, goal_tolerance=tolerance, step_limit=steps, check_reachable=False)
    opts = get_spec(name).parse({**SMALL[name], **options})
    return problem, solve(problem, name, opts, rng=np.random.default_rng(seed))


def test_registered_in_3d():
    assert {"ga", "sa"} <= set(dims_planners(3))
    assert all(get_spec(n).dims == (2, 3) for n in PLANNERS)


@pytest.mark.parametrize("name", PLANNERS)
@settings(max_examples=25, deadline=None)
@given(st.integers(0, 2**31), st.floats(0.0, 0.4), st.floats(0.0, 2.5))
def test_legal_from_start_to_goal_never_below_optimal(name, seed, density, tolerance):
    b = _world(seed, (5, 6, 7), density)
    start, goal = (0, 0, 0), (6, 5, 4)
    oracle = voxel_distance_oracle(b, start)
    problem, res = _plan(name, b, start, goal, seed, tolerance)
    if not np.isfinite(oracle[4, 5, 6]):
        assert res.status == "failed" and res.reason == "unreachable"
        return
    assert res.success and res.reason == "goal"
    assert tuple(res.path[0]) == start and problem.at_goal(res.path[-1])
    assert not any(problem.at_goal(p) for p in res.path[:-1])  # cut at the first goal voxel
    assert not b[res.path[:, 2], res.path[:, 1], res.path[:, 0]].any()
    assert _legal_walk(b, res.path)
    end = res.path[-1]
    assert res.path_length >= oracle[end[2], end[1], end[0]] - 1e-9
    assert count_violations3(b, res.frames) == 0 and res.steps == len(res.path) - 1


@pytest.mark.parametrize("name", PLANNERS)
@settings(max_examples=10, deadline=None)
@given(st.integers(0, 2**31), st.floats(0.0, 0.3))
def test_same_seed_same_result(name, seed, density):
    b = _world(seed, (6, 6, 6), density)
    _, r1 = _plan(name, b, (0, 0, 0), (5, 5, 5), seed)
    _, r2 = _plan(name, b, (0, 0, 0), (5, 5, 5), seed)
    assert r1.status == r2.status and np.array_equal(r1.path, r2.path)
    assert json.dumps(r1.summary) == json.dumps(r2.summary)


@pytest.mark.parametrize("name", PLANNERS)
def test_step_limit_cuts_the_path(name):
    b = np.zeros((4, 4, 12), dtype=bool)
    _, res = _plan(name, b, (0, 0, 0), (11, 3, 3), steps=5)
    assert res.status == "approximate" and res.reason == "step_limit" and len(res.path) == 6


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 2**31), st.floats(0.0, 0.35), st.integers(0, 2))
def test_operators_keep_paths_legal(seed, density, which):
    """Every operator maps legal paths between the same two voxels to legal paths between them, and
    pulling taut never lengthens one."""
    b = _world(seed, (6, 5, 7), density)
    problem = problem_from_blocked(b, (0, 0, 0), (6, 4, 5), goal_tolerance=0.0, check_reachable=False)
    task = voxel_task(problem)
    if task is None:
        return
    scr = task.scratch
    with Stream(np.random.default_rng(seed)) as rs:
        a = kv.construct(scr, rs, task.start, task.goal, 1.0, 0.5, 0.5, 16)
        c = kv.construct(scr, rs, task.start, task.goal, 1.0, 0.5, 0.5, 16)
        if which == 0:
            out = kv.reroute(scr, rs, a, 16, False, 2, 0.0, 1.0, 8, 16)
        elif which == 1:
            out = kv.crossover(scr, rs, a, c, 8)
        else:
            lo, hi = np.zeros(3, np.int64), scr.size - 1
            raw = kv.greedy_route(scr, rs, task.start, task.goal, lo, hi, 2.0)
            out = kv.shortcut(scr, raw, 8, 4)
            assert kv.path_length(scr, out) <= kv.path_length(scr, raw) + 1e-9
    for p in (a, c, out):
        cells = padded_cells(p, task.dims)
        assert tuple(cells[0]) == (0, 0, 0) and tuple(cells[-1]) == (6, 4, 5)
        assert len(set(p.tolist())) == len(p)  # no loops
        assert _legal_walk(b, cells) and kv.legal_path(scr, p)
        assert abs(kv.path_length(scr, p) - sum(np.linalg.norm(np.diff(cells, axis=0), axis=1))) < 1e-9


@pytest.mark.slow
@pytest.mark.parametrize("name", PLANNERS)
@pytest.mark.parametrize("family", ["cup", "pillars"])
def test_near_optimal_on_generated_worlds(name, family):
    """The default options on generated worlds: solved, median length within 5% of the optimum."""
    ratios = []
    for seed in range(3):
        b, s, g = generate_voxels(family, 16, np.random.default_rng(seed))
        problem = problem_from_blocked(b, s, g, goal_tolerance=0.0)
        res = solve(problem, name, get_spec(name).parse({}), rng=np.random.default_rng(seed))
        assert res.success and _legal_walk(b, res.path)
        ratios.append(res.path_length / float(voxel_distance(b, g)[s[2], s[1], s[0]]))
    assert min(ratios) >= 1 - 1e-9 and float(np.median(ratios)) <= 1.05
