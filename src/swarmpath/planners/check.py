"""``check_planner``: whether a planner honours the contract, in the spirit of Gymnasium's ``check_env``.

On a few small generated problems (an open room, a wall with one gap, a
cluttered grid, a start zone, a walled-in goal) it checks that:

* the options declaration is sound: every option has a default and help
  text, the defaults build, and the options round-trip through their JSON
  Schema and their JSON form;
* the planner follows the protocol (a ``name``, ``plan(problem, rng)``
  returning a :class:`~swarmpath.planners.base.PlanResult` of a known status);
* every path is valid under the motion rules (one cell a step, free cells,
  no corner cut) and starts at the start; a solved path ends at the goal and
  is no shorter than the optimal length;
* the agents' record (or the walk of the path) obeys every motion rule at
  every step (:func:`swarmpath.swarm.motion.check_transition`), and the
  leader's recorded cell is the trail;
* the same seed gives the same result;
* an unreachable goal gives status ``failed``;
* ``result.json`` and ``trajectory.npz`` written from the result and read back
  satisfy :func:`swarmpath.planners.contract.check_documents`;
* an option it does not declare is refused with an
  :class:`~swarmpath.errors.InputError` naming it.

A planner whose ``dims`` hold 3 (a voxel form, :func:`~swarmpath.planners.registry.register_3d`)
is checked the same way on small voxel problems (:func:`check_problems3`: an open box, a floor
with one hole, a cluttered volume, a walled-in goal): every path is a chain of 26-neighbour
moves over free voxels whose box is free (no corner cut, the rules of
:func:`swarmpath.swarm.motion.check_transition`) from the start voxel, a solved one ends at
the goal no shorter than the optimal length (scipy's Dijkstra on the move graph,
:func:`swarmpath.search.oracle.voxel_distance_oracle`), every recorded step obeys the 3D
motion rules, the same seed gives the same result and a walled-in goal gives ``failed``; a
voxel form that senses (:attr:`~swarmpath.planners.registry.PlannerSpec.senses3d`) is checked
on the same problems again with a sensor (:data:`CHECK_SENSOR3`). A planner without one must
refuse a voxel problem with one clear ``InputError``.

It returns a :class:`CheckReport`; with ``raise_errors`` (the default) any
problem raises :class:`PlannerCheckError` listing all of them.
"""

from __future__ import annotations

import json
import tempfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable

import numpy as np

from ..errors import InputError
from ..outputs import write_json, write_npz
from ..stop import NEVER
from ..path import is_valid_path
from ..problem import Problem, problem_from_arena, problem_from_blocked
from ..swarm.motion import check_transition
from ..swarm.simulate import Recording
from ..world.arena import ArenaBuilder
from .base import FAILED, SOLVED, STATUSES, Planner, PlanHooks, PlanResult
from .contract import check_documents, result_document, trajectory_arrays
from .registry import PlannerSpec, get_spec


class PlannerCheckError(AssertionError):
    """A planner broke the contract; the message lists every problem found."""


@dataclass
class CheckReport:
    """What :func:`check_planner` found: ``problems`` (empty when the planner passes) and ``checked``."""

    planner: str
    problems: list[str] = field(default_factory=list)
    checked: list[str] = field(default_factory=list)

    @property
    def ok(self) -> bool:
        return not self.problems

    def __str__(self) -> str:
        head = f"planner {self.planner!r}: {len(self.checked)} checks, {len(self.problems)} problems"
        return "\n".join([head, *(f"  - {p}" for p in self.problems)])


def check_problems() -> dict[str, Problem]:
    """The small problems the checker plans on, by name (all reachable)."""
    open_room = np.zeros((10, 14), dtype=bool)
    wall = np.zeros((12, 20), dtype=bool)
    wall[0:10, 9] = True
    rng = np.random.default_rng(2024)
    clutter = rng.random((16, 16)) < 0.25
    clutter[1, 1] = clutter[14, 14] = False
    clutter[:3, :3] = False
    clutter[-3:, -3:] = False
    arena = ArenaBuilder(24, 16).rectangle(10, 0, 3, 11).start_rect(1, 9, 6, 6).goal_circle(20, 3, 2).build()
    problems = {
        "open room": problem_from_blocked(open_room, (1, 8), (12, 1), goal_tolerance=0.0),
        "wall with a gap": problem_from_blocked(wall, (2, 3), (17, 3), goal_tolerance=0.0),
        "start zone": problem_from_arena(arena, goal_tolerance=1.5),
    }
    try:
        problems["cluttered"] = problem_from_blocked(clutter, (1, 1), (14, 14), goal_tolerance=0.0)
    except Exception:  # pragma: no cover - the fixed seed makes it reachable
        pass
    return problems


