"""Field repair under sensing (issue 14): a swarm that senses walks a map it discovers.

Run from the repository root::

    python benchmarks/repair.py                 # 1024 x 1024, 30 robots, R = 8, los
    python benchmarks/repair.py --model disc --size 512 --seed 3
    python benchmarks/repair.py --profile       # also the slowest repairs, and where the time goes
    python benchmarks/repair.py --swarm         # the real sensing swarm (pso) against full knowledge

The map is :func:`throughput.random_blocked` (about 20% of the cells blocked, in
1 x 1 .. 4 x 4 blocks) with its corners cleared; the goal is the cell 4 from the
bottom-right corner, the 30 robots start as a 6 x 5 cluster in the top-left
corner. Every step:

1. the robots sense (:meth:`swarmpath.sensing.Belief.update`, radius ``R``, the given model);
2. the field repairs (:meth:`swarmpath.sensing.RepairableGeodesic.apply`, the figure);
3. every robot in turn takes one move of a shortest path on the believed map: to the
   free neighbour ``n`` not taken by another robot, with ``distance[n] < distance[here]``
   and the least ``move cost + distance[n]`` (the leader guide's rule); otherwise it stays.

The walk ends when a robot stands on the goal cell. A move is to a sensed cell
(all eight neighbours are within ``R >= sqrt 2``, and a diagonal neighbour a
line of sight misses is one the move may not reach), and the walk asserts that
no robot ever stands on a blocked cell of the true map.

Two repair schedules are measured (:meth:`swarmpath.sensing.RepairableGeodesic.apply`):

* ``complete``: every repair leaves the whole field exact (``apply(changes)``);
* ``bounded``: every repair stops once the robots' cells and the cells one move
  from them are exact (``apply(changes, watch=positions)``), the rest stays queued;
  the walk reads only those cells. At the end the queue is settled and the field
  checked against a full rebuild (``--check``).

The same walk is run with full knowledge: one geodesic field build on the true
map (``geodesic_distance`` + ``geodesic_field``), then the same moves on it.
The targets: a repair's median at most 1 ms a step, and the sensing run's total
(sensing, repairs and walk, the field's set-up included) within 3 times the
full-knowledge run's (build and walk). The walk step is compiled (numba, in this
script) so that both totals measure the fields, not Python.

``--swarm`` measures the real sensing swarm instead: the ``pso`` planner (rule
``--followers``, default ``frontier``; ``robots`` robots in the formation around the top-left
cell (1, 1)) on the same map with ``--sensing R`` against the same planner with
full knowledge (its field built once). Printed: the per-step repair times of the
swarm's loop (:func:`swarmpath.swarm.local.run_local_swarm`: bounded repairs at
the robots' and personal bests' cells), over the steps that repaired and over
all steps, and the two planners' totals (``solve``: planning, the walk, the
retraced path).

Times: wall (``time.perf_counter``) and CPU (``time.thread_time`` for a step's
parts, single-threaded kernels; ``time.process_time`` for totals, which include
the threaded passes of the set-up and the build). The machine is shared (other
jobs take cores and caches), so wall times swing by 2x; CPU times are steadier.
Totals are the best of ``--repeats`` runs, medians over all steps of all runs.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np
from numba import njit

sys.path.insert(0, str(Path(__file__).resolve().parent))
from throughput import random_blocked

TARGET_MEDIAN_S = 1e-3
TARGET_RATIO = 3.0

_OFFS = np.array([(0, -1), (1, -1), (1, 0), (1, 1), (0, 1), (-1, 1), (-1, 0), (-1, -1)], dtype=np.int64)


@njit(cache=True)
def walk_step(pos, dist, believed, truth, occ, goal_x, goal_y):
    """Every robot in turn one move of a shortest path on ``dist`` (see the module docstring).
    Returns True when a robot is on the goal cell."""
    h, w = dist.shape
    s2 = np.sqrt(2.0)
    at_goal = False
    for i in range(pos.shape[0]):
        x, y = pos[i, 0], pos[i, 1]
        here = dist[y, x]
        best = np.inf
        bm = -1
        for m in range(8):
            nx, ny = x + _OFFS[m, 0], y + _OFFS[m, 1]
            if nx < 0 or nx >= w or ny < 0 or ny >= h or believed[ny, nx] or occ[ny, nx]:
                continue
            if m & 1 and (believed[y, nx] or believed[ny, x]):
                continue
            d = dist[ny, nx]
            if not d < here:
                continue
            c = (s2 if m & 1 else 1.0) + d
            if c < best:
                best = c
                bm = m
        if bm >= 0:
            nx, ny = x + _OFFS[bm, 0], y + _OFFS[bm, 1]
            if truth[ny, nx]:
                raise RuntimeError("a robot entered a cell blocked on the true map")
            occ[y, x] = False
            occ[ny, nx] = True
            pos[i, 0], pos[i, 1] = nx, ny
        if pos[i, 0] == goal_x and pos[i, 1] == goal_y:
            at_goal = True
    return at_goal


def make_map(n: int, seed: int):
    from swarmpath.search.geodesic import geodesic_distance

    while True:
        truth = random_blocked(n, 0.2, seed)
        truth[:8, :8] = False
        truth[-8:, -8:] = False
        goal = (n - 5, n - 5)
        if np.isfinite(geodesic_distance(truth, goal)[1, 1]):
            return truth, goal
        seed += 1


def cluster(robots: int) -> np.ndarray:
    cols = 6
    return np.array([(1 + i % cols, 1 + i // cols) for i in range(robots)], dtype=np.int64)


def sensing_run(truth, goal, robots, radius, model, limit, bounded):
    from swarmpath.sensing import Belief, RepairableGeodesic, SensorModel

    clock, cpu, tcpu = time.perf_counter, time.process_time, time.thread_time
    w0, c0 = clock(), cpu()
    belief = Belief(truth.shape, SensorModel(radius, model))
    field = RepairableGeodesic(truth.shape, goal)
    init = (clock() - w0, cpu() - c0)
    pos = cluster(robots)
    occ = np.zeros(truth.shape, dtype=bool)
    occ[pos[:, 1], pos[:, 0]] = True
    believed = belief.believed_blocked
    dist = field.distance
    rows = []  # per step: sense wall, sense cpu, repair wall, repair cpu, walk wall, touched, changed, cells
    done = False
    while not done and len(rows) < limit:
        a, ac = clock(), tcpu()
        ch = belief.update(pos, truth)
        b, bc = clock(), tcpu()
        st = field.apply(ch, watch=pos if bounded else None)
        c, cc = clock(), tcpu()
        done = walk_step(pos, dist, believed, truth, occ, goal[0], goal[1])
        d = clock()
        rows.append((b - a, bc - ac, c - b, cc - bc, d - c, st.touched, st.changed, len(ch)))
    total = (clock() - w0, cpu() - c0)
    r = np.array(rows)
    return {"total": total, "init": init, "steps": len(rows), "done": done, "sense": r[:, 0], "sense_cpu": r[:, 1],
            "repair": r[:, 2], "repair_cpu": r[:, 3], "walk": r[:, 4], "touched": r[:, 5], "changed": r[:, 6],
            "cells": r[:, 7], "known": belief.known_fraction, "field": field, "belief": belief}


def full_run(truth, goal, robots, limit):
    from swarmpath.fields import geodesic_field
    from swarmpath.search.geodesic import geodesic_distance
    from swarmpath.world.grid import make_grid

    w0, c0 = time.perf_counter(), time.process_time()
    dist = np.ascontiguousarray(geodesic_distance(truth, goal))
    gz = np.zeros(truth.shape, dtype=bool)
    gz[goal[1], goal[0]] = True
    geodesic_field(make_grid(truth, np.zeros_like(gz), gz, goal_cell=goal), distance=dist)
    build = (time.perf_counter() - w0, time.process_time() - c0)
    pos = cluster(robots)
    occ = np.zeros(truth.shape, dtype=bool)
    occ[pos[:, 1], pos[:, 0]] = True
    steps = 0
    done = False
    while not done and steps < limit:
        done = walk_step(pos, dist, truth, truth, occ, goal[0], goal[1])
        steps += 1
    return {"total": (time.perf_counter() - w0, time.process_time() - c0), "build": build, "steps": steps,
            "done": done}


def swarm_report(truth, goal, args) -> None:
    """``--swarm``: the pso planner with sensing against full knowledge (see the module docstring)."""
    from swarmpath.planners import PlanHooks, make_planner
    from swarmpath.planners.solve import solve
    from swarmpath.problem import problem_from_blocked
    from swarmpath.sensing import SensorModel
    from swarmpath.swarm.local import run_local_swarm
    from swarmpath.swarm.params import SwarmParams
    from swarmpath.swarm.simulate import Recording

    hooks = PlanHooks(recording=Recording("none"))
    options = {"robots": args.robots}
    local_options = {**options, "followers": args.followers}
    small, sgoal = make_map(64, 0)  # warm-up: compile or load every kernel
    ps = problem_from_blocked(small, (1, 1), sgoal, goal_tolerance=0.0)
    solve(ps, "pso", options, hooks=hooks)
    solve(ps.with_world(sensor=SensorModel(args.radius, args.model)), "pso", local_options, hooks=hooks)
    p = problem_from_blocked(truth, (1, 1), goal, goal_tolerance=0.0, step_limit=args.limit)
    q = p.with_world(sensor=SensorModel(args.radius, args.model))
    fulls, sensing, steps = [], [], []
    for _ in range(args.repeats):  # interleaved, so that the machine's load falls on both alike
        p = problem_from_blocked(truth, (1, 1), goal, goal_tolerance=0.0, step_limit=args.limit)  # no cached distance
        w, c = time.perf_counter(), time.process_time()
        rf = solve(p, "pso", options, rng=0, hooks=hooks)
        fulls.append((time.perf_counter() - w, time.process_time() - c, rf))
        w, c = time.perf_counter(), time.process_time()
        rs = solve(q, "pso", local_options, rng=0, hooks=hooks)
        sensing.append((time.perf_counter() - w, time.process_time() - c, rs))
    cells = make_planner("pso", options).initial_cells(p)
    view = q.blind()
    for _ in range(args.repeats):
        run = run_local_swarm(replace_limit(view, args.limit), cells, SwarmParams(robots=args.robots),
                              np.random.default_rng(0), recording=Recording("none"), followers=args.followers)
        steps.append((np.array(run.repair_seconds), run.steps))
    rep = np.concatenate([s[0] for s in steps])
    n_all = sum(s[1] for s in steps)
    all_steps = np.concatenate([rep, np.zeros(max(n_all - len(rep), 0))])
    f = min(fulls, key=lambda r: r[1])
    s = min(sensing, key=lambda r: r[1])
    print(f"map {args.size} x {args.size}, {truth.mean():.1%} blocked, seed {args.seed}; goal {goal}; pso, "
          f"{args.robots} robots from (1, 1), R = {args.radius:g}, {args.model}; best of {args.repeats}")
    print(f"full knowledge: {f[2].status} in {f[2].steps} steps, {ms(f[0])} wall / {ms(f[1])} cpu")
    print(f"sensing: {s[2].status} in {s[2].steps} steps (first arrival), {s[2].summary['known_fraction']:.1%} "
          f"known, {s[2].summary['repairs']} repairs; {ms(s[0])} wall / {ms(s[1])} cpu")
    t = s[2].timings
    print("  of which (wall): " + ", ".join(f"{k} {ms(t[k + '_s'])}" for k in ("sense", "repair", "prepare", "step",
                                                                                "movers", "path")))
    met = "met" if np.median(rep) <= TARGET_MEDIAN_S else "MISSED"
    print(f"repair a step, the swarm's loop: median {ms(np.median(rep))} over the {len(rep)} steps that repaired, "
          f"{ms(np.median(all_steps))} over all {n_all} steps; p99 {ms(np.quantile(rep, 0.99))}, "
          f"max {ms(rep.max())}; target median <= {ms(TARGET_MEDIAN_S)}: {met}")
    rw, rc = s[0] / f[0], s[1] / f[1]
    print(f"sensing run against full knowledge: {rw:.2f}x wall, {rc:.2f}x cpu; target <= {TARGET_RATIO:g}x: "
          f"{'met' if max(rw, rc) <= TARGET_RATIO else ('met in cpu' if rc <= TARGET_RATIO else 'MISSED')}")


def replace_limit(problem, limit: int):
    from dataclasses import replace

    return replace(problem, given_step_limit=limit)


def ms(x: float) -> str:
    return f"{1e3 * x:.3f} ms"


def report(name: str, runs: list[dict], full: dict, args) -> None:
    best = min(runs, key=lambda r: r["total"][1])
    rep = np.concatenate([r["repair"] for r in runs])
    rep_cpu = np.concatenate([r["repair_cpu"] for r in runs])
    sense = np.concatenate([r["sense"] for r in runs])
    sense_cpu = np.concatenate([r["sense_cpu"] for r in runs])
    print(f"--- {name}: {best['steps']} steps, goal {'reached' if best['done'] else 'NOT reached'}, "
          f"{best['known']:.1%} of the map known at the end, {best['field'].pending} cells left queued")
    met = "met" if np.median(rep) <= TARGET_MEDIAN_S else "MISSED"
    print(f"repair a step ({len(rep)} steps): median {ms(np.median(rep))} wall / {ms(np.median(rep_cpu))} cpu, "
          f"mean {ms(rep.mean())} / {ms(rep_cpu.mean())}, p99 {ms(np.quantile(rep, 0.99))} / "
          f"{ms(np.quantile(rep_cpu, 0.99))}, max {ms(rep.max())} / {ms(rep_cpu.max())}; "
          f"target median <= {ms(TARGET_MEDIAN_S)}: {met}")
    print(f"repair total (best run) {ms(best['repair'].sum())} wall / {ms(best['repair_cpu'].sum())} cpu; "
          f"cells worked a step: median {int(np.median(best['touched']))}, max {int(best['touched'].max())}, "
          f"total {int(best['touched'].sum())}; values changed: total {int(best['changed'].sum())}")
    print(f"sensing + belief a step: median {ms(np.median(sense))} wall / {ms(np.median(sense_cpu))} cpu, "
          f"max {ms(sense.max())} / {ms(sense_cpu.max())}")
    tw, tc = best["total"]
    print(f"run total {ms(tw)} wall / {ms(tc)} cpu (set-up {ms(best['init'][0])} / {ms(best['init'][1])}, "
          f"sensing {ms(best['sense'].sum())} / {ms(best['sense_cpu'].sum())}, repair {ms(best['repair'].sum())} / "
          f"{ms(best['repair_cpu'].sum())}, walk {ms(best['walk'].sum())} wall)")
    rw, rc = tw / full["total"][0], tc / full["total"][1]
    print(f"against full knowledge: {rw:.2f}x wall, {rc:.2f}x cpu; target <= {TARGET_RATIO:g}x: "
          f"{'met' if max(rw, rc) <= TARGET_RATIO else ('met in cpu' if rc <= TARGET_RATIO else 'MISSED')}")
    if args.check:
        from swarmpath.search.geodesic import geodesic_distance

        f = best["field"]
        f.settle()
        ref = geodesic_distance(best["belief"].believed_blocked, best["field"].goal_cell)
        print(f"check: after settling, the distance equals a full rebuild on the final believed map: "
              f"{np.array_equal(ref, f.distance)}")
    if args.profile:
        r = best
        print("slowest repairs (step: ms wall, ms cpu, cells changed on the map, cells worked, values changed):")
        for s in np.argsort(r["repair_cpu"])[::-1][:8]:
            print(f"  {s}: {1e3 * r['repair'][s]:.3f}, {1e3 * r['repair_cpu'][s]:.3f}, {int(r['cells'][s])}, "
                  f"{int(r['touched'][s])}, {int(r['changed'][s])}")
        k, c0 = np.polyfit(r["touched"], r["repair_cpu"], 1)
        print(f"repair cpu ~ {1e6 * c0:.1f} us + {1e9 * k:.1f} ns a cell worked")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--size", type=int, default=1024)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--robots", type=int, default=30)
    ap.add_argument("--radius", type=float, default=8.0)
    ap.add_argument("--model", choices=("los", "disc"), default="los")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--limit", type=int, default=20_000, help="step limit of a walk")
    ap.add_argument("--schedule", choices=("both", "complete", "bounded"), default="both")
    ap.add_argument("--check", action="store_true", help="settle and compare with a full rebuild at the end")
    ap.add_argument("--profile", action="store_true", help="the slowest repairs, and the cost a cell")
    ap.add_argument("--swarm", action="store_true", help="the pso planner with sensing against full knowledge")
    ap.add_argument("--followers", default="frontier", help="--swarm: the pso rule with sensing (default frontier)")
    args = ap.parse_args(argv)

    truth, goal = make_map(args.size, args.seed)
    if args.swarm:
        swarm_report(truth, goal, args)
        return 0
    small, sgoal = make_map(64, 0)  # warm-up: compile or load every kernel
    for bounded in (False, True):
        sensing_run(small, sgoal, 5, args.radius, args.model, 200, bounded)
    full_run(small, sgoal, 5, 200)

    schedules = ["complete", "bounded"] if args.schedule == "both" else [args.schedule]
    runs = {s: [] for s in schedules}
    fulls = []
    for _ in range(args.repeats):  # interleaved, so that the machine's load falls on all alike
        fulls.append(full_run(truth, goal, args.robots, args.limit))
        for s in schedules:
            runs[s].append(sensing_run(truth, goal, args.robots, args.radius, args.model, args.limit, s == "bounded"))
    full = min(fulls, key=lambda r: r["total"][1])
    print(f"map {args.size} x {args.size}, {truth.mean():.1%} blocked, seed {args.seed}; goal {goal}; "
          f"{args.robots} robots, R = {args.radius:g}, {args.model}; best of {args.repeats}")
    print(f"full knowledge: {full['steps']} steps, total {ms(full['total'][0])} wall / {ms(full['total'][1])} cpu "
          f"(build {ms(full['build'][0])} / {ms(full['build'][1])})")
    for s in schedules:
        report(s, runs[s], full, args)
    return 0


if __name__ == "__main__":
    sys.exit(main())
