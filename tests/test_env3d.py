"""The environments in a voxel world: 27 actions under the 3D motion rules, observations,
rewards, tasks, determinism and the Gymnasium and PettingZoo API checkers."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from swarmpath.cells import MOVES, MOVES3
from swarmpath.env import EnvOptions, SwarmCore, make_core, parallel_env
from swarmpath.env.core import resolve_moves_reference
from swarmpath.env.gym import SwarmGymEnv
from swarmpath.env.observations import observe_all, windows_reference
from swarmpath.env.rewards import step_rewards
from swarmpath.errors import InputError
from swarmpath.kernels.env_moves import MOVED, move_tables, resolve_moves, resolve_moves_flat
from swarmpath.swarm.motion import legal_move_bits
from swarmpath.cells import move_index as move_index3
from swarmpath.swarm.motion import check_transition as check_transition3
from swarmpath.world.maps import write_3dmap
from swarmpath.world.sources import Source

SETTINGS = settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])


@st.composite
def voxel_episodes(draw):
    """A small random voxel world with two free voxels, a swarm on it and a few steps of random actions."""
    zs, ys, xs = (draw(st.integers(2, 5)) for _ in range(3))
    rng = np.random.default_rng(draw(st.integers(0, 2**31)))
    blocked = rng.random((zs, ys, xs)) < draw(st.sampled_from([0.0, 0.15, 0.3]))
    free = np.argwhere(~blocked)
    if len(free) < 2:
        blocked[:] = False
        free = np.argwhere(~blocked)
    # start and goal in one face-connected region: the goal the start's farthest reachable free voxel
    from scipy import ndimage

    labels, _ = ndimage.label(~blocked)
    z, y, x = free[0]
    region = np.argwhere(labels == labels[z, y, x])
    gz, gy, gx = region[-1]
    robots = draw(st.integers(1, min(6, len(region))))
    actions = rng.integers(0, 27, (draw(st.integers(1, 12)), robots))
    return blocked, (int(x), int(y), int(z)), (int(gx), int(gy), int(gz)), robots, actions


def _core(blocked, start, goal, robots, **kw):
    core = make_core(EnvOptions(world=blocked, start=start, goal=goal, robots=robots, view=1, goal_tolerance=0,
                                **kw))
    core.reset(0)
    return core


@SETTINGS
@given(voxel_episodes())
def test_every_step_obeys_the_3d_motion_rules(episode):
    """Every robot, every step: on a free voxel, at most one voxel moved with a free box (no corner
    or edge cut), never two on one voxel, no swap, no meeting moves (the exact checker)."""
    blocked, start, goal, robots, actions = episode
    core = _core(blocked, start, goal, robots, terminate="all")
    assert core.dims == 3 and len(core.moves) == 27
    for a in actions:
        if core.done:
            break
        before = core.positions.copy()
        d, arrived, active = core.distance.copy(), core.arrived.copy(), core.active.copy()
        want, want_outcome = resolve_moves_reference(before, a, core.active, core.legal_bits(), core.shape)
        res = core.step(a)
        after = core.positions
        # the compiled resolution is the plain one's (lowest index first, chains, meeting moves refused)
        assert np.array_equal(after, want) and np.array_equal(res.outcome, want_outcome)
        # the compiled rewards are the numpy statement's, on the 26-neighbour goal distance
        now = core.goal_mask[after[:, 2], after[:, 1], after[:, 0]] & ~arrived
        expected = step_rewards(core.options.rewards, d[before[:, 2], before[:, 1], before[:, 0]],
                                d[after[:, 2], after[:, 1], after[:, 0]], now, active & ~arrived, res.outcome)
        expected[~active] = 0.0
        assert np.array_equal(res.rewards, expected) and np.array_equal(res.arrived_now, now)
        assert not blocked[after[:, 2], after[:, 1], after[:, 0]].any()
        assert check_transition3(blocked, before, after) == []
        moved = np.any(after != before, axis=1)
        assert np.array_equal(moved, res.outcome == MOVED)
        # a robot moves only by the move it asked for
        for i in np.flatnonzero(moved):
            assert move_index3(after[i] - before[i]) == a[i]
        assert np.array_equal(core.occ[core.flat()], np.arange(robots))
        assert (core.occ >= 0).sum() == robots


@st.composite
def swarms_2d(draw):
    h, w = draw(st.integers(2, 7)), draw(st.integers(2, 7))
    rng = np.random.default_rng(draw(st.integers(0, 2**31)))
    blocked = rng.random((h, w)) < 0.2
    free = np.argwhere(~blocked)
    n = draw(st.integers(1, max(1, min(12, len(free)))))
    if len(free) == 0:
        blocked[0, 0] = False
        free = np.argwhere(~blocked)
        n = 1
    cells = free[rng.choice(len(free), n, replace=False)][:, ::-1].astype(np.int64)  # (x, y)
    actions = rng.integers(0, 9, n)
    active = rng.random(n) < 0.9
    return blocked, cells, actions, active


@SETTINGS
@given(swarms_2d())
def test_the_kernel_of_any_dimension_resolves_2d_moves_as_the_2d_kernel(swarm):
    """:func:`resolve_moves` (cells ``(n, 2)``) moves a 2D swarm exactly as :func:`resolve_moves_flat`
    with :func:`move_tables`' tables moves its flat cells."""
    blocked, cells, actions, active = swarm
    h, w = blocked.shape
    n = len(cells)
    bits = legal_move_bits(blocked).reshape(-1)

    def scratch():
        return np.zeros(n, np.int64), np.zeros(n, bool), np.zeros(n, np.int8), np.zeros(n, np.int64)

    occ = np.full(h * w, -1, np.int32)
    occ[cells[:, 1] * w + cells[:, 0]] = np.arange(n, dtype=np.int32)
    occ2, claim, claim2 = occ.copy(), np.full(h * w, -1, np.int32), np.full(h * w, -1, np.int32)
    pos = cells.copy()
    out = np.zeros(n, np.int8)
    resolve_moves(pos, actions, active, bits, True, occ, claim, np.array([1, w]), MOVES, *move_tables(MOVES, (1, w)),
                  out, *scratch())
    flat = cells[:, 1] * w + cells[:, 0]
    out2 = np.zeros(n, np.int8)
    resolve_moves_flat(flat, actions, active, bits, True, occ2, claim2, *move_tables(MOVES, (1, w)), out2, *scratch())
    assert np.array_equal(out, out2)
    assert np.array_equal(pos[:, 1] * w + pos[:, 0], flat)
    assert np.array_equal(occ, occ2) and (claim2 == -1).all()


