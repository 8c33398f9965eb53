"""The conformance suite every registered planner must pass."""

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from swarmpath.errors import InputError, PlannerNotFoundError, UnreachableGoalError
from swarmpath.path import is_valid_path
from swarmpath.planners import PLANNERS, Planner, check_planner, get_planner, get_spec, make_planner
from swarmpath.problem import problem_from_blocked


def corridor_problem(tol=0.0):
    blocked = np.zeros((12, 20), bool)
    blocked[2:10, 8] = True
    blocked[0:6, 14] = True
    return problem_from_blocked(blocked, (2, 6), (18, 3), goal_tolerance=tol)


@pytest.fixture(params=sorted(PLANNERS))
def name(request):
    return request.param


def test_follows_the_protocol(name):
    planner = get_planner(name)
    assert isinstance(planner, Planner) and planner.name == name


def test_solves_with_a_valid_path_from_start_to_goal(name):
    p = corridor_problem()
    res = get_planner(name).plan(p, np.random.default_rng(0))
    assert res.status == "solved" and res.success and res.reason == "goal"
    assert is_valid_path(res.path, p.grid.blocked)
    assert tuple(res.path[0]) == p.start_cell and tuple(res.path[-1]) == p.goal_cell
    assert res.path_length >= p.goal_distance[p.start_cell[1], p.start_cell[0]] - 1e-9


def test_deterministic_under_a_seed(name):
    p = corridor_problem(tol=2.0)
    a = get_planner(name).plan(p, np.random.default_rng(5))
    b = get_planner(name).plan(p, np.random.default_rng(5))
    assert (a.path == b.path).all() and a.steps == b.steps and (a.trail == b.trail).all()


def test_approximate_when_out_of_steps(name):
    blocked = np.zeros((10, 40), bool)
    p = problem_from_blocked(blocked, (1, 5), (38, 5), goal_tolerance=0, step_limit=5)
    res = get_planner(name).plan(p, np.random.default_rng(0))
    assert res.status == "approximate" and res.reason == "step_limit" and not res.success
    assert is_valid_path(res.path, blocked)


def test_impossible_problem_is_a_clear_error():
    blocked = np.zeros((5, 9), bool)
    blocked[:, 4] = True
    with pytest.raises(UnreachableGoalError, match="cannot be reached"):
        problem_from_blocked(blocked, (0, 0), (8, 4))


def test_unknown_planner():
    with pytest.raises(PlannerNotFoundError, match="allowed: pso"):
        get_planner("ants")


def test_passes_the_public_checker(name):
    report = check_planner(name)
    assert report.ok and len(report.checked) >= 6, str(report)


def test_options_are_declared_once_with_a_schema(name):
    spec = get_spec(name)
    schema = spec.options.json_schema()
    assert set(schema["properties"]) == set(spec.options.model_fields)
    for key, prop in schema["properties"].items():
        assert "default" in prop and prop.get("description"), key


def test_an_unknown_option_names_the_planner_and_what_it_allows(name):
    with pytest.raises(InputError, match=f"planner {name!r} has no option 'wings'; its options: ") as e:
        make_planner(name, {"wings": 2})
    assert e.value.field == "wings"


def test_pso_options_are_validated_with_their_ranges():
    with pytest.raises(InputError, match=r"must be in \[1, 4\], got 9") as e:
        make_planner("pso", {"c1": 9})
    assert e.value.field == "c1" and e.value.source == "planner pso"
    with pytest.raises(InputError, match="unknown field 'magnetic'; allowed: ring, geodesic"):
        make_planner("pso", {"field": "magnetic"})
    assert make_planner("pso", {"robots": "12", "field": "ring"}).swarm.robots == 12  # text from a CLI converts


@given(st.integers(0, 80), st.sampled_from(["all", "leader", "none", "every:1", "every:3", "every:50"]))
def test_a_walked_path_keeps_the_frames_its_recording_keeps(moves, mode):
    from swarmpath.planners import AgentRecord
    from swarmpath.swarm.simulate import Recording

    path = np.random.default_rng(moves).integers(0, 40, size=(moves + 1, 2))
    rec = Recording.parse(mode)
    walk = AgentRecord.walk(path, rec)
    keep = [s for s in range(moves + 1) if rec.keeps(s, s == moves)] if rec.mode in ("all", "every") else []
    assert walk.frame_steps.tolist() == keep and np.array_equal(walk.trail, path)
    assert (walk.frames is None) if not keep else np.array_equal(walk.frames[:, 0], path[keep])


