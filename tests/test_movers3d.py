"""Moving obstacles in voxel worlds: the one mover step in a volume, D* Lite and the sensing swarm
among them, 3D arena files with spheres and boxes on tracks.

Every step is checked independently of the planners' own code: the robots' motion rules
(:func:`check_transition`), the rules between robots and movers on the movers' footprints
(:func:`check_transition_with_movers`: rigid moves of one voxel on free voxels without an edge
cut, no shared voxel, no swap, no crossing), and that every voxel of a robot's move box was
sensed at that step and free of walls and movers (recomputed with :func:`sense3`).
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
from swarmpath.errors import InputError
from swarmpath.planners.solve import solve
from swarmpath.planners.dstar_lite import DStarLiteOptions, plan_dstar_lite3
from swarmpath.problem import problem_from_blocked
from swarmpath.search.oracle import voxel_distance_oracle
from swarmpath.sensing.sensors import SensorModel, sense3
from swarmpath.swarm.local_voxels import run_voxel_team
from swarmpath.swarm.motion import check_transition, check_transition_with_movers
from swarmpath.swarm.state import formation3
from swarmpath.world.arena import ArenaBuilder
from swarmpath.world.arena_file import arena_to_dict, load_arena, parse_arena_text
from swarmpath.world.movers import DiscMover, Movers, RandomWalker, RectMover, random_walkers, track_of

from voxel_support import random_world

EXAMPLES = Path(__file__).resolve().parent.parent / "examples" / "voxels"
CUP = EXAMPLES / "cup32.3dmap"


def _footprints(track: np.ndarray, offsets: list[np.ndarray], t: int) -> list[np.ndarray]:
    return [track[t, i] + off for i, off in enumerate(offsets)]


def _check_walk(b, sensor, robots: np.ndarray, track: np.ndarray, offsets: list[np.ndarray]) -> None:
    """Every step of ``robots`` ``(T + 1, n, 3)`` among the movers ``track`` ``(T + 1, K, 3)`` (anchors)."""
    zs, ys, xs = b.shape
    for t in range(len(robots) - 1):
        before, after = robots[t], robots[t + 1]
        fb, fa = _footprints(track, offsets, t), _footprints(track, offsets, t + 1)
        assert check_transition(b, before, after) == [], t
        assert check_transition_with_movers(b, before, after, fb, fa) == [], t
        seen_by = b.copy()
        for c in fb:
            seen_by[c[:, 2], c[:, 1], c[:, 0]] = True
        sensed = set().union(*(sense3(sensor, c, seen_by).tolist() for c in before))
        for p, q in zip(before.tolist(), after.tolist()):
            d = [q[k] - p[k] for k in range(3)]
            for ez in {0, d[2]}:
                for ey in {0, d[1]}:
                    for ex in {0, d[0]}:
                        if (ex, ey, ez) == (0, 0, 0):
                            continue
                        x, y, z = p[0] + ex, p[1] + ey, p[2] + ez
                        assert (z * ys + y) * xs + x in sensed, (t, p, q)  # sensed at this step
                        assert not seen_by[z, y, x], (t, p, q)  # no wall, no mover


# --- the mover step in a volume -------------------------------------------------------------------


def _robot_step(rng, b, cover, robots):
    """Random moves of one voxel for ``robots``, each into a free voxel no mover covers and no
    earlier robot took, its box free of walls (the robots' side of the rules)."""
    zs, ys, xs = b.shape
    taken, out = set(), robots.copy()
    for i, p in enumerate(robots.tolist()):
        for m in rng.permutation(len(MOVES3)).tolist():
            q = [p[k] + int(MOVES3[m, k]) for k in range(3)]
            box = [(p[0] + ex, p[1] + ey, p[2] + ez) for ez in {0, q[2] - p[2]} for ey in {0, q[1] - p[1]}
                   for ex in {0, q[0] - p[0]}]
            if tuple(q) in taken or not all(0 <= x < xs and 0 <= y < ys and 0 <= z < zs and not b[z, y, x]
                                            for x, y, z in box) or cover[q[2], q[1], q[0]]:
                continue
            out[i] = q
            taken.add(tuple(q))
            break
    return out


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 2**31), st.floats(0.0, 0.25), st.integers(0, 4), st.integers(1, 3))
def test_movers_in_a_volume_move_by_the_rules_around_any_robots(seed, density, walkers, robots):
    b = random_world(seed, (6, 7, 8), density)
    b[:, :, :3] = False  # a free slab for the sphere and the box to run along
    specs = (DiscMover(1, ((1, 1, 1), (1, 5, 4)), speed=0.7, mode="bounce"),
             RectMover(2, 2, ((0, 0, 0), (0, 4, 4)), depth=2, mode="loop"),
             *random_walkers(walkers, b, [(7, 6, 5)], seed, margin=0))
    m = Movers(specs, b, seed)
    rng = np.random.default_rng(seed)
    free = np.argwhere(~b & ~m.mask)[:, ::-1]
    assume(len(free) >= robots)
    pos = free[rng.choice(len(free), robots, replace=False)]
    for _ in range(25):
        new = _robot_step(rng, b, m.mask, pos)
        before = m.footprints()
        m.step(pos, new)
        assert check_transition_with_movers(b, pos, new, before, m.footprints()) == []
        pos = new
    assert m.cells.shape == (len(specs), 3)