def test_move_tables_name_the_meeting_moves():
    """In 3D a space diagonal meets six moves, a face diagonal two, a face move none."""
    offset, a, b = move_tables(MOVES3, (1, 10, 100))
    counts = [(a[m] != b[m]).sum() for m in range(len(MOVES3))]
    support = np.abs(MOVES3).sum(axis=1)
    assert [counts[m] for m in range(27)] == [{0: 0, 1: 0, 2: 2, 3: 6}[int(s)] for s in support]
    assert np.array_equal(offset, MOVES3 @ np.array([1, 10, 100]))


def _episode(seed: int, steps: int = 30):
    env = parallel_env(family="floors", family_size={"n": 12}, robots=5, view=1)
    obs, _ = env.reset(seed=seed)
    rng = np.random.default_rng(seed)
    out = [np.concatenate([obs[a]["window"].ravel() for a in env.agents])]
    for _ in range(steps):
        if not env.agents:
            break
        obs, rew, *_ = env.step({a: int(rng.integers(27)) for a in env.agents})
        out.append(env.core.positions.copy())
        out.append(np.array(sorted(rew.items()), dtype=object)[:, 1].astype(float))
    return out


def test_same_seed_same_episode():
    a, b, c = _episode(3), _episode(3), _episode(4)
    assert len(a) == len(b) and all(np.array_equal(x, y) for x, y in zip(a, b))
    assert not (len(a) == len(c) and all(np.array_equal(x, y) for x, y in zip(a, c)))


def test_the_pettingzoo_api_test_passes_on_a_voxel_world():
    from pettingzoo.test import parallel_api_test

    parallel_api_test(parallel_env(family="pillars", family_size={"n": 12}, robots=3, view=1, max_cycles=40),
                      num_cycles=60)


@pytest.mark.parametrize("layout", ["dict", "flat"])
def test_gymnasium_check_env_passes_on_a_voxel_world(layout):
    from gymnasium.utils.env_checker import check_env

    env = SwarmGymEnv(control="swarm", family="cup", family_size={"n": 12}, robots=3, view=1, observation=layout)
    check_env(env, skip_render_check=True)
    obs, _ = env.reset(seed=0)
    assert env.action_space.nvec.tolist() == [27] * 3
    assert env.observation_space.contains(obs)