def unreachable_problem() -> Problem:
    """A goal walled in (the check that a planner fails clearly)."""
    blocked = np.zeros((9, 15), dtype=bool)
    blocked[2:7, 9] = blocked[2:7, 13] = True
    blocked[2, 9:14] = blocked[6, 9:14] = True
    return problem_from_blocked(blocked, (1, 4), (11, 4), goal_tolerance=0.0, check_reachable=False)


def _resolve(name_or_factory) -> tuple[str, PlannerSpec | None, Callable[[PlanHooks], Planner]]:
    if isinstance(name_or_factory, str):
        spec = get_spec(name_or_factory)
    elif isinstance(name_or_factory, PlannerSpec):
        spec = name_or_factory
    elif isinstance(name_or_factory, Planner) and not isinstance(name_or_factory, type):
        planner = name_or_factory
        return getattr(planner, "name", "?"), None, lambda hooks: planner
    elif callable(name_or_factory):
        made = name_or_factory()
        return getattr(made, "name", "?"), None, lambda hooks: name_or_factory()
    else:
        raise TypeError(f"check_planner takes a planner name, a PlannerSpec, a planner or a factory, "
                        f"got {type(name_or_factory).__name__}")
    return spec.name, spec, lambda hooks: spec.build({}, hooks)


def _check_options(spec: PlannerSpec, report: CheckReport) -> None:
    report.checked.append("options declaration")
    cls = spec.options
    try:
        default = cls()
    except Exception as e:
        report.problems.append(f"the default options do not build: {e}")
        return
    schema = cls.json_schema()
    props = schema.get("properties", {})
    json.dumps(schema)
    if set(props) != set(cls.model_fields):
        report.problems.append(f"the schema's properties {sorted(props)} are not the options {sorted(cls.model_fields)}")
    for name, info in cls.model_fields.items():
        if not (info.description or "").strip():
            report.problems.append(f"option {name!r} has no help text (description)")
        if info.is_required():
            report.problems.append(f"option {name!r} has no default")
        elif "default" not in props.get(name, {}):
            report.problems.append(f"option {name!r} has no default in the schema")
    dumped = default.to_dict()
    again = cls.model_validate(json.loads(json.dumps(dumped)))
    if again != default:
        report.problems.append("the options do not round-trip through JSON")
    from_schema = {k: v["default"] for k, v in props.items() if "default" in v}
    if cls.model_validate(from_schema) != default:
        report.problems.append("the schema's defaults are not the options' defaults")


