"""D* Lite in voxel worlds: the incremental search against a full search, sensing in 3D, the
robot's walk against the motion and sensing rules, and the run shell.

What the walk tests check, on random small voxel worlds, for ``los`` and ``disc`` and ranges
1 to 4: the robot reaches the goal whenever the start's 26-connected region holds it (and
reports ``failed`` / ``unreachable`` otherwise); every step stays or makes a move of
:data:`MOVES3` whose box is free on the true map (no corner or edge cut); every voxel of
that box lies within the sensing range of the voxel it left (so, the box being free, it was
in sight and sensed at that step: the robot enters nothing it has not just sensed free); the
path is never shorter than the optimum (scipy's Dijkstra), and equals it with full
knowledge; the same inputs give the same walk.
"""

from __future__ import annotations

import json
from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from swarmpath.cells import MOVES3
from swarmpath.cli import main
from swarmpath.errors import Stopped
from swarmpath.kernels import dstar_lite as kd
from swarmpath.planners import get_spec
from swarmpath.kernels.paths import remove_loops
from swarmpath.planners.dstar_lite import plan_dstar_lite3
from swarmpath.search.geodesic import padded_index
from swarmpath.search.oracle import voxel_distance_oracle
from swarmpath.sensing.sensors import SensorModel
from swarmpath.sensing.sensors import ray_voxels, sense3, sensor_table3
from swarmpath.problem import problem_from_blocked
from swarmpath.swarm.motion import legal_move_bits_reference as legal_move_bits3_reference

from voxel_support import random_world as _world, StopAfter as _StopAfter

CUP = Path(__file__).resolve().parent.parent / "examples" / "voxels" / "cup32.3dmap"
_INDEX = {tuple(m): k for k, m in enumerate(MOVES3.tolist())}
OPTIONS = get_spec("dstar-lite").options


def _problem(b, sensor):
    zs, ys, xs = b.shape
    p = problem_from_blocked(b, (0, 0, 0), (xs - 1, ys - 1, zs - 1), goal_tolerance=0.0, check_reachable=False)
    from dataclasses import replace

    return replace(p, sensor=sensor)


def _box(move):
    dx, dy, dz = move
    return [(ex, ey, ez) for ez in {0, dz} for ey in {0, dy} for ex in {0, dx} if (ex, ey, ez) != (0, 0, 0)]


@settings(max_examples=80, deadline=None)
@given(st.integers(0, 2**31), st.floats(0.0, 0.45), st.sampled_from([None, "los", "disc"]),
       st.sampled_from([1.0, 1.5, 2.0, 3.0, 4.0]), st.sampled_from(["octile", "zero"]),
       st.sampled_from(["straight", "diagonal"]))