def test_a_3dmap_file_is_a_voxel_world(tmp_path):
    blocked = np.zeros((3, 4, 5), bool)
    blocked[1, 1:3, 1:4] = True
    path = tmp_path / "w.3dmap"
    write_3dmap(path, blocked)
    env = parallel_env(world=str(path), start=(0, 0, 0), goal=(4, 3, 2), robots=2, view=2, observation="flat")
    obs, _ = env.reset(seed=0)
    assert obs["robot_0"].shape == (5 * 5 ** 3 + 6,)
    assert env.observation_space("robot_0").contains(obs["robot_0"])
    assert env.state().shape == (6, 3, 4, 5)


def test_reaching_the_goal_rewards_and_terminates_as_in_2d():
    """Two space diagonals from (0, 0, 0) to the goal (2, 2, 2): progress sqrt 3 a step less the
    step cost, the arrival bonus on entering, and the robot terminates (``each``)."""
    env = parallel_env(world=np.zeros((3, 3, 3), bool), start=(0, 0, 0), goal=(2, 2, 2), goal_tolerance=0,
                       robots=1, view=1)
    env.reset(seed=0)
    diag = move_index3((1, 1, 1))
    _, r, term, trunc, info = env.step({"robot_0": diag})
    assert r["robot_0"] == pytest.approx(math.sqrt(3) - 0.01) and not term["robot_0"]
    _, r, term, trunc, info = env.step({"robot_0": diag})
    assert r["robot_0"] == pytest.approx(math.sqrt(3) + 10.0 - 0.01)
    assert term["robot_0"] and not trunc["robot_0"] and info["robot_0"]["arrived"]
    assert env.agents == [] and info["robot_0"]["episode"]["isr"] == 1.0


def test_a_blocked_move_is_refused_and_costs_as_in_2d():
    blocked = np.zeros((2, 2, 2), bool)
    blocked[0, 0, 1] = True  # the box of (0,0,0) -> (1,1,1) is not free: the space diagonal cuts it
    env = parallel_env(world=blocked, start=(0, 0, 0), goal=(1, 1, 1), goal_tolerance=0, robots=1, view=1)
    env.reset(seed=0)
    _, r, *_, info = env.step({"robot_0": move_index3((1, 1, 1))})
    assert info["robot_0"]["outcome"] == "blocked_rule" and info["robot_0"]["cell"] == (0, 0, 0)
    assert r["robot_0"] == pytest.approx(-0.01 - 0.1)


def _descend(core, steps):
    """Every robot takes the field's direction of its observation vector (the legal neighbour nearest its goal)."""
    for _ in range(steps):
        if core.done:
            break
        _, vec = observe_all(core)
        core.step(np.array([move_index3(np.sign(v[3:]).astype(int)) for v in vec]))


@pytest.mark.parametrize("task", ["mapf", "lifelong"])
def test_the_tasks_with_own_goals_run_in_a_voxel_world(task):
    core = make_core(EnvOptions(family="pillars", family_size={"n": 12}, robots=1, view=1, task=task))
    core.reset(5)
    assert core.positions.shape == (1, 3) and not np.array_equal(core.positions, core.goals)
    first_goal = core.goals.copy()
    _descend(core, 200)
    m = core.metrics()
    if task == "mapf":
        assert core.done and m["csr"] == 1.0
    else:
        assert m["goals_reached"] >= 2 and not np.array_equal(core.goals, first_goal)


def test_a_swarm_of_the_field_direction_reaches_a_free_goal():
    """The vector's direction leads a robot along a shortest path: 1 robot, a cup world."""
    core = make_core(EnvOptions(family="cup", family_size={"n": 12}, robots=1, view=1))
    core.reset(2)
    d0 = float(core.distance[tuple(core.positions[0][::-1])])
    _descend(core, 200)
    assert core.arrived.all() and core.done
    assert core.t <= math.ceil(d0) + 1


def test_one_core_whose_dimension_is_the_worlds():
    flat, volume = make_core(EnvOptions(robots=2)), make_core(EnvOptions(family="cup", family_size={"n": 12}))
    assert type(flat) is type(volume) is SwarmCore
    assert (flat.dims, len(flat.moves), volume.dims, len(volume.moves)) == (2, 9, 3, 27)