def test_each_planner_declares_its_dimensions_and_the_3d_list_is_the_registrys(capsys):
    import json

    from swarmpath.cli import main
    from swarmpath.planners.solve import dims_planners

    assert main(["planners", "--json"]) == 0
    listed = {d["name"]: d["dims"] for d in json.loads(capsys.readouterr().out)}
    assert all(2 in dims for dims in listed.values())
    assert dims_planners(3) == [name for name, dims in listed.items() if 3 in dims]
    assert {"pso", "astar", "apf"} <= set(dims_planners(3))


def test_a_planner_registered_in_3d_plans_in_voxel_worlds():
    from dataclasses import replace

    from swarmpath.planners import register, unregister
    from swarmpath.planners.registry import register_3d
    from swarmpath.planners.base import failed
    from swarmpath.planners.solve import check_dims, solve
    from swarmpath.problem import problem_from_blocked

    spec = get_spec("astar")
    toy = register(replace(spec, name="toy-3d", plan3d=None))
    try:
        with pytest.raises(InputError, match="has no 3D form"):
            check_dims("toy-3d", 3)
        seen = []
        problem = problem_from_blocked(np.zeros((3, 3, 3), bool), (0, 0, 0), (2, 2, 2), goal_tolerance=0.0)

        def plan3d(problem, options, rng, **kw):
            seen.append(problem)
            return failed("toy-3d", problem, "unreachable")

        register_3d("toy-3d", plan3d)
        assert 3 in get_spec("toy-3d").dims
        res = solve(problem, "toy-3d", toy.parse({}), rng=0)
        assert res.planner == "toy-3d" and res.dims == 3 and seen and seen[0].dims == 3
    finally:
        unregister("toy-3d")


# --------------------------------------------------------------------------- the checker in both dimensions

def test_the_checker_plans_in_every_dimension_the_planner_declares(name):
    spec = get_spec(name)
    report = check_planner(name)
    in_3d = [c for c in report.checked if c.startswith("3D ")]
    assert report.ok, str(report)
    assert "an undeclared option" in report.checked
    if 3 in spec.dims:
        names = ["3D open box", "3D floor with a hole", "3D cluttered", "3D unreachable goal"]
        assert in_3d == names + ([f"{n} sensing 2 los" for n in names] if spec.senses3d else [])
    else:
        assert in_3d == ["3D refused (no voxel form)"]


def _break(res, how, calls):
    """``res`` (of astar, 2D or 3D) broken in one way, renamed ``broken``."""
    from dataclasses import replace

    path = np.asarray(res.path)
    if len(path) < 3 and how in ("jump", "start", "short"):  # the walled-in goal's one-cell path
        return replace(res, planner="broken")
    if how == "jump":  # skip a cell: a move of two
        path = np.concatenate([path[:1], path[2:]])
        return replace(res, planner="broken", path=path)
    if how == "start":  # start one cell along
        return replace(res, planner="broken", path=path[1:], start=tuple(int(v) for v in path[1]))
    if how == "short":  # claim the goal from one cell before it
        return replace(res, planner="broken", path=path[:-1], end=tuple(int(v) for v in path[-2]))
    if how == "seed":  # a result that changes from call to call
        calls.append(1)
        return replace(res, planner="broken", reason=res.reason if len(calls) % 2 else "budget")
    if how == "unreachable":  # claims a path through the wall
        return replace(res, planner="broken", status="solved")
    raise AssertionError(how)


@pytest.mark.parametrize("dims", [2, 3])
@pytest.mark.parametrize("how, words", [
    ("jump", "path"), ("start", "start"), ("short", "not at the goal"),
    ("seed", "the same seed gave a different result"), ("unreachable", "unreachable goal: status 'solved'"),
])
def test_the_checker_catches_a_broken_planner_in_either_dimension(dims, how, words):
    from dataclasses import replace

    astar = get_spec("astar")
    calls = []

    class Broken:  # astar, renamed; broken in 2D when dims is 2
        name = "broken"

        def __init__(self, options, hooks):
            self.inner = astar.factory(options, hooks)

        def plan(self, problem, rng):
            res = self.inner.plan(problem, rng)
            return _break(res, how, calls) if dims == 2 else replace(res, planner="broken")

    def plan3d(problem, options, rng, **kw):
        return _break(astar.plan3d(problem, options, rng, **kw), how, calls)

    spec = replace(astar, name="broken", factory=Broken, plan3d=None if dims == 2 else plan3d)
    report = check_planner(spec, raise_errors=False)
    found = [p for p in report.problems if words in p]
    assert found, str(report)
    assert all(p.startswith("3D ") for p in report.problems) == (dims == 3), str(report)

