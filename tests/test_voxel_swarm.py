"""The swarm in 3D: fast engine == reference, the motion rules on the fast engine, fields, seeds, the run contract."""

from __future__ import annotations

import json

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from swarmpath.cli import main
from swarmpath.errors import InputError
from swarmpath.fields.params import FieldParams
from swarmpath.fields import build_guided_field as build_voxel_field, ring_field as ring_field3
from swarmpath.kernels import table_swarm as kts
from swarmpath.swarm.params import SwarmParams
from swarmpath.cells import move_index as move_index3
from swarmpath.swarm.motion import check_transition as check_transition3
from swarmpath.swarm.simulate import simulate as simulate3
from swarmpath.swarm.state import formation3
from swarmpath.swarm.state import init_swarm as init_swarm3
from swarmpath.swarm.table import TableWorld, draws, table_step


def World3D(power, blocked, goal_cell, distance=None):
    """The swarm's view of a volume."""
    return TableWorld.of_volume(power, blocked, goal_cell, distance)


def draws3(rng, n):
    return draws(rng, n, 3)


def step3(state, world, params, u, r, legal=None):
    return table_step(state, world, params, u, r)
from swarmpath.problem import problem_from_blocked
from swarmpath.world.maps.voxel import write_3dmap
from swarmpath.kernels.grids import legal_move_bits as legal_move_bits3


def _problem(seed, shape=(8, 9, 10), density=0.15, tolerance=0.0):
    rng = np.random.default_rng(seed)
    b = rng.random(shape) < density
    zs, ys, xs = shape
    b[0, 0, 0] = b[zs - 1, ys - 1, xs - 1] = False
    b[:2, :2, :2] = False
    try:
        return problem_from_blocked(b, (0, 0, 0), (xs - 1, ys - 1, zs - 1), goal_tolerance=tolerance)
    except InputError:
        return None


def _world(problem, field):
    power, guide = build_voxel_field(problem.grid, field, FieldParams(), problem.goal_distance)
    return World3D(power, problem.grid.blocked, problem.goal_cell, None if guide is None else guide.distance)


def test_check_transition3_golden():
    free = np.zeros((2, 2, 2), bool)
    assert check_transition3(free, [[0, 0, 0]], [[1, 1, 1]]) == []
    # two space diagonals of one cube meet at its centre
    bad = check_transition3(free, [[0, 0, 0], [1, 0, 0]], [[1, 1, 1], [0, 1, 1]])
    assert len(bad) == 1 and "crossed" in bad[0]
    # two face diagonals of one square
    assert "crossed" in check_transition3(free, [[0, 0, 0], [1, 0, 0]], [[1, 1, 0], [0, 1, 0]])[0]
    assert "swapped" in check_transition3(free, [[0, 0, 0], [1, 0, 0]], [[1, 0, 0], [0, 0, 0]])[0]
    # following: one enters the voxel the other leaves
    assert check_transition3(free, [[0, 0, 0], [1, 0, 0]], [[1, 0, 0], [1, 1, 0]]) == []
    # a face diagonal and a space diagonal of one cube do not meet
    assert check_transition3(free, [[0, 0, 0], [1, 0, 0]], [[1, 1, 0], [0, 1, 1]]) == []
    blocked = free.copy()
    blocked[0, 0, 1] = True
    assert "cut past" in check_transition3(blocked, [[0, 0, 0]], [[1, 1, 0]])[0]
    assert "share" in check_transition3(free, [[0, 0, 0], [1, 1, 1]], [[1, 0, 0], [1, 0, 0]])[0]


def test_midpoints_are_meeting():
    """Two distinct unit moves meet (other than following) exactly when their doubled midpoints agree."""
    from swarmpath.cells import MOVES3
    from swarmpath.swarm.motion import meet3 as _meet

    cube = [(x, y, z) for x in range(3) for y in range(3) for z in range(3)]
    rng = np.random.default_rng(0)
    for _ in range(3000):
        p, a = (np.array(cube[i]) for i in rng.integers(len(cube), size=2))
        q, b = p + MOVES3[rng.integers(1, 27)], a + MOVES3[rng.integers(1, 27)]
        if (p == a).all() or (q == b).all():
            continue
        assert (_meet(p, q, a, b) is not None) == bool((p + q == a + b).all())


