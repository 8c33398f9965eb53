"""The compiled engine against the numpy reference: bit-identical, step by step.

The fast engine (:mod:`swarmpath.swarm.fast`) must give the trajectories of the reference
step (:func:`swarmpath.swarm.table.table_step`) in the one loop of :func:`simulate` exactly:
the same random draws in the same order, the same tie-breaking, the same rounds.
Every step of the fast engine is also checked against every motion rule.
"""

import os
import threading
from contextlib import contextmanager

import numpy as np
import pytest
from conftest import reachable_pairs
from conftest import reference_step as step
from hypothesis import given
from hypothesis import strategies as st
from numba import njit

from swarmpath.errors import InputError
from swarmpath.fields import (
    FieldParams,
    build_guided_field,
    geodesic_field_reference,
    ring_field_reference,
)
from swarmpath.kernels import fields as kfields
from swarmpath.kernels import rng as krng
from swarmpath.kernels import rows as krows
from swarmpath.kernels import sync as ksync
from swarmpath.planners import get_planner
from swarmpath.problem import problem_from_blocked
from swarmpath.search.geodesic import geodesic_distance
from swarmpath.swarm import fast as fastswarm
from swarmpath.swarm.motion import check_transition
from swarmpath.swarm.params import SwarmParams
from swarmpath.swarm.simulate import Recording, simulate
from swarmpath.swarm.state import Arena2D, formation, init_swarm
from swarmpath.world.grid import MatrixValues, make_grid

# --- random numbers ---------------------------------------------------------------


@pytest.mark.parametrize("seed", [0, 1, 12345, 2**63 + 7])
def test_inline_pcg64_is_numpys_stream_and_state(seed):
    rng, ref = np.random.default_rng(seed), np.random.default_rng(seed)
    link = krng.RngLink(rng)
    rs = link.load()
    out = np.empty(1001)
    krng.draw_doubles(rs, out)
    link.store(rs)
    assert (out == ref.random(1001)).all()
    assert rng.bit_generator.state == ref.bit_generator.state
    assert rng.random() == ref.random()


@pytest.mark.parametrize("delta", [0, 1, 2, 63, 64, 1000, 123_457])
def test_pcg64_skip_ahead(delta):
    rs = krng.RngLink(np.random.default_rng(9)).load()
    out = np.empty(4)
    krng.skip_and_draw(rs, delta, out)
    assert (out == np.random.default_rng(9).random(delta + 4)[delta:]).all()
    bg = np.random.PCG64(9)
    bg.advance(delta)
    s = bg.state["state"]["state"]
    assert krng.pcg_advance(rs[0], rs[1], rs[2], rs[3], delta) == (s >> 64, s & (2**64 - 1))


@pytest.mark.parametrize("bitgen", [np.random.MT19937, np.random.Philox, np.random.SFC64, np.random.PCG64DXSM])
def test_other_bit_generators_go_through_numba(bitgen):
    rng, ref = np.random.Generator(bitgen(5)), np.random.Generator(bitgen(5))
    link = krng.RngLink(rng)
    assert not link.pcg
    out = np.empty(50)
    krng.draw_doubles(link.load(), out)
    assert (out == ref.random(50)).all() and rng.random() == ref.random()


# --- the differential test ---------------------------------------------------------


@st.composite
def worlds(draw, max_side=14, max_robots=60):
    blocked, start, goal, reachable = draw(reachable_pairs(3, max_side, 0.4))
    problem = problem_from_blocked(blocked, start, goal,
                                   goal_tolerance=draw(st.sampled_from([0.0, 1.0, 2.5])),
                                   step_limit=draw(st.integers(1, 60)),
                                   values=MatrixValues(vicinity_depth=draw(st.integers(0, 2))))
    robots = draw(st.integers(1, min(max_robots, reachable)))
    params = SwarmParams(robots=robots, inertia=draw(st.floats(0, 1)), c1=draw(st.floats(1, 4)),
                         c2=draw(st.floats(1, 4)), v_max=draw(st.floats(0.3, 4)),
                         init_speed=draw(st.sampled_from([0.0, 1.0, 3.0])), rounds=draw(st.integers(1, 5)))
    field = draw(st.sampled_from(["ring", "geodesic"]))
    power, guide = build_guided_field(problem.grid, field, FieldParams(vicinity_cost=draw(st.sampled_from([0.0, 0.7]))))
    world = Arena2D.create(power, blocked, problem.grid.goal_cell, guide)
    cells = formation(~blocked, start, robots, blocked)
    return problem, world, params, cells


