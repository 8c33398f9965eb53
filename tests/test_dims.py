"""What holds in every dimension: one Grid, Problem, planner contract, run and motion rules for 2D and 3D."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from swarmpath.cells import move_index, move_table
from swarmpath.errors import InputError
from swarmpath.kernels.grids import legal_move_bits
from swarmpath.planners import get_spec, specs
from swarmpath.planners.contract import check_documents, result_document, trajectory_arrays
from swarmpath.planners.solve import solve
from swarmpath.problem import problem_from_blocked
from swarmpath.run import run
from swarmpath.swarm.motion import check_transition, legal_move_bits_reference

DIMS = (2, 3)


def open_world(dims: int, side: int = 7) -> np.ndarray:
    """A small world with a wall across it and one gap (so no straight line reaches the goal)."""
    b = np.zeros((side,) * dims, dtype=bool)
    b[(slice(None),) * (dims - 1) + (side // 2,)] = True  # the plane x = side // 2
    b[(1,) * (dims - 1) + (side // 2,)] = False  # one gap
    return b


def corner(dims: int, value: int) -> tuple[int, ...]:
    return (value,) * dims


@pytest.mark.parametrize("dims", DIMS)
def test_the_grid_and_the_problem_say_their_dimension(dims):
    b = open_world(dims)
    p = problem_from_blocked(b, corner(dims, 0), corner(dims, 6), goal_tolerance=0.0)
    assert p.dims == p.grid.dims == dims and p.grid.size == (7,) * dims
    assert p.grid.unit == ("voxel" if dims == 3 else "cell")
    assert math.isclose(p.grid.diagonal, 7 * math.sqrt(dims))
    assert p.reachable and p.at_goal(corner(dims, 6)) and not p.at_goal(corner(dims, 5))
    assert p.goal_mask().sum() == 1 and p.goal_mask()[corner(dims, 6)]


@settings(max_examples=25, deadline=None)
@given(dims=st.sampled_from(DIMS), seed=st.integers(0, 10_000), tolerance=st.floats(0, 4))
def test_the_goal_mask_is_at_goal_on_every_cell(dims, seed, tolerance):
    rng = np.random.default_rng(seed)
    b = rng.random((5,) * dims) < 0.2
    b[corner(dims, 0)] = b[corner(dims, 4)] = False
    p = problem_from_blocked(b, corner(dims, 0), corner(dims, 4), goal_tolerance=tolerance, check_reachable=False)
    mask = p.goal_mask()
    for cell in np.argwhere(np.ones_like(b)):
        assert mask[tuple(cell)] == p.at_goal(tuple(int(v) for v in cell[::-1]))


@settings(max_examples=25, deadline=None)
@given(dims=st.sampled_from(DIMS), seed=st.integers(0, 10_000), tolerance=st.sampled_from([0.0, 0.5, 1.0, 2.5]))
def test_the_cells_of_the_goal_disc_are_those_of_its_mask(dims, seed, tolerance):
    from swarmpath.problem import disc_cells, disc_mask

    rng = np.random.default_rng(seed)
    shape = tuple(int(v) for v in rng.integers(1, 9, dims))
    centre = tuple(int(rng.integers(n)) for n in shape[::-1])
    cells = disc_cells(shape, centre, tolerance)
    assert all(c.dtype == np.int64 for c in cells)
    assert [c.tolist() for c in cells] == [c.tolist() for c in np.nonzero(disc_mask(shape, centre, tolerance))]


@settings(max_examples=25, deadline=None)
@given(dims=st.sampled_from(DIMS), seed=st.integers(0, 10_000))
def test_the_legal_moves_are_the_motion_rules(dims, seed):
    """A move the legal bits allow passes the motion rules' checker, and one they refuse does not."""
    rng = np.random.default_rng(seed)
    b = rng.random((4,) * dims) < 0.3
    bits = legal_move_bits(b)
    assert np.array_equal(bits, legal_move_bits_reference(b))
    moves = move_table(dims)[0]
    free = np.argwhere(~b)
    if not len(free):
        return
    here = tuple(int(v) for v in free[rng.integers(len(free))][::-1])  # (x, y[, z])
    for m, d in enumerate(moves.tolist()):
        there = tuple(h + v for h, v in zip(here, d))
        ok = bool(int(bits[here[::-1]]) >> m & 1)
        broken = check_transition(b, np.array([here]), np.array([there]))
        assert ok == (not broken), (here, there, broken)
        assert move_index(d) == m


@pytest.mark.parametrize("dims", DIMS)
def test_bad_cells_are_one_clear_error_naming_the_field(dims):
    b = open_world(dims)
    word = "voxel" if dims == 3 else "cell"
    with pytest.raises(InputError, match=f"{word} .* is outside the") as e:
        problem_from_blocked(b, corner(dims, 9), corner(dims, 6))
    assert e.value.field == "start"
    wall = (3,) + (0,) * (dims - 1)
    with pytest.raises(InputError, match=f"is blocked; choose a free {word}") as e:
        problem_from_blocked(b, corner(dims, 0), wall)
    assert e.value.field == "goal"
    with pytest.raises(InputError, match="expected a"):
        problem_from_blocked(b, (0,) * (dims + 1), corner(dims, 6))


def plans_in(dims: int) -> list[str]:
    return [s.name for s in specs() if dims in s.dims]


@pytest.mark.parametrize("dims,name", [(d, n) for d in DIMS for n in plans_in(d)])
def test_every_planner_plans_legally_and_deterministically_in_each_dimension_it_declares(dims, name):
    b = open_world(dims)
    p = problem_from_blocked(b, corner(dims, 0), corner(dims, 6), goal_tolerance=0.0)
    spec = get_spec(name)
    opts = spec.parse({"robots": 4} if spec.agents_option == "robots" else {})
    a = solve(p, name, opts, rng=3)
    again = solve(p, name, opts, rng=3)
    assert a.dims == dims and a.path.shape[1] == dims and a.start == p.start_point
    assert np.array_equal(a.path, again.path) and np.array_equal(a.trail, again.trail)
    for before, after in zip(a.path[:-1], a.path[1:]):
        assert not check_transition(b, before[None], after[None])
    if a.success:
        assert p.at_goal(a.path[-1]) and a.path_length >= p.start_distance - 1e-9
    doc = json.loads(json.dumps(result_document(p, a, seed=3, wall_time_s=0.0)))
    arrays = trajectory_arrays(p, a)
    assert check_documents(doc, arrays, p) == [] and doc["dims"] == dims


@pytest.mark.parametrize("dims", DIMS)
def test_a_run_writes_one_contract_in_both_dimensions(dims, tmp_path):
    b = open_world(dims)
    if dims == 3:
        from swarmpath.world.maps import write_voxels

        src = write_voxels(tmp_path / "w.3dmap", b)
    else:
        from swarmpath.world.maps import write_movingai

        src = write_movingai(tmp_path / "w.map", b)
    out = run(src, out=tmp_path / "out", planner="astar", start=corner(dims, 0), goal=corner(dims, 6),
              goal_tolerance=0.0, figures=False)
    doc = json.loads((tmp_path / "out" / "result.json").read_text())
    with np.load(tmp_path / "out" / "trajectory.npz") as z:
        arrays = {k: z[k] for k in z.files}
    assert doc["dims"] == dims and doc["success"] and len(doc["path"][0]) == dims
    assert arrays["positions"].shape[2] == dims and arrays["blocked"].shape == b.shape
    assert check_documents(doc, arrays, out.problem) == []
    assert ("depth" in doc["grid"]) == (dims == 3)