@pytest.mark.parametrize("field", ["geodesic", "ring"])
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_fast_equals_reference(field, seed):
    problem = _problem(seed)
    if problem is None:
        pytest.skip("unreachable draw")
    world = _world(problem, field)
    params = SwarmParams(robots=12)
    sims = []
    for engine in ("reference", "fast"):
        rng = np.random.default_rng(seed)
        state = init_swarm3(formation3(problem.grid.blocked, problem.start_cell, 12), world, params, rng)
        sims.append(simulate3(world, state, params, rng, step_limit=60, at_goal=problem.at_goal, engine=engine))
    a, b = sims
    assert a.reason == b.reason and a.steps == b.steps
    assert np.array_equal(a.frames, b.frames) and np.array_equal(a.trail, b.trail)
    assert np.array_equal(a.final.velocities, b.final.velocities)
    assert np.array_equal(a.visited, b.visited)


@settings(max_examples=25, deadline=None)
@given(st.integers(0, 2**31), st.floats(0.0, 0.3), st.integers(8, 60), st.sampled_from(["geodesic", "ring"]))
def test_fast_equals_reference_in_a_crowd(seed, density, robots, field):
    """Crowded small volumes (many moves meet or are held): the compiled step's local meeting test
    (the voxels of a move's box) decides as the reference's comparison with every move made."""
    problem = _problem(seed % 1000, shape=(5, 6, 7), density=density)
    if problem is None:
        return
    world = _world(problem, field)
    params = SwarmParams(robots=robots, v_max=3.0)
    try:
        cells = formation3(problem.grid.blocked, problem.start_cell, robots)
    except InputError:
        return
    sims = []
    for engine in ("reference", "fast"):
        rng = np.random.default_rng(seed)
        state = init_swarm3(cells, world, params, rng)
        sims.append(simulate3(world, state, params, rng, step_limit=20, at_goal=lambda c: False, engine=engine))
    a, b = sims
    assert np.array_equal(a.frames, b.frames) and np.array_equal(a.final.velocities, b.final.velocities)


@given(st.integers(0, 2**31), st.floats(0.0, 0.35), st.integers(2, 40), st.sampled_from(["geodesic", "ring"]))
def test_motion_rules_on_fast_engine(seed, density, robots, field):
    problem = _problem(seed % 1000, shape=(6, 7, 8), density=density)
    if problem is None:
        return
    world = _world(problem, field)
    params = SwarmParams(robots=robots, v_max=3.0)
    rng = np.random.default_rng(seed)
    try:
        cells = formation3(problem.grid.blocked, problem.start_cell, robots)
    except InputError:
        return
    state = init_swarm3(cells, world, params, rng)
    sim = simulate3(world, state, params, rng, step_limit=25, at_goal=lambda c: False, engine="fast")
    f = sim.frames
    for k in range(len(f) - 1):
        assert check_transition3(problem.grid.blocked, f[k], f[k + 1]) == []


def test_step3_one_move_legal_bits():
    problem = _problem(4)
    world = _world(problem, "geodesic")
    params = SwarmParams(robots=8)
    rng = np.random.default_rng(0)
    state = init_swarm3(formation3(problem.grid.blocked, problem.start_cell, 8), world, params, rng)
    legal = legal_move_bits3(problem.grid.blocked)
    u, r = draws3(rng, 8)
    nxt = step3(state, world, params, u, r, legal)
    for p, q in zip(state.positions, nxt.positions):
        m = move_index3(q - p)
        assert legal[p[2], p[1], p[0]] >> m & 1


def test_geodesic_leader_takes_a_shortest_path():
    problem = _problem(7, shape=(10, 10, 10), density=0.2)
    world = _world(problem, "geodesic")
    params = SwarmParams(robots=1)
    rng = np.random.default_rng(0)
    state = init_swarm3(formation3(problem.grid.blocked, problem.start_cell, 1), world, params, rng)
    sim = simulate3(world, state, params, rng, step_limit=200, at_goal=problem.at_goal, engine="fast")
    assert sim.reason == "goal"
    from swarmpath.cells import octile_length as voxel_path_length

    assert voxel_path_length(sim.trail) == pytest.approx(problem.start_distance, abs=1e-9)


@settings(max_examples=30, deadline=None)
@given(st.integers(0, 2**31), st.floats(0.0, 0.3), st.integers(2, 40))
def test_geodesic_swarm_keeps_one_leader_on_a_shortest_climb(seed, density, robots):
    """With the guide and the formation behind the start, the robot on the start leads every step
    (no follower reaches its power, not even a tie) and each of its moves drops the distance by
    the move's length: the trail is a shortest path, whatever the crowd does."""
    problem = _problem(seed % 1000, shape=(7, 8, 9), density=density)
    if problem is None:
        return
    world = _world(problem, "geodesic")
    params = SwarmParams(robots=robots, v_max=3.0)
    try:
        cells = formation3(problem.grid.blocked, problem.start_cell, robots, world.power)
    except InputError:
        return
    p = world.power[cells[:, 2], cells[:, 1], cells[:, 0]]
    if (p[1:] >= p[0]).any():
        return  # too few voxels behind the start: the formation's fallback, a follower leads
    rng = np.random.default_rng(seed)
    sim = simulate3(world, init_swarm3(cells, world, params, rng), params, rng, step_limit=80,
                    at_goal=problem.at_goal)
    assert sim.reason == "goal" and (sim.leader == 0).all()
    d = problem.goal_distance
    t = sim.trail
    drop = d[t[:-1, 2], t[:-1, 1], t[:-1, 0]] - d[t[1:, 2], t[1:, 1], t[1:, 0]]
    step = np.sqrt(((t[1:] - t[:-1]) ** 2).sum(axis=1))
    assert np.allclose(drop, step, atol=1e-9)



