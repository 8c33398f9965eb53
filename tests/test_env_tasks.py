"""The environments' tasks (``swarm``, ``mapf``, ``lifelong``), PettingZoo's whole test suite for
each, the episode figures, and the leader view that a policy must learn."""

from __future__ import annotations

from functools import partial
from pathlib import Path

import gymnasium
import numpy as np
import pytest
from gymnasium.error import ResetNeeded
from hypothesis import given, settings
from hypothesis import strategies as st
from pettingzoo.test import api_test, max_cycles_test, parallel_api_test, parallel_seed_test, render_test, seed_test
from pettingzoo.test.state_test import state_test

import swarmpath.env as env_module
from swarmpath.cells import MOVES
from swarmpath.env import EnvOptions, SwarmCore, parallel_env
from swarmpath.env.core import resolve_moves_reference
from swarmpath.env.observations import observe_all, windows_reference
from swarmpath.env.policies import PSOPolicy, RandomPolicy, run_episode
from swarmpath.env.rewards import step_rewards
from swarmpath.env.tasks import draw_cells, episode_metrics, largest_region
from swarmpath.errors import InputError
from swarmpath.swarm.motion import check_transition
from swarmpath.world.sources import Source

ARENAS = Path(__file__).resolve().parents[1] / "examples" / "arenas"
TASKS = ["swarm", "mapf", "lifelong"]


@pytest.mark.parametrize("task", TASKS)
def test_pettingzoo_suite(task):
    """api_test (AEC), parallel_api_test, both seed tests, state_test, max_cycles_test, render_test."""
    kw = {"task": task, "robots": 5, "view": 2, "max_steps": 60}
    api_test(env_module.env(**kw), num_cycles=80)
    parallel_api_test(env_module.parallel_env(**kw), num_cycles=80)
    seed_test(partial(env_module.env, **kw), num_cycles=20)
    parallel_seed_test(partial(env_module.parallel_env, **kw), num_cycles=20)
    state_test(env_module.env(**kw), env_module.parallel_env(**kw))
    module = type("Module", (), {"env": staticmethod(partial(env_module.env, task=task)),
                                 "parallel_env": staticmethod(partial(env_module.parallel_env, task=task))})
    max_cycles_test(module)
    render_test(partial(env_module.env, **kw))


def test_module_constructors_take_no_argument_and_max_cycles():
    max_cycles_test(env_module)  # env(max_cycles=4), parallel_env(max_cycles=4): the default world
    for make in (env_module.env, env_module.raw_env, env_module.parallel_env):
        e = make()
        assert e.state_space.shape == (6, 23, 23)  # known before reset: the default rooms arena
        e.reset(seed=0)
        assert e.state().shape == e.state_space.shape
    assert env_module.parallel_env(max_cycles=7).core.options.max_steps == 7
    assert gymnasium.make("swarmpath/Swarm-v0", max_cycles=9).unwrapped.core.options.max_steps == 9
    with pytest.raises(InputError, match="max_cycles"):
        env_module.parallel_env(max_cycles=7, max_steps=8)


def test_render_before_reset_says_reset():
    with pytest.raises(ResetNeeded, match="reset"):
        parallel_env(render_mode="rgb_array").render()
    assert parallel_env().render() is None  # no render mode: nothing to draw, before or after reset


def _mapf_core(blocked, robots, task="mapf", seed=0, **extra) -> SwarmCore:
    options = {"max_steps": 10_000, **extra}
    core = SwarmCore(EnvOptions(world=Source("", "image", blocked, None, 1.0), robots=robots, view=2, task=task,
                                **options))
    core.reset(seed)
    return core


@st.composite
def _mapf_worlds(draw):
    w, h = draw(st.integers(3, 12)), draw(st.integers(3, 12))
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    blocked = rng.random((h, w)) < draw(st.floats(0.0, 0.35))
    region = int(largest_region(blocked).sum())
    robots = draw(st.integers(1, max(1, min(16, region - 1))))
    return blocked, robots, draw(st.sampled_from(["mapf", "lifelong"])), draw(st.integers(0, 2**32 - 1))


