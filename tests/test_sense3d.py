"""The sensing swarm in voxel worlds (``pso --sensing R`` on a volume): motion rules, sensing, arrival.

On random small voxel worlds, for every team rule, ``los`` and ``disc`` and ranges 1 to 3,
checked independently of the swarm's own code at every step: the exact 3D motion-rule
checker (:func:`check_transition3`: one voxel a move, every voxel of its box free, no shared
voxel, no swap or crossing) and the vectorised one (:func:`count_violations3`); every voxel
of every move's box was sensed at that step by some robot, and by the moving robot itself
when its range reaches the whole box (recomputed here with :func:`sense3` from the recorded
positions); the goal is reached whenever the start's
region holds it and ``unreachable`` is reported otherwise; the same inputs give the same run.
"""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from swarmpath.cells import MOVES3
from swarmpath.cli import main
from swarmpath.errors import Stopped
from swarmpath.planners import get_spec
from swarmpath.planners.pso import plan_voxels
from swarmpath.search.oracle import voxel_distance_oracle
from swarmpath.sensing.sensors import SensorModel
from swarmpath.sensing.belief import VoxelBelief
from swarmpath.sensing.sensors import sense3
from swarmpath.swarm.local_voxels import VolumeFields, frontier_voxels, max_axes, run_voxel_team
from swarmpath.swarm.motion import check_transition_with_movers
from swarmpath.swarm.team import TEAM_RULES
from swarmpath.swarm.motion import check_transition as check_transition3
from swarmpath.swarm.motion import count_violations as count_violations3
from swarmpath.swarm.state import formation3
from swarmpath.problem import problem_from_blocked as problem_from_voxels
from swarmpath.swarm.motion import legal_move_bits_reference as legal_move_bits3_reference
from swarmpath.world.generate import VOXEL_FAMILIES, generate_voxels

from voxel_support import random_world as _world, StopAfter as _StopAfter

CUP = Path(__file__).resolve().parent.parent / "examples" / "voxels" / "cup32.3dmap"
PSO = get_spec("pso").options


def _problem(b, sensor, tolerance=0.0):
    zs, ys, xs = b.shape
    p = problem_from_voxels(b, (0, 0, 0), (xs - 1, ys - 1, zs - 1), goal_tolerance=tolerance, check_reachable=False)
    return replace(p, sensor=sensor)


def _box(move):
    dx, dy, dz = move
    return [(ex, ey, ez) for ez in {0, dz} for ey in {0, dy} for ex in {0, dx} if (ex, ey, ez) != (0, 0, 0)]


def _region(b, start) -> int:
    """Free voxels 26-connected (box rule) to ``start``: the oracle's finite distances."""
    return int(np.isfinite(voxel_distance_oracle(b, start)).sum())


def _check_run(b, sensor, frames, walkers=None):
    """Every step of ``frames`` against the motion rules and the sensing rule (module docstring);
    with ``walkers`` ``(T + 1, K, 3)``, also against theirs (they hide what is behind them)."""
    zs, ys, xs = b.shape
    assert count_violations3(b, frames) == 0
    for t in range(len(frames) - 1):
        before, after = frames[t].astype(np.int64), frames[t + 1].astype(np.int64)
        assert check_transition3(b, before, after) == [], t
        seen_by = b
        if walkers is not None:
            assert check_transition_with_movers(b, before, after, walkers[t], walkers[t + 1]) == [], t
            seen_by = b.copy()
            seen_by[walkers[t][:, 2], walkers[t][:, 1], walkers[t][:, 0]] = True
        own = [set(sense3(sensor, c, seen_by).tolist()) for c in before]
        sensed = set().union(*own)
        for i, (p, q) in enumerate(zip(before.tolist(), after.tolist())):
            d = [q[k] - p[k] for k in range(3)]
            for dx, dy, dz in _box(d):
                v = (p[2] + dz) * ys * xs + (p[1] + dy) * xs + p[0] + dx
                assert v in sensed, (t, p, q)  # sensed at this step, by some robot
                if sum(map(abs, d)) <= max_axes(sensor):  # a move whose box the robot reaches: by itself
                    assert v in own[i], (t, i, p, q)
                assert not seen_by[p[2] + dz, p[1] + dy, p[0] + dx]  # no wall, no walker


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 2**31), st.floats(0.0, 0.4), st.sampled_from(["los", "disc"]),
       st.sampled_from([1.0, 1.5, 2.0, 3.0]), st.sampled_from(TEAM_RULES), st.integers(1, 8),
       st.sampled_from([(4, 4, 4), (3, 5, 6), (2, 6, 6), (5, 5, 3)]))
