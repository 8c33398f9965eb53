"""The swarm step against what its memory traffic alone costs: where the time goes.

Run from a checkout::

    python benchmarks/swarm_ceiling.py                    # 10,000 and 100,000 robots
    python benchmarks/swarm_ceiling.py --robots 10000 --rounds 7

The set-up is ``throughput.py``'s ``swarm`` figure (1024 x 1024 arena, about 20%
obstacles, the geodesic field, the formation from (4, 4), seeds 7 and 8). The
swarm first runs half the figure's steps, so the crowd has spread as it does in
the figure; from that state, in one process and alternating round after round:

* ``step``: the compiled step (:class:`swarmpath.swarm.fast.FastSwarm`) on one
  thread and on two, the figure's number of steps, rounds of claims 3 (the
  default) and 1 (the rules' first round only);
* ``traffic``: a kernel that makes round 1's loads and stores and nothing else,
  the same number of robot-steps from the same robot cells (the per-robot arrays
  read in order: cell, velocity, personal best and its power, power now; the
  legal bits, the 3 x 3 block of the robot map and the power under the robot; the
  occupancy cell of the move its velocity points to; the velocity, power now and
  wait grid written), robots never moving, one barrier a step on two threads:
  the ceiling of a step that touches what round 1 touches;
* ``traffic + draws``: the same with each robot's four PCG64 draws, as the
  step draws them (:func:`swarmpath.kernels.swarm_draws.robot_draws`).

It prints the medians in M robot-steps/s and each row's share of the ceiling.
"""

from __future__ import annotations

import argparse
import threading
import time

import numpy as np
from numba import njit

from swarmpath.kernels.rng import RngLink
from swarmpath.kernels.swarm_draws import gen_load, gen_skip, robot_draws
from swarmpath.kernels.sync import barrier

#: Steps of ``throughput.py``'s swarm figure, by swarm size.
STEPS = {10_000: 600, 100_000: 100}


@njit(cache=True, nogil=True)
def traffic(tid, nt, bar, pos, vel, pbest, pbp, pnow, legal, rmap, power, occ, wgrid, rs, steps, draws):
    """``steps`` passes of round 1's loads and stores over this thread's robots (``draws``:
    with each robot's four draws); returns a checksum so that nothing is optimised away."""
    n = pos.shape[0]
    lo = tid * n // nt
    hi = (tid + 1) * n // nt
    h, w = occ.shape
    acc = 0.0
    st = gen_load(rs)
    for k in range(steps):
        sa = gen_skip(st, 2 * lo)
        sb = gen_skip(st, 2 * n + 2 * lo)
        for i in range(lo, hi):
            a0 = a1 = b0 = b1 = 0.5
            if draws:
                sa, sb, a0, a1, b0, b1 = robot_draws(sa, sb)
            px = pos[i, 0]
            py = pos[i, 1]
            p = pnow[i]
            if p > pbp[i]:
                pbp[i] = p
            vx = 0.7 * vel[i, 0] + a0 * (pbest[i, 0] - px) + b0 * 0.01
            vy = 0.7 * vel[i, 1] + a1 * (pbest[i, 1] - py) + b1 * 0.01
            bits = np.int64(legal[py, px])
            held = (np.int64(rmap[py, px]) + rmap[py, px + 1] + rmap[py, px + 2] + rmap[py + 1, px]
                    + rmap[py + 1, px + 2] + rmap[py + 2, px] + rmap[py + 2, px + 1] + rmap[py + 2, px + 2])
            tx = min(max(px + (1 if vx > 0.5 else (-1 if vx < -0.5 else 0)), 0), w - 1)
            ty = min(max(py + (1 if vy > 0.5 else (-1 if vy < -0.5 else 0)), 0), h - 1)
            acc += occ[ty, tx] + bits + held
            wgrid[py, px] = np.int32(k)
            vel[i, 0] = vx
            vel[i, 1] = vy
            pnow[i] = power[py, px]
        barrier(bar, nt)
    return acc


def run_traffic(nt: int, arrays: tuple, rs: np.ndarray, steps: int, draws: bool) -> float:
    """Seconds of :func:`traffic` on ``nt`` threads."""
    bar = np.zeros(16, dtype=np.int64)
    args = (nt, bar, *arrays, rs, steps, draws)
    helpers = [threading.Thread(target=traffic, args=(t, *args)) for t in range(1, nt)]
    t0 = time.perf_counter()
    for h in helpers:
        h.start()
    traffic(0, *args)
    for h in helpers:
        h.join()
    return time.perf_counter() - t0


def main(argv: list[str] | None = None) -> int:
    from throughput import arena_grid

    from swarmpath.fields import build_field
    from swarmpath.swarm.fast import FastSwarm
    from swarmpath.swarm.params import SwarmParams
    from swarmpath.swarm.state import Arena2D, formation, init_swarm

    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--robots", type=int, action="append", choices=sorted(STEPS))
    ap.add_argument("--rounds", type=int, default=5, help="alternating rounds (medians are printed)")
    args = ap.parse_args(argv)
    grid = arena_grid(1024)
    world = Arena2D.create(build_field(grid, "geodesic"), grid.blocked, grid.goal_cell)
    for robots in args.robots or sorted(STEPS):
        steps = STEPS[robots]
        cells = formation(~grid.blocked, (4, 4), robots, grid.blocked)
        rng = np.random.default_rng(8)
        params = {r: SwarmParams(robots=robots, rounds=r) for r in (1, 3)}
        start = FastSwarm(world, init_swarm(cells, world, params[3], np.random.default_rng(7)), params[3])
        buf = np.zeros((steps, 2), dtype=np.int64)
        lead = np.zeros(steps, dtype=np.int64)
        start.advance(rng, steps // 2, trail=buf, leaders=lead)  # the crowd spread as in the figure
        state, rs = start.state(), RngLink(rng).load()
        s = start.arrays
        times: dict[str, list[float]] = {}
        for _ in range(args.rounds):
            for nt in (1, 2):
                for r in (3, 1):
                    eng = FastSwarm(world, state, params[r], threads=nt)
                    g = np.random.default_rng(9)
                    t0 = time.perf_counter()
                    eng.advance(g, steps, trail=buf, leaders=lead)
                    times.setdefault(f"step, rounds {r}, {nt} thread{'s' * (nt > 1)}", []).append(
                        time.perf_counter() - t0)
                for draws in (False, True):
                    arrays = (s.pos.copy(), s.vel.copy(), s.pbest.copy(), s.pbp.copy(), s.pnow.copy(), s.legal,
                              s.rmap, s.power, s.occ.copy(), s.wgrid.copy())
                    dt = run_traffic(nt, arrays, rs.copy(), steps, draws)
                    times.setdefault(f"traffic{' + draws' if draws else ''}, {nt} thread{'s' * (nt > 1)}",
                                     []).append(dt)
        ceiling = robots * steps / np.median(times["traffic, 2 threads"])
        print(f"{robots} robots, {steps} steps from step {steps // 2}, median of {args.rounds} rounds:")
        for name, ts in times.items():
            rate = robots * steps / np.median(ts)
            print(f"  {name:<32} {rate / 1e6:7.1f} M robot-steps/s   {rate / ceiling:5.2f} of the ceiling"
                  f"   ({min(ts):.3f}-{max(ts):.3f} s)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