def test_a_volume_track_is_checked_naming_the_mover():
    b = np.zeros((4, 6, 6), bool)
    b[2, 3, 3] = True
    with pytest.raises(InputError) as e:
        Movers([DiscMover(0, ((0, 0, 0), (5, 5, 3)))], b)
    assert e.value.field == "movers[0]" and "(3, 3, 2)" in e.value.message
    b[2, 3, 3], b[1, 0, 1] = False, True  # the diagonal (0,0,0) -> (1,1,1) cuts an edge past (1,0,1)
    with pytest.raises(InputError, match="cuts a blocked corner") as e:
        Movers([RandomWalker((5, 5, 3)), DiscMover(0, ((0, 0, 0), (1, 1, 1)))], b)
    assert e.value.field == "movers[1]"
    with pytest.raises(InputError, match="outside the 6 x 6 x 4 volume"):
        Movers([RectMover(2, 2, ((4, 0, 0), (5, 0, 0)), depth=1)], np.zeros((4, 6, 6), bool))
    with pytest.raises(InputError, match="2 dimensions"):
        Movers([RandomWalker((1, 1, 1))], np.zeros((4, 4), bool))


def test_volume_tracks_spread_every_axis_evenly():
    t = track_of(DiscMover(0, ((0, 0, 0), (4, 2, 1)), mode="bounce"))
    assert t.tolist() == [[0, 0, 0], [1, 0, 0], [2, 1, 0], [3, 1, 0], [4, 2, 1]]
    assert len(RectMover(2, 3, ((0, 0, 0),), depth=4).offsets()) == 24
    assert len(DiscMover(1, ((2, 2, 2),)).offsets()) == 7  # the voxel and its 6 face neighbours


# --- D* Lite among movers ------------------------------------------------------------------------


def _problem(b, sensor, **world):
    zs, ys, xs = b.shape
    p = problem_from_blocked(b, (0, 0, 0), (xs - 1, ys - 1, zs - 1), check_reachable=False)
    return replace(p, sensor=sensor, **world)


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 2**31), st.floats(0.0, 0.3), st.sampled_from(["los", "disc"]),
       st.sampled_from([1.0, 1.5, 2.0, 3.0]), st.integers(1, 5))
def test_dstar_lite_among_walkers_every_step_legal_and_sensed(seed, density, model, radius, walkers):
    b = random_world(seed, (5, 6, 6), density)
    assume(int(np.isfinite(voxel_distance_oracle(b, (0, 0, 0))).sum()) >= walkers + 30)
    sensor = SensorModel(radius, model)
    problem = _problem(b, sensor, walkers=walkers, mover_seed=seed % 1000)
    r = plan_dstar_lite3(problem, DStarLiteOptions(max_steps=300))
    track = r.agents.movers
    assert track.shape == (r.steps + 1, walkers, 3)
    _check_walk(b, sensor, r.frames.astype(np.int64), track, [np.zeros((1, 3), np.int64)] * walkers)
    zs, ys, xs = b.shape
    reachable = np.isfinite(voxel_distance_oracle(b, (0, 0, 0))[zs - 1, ys - 1, xs - 1])
    assert (r.reason == "unreachable") == (not reachable)  # walkers never prove the goal cut off
    again = plan_dstar_lite3(problem, DStarLiteOptions(max_steps=300))
    assert np.array_equal(again.trail, r.trail) and np.array_equal(again.agents.movers, track)