def test_every_step_legal_sensed_and_the_goal_reached(seed, density, model, radius, rule, robots, shape):
    b = _world(seed, shape, density)
    region = _region(b, (0, 0, 0))
    assume(region >= robots)
    sensor = SensorModel(radius, model)
    problem = _problem(b, sensor)
    cells = formation3(b, (0, 0, 0), robots)
    run = run_voxel_team(problem, cells, followers=rule, step_limit=20 * b.size + 100)
    _check_run(b, sensor, run.sim.frames)
    zs, ys, xs = b.shape
    reachable = np.isfinite(voxel_distance_oracle(b, (0, 0, 0))[zs - 1, ys - 1, xs - 1])
    assert run.sim.reason == ("goal" if reachable else "unreachable")
    if reachable:
        step, robot = run.arrival
        assert step == run.sim.steps and tuple(run.sim.frames[-1][robot]) == (xs - 1, ys - 1, zs - 1)
    again = run_voxel_team(problem, cells, followers=rule, step_limit=20 * b.size + 100)
    assert np.array_equal(again.sim.frames, run.sim.frames) and np.array_equal(again.sim.trail, run.sim.trail)


@settings(max_examples=30, deadline=None)
@given(st.integers(0, 2**31), st.floats(0.0, 0.3), st.sampled_from(["los", "disc"]), st.sampled_from([1.0, 1.5, 3.0]),
       st.sampled_from(TEAM_RULES), st.integers(1, 6), st.integers(1, 4))
def test_random_walkers_every_step_legal_and_sensed(seed, density, model, radius, rule, robots, walkers):
    b = _world(seed, (5, 6, 6), density)
    assume(_region(b, (0, 0, 0)) >= robots + walkers + 30)
    sensor = SensorModel(radius, model)
    problem = replace(_problem(b, sensor), walkers=walkers, mover_seed=seed % 1000)
    cells = formation3(b, (0, 0, 0), robots)
    run = run_voxel_team(problem, cells, followers=rule, step_limit=400)
    assert run.movers.shape == (run.sim.steps + 1, walkers, 3)
    _check_run(b, sensor, run.sim.frames, run.movers)
    assert not b[run.mover_seen].any()  # a voxel a walker was seen on is no wall
    zs, ys, xs = b.shape
    reachable = np.isfinite(voxel_distance_oracle(b, (0, 0, 0))[zs - 1, ys - 1, xs - 1])
    assert (run.sim.reason == "unreachable") == (not reachable)
    again = run_voxel_team(problem, cells, followers=rule, step_limit=400)
    assert np.array_equal(again.sim.frames, run.sim.frames) and np.array_equal(again.movers, run.movers)


def test_walkers_never_block_a_robot_for_good():
    """On open worlds the swarm meets walkers and still arrives, every step legal."""
    for seed in range(4):
        b = np.zeros((6, 8, 8), bool)
        problem = replace(problem_from_voxels(b, (0, 0, 0), (7, 7, 5), goal_tolerance=0.0),
                          sensor=SensorModel(2.0, "los"), walkers=6, mover_seed=seed)
        res = plan_voxels(problem, PSO(robots=8), np.random.default_rng(0))
        assert res.success and res.agents.movers.shape[1:] == (6, 3) and res.summary["movers"] == 6
        _check_run(b, problem.sensor, res.frames, res.agents.movers)


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 2**31), st.floats(0.0, 0.45), st.integers(1, 4), st.sampled_from([1, 2, 3]))
def test_fields_are_shortest_distances_from_the_nearest_source(seed, density, k, axes):
    b = _world(seed, (4, 5, 3), density)
    free = np.argwhere(~b)[:, ::-1]  # (x, y, z)
    src = free[np.random.default_rng(seed).choice(len(free), size=min(k, len(free)), replace=False)]
    f = VolumeFields(b.shape, axes)
    zs, ys, xs = b.shape
    got = f.distance(b, f.flat(src)).reshape(zs + 2, ys + 2, xs + 2)[1:-1, 1:-1, 1:-1]
    want = np.full(b.shape, np.inf)
    for s in src:
        want = np.minimum(want, _dijkstra(b, tuple(s), axes))
    assert np.allclose(got, want, equal_nan=False) and np.array_equal(np.isinf(got), np.isinf(want))