def _check_result(where: str, problem: Problem, res: Any, report: CheckReport, name: str) -> PlanResult | None:
    if not isinstance(res, PlanResult):
        report.problems.append(f"{where}: plan() returned {type(res).__name__}, not a PlanResult")
        return None
    p = report.problems
    if res.status not in STATUSES:
        p.append(f"{where}: unknown status {res.status!r}")
    if res.planner != name:
        p.append(f"{where}: the result names planner {res.planner!r}, not {name!r}")
    blocked = problem.grid.blocked
    path = np.asarray(res.path)
    if res.status != FAILED or len(path) > 1:
        if not is_valid_path(path, blocked):
            p.append(f"{where}: the path is not a valid path over free cells (one cell a step, no corner cut)")
        elif tuple(path[0]) != tuple(res.start) or tuple(path[-1]) != tuple(res.end):
            p.append(f"{where}: the path does not run from start to end")
    if tuple(res.start) != tuple(problem.start_point):  # one start cell for every planner: lengths compare
        p.append(f"{where}: the start {tuple(res.start)} is not the problem's start cell {problem.start_point}")
    if res.status == SOLVED:
        if not problem.at_goal(path[-1]):
            p.append(f"{where}: solved, but the path ends at {tuple(path[-1])}, not at the goal")
        if problem.knows_distance:  # the shortest path from the start cell into the goal region
            from ..search.geodesic import geodesic_distance

            ys, xs = problem.goal_cells()
            best = float(geodesic_distance(problem.grid.blocked, problem.start_point)[ys, xs].min())
            if res.path_length < best - 1e-9:
                p.append(f"{where}: the path ({res.path_length:.4f}) is shorter than the optimal ({best:.4f})")
    walked = res.with_walk(Recording("all"))
    ag = walked.agents
    if len(ag.trail) != len(ag.leader):
        p.append(f"{where}: trail and leader have different lengths")
    if ag.frames is not None and len(ag.frames):
        frames = np.asarray(ag.frames)
        steps = np.asarray(ag.frame_steps)
        for k in range(1, len(frames)):
            if steps[k] != steps[k - 1] + 1:
                continue
            bad = check_transition(blocked, frames[k - 1], frames[k])
            if bad:
                p.append(f"{where}: step {steps[k]}: {bad[0]}")
                break
        lead = ag.leader[steps]
        if not (frames[np.arange(len(frames)), lead] == ag.trail[steps]).all():
            p.append(f"{where}: the leader's recorded cell is not the trail")
    moves = np.abs(np.diff(ag.trail, axis=0)).max(axis=1, initial=0) if len(ag.trail) > 1 else np.zeros(0)
    if ag.robots == 1 and (moves > 1).any():
        p.append(f"{where}: the single robot jumps more than one cell in a step")
    return res


def check_planner(name_or_factory, *, seed: int = 0, raise_errors: bool = True,
                  problems: dict[str, Problem] | None = None) -> CheckReport:
    """Check a planner against the contract (see the module docstring).

    Parameters
    ----------
    name_or_factory : str, PlannerSpec, Planner or callable
        A registered name, a spec, a planner, or a factory taking no arguments.
    seed : int
        Seed of the runs (each problem's runs use it twice, for determinism).
    raise_errors : bool
        Raise :class:`PlannerCheckError` when anything is wrong.
    problems : dict, optional
        Problems to plan on instead of :func:`check_problems`.
    """
    name, spec, build = _resolve(name_or_factory)
    report = CheckReport(name)
    if spec is not None:
        _check_options(spec, report)
    hooks = PlanHooks(recording=Recording("all"))
    planner = build(hooks)
    report.checked.append("protocol")
    if not isinstance(planner, Planner):
        report.problems.append(f"{type(planner).__name__} is not a Planner (a name and plan(problem, rng))")
    elif getattr(planner, "name", None) != name:
        report.problems.append(f"the planner's name {getattr(planner, 'name', None)!r} is not {name!r}")
    view = spec.problem_for if spec is not None else (lambda pr: pr)
    if report.ok:
        for where, problem in (problems or check_problems()).items():
            report.checked.append(where)
            a = _check_result(where, problem, build(hooks).plan(view(problem), np.random.default_rng(seed)),
                              report, name)
            b = build(hooks).plan(view(problem), np.random.default_rng(seed))
            if a is not None and isinstance(b, PlanResult):
                same = (a.status == b.status and a.reason == b.reason and np.array_equal(a.path, b.path)
                        and np.array_equal(a.trail, b.trail)
                        and ((a.frames is None and b.frames is None)
                             or (a.frames is not None and b.frames is not None and np.array_equal(a.frames, b.frames))))
                if not same:
                    report.problems.append(f"{where}: the same seed gave a different result")
                _check_files(where, problem, a, report, seed)
        report.checked.append("unreachable goal")
        problem = unreachable_problem()
        res = build(hooks).plan(view(problem), np.random.default_rng(seed))
        if isinstance(res, PlanResult) and res.status != FAILED:
            report.problems.append(f"unreachable goal: status {res.status!r} ({res.reason}), expected 'failed'")
        _check_bad_options(spec, report)
        if spec is not None and 3 in spec.dims:
            _check_voxels(spec, report, seed)
        elif spec is not None and _registered(spec):
            _check_no_voxel_form(spec, report, seed)
    if raise_errors and not report.ok:
        raise PlannerCheckError(str(report))
    return report


