"""D* Lite with a 3D sensor on generated voxel worlds: success and path length over the optimum.

Run from the repository root::

    python benchmarks/dstar_lite3d.py                       # 4 families x 4 seeds, side 24
    python benchmarks/dstar_lite3d.py --instances 2 --size 16
    python benchmarks/dstar_lite3d.py --walkers 0 8 --ranges 4   # also among 8 random walkers

For each family of :mod:`swarmpath.world.generate` (cup, floors, pillars, blobs)
and seeds ``0 .. --instances - 1``, the world of side ``--size`` with its start and goal
(:func:`~swarmpath.world.generate.generate_voxels`) is planned by ``dstar-lite``
for each sensing range ``R`` of ``--ranges`` and each sensor model (``los``, ``disc``),
goal tolerance 0, the default step limit, and among each count of random walkers of ``--walkers``
(placed from the movers' own stream of seed ``1000 + seed``). The optimum is scipy's Dijkstra on the
26-neighbour graph (:func:`swarmpath.search.geodesic.voxel_distance_oracle`). Printed per
family, ``R`` and model: success, median and largest path length over optimal (solved
runs), median steps and median wall time of a plan; the last rows are the whole set, by walkers.
"""

from __future__ import annotations

import argparse
import time
from itertools import product
from dataclasses import replace

import numpy as np

from swarmpath.planners import get_spec
from swarmpath.planners.dstar_lite import plan_dstar_lite3
from swarmpath.search.oracle import voxel_distance_oracle
from swarmpath.sensing.sensors import SensorModel
from swarmpath.problem import problem_from_blocked
from swarmpath.world.generate import VOXEL_FAMILIES, generate_voxels


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--size", type=int, default=24)
    ap.add_argument("--instances", type=int, default=4)
    ap.add_argument("--ranges", type=float, nargs="+", default=[4.0, 8.0])
    ap.add_argument("--walkers", type=int, nargs="+", default=[0])
    args = ap.parse_args(argv)
    options = get_spec("dstar-lite").options()
    rows, every = [], []
    print(f"{'family':8} {'R':>3} {'model':5} {'walk':>4} {'runs':>4} {'success':>7} {'median':>7} {'max':>6} "
          f"{'steps':>6} {'time_s':>7}")
    for family in VOXEL_FAMILIES:
        worlds = []
        for seed in range(args.instances):
            b, s, g = generate_voxels(family, args.size, np.random.default_rng(seed))
            p = problem_from_blocked(b, s, g, goal_tolerance=0.0)
            worlds.append((p, float(voxel_distance_oracle(b, s)[g[2], g[1], g[0]]), seed))
        for r, model, k in product(args.ranges, ("los", "disc"), args.walkers):
            ratios, ok, steps, times = [], 0, [], []
            for p, optimal, seed in worlds:
                t = time.perf_counter()
                q = replace(p, sensor=SensorModel(r, model), walkers=k, mover_seed=1000 + seed)
                res = plan_dstar_lite3(q, options)
                times.append(time.perf_counter() - t)
                if res.success:
                    ok += 1
                    ratios.append(res.path_length / optimal)
                    steps.append(res.steps)
            every.extend((k, v) for v in ratios)
            rows.append((family, r, model, k, len(worlds), ok))
            print(f"{family:8} {r:3g} {model:5} {k:4d} {len(worlds):4d} {ok / len(worlds):7.0%} "
                  f"{np.median(ratios):7.3f} {max(ratios):6.3f} {int(np.median(steps)):6d} "
                  f"{np.median(times):7.3f}")
    for k in args.walkers:
        runs, solved = sum(r[4] for r in rows if r[3] == k), sum(r[5] for r in rows if r[3] == k)
        ratios = [v for w, v in every if w == k]
        print(f"{'all':8} {'':>3} {'':5} {k:4d} {runs:4d} {solved / runs:7.0%} {np.median(ratios):7.3f} "
              f"{max(ratios):6.3f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
