"""The ant colony ``aco`` in voxel worlds: the 2D colony's kernel on the 26-move table. Legal 26-move
paths from the start to the goal, never shorter than the optimum (scipy's Dijkstra), every ant's
every step legal (no corner cut, no shared voxel, no crossing), one seed one result, the options,
stop and memory rules of 2D, and near-optimal paths on the generated worlds."""

from __future__ import annotations

import json

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from swarmpath.cells import MOVES3, move_table
from swarmpath.errors import InputError, Stopped
from swarmpath.kernels import aco_state as ks
from swarmpath.planners import aco as aco_mod
from swarmpath.planners import get_spec
from swarmpath.planners import PlanHooks
from swarmpath.planners.solve import dims_planners, solve
from swarmpath.search.geodesic import voxel_distance
from swarmpath.search.oracle import voxel_distance_oracle
from swarmpath.stop import Stop
from swarmpath.swarm.motion import check_transition as check_transition3
from swarmpath.swarm.motion import count_violations as count_violations3
from swarmpath.problem import problem_from_blocked as problem_from_voxels
from swarmpath.world.generate import generate_voxels

from voxel_support import random_world as _world, legal_walk as _legal_walk

#: Small budgets: the properties hold for any budget.
SMALL = {"ants": 4, "iterations": 3}


def _plan(b, start, goal, seed=0, tolerance=0.0, steps=None, **options):
    problem = problem_from_voxels(b, start, goal, goal_tolerance=tolerance, step_limit=steps, check_reachable=False)
    return problem, solve(problem, "aco", get_spec("aco").parse({**SMALL, **options}), rng=np.random.default_rng(seed))


def test_registered_in_both_dimensions(capsys):
    from swarmpath.cli import main

    assert "aco" in dims_planners(3) and get_spec("aco").dims == (2, 3)
    assert main(["planners", "--json"]) == 0
    listed = {d["name"]: d["dims"] for d in json.loads(capsys.readouterr().out)}
    assert listed["aco"] == [2, 3]


def test_the_move_tables_are_the_boxes_of_the_motion_rules():
    """A move's box (the corners besides its two ends) and its length, read back as offsets."""
    for dims in (2, 3):
        cells = aco_mod.Cells((5,) * dims)
        off, cost, box, nbox, cheb = ks.move_tables(dims, cells.strides)
        centre = cells.flat(np.full((1, dims), 2))[0]
        moves = MOVES3 if dims == 3 else move_table(2)[0]
        for m, d in enumerate(moves):
            assert tuple(cells.coords(centre + off[m]) - 2) == tuple(d)
            assert cost[m] == pytest.approx(float(np.linalg.norm(d)))
            corners = {tuple(cells.coords(centre + box[m, k]) - 2) for k in range(nbox[m])}
            expect = {tuple(e) for e in np.ndindex(*(2,) * dims)}
            expect = {tuple(c * v for c, v in zip(e, d)) for e in expect} - {tuple([0] * dims), tuple(d)}
            assert corners == expect
            assert all(cheb[m, k] == np.abs(np.asarray(d) - moves[k]).max() for k in range(len(moves)))


@settings(max_examples=25, deadline=None)
@given(st.integers(0, 2**31), st.floats(0.0, 0.4), st.floats(0.0, 2.5))
def test_legal_from_start_to_goal_never_below_optimal(seed, density, tolerance):
    b = _world(seed, (5, 6, 7), density)
    start, goal = (0, 0, 0), (6, 5, 4)
    oracle = voxel_distance_oracle(b, start)
    problem, res = _plan(b, start, goal, seed, tolerance)
    if not np.isfinite(oracle[4, 5, 6]):
        assert res.status == "failed" and res.reason == "unreachable"
        return
    assert res.success and res.reason == "goal"
    assert tuple(res.path[0]) == start == tuple(res.start) and problem.at_goal(res.path[-1])
    assert tuple(res.path[-1]) == tuple(res.end)
    assert not b[res.path[:, 2], res.path[:, 1], res.path[:, 0]].any()
    assert _legal_walk(b, res.path)
    end = res.path[-1]
    assert res.path_length >= oracle[end[2], end[1], end[0]] - 1e-9
    frames = res.frames
    assert frames.shape[1:] == (SMALL["ants"], 3) and tuple(frames[0, 0]) == start
    assert count_violations3(b, frames) == 0
    assert (frames[np.arange(len(frames)), res.leader] == res.trail).all()