def same_state(a, b) -> bool:
    return (np.array_equal(a.positions, b.positions) and np.array_equal(a.velocities, b.velocities)
            and np.array_equal(a.pbest, b.pbest) and np.array_equal(a.pbest_power, b.pbest_power)
            and a.leader == b.leader and a.step == b.step and a.positions.dtype == b.positions.dtype)


@contextmanager
def swarm_threads(n: int):
    """Every FastSwarm of the block steps with ``n`` threads (``SWARMPATH_THREADS``)."""
    old = os.environ.get("SWARMPATH_THREADS")
    os.environ["SWARMPATH_THREADS"] = str(n)
    try:
        yield
    finally:
        if old is None:
            del os.environ["SWARMPATH_THREADS"]
        else:
            os.environ["SWARMPATH_THREADS"] = old


@given(worlds(), st.integers(0, 2**32 - 1), st.sampled_from([1, 2, 3]))
def test_fast_step_is_the_reference_step(case, seed, threads):
    # any number of threads gives the reference step (the claims are order-free)
    problem, world, params, cells = case
    blocked = problem.grid.blocked
    init = init_swarm(cells, world, params, np.random.default_rng(seed))
    r_ref, r_fast = np.random.default_rng(seed + 1), np.random.default_rng(seed + 1)
    occ = np.full(blocked.shape, -1, dtype=np.int32)
    occ[cells[:, 1], cells[:, 0]] = np.arange(len(cells), dtype=np.int32)
    ref = fast = init
    for k in range(25):
        ref = step(ref, world, params, r_ref)
        before = fast.positions
        fast = fastswarm.fast_step(fast, world, params, r_fast, occ, threads)
        assert same_state(ref, fast), f"step {k + 1}"
        assert check_transition(blocked, before, fast.positions) == [], f"step {k + 1}"
        # the occupancy scratch grid follows the robots
        assert (occ[fast.positions[:, 1], fast.positions[:, 0]] == np.arange(len(cells))).all()
        assert (occ >= 0).sum() == len(cells)
    assert r_ref.bit_generator.state == r_fast.bit_generator.state


def check_same_simulation(a, b) -> None:
    assert (a.reason, a.steps) == (b.reason, b.steps)
    assert np.array_equal(a.trail, b.trail) and a.trail.dtype == b.trail.dtype
    assert np.array_equal(a.leader, b.leader)
    assert np.array_equal(a.visited, b.visited)
    assert np.array_equal(a.frame_steps, b.frame_steps) and a.frame_steps.dtype == b.frame_steps.dtype
    assert (a.frames is None) == (b.frames is None)
    if a.frames is not None:
        assert a.frames.dtype == b.frames.dtype and np.array_equal(a.frames, b.frames)
    assert same_state(a.final, b.final)


@given(worlds(), st.integers(0, 2**32 - 1), st.sampled_from(["all", "every:1", "every:4", "leader", "none"]),
       st.booleans(), st.sampled_from([1, 2]))
def test_fast_simulate_is_the_reference_simulate(case, seed, record, with_mask, threads):
    problem, world, params, cells = case
    init = init_swarm(cells, world, params, np.random.default_rng(seed))
    rec = Recording.parse(record)
    mask = problem.goal_mask() if with_mask else None
    seen = {"reference": [], "fast": []}
    prog = {"reference": [], "fast": []}
    sims, rngs = {}, {}
    for name in ("reference", "fast"):
        rngs[name] = np.random.default_rng(seed)
        with swarm_threads(threads):
            sims[name] = simulate(world, init, params, rngs[name], step_limit=problem.step_limit,
                                  at_goal=problem.at_goal, recording=rec, engine=name,
                                  goal_mask=mask if name == "fast" else None,
                                  on_step=seen[name].append if seed % 2 else None, progress=prog[name].append)
    check_same_simulation(sims["reference"], sims["fast"])
    assert prog["reference"] == prog["fast"]
    assert len(seen["reference"]) == len(seen["fast"])
    assert all(same_state(a, b) for a, b in zip(seen["reference"], seen["fast"]))
    assert rngs["reference"].bit_generator.state == rngs["fast"].bit_generator.state
    # every step of the fast engine obeys the motion rules
    frames = sims["fast"].frames
    if rec.mode == "all":
        blocked = problem.grid.blocked
        for k in range(1, len(frames)):
            assert check_transition(blocked, frames[k - 1], frames[k]) == [], f"step {k}"


