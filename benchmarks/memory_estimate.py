"""The memory estimate of a run against the peak it measures, planner by planner.

Run from the repository root::

    python benchmarks/memory_estimate.py               # 160 x 160 and 512 x 512
    python benchmarks/memory_estimate.py --sizes 1024

Each map is open but for two long walls (a zig-zag from the top-left corner to the
bottom-right one). Every planner runs once to compile, then again under ``tracemalloc``
(which sees numpy's buffers) recording every frame; the line gives that peak, the estimate
of :func:`swarmpath.memory.estimate` and their ratio. A ratio of at least 1 means the
estimate covers the run: a run refused by it would have passed the cap.
"""

from __future__ import annotations

import argparse
import tracemalloc

import numpy as np

from swarmpath.memory import estimate
from swarmpath.planners import get_spec
from swarmpath.planners.base import PlanHooks
from swarmpath.planners.solve import solve
from swarmpath.run import make_problem
from swarmpath.swarm.simulate import Recording
from swarmpath.world.grid import MatrixValues
from swarmpath.world.sources import Source

PLANNERS = ("astar", "dstar-lite", "apf", "ga", "sa", "pso", "aco")


def zigzag(n: int) -> Source:
    blocked = np.zeros((n, n), dtype=bool)
    blocked[n // 3, : 2 * n // 3] = True
    blocked[2 * n // 3, n // 3:] = True
    return Source("", "map", blocked, None, 1.0)


def measure(planner: str, n: int) -> tuple[int, int]:
    """``(measured peak, estimate)`` in bytes."""
    spec = get_spec(planner)
    opts = spec.parse({"iterations": 3} if planner == "aco" else {"generations": 10} if planner == "ga" else {})
    problem = make_problem(zigzag(n), robots=spec.agents_of(opts), values=MatrixValues(), start=(1, 1),
                           goal=(n - 2, n - 2), goal_tolerance=None, steps=None)
    solve(problem, spec, opts, rng=np.random.default_rng(0), hooks=PlanHooks())
    tracemalloc.start()
    try:
        solve(problem, spec, opts, rng=np.random.default_rng(0), hooks=PlanHooks(recording=Recording("all")))
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    parts = estimate(problem, spec, opts, Recording("all"))
    parts.pop("steps")
    return peak, sum(parts.values())


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", type=int, nargs="+", default=[160, 512])
    ap.add_argument("--planners", nargs="+", default=list(PLANNERS))
    args = ap.parse_args()
    print("| map | planner | measured peak, MiB | estimate, MiB | estimate / peak |")
    print("|---|---|---|---|---|")
    worst = float("inf")
    for n in args.sizes:
        for planner in args.planners:
            peak, est = measure(planner, n)
            worst = min(worst, est / peak)
            print(f"| {n}x{n} | {planner} | {peak / 2**20:.1f} | {est / 2**20:.1f} | {est / peak:.2f} |", flush=True)
    print(f"\nsmallest estimate / peak: {worst:.2f} ({'covers' if worst >= 1 else 'BELOW'} every measured peak)")


if __name__ == "__main__":
    main()