@pytest.mark.parametrize("options", [{"family": "pillars", "view": 2}, {"family": "cup", "view": 1, "task": "mapf"},
                                     {"family": "floors", "view": 2, "task": "lifelong", "max_steps": 60}])
def test_voxel_windows_equal_the_numpy_reference(options):
    """The one compiled window gatherer reads a voxel world as the numpy reference does, step after step."""
    core = make_core(EnvOptions(family_size={"n": 12}, robots=6, **options))
    core.reset(4)
    rng = np.random.default_rng(0)
    for _ in range(20):
        win, vec = observe_all(core)
        ref_win, ref_vec = windows_reference(core)
        assert win.shape == (6, 5, *[2 * options["view"] + 1] * 3) and vec.shape == (6, 6)
        assert np.array_equal(win, ref_win) and np.allclose(vec, ref_vec, atol=1e-6)
        if core.done:
            break
        core.step(rng.integers(0, 27, core.n))


@pytest.mark.parametrize("kwargs, field", [
    ({"start": (0, 0), "goal": (1, 1, 1)}, "start"),
    ({"start": (0, 0, 0), "goal": (1, 1, 1), "sensing": 3}, "sensing"),
    ({"start": (0, 0, 0), "goal": (1, 1, 1), "movers": 2}, "movers"),
    ({"start": (0, 0, 0)}, "goal"),
])
def test_bad_input_in_a_voxel_world_is_one_clear_error(kwargs, field):
    with pytest.raises(InputError) as e:
        make_core(EnvOptions(world=np.zeros((2, 2, 2), bool), robots=1, **kwargs))
    assert e.value.field == field


def test_the_leader_view_is_refused_in_a_voxel_world():
    with pytest.raises(InputError) as e:
        SwarmGymEnv(control="leader", family="cup", family_size={"n": 12}, robots=2)
    assert e.value.field == "control"


def test_a_voxel_family_size_is_checked():
    with pytest.raises(InputError) as e:
        EnvOptions(family="cup", family_size={"n": 4})
    assert e.value.field == "family_size"


def test_the_random_policy_draws_the_27_moves_of_a_voxel_world():
    from swarmpath.env.policies import RandomPolicy, run_episode

    env = parallel_env(family="cup", family_size={"n": 12}, robots=4, view=1, max_cycles=30)
    policy = RandomPolicy(seed=0)
    out = run_episode(env, policy, seed=1)
    assert out["steps"] == out["episode"]["steps"] <= 30
    drawn = np.concatenate([policy.actions(env.core) for _ in range(20)])
    assert set(drawn.tolist()) == set(range(27))


@pytest.mark.parametrize("dims, options, field", [(2, {"start": (0, 0, 0), "goal": (3, 3)}, "start"),
                                                  (3, {"start": (0, 0, 0), "goal": (3, 3)}, "goal")])
def test_a_cell_of_the_other_dimension_is_one_clear_error(dims, options, field):
    """A voxel in a grid world, a cell in a voxel world: one error naming the option and the form."""
    world = Source("", "image", np.zeros((5, 5), bool), None, 1.0) if dims == 2 else np.zeros((4, 4, 4), bool)
    with pytest.raises(InputError, match=r"in a [23]D world must be a (cell \(x, y\)|voxel \(x, y, z\))") as e:
        make_core(EnvOptions(world=world, robots=1, **options))
    assert e.value.field == field


def test_a_world_of_other_axes_is_one_clear_error():
    with pytest.raises(InputError, match="grid .* or a volume") as e:
        make_core(EnvOptions(world=Source("", "image", np.zeros((2, 2, 2, 2), bool), None, 1.0), start=(0, 0),
                             goal=(1, 1), robots=1))
    assert e.value.field == "world"


def _resolve3(pos, actions, shape=(2, 2, 2), active=None):
    """The compiled resolution of ``actions`` for robots on voxels ``pos`` of an open volume ``shape``."""
    pos = np.array(pos, dtype=np.int64)
    n = len(pos)
    zs, ys, xs = shape
    strides = np.array([1, xs, xs * ys])
    occ = np.full(xs * ys * zs, -1, np.int32)
    occ[pos @ strides] = np.arange(n, dtype=np.int32)
    claim = np.full(occ.size, -1, np.int32)
    bits = legal_move_bits(np.zeros(shape, bool)).reshape(-1)
    active = np.ones(n, bool) if active is None else active
    out = np.zeros(n, np.int8)
    resolve_moves(pos, np.asarray(actions, np.int64), active, bits, True, occ, claim, strides, MOVES3,
                  *move_tables(MOVES3, strides), out, np.zeros(n, np.int64), np.zeros(n, bool), np.zeros(n, np.int8),
                  np.zeros(n, np.int64))
    assert (claim == -1).all() and np.array_equal(occ[pos @ strides], np.arange(n))
    return pos.tolist(), out.tolist()


