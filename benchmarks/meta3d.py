"""The metaheuristics in voxel worlds: success and median length ratio per planner and family.

For every family of :mod:`swarmpath.world.generate` and every seed, a world of side
``--size`` with its own start and goal plus ``--rows - 1`` pairs drawn by the seed (the rows
``swarmpath generate FAMILY OUT --seed S --problems R`` writes, optimal lengths by the voxel
search), planned with goal tolerance 0 by each planner's default options. ``--size`` takes
a comma list of sides; ``violations`` counts the motion-rule breaks over every robot's
recorded steps (:func:`swarmpath.swarm.motion.count_violations`):

    PYTHONPATH=src python benchmarks/meta3d.py --planners ga,sa --seeds 3 --rows 3 --size 24
    PYTHONPATH=src python benchmarks/meta3d.py --planners aco --seeds 3 --rows 3 --size 16,32
"""

from __future__ import annotations

import argparse
import math
import time
from statistics import median

import numpy as np

from swarmpath.planners import get_spec
from swarmpath.planners.solve import solve
from swarmpath.search.geodesic import voxel_distance
from swarmpath.problem import problem_from_blocked
from swarmpath.swarm.motion import count_violations as count_violations3
from swarmpath.world.generate_files import _problems
from swarmpath.world.generate import VOXEL_FAMILIES, generate_voxels


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--planners", default="ga,sa")
    ap.add_argument("--families", default=",".join(VOXEL_FAMILIES))
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--rows", type=int, default=3)
    ap.add_argument("--size", default="24", help="sides of the worlds, a comma list")
    a = ap.parse_args()
    print(f"{'planner':8} {'family':8} {'size':>4} {'runs':>4} {'success':>8} {'median ratio':>12} {'max ratio':>9} "
          f"{'median s':>8} {'violations':>10}")
    for name in a.planners.split(","):
        spec = get_spec(name)
        for family, size in ((f, int(n)) for f in a.families.split(",") for n in a.size.split(",")):
            ratios, times, ok, runs, bad = [], [], 0, 0, 0
            for seed in range(a.seeds):
                b, s, g = generate_voxels(family, size, np.random.default_rng(seed))
                for start, goal, optimal in _problems(b, s, g, a.rows, seed, voxel_distance):
                    problem = problem_from_blocked(b, start, goal, goal_tolerance=0.0)
                    t = time.perf_counter()
                    res = solve(problem, name, spec.parse({}), rng=np.random.default_rng(seed))
                    times.append(time.perf_counter() - t)
                    runs += 1
                    if res.frames is not None:
                        bad += count_violations3(b, res.frames)
                    if res.success and optimal > 0:
                        ok += 1
                        ratios.append(res.path_length / optimal)
            med = median(ratios) if ratios else math.nan
            top = max(ratios) if ratios else math.nan
            print(f"{name:8} {family:8} {size:4d} {runs:4d} {100 * ok / runs:7.1f}% {med:12.4f} {top:9.4f} "
                  f"{median(times):8.2f} {bad:10d}", flush=True)


if __name__ == "__main__":
    main()