@settings(deadline=None, max_examples=60)
@given(_mapf_worlds())
def test_mapf_moves_obey_the_motion_rules(world):
    """Own starts and goals distinct, in one free region; every step: no shared cell, no swap, no
    crossing, no corner cutting, moves only as the reference resolution says, rewards on each
    robot's own goal distance."""
    blocked, robots, task, seed = world
    if int(largest_region(blocked).sum()) < robots + 1:
        with pytest.raises(InputError, match="robots"):
            _mapf_core(blocked, robots, task)
        return
    core = _mapf_core(blocked, robots, task, seed=seed % 1000)
    region = largest_region(blocked)
    assert len({tuple(c) for c in core.positions.tolist()}) == robots
    assert len({tuple(c) for c in core.goals.tolist()}) == robots
    assert not np.any(np.all(core.positions == core.goals, axis=1))
    assert region[core.positions[:, 1], core.positions[:, 0]].all() and region[core.goals[:, 1], core.goals[:, 0]].all()
    rng = np.random.default_rng(seed)
    r = core.goal_distances.r
    for _ in range(30):
        before = core.positions.copy()
        goals, arrived, active = core.goals.copy(), core.arrived.copy(), core.active.copy()
        dist = core.goal_distances.planes.copy()
        actions = rng.integers(0, 9, core.n)
        want, want_outcome = resolve_moves_reference(before, actions, core.active, core.legal_bits(), core.shape)
        res = core.step(actions)
        assert np.array_equal(core.positions, want) and np.array_equal(res.outcome, want_outcome)
        assert check_transition(blocked, before, core.positions) == []
        rows = np.arange(core.n)
        now = np.all(want == goals, axis=1) & ~arrived
        expected = step_rewards(core.options.rewards, dist[rows, before[:, 1] + r, before[:, 0] + r].astype(float),
                                dist[rows, want[:, 1] + r, want[:, 0] + r].astype(float), now, active & ~arrived,
                                want_outcome)
        expected[~active] = 0.0
        assert np.allclose(res.rewards, expected, atol=1e-4)
        if task == "lifelong":  # a robot on its goal got a new one, not its cell
            assert np.all(core.goals[~now] == goals[~now]) and not np.any(np.all(core.positions == core.goals, axis=1))
        if core.done:
            break


@pytest.mark.parametrize("task", ["mapf", "lifelong"])
def test_same_seed_same_starts_goals_and_episode(task):
    def episode(seed):
        env = parallel_env(task=task, robots=6, view=2, max_steps=40)
        env.reset(seed=seed)
        first = (env.core.positions.copy(), env.core.goals.copy())
        out = run_episode(env, RandomPolicy(seed=3), seed=seed)
        return first, env.core.positions.copy(), out["episode"]

    a, b, c = episode(5), episode(5), episode(6)
    assert all(np.array_equal(x, y) for x, y in zip(a[0], b[0])) and np.array_equal(a[1], b[1]) and a[2] == b[2]
    assert not np.array_equal(a[0][1], c[0][1])


@pytest.mark.parametrize("task", ["mapf", "lifelong"])
def test_windows_of_own_goals_equal_the_numpy_reference(task):
    env = parallel_env(task=task, robots=10, view=3, max_steps=40)
    env.reset(seed=2)
    policy = RandomPolicy(seed=1)
    for _ in range(25):
        win, vec = observe_all(env.core)
        ref_win, ref_vec = windows_reference(env.core)
        assert np.array_equal(win, ref_win) and np.allclose(vec, ref_vec, atol=1e-6)
        if not env.agents:
            break
        env.step(policy.act(env))


def _walk(core, agent: int) -> int:
    """The move of ``agent`` one cell down its own goal distance (no corner cut), 0 when none."""
    d = core.goal_distances.planes[agent]
    r = core.goal_distances.r
    x, y = core.positions[agent]
    best, move = d[y + r, x + r], 0
    for m in range(1, 9):
        dx, dy = MOVES[m]
        if dx and dy and (np.isinf(d[y + r, x + dx + r]) or np.isinf(d[y + dy + r, x + r])):
            continue
        if d[y + dy + r, x + dx + r] < best:
            best, move = d[y + dy + r, x + dx + r], m
    return move


