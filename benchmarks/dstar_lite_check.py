"""D* Lite with sensing (issue 14): success and steps over the shared map's rows and the generated arenas.

Run from the repository root::

    python benchmarks/dstar_lite_check.py                    # R = 4, los; without and with 3 walkers
    python benchmarks/dstar_lite_check.py --sensing 1.5 --model disc --walkers 5 --sample 100
    python benchmarks/dstar_lite_check.py --no-check         # skip the motion-rule replay (twice as fast)

Every row of ``rmtst01.map.scen`` (the shared MovingAI map, 182 x 50) and every
arena of :func:`swarmpath.world.generate.suite` (``--instances`` of each family)
is planned by ``dstar-lite`` with a sensor of radius ``--sensing`` (cells) and
model ``--model``, goal tolerance 0, the planner's default step budget (the
problem is blind: ``max(1000, 4 (W + H))``). Each is run twice: on the static map,
and with ``--walkers`` random walkers placed away from the start and the goal
(:func:`swarmpath.world.movers.random_walkers`, seed: the row's number; the walkers'
stream ``mover_seed`` the same). Unless ``--no-check``, every run is replayed
through a validating :class:`swarmpath.sensing.LocalWorld`: every step against
the motion rules on the true map, against the movers, and against the moves the
world allowed (cells sensed at that step). Printed per set of problems: rows,
solved, success, median (and 90th percentile) of ``steps / optimal`` (moves
taken over the optimal length, cells), of the walked distance over the optimal,
and of the loop-free path over the optimal; motion-rule violations; wall time.
Rows that were not solved are listed.

The targets (issue 14): 100% of the reachable rows solved, with and without
walkers (walkers that do not block the only way for ever), and zero violations.
The machine is shared: the times are for orientation only.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

from swarmpath.errors import UnreachableGoalError
from swarmpath.planners import PlanHooks
from swarmpath.planners.solve import solve
from swarmpath.problem import problem_from_blocked
from swarmpath.sensing import LocalWorld, SensorModel
from swarmpath.swarm.simulate import Recording
from swarmpath.world.generate import suite
from swarmpath.world.maps import read_scen, scen_map_path
from swarmpath.world.movers import random_walkers
from swarmpath.world.sources import load_source

SCEN = Path(__file__).resolve().parents[1] / "examples" / "maps" / "rmtst01.map.scen"


def rows_of_scen(path: Path, sample: int | None) -> list[tuple[str, np.ndarray, tuple, tuple, float]]:
    """``(label, blocked, start, goal, optimal)`` of the rows of a scenario file (every ``k``-th when sampled)."""
    rows = read_scen(path)
    if sample is not None and sample < len(rows):
        rows = [rows[int((i + 0.5) * len(rows) / sample)] for i in range(sample)]
    grids = {}
    out = []
    for s in rows:
        mp = scen_map_path(path, s)
        if mp not in grids:
            grids[mp] = load_source(mp).blocked
        out.append((f"{mp.name} row {s.row}", grids[mp], tuple(s.start), tuple(s.goal), float(s.optimal)))
    return out


def rows_of_suite(instances: int) -> list[tuple[str, np.ndarray, tuple, tuple, float]]:
    return [(a.name, a.blocked, a.start, a.goal, a.optimal) for a in suite(instances)]


def replay_violations(problem, result) -> int:
    """Motion-rule violations of the robot's walk, replayed through a validating world."""
    trail = result.trail
    world = LocalWorld(problem, trail[:1], validate=True)
    for t in range(len(trail) - 1):
        world.sense(trail[t:t + 1], t)
        world.move_movers(trail[t:t + 1], trail[t + 1:t + 2])
    if result.agents.movers is not None and not np.array_equal(world.mover_track(), result.agents.movers):
        return len(world.violations) + 1  # the movers' record is not what the world replays
    return len(world.violations)