def test_no_follower_ties_the_leader():
    """The row of the voxel benchmark where a follower's space diagonal reached the leader's power
    (a tie, the lead to the robot nearer the goal) and the path came out 2 sqrt 2 where sqrt 3 + 1
    was shortest: followers now stay below the leader's power, and the path is a shortest one."""
    from swarmpath.bench.execute import row_seed
    from swarmpath.planners.pso import PSOOptions
    from swarmpath.planners.pso import plan_voxels
    from swarmpath.cells import octile_length as voxel_path_length
    from swarmpath.world.generate import VOXEL_FAMILIES, generate_voxels

    b, s, g = generate_voxels("cup", 64, np.random.default_rng([3, 64, VOXEL_FAMILIES.index("cup")]))
    problem = problem_from_blocked(b, s, g, goal_tolerance=0)
    res = plan_voxels(problem, PSOOptions(), np.random.default_rng(row_seed(0, "cup-64-3.3dmap", 0)))
    assert res.reason == "goal" and (res.leader == 0).all()
    assert voxel_path_length(res.path) == pytest.approx(problem.start_distance, abs=1e-9)


def test_geodesic_has_no_local_minima():
    problem = _problem(3, shape=(7, 7, 7), density=0.3)
    world = _world(problem, "geodesic")
    legal = legal_move_bits3(problem.grid.blocked)
    from swarmpath.cells import MOVES3

    d = problem.goal_distance
    for z, y, x in np.argwhere(np.isfinite(d) & (d > 0)):
        better = [m for m in range(1, 27) if legal[z, y, x] >> m & 1
                  and world.power[z + MOVES3[m, 2], y + MOVES3[m, 1], x + MOVES3[m, 0]] > world.power[z, y, x]]
        assert better


def test_ring_spheres():
    problem = _problem(0, density=0.0)
    p = ring_field3(problem.grid, FieldParams(source_power=100))
    gx, gy, gz = problem.goal_cell
    assert p[gz - 2, gy, gx] == pytest.approx(25.0) and p[gz, gy - 3, gx - 4] == pytest.approx(100 / 25)


def test_same_seed_same_run(tmp_path):
    rng = np.random.default_rng(11)
    b = rng.random((10, 11, 12)) < 0.15
    b[0, 0, 0] = b[9, 10, 11] = False
    write_3dmap(tmp_path / "w.3dmap", b)
    for k in range(2):
        assert main(["run", str(tmp_path / "w.3dmap"), "--start", "0,0,0", "--goal", "11,10,9", "--seed", "3",
                     "--no-figures", "--robots", "10", "-q", "--out", str(tmp_path / f"o{k}")]) == 0
    docs = [json.loads((tmp_path / f"o{k}" / "result.json").read_text()) for k in range(2)]
    for d in docs:
        d.pop("wall_time_s")
    assert docs[0] == docs[1]
    t = [np.load(tmp_path / f"o{k}" / "trajectory.npz") for k in range(2)]
    for key in t[0].files:
        assert np.array_equal(t[0][key], t[1][key])
    t0 = t[0]
    assert t0["positions"].shape[1:] == (10, 3) and t0["blocked"].shape == (10, 11, 12)
    assert t0["path"].shape[1] == 3 and docs[0]["path"][0] == [0, 0, 0] and docs[0]["grid"]["depth"] == 10


def test_cli_errors(tmp_path, capsys, flat_planner):
    write_3dmap(tmp_path / "w.3dmap", np.zeros((3, 3, 3), bool))
    cases = [(["--start", "0,0", "--goal", "2,2,2"], "X,Y,Z"), (["--goal", "2,2,2"], "--start"),
             (["--start", "0,0,0", "--goal", "2,2,3"], "outside"),
             (["--start", "0,0,0", "--goal", "2,2,2", "--planner", "flat-2d"], "no 3D form"),
             (["--start", "0,0,0", "--goal", "2,2,2", "--field", "nope"], "field")]
    for args, says in cases:
        assert main(["run", str(tmp_path / "w.3dmap"), "-q", "--out", str(tmp_path / "o"), *args]) == 2
        err = capsys.readouterr().err.strip()
        assert says in err and "\n" not in err and "Traceback" not in err