def test_mapf_figures_of_a_corridor():
    """One robot walks its corridor to its goal: isr 1, csr 1, soc = makespan = its path length."""
    blocked = np.ones((3, 8), bool)
    blocked[1, :] = False
    core = _mapf_core(blocked, 1, seed=0)
    length = abs(int(core.goals[0, 0] - core.positions[0, 0]))
    while not core.done:
        core.step(np.array([_walk(core, 0)]))
    assert core.metrics() == {"isr": 1.0, "csr": 1.0, "soc": length, "makespan": length, "steps": length}


def test_lifelong_new_goals_and_throughput():
    blocked = np.zeros((6, 6), bool)
    core = _mapf_core(blocked, 2, task="lifelong", seed=1, max_steps=None)
    assert core.step_limit == 4 * (6 + 6)
    reached = 0
    while not core.done:
        goals = core.goals.copy()
        res = core.step(np.array([_walk(core, 0), _walk(core, 1)]))
        reached += int(res.arrived_now.sum())
        assert np.array_equal(core.goals[~res.arrived_now], goals[~res.arrived_now])
        assert not res.terminated.any()
    m = core.metrics()
    assert reached >= 4 and m["goals_reached"] == reached and m["throughput"] == reached / core.step_limit
    assert m["isr"] == 1.0 and m["csr"] == 1.0 and 0 < m["makespan"] < core.step_limit


def test_episode_metrics_by_hand():
    m = episode_metrics("mapf", 10, np.array([True, False, True]), np.array([4, 10, 7]))
    assert m == {"isr": 2 / 3, "csr": 0.0, "soc": 21, "makespan": 10, "steps": 10}
    m = episode_metrics("lifelong", 8, np.array([True, True]), np.array([3, 5]), goals_reached=6)
    assert m["csr"] == 1.0 and m["throughput"] == 6 / 8 and m["soc"] == 8


def test_episode_figures_in_the_last_infos():
    env = parallel_env(task="mapf", robots=4, view=2, max_steps=15)
    env.reset(seed=0)
    rng = np.random.default_rng(0)
    while env.agents:
        _, _, terms, truncs, infos = env.step({a: int(rng.integers(9)) for a in env.agents})
        for a in terms:
            assert ("episode" in infos[a]) == (terms[a] or truncs[a])
    assert infos[a]["episode"] == env.core.metrics() and infos[a]["episode"]["steps"] == 15


def test_draw_cells_fits_the_region():
    region = np.zeros((2, 3), bool)
    region[0, :] = True
    starts, goals = draw_cells(region, 2, np.random.default_rng(0))
    assert not np.any(np.all(starts == goals, axis=1)) and set(map(tuple, starts.tolist())) <= {(0, 0), (1, 0), (2, 0)}
    with pytest.raises(InputError, match="robots"):
        draw_cells(region, 3, np.random.default_rng(0))


def test_bad_task_options_name_the_option():
    with pytest.raises(InputError, match="task"):
        parallel_env(task="race")
    with pytest.raises(InputError, match="sensing"):
        parallel_env(task="mapf", sensing=4)
    with pytest.raises(InputError, match="movers"):
        parallel_env(task="lifelong", movers=2)
    with pytest.raises(InputError, match="terminate"):
        parallel_env(task="mapf", terminate="leader")
    with pytest.raises(InputError, match="terminate"):
        parallel_env(task="lifelong", terminate="each")
    with pytest.raises(InputError, match="start"):
        parallel_env(task="mapf", start=(1, 1))
    with pytest.raises(InputError, match="task"):
        PSOPolicy().reset(_mapf_core(np.zeros((4, 4), bool), 2))
    with pytest.raises(InputError, match="control"):
        gymnasium.make("swarmpath/Swarm-v0", control="leader", task="mapf")


