"""Throughput of the environments (issue 17): agent-steps per second with observations.

Run from a checkout (``benchmarks/throughput.py --only env`` runs it in its own process)::

    python benchmarks/env_bench.py            # one line per figure
    python benchmarks/env_bench.py --quick    # fewer steps (a smoke run)

A 256 x 256 map with 15% random obstacles (seeded), robots in the formation of the ``pso``
planner round a corner cell, random actions drawn beforehand (seeded), view R = 5. Every
step moves all robots and builds every robot's ``(5, 11, 11)`` window and vector:

* ``env core N``: :meth:`SwarmCore.step` and :func:`observe_all` (the arrays every view shares;
  what a vectorised learner reads), full knowledge;
* ``env core N sensing 5``: the same with a line-of-sight sensor of R = 5 (the shared map,
  its field repaired every step);
* ``env core N mapf`` and ``env core N lifelong``: the tasks with own goals (starts and goals
  drawn in the map's largest free region; lifelong: a new goal on arrival);
* ``env parallel N``: the PettingZoo ``ParallelEnv.step`` with dicts of actions, observations,
  rewards and infos, one entry per agent.

Timings use ``time.perf_counter`` after a warm-up of 20 steps; the detail gives the CPU time
of the process too (the machine is shared: wall time counts the others' load).
"""

from __future__ import annotations

import argparse
import time

import numpy as np

SIZE = 256
VIEW = 5
STEPS = {100: 3000, 1000: 600}


def _map():
    from swarmpath.world.sources import Source

    rng = np.random.default_rng(256)
    blocked = rng.random((SIZE, SIZE)) < 0.15
    blocked[:24, :64] = False
    blocked[-8:, -8:] = False
    return Source("random-256", "image", blocked, None, 1.0)


def _options(robots: int, **extra):
    if extra.get("task") in ("mapf", "lifelong"):  # starts and goals drawn from the reset's seed
        return dict(world=_map(), robots=robots, view=VIEW, max_steps=10**7, **extra)
    return dict(world=_map(), start=(8, 8), goal=(SIZE - 2, SIZE - 2), robots=robots, view=VIEW,
                max_steps=10**7, goal_tolerance=0, **extra)


def core_figure(robots: int, steps: int, **extra) -> dict:
    from swarmpath.env import EnvOptions, SwarmCore
    from swarmpath.env.observations import observe_all

    core = SwarmCore(EnvOptions(**_options(robots, **extra)))
    core.reset(0)
    acts = np.random.default_rng(1).integers(0, 9, (steps + 20, robots))
    buf = np.empty((robots, 5 * (2 * VIEW + 1) ** 2 + 4), dtype=np.float32)
    for k in range(20):
        core.step(acts[k])
        observe_all(core, buf)
    t, c = time.perf_counter(), time.process_time()
    for k in range(20, steps + 20):
        core.step(acts[k])
        observe_all(core, buf)
    dt, dc = time.perf_counter() - t, time.process_time() - c
    label = f"env core {robots}" + (f" sensing {extra['sensing']:g}" if extra.get("sensing") else "") + (
        f" {extra['task']}" if extra.get("task") else "")
    return {"figure": label, "value": robots * steps / dt, "unit": "agent-steps/s",
            "detail": f"{steps} steps in {dt:.3f} s ({robots * steps / dc / 1e6:.2f} M agent-steps per CPU second)"}


def parallel_figure(robots: int, steps: int) -> dict:
    from swarmpath.env import parallel_env

    env = parallel_env(**_options(robots))
    env.reset(seed=0)
    acts = np.random.default_rng(1).integers(0, 9, (steps + 5, robots)).tolist()
    names = env.possible_agents
    for k in range(5):
        env.step(dict(zip(names, acts[k])))
    t, c = time.perf_counter(), time.process_time()
    for k in range(5, steps + 5):
        env.step(dict(zip(names, acts[k])))
    dt, dc = time.perf_counter() - t, time.process_time() - c
    return {"figure": f"env parallel {robots}", "value": robots * steps / dt, "unit": "agent-steps/s",
            "detail": f"{steps} steps in {dt:.3f} s ({robots * steps / dc / 1e6:.2f} M agent-steps per CPU second)"}


def figures(quick: bool = False) -> list[dict]:
    rows = []
    for robots, steps in STEPS.items():
        steps = steps // (10 if quick else 1)
        rows.append(core_figure(robots, steps))
        rows.append(core_figure(robots, steps, sensing=5))
        rows.append(core_figure(robots, steps, task="mapf"))
        rows.append(core_figure(robots, steps, task="lifelong"))
        rows.append(parallel_figure(robots, max(steps // 4, 10)))
    return rows


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true", help="fewer steps: a smoke run, not the figures")
    a = ap.parse_args(argv)
    for r in figures(a.quick):
        print(f"{r['figure']:28s} {r['value'] / 1e6:6.2f} M agent-steps/s   {r['detail']}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
