"""Bounds, unused options, exit codes and the memory estimate of a run.

Every option a user can give has a bound where it is declared; values past the map's
size clamp to it with the same result; an option the run does not use is an error naming
it; ``swarmpath run`` exits 0 / 1 / 2; a run whose memory estimate passes the cap is
refused before it starts, and recorded frames are held to the cap while it runs.
"""

from __future__ import annotations

import json
import math
import tracemalloc
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import swarmpath
from swarmpath.cli import _label, main
from swarmpath.errors import InputError
from swarmpath.memory import check_memory, estimate
from swarmpath.planners import get_spec, specs
from swarmpath.planners.solve import solve
from swarmpath.planners.base import PlanHooks
from swarmpath.run import make_problem
from swarmpath.run_options import RunOptions
from swarmpath.sensing.setup import local_problem
from swarmpath.swarm.simulate import Recording
from swarmpath.world.grid import MatrixValues
from swarmpath.world.sources import Source

ROOT = Path(__file__).parent.parent
ARENA = ROOT / "examples/arenas/paper_figure1.toml"


def _numeric(info) -> bool:
    return str(info.annotation) in ("<class 'int'>", "<class 'float'>", "int | None", "float | None")


def _has_upper(info) -> bool:
    return any(getattr(m, "le", None) is not None or getattr(m, "lt", None) is not None for m in info.metadata)


@pytest.mark.parametrize("owner", ["run", *[s.name for s in specs()]])
def test_every_numeric_option_has_an_upper_bound(owner):
    cls = RunOptions if owner == "run" else get_spec(owner).options
    unbounded = [k for k, info in cls.model_fields.items() if _numeric(info) and not _has_upper(info)]
    assert not unbounded, f"{owner}: options without an upper bound: {unbounded}"


def _map(n: int = 24) -> Source:
    blocked = np.zeros((n, n), dtype=bool)
    blocked[n // 2, 2:n - 2] = True
    return Source("", "map", blocked, None, 1.0)


_FLOATS = st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.integers(-10**30, 10**30))


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(name=st.sampled_from(["goal_tolerance", "sensing", "steps", "movers", "seed", "vicinity_depth", "fps"]),
       value=_FLOATS)
def test_any_value_of_a_run_option_runs_or_is_one_error_naming_its_flag(name, value):
    kwargs = {"steps": 30, name: value}
    if name == "fps":
        kwargs["animate"] = True
    try:
        out = swarmpath.run(_map(), planner="astar" if name != "movers" else "dstar-lite", start=(1, 1),
                            goal=(20, 20), figures=False, option_label=_label, **kwargs)
    except InputError as e:
        assert e.field == _label(name), e.describe()
        assert "\n" not in e.describe()
    else:
        assert out.result.steps <= max(30, 1)


@pytest.mark.parametrize("planner", ["pso", "dstar-lite"])
def test_a_sensing_range_past_the_diagonal_is_the_diagonal(planner):
    far = swarmpath.run(_map(), planner=planner, start=(1, 1), goal=(20, 20), figures=False, sensing=1e5, seed=3)
    diagonal = math.hypot(24, 24)
    near = swarmpath.run(_map(), planner=planner, start=(1, 1), goal=(20, 20), figures=False, sensing=diagonal,
                         seed=3)
    assert far.problem.sensor.radius == pytest.approx(diagonal)
    assert np.array_equal(far.result.path, near.result.path) and far.result.steps == near.result.steps
    assert any("--sensing" in n or "sensing" in n for n in far.notes)


def test_a_goal_tolerance_past_the_diagonal_is_the_diagonal():
    out = swarmpath.run(_map(), planner="astar", start=(1, 1), goal=(20, 20), figures=False, goal_tolerance=1e6)
    assert out.problem.goal_tolerance == pytest.approx(math.hypot(24, 24))
    assert out.result.success and out.result.steps == 0 and out.notes


# --------------------------------------------------------------------------- options the run does not use

UNUSED = [  # (planner, run keywords, the option given, a value other than its default)
    ("pso", {}, "followers", "nearest"),
    ("pso", {"field": "geodesic"}, "ring_spacing", 3.0),
    ("pso", {"field": "ring"}, "vicinity_cost", 2.0),
    ("pso", {"sensing": 4}, "c1", 3.5),
    ("pso", {"sensing": 4}, "inertia", 0.9),
    ("pso", {"sensing": 4}, "v_max", 5.0),
    ("pso", {"sensing": 4}, "init_speed", 3.0),
    ("aco", {"variant": "as"}, "p_best", 0.2),
    ("aco", {"variant": "mmas"}, "elitist_weight", 9.0),
    ("sa", {"schedule": "linear"}, "cooling", 0.5),
]


@pytest.mark.parametrize("planner, run_kw, name, value", UNUSED)
def test_an_option_the_run_does_not_use_is_an_error_naming_it(planner, run_kw, name, value):
    kw = {k: v for k, v in run_kw.items() if k != "sensing"}
    with pytest.raises(InputError) as e:
        swarmpath.run(_map(), planner=planner, start=(1, 1), goal=(20, 20), figures=False, steps=40,
                      sensing=run_kw.get("sensing"), option_label=_label, **kw, **{name: value})
    assert e.value.field == _label(name) and "does not use it" in e.value.message