def _dijkstra(b, src, axes):
    """Plain Dijkstra over the moves changing at most ``axes`` axes (box rule): the fields' oracle."""
    import heapq

    zs, ys, xs = b.shape
    d = np.full(b.shape, np.inf)
    d[src[2], src[1], src[0]] = 0.0
    heap = [(0.0, src)]
    moves = [m for m in MOVES3.tolist() if 0 < sum(1 for v in m if v) <= axes]
    while heap:
        du, (x, y, z) = heapq.heappop(heap)
        if du > d[z, y, x]:
            continue
        for m in moves:
            box = [(x + ex, y + ey, z + ez) for ex, ey, ez in _box(m)]
            if all(0 <= a < xs and 0 <= c < ys and 0 <= e < zs and not b[e, c, a] for a, c, e in box):
                nx, ny, nz = x + m[0], y + m[1], z + m[2]
                nd = du + float(np.sqrt(sum(v * v for v in m)))
                if nd < d[nz, ny, nx]:
                    d[nz, ny, nx] = nd
                    heapq.heappush(heap, (nd, (nx, ny, nz)))
    return d


@settings(max_examples=30, deadline=None)
@given(st.integers(0, 2**31), st.floats(0.0, 0.5), st.sampled_from([1.0, 1.5, 2.0, 3.0]))
def test_legal_bits_of_many_robots(seed, density, radius):
    b = _world(seed, (4, 4, 5), density)
    full = VoxelBelief(b, None)
    full.sense((0, 0, 0), 0)
    cells = np.argwhere(~b)[:, ::-1]
    ref = legal_move_bits3_reference(b)
    assert np.array_equal(full.legal_bits_at(cells), ref[cells[:, 2], cells[:, 1], cells[:, 0]])
    seen = VoxelBelief(b, SensorModel(radius, "los"))
    seen.sense(cells[0], 3)
    bits = seen.legal_bits_at(cells)
    assert all(seen.legal_bits(c) == int(v) for c, v in zip(cells, bits))
    assert np.all((bits & ~ref[cells[:, 2], cells[:, 1], cells[:, 0]]) == 0)  # never more than the true map allows


def test_frontier_voxels_have_an_unknown_face_neighbour():
    rng = np.random.default_rng(3)
    known, blocked = rng.random((4, 5, 6)) < 0.6, rng.random((4, 5, 6)) < 0.2
    got = frontier_voxels(known, blocked)
    zs, ys, xs = known.shape
    for z, y, x in np.ndindex(known.shape):
        near = any(0 <= x + dx < xs and 0 <= y + dy < ys and 0 <= z + dz < zs and not known[z + dz, y + dy, x + dx]
                   for dx, dy, dz in ((1, 0, 0), (-1, 0, 0), (0, 1, 0), (0, -1, 0), (0, 0, 1), (0, 0, -1)))
        assert got[z, y, x] == (known[z, y, x] and not blocked[z, y, x] and near)


def test_a_wall_in_the_way_is_found_and_walked_round():
    b = np.zeros((1, 9, 9), bool)
    b[0, 4, :8] = True  # a wall with a gap at x = 8
    problem = replace(problem_from_voxels(b, (0, 0, 0), (0, 8, 0), goal_tolerance=0.0), sensor=SensorModel(2.0, "los"))
    res = plan_voxels(problem, PSO(robots=5), np.random.default_rng(0))
    assert res.success and res.summary["searches"] >= 2
    assert res.summary["known_fraction"] < 1.0 and res.summary["first_arrival_step"] == res.steps
    assert (res.path[:, 0] == 8).any()  # through the gap
    assert not b[res.path[:, 2], res.path[:, 1], res.path[:, 0]].any()
    cells = formation3(b, (0, 0, 0), 5)
    for rule in TEAM_RULES:  # the run's own check of every step finds nothing either
        assert run_voxel_team(problem, cells, followers=rule, validate=True).violations == []


