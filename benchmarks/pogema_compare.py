"""Agent-steps per second of POGEMA and of swarmpath's ``mapf`` task on the same maps and agent counts.

POGEMA lives in a virtual environment of its own (it pins its own gymnasium and pydantic);
the script runs in both, and the maps go from one to the other as ``.npy`` files::

    python -m venv /work/pogema-venv && /work/pogema-venv/bin/pip install pogema
    /work/pogema-venv/bin/python benchmarks/pogema_compare.py pogema --out /tmp/pogema-maps
    python benchmarks/pogema_compare.py swarmpath --maps /tmp/pogema-maps

``pogema`` builds POGEMA's random maps (``GridConfig(size=64, density=0.3, seed=1)``), saves
each obstacle grid, and times ``env.step`` with random actions (5 moves) for 64, 256 and 1,000
agents, ``obs_radius=5``, ``on_target="finish"`` (POGEMA's multi-agent pathfinding) and
``"restart"`` (its lifelong mode), through its own interface (lists, one entry per agent) and
its PettingZoo ``ParallelEnv`` (``pogema.integrations.pettingzoo``, dicts per agent). ``swarmpath`` loads the same grids and times the ``mapf`` and
``lifelong`` tasks with the same agent counts, view R = 5 and random actions (9 moves), in
two ways: ``core`` (:meth:`SwarmCore.step` and every agent's window and vector in one array,
what a batched learner reads) and ``parallel`` (the PettingZoo ``ParallelEnv.step``, a dict
entry per agent). Every figure counts a step's observations. The ratios are of agent-steps per
CPU second of the process (the machine is shared: wall time counts the others' load; it is
printed too): ``core`` against POGEMA's own interface, ``parallel`` against its ``ParallelEnv``.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

AGENTS = (64, 256, 1000)
SIZE, DENSITY, RADIUS = 64, 0.3, 5


def _steps(agents: int) -> int:
    return max(100, 200_000 // agents)


def pogema(out: Path) -> None:
    from pogema import GridConfig, pogema_v0
    from pogema.integrations.pettingzoo import parallel_env

    out.mkdir(parents=True, exist_ok=True)
    rows = []
    for mode in ("finish", "restart"):
        for n in AGENTS:
            cfg = GridConfig(size=SIZE, density=DENSITY, num_agents=n, obs_radius=RADIUS, seed=1,
                             max_episode_steps=10**9, on_target=mode)
            env = pogema_v0(cfg)
            env.reset(seed=1)
            obstacles = np.asarray(env.unwrapped.grid.get_obstacles(ignore_borders=True), dtype=bool)
            np.save(out / f"map-{n}.npy", obstacles)
            steps = _steps(n)
            acts = np.random.default_rng(0).integers(0, 5, (steps + 10, n)).tolist()
            for k in range(10):
                env.step(acts[k])
            t, c = time.perf_counter(), time.process_time()
            for k in range(10, steps + 10):
                env.step(acts[k])
            dt, dc = time.perf_counter() - t, time.process_time() - c
            row = {"who": "pogema", "mode": mode, "agents": n, "steps": steps, "wall": n * steps / dt,
                   "cpu": n * steps / dc}
            par = parallel_env(cfg)  # POGEMA's PettingZoo ParallelEnv, dicts per agent
            par.reset(seed=1)
            names = par.possible_agents
            for k in range(10):
                par.step(dict(zip(names, acts[k])))
            t, c = time.perf_counter(), time.process_time()
            for k in range(10, steps + 10):
                par.step(dict(zip(names, acts[k])))
            dt, dc = time.perf_counter() - t, time.process_time() - c
            row.update(parallel_wall=n * steps / dt, parallel_cpu=n * steps / dc)
            rows.append(row)
            print(f"pogema {mode:8s} {n:5d} agents: native {row['wall']:10,.0f} agent-steps/s wall "
                  f"({row['cpu']:,.0f} per CPU s), parallel {row['parallel_wall']:10,.0f} wall "
                  f"({row['parallel_cpu']:,.0f} per CPU s)")
    (out / "pogema.json").write_text(json.dumps(rows, indent=1))


def swarmpath(maps: Path) -> None:
    from swarmpath.env import EnvOptions, SwarmCore, parallel_env
    from swarmpath.env.observations import observe_all
    from swarmpath.world.sources import Source

    base = {}
    if (maps / "pogema.json").exists():
        base = {(r["mode"], r["agents"]): r for r in json.loads((maps / "pogema.json").read_text())}
    for task, mode in (("mapf", "finish"), ("lifelong", "restart")):
        for n in AGENTS:
            blocked = np.load(maps / f"map-{n}.npy")
            source = Source(f"pogema-{SIZE}-{n}", "image", blocked, None, 1.0)
            options = dict(world=source, robots=n, view=RADIUS, max_steps=10**9, task=task)
            steps = _steps(n)
            acts = np.random.default_rng(1).integers(0, 9, (steps + 10, n))
            core = SwarmCore(EnvOptions(**options))
            core.reset(0)
            buf = np.empty((n, 5 * (2 * RADIUS + 1) ** 2 + 4), dtype=np.float32)
            for k in range(10):
                core.step(acts[k])
                observe_all(core, buf)
            t, c = time.perf_counter(), time.process_time()
            for k in range(10, steps + 10):
                core.step(acts[k])
                observe_all(core, buf)
            dt, dc = time.perf_counter() - t, time.process_time() - c
            core_wall, core_cpu = n * steps / dt, n * steps / dc
            env = parallel_env(**options)
            env.reset(seed=0)
            names = env.possible_agents
            lists = acts.tolist()
            for k in range(10):
                env.step(dict(zip(names, lists[k])))
            t, c = time.perf_counter(), time.process_time()
            for k in range(10, steps + 10):
                env.step(dict(zip(names, lists[k])))
            dt, dc = time.perf_counter() - t, time.process_time() - c
            par_wall, par_cpu = n * steps / dt, n * steps / dc
            ref = base.get((mode, n))

            def vs(value, key):
                return f" ({value / ref[key]:.1f}x pogema's {ref[key]:,.0f})" if ref else ""

            print(f"swarmpath {task:8s} {n:5d} agents: core {core_cpu:10,.0f} per CPU s{vs(core_cpu, 'cpu')}, "
                  f"parallel {par_cpu:10,.0f} per CPU s{vs(par_cpu, 'parallel_cpu')}; wall: core {core_wall:,.0f}, "
                  f"parallel {par_wall:,.0f}")


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("who", choices=("pogema", "swarmpath"))
    p.add_argument("--out", type=Path, default=Path("/tmp/pogema-maps"), help="pogema: where the maps go")
    p.add_argument("--maps", type=Path, default=Path("/tmp/pogema-maps"), help="swarmpath: where the maps are")
    args = p.parse_args()
    pogema(args.out) if args.who == "pogema" else swarmpath(args.maps)


if __name__ == "__main__":
    main()