def _track_movers():
    b = np.zeros((8, 12, 12), bool)
    b[:, 6, :8] = True  # a wall with a way round it at x >= 8
    specs = (DiscMover(1, ((9, 3, 4), (9, 9, 4)), speed=0.5, mode="bounce"),
             RectMover(2, 2, ((8, 10, 0), (8, 10, 6)), depth=2),
             RectMover(3, 1, ((9, 6, 3),), depth=1))  # standing in the way round
    return b, specs


@pytest.mark.parametrize("planner", ["dstar-lite", "pso"])
def test_planners_meet_spheres_and_boxes_on_tracks(planner):
    b, specs = _track_movers()
    sensor = SensorModel(3.0, "los")
    problem = replace(problem_from_blocked(b, (1, 1, 1), (2, 10, 5)), sensor=sensor, movers=specs, walkers=3,
                      mover_seed=5)
    r = solve(problem, planner, {"robots": 6} if planner == "pso" else None)
    assert r.success, r.reason
    offsets = [s.offsets() for s in specs] + [np.zeros((1, 3), np.int64)] * 3
    track = r.agents.movers
    assert track.shape == (r.steps + 1, 6, 3)
    assert len({tuple(c) for c in track[:, 0].tolist()}) > 1  # the sphere moved
    _check_walk(b, sensor, r.frames.astype(np.int64), track, offsets)


def test_pso_team_run_among_track_movers_keeps_their_anchors():
    b, specs = _track_movers()
    problem = replace(problem_from_blocked(b, (1, 1, 1), (2, 10, 5)), sensor=SensorModel(2.0, "disc"),
                      movers=specs, mover_seed=9)
    run = run_voxel_team(problem, formation3(b, (1, 1, 1), 4), step_limit=300)
    assert run.sim.reason == "goal" and run.movers.shape == (run.sim.steps + 1, 3, 3)
    _check_walk(b, problem.sensor, run.sim.frames.astype(np.int64), run.movers, [s.offsets() for s in specs])


def test_a_mover_on_the_start_voxel_is_refused():
    b = np.zeros((4, 5, 5), bool)
    problem = replace(problem_from_blocked(b, (1, 1, 1), (4, 4, 3)), sensor=SensorModel(2.0, "los"),
                      movers=(RectMover(2, 2, ((0, 0, 0),), depth=2),))
    with pytest.raises(InputError, match="start voxel") as e:
        plan_dstar_lite3(problem, DStarLiteOptions())
    assert e.value.field == "movers[0]"


def test_cli_dstar_lite_among_walkers_writes_its_run(tmp_path):
    out = tmp_path / "run"
    assert main(["run", str(CUP), "--planner", "dstar-lite", "--sensing", "4", "--movers", "3", "--start",
                 "13,13,13", "--goal", "29,30,30", "--out", str(out), "--no-figures"]) == 0
    doc = json.loads((out / "result.json").read_text())
    assert doc["success"] and doc["movers"] == 3 and doc["dims"] == 3
    with np.load(out / "trajectory.npz") as z:
        assert z["movers"].shape == (z["positions"].shape[0], 3, 3)
        assert z["positions"].shape[1:] == (1, 3)


# --- 3D arena files ------------------------------------------------------------------------------


def test_the_example_arena_with_movers_loads_round_trips_and_runs(tmp_path):
    arena = load_arena(EXAMPLES / "dome_movers.toml")
    assert [m.to_dict()["type"] for m in arena.movers] == ["sphere", "box"]
    assert parse_arena_text(json.dumps(arena_to_dict(arena)), "json") == arena
    assert [type(s).__name__ for s in arena.mover_specs()] == ["DiscMover", "RectMover"]
    out = tmp_path / "run"
    assert main(["run", str(EXAMPLES / "dome_movers.toml"), "--planner", "dstar-lite", "--sensing", "4", "--out",
                 str(out), "--no-figures"]) == 0
    with np.load(out / "trajectory.npz") as z:
        assert z["movers"].shape[1:] == (2, 3)