@pytest.mark.parametrize("threads", [1, 2])
@pytest.mark.parametrize("robots, rounds", [(150, 3), (200, 8), (90, 1)])
def test_dense_crowds_with_many_rounds(robots, rounds, threads):
    # a packed crowd in a narrow room: most robots wait, lose claims and retry in later rounds
    blocked = np.zeros((18, 40), bool)
    blocked[:, 20] = True
    blocked[8:10, 20] = False  # one door
    problem = problem_from_blocked(blocked, (5, 9), (35, 9), goal_tolerance=0.0, step_limit=150)
    params = SwarmParams(robots=robots, rounds=rounds, v_max=3.0)
    for field in ("geodesic", "ring"):
        a = get_planner("pso", swarm=params, field=field, engine="reference").plan(problem, np.random.default_rng(4))
        with swarm_threads(threads):
            b = get_planner("pso", swarm=params, field=field, engine="fast").plan(problem, np.random.default_rng(4))
        assert np.array_equal(a.frames, b.frames) and np.array_equal(a.path, b.path) and a.steps == b.steps
        for k in range(1, len(b.frames)):
            assert check_transition(blocked, b.frames[k - 1], b.frames[k]) == []


def test_other_bit_generator_gives_the_same_run():
    problem = problem_from_blocked(np.zeros((12, 12), bool), (1, 1), (10, 10), step_limit=40)
    planner_ref = get_planner("pso", swarm=SwarmParams(robots=25), engine="reference")
    planner_fast = get_planner("pso", swarm=SwarmParams(robots=25), engine="fast")
    a = planner_ref.plan(problem, np.random.Generator(np.random.MT19937(3)))
    b = planner_fast.plan(problem, np.random.Generator(np.random.MT19937(3)))
    assert np.array_equal(a.frames, b.frames) and a.steps == b.steps


def test_small_frame_buffer_and_blocks(monkeypatch):
    # frames flushed many times and blocks shorter than the run: still the same run
    import swarmpath.swarm.simulate as sim

    monkeypatch.setattr(sim, "FRAME_BUFFER_BYTES", 1)
    monkeypatch.setattr(sim, "BLOCK_STEPS", 7)
    problem = problem_from_blocked(np.zeros((16, 16), bool), (1, 1), (14, 14), goal_tolerance=0, step_limit=90)
    params = SwarmParams(robots=20)
    a = get_planner("pso", swarm=params, engine="reference").plan(problem, np.random.default_rng(1))
    b = get_planner("pso", swarm=params, engine="fast").plan(problem, np.random.default_rng(1))
    assert np.array_equal(a.frames, b.frames) and np.array_equal(a.frame_steps, b.frame_steps)


def test_unknown_engine():
    with pytest.raises(InputError, match="engine"):
        get_planner("pso", engine="warp")
    problem = problem_from_blocked(np.zeros((4, 4), bool), (0, 0), (3, 3))
    world = Arena2D.create(np.zeros((4, 4)), np.zeros((4, 4), bool), (3, 3))
    init = init_swarm(np.array([[0, 0]]), world, SwarmParams(robots=1), np.random.default_rng(0))
    with pytest.raises(InputError, match="engine"):
        simulate(world, init, SwarmParams(robots=1), np.random.default_rng(0), step_limit=3,
                 at_goal=problem.at_goal, engine="warp")


@given(st.integers(1, 30), st.integers(1, 30), st.integers(0, 40), st.integers(0, 40),
       st.sampled_from([0.0, 0.5, 1.0, 1.5, 2 ** 0.5, 2.0, 3.3, 50.0]))
def test_goal_mask_is_at_goal_on_every_cell(w, h, x, y, tol):
    problem = problem_from_blocked(np.zeros((h, w), bool), (0, 0), (min(x, w - 1), min(y, h - 1)),
                                   goal_tolerance=tol)
    mask = problem.goal_mask()
    ref = np.array([[problem.at_goal((i, j)) for i in range(w)] for j in range(h)])
    assert np.array_equal(mask, ref)