@settings(max_examples=8, deadline=None)
@given(st.integers(0, 2**31), st.floats(0.0, 0.3))
def test_a_crowded_colony_keeps_every_rule_exactly(seed, density):
    """Many ants in a small volume: every recorded step passes the exact 3D checker."""
    b = _world(seed, (3, 4, 5), density)
    free = int((~b).sum())
    problem, res = _plan(b, (0, 0, 0), (4, 3, 2), seed, ants=max(1, min(10, free // 3)), iterations=2)
    if res.status == "failed":
        return
    frames = res.frames
    for k in range(1, len(frames)):
        assert check_transition3(b, frames[k - 1], frames[k]) == []


@settings(max_examples=10, deadline=None)
@given(st.integers(0, 2**31), st.floats(0.0, 0.3), st.sampled_from(["mmas", "as", "elitist"]))
def test_same_seed_same_result(seed, density, variant):
    b = _world(seed, (6, 6, 6), density)
    _, r1 = _plan(b, (0, 0, 0), (5, 5, 5), seed, variant=variant)
    _, r2 = _plan(b, (0, 0, 0), (5, 5, 5), seed, variant=variant)
    assert r1.status == r2.status and np.array_equal(r1.path, r2.path)
    assert np.array_equal(r1.trail, r2.trail)
    assert (r1.frames is None) == (r2.frames is None)
    assert r1.frames is None or np.array_equal(r1.frames, r2.frames)
    assert json.dumps(r1.stats) == json.dumps(r2.stats) and r1.summary == r2.summary


def test_stats_and_layers_are_the_2d_ones():
    b = np.zeros((4, 5, 6), dtype=bool)
    _, res = _plan(b, (0, 0, 0), (5, 4, 3))
    s = res.stats
    assert res.summary["variant"] == "mmas" and s["iterations"] == SMALL["iterations"] and len(s["history"]) == s["iterations"]
    assert set(s["ant_steps"]) == set(aco_mod.TALLY) and s["tours_found"] >= 1
    assert res.layers["pheromone"].shape == res.layers["visits"].shape == b.shape
    assert res.robots == SMALL["ants"] and res.visited.shape == b.shape


def test_a_step_limit_before_any_tour_is_approximate():
    b = np.zeros((4, 4, 12), dtype=bool)
    _, res = _plan(b, (0, 0, 0), (11, 3, 3), steps=5)
    assert res.status == "approximate" and res.reason == "step_limit" and res.steps == 5
    assert tuple(res.path[0]) == (0, 0, 0) and _legal_walk(b, res.path)


def test_too_many_ants_for_the_volume_is_a_clear_error():
    b = np.ones((3, 3, 3), dtype=bool)
    b[0, 0, :] = False
    with pytest.raises(InputError, match="only 3 free cells") as e:
        _plan(b, (0, 0, 0), (2, 0, 0), ants=5)
    assert e.value.field == "ants"


def test_the_memory_cap_is_a_clear_error(monkeypatch):
    monkeypatch.setattr(aco_mod, "MAX_STATE_BYTES", 1000)
    with pytest.raises(InputError, match="tabu lists") as e:
        _plan(np.zeros((6, 6, 6), dtype=bool), (0, 0, 0), (5, 5, 5))
    assert e.value.field == "ants"


@pytest.mark.parametrize("family", ["cup", "floors"])
def test_the_memory_estimate_covers_the_measured_peak(family):
    """The planner's memory hook, through the run's estimate, is not below what numpy allocated at the
    3D run's peak (tracemalloc sees numpy's buffers)."""
    import tracemalloc

    from swarmpath.memory import estimate
    from swarmpath.swarm.simulate import Recording

    b, s, g = generate_voxels(family, 16, np.random.default_rng(0))
    problem = problem_from_voxels(b, s, g, goal_tolerance=0.0)
    spec = get_spec("aco")
    opts = spec.parse({"iterations": 3})
    solve(problem, "aco", opts, rng=np.random.default_rng(0))  # compiled, and the problem's caches made
    tracemalloc.start()
    try:
        solve(problem, "aco", opts, rng=np.random.default_rng(0), hooks=PlanHooks(recording=Recording("all")))
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    parts = estimate(problem, spec, opts, Recording("all"))
    assert sum(v for k, v in parts.items() if k != "steps") >= peak


def test_a_stop_ends_the_run():
    b = np.zeros((8, 8, 8), dtype=bool)
    problem = problem_from_voxels(b, (0, 0, 0), (7, 7, 7), goal_tolerance=0.0)
    with pytest.raises(Stopped) as e:
        solve(problem, "aco", get_spec("aco").parse({"iterations": 100000}), rng=np.random.default_rng(0), hooks=PlanHooks(stop=Stop(time_limit=0.3)))
    assert e.value.reason == "time_limit"


def test_it_plans_blind_and_never_searches(monkeypatch):
    """Fair play: no goal distance and no shortest-path search while the colony plans."""
    import scipy.sparse.csgraph as csgraph

    import swarmpath.search.geodesic as search
    import swarmpath.search.oracle as oracle

    def forbid(*_, **__):
        raise AssertionError("an exact shortest-path search ran for aco")

    b = _world(3, (6, 6, 6), 0.2)
    reachable = np.isfinite(voxel_distance_oracle(b, (0, 0, 0))[5, 5, 5])
    problem = problem_from_voxels(b, (0, 0, 0), (5, 5, 5), goal_tolerance=0.0, check_reachable=False)
    for module, name in ((search, "geodesic_distance"), (search, "voxel_distance"), (search, "voxel_path"),
                         (search, "_search"), (oracle, "dijkstra"), (csgraph, "dijkstra"), (csgraph, "shortest_path")):
        monkeypatch.setattr(module, name, forbid)
    res = solve(problem, "aco", get_spec("aco").parse(SMALL), rng=np.random.default_rng(0))
    assert res.success == bool(reachable) and "goal_distance" not in problem.__dict__


def test_the_cli_runs_aco_on_a_3dmap(tmp_path):
    from swarmpath.cli import main

    out = tmp_path / "r"
    assert main(["run", "examples/voxels/cup32.3dmap", "--planner", "aco", "--start", "13,13,13",
                 "--goal", "29,30,30", "--set", "iterations=5", "--out", str(out), "-q"]) == 0
    doc = json.loads((out / "result.json").read_text())
    assert doc["planner"] == "aco" and doc["dims"] == 3 and doc["success"]


@pytest.mark.slow
@pytest.mark.parametrize("family", ["cup", "floors", "pillars", "blobs"])
def test_near_optimal_on_generated_worlds(family):
    """The default options on generated worlds: solved, median length within 5% of the optimum."""
    ratios = []
    for seed in range(3):
        b, s, g = generate_voxels(family, 16, np.random.default_rng(seed))
        problem = problem_from_voxels(b, s, g, goal_tolerance=0.0)
        res = solve(problem, "aco", get_spec("aco").parse({}), rng=np.random.default_rng(seed))
        assert res.success and _legal_walk(b, res.path) and count_violations3(b, res.frames) == 0
        ratios.append(res.path_length / float(voxel_distance(b, g)[s[2], s[1], s[0]]))
    assert float(np.median(ratios)) <= 1.05