@pytest.mark.parametrize("planner, run_kw, name, value", UNUSED)
def test_an_option_said_to_be_unused_changes_nothing(planner, run_kw, name, value):
    """The rule is true: the planner run with the option changed (the check bypassed) gives the same result."""
    spec = get_spec(planner)
    kw = {k: v for k, v in run_kw.items() if k != "sensing"}
    source = _map()
    results = []
    for opts in (spec.parse(kw), spec.parse({**kw, name: value})):
        problem = make_problem(source, robots=spec.agents_of(opts), values=MatrixValues(), start=(1, 1),
                               goal=(20, 20), goal_tolerance=None, steps=60)
        problem = local_problem(problem, sensing=run_kw.get("sensing"), seed=0)
        results.append(solve(problem, spec, opts, rng=np.random.default_rng(5), hooks=PlanHooks()))
    a, b = results
    assert a.steps == b.steps and np.array_equal(a.path, b.path)
    if a.trail is not None:
        assert np.array_equal(a.trail, b.trail)


@pytest.mark.parametrize("args, flag", [
    (["--sensor-model", "disc"], "--sensor-model"),
    (["--fps", "10"], "--fps"),
    (["--frame-size", "320x200"], "--frame-size"),
    (["--no-animate-obstacles"], "--animate-obstacles"),
    (["--followers", "frontier"], "--followers"),
    (["--robots", "20", "--set", "robots=10"], "--robots"),
])
def test_cli_refuses_options_the_run_does_not_use(tmp_path, capsys, args, flag):
    assert main(["run", str(ARENA), "--out", str(tmp_path / "o"), "-q", "--no-figures", *args]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith(f"error: {flag}: "), err
    assert not (tmp_path / "o").exists()


# --------------------------------------------------------------------------- exit codes

def test_exit_codes_say_reached_stopped_or_bad_input(tmp_path, capsys):
    assert main(["run", str(ARENA), "--out", str(tmp_path / "a"), "-q", "--no-figures"]) == 0
    assert json.loads((tmp_path / "a/result.json").read_text())["success"] is True
    assert main(["run", str(ARENA), "--out", str(tmp_path / "b"), "-q", "--no-figures", "--steps", "3"]) == 1
    assert json.loads((tmp_path / "b/result.json").read_text())["success"] is False
    assert main(["run", str(ARENA), "--out", str(tmp_path / "c"), "-q", "--steps", "0"]) == 2
    assert not (tmp_path / "c").exists()


# --------------------------------------------------------------------------- memory

def _open(n: int) -> Source:
    blocked = np.zeros((n, n), dtype=bool)
    blocked[n // 3, : 2 * n // 3] = True
    blocked[2 * n // 3, n // 3:] = True
    return Source("", "map", blocked, None, 1.0)


@pytest.mark.parametrize("planner", ["astar", "dstar-lite", "apf", "ga", "pso", "aco"])
def test_the_estimate_covers_the_measured_peak(planner):
    """The estimate is not below what numpy allocated at the run's peak (tracemalloc sees numpy's buffers)."""
    source = _open(160)
    spec = get_spec(planner)
    opts = spec.parse({"iterations": 3} if planner == "aco" else {"generations": 10} if planner == "ga" else {})
    problem = make_problem(source, robots=spec.agents_of(opts), values=MatrixValues(), start=(1, 1),
                           goal=(158, 158), goal_tolerance=None, steps=None)
    solve(problem, spec, opts, rng=np.random.default_rng(0), hooks=PlanHooks())  # compile first
    tracemalloc.start()
    try:
        solve(problem, spec, opts, rng=np.random.default_rng(0), hooks=PlanHooks(recording=Recording("all")))
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    total = sum(estimate(problem, spec, opts, Recording("all")).values())
    assert total >= peak, f"{planner}: estimate {total} < measured peak {peak}"


def test_a_run_past_the_cap_is_refused_naming_the_option(tmp_path):
    with pytest.raises(InputError) as e:
        swarmpath.run(ARENA, robots=49, steps=1_000_000, memory_cap=64 << 20, option_label=_label)
    assert e.value.field == "--record" and "--steps" in e.value.message and "64 MiB" in e.value.message
    out = swarmpath.run(ARENA, robots=49, steps=1_000_000, record="leader", memory_cap=64 << 20, figures=False)
    assert out.result.success


def test_frames_past_the_cap_stop_the_run_while_it_records():
    spec = get_spec("aco")
    opts = spec.parse({"iterations": 50})
    problem = make_problem(_open(200), robots=10, values=MatrixValues(), start=(1, 1), goal=(198, 198),
                           goal_tolerance=None, steps=None)
    check_memory(problem, spec, opts, Recording("all"), cap=1 << 30, cap_name="the cap")
    with pytest.raises(InputError, match="recorded frames passed the memory cap"):
        solve(problem, spec, opts, rng=np.random.default_rng(0),
              hooks=PlanHooks(recording=Recording("all", max_bytes=1 << 20)))


@pytest.mark.parametrize("planner, name", [("pso", "robots"), ("pso", "c1"), ("aco", "ants"), ("astar", "weight")])
def test_true_or_false_is_not_a_number_of_an_option(planner, name):
    with pytest.raises(InputError, match=f"{name}: must be .*got True"):
        get_spec(planner).parse({name: True})