def test_walk_reaches_legal_sensed_and_not_shorter(seed, density, model, radius, heuristic, tie):
    b = _world(seed, (4, 5, 6), density)
    sensor = None if model is None else SensorModel(radius, model)
    problem = _problem(b, sensor)
    options = OPTIONS(heuristic=heuristic, tie_break=tie)
    res = plan_dstar_lite3(problem, options)
    optimal = voxel_distance_oracle(b, (0, 0, 0))[-1, -1, -1]
    if not np.isfinite(optimal):
        assert res.status == "failed" and res.reason == "unreachable"
        return
    assert res.success and res.reason == "goal"
    trail = res.trail
    assert tuple(trail[0]) == (0, 0, 0) and tuple(trail[-1]) == (5, 4, 3)
    bits = legal_move_bits3_reference(b)
    for p, q in zip(trail[:-1], trail[1:]):
        d = tuple((q - p).tolist())
        assert d in _INDEX
        m = _INDEX[d]
        assert (int(bits[p[2], p[1], p[0]]) >> m) & 1, (p, q)
        if sensor is not None:  # every voxel of the move's box was in range of the robot's voxel
            assert all(sum(v * v for v in e) <= radius**2 + 1e-9 for e in _box(d))
    assert res.path_length >= optimal - 1e-9
    if sensor is None:  # full knowledge: the walk is a shortest path
        assert abs(res.path_length - optimal) < 1e-9
    again = plan_dstar_lite3(problem, options)
    assert np.array_equal(again.trail, trail) and np.array_equal(again.path, res.path)


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 2**31), st.floats(0.0, 0.3), st.lists(st.integers(0, 10**6), min_size=1, max_size=12))
def test_incremental_search_matches_a_full_search(seed, density, changes):
    """After every change of the map (voxels blocked one by one, the robot moving), ``rhs`` of the
    robot's voxel is the shortest distance on the current map, exactly as a full search has it."""
    b = _world(seed, (4, 4, 5), density)
    zs, ys, xs = b.shape
    dims = (xs, ys, zs)
    free = np.zeros((zs + 2, ys + 2, xs + 2), np.uint8)
    free[1:-1, 1:-1, 1:-1] = ~b
    goal = np.zeros_like(free)
    goal[zs, ys, xs] = 1
    a = kd.new_arrays3(free, goal, kd.HEURISTICS3["octile"])
    robot = (0, 0, 0)
    kd.start_search3(a, padded_index(robot, dims))
    kd.compute3(a, 0)
    current = b.copy()
    for c in changes:
        cells = np.flatnonzero(~current.reshape(-1))
        v = int(cells[c % len(cells)])
        z, rest = divmod(v, xs * ys)
        y, x = divmod(rest, xs)
        if (x, y, z) in (robot, (xs - 1, ys - 1, zs - 1)):
            continue
        current[z, y, x] = True
        robot_cells = np.flatnonzero(~current.reshape(-1))
        r = int(robot_cells[(c // 7) % len(robot_cells)])
        rz, rr = divmod(r, xs * ys)
        robot = (rr % xs, rr // xs, rz)
        kd.update_cells3(a, np.array([padded_index((x, y, z), dims)]), np.zeros(0, np.int64),
                         padded_index(robot, dims))
        kd.compute3(a, 0)
        want = voxel_distance_oracle(current, robot)[zs - 1, ys - 1, xs - 1]
        got = kd.start_distance3(a)
        assert (np.isinf(want) and np.isinf(got)) or abs(want - got) < 1e-9


def _touches(d, v) -> bool:
    """Whether the closed cube of voxel ``v`` meets the segment from 0 to ``d`` (exact rationals)."""
    lo, hi = Fraction(0), Fraction(1)
    for a in range(3):
        if d[a] == 0:
            if v[a] != 0:
                return False
            continue
        t0, t1 = Fraction(2 * v[a] - 1, 2 * d[a]), Fraction(2 * v[a] + 1, 2 * d[a])
        lo, hi = max(lo, min(t0, t1)), min(hi, max(t0, t1))
    return lo <= hi


@settings(max_examples=60, deadline=None)
@given(st.tuples(*[st.integers(-4, 4)] * 3))
def test_ray_voxels_are_the_supercover(d):
    got = {tuple(v) for v in ray_voxels(d).tolist()}
    box = [range(min(0, c), max(0, c) + 1) for c in d]
    want = {(x, y, z) for x in box[0] for y in box[1] for z in box[2]
            if _touches(d, (x, y, z)) and (x, y, z) not in ((0, 0, 0), tuple(d))}
    assert got == want
    assert {tuple(-np.array(v) + np.array(d)) for v in got} == got  # the ray back passes the same voxels


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 2**31), st.floats(0.0, 0.4), st.sampled_from([1.0, 2.0, 2.5, 4.0]))
def test_sensing_models(seed, density, radius):
    b = _world(seed, (5, 6, 7), density)
    zs, ys, xs = b.shape
    rng = np.random.default_rng(seed)
    free = np.argwhere(~b)  # (z, y, x)
    a, c = free[rng.integers(len(free))][::-1], free[rng.integers(len(free))][::-1]
    disc = set(sense3(SensorModel(radius, "disc"), a, b).tolist())
    z, y, x = np.ogrid[:zs, :ys, :xs]
    ball = (x - a[0]) ** 2 + (y - a[1]) ** 2 + (z - a[2]) ** 2 <= radius**2 + 1e-9
    assert disc == set(np.flatnonzero(ball).tolist())
    los = sense3(SensorModel(radius, "los"), a, b)
    assert set(los.tolist()) <= disc and len(set(los.tolist())) == len(los)
    for v in los.tolist():  # nothing blocked between
        vz, rest = divmod(v, xs * ys)
        vy, vx = divmod(rest, xs)
        d = np.array([vx, vy, vz]) - a
        for o in ray_voxels(d):
            q = a + o
            assert not b[q[2], q[1], q[0]]
    # symmetric: a sees c exactly when c sees a
    fa = (a[2] * ys + a[1]) * xs + a[0]
    fc = (c[2] * ys + c[1]) * xs + c[0]
    assert (fc in set(los.tolist())) == (fa in set(sense3(SensorModel(radius, "los"), c, b).tolist()))


def test_sensor_table_sizes():
    assert len(sensor_table3(1.0, "disc").offsets) == 7
    assert len(sensor_table3(np.sqrt(3), "los").offsets) == 27
    assert len(sensor_table3(4.0, "los").offsets) == 257


def test_remove_loops_in_a_volume():
    w = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [1, 0, 0], [2, 0, 0], [2, 0, 1], [2, 1, 1], [2, 0, 1], [2, 0, 2]])
    assert remove_loops(w, (3, 2, 3)).tolist() == [[0, 0, 0], [1, 0, 0], [2, 0, 0], [2, 0, 1], [2, 0, 2]]