# --- fields -----------------------------------------------------------------------------


@pytest.mark.parametrize("spacing, power", [(1.0, 1e5), (2.5, 77.0)])
def test_fused_field_kernels_are_the_numpy_fields(spacing, power, monkeypatch):
    monkeypatch.setattr(krows, "PARALLEL_CELLS", 64)  # split between threads even here
    rng = np.random.default_rng(2)
    blocked = rng.random((41, 57)) < 0.25
    start = np.zeros_like(blocked)
    start[1:4, 1:4] = True
    goal = np.zeros_like(blocked)
    goal[30:33, 40:44] = True
    grid = make_grid(blocked, start, goal, values=MatrixValues(vicinity_depth=1))
    params = FieldParams(source_power=power, ring_spacing=spacing)
    ring = kfields.ring_field(grid.matrix, grid.goal_cell, power, spacing)
    assert np.array_equal(ring, ring_field_reference(grid, params))
    dist = geodesic_distance(grid.blocked, grid.goal_cell)
    geo = kfields.geodesic_field(dist, grid.goal, grid.blocked, power, grid.values.goal, grid.values.obstacle)
    assert np.array_equal(geo, geodesic_field_reference(grid, params))


@given(st.integers(1, 40), st.integers(1, 40), st.data(), st.floats(1.0, 12.0), st.floats(0.5, 1e6))
def test_ring_kernel_is_the_numpy_ring_field(w, h, data, spacing, power):
    # the ring power table and the d / 1.0 shortcut give the formula's floats exactly
    gx, gy = data.draw(st.integers(0, w - 1)), data.draw(st.integers(0, h - 1))
    blocked = np.asarray(data.draw(st.lists(st.booleans(), min_size=w * h, max_size=w * h)), bool).reshape(h, w)
    blocked[gy, gx] = False
    goal = np.zeros((h, w), bool)
    goal[gy, gx] = True
    grid = make_grid(blocked, np.zeros((h, w), bool), goal)
    spacing = data.draw(st.sampled_from([1.0, spacing]))
    ring = kfields.ring_field(grid.matrix, grid.goal_cell, power, spacing)
    assert np.array_equal(ring, ring_field_reference(grid, FieldParams(source_power=power, ring_spacing=spacing)))


# --- threads ------------------------------------------------------------------------


@njit(nogil=True)
def _count_in_turns(tid, nt, bar, seen, rounds):
    bad = 0
    for r in range(rounds):
        seen[tid] = r
        ksync.barrier(bar, nt)
        for t in range(nt):  # every thread wrote this round's value before anyone passed
            if seen[t] != r:
                bad += 1
        ksync.barrier(bar, nt)
    return bad


@pytest.mark.parametrize("nt", [2, 3])
def test_barrier_lets_no_thread_pass_early(nt):
    bar = np.zeros(16, dtype=np.int64)
    seen = np.full(nt, -1, dtype=np.int64)
    bad = [0] * nt

    def run(t):
        bad[t] = _count_in_turns(t, nt, bar, seen, 20_000)

    threads = [threading.Thread(target=run, args=(t,)) for t in range(1, nt)]
    for t in threads:
        t.start()
    run(0)
    for t in threads:
        t.join()
    assert bad == [0] * nt and bar[0] == 0 and bar[8] == 2 * 20_000


def test_big_swarm_steps_on_threads_and_gives_the_one_thread_run():
    # a crowd above PARALLEL_ROBOTS: the default uses the cores; 1, 2 and 3 threads agree
    n = fastswarm.PARALLEL_ROBOTS + 500
    blocked = np.zeros((160, 160), bool)
    blocked[40:120:8, 20:140] = True
    problem = problem_from_blocked(blocked, (3, 3), (150, 150), step_limit=40)
    power, guide = build_guided_field(problem.grid, "geodesic")
    world = Arena2D.create(power, blocked, problem.grid.goal_cell, guide)
    params = SwarmParams(robots=n)
    cells = formation(~blocked, (3, 3), n, blocked)
    runs = []
    for threads in (1, 2, 3, None):
        init = init_swarm(cells, world, params, np.random.default_rng(1))
        fast = fastswarm.FastSwarm(world, init, params, threads=threads)
        trail = np.zeros((40, 2), dtype=np.int64)
        leaders = np.zeros(40, dtype=np.int64)
        fast.advance(np.random.default_rng(2), 40, trail=trail, leaders=leaders)
        runs.append((fast.state(), trail, leaders))
    for state, trail, leaders in runs[1:]:
        assert same_state(state, runs[0][0])
        assert np.array_equal(trail, runs[0][1]) and np.array_equal(leaders, runs[0][2])
    assert fastswarm.swarm_threads(n) == min(2, os.cpu_count() or 1) or "SWARMPATH_THREADS" in os.environ
    assert fastswarm.swarm_threads(30) == 1 or "SWARMPATH_THREADS" in os.environ