def _check_bad_options(spec: PlannerSpec | None, report: CheckReport) -> None:
    if spec is None:
        return
    report.checked.append("an undeclared option")
    try:
        spec.parse({"no_such_option": 1})
    except InputError as e:
        if e.field != "no_such_option":
            report.problems.append(f"an undeclared option is refused naming {e.field!r}, not 'no_such_option'")
    else:
        report.problems.append("an undeclared option 'no_such_option' is accepted")


def check_problems3() -> dict[str, Problem]:
    """The small voxel problems the checker plans on in 3D, by name (all reachable)."""
    from ..problem import problem_from_blocked

    floor = np.zeros((9, 8, 8), dtype=bool)  # (Z, Y, X)
    floor[4] = True
    floor[4, 6, 6] = False  # one hole, far from the straight line
    rng = np.random.default_rng(2024)
    clutter = rng.random((10, 10, 10)) < 0.2
    clutter[:3, :3, :3] = False
    clutter[-3:, -3:, -3:] = False
    problems = {
        "3D open box": problem_from_blocked(np.zeros((6, 7, 8), dtype=bool), (1, 1, 1), (6, 5, 4), goal_tolerance=0.0),
        "3D floor with a hole": problem_from_blocked(floor, (1, 1, 1), (1, 1, 7), goal_tolerance=0.0),
    }
    try:
        problems["3D cluttered"] = problem_from_blocked(clutter, (1, 1, 1), (8, 8, 8), goal_tolerance=0.0)
    except InputError:  # pragma: no cover - the fixed seed makes it reachable
        pass
    return problems


def unreachable_problem3() -> Problem:
    """A goal voxel walled in on every side (the check that a 3D planner fails clearly)."""
    from ..problem import problem_from_blocked

    blocked = np.zeros((7, 7, 9), dtype=bool)
    blocked[2:5, 2:5, 5:8] = True
    blocked[3, 3, 6] = False
    return problem_from_blocked(blocked, (1, 1, 1), (6, 3, 3), goal_tolerance=0.0, check_reachable=False)


def _path_problems3(blocked: np.ndarray, path: np.ndarray) -> list[str]:
    """Why ``path`` ``(k, 3)`` is not a legal walk over free voxels (empty when it is)."""

    if path.ndim != 2 or path.shape[1] != 3 or not len(path):
        return [f"the path has shape {path.shape}, not (k, 3)"]
    x, y, z = (int(v) for v in path[0])
    zs, ys, xs = blocked.shape
    if not (0 <= x < xs and 0 <= y < ys and 0 <= z < zs) or blocked[z, y, x]:
        return [f"the path starts at {(x, y, z)}, not a free voxel"]
    for k in range(1, len(path)):
        if (path[k] == path[k - 1]).all():
            return [f"the path stays at {tuple(int(v) for v in path[k])} (step {k})"]
        bad = check_transition(blocked, path[k - 1:k], path[k:k + 1])
        if bad:
            return [f"the path's move {k}: {bad[0]}"]
    return []


def _check_voxel_result(where: str, problem: Problem, res: Any, report: CheckReport, name: str) -> bool:
    from ..search.oracle import voxel_distance_oracle
    p = report.problems
    if not isinstance(res, PlanResult):
        p.append(f"{where}: the 3D form returned {type(res).__name__}, not a PlanResult")
        return False
    if res.status not in STATUSES:
        p.append(f"{where}: unknown status {res.status!r}")
    if res.planner != name:
        p.append(f"{where}: the result names planner {res.planner!r}, not {name!r}")
    blocked = problem.grid.blocked
    path = np.asarray(res.path)
    if res.status != FAILED or len(path) > 1:
        bad = _path_problems3(blocked, path)
        if bad:
            p.append(f"{where}: {bad[0]}")
            return True
        if tuple(path[0]) != tuple(res.start) or tuple(path[-1]) != tuple(res.end):
            p.append(f"{where}: the path does not run from start to end")
    if tuple(res.start) != tuple(problem.start_cell):
        p.append(f"{where}: the start {tuple(res.start)} is not the problem's start voxel {problem.start_cell}")
    if res.status == SOLVED:
        if not problem.at_goal(path[-1]):
            p.append(f"{where}: solved, but the path ends at {tuple(path[-1])}, not at the goal")
        d = voxel_distance_oracle(blocked, problem.start_cell)
        best = float(d[problem.goal_mask()].min())
        if res.path_length < best - 1e-9:
            p.append(f"{where}: the path ({res.path_length:.4f}) is shorter than the optimal ({best:.4f})")
    sim = res.with_walk(Recording("all"))
    if sim.frames is not None and len(sim.frames):
        frames, steps = np.asarray(sim.frames), np.asarray(sim.frame_steps)
        for k in range(1, len(frames)):
            if steps[k] == steps[k - 1] + 1:
                bad = check_transition(blocked, frames[k - 1], frames[k])
                if bad:
                    p.append(f"{where}: step {steps[k]}: {bad[0]}")
                    break
        if not (frames[np.arange(len(frames)), sim.leader[steps]] == sim.trail[steps]).all():
            p.append(f"{where}: the leader's recorded voxel is not the trail")
    return True