def run_set(name: str, rows, sensor: SensorModel, walkers: int, check: bool) -> dict:
    t0 = time.perf_counter()
    solved, unreachable, violations, failures = 0, 0, 0, []
    steps, walked, paths = [], [], []
    for i, (label, blocked, start, goal, optimal) in enumerate(rows):
        try:
            p = problem_from_blocked(blocked, start, goal, goal_tolerance=0.0, source=label)
        except UnreachableGoalError:
            unreachable += 1
            continue
        movers = random_walkers(walkers, blocked, [start, goal], seed=i) if walkers else ()
        q = p.with_world(sensor=sensor, movers=movers, mover_seed=i)
        r = solve(q, "dstar-lite", hooks=PlanHooks(recording=Recording("none")))
        if check:
            violations += replay_violations(q, r)
        if r.success:
            solved += 1
            if optimal > 0:
                steps.append(r.steps / optimal)
                walked.append(r.summary["distance_travelled"]["total"] / optimal)
                paths.append(r.path_length / optimal)
        else:
            failures.append(f"{label}: {r.status} / {r.reason} after {r.steps} steps")
    reachable = len(rows) - unreachable

    def q(values, pct):
        return float(np.percentile(values, pct)) if values else float("nan")

    return {"name": name, "rows": len(rows), "reachable": reachable, "solved": solved,
            "success": solved / reachable if reachable else float("nan"),
            "steps": (q(steps, 50), q(steps, 90)), "walked": (q(walked, 50), q(walked, 90)),
            "path": (q(paths, 50), q(paths, 90)), "violations": violations if check else None,
            "seconds": time.perf_counter() - t0, "failures": failures}


def print_table(results: list[dict]) -> None:
    head = (f"{'problems':<28} {'rows':>5} {'reach':>5} {'solved':>6} {'success':>8} {'steps/opt':>14} "
            f"{'walked/opt':>14} {'path/opt':>14} {'violations':>10} {'time':>7}")
    print(head)
    print("-" * len(head))
    for r in results:
        v = "-" if r["violations"] is None else str(r["violations"])
        print(f"{r['name']:<28} {r['rows']:>5} {r['reachable']:>5} {r['solved']:>6} {100 * r['success']:>7.1f}% "
              f"{r['steps'][0]:>6.3f} ({r['steps'][1]:.2f}) {r['walked'][0]:>6.3f} ({r['walked'][1]:.2f}) "
              f"{r['path'][0]:>6.3f} ({r['path'][1]:.2f}) {v:>10} {r['seconds']:>6.1f}s")
    print("medians, with the 90th percentile in brackets; steps / optimal: moves taken over the optimal length")
    for r in results:
        for f in r["failures"]:
            print(f"  not solved ({r['name']}): {f}")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sensing", type=float, default=4.0, help="sensor radius R, cells (>= 1)")
    ap.add_argument("--model", choices=["los", "disc"], default="los", help="sensor model")
    ap.add_argument("--walkers", type=int, default=3, help="random walkers of the second run of each row")
    ap.add_argument("--scen", type=Path, default=SCEN, help="a MovingAI scenario file")
    ap.add_argument("--sample", type=int, default=None, help="rows of the scenario file (default all)")
    ap.add_argument("--instances", type=int, default=4, help="arenas of every generated family")
    ap.add_argument("--no-check", action="store_true", help="skip the motion-rule replay")
    args = ap.parse_args(argv)
    sensor = SensorModel(args.sensing, args.model)
    sets = []
    if args.scen.exists():
        sets.append((args.scen.name, rows_of_scen(args.scen, args.sample)))
    else:
        print(f"{args.scen} not found: the generated arenas only", file=sys.stderr)
    sets.append((f"generated x{args.instances}", rows_of_suite(args.instances)))
    print(f"dstar-lite, sensing R = {sensor.radius:g} ({sensor.model}), goal tolerance 0, default step budget")
    results = []
    for name, rows in sets:
        results.append(run_set(f"{name}", rows, sensor, 0, not args.no_check))
        if args.walkers:
            results.append(run_set(f"{name} + {args.walkers} walkers", rows, sensor, args.walkers, not args.no_check))
    print_table(results)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
