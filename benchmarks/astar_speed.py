"""A* end to end on 1024 x 1024 and on the shipped map (issue 13's targets: 40 ms and 5 ms).

Run from a checkout::

    python benchmarks/astar_speed.py            # 9 far-apart pairs on a 1024 x 1024 map, 20% blocked
    python benchmarks/astar_speed.py --quick    # 3 pairs

"End to end in the library" is :func:`swarmpath.planners.solve.solve` on a
:class:`~swarmpath.problem.Problem` built beforehand: the legal move bits of
the grid, the search, the path and the result with its ``expanded`` layer.
The problem's own set-up (:func:`~swarmpath.problem.problem_from_blocked`:
the obstacle matrix's vicinity and the reachability labelling, shared by every
planner) is printed apart. Beside it, in the same process and alternately,
the one-to-all Dijkstra of the ``geodesic`` field on the same grid
(:func:`swarmpath.search.geodesic.geodesic_distance`) as a yardstick: on a
shared machine compare the ratio, which the load moves much less than the
times.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from throughput import random_blocked  # noqa: E402

from swarmpath.planners.solve import solve  # noqa: E402
from swarmpath.problem import problem_from_blocked, reachable_cells  # noqa: E402
from swarmpath.search.geodesic import geodesic_distance  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]


def far_pairs(blocked: np.ndarray, k: int, seed: int = 0) -> list[tuple[tuple[int, int], tuple[int, int]]]:
    """``k`` start/goal pairs on the largest free component, more than 1 000 cells apart (Manhattan)."""
    reach = reachable_cells(blocked, _a_free_cell(blocked))
    cells = np.argwhere(reach)
    rng = np.random.default_rng(seed)
    pairs = []
    while len(pairs) < k:
        (sy, sx), (gy, gx) = cells[rng.integers(len(cells), size=2)]
        if abs(int(sx) - int(gx)) + abs(int(sy) - int(gy)) > 1000:
            pairs.append(((int(sx), int(sy)), (int(gx), int(gy))))
    return pairs


def _a_free_cell(blocked: np.ndarray) -> tuple[int, int]:
    h, w = blocked.shape
    y, x = np.argwhere(~blocked[h // 2 - 50: h // 2 + 50, w // 2 - 50: w // 2 + 50])[0]
    return int(x + w // 2 - 50), int(y + h // 2 - 50)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true", help="3 pairs instead of 9")
    args = ap.parse_args(argv)
    blocked = random_blocked(1024, 0.2, 1)
    pairs = far_pairs(blocked, 3 if args.quick else 9)
    warm = problem_from_blocked(blocked, *pairs[0], step_limit=10**6)
    solve(warm, "astar")
    geodesic_distance(blocked, pairs[0][1])
    ends, setups, yard, expanded = [], [], [], []
    for s, g in pairs:
        t = time.perf_counter()
        p = problem_from_blocked(blocked, s, g, step_limit=10**6)
        setups.append(time.perf_counter() - t)
        t = time.perf_counter()
        r = solve(p, "astar")
        ends.append(time.perf_counter() - t)
        assert r.success, (s, g, r.reason)
        expanded.append(r.stats["expanded"])
        t = time.perf_counter()
        geodesic_distance(blocked, g)
        yard.append(time.perf_counter() - t)
    ratio = np.median(np.array(ends) / np.array(yard))
    load = ", ".join(f"{x:.2f}" for x in os.getloadavg())
    print(f"load average {load}")
    print(f"astar 1024 end to end (solve)    median {1e3 * np.median(ends):7.1f} ms   (min {1e3 * min(ends):.1f}, "
          f"max {1e3 * max(ends):.1f}; {int(np.median(expanded))} nodes expanded median: jump points)   target <= 40 ms: "
          f"{'met' if np.median(ends) <= 0.040 else 'NOT MET'}")
    print(f"problem set-up (not in the above) median {1e3 * np.median(setups):7.1f} ms")
    print(f"one-to-all Dijkstra, same grid   median {1e3 * np.median(yard):7.1f} ms   A* / Dijkstra {ratio:.2f} "
          "(paired median)")
    scen = ROOT / "examples" / "maps"
    maps = sorted(scen.glob("rmtst01.map.scen")) if scen.is_dir() else []
    if maps:
        from swarmpath.bench import BenchSettings, load_scenarios
        from swarmpath.bench.execute import run_row

        bench_map = load_scenarios([maps[0]])[0]
        settings = BenchSettings(planner="astar")
        times = []
        for row in bench_map.rows:
            t = time.perf_counter()
            run_row(bench_map.blocked, row, settings)
            times.append(time.perf_counter() - t)
        rows = bench_map.rows
        print(f"astar {maps[0].name}: {len(rows)} rows, bench row median {1e3 * np.median(times):.1f} ms   "
              f"target <= 5 ms: {'met' if np.median(times) <= 0.005 else 'NOT MET'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