def test_kernel_world_types():
    problem = _problem(1)
    world = _world(problem, "geodesic")
    kw = kts.make_world(world.power, world.blocked, world.goal_cell, world.distance, cap=True)
    assert kw.dist.flags.writeable and kw.power.flags.writeable and kw.guided and kw.cap
    assert kw.legal.dtype == np.uint32 and kw.box.shape == (27, 7) and (kw.legal == kts.UNKNOWN).all()


@given(st.integers(0, 2**31))
def test_count_violations_matches_checker(seed):
    """Random (mostly illegal) transitions from robots on distinct voxels (as every frame a run
    starts from): the vectorised count is zero exactly when the checker finds nothing."""
    from swarmpath.swarm.motion import _count_violations3 as count_violations3

    rng = np.random.default_rng(seed)
    blocked = rng.random((3, 3, 3)) < 0.2
    n = int(rng.integers(1, 5))
    flat = rng.choice(27, size=n, replace=False)
    before = np.stack([flat % 3, flat // 3 % 3, flat // 9], axis=1)
    after = before + rng.integers(-1, 2, size=(n, 3))
    frames = np.stack([before, after])
    assert (count_violations3(blocked, frames) == 0) == (check_transition3(blocked, before, after) == [])


def test_vicinity_shells_and_matrix():
    from swarmpath.world.grid import MatrixValues
    from swarmpath.world.grid import make_grid as make_voxel_grid

    b = np.zeros((7, 7, 7), bool)
    b[3, 3, 3] = True
    s = np.zeros_like(b)
    s[0, 0, 0] = True
    g = np.zeros_like(b)
    g[6, 6, 6] = True
    grid = make_voxel_grid(b, s, g, values=MatrixValues(vicinity_depth=2))
    assert grid.vicinity.sum() == 5**3 - 1 and grid.vicinity[1:6, 1:6, 1:6].sum() == 124
    v = grid.values
    assert grid.matrix[3, 3, 3] == v.obstacle and grid.matrix[1, 1, 1] == v.vicinity
    assert grid.matrix[0, 0, 0] == v.start and grid.matrix[6, 6, 6] == v.goal and grid.matrix[0, 6, 0] == 0


def test_reachable_both_ways():
    b = np.zeros((3, 3, 3), bool)
    b[:, 1, :] = True
    with pytest.raises(InputError, match="cannot be reached"):
        problem_from_blocked(b, (0, 0, 0), (0, 2, 0))
    with pytest.raises(InputError, match="cannot be reached"):
        problem_from_blocked(b, (0, 0, 0), (0, 2, 0), step_limit=10)
    assert problem_from_blocked(b, (0, 0, 0), (2, 0, 2), step_limit=10).reachable


def test_depth_one_volume_obeys_the_2d_rules():
    """The 3D engine on a volume one voxel deep moves robots by the 2D motion rules."""
    from swarmpath.swarm.motion import check_transition

    rng = np.random.default_rng(5)
    b = rng.random((12, 14)) < 0.15
    b[:3, :3] = False
    b[11, 13] = False
    problem = problem_from_blocked(b[None], (0, 0, 0), (13, 11, 0), goal_tolerance=0)
    world = _world(problem, "geodesic")
    params = SwarmParams(robots=9)
    g = np.random.default_rng(0)
    state = init_swarm3(formation3(problem.grid.blocked, problem.start_cell, 9, world.power), world, params, g)
    sim = simulate3(world, state, params, g, step_limit=100, at_goal=problem.at_goal, engine="fast")
    assert sim.reason == "goal" and (sim.frames[..., 2] == 0).all()
    for k in range(len(sim.frames) - 1):
        assert check_transition(b, sim.frames[k, :, :2], sim.frames[k + 1, :, :2]) == []


def test_geodesic_kernel_equals_numpy():
    from swarmpath.fields import geodesic_field, geodesic_field_reference

    for seed in range(3):
        problem = _problem(seed, density=0.3)
        if problem is None:
            continue
        a = geodesic_field(problem.grid, distance=problem.goal_distance)
        b = geodesic_field_reference(problem.grid, distance=problem.goal_distance)
        assert np.array_equal(a, b)
        # the field that searches its own distances (its power's pages touched before the search)
        power, guide = build_voxel_field(problem.grid, "geodesic", FieldParams())
        assert np.array_equal(guide.distance, problem.goal_distance) and np.array_equal(power, b)
