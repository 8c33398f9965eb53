"""The sensing swarm in generated voxel worlds: success, steps and motion-rule breaks.

Run from the repository root::

    python benchmarks/sensing_swarm3d.py                         # 4 families x sides 16, 24 x 4 seeds
    python benchmarks/sensing_swarm3d.py --sizes 32 --instances 2 --followers frontier
    python benchmarks/sensing_swarm3d.py --movers 10                # with 10 random walkers

For each family of :mod:`swarmpath.world.generate` (cup, floors, pillars, blobs),
side of ``--sizes`` and seed ``0 .. --instances - 1``, the world with its start and goal
(:func:`~swarmpath.world.generate.generate_voxels`) is planned by ``pso`` with
``--robots`` robots sensing (:func:`swarmpath.planners.pso.plan_voxels` on a problem with a
sensor), for each rule of ``--followers``, range ``R`` of ``--ranges`` and sensor model
(``los``, ``disc``), goal tolerance 0, among ``--movers`` random walkers (seeded by the
world's seed). Printed per family, side, rule, ``R`` and model:
success, median and largest steps to the first arrival, median path length over the
optimum (scipy's Dijkstra, :func:`swarmpath.search.oracle.voxel_distance_oracle`), the
motion-rule breaks over every recorded step (:func:`~swarmpath.swarm.motion.count_violations`)
and the median wall time of a plan; the last row is the whole set.
"""

from __future__ import annotations

import argparse
import time
from dataclasses import replace

import numpy as np

from swarmpath.planners import get_spec
from swarmpath.planners.pso import plan_voxels
from swarmpath.search.oracle import voxel_distance_oracle
from swarmpath.sensing.sensors import SensorModel
from swarmpath.swarm.team import TEAM_RULES
from swarmpath.swarm.motion import count_violations as count_violations3
from swarmpath.problem import problem_from_blocked as problem_from_voxels
from swarmpath.world.generate import VOXEL_FAMILIES, generate_voxels


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--sizes", type=int, nargs="+", default=[16, 24])
    ap.add_argument("--instances", type=int, default=4)
    ap.add_argument("--ranges", type=float, nargs="+", default=[4.0])
    ap.add_argument("--followers", nargs="+", default=list(TEAM_RULES), choices=TEAM_RULES)
    ap.add_argument("--robots", type=int, default=30)
    ap.add_argument("--movers", type=int, default=0)
    args = ap.parse_args(argv)
    spec = get_spec("pso")
    runs = solved = breaks = 0
    every = []
    print(f"{'family':8} {'side':>4} {'rule':8} {'R':>3} {'model':5} {'runs':>4} {'success':>7} {'steps':>6} "
          f"{'max':>5} {'ratio':>6} {'breaks':>6} {'time_s':>7}")
    for family in VOXEL_FAMILIES:
        for size in args.sizes:
            worlds = []
            for seed in range(args.instances):
                b, s, g = generate_voxels(family, size, np.random.default_rng(seed))
                p = problem_from_voxels(b, s, g, goal_tolerance=0.0)
                p = replace(p, walkers=args.movers, mover_seed=seed)
                worlds.append((b, p, float(voxel_distance_oracle(b, s)[g[2], g[1], g[0]])))
            for rule in args.followers:
                options = spec.parse({"robots": args.robots, "followers": rule})
                for r in args.ranges:
                    for model in ("los", "disc"):
                        ok, steps, ratios, times, bad = 0, [], [], [], 0
                        for b, p, optimal in worlds:
                            t = time.perf_counter()
                            res = plan_voxels(replace(p, sensor=SensorModel(r, model)), options,
                                              np.random.default_rng(0))
                            times.append(time.perf_counter() - t)
                            bad += count_violations3(b, res.frames)
                            if res.success:
                                ok += 1
                                steps.append(res.steps)
                                ratios.append(res.path_length / optimal)
                        runs, solved, breaks = runs + len(worlds), solved + ok, breaks + bad
                        every.extend(ratios)
                        print(f"{family:8} {size:4d} {rule:8} {r:3g} {model:5} {len(worlds):4d} "
                              f"{ok / len(worlds):7.0%} {int(np.median(steps)) if steps else 0:6d} "
                              f"{max(steps, default=0):5d} {np.median(ratios) if ratios else np.nan:6.3f} "
                              f"{bad:6d} {np.median(times):7.3f}", flush=True)
    print(f"{'all':8} {'':>4} {'':8} {'':>3} {'':5} {runs:4d} {solved / runs:7.0%} {'':>6} {'':>5} "
          f"{np.median(every):6.3f} {breaks:6d}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