def test_builder_makes_3d_movers():
    a = (ArenaBuilder(10, 10, 6).start_box(0, 0, 0, 2, 2, 2).goal_sphere(8, 8, 4, 1)
         .moving_disc(1, [(5, 2, 3), (5, 8, 3)]).moving_rectangle(1, 1, [(2, 5, 1)], depth=2).build())
    assert [s.dims for s in a.mover_specs()] == [3, 3] and a.mover_specs()[1].depth == 2


BASE = """width = 20
height = 20
depth = 10
[start]
type = "box"
x = 0
y = 0
z = 0
width = 3
height = 3
depth = 3
[goal]
type = "sphere"
cx = 17
cy = 17
cz = 7
radius = 2
[[obstacles]]
type = "box"
x = 8
y = 0
z = 0
width = 2
height = 20
depth = 4
"""


@pytest.mark.parametrize("mover, field, says", [
    ('type = "disc"\nradius = 1\nwaypoints = [[5, 5, 5]]', "movers[0]", "unknown type 'disc'; allowed: sphere, box"),
    ('type = "sphere"\nradius = 1\nwaypoints = [[5, 5]]', "movers[0].waypoints[0]", "at least 3"),
    ('type = "sphere"\nradius = -1\nwaypoints = [[5, 5, 5]]', "movers[0].radius", "greater than or equal"),
    ('type = "box"\nwidth = 1\nheight = 1\nwaypoints = [[5, 5, 5]]', "movers[0].depth", "missing"),
    ('type = "box"\nwidth = 1\nheight = 1\ndepth = 1\nlength = 2\nwaypoints = [[5, 5, 5]]', "movers[0].length",
     "allowed: type, width, height, depth, waypoints, speed, mode"),
    ('type = "sphere"\nradius = 1\nwaypoints = [[5, 5, 5], [5, 5, 30]]', "movers[0].waypoints[1]", "outside"),
    ('type = "sphere"\nradius = 1\nwaypoints = [[5, 10, 2], [15, 10, 2]]', "movers[0]", "blocked"),
    ('type = "sphere"\nradius = 1\nwaypoints = [[5, 10, 6]]\nspeed = 2', "movers[0].speed", "(0, 1]"),
])
def test_bad_3d_arena_movers_name_the_file_and_the_field(tmp_path, capsys, mover, field, says):
    path = tmp_path / "bad.toml"
    path.write_text(BASE + "[[movers]]\n" + mover + "\n")
    with pytest.raises(InputError) as e:
        load_arena(path)
    assert e.value.field == field and says in e.value.message and e.value.source == str(path)
    assert main(["run", str(path), "--planner", "dstar-lite", "--sensing", "3", "--no-figures"]) == 2
    err = capsys.readouterr().err
    assert str(path) in err and field in err and len(err.strip().splitlines()) == 1 and "Traceback" not in err


def test_a_3d_arena_with_movers_needs_sensing(tmp_path, capsys):
    assert main(["run", str(EXAMPLES / "dome_movers.toml"), "--planner", "pso", "--no-figures",
                 "--out", str(tmp_path / "run")]) == 2
    err = capsys.readouterr().err
    assert "give --sensing R" in err and "dome_movers.toml" in err and len(err.strip().splitlines()) == 1


def test_without_a_sensor_dstar_lite_knows_the_changing_map_and_pso_refuses_movers():
    b, specs = _track_movers()
    problem = replace(problem_from_blocked(b, (1, 1, 1), (2, 10, 5)), movers=specs, walkers=4, mover_seed=2)
    r = solve(problem, "dstar-lite")
    assert r.success and r.summary["sensing"] is None and r.agents.movers.shape == (r.steps + 1, 7, 3)
    assert r.summary["movers"] == len(specs) + 4 == 7  # the arena's movers and the random walkers
    offsets = [s.offsets() for s in specs] + [np.zeros((1, 3), np.int64)] * 4
    for t in range(r.steps):
        fb, fa = _footprints(r.agents.movers, offsets, t), _footprints(r.agents.movers, offsets, t + 1)
        assert check_transition_with_movers(b, r.frames[t], r.frames[t + 1], fb, fa) == [], t
    with pytest.raises(InputError, match="give --sensing R") as e:
        solve(problem, "pso")
    assert e.value.field == "movers"
