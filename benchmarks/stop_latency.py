"""How fast a run stops: the time from ``Stop.cancel()`` to the run's end, per planner and phase.

Run from the repository root::

    python benchmarks/stop_latency.py                  # 2048 x 2048, every planner, 3 cancels each
    python benchmarks/stop_latency.py --size 4096 --repeats 5
    python benchmarks/stop_latency.py --planners aco ga --phases plan

Every case is a run that would take many seconds: a large map
(:func:`throughput.random_blocked`, about 20% of the cells blocked, corners
cleared, start top left, goal bottom right) and budgets far larger than the
defaults. The run is started in a thread with a :class:`swarmpath.stop.Stop`;
after a delay (spread over the phase so the cancel lands in different loops)
``cancel()`` is called and the time until the thread ends with
:class:`swarmpath.errors.Stopped` is the latency. Phases:

* ``plan``: the planner's own work (``planners.solve.solve``);
* ``figures``: writing the PNG figures of a finished run (``run.write_outputs``);
* ``animation``: writing ``swarm.gif`` of a finished run.

The time limit is measured the same way with ``Stop(time_limit=...)``
(``--phases limit``): the latency is the time from the limit to the end.
Printed: one row per case, the median and the largest latency, seconds.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import threading
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from throughput import random_blocked  # noqa: E402

from swarmpath.errors import Stopped  # noqa: E402
from swarmpath.planners import PlanHooks, get_spec, names  # noqa: E402
from swarmpath.planners.solve import solve  # noqa: E402
from swarmpath.problem import problem_from_blocked  # noqa: E402
from swarmpath.run import RunOutput, result_record, write_outputs  # noqa: E402
from swarmpath.sensing.setup import local_problem  # noqa: E402
from swarmpath.stop import Stop  # noqa: E402
from swarmpath.swarm.simulate import Recording  # noqa: E402
from swarmpath.world.sources import Source  # noqa: E402

#: planner -> (options, sensing radius or None): budgets that take many seconds on a large map
CASES = {
    "pso": ({"robots": 200}, None),
    "pso-sensing": ({"robots": 30}, 8.0),
    "astar": ({"expand": "cells", "heuristic": "zero"}, None),
    "astar-jps": ({"heuristic": "zero"}, None),
    "apf": ({"max_escapes": 1000000, "walk_moves": 2, "walk_growth": 1.0}, None),
    "aco": ({"ants": 20, "iterations": 100000}, None),
    "ga": ({"generations": 100000, "patience": 0, "population": 200}, None),
    "sa": ({"temperatures": 100000, "patience": 0, "moves": 2000}, None),
    "dstar-lite": ({}, 8.0),
}


def problem_of(size: int, sensing: float | None, steps: int):
    blocked = random_blocked(size, 0.2, seed=size)
    blocked[:8, :8] = False
    blocked[-8:, -8:] = False
    p = problem_from_blocked(blocked, (2, 2), (size - 3, size - 3), goal_tolerance=0.0, step_limit=steps)
    return local_problem(p, sensing=sensing) if sensing else p


def planner_of(case: str) -> str:
    return case.split("-")[0] if case not in names() else case


def stop_after(target, stop: Stop, delay: float | None) -> tuple[float, str]:
    """Run ``target()`` in a thread; cancel after ``delay`` s (None: wait for the time limit).
    Returns (latency, outcome)."""
    box: dict = {}

    def body():
        try:
            target()
            box["outcome"] = "finished"
        except Stopped as e:
            box["outcome"] = e.reason
        box["end"] = time.perf_counter()

    t0 = time.perf_counter()
    th = threading.Thread(target=body, daemon=True)
    th.start()
    if delay is not None:
        th.join(delay)
        mark = time.perf_counter()
        stop.cancel()
    else:
        mark = t0 + stop.time_limit
    th.join(120)
    if th.is_alive():
        return float("inf"), "still running"
    if box["outcome"] == "finished" and box["end"] < mark:
        return float("nan"), "finished before the stop"
    return box["end"] - mark, box["outcome"]


def finished_run(case: str, size: int, sensing, options):
    planner = planner_of(case)
    problem = problem_of(size, sensing, 400)
    spec = get_spec(planner)
    opts = spec.parse(dict(options))
    result = solve(problem, spec, opts, rng=np.random.default_rng(0), hooks=PlanHooks(recording=Recording("all")))
    src = Source("bench", "map", problem.grid.blocked, None, 1.0)
    out = RunOutput(problem, result, 0, 0.0, src, {}, options=opts)
    out.record.update(result_record(out))
    return out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--size", type=int, default=2048)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--planners", nargs="*", default=list(CASES))
    ap.add_argument("--phases", nargs="*", default=["plan", "limit", "figures", "animation"])
    args = ap.parse_args()
    print(f"{'case':<14} {'phase':<10} {'median_s':>9} {'max_s':>7}  outcomes")
    for case in args.planners:
        options, sensing = CASES[case]
        planner = planner_of(case)
        spec = get_spec(planner)
        # compile first (a small run), so the latencies are not compile times
        solve(problem_of(64, sensing, 50), spec, spec.parse(dict(options, **_small(planner))),
              rng=np.random.default_rng(0))
        for phase in args.phases:
            lat, outs = [], []
            if phase in ("figures", "animation"):
                done = finished_run(case, args.size // 4, sensing, {**options, **_small(planner)})
            for r in range(args.repeats):
                delay = 0.2 + 0.6 * r
                if phase in ("plan", "limit"):
                    problem = problem_of(args.size, sensing, 10**7)
                    stop = Stop(time_limit=delay if phase == "limit" else None)
                    hooks = PlanHooks(stop=stop)
                    opts = spec.parse(dict(options))
                    fn = (lambda p=problem, h=hooks, o=opts: solve(p, spec, o, rng=np.random.default_rng(r), hooks=h))
                    t, outcome = stop_after(fn, stop, None if phase == "limit" else delay)
                else:
                    stop = Stop()
                    tmp = Path(tempfile.mkdtemp(prefix="stop_latency_"))
                    fn = (lambda d=done, s=stop, t=tmp: write_outputs(
                        t, d, figures=phase == "figures", animate=phase == "animation", stop=s))
                    t, outcome = stop_after(fn, stop, delay / 4)
                lat.append(t)
                outs.append(outcome)
            ok = [v for v in lat if np.isfinite(v)]
            med = statistics.median(ok) if ok else float("nan")
            print(f"{case:<14} {phase:<10} {med:9.3f} {max(ok) if ok else float('nan'):7.3f}  {', '.join(outs)}",
                  flush=True)
    return 0


def _small(planner: str) -> dict:
    return {"aco": {"iterations": 2}, "ga": {"generations": 2}, "sa": {"temperatures": 2}}.get(planner, {})


if __name__ == "__main__":
    raise SystemExit(main())