def _same3(a, b) -> bool:
    def arrays(r):
        r = r.with_walk(Recording("all"))
        return [r.path, r.trail, r.frames if r.frames is not None else np.zeros(0)]

    return (a.status == b.status and a.reason == b.reason and a.steps == b.steps
            and len(arrays(a)) == len(arrays(b)) and all(np.array_equal(x, y) for x, y in zip(arrays(a), arrays(b))))


def _check_voxels(spec: PlannerSpec, report: CheckReport, seed: int) -> None:
    options = spec.parse({})

    def plan(problem):
        return spec.plan3d(problem, options, np.random.default_rng(seed), recording=Recording("all"), stop=NEVER)

    from dataclasses import replace

    from ..sensing.sensors import SensorModel

    for sensor in (None, SensorModel(*CHECK_SENSOR3)) if spec.senses3d else (None,):
        label = "" if sensor is None else f" sensing {sensor.radius:g} {sensor.model}"
        for where, problem in check_problems3().items():
            where, problem = where + label, replace(problem, sensor=sensor)
            report.checked.append(where)
            a = plan(problem)
            if _check_voxel_result(where, problem, a, report, spec.name) and not _same3(a, plan(problem)):
                report.problems.append(f"{where}: the same seed gave a different result")
        where = "3D unreachable goal" + label
        report.checked.append(where)
        res = plan(replace(unreachable_problem3(), sensor=sensor))
        if getattr(res, "status", None) != FAILED:
            report.problems.append(f"{where}: status {getattr(res, 'status', None)!r}, expected 'failed'")


#: The sensor ``(R, model)`` a voxel form that senses is checked with besides full knowledge.
CHECK_SENSOR3 = (2.0, "los")


def _registered(spec: PlannerSpec) -> bool:
    from .registry import names

    return spec.name in names() and get_spec(spec.name) is spec


def _check_no_voxel_form(spec: PlannerSpec, report: CheckReport, seed: int) -> None:
    """A planner without a 3D form: a voxel problem is one clear error, not a run."""
    from .solve import solve

    report.checked.append("3D refused (no voxel form)")
    problem = next(iter(check_problems3().values()))
    try:
        solve(problem, spec.name, spec.parse({}), rng=np.random.default_rng(seed))
    except InputError as e:
        if "3D" not in e.message:
            report.problems.append(f"a voxel problem is refused, but the message does not say why: {e.message}")
    else:
        report.problems.append("a voxel problem ran although the planner declares no 3D form")


def _check_files(where: str, problem: Problem, res: PlanResult, report: CheckReport, seed: int) -> None:
    doc = result_document(problem, res, seed=seed, wall_time_s=0.0)
    arrays = trajectory_arrays(problem, res)
    with tempfile.TemporaryDirectory() as tmp:
        write_json(Path(tmp) / "result.json", doc)
        write_npz(Path(tmp) / "trajectory.npz", arrays)
        back = json.loads((Path(tmp) / "result.json").read_text())
        with np.load(Path(tmp) / "trajectory.npz") as z:
            npz = {k: z[k] for k in z.files}
    for problem_text in check_documents(back, npz, problem):
        report.problems.append(f"{where}: {problem_text}")