def test_moves_that_meet_in_3d():
    """Two face diagonals of one square, two space diagonals of one cube, all four space diagonals
    of one cube: the lowest index moves, the others are blocked by a robot."""
    m = move_index3
    assert _resolve3([[0, 0, 0], [1, 0, 0]], [m((1, 1, 0)), m((-1, 1, 0))]) == ([[1, 1, 0], [1, 0, 0]], [1, 3])
    assert _resolve3([[0, 0, 0], [1, 0, 0]], [m((1, 1, 1)), m((-1, 1, 1))]) == ([[1, 1, 1], [1, 0, 0]], [1, 3])
    assert _resolve3([[0, 0, 0], [0, 1, 0]], [m((1, 1, 1)), m((1, -1, 1))]) == ([[1, 1, 1], [0, 1, 0]], [1, 3])
    corners = [[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0]]
    across = [m((1, 1, 1)), m((-1, 1, 1)), m((1, -1, 1)), m((-1, -1, 1))]
    assert _resolve3(corners, across)[1] == [1, 3, 3, 3]
    # a face diagonal and a space diagonal of one cube do not meet: both move
    assert _resolve3([[0, 0, 0], [1, 0, 0]], [m((1, 1, 0)), m((-1, 1, 1))]) == ([[1, 1, 0], [0, 1, 1]], [1, 1])


@st.composite
def meeting_swarms(draw):
    """Robots in an open volume ``(3, 3, 3)``: pairs whose moves meet (a diagonal ``p -> p + d`` and
    ``p + d_S -> p + d - d_S``, ``d_S`` the move kept on some of its axes), and others moving at random."""
    rng = np.random.default_rng(draw(st.integers(0, 2**31)))
    pos, acts = [], []
    for _ in range(draw(st.integers(1, 3))):
        d = MOVES3[rng.choice([m for m in range(27) if np.count_nonzero(MOVES3[m]) >= 2])]
        axes = np.flatnonzero(d)
        keep = rng.choice(axes, rng.integers(1, len(axes)), replace=False)
        part = np.where(np.isin(np.arange(3), keep), d, 0)
        p = np.array([rng.integers(0, 2) if v > 0 else rng.integers(1, 3) if v < 0 else rng.integers(0, 3)
                      for v in d])
        pos += [p, p + part]
        acts += [move_index3(d), move_index3(d - 2 * part)]
    taken = {tuple(c) for c in np.array(pos).tolist()}
    others = [c for c in np.ndindex(3, 3, 3) if c[::-1] not in taken]
    for k in rng.choice(len(others), rng.integers(0, 6), replace=False):
        pos.append(np.array(others[k][::-1]))
        acts.append(int(rng.integers(27)))
    order = rng.permutation(len(pos))
    pos, acts = np.array(pos, np.int64)[order], np.array(acts, np.int64)[order]
    unique = np.unique(pos, axis=0, return_index=True)[1]  # two pairs may share a voxel: keep the first robot
    keep = np.sort(unique)
    return pos[keep], acts[keep], rng.random(len(keep)) < 0.95


@SETTINGS
@given(meeting_swarms())
def test_voxel_moves_that_meet_resolve_as_the_reference(swarm):
    """Swarms where moves meet (face diagonals of one square, space diagonals of one cube), among
    others: the compiled resolution is the plain one's, and obeys the exact 3D motion rules."""
    pos, actions, active = swarm
    shape = (3, 3, 3)
    bits = legal_move_bits(np.zeros(shape, bool))[pos[:, 2], pos[:, 1], pos[:, 0]]
    want, want_outcome = resolve_moves_reference(pos, actions, active, bits, shape)
    got, outcome = _resolve3(pos, actions, shape, active)
    assert got == want.tolist() and outcome == want_outcome.tolist()
    assert check_transition3(np.zeros(shape, bool), pos, np.array(got)) == []
