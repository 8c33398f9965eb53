"""Every run stops within a second: cancel and the time limit in every planner's long phases, in
figure writing, in the web app (its slot freed), and ``--time-limit`` on the command line; a
folder used again for ``--out`` holds the files of the last run only."""

from __future__ import annotations

import json
import threading
import time
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import swarmpath
from swarmpath.cli import EXIT_STOPPED, main
from swarmpath.errors import InputError, Stopped
from swarmpath.outputs import MANIFEST, run_folder
from swarmpath.planners import PlanHooks, get_spec, names
from swarmpath.planners.solve import solve
from swarmpath.problem import problem_from_blocked
from swarmpath.run import RunOutput, result_record, write_outputs
from swarmpath.sensing.setup import local_problem
from swarmpath.stop import NEVER, Chunks, Stop
from swarmpath.swarm.simulate import Recording
from swarmpath.world.sources import Source

ROOT = Path(__file__).resolve().parents[1]
#: The stop latency allowed in a test: one second, and a margin for a loaded machine (the first
#: touch of a big search's arrays alone can take most of a second on a busy virtual machine;
#: benchmarks/stop_latency.py measures the latency itself).
LATENCY = 2.5

#: planner -> (options, sensing, map side): runs that would take many seconds
LONG = {
    "pso": ({"field": "ring", "robots": 100}, None, 1024),
    "astar": ({"expand": "cells", "heuristic": "zero"}, None, 3072),
    "apf": ({"max_escapes": 1000000, "walk_moves": 2, "walk_growth": 1.0}, None, 1024),
    "aco": ({"ants": 20, "iterations": 100000}, None, 1024),
    "ga": ({"generations": 100000, "patience": 0, "population": 200}, None, 1024),
    "sa": ({"temperatures": 100000, "patience": 0, "moves": 2000}, None, 1024),
    "dstar-lite": ({}, 8.0, 2048),
}
#: the sensing swarm too (its field repair every step)
CASES = {**LONG, "pso-sensing": ({"robots": 30}, 8.0, 1024)}