def _descend(obs) -> int:
    """The move nearest the field's descent direction (the vector's last two entries)."""
    v = obs[-2:]
    if not v.any():
        return 0
    units = MOVES / np.maximum(np.hypot(MOVES[:, 0], MOVES[:, 1]), 1.0)[:, None]
    return int(np.argmax(units @ v))


def test_leader_view_keeps_its_robot_and_needs_a_policy():
    """The steered robot is the same all episode and the followers cannot finish for it: a random
    leader fails where one that descends the field succeeds."""
    env = gymnasium.make("swarmpath/Swarm-v0", world=ARENAS / "open_field.toml", robots=6, view=3,
                         observation="flat", max_steps=150).unwrapped
    rng = np.random.default_rng(0)
    rates = {}
    for name in ("random", "descend"):
        wins = []
        for seed in range(6):
            obs, info = env.reset(seed=seed)
            steered = info["steered"]
            assert steered == env.core.leader  # the leader at reset
            done = False
            while not done:
                obs, _, term, trunc, info = env.step(int(rng.integers(9)) if name == "random" else _descend(obs))
                assert info["steered"] == steered
                done = term or trunc
            assert info["success"] == bool(env.core.arrived[steered]) == term
            wins.append(info["success"])
        rates[name] = np.mean(wins)
    assert rates["random"] <= 0.2 and rates["descend"] == 1.0, rates


EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "train_leader_ppo.py"


def test_ppo_example_refuses_bad_input_in_one_line():
    import subprocess
    import sys

    bad = subprocess.run([sys.executable, str(EXAMPLE), "--robots", "0"], check=False, capture_output=True,
                         text=True, timeout=600)
    assert bad.returncode == 2 and "robots" in bad.stderr and "Traceback" not in bad.stderr


@pytest.mark.slow
def test_ppo_example_trains_and_compares(tmp_path):
    """A short run of the PPO example (needs the rl extra): three leaders, a learning curve."""
    pytest.importorskip("stable_baselines3")
    import subprocess
    import sys

    png = tmp_path / "curve.png"
    out = subprocess.run([sys.executable, str(EXAMPLE), "--world", str(ARENAS / "open_field.toml"), "--timesteps",
                          "2048", "--episodes", "2", "--max-steps", "60", "--plot", str(png)], check=False,
                         capture_output=True, text=True, timeout=600)
    assert out.returncode == 0, out.stderr
    leaders = [line.split()[0] for line in out.stdout.splitlines()[1:4]]
    assert leaders == ["ppo", "random", "pso"] and png.stat().st_size > 1000


@pytest.mark.parametrize("task", ["mapf", "lifelong"])
def test_centralised_gymnasium_view_of_own_goal_tasks(task):
    from gymnasium.utils.env_checker import check_env

    env = gymnasium.make("swarmpath/Swarm-v0", control="swarm", task=task, robots=4, view=2, max_steps=30)
    check_env(env.unwrapped)
    env.reset(seed=0)
    done = False
    while not done:
        _, _, term, trunc, info = env.step(env.action_space.sample())
        done = term or trunc
    assert set(info["episode"]) >= {"isr", "csr", "soc", "makespan"}
    assert ("throughput" in info["episode"]) == (task == "lifelong")


def test_mapf_frames_mark_every_goal():
    from swarmpath.viz.colours import IDX, PALETTE

    env = parallel_env(task="mapf", robots=6, view=2, render_mode="rgb_array")
    env.reset(seed=3)
    env.step({a: 0 for a in env.agents})
    img = env.render()
    painter = env._renderer._painter
    plain = np.take(PALETTE, painter.frame, axis=0)
    changed = np.any(img != plain, axis=2)
    assert changed.any() and (img[changed] == PALETTE[IDX["goal"]]).all()
    ys, xs = np.nonzero(changed)
    for gx, gy in np.asarray(painter.layout.to_pixel(env.core.goals)).astype(int).tolist():  # a mark round each goal
        assert np.any((np.abs(xs - gx) <= painter.layout.scale) & (np.abs(ys - gy) <= painter.layout.scale))