def test_runs_sharing_the_cores_step_on_one_thread(monkeypatch):
    # bench workers and Dask tasks wrap each row so that their swarms do not spin on each other
    monkeypatch.delenv("SWARMPATH_THREADS", raising=False)
    big = fastswarm.PARALLEL_ROBOTS
    outside = fastswarm.swarm_threads(big)
    with fastswarm.one_thread_per_run():
        assert fastswarm.swarm_threads(big) == 1
        seen = []
        t = threading.Thread(target=lambda: seen.append(fastswarm.swarm_threads(big)))  # per thread
        t.start()
        t.join()
        assert seen == [outside]
    assert fastswarm.swarm_threads(big) == outside == min(2, krows._threads())
    monkeypatch.setenv("SWARMPATH_THREADS", "3")
    assert fastswarm.swarm_threads(10) == 3


def test_switching_kernels_between_blocks_gives_the_same_run(monkeypatch):
    # the default thread count measures threads against one thread in short blocks within a call;
    # the blocks must join up exactly: trail, leaders, frames, visited cells, the stop at the goal
    monkeypatch.delenv("SWARMPATH_THREADS", raising=False)
    monkeypatch.setattr(fastswarm, "swarm_threads", lambda n: 2)
    monkeypatch.setattr(fastswarm.FastSwarm, "PROBE_STEPS", 2)
    monkeypatch.setattr(fastswarm.FastSwarm, "PROBE_EVERY", 7)
    monkeypatch.setattr(fastswarm.FastSwarm, "PROBE_FIRST", 5)
    n = 300
    blocked = np.zeros((60, 60), bool)
    blocked[20:40, 30] = True
    problem = problem_from_blocked(blocked, (3, 3), (56, 56), goal_tolerance=0.0, step_limit=200)
    power, guide = build_guided_field(problem.grid, "geodesic")
    world = Arena2D.create(power, blocked, problem.grid.goal_cell, guide)
    params = SwarmParams(robots=n)
    cells = formation(~blocked, (3, 3), n, blocked)
    goal = problem.goal_mask().view(np.int8)
    out = []
    for threads in (1, None):
        fast = fastswarm.FastSwarm(world, init_swarm(cells, world, params, np.random.default_rng(3)), params,
                                threads=threads)
        trail = np.zeros((200, 2), dtype=np.int64)
        leaders = np.zeros(200, dtype=np.int64)
        frames = np.zeros((80, n, 2), dtype=np.int32)
        visited = np.zeros(blocked.shape, dtype=bool)
        steps, status, nf = fast.advance(np.random.default_rng(4), 200, trail=trail, leaders=leaders,
                                         goal_status=goal, visited=visited, frames=frames, frame_every=3)
        out.append((steps, status, nf, trail[:steps].copy(), leaders[:steps].copy(), frames[:nf].copy(), visited,
                    fast.state()))
    (s1, st1, nf1, t1, l1, f1, v1, a), (s2, st2, nf2, t2, l2, f2, v2, b) = out
    assert (s1, st1, nf1) == (s2, st2, nf2) and st1 == fastswarm.GOAL and s1 > 20
    assert np.array_equal(t1, t2) and np.array_equal(l1, l2) and np.array_equal(f1, f2) and np.array_equal(v1, v2)
    assert same_state(a, b)