@settings(max_examples=60, deadline=None)
@given(st.lists(st.sampled_from(MOVES3.tolist()), max_size=40))
def test_remove_loops_keeps_first_visits(steps):
    """Each voxel appears at most once, the ends stay, and every step of what is left was a step of the walk."""
    walk = np.cumsum(np.array([[40, 40, 40]] + steps, dtype=np.int64).reshape(-1, 3), axis=0)
    out = remove_loops(walk, (81, 81, 81))
    assert len({tuple(v) for v in out.tolist()}) == len(out)
    assert tuple(out[0]) == tuple(walk[0]) and tuple(out[-1]) == tuple(walk[-1])
    pairs = {(tuple(a), tuple(b)) for a, b in zip(walk[:-1].tolist(), walk[1:].tolist())}
    assert all((tuple(a), tuple(b)) in pairs for a, b in zip(out[:-1].tolist(), out[1:].tolist()))


def test_replans_behind_a_wall_it_cannot_see_through():
    """A wall between start and goal with one hole at its far edge: the robot walks at it,
    sees it, replans, and goes round; the map it believed at first (all free) was wrong."""
    b = np.zeros((1, 9, 9), bool)
    b[0, 4, :8] = True  # a wall across y = 4, open at x = 8
    problem = problem_from_blocked(b, (0, 0, 0), (0, 8, 0), goal_tolerance=0.0)
    from dataclasses import replace

    res = plan_dstar_lite3(replace(problem, sensor=SensorModel(2.0, "los")), OPTIONS())
    assert res.success and res.summary["repairs"] >= 1
    assert res.path_length >= problem.start_distance - 1e-9
    assert not b[res.trail[:, 2], res.trail[:, 1], res.trail[:, 0]].any()


def test_cli_run_with_sensing(tmp_path, capsys):
    out = tmp_path / "run"
    assert main(["run", str(CUP), "--planner", "dstar-lite", "--start", "13,13,13", "--goal", "29,30,30",
                 "--sensing", "4", "--sensor-model", "disc", "--out", str(out), "--no-figures"]) == 0
    doc = json.loads((out / "result.json").read_text())
    assert doc["success"] and doc["dims"] == 3 and doc["planner"] == "dstar-lite"
    assert doc["sensing"] == 4.0 and doc["sensor_model"] == "disc" and doc["repairs"] >= 1
    from swarmpath.search.geodesic import voxel_distance
    from swarmpath.world.sources import load_source

    optimal = float(voxel_distance(load_source(CUP).blocked, (29, 30, 30))[13, 13, 13])
    assert doc["path_length"] >= optimal - 2 * doc["goal_tolerance"]
    assert len(doc["path"][0]) == 3 and (out / "trajectory.npz").exists()
    assert main(["run", str(CUP), "--planner", "dstar-lite", "--start", "13,13,13", "--goal", "29,30,30",
                 "--no-figures"]) == 0  # full knowledge


@pytest.mark.parametrize("flags, says", [
    (["--planner", "astar", "--sensing", "4"], "does not sense in voxel worlds"),
    (["--planner", "dstar-lite", "--sensing", "40"], "at most 16"),
    (["--planner", "dstar-lite", "--sensing", "0.5"], "--sensing"),
    (["--planner", "astar", "--movers", "2"], "give --sensing R"),
])
def test_cli_bad_sensing_exit_2(flags, says, capsys):
    code = main(["run", str(CUP), "--start", "13,13,13", "--goal", "29,30,30", "--no-figures", *flags])
    err = capsys.readouterr().err
    assert code == 2 and says in err and "Traceback" not in err


def test_stop_is_checked_every_step():
    b = np.zeros((1, 9, 9), bool)
    b[0, 4, :8] = True
    from dataclasses import replace

    problem = replace(problem_from_blocked(b, (0, 0, 0), (0, 8, 0), goal_tolerance=0.0), sensor=SensorModel(2.0, "los"))
    steps = plan_dstar_lite3(problem, OPTIONS()).steps
    stop = _StopAfter(5)
    with pytest.raises(Stopped):
        plan_dstar_lite3(problem, OPTIONS(), stop=stop)
    assert stop.checks == 5 < steps
