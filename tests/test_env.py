"""The PettingZoo and Gymnasium environments (issue 17): conformance, determinism, motion rules,
observations, and the PSO policy reproducing ``swarmpath run``."""

from __future__ import annotations

from pathlib import Path

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from hypothesis import given
from hypothesis import strategies as st
from pettingzoo.test import parallel_api_test

import swarmpath
from swarmpath.cells import MOVES
from swarmpath.env import EnvOptions, SwarmCore, parallel_env
from swarmpath.env.core import resolve_moves_reference
from swarmpath.env.observations import observe_all, windows_reference
from swarmpath.env.policies import PSOPolicy, RandomPolicy, run_episode
from swarmpath.env.rewards import step_rewards
from swarmpath.errors import InputError
from swarmpath.kernels.env_moves import move_tables, resolve_moves
from swarmpath.swarm.motion import check_transition, check_transition_with_movers
from swarmpath.swarm.state import leader_of
from swarmpath.world.sources import Source

ARENAS = Path(__file__).resolve().parents[1] / "examples" / "arenas"
SMALL = {"robots": 5, "view": 2, "max_steps": 60}


@pytest.mark.parametrize("extra", [{}, {"observation": "flat"}, {"sensing": 4, "movers": 2},
                                   {"terminate": "all", "field": "ring", "sensing": 3, "sensor_model": "disc"}])
def test_parallel_api(extra):
    parallel_api_test(parallel_env(**SMALL, **extra), num_cycles=80)


@pytest.mark.parametrize("control", ["leader", "swarm"])
@pytest.mark.parametrize("observation, extra", [("dict", {}), ("flat", {}), ("dict", {"sensing": 3, "movers": 2})])
def test_gymnasium_check_env(control, observation, extra):
    env = gymnasium.make("swarmpath/Swarm-v0", control=control, observation=observation, **SMALL, **extra)
    check_env(env.unwrapped)
    assert isinstance(env.action_space, gymnasium.spaces.Discrete if control == "leader"
                      else gymnasium.spaces.MultiDiscrete)


def _episode(seed: int, **options):
    env = parallel_env(**SMALL, **options)
    policy = RandomPolicy(seed=7)
    obs, _ = env.reset(seed=seed)
    cells, rewards, windows = [env.core.positions.copy()], [], [obs["robot_0"]["window"]]
    while env.agents:
        obs, r, _, _, _ = env.step(policy.act(env))
        cells.append(env.core.positions.copy())
        rewards.append(sorted(r.items()))
        if "robot_0" in obs:
            windows.append(obs["robot_0"]["window"])
    return np.stack(cells), rewards, np.stack(windows), env.core.problem.grid.blocked.copy()


@pytest.mark.parametrize("options", [{}, {"sensing": 4, "movers": 3}])
def test_same_seed_same_episode(options):
    a, b = _episode(3, **options), _episode(3, **options)
    for x, y in zip(a, b):
        assert np.array_equal(x, y) if isinstance(x, np.ndarray) else x == y
    c = _episode(4, **options)
    assert not np.array_equal(a[3], c[3])  # a new generated arena for another seed


def _core(blocked, start, goal, robots, **extra) -> SwarmCore:
    source = Source("", "image", blocked, None, 1.0)
    core = SwarmCore(EnvOptions(world=source, start=start, goal=goal, robots=robots, view=2, goal_tolerance=0,
                                max_steps=10_000, **extra))
    core.reset(0)
    return core