@given(worlds(), st.integers(0, 2**32 - 1), st.sampled_from([1, 2]))
def test_robot_map_and_wait_grid_follow_the_robots(case, seed, threads):
    # the decisions read the robots' cells from the padded byte map, the wake-ups the wait grid:
    # after every block both must describe the robots where they are, whichever kernel ran
    problem, world, params, cells = case
    fast = fastswarm.FastSwarm(world, init_swarm(cells, world, params, np.random.default_rng(seed)), params,
                            threads=threads)
    h, w = problem.grid.blocked.shape
    for _ in range(3):
        trail = np.zeros((7, 2), dtype=np.int64)
        fast.advance(np.random.default_rng(seed + 1), 7, trail=trail, leaders=np.zeros(7, dtype=np.int64))
        assert np.array_equal(fast.rmap[1:-1, 1:-1] == 1, fast.occupancy >= 0)
        assert fast.rmap.sum() == len(cells) and fast.rmap.shape == (h + 2, w + 2)
        # a wait entry sits only under a robot (robots clear theirs when they leave)
        assert (fast.occupancy[fast.wgrid != 0] >= 0).all()


# --- the swarm kernels' named state -------------------------------------------------------------


def test_swarm_encodings_round_trip():
    # a claim is below EMPTY and every robot index, the least claim the lowest index; a wait
    # entry counts only in the step of its key, for exactly the moves it names
    from swarmpath.kernels import swarm_state as ss

    n = 1000
    codes = [ss.claim_code(i, n) for i in (0, 1, n - 1)]
    assert codes == [-n - 2, -n - 1, -3] and max(codes) < ss.EMPTY < 0
    for stamp in (1, 2, 2**23 - 1, 2**23 + 3, 2**40 + 5):
        key = ss.wait_key(stamp)
        assert key >= 0 and key & 0xFF == 0
        for better in (0b10, 0b110000000, 0b111111110):
            entry = ss.wait_entry(key, better)
            for m in range(1, 9):
                assert ss.waits_for(entry, key, m) == bool(better >> m & 1)
                assert not ss.waits_for(entry, ss.wait_key(stamp + 1), m)


@pytest.mark.parametrize("threads", [1, 2, 3])
def test_a_lone_leader_moves_on_any_number_of_threads(threads):
    # a swarm of one is all leader: its move is the whole step (the threaded kernel once
    # lost the stores of the inlined move: see kernels/swarm_draws.py)
    blocked = np.zeros((3, 3), bool)
    problem = problem_from_blocked(blocked, (2, 1), (2, 2))
    power, _ = build_guided_field(problem.grid, "ring")
    world = Arena2D.create(power, blocked, problem.grid.goal_cell)
    params = SwarmParams(robots=1, inertia=0.0, v_max=1.0, init_speed=0.0, rounds=1)
    init = init_swarm(np.array([[2, 1]]), world, params, np.random.default_rng(0))
    ref = step(init, world, params, np.random.default_rng(1))
    fast = fastswarm.fast_step(init, world, params, np.random.default_rng(1), threads=threads)
    assert same_state(ref, fast) and fast.positions.tolist() == [[2, 2]]


def test_both_kernels_leave_the_same_state():
    # what persists between steps (robots, grids, stamps, scalars) is the same whichever kernel
    # ran, so that a call may switch kernels at any step boundary
    n = 400
    blocked = np.zeros((50, 50), bool)
    blocked[10:40, 25] = True
    problem = problem_from_blocked(blocked, (3, 3), (46, 46))
    power, guide = build_guided_field(problem.grid, "geodesic")
    world = Arena2D.create(power, blocked, problem.grid.goal_cell, guide)
    params = SwarmParams(robots=n, rounds=4)
    cells = formation(~blocked, (3, 3), n, blocked)
    engines = []
    for threads in (1, 2):
        fast = fastswarm.FastSwarm(world, init_swarm(cells, world, params, np.random.default_rng(5)), params,
                                   threads=threads)
        fast.advance(np.random.default_rng(6), 30, trail=np.zeros((30, 2), dtype=np.int64),
                     leaders=np.zeros(30, dtype=np.int64))
        engines.append(fast)
    a, b = (f.arrays for f in engines)
    for name in ("pos", "vel", "pbest", "pbp", "pnow", "occ", "rmap", "wgrid", "src", "moved", "taken",
                 "scalars"):
        assert np.array_equal(getattr(a, name), getattr(b, name)), name
    assert engines[0].steps == engines[1].steps == 30 and engines[0].leader == engines[1].leader