def test_stop_is_checked_every_step():
    b = np.zeros((1, 9, 9), bool)
    b[0, 4, :8] = True
    problem = replace(problem_from_voxels(b, (0, 0, 0), (0, 8, 0), goal_tolerance=0.0), sensor=SensorModel(2.0, "los"))
    steps = plan_voxels(problem, PSO(robots=4), np.random.default_rng(0)).steps
    stop = _StopAfter(5)
    with pytest.raises(Stopped):
        plan_voxels(problem, PSO(robots=4), np.random.default_rng(0), stop=stop)
    assert stop.checks == 5 < steps


def test_cli_run_with_sensing(tmp_path):
    out = tmp_path / "run"
    assert main(["run", str(CUP), "--planner", "pso", "--robots", "30", "--sensing", "4", "--start", "13,13,13",
                 "--goal", "29,30,30", "--out", str(out), "--no-figures"]) == 0
    doc = json.loads((out / "result.json").read_text())
    assert doc["success"] and doc["dims"] == 3 and doc["planner"] == "pso" and doc["followers"] == "frontier"
    assert doc["sensing"] == 4.0 and doc["sensor_model"] == "los" and 0 < doc["known_fraction"] < 1
    assert len(doc["path"][0]) == 3
    frames = np.load(out / "trajectory.npz")["positions"]
    assert frames.shape[1:] == (30, 3)
    from swarmpath.world.maps.voxel import read_3dmap

    assert count_violations3(read_3dmap(CUP), frames) == 0


def test_cli_run_with_walkers(tmp_path):
    out = tmp_path / "run"
    assert main(["run", str(CUP), "--planner", "pso", "--robots", "20", "--sensing", "4", "--movers", "6",
                 "--start", "13,13,13", "--goal", "29,30,30", "--out", str(out), "--no-figures"]) == 0
    doc = json.loads((out / "result.json").read_text())
    assert doc["success"] and doc["movers"] == 6
    with np.load(out / "trajectory.npz") as z:
        assert z["movers"].shape == (z["positions"].shape[0], 6, 3)


@pytest.mark.parametrize("flags, says", [
    (["--followers", "paper"], "--followers"),
    (["--field", "ring"], "--field"),
    (["--sensing", "0", "--movers", "2"], "give --sensing R"),
])
def test_cli_unsupported_exit_2(flags, says, capsys):
    args = ["run", str(CUP), "--start", "13,13,13", "--goal", "29,30,30", "--no-figures"]
    if "--sensing" not in flags:
        args += ["--sensing", "4"]
    if "--planner" not in flags:
        args += ["--planner", "pso"]
    code = main(args + flags)
    err = capsys.readouterr().err
    assert code == 2 and says in err and "Traceback" not in err and len(err.strip().splitlines()) == 1


@pytest.mark.slow
@pytest.mark.parametrize("family", VOXEL_FAMILIES)
def test_generated_worlds_all_reached(family):
    """Every family, sides 12 and 20, three seeds, every rule, two sensors, and among 8 random walkers:
    100%, every step legal."""
    for size in (12, 20):
        for seed in range(3):
            b, s, g = generate_voxels(family, size, np.random.default_rng(seed))
            base = problem_from_voxels(b, s, g, goal_tolerance=0.0)
            for rule in TEAM_RULES:
                for sensor in (SensorModel(1.0, "los"), SensorModel(4.0, "disc")):
                    res = plan_voxels(replace(base, sensor=sensor), PSO(robots=30, followers=rule), np.random.default_rng(0))
                    assert res.success, (family, size, seed, rule, sensor)
                    assert count_violations3(b, res.frames) == 0
            walked = replace(base, sensor=SensorModel(3.0, "los"), walkers=8, mover_seed=seed)
            res = plan_voxels(walked, PSO(robots=30), np.random.default_rng(0))
            assert res.success and count_violations3(b, res.frames) == 0, (family, size, seed, "walkers")
            f, w = res.frames, res.agents.movers
            assert all(check_transition_with_movers(b, f[t], f[t + 1], w[t], w[t + 1]) == [] for t in range(len(f) - 1))