@st.composite
def _worlds(draw):
    w, h = draw(st.integers(4, 12)), draw(st.integers(4, 12))
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    blocked = rng.random((h, w)) < draw(st.floats(0.0, 0.3))
    free = np.flatnonzero(~blocked)
    if len(free) < 3:
        blocked[:] = False
        free = np.flatnonzero(~blocked)
    s = int(free[0])
    from swarmpath.problem import reachable_cells

    region = np.flatnonzero(reachable_cells(blocked, (s % w, s // w)).reshape(-1))
    robots = draw(st.integers(1, min(12, len(region) - 1))) if len(region) > 1 else 0
    g = int(region[-1])
    extra = draw(st.sampled_from([{}, {"sensing": 2}, {"movers": 2}, {"sensing": 1.5, "movers": 1}]))
    return blocked, (s % w, s // w), (g % w, g // w), robots, extra, draw(st.integers(0, 2**32 - 1))


@given(_worlds())
def test_motion_rules_through_the_env(world):
    blocked, start, goal, robots, extra, seed = world
    if robots < 1 or start == goal:
        return
    try:
        core = _core(blocked, start, goal, robots, **extra)
    except InputError:  # a mover could not be placed, or covers a start cell
        return
    rng = np.random.default_rng(seed)
    for _ in range(25):
        before = core.positions.copy()
        movers_before = core.local.movers.footprints() if core.local is not None and core.local.movers else None
        actions = rng.integers(0, 9, core.n)
        bits = core.legal_bits()
        want, want_outcome = resolve_moves_reference(before, actions, core.active, bits, core.shape)
        d, arrived, active = np.array(core.distance), core.arrived.copy(), core.active.copy()
        res = core.step(actions)
        now = core.goal_mask[want[:, 1], want[:, 0]] & ~arrived
        expected = step_rewards(core.options.rewards, d[before[:, 1], before[:, 0]], d[want[:, 1], want[:, 0]], now,
                                active & ~arrived, want_outcome)
        expected[~active] = 0.0
        assert np.allclose(res.rewards, expected) and np.array_equal(res.arrived_now, now)
        assert np.array_equal(core.positions, want)
        assert np.array_equal(res.outcome, want_outcome)
        assert check_transition(blocked, before, core.positions) == []
        moved = np.any(core.positions != before, axis=1)
        assert np.array_equal(moved, res.outcome == 1)
        assert np.all(((bits[moved] >> actions[moved]) & 1) == 1)  # only moves the map allows now
        if movers_before is not None:
            assert check_transition_with_movers(blocked, before, core.positions, movers_before,
                                                core.local.movers.footprints()) == []
        occ = np.full(blocked.size, -1)
        occ[core.flat()] = np.arange(core.n)
        assert np.array_equal(occ, core.occ)
        pos = core.positions
        assert core.leader == leader_of(core.power[pos[:, 1], pos[:, 0]], pos, core.problem.goal_cell)
        if core.done:
            break


def test_resolution_cases():
    """A file of robots advances together; a swap, a rotation and a crossing are refused."""
    free = np.zeros((4, 6), bool)

    def run(pos, actions):
        pos = np.array(pos, dtype=np.int64)
        occ = np.full(free.size, -1, np.int32)
        occ[pos[:, 1] * 6 + pos[:, 0]] = np.arange(len(pos))
        n = len(pos)
        out = np.zeros(n, np.int8)
        bits = np.full(n, 0x1FF, np.uint16)
        claim = np.full(free.size, -1, np.int32)
        resolve_moves(pos, np.array(actions, np.int64), np.ones(n, bool), bits, False, occ, claim, np.array([1, 6]),
                      MOVES, *move_tables(MOVES, (1, 6)), out,
                      np.zeros(n, np.int64), np.zeros(n, bool), np.zeros(n, np.int8), np.zeros(n, np.int64))
        assert (claim == -1).all()
        return pos.tolist(), out.tolist()

    E, W, S, N, SE, SW = 3, 7, 5, 1, 4, 6
    assert run([[0, 0], [1, 0], [2, 0]], [E, E, E]) == ([[1, 0], [2, 0], [3, 0]], [1, 1, 1])
    assert run([[0, 0], [1, 0]], [E, W]) == ([[0, 0], [1, 0]], [3, 3])  # a swap
    # a rotation round a 2 x 2 block: E, S, W, N
    assert run([[0, 0], [1, 0], [1, 1], [0, 1]], [E, S, W, N])[1] == [3, 3, 3, 3]
    # two diagonals crossing in one block: the lower index goes
    assert run([[0, 0], [1, 0]], [SE, SW]) == ([[1, 1], [1, 0]], [1, 3])
    # two robots for one cell: the lower index; the blocked end of a file stops the file
    assert run([[0, 0], [2, 0]], [E, W]) == ([[1, 0], [2, 0]], [1, 3])
    assert run([[0, 0], [1, 0], [2, 0]], [E, E, 0]) == ([[0, 0], [1, 0], [2, 0]], [3, 3, 0])


@pytest.mark.parametrize("extra", [{}, {"sensing": 3}, {"sensing": 5, "movers": 4}])
def test_windows_equal_the_numpy_reference(extra):
    env = parallel_env(robots=12, view=3, max_steps=40, **extra)
    env.reset(seed=2)
    policy = RandomPolicy(seed=1)
    for _ in range(15):
        win, vec = observe_all(env.core)
        ref_win, ref_vec = windows_reference(env.core)
        assert np.array_equal(win, ref_win)
        assert np.allclose(vec, ref_vec, atol=1e-6)
        if not env.agents:
            break
        env.step(policy.act(env))
    assert win.shape == (12, 5, 7, 7)


@pytest.mark.parametrize("arena, robots, seed, field", [("paper_figure1.toml", 30, 0, "geodesic"),
                                                         ("cluttered.toml", 20, 3, "geodesic"),
                                                         ("open_field.toml", 12, 2, "ring"),
                                                         ("maze", 15, 4, "geodesic")])
def test_pso_policy_reproduces_swarmpath_run(arena, robots, seed, field):
    cells = {}
    if arena.endswith(".toml"):
        path = ARENAS / arena
    else:  # a generated arena, as an Arena value, with its start and goal cells
        from swarmpath.world.generate import GENERATORS

        generated = GENERATORS[arena](seed, cells=5)
        path, cells = generated.to_arena(), {"start": generated.start, "goal": generated.goal}
    res = swarmpath.run(path, out=None, seed=seed, robots=robots, field=field, record="all", figures=False,
                        **cells).result
    env = parallel_env(world=path, robots=robots, field=field, terminate="leader", **cells)
    env.reset(seed=seed)
    policy = PSOPolicy(seed=seed)
    policy.reset(env.core)
    cells = [env.core.positions.copy()]
    blocked = 0
    while env.agents:
        _, _, terms, _, infos = env.step(policy.act(env))
        blocked += sum(i["outcome"].startswith("blocked") for i in infos.values())
        cells.append(env.core.positions.copy())
    assert blocked == 0  # the rule's moves are all legal together
    assert env.core.t == res.steps
    assert any(terms.values()) == res.success
    assert np.array_equal(np.stack(cells), res.frames)


def test_run_episode():
    env = parallel_env(world=ARENAS / "open_field.toml", robots=10, terminate="leader")
    out = run_episode(env, PSOPolicy(seed=1), seed=1)
    assert out["success"] and out["blocked"] == 0 and out["steps"] < env.core.step_limit
    assert out["episode"]["steps"] == out["steps"]
    # an episode cut at its step limit is no success, whatever robots arrived before
    short = parallel_env(world=ARENAS / "open_field.toml", robots=10, terminate="each", max_steps=30)
    cut = run_episode(short, PSOPolicy(seed=1), seed=1)
    assert cut["steps"] == 30 and not cut["success"] and cut["episode"]["csr"] == 0.0


def test_each_robot_terminates_in_the_goal_region_and_is_parked():
    free = np.zeros((6, 9), bool)
    core = _core(free, (1, 2), (7, 2), 3, terminate="each")
    core.options = EnvOptions(**{**core.options.__dict__, "goal_tolerance": 1.5})
    core.reset(0)
    assert core.arrived.sum() == 0 and core.positions.tolist() == [[1, 2], [1, 1], [0, 2]]
    while not core.done:
        before = core.positions.copy()
        res = core.step(np.array([3, 3, 4 if core.t == 0 else 3]))  # robot 2 to its own row first, then east
        parked_before = ~np.isin(np.arange(3), np.flatnonzero(res.terminated)) & ~core.active
        assert np.array_equal(core.positions[parked_before], before[parked_before])  # parked robots stay
        assert np.all(core.goal_mask[core.positions[res.terminated, 1], core.positions[res.terminated, 0]])
        assert not res.truncated.any()
    assert core.arrived.all() and core.t < 20


def test_bad_options_name_the_option():
    with pytest.raises(InputError, match="robots"):
        parallel_env(robots=0)
    with pytest.raises(InputError, match="allowed"):
        parallel_env(radius=3)
    with pytest.raises(InputError, match="terminate"):
        parallel_env(terminate="never")
    with pytest.raises(InputError, match="no such file"):
        parallel_env(world=Path(__file__).parent / "data" / "nonexistent.map")
    with pytest.raises(InputError, match="family_size"):
        parallel_env(family="maze", family_size={"size": 3})
    blocked = np.zeros((5, 5), bool)
    with pytest.raises(InputError, match="start"):
        parallel_env(world=Source("m.map", "movingai", blocked, None, 1.0))


@pytest.mark.parametrize("options", [{}, {"family": "cup", "family_size": {"n": 12}}])
@pytest.mark.parametrize("bad", ["too high", "negative", "too few"])
def test_bad_actions_are_one_clear_error_and_change_nothing(options, bad):
    core = SwarmCore(EnvOptions(robots=3, **options))
    core.reset(0)
    before, occ = core.positions.copy(), core.occ.copy()
    actions = {"too high": [0, 1, len(core.moves)], "negative": [1, -1, 0], "too few": [1, 1]}[bad]
    with pytest.raises(InputError, match=f"3 move indices 0..{len(core.moves) - 1}") as e:
        core.step(np.array(actions))
    assert e.value.field == "actions" and core.t == 0
    assert np.array_equal(core.positions, before) and np.array_equal(core.occ, occ) and (core._claim == -1).all()


def test_render_rgb_array_and_human_headless():
    env = parallel_env(**SMALL, render_mode="rgb_array")
    env.reset(seed=0)
    env.step({a: 3 for a in env.agents})
    img = env.render()
    assert img.dtype == np.uint8 and img.ndim == 3 and img.shape[2] == 3 and img.std() > 0
    fog = parallel_env(**SMALL, sensing=3, movers=2, render_mode="rgb_array")
    fog.reset(seed=1)
    fog.step({a: 3 for a in fog.agents})
    fogged = fog.render()
    from swarmpath.viz.colours import IDX, PALETTE

    def count(frame, name):
        return int((frame == PALETTE[IDX[name]]).all(axis=2).sum())

    assert count(fogged, "fog") > 0 and count(img, "fog") == 0  # the cells not known yet, under the fog
    assert count(fogged, "mover") > 0 and count(img, "mover") == 0
    h = parallel_env(**SMALL, render_mode="human")
    h.reset(seed=0)
    h.step({a: 0 for a in h.agents})
    assert h.render() is None
    h.close()


@pytest.mark.parametrize("sensing, movers", [(0, 0), (3, 2)])
def test_render_keeps_its_painter_and_draws_the_same_frames(sensing, movers):
    """The rgb_array renderer draws the background once an episode and follows the run: every
    frame is the one a renderer made afresh for that step draws, pixel for pixel (the fog lifted
    as cells are learnt, the movers moved, the path grown), over two episodes."""
    from swarmpath.env.render import SwarmRenderer

    env = parallel_env(**SMALL, sensing=sensing, movers=movers, render_mode="rgb_array")
    rng = np.random.default_rng(0)
    for seed in (1, 2):
        env.reset(seed=seed)
        fresh = SwarmRenderer(env.core)
        for _ in range(12):
            if not env.agents:
                break
            env.step({a: int(rng.integers(9)) for a in env.agents})
            kept = env.render()
            fresh.reset(env.core)
            assert np.array_equal(kept, fresh.rgb(env.core))


@pytest.mark.parametrize("family", ["cavity", "wall_gap", "rings", "comb", "rooms", "maze"])
def test_every_generated_family(family):
    env = parallel_env(family=family, robots=4, max_steps=20)
    obs, _ = env.reset(seed=5)
    first = env.core.problem.grid.blocked.copy()
    env.reset(seed=5)
    assert np.array_equal(env.core.problem.grid.blocked, first)  # the reset's seed makes the arena
    assert len(obs) == 4 and run_episode(env, RandomPolicy(seed=0), seed=5)["steps"] <= 20


def test_moves_table_order():
    assert MOVES.tolist() == [[0, 0], [0, -1], [1, -1], [1, 0], [1, 1], [0, 1], [-1, 1], [-1, 0], [-1, -1]]


def test_example_script_runs():
    import subprocess
    import sys

    script = Path(__file__).resolve().parents[1] / "examples" / "env_policies.py"
    out = subprocess.run([sys.executable, str(script), str(ARENAS / "open_field.toml"), "--robots", "8",
                          "--max-steps", "300"], check=False, capture_output=True, text=True, timeout=600)
    assert out.returncode == 0, out.stderr
    lines = out.stdout.splitlines()
    assert any(line.split()[0] == "pso" and "success True" in line for line in lines[1:])
    assert any(line.split()[0] == "random" for line in lines[1:])
    bad = subprocess.run([sys.executable, str(script), "--robots", "0"], check=False,
                         capture_output=True, text=True, timeout=600)
    assert bad.returncode == 2 and "robots" in bad.stderr and "Traceback" not in bad.stderr
