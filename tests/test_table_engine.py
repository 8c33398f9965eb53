"""One step for every dimension: the table step against the 2D reference, the compiled table step
against the table step in 2D and 3D, and the legal bits of any dimension against both references."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from test_engine import check_same_simulation, same_state, worlds

from swarmpath.errors import InputError
from swarmpath.kernels import table_swarm as kts
from swarmpath.kernels.grids import legal_bits_any
from swarmpath.planners import get_planner
from swarmpath.problem import problem_from_blocked
from swarmpath.swarm.motion import check_transition, legal_move_bits_reference
from swarmpath.swarm.simulate import Recording, simulate
from swarmpath.swarm.state import init_swarm
from swarmpath.swarm.table import TableWorld, draws, table_step
from swarmpath.swarm.table_engine import TableEngine
from swarmpath.swarm.motion import legal_move_bits_reference as legal_move_bits3_reference


@given(st.integers(0, 2**32 - 1), st.integers(2, 3), st.floats(0.0, 0.6))
def test_legal_bits_of_any_dimension(seed, dim, density):
    rng = np.random.default_rng(seed)
    shape = tuple(int(v) for v in rng.integers(1, 8, size=dim))
    blocked = rng.random(shape) < density
    bits = legal_bits_any(blocked)
    ref = legal_move_bits_reference(blocked) if dim == 2 else legal_move_bits3_reference(blocked)
    assert bits.dtype == ref.dtype and np.array_equal(bits, ref)


@settings(max_examples=60, deadline=None)
@given(worlds(), st.integers(0, 2**32 - 1))
def test_compiled_table_step_is_the_reference_on_grids(case, seed):
    """The compiled step of any dimension is, on a grid, the reference step bit for bit."""
    problem, world, params, cells = case
    init = init_swarm(cells, world, params, np.random.default_rng(seed))
    table = TableWorld.of_arena(world)
    fast = TableEngine(table, init.positions)
    r_table = np.random.default_rng(seed + 1)
    slow = compiled = init
    for _ in range(min(problem.step_limit, 30)):
        u, r = draws(r_table, len(cells), 2)
        slow = table_step(slow, table, params, u, r)
        compiled = fast.step(compiled, params, u, r)
        assert same_state(slow, compiled)
    # the bits the kernel worked out, cell by cell, are the grid's
    kept = fast.kernel.legal
    known = kept != kts.UNKNOWN
    assert known.any() and np.array_equal(kept[known], world.legal.reshape(-1)[known])


@settings(max_examples=30, deadline=None)
@given(worlds(), st.integers(0, 2**32 - 1), st.sampled_from(["all", "every:3", "none"]))
def test_table_engine_runs_the_2d_loop(case, seed, record):
    """``engine="table"`` in the 2D loop gives the optimised engine's run."""
    problem, world, params, cells = case
    init = init_swarm(cells, world, params, np.random.default_rng(seed))
    sims = [simulate(world, init, params, np.random.default_rng(seed), step_limit=problem.step_limit,
                     at_goal=problem.at_goal, recording=Recording.parse(record), engine=name)
            for name in ("fast", "table")]
    check_same_simulation(*sims)


def test_table_engine_in_a_packed_room():
    """A crowd at a door (many claims lost and retried): the planner with the table engine gives the
    optimised engine's frames and path, every step legal."""
    blocked = np.zeros((18, 40), bool)
    blocked[:, 20] = True
    blocked[8:10, 20] = False
    problem = problem_from_blocked(blocked, (5, 9), (35, 9), goal_tolerance=0.0, step_limit=120)
    from swarmpath.swarm.params import SwarmParams

    params = SwarmParams(robots=150, rounds=4, v_max=3.0)
    for field in ("geodesic", "ring"):
        a = get_planner("pso", swarm=params, field=field, engine="fast").plan(problem, np.random.default_rng(4))
        b = get_planner("pso", swarm=params, field=field, engine="table").plan(problem, np.random.default_rng(4))
        assert np.array_equal(a.frames, b.frames) and np.array_equal(a.path, b.path) and a.steps == b.steps
        for k in range(1, len(b.frames)):
            assert check_transition(blocked, b.frames[k - 1], b.frames[k]) == []


def test_sensing_swarm_names_its_engines():
    from swarmpath.swarm.local import LocalSwarm

    problem = problem_from_blocked(np.zeros((6, 6), bool), (0, 0), (5, 5))
    with pytest.raises(InputError, match="fast, reference"):
        LocalSwarm(problem, np.array([[0, 0]]), get_planner("pso").swarm, np.random.default_rng(0), engine="table")