def blocked_map(n: int, seed: int = 0) -> np.ndarray:
    """``(n, n)``: about a fifth of the cells blocked in 4 x 4 blocks, the corners free."""
    rng = np.random.default_rng(seed)
    b = np.kron(rng.random((n // 4, n // 4)) < 0.2, np.ones((4, 4), dtype=bool))
    b[:8, :8] = False
    b[-8:, -8:] = False
    return b


_PROBLEMS: dict = {}


def problem_of(n: int, sensing: float | None, steps: int = 10**6):
    key = (n, sensing, steps)
    if key not in _PROBLEMS:
        p = problem_from_blocked(blocked_map(n), (2, 2), (n - 3, n - 3), goal_tolerance=0.0, step_limit=steps)
        _PROBLEMS[key] = local_problem(p, sensing=sensing) if sensing else p
    return _PROBLEMS[key]


def run_in_thread(fn):
    """Start ``fn()`` in a thread; returns the thread and a dict that gets ``outcome`` and ``end``."""
    box: dict = {}

    def body():
        try:
            fn()
            box["outcome"] = "finished"
        except Stopped as e:
            box["outcome"] = e.reason
        box["end"] = time.perf_counter()

    th = threading.Thread(target=body, daemon=True)
    th.start()
    return th, box


def warm(planner: str, options: dict, sensing) -> None:
    """A tiny run first, so that compiling is not measured."""
    spec = get_spec(planner)
    small = {"aco": {"iterations": 1}, "ga": {"generations": 1}, "sa": {"temperatures": 1}}.get(planner, {})
    solve(problem_of(48, sensing, 60), spec, spec.parse({**options, **small}), rng=0)


# --------------------------------------------------------------------------- the stop itself


def test_a_stop_says_why_and_never_is_never():
    stop = Stop()
    stop.check()
    assert stop.reason() is None and not stop.cancelled
    stop.cancel()
    with pytest.raises(Stopped) as e:
        stop.check()
    assert e.value.reason == "cancelled" and stop.reason() == "cancelled"
    NEVER.check()
    with pytest.raises(TypeError):
        NEVER.cancel()
    timed = Stop(time_limit=0.05)
    time.sleep(0.06)
    with pytest.raises(Stopped, match="time limit of 0.05 s") as e:
        timed.check()
    assert e.value.reason == "time_limit"
    paused = Stop(time_limit=0.05)
    paused.exclude(10.0)  # a pause does not count
    time.sleep(0.06)
    paused.check()


@pytest.mark.parametrize("bad", [0, -1, float("nan"), float("inf"), "5", True])
def test_a_time_limit_is_a_positive_number_of_seconds(bad):
    with pytest.raises(InputError, match="time_limit: must be a number of seconds > 0"):
        Stop(time_limit=bad)


@settings(max_examples=200, deadline=None)
@given(first=st.integers(1, 10**6), cap=st.integers(1, 10**6),
       runs=st.lists(st.tuples(st.integers(0, 10**7), st.floats(0, 10, allow_nan=False)), max_size=20))
def test_chunks_stay_between_one_and_the_cap_and_grow_at_most_fourfold(first, cap, runs):
    chunks = Chunks(first=first, cap=cap)
    assert 1 <= chunks.size <= cap
    for units, seconds in runs:
        before = chunks.size
        after = chunks.done(units, seconds)
        assert after == chunks.size and 1 <= after <= cap and after <= 4 * before
        if units < before:
            assert after == before  # only full chunks say how fast the work goes


def test_every_registered_planner_has_a_long_case():
    assert set(LONG) == set(names())


# --------------------------------------------------------------------------- every planner, every long phase


@pytest.mark.slow
@pytest.mark.parametrize("case", sorted(CASES))
def test_a_cancelled_run_stops_within_a_second(case):
    options, sensing, side = CASES[case]
    planner = case.split("-sensing")[0]
    warm(planner, options, sensing)
    problem = problem_of(side, sensing)
    spec = get_spec(planner)
    stop = Stop()
    th, box = run_in_thread(lambda: solve(problem, spec, spec.parse(options), rng=0, hooks=PlanHooks(stop=stop)))
    th.join(0.4)
    assert th.is_alive(), f"{case} ended before it was cancelled: not a long run"
    t = time.perf_counter()
    stop.cancel()
    th.join(10)
    assert box.get("outcome") == "cancelled"
    assert box["end"] - t < LATENCY, f"{case}: stopped {box['end'] - t:.2f} s after the cancel"


@pytest.mark.slow
@pytest.mark.parametrize("planner", ["astar", "ga"])
def test_the_time_limit_fires_inside_one_long_phase(planner):
    """A* expands cells in one search, GA evolves: no step hook in either, yet the limit holds."""
    options, sensing, side = LONG[planner]
    warm(planner, options, sensing)
    problem = problem_of(side, sensing)
    spec = get_spec(planner)
    t = time.perf_counter()
    with pytest.raises(Stopped, match="time limit of 0.3 s"):
        solve(problem, spec, spec.parse(options), rng=0, hooks=PlanHooks(stop=Stop(time_limit=0.3)))
    assert time.perf_counter() - t < 0.3 + LATENCY


def test_a_stop_changes_no_result():
    """The same run with a stop (its work in chunks) and without one (one call where it can)."""
    p = problem_of(96, None, 2000)
    ps = problem_of(96, 6.0, 2000)
    for planner, options, prob in [("astar", {}, p), ("astar", {"expand": "cells"}, p), ("aco", {"iterations": 3}, p),
                                   ("ga", {"generations": 5}, p), ("sa", {"temperatures": 5, "moves": 200}, p),
                                   ("pso", {"robots": 20}, p), ("dstar-lite", {}, ps), ("apf", {}, p)]:
        spec = get_spec(planner)
        rec = Recording("all")
        a = solve(prob, spec, spec.parse(options), rng=3, hooks=PlanHooks(recording=rec))
        b = solve(prob, spec, spec.parse(options), rng=3, hooks=PlanHooks(recording=rec, stop=Stop()))
        assert np.array_equal(a.path, b.path) and np.array_equal(a.trail, b.trail), planner
        assert a.stats.get("evaluations") == b.stats.get("evaluations"), planner
        if a.frames is not None:
            assert np.array_equal(a.frames, b.frames), planner


# --------------------------------------------------------------------------- figures and animations


def finished_output(side: int = 2048) -> RunOutput:
    problem = problem_of(side, None, 10**6)
    spec = get_spec("astar")
    opts = spec.parse({})
    result = solve(problem, spec, opts, rng=0, hooks=PlanHooks(recording=Recording("all")))
    out = RunOutput(problem, result, 0, 0.0, Source("m", "map", problem.grid.blocked, None, 1.0), {}, options=opts)
    out.record.update(result_record(out))
    return out


@pytest.mark.slow
@pytest.mark.parametrize("phase", ["figures", "animation"])
def test_writing_stops_within_a_second_and_leaves_the_folder_as_it_was(tmp_path, phase):
    output = finished_output()
    (tmp_path / "notes.txt").write_text("mine")
    write_outputs(tmp_path, output, figures=False)  # an earlier run's files
    before = {p.name: p.read_bytes() for p in tmp_path.iterdir()}
    stop = Stop()
    th, box = run_in_thread(lambda: write_outputs(tmp_path, output, figures=phase == "figures",
                                                  animate=phase == "animation", frame_size="1600x1600", stop=stop))
    th.join(0.1)
    assert th.is_alive(), f"writing the {phase} ended before it was cancelled"
    t = time.perf_counter()
    stop.cancel()
    th.join(10)
    assert box.get("outcome") == "cancelled" and box["end"] - t < LATENCY
    assert {p.name: p.read_bytes() for p in tmp_path.iterdir()} == before


# --------------------------------------------------------------------------- a folder used again


def test_a_run_folder_replaces_the_earlier_runs_files_only(tmp_path):
    (tmp_path / "mine.png").write_text("a user's file")
    with run_folder(tmp_path, known=("old.png",)) as tmp:
        (tmp / "a.json").write_text("1")
        (tmp / "b.png").write_text("2")
    assert json.loads((tmp_path / MANIFEST).read_text()) == {"files": ["a.json", "b.png"]}
    with run_folder(tmp_path) as tmp:
        (tmp / "a.json").write_text("3")
    assert sorted(p.name for p in tmp_path.iterdir()) == [MANIFEST, "a.json", "mine.png"]
    with pytest.raises(RuntimeError):
        with run_folder(tmp_path) as tmp:
            (tmp / "c.json").write_text("never")
            raise RuntimeError
    assert sorted(p.name for p in tmp_path.iterdir()) == [MANIFEST, "a.json", "mine.png"]
    assert (tmp_path / "a.json").read_text() == "3"
    # a manifest naming paths outside the folder is not followed
    (tmp_path / MANIFEST).write_text(json.dumps({"files": ["../x", "/etc/passwd", ".hidden", "mine.png"]}))
    with run_folder(tmp_path):
        pass
    assert not (tmp_path / "mine.png").exists() and (tmp_path / "a.json").exists()


def test_a_reused_out_folder_holds_the_last_runs_files_only(tmp_path, capsys):
    arena = ROOT / "examples/arenas/open_field.toml"
    out = tmp_path / "out"
    out.mkdir()
    (out / "README.txt").write_text("kept")
    assert main(["run", str(arena), "--out", str(out), "--planner", "aco", "--ants", "8", "--set", "iterations=2",
                 "--animate", "-q"]) == 0
    first = {p.name for p in out.iterdir()}
    assert {"swarm.gif", "pheromone.png", "visits.png", "result.json"} <= first
    assert main(["run", str(arena), "--out", str(out), "--robots", "8", "--no-figures", "-q"]) == 0
    assert sorted(p.name for p in out.iterdir()) == sorted([MANIFEST, "README.txt", "result.json", "trajectory.npz"])
    assert json.loads((out / "result.json").read_text())["planner"] == "pso"
    # outputs of a version without the manifest: the files by their names go
    (out / MANIFEST).unlink()
    (out / "swarm.gif").write_bytes(b"GIF89a")
    assert main(["run", str(arena), "--out", str(out), "--robots", "8", "--no-figures", "-q"]) == 0
    assert not (out / "swarm.gif").exists() and (out / "README.txt").read_text() == "kept"


# --------------------------------------------------------------------------- the command line


def test_time_limit_on_the_command_line(tmp_path, capsys):
    out = tmp_path / "out"
    out.mkdir()
    (out / "result.json").write_text('{"earlier": true}')
    args = ["run", str(_map_file(tmp_path)), "--out", str(out), "--start", "2,2", "--goal", "1021,1021",
            "--planner", "ga", "--set", "generations=100000", "--set", "patience=0", "--set", "population=200", "-q"]
    t = time.perf_counter()
    assert main([*args, "--time-limit", "0.5"]) == EXIT_STOPPED
    assert time.perf_counter() - t < 30  # compiling included
    err = capsys.readouterr().err
    assert "stopped: the run reached its time limit of 0.5 s" in err and "result.json (success false)" in err
    assert len(err.strip().splitlines()) == 1
    assert [p.name for p in out.iterdir() if not p.name.startswith(".")] == ["result.json"]
    doc = json.loads((out / "result.json").read_text())
    assert doc["success"] is False and doc["reason"] == "time_limit" and "earlier" not in doc
    assert main([*args, "--time-limit", "0"]) == 2
    assert "--time-limit: must be a number of seconds > 0" in capsys.readouterr().err


def _map_file(tmp_path: Path) -> Path:
    """The 1024 x 1024 map as a MovingAI ``.map`` file."""
    b = blocked_map(1024)
    rows = ["".join("@" if v else "." for v in row) for row in b]
    path = tmp_path / "big.map"
    path.write_text("type octile\nheight 1024\nwidth 1024\nmap\n" + "\n".join(rows) + "\n")
    return path


def test_time_limit_in_the_library(tmp_path):
    arena = ROOT / "examples/arenas/open_field.toml"
    with pytest.raises(InputError, match="time_limit"):
        swarmpath.run(arena, out=None, time_limit=1.0, stop=Stop())
    res = swarmpath.run(arena, out=None, robots=8, time_limit=60.0)
    assert res.result.success


# --------------------------------------------------------------------------- the web app


def _web_job(**params) -> dict:
    arena = {"version": 1, "name": "stop", "width": 40, "height": 30, "resolution": 1, "min_gap": 2,
             "start": {"type": "rectangle", "x": 1, "y": 18, "width": 8, "height": 8},
             "goal": {"type": "circle", "cx": 35, "cy": 4, "radius": 2},
             "obstacles": [{"type": "rectangle", "x": 15, "y": 0, "width": 3, "height": 22}]}
    return {"arena": arena, "params": {"delay_ms": 0, **params}}


#: a run that evolves for many seconds with no step to hook: the time cap and cancel must reach inside
_LONG_GA = {"planner": "ga", "generations": 1000000, "patience": 0, "population": 300}


def _wait_finished(client, run_id: str, timeout: float = 20.0) -> tuple[dict, float]:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        info = client.get(f"/api/runs/{run_id}").json()
        if info["state"] in ("done", "cancelled", "failed"):
            return info, time.perf_counter()
        time.sleep(0.01)
    raise AssertionError(f"run {run_id} did not finish in {timeout} s: {info}")


@pytest.mark.slow
def test_web_cancel_and_time_cap_reach_inside_a_phase_and_free_the_slot(tmp_path):
    from fastapi.testclient import TestClient

    from swarmpath.web import WebSettings, create_app

    warm("ga", {}, None)
    cap = 1.0
    web = WebSettings(data_dir=tmp_path / "data", figures=False, max_concurrent_runs=1, max_run_seconds=cap)
    with TestClient(create_app(web)) as client:
        run_id = client.post("/api/runs", json=_web_job(**_LONG_GA)).json()["id"]
        time.sleep(0.3)
        assert client.post("/api/runs", json=_web_job()).status_code == 429  # the one slot is taken
        t = time.perf_counter()
        assert client.post(f"/api/runs/{run_id}/cancel").status_code == 200
        info, end = _wait_finished(client, run_id)
        assert info["state"] == "cancelled" and end - t < LATENCY and info["files"] == []
        # the time cap, mid-evolution
        t = time.perf_counter()
        r = client.post("/api/runs", json=_web_job(**_LONG_GA))
        assert r.status_code == 201, r.text  # the slot is free again
        info, end = _wait_finished(client, r.json()["id"])
        assert info["state"] == "failed" and f"run time cap of {cap:g} s" in info["error"]
        assert cap <= end - t < cap + LATENCY
        assert client.post("/api/runs", json=_web_job()).status_code == 201


@settings(max_examples=150, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), side=st.integers(4, 90), density=st.floats(0, 0.6), ants=st.integers(1, 80))
def test_the_nest_found_near_the_start_is_the_nest_of_the_whole_map(seed, side, density, ants):
    """ACO's nest cells are looked for in a box around the start (so a large map costs no
    whole-map sort before the first stop check); they are the nearest of the whole map."""
    from swarmpath.errors import InputError as Bad
    from swarmpath.planners.aco import nest_cells
    from swarmpath.problem import reachable_cells

    rng = np.random.default_rng(seed)
    b = rng.random((side, side)) < density
    sx, sy = (int(v) for v in rng.integers(0, side, 2))
    b[sy, sx] = False
    p = problem_from_blocked(b, (sx, sy), (side - 1 - sx, side - 1 - sy), check_reachable=False) \
        if not b[side - 1 - sy, side - 1 - sx] else None
    if p is None:
        return
    ys, xs = np.nonzero(reachable_cells(b, (sx, sy)))
    dx, dy = np.abs(xs - sx), np.abs(ys - sy)
    order = np.lexsort((xs, ys, np.maximum(dx, dy) - np.minimum(dx, dy) + np.sqrt(2.0) * np.minimum(dx, dy)))
    if len(order) < ants:
        with pytest.raises(Bad, match=f"only {len(order)} free cells"):
            nest_cells(p, ants)
        return
    assert np.array_equal(nest_cells(p, ants), np.stack([xs[order[:ants]], ys[order[:ants]]], axis=1))
