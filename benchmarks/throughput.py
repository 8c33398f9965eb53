"""Throughput of a run: swarm steps, field builds, a whole 30-robot run, memory, animations.

Run from a checkout (also ``swarmpath bench-sim``)::

    python benchmarks/throughput.py            # one line per figure
    python benchmarks/throughput.py --json     # the same figures as JSON
    python benchmarks/throughput.py --quick    # fewer steps and seeds (a smoke run)

Every figure is measured in a fresh child process, so its peak memory (peak
resident set size of that process, interpreter and compiled code included) is
its own; the idle line gives that base. Compile time is measured once with an
empty numba cache (a fresh temporary cache folder) and once with the cache of
the checkout, each on its own line; every other figure runs after a warm-up
call. Timings use ``time.perf_counter``; the machine is shared, so compare
figures of one run, and repeat.

Figures (issue 4):

* ``swarm``: robot-steps per second for 30, 1,000, 10,000 and 100,000 robots on
  a 1024 x 1024 arena with about 20% obstacles, fields ``ring`` and
  ``geodesic``, a fixed number of steps, recording ``none`` (the visited mask
  and the leader trail are kept, as always);
* ``field``: build time of ``ring`` and ``geodesic`` on 1024 x 1024 and
  4096 x 4096 (:func:`swarmpath.fields.build_field`; the lines marked *fused*
  time the one-pass kernels of :mod:`swarmpath.kernels.fields` that ``fields`` calls);
* ``run``: a 30-robot run to the goal on a generated 768 x 768 map: ``PSOPlanner.plan`` of a
  problem built beforehand (the goal distance, searched once and shared by the field and the
  guide, the field, the swarm and the path retrace: what issue 4's target times), and the same
  with ``problem_from_blocked`` (the obstacle matrix and the reachability labelling) included;
  median over seeds after a warm-up;
* ``memory``: 100,000 robots for 10,000 steps, recording ``none`` (``--quick``: 500 steps);
* ``animation``: 200 frames of 1,000 robots over a 512 x 512 arena to GIF and MP4 (the
  frames of :mod:`swarmpath.viz.frames`: title, legend, axes, discs; sized to the map); then
  the same frames with what local planning adds (issue 14): the fog of a disc sensor of 8 cells
  round every robot, lifting frame by frame, and 20 moving obstacles;
* ``3d``: voxel worlds (issue 15): the ``geodesic`` field (26-neighbour distance and power) on a
  256^3 volume of pillars, and a 30-robot run to the goal on 128^3 (problem, field, swarm, path);
* ``env``: agent-steps per second with observations of the environments (issue 17) for 100 and
  1,000 agents on a 256 x 256 map with R = 5 (``benchmarks/env_bench.py``);
* ``figures``: what the figures cost (issue 16): ``swarmpath run`` on a 1024 x 1024 map with
  every figure and the animation (``--animate``) over the same command with ``--no-figures``,
  the two commands run in turn, median wall time of each (the user's view: what the command
  costs more); and the same two ``swarmpath.run`` calls inside one warm process, where the fixed
  start-up costs (the interpreter, numba, the cached kernels: about 1.5 s) are not counted.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve()

#: (figure, target, unit, higher is better)
TARGETS = {
    "swarm geodesic 10000": (20e6, "robot-steps/s", True),
    "swarm ring 10000": (20e6, "robot-steps/s", True),
    "swarm geodesic 100000": (30e6, "robot-steps/s", True),
    "swarm ring 100000": (30e6, "robot-steps/s", True),
    "field geodesic 1024": (0.05, "s", False),
    "field geodesic 4096": (1.0, "s", False),
    "field ring 4096": (0.05, "s", False),
    "run 30 robots 768": (0.05, "s", False),
    "memory 100000 robots": (2 * 1024**3, "bytes", False),
    "animation gif": (3.0, "s", False),
    "animation mp4": (3.0, "s", False),
    "figures 1024 cost ratio": (1.5, "x", False),
    "env core 1000": (1e6, "agent-steps/s", True),
    "3d field geodesic 256": (1.0, "s", False),
    "3d field geodesic 256 spread": (1.5, "x", False),
    "3d run 30 robots 128": (0.5, "s", False),
}
SWARM_STEPS = {30: 40_000, 1000: 4_000, 10_000: 600, 100_000: 100}
#: Field builds are timed this many times, the best kept (a shared machine's noise only adds).
FIELD_REPEATS = 5
#: The 3D field is built this many times: its median and its spread (slowest over fastest).
FIELD3_REPEATS = 5


# --- the arenas -------------------------------------------------------------------


def random_blocked(n: int, density: float, seed: int) -> np.ndarray:
    """``(n, n)`` bool: about ``density`` of the cells blocked, in 1 x 1 .. 4 x 4 blocks."""
    rng = np.random.default_rng(seed)
    small = rng.random(((n + 3) // 4, (n + 3) // 4)) < density
    return np.kron(small, np.ones((4, 4), dtype=bool))[:n, :n]


def rooms_map(n: int = 768, seed: int = 768) -> np.ndarray:
    """A ``(n, n)`` map of rooms and corridors with scattered blocks (about 20% blocked)."""
    rng = np.random.default_rng(seed)
    blocked = rng.random((n, n)) < 0.1
    walls = list(range(24, n, 48))
    blocked[walls, :] = True
    blocked[:, walls] = True
    edges = [0, *walls, n]
    for c in walls:  # a door of 5 cells into every room along each wall
        for a, b in zip(edges[:-1], edges[1:]):
            if b - a > 8:
                d = int(rng.integers(a + 2, b - 6))
                blocked[c, d : d + 5] = False
                d = int(rng.integers(a + 2, b - 6))
                blocked[d : d + 5, c] = False
    for _ in range(n // 4):  # scattered rectangles
        x, y = rng.integers(0, n - 12, 2)
        w, h = rng.integers(2, 12, 2)
        blocked[y : y + h, x : x + w] = True
    blocked[:12, :12] = False
    blocked[-12:, -12:] = False
    return blocked


def connected_rooms_map(n: int = 768, seed: int = 768) -> np.ndarray:
    """:func:`rooms_map` of the first seed from ``seed`` on whose corners are connected."""
    from swarmpath.search.geodesic import geodesic_distance

    while True:
        blocked = rooms_map(n, seed)
        if np.isfinite(geodesic_distance(blocked, (5, 5))[n - 6, n - 6]):
            return blocked
        seed += 1


def arena_grid(n: int, seed: int = 1):
    from swarmpath.world.grid import make_grid

    blocked = random_blocked(n, 0.2, seed)
    start = np.zeros_like(blocked)
    goal = np.zeros_like(blocked)
    blocked[:8, :8] = False
    blocked[-8:, -8:] = False
    start[4, 4] = True
    goal[n - 5, n - 5] = True
    return make_grid(blocked, start, goal)


# --- the figures (each runs in a child process) ------------------------------------


def fig_idle(args) -> list[dict]:
    import swarmpath.swarm.fast  # noqa: F401  (numba and the package loaded, nothing run)

    return [{"figure": "idle process", "value": 0.0, "unit": "s"}]


def fig_compile(args) -> list[dict]:
    """First calls of every kernel a run uses (compile or cache load)."""
    from swarmpath.fields import build_field
    from swarmpath.planners import get_planner
    from swarmpath.problem import problem_from_blocked
    from swarmpath.swarm.params import SwarmParams

    t = time.perf_counter()
    blocked = np.zeros((16, 16), bool)
    problem = problem_from_blocked(blocked, (1, 1), (14, 14))
    build_field(problem.grid, "ring")
    get_planner("pso", swarm=SwarmParams(robots=5)).plan(problem, np.random.default_rng(0))
    get_planner("pso", swarm=SwarmParams(robots=5)).plan(problem, np.random.Generator(np.random.MT19937(0)))
    label = "compile: first calls, empty numba cache" if args.cold else "compile: first calls, cached on disk"
    return [{"figure": label, "value": time.perf_counter() - t, "unit": "s"}]


def fig_swarm(args) -> list[dict]:
    from swarmpath.fields import build_field
    from swarmpath.swarm.params import SwarmParams
    from swarmpath.swarm.simulate import Recording, simulate
    from swarmpath.swarm.state import Arena2D, formation, init_swarm

    grid = arena_grid(1024)
    power = build_field(grid, args.field)
    world = Arena2D.create(power, grid.blocked, grid.goal_cell)
    robots = args.robots
    steps = SWARM_STEPS[robots] // (10 if args.quick else 1)
    params = SwarmParams(robots=robots)
    cells = formation(~grid.blocked, (4, 4), robots, grid.blocked)
    never = np.zeros(grid.shape, dtype=bool)

    def run(k):
        state = init_swarm(cells, world, params, np.random.default_rng(7))
        t = time.perf_counter()
        sim = simulate(world, state, params, np.random.default_rng(8), step_limit=k, at_goal=lambda c: False,
                       recording=Recording("none"), goal_mask=never)
        return time.perf_counter() - t, sim

    run(5)  # warm-up
    dt, sim = run(steps)
    assert sim.steps == steps
    return [{"figure": f"swarm {args.field} {robots}", "value": robots * steps / dt, "unit": "robot-steps/s",
             "detail": f"{steps} steps in {dt:.3f} s"}]


def fig_field(args) -> list[dict]:
    from swarmpath.fields import FieldParams, build_field
    from swarmpath.kernels import fields as engine
    from swarmpath.search.geodesic import geodesic_distance

    grid = arena_grid(args.size)
    build_field(arena_grid(2048), args.field)  # warm-up (compiled code loaded, threads started)
    best = np.inf
    for _ in range(FIELD_REPEATS):
        t = time.perf_counter()
        build_field(grid, args.field)
        best = min(best, time.perf_counter() - t)
    out = [{"figure": f"field {args.field} {args.size}", "value": best, "unit": "s",
            "detail": f"build_field, best of {FIELD_REPEATS}"}]
    p = FieldParams()

    def fused(g):
        if args.field == "ring":
            return engine.ring_field(g.matrix, g.goal_cell, p.source_power, p.ring_spacing)
        dist = geodesic_distance(g.blocked, g.goal_cell, vicinity=g.vicinity, vicinity_cost=p.vicinity_cost)
        return engine.geodesic_field(dist, g.goal, g.blocked, p.source_power, g.values.goal, g.values.obstacle)

    fused(arena_grid(2048))  # warm-up, threads started
    best = np.inf
    for _ in range(FIELD_REPEATS):
        t = time.perf_counter()
        fused(grid)
        best = min(best, time.perf_counter() - t)
    out.append({"figure": f"field {args.field} {args.size} fused", "value": best, "unit": "s",
                "detail": "one-pass kernels of swarmpath.kernels.fields (what swarmpath.fields calls)"})
    return out


def fig_run(args) -> list[dict]:
    from swarmpath.fields import build_field
    from swarmpath.planners import get_planner
    from swarmpath.problem import problem_from_blocked
    from swarmpath.swarm.params import SwarmParams

    blocked = connected_rooms_map(768)
    planner = get_planner("pso", swarm=SwarmParams(robots=30), field="geodesic")
    planner.plan(problem_from_blocked(blocked, (5, 5), (762, 762)), np.random.default_rng(0))  # warm-up
    times, plans, fields, steps, ok, setups = [], [], [], [], 0, []
    for seed in range(3 if args.quick else 9):
        # the problem searches the goal distance once (lazily, in the plan); the field and the guide share it
        t = time.perf_counter()
        problem = problem_from_blocked(blocked, (5, 5), (762, 762))
        setups.append(time.perf_counter() - t)
        t_plan = time.perf_counter()
        res = planner.plan(problem, np.random.default_rng(seed))
        plans.append(time.perf_counter() - t_plan)
        times.append(time.perf_counter() - t)
        t = time.perf_counter()
        build_field(problem.grid, "geodesic")
        fields.append(time.perf_counter() - t)
        steps.append(res.steps)
        ok += res.success
    return [{"figure": "run 30 robots 768", "value": float(np.median(plans)), "unit": "s",
             "detail": (f"goal distance + field + swarm + retrace (PSOPlanner.plan of a problem built beforehand, "
                        f"as issue 4 times it), median of {len(plans)} seeds; field alone {np.median(fields):.3f} s; "
                        f"{int(np.median(steps))} steps median; {ok}/{len(plans)} reached the goal")},
            {"figure": "run 30 robots 768 with the problem", "value": float(np.median(times)), "unit": "s",
             "detail": (f"problem_from_blocked (obstacle matrix, reachability) + the above, median of {len(times)} "
                        f"seeds; problem alone {np.median(setups):.3f} s")}]


def fig_3d(args) -> list[dict]:
    """Voxel worlds (issue 15): the geodesic field on 256^3, a 30-robot run on 128^3 (pillars)."""
    from swarmpath.fields.params import FieldParams
    from swarmpath.fields import build_guided_field as build_voxel_field
    from swarmpath.planners.pso import PSOOptions
    from swarmpath.planners.pso import plan_voxels
    from swarmpath.problem import problem_from_blocked
    from swarmpath.world.generate import generate_voxels

    n = 128 if args.quick else 256
    blocked, s, g = generate_voxels("pillars", n, np.random.default_rng(0))
    problem = problem_from_blocked(blocked, s, g)
    build_voxel_field(problem_from_blocked(np.zeros((8, 8, 8), bool), (0, 0, 0), (7, 7, 7)).grid, "geodesic",
                      FieldParams())  # warm-up: the compiled search loaded
    times, sys_times = [], []
    for _ in range(2 if args.quick else FIELD3_REPEATS):
        r0 = resource.getrusage(resource.RUSAGE_SELF).ru_stime
        t = time.perf_counter()
        build_voxel_field(problem.grid, "geodesic", FieldParams())  # the search and the power
        times.append(time.perf_counter() - t)
        sys_times.append(resource.getrusage(resource.RUSAGE_SELF).ru_stime - r0)
    shown = ", ".join(f"{x:.2f}" for x in times)
    out = [{"figure": f"3d field geodesic {n}", "value": float(np.median(times)), "unit": "s",
            "detail": (f"26-neighbour distance + power on {n}^3 pillars ({blocked.mean():.0%} blocked), median of "
                       f"{len(times)} builds in one process: {shown} s (system time {', '.join(f'{x:.2f}' for x in sys_times)})")},
           {"figure": f"3d field geodesic {n} spread", "value": max(times) / min(times), "unit": "x",
            "detail": "the slowest of those builds over the fastest"}]
    blocked, s, g = generate_voxels("pillars", 128, np.random.default_rng(1))
    plan_voxels(problem_from_blocked(blocked, s, g), PSOOptions(), np.random.default_rng(0))  # warm-up
    times, steps, ok = [], [], 0
    for seed in range(3 if args.quick else 7):
        t = time.perf_counter()
        res = plan_voxels(problem_from_blocked(blocked, s, g), PSOOptions(), np.random.default_rng(seed))
        times.append(time.perf_counter() - t)
        steps.append(res.steps)
        ok += res.success
    out.append({"figure": "3d run 30 robots 128", "value": float(np.median(times)), "unit": "s",
                "detail": (f"problem + goal distance + field + swarm + retrace on 128^3 pillars, median of "
                           f"{len(times)} seeds; {int(np.median(steps))} steps median; {ok}/{len(times)} reached")})
    n = 1000 if args.quick else 3000  # a big 3D swarm: the step's meeting test is local, not a scan of the swarm
    res = plan_voxels(problem_from_blocked(blocked, s, g), PSOOptions(robots=n), np.random.default_rng(0))
    swarm_s = res.timings["swarm_s"]
    out.append({"figure": f"3d swarm {n} robots 128", "value": n * res.steps / swarm_s, "unit": "robot-steps/s",
                "detail": f"{res.steps} steps in {swarm_s:.3f} s on 128^3 pillars (the swarm's loop alone)"})
    out.append(_table_engine_on_a_grid(args))
    return out


def _table_engine_on_a_grid(args) -> dict:
    """The step of any dimension (the 3D engine) on a 2D grid beside the optimised 2D engine: the same
    run (checked), their speeds alternating in one process, best of each."""
    from swarmpath.fields import build_field
    from swarmpath.swarm.params import SwarmParams
    from swarmpath.swarm.simulate import Recording, simulate
    from swarmpath.swarm.state import Arena2D, formation, init_swarm

    grid = arena_grid(1024)
    world = Arena2D.create(build_field(grid, "ring"), grid.blocked, grid.goal_cell)
    robots, steps = 1000, (100 if args.quick else 400)
    params = SwarmParams(robots=robots)
    cells = formation(~grid.blocked, (4, 4), robots, grid.blocked)
    best, finals = {}, {}
    for engine in ("fast", "table") * 3:
        state = init_swarm(cells, world, params, np.random.default_rng(7))
        t = time.perf_counter()
        sim = simulate(world, state, params, np.random.default_rng(8), step_limit=steps, at_goal=lambda c: False,
                       recording=Recording("none"), engine=engine)
        best[engine] = min(best.get(engine, np.inf), time.perf_counter() - t)
        finals[engine] = sim.final.positions
    assert np.array_equal(finals["fast"], finals["table"])
    return {"figure": "2d swarm 1000 table step / optimised", "value": best["table"] / best["fast"], "unit": "x",
            "detail": (f"ring, {steps} steps on 1024^2: the step of any dimension {robots * steps / best['table'] / 1e6:.1f}"
                       f" M robot-steps/s, the optimised 2D engine {robots * steps / best['fast'] / 1e6:.1f} M; the same run")}


def fig_memory(args) -> list[dict]:
    from swarmpath.fields import build_field
    from swarmpath.swarm.params import SwarmParams
    from swarmpath.swarm.simulate import Recording, simulate
    from swarmpath.swarm.state import Arena2D, formation, init_swarm

    grid = arena_grid(1024)
    world = Arena2D.create(build_field(grid, "geodesic"), grid.blocked, grid.goal_cell)
    robots, steps = 100_000, (500 if args.quick else 10_000)
    params = SwarmParams(robots=robots)
    state = init_swarm(formation(~grid.blocked, (4, 4), robots, grid.blocked), world, params,
                       np.random.default_rng(1))
    t = time.perf_counter()
    sim = simulate(world, state, params, np.random.default_rng(2), step_limit=steps, at_goal=lambda c: False,
                   recording=Recording.parse(args.record), goal_mask=np.zeros(grid.shape, bool))
    dt = time.perf_counter() - t
    return [{"figure": "memory 100000 robots", "value": float(peak_rss()), "unit": "bytes",
             "detail": f"{sim.steps} steps, record {args.record}, {dt:.1f} s ({robots * sim.steps / dt / 1e6:.1f} M robot-steps/s)"}]


def fig_animation(args) -> list[dict]:
    from swarmpath.fields import build_field
    from swarmpath.swarm.params import SwarmParams
    from swarmpath.swarm.simulate import Recording, simulate
    from swarmpath.swarm.state import Arena2D, formation, init_swarm
    from swarmpath.viz.animate import animate
    from swarmpath.world.grid import make_grid

    n = 512
    blocked = random_blocked(n, 0.2, 3)
    blocked[:40, :40] = False
    start = np.zeros_like(blocked)
    start[:40, :40] = True
    goal = np.zeros_like(blocked)
    goal[n - 3, n - 3] = True
    blocked[n - 3, n - 3] = False
    grid = make_grid(blocked, start, goal)
    world = Arena2D.create(build_field(grid, "geodesic"), grid.blocked, grid.goal_cell)
    params = SwarmParams(robots=1000)
    state = init_swarm(formation(start, (20, 20), 1000, blocked), world, params, np.random.default_rng(1))
    sim = simulate(world, state, params, np.random.default_rng(2), step_limit=199, at_goal=lambda c: False,
                   recording=Recording("all"))
    out = []
    with tempfile.TemporaryDirectory() as tmp:
        for kind in ("gif", "mp4"):
            t = time.perf_counter()
            path = animate(Path(tmp) / f"swarm.{kind}", grid, sim.frames, sim.frame_steps, sim.trail, sim.leader,
                           max_frames=200)
            dt = time.perf_counter() - t
            out.append({"figure": f"animation {kind}", "value": dt, "unit": "s",
                        "detail": f"{len(sim.frames)} frames of 1000 robots, 512 x 512, {path.stat().st_size / 1e6:.1f} MB"})
        # the same frames as a sensing run draws them (issue 14): the fog of what a disc sensor
        # of 8 cells round every robot knew at each step, and 20 random walkers
        known_at = disc_known_at(grid.shape, sim.frames, sim.frame_steps, 8)
        walk = np.random.default_rng(4).integers(-1, 2, (len(sim.trail), 20, 2)).cumsum(axis=0)
        movers = np.clip(walk + np.random.default_rng(5).integers(0, n, (1, 20, 2)), 0, n - 1)
        for kind in ("gif", "mp4"):
            t = time.perf_counter()
            path = animate(Path(tmp) / f"fog.{kind}", grid, sim.frames, sim.frame_steps, sim.trail, sim.leader,
                           max_frames=200, known_at=known_at, movers=movers)
            dt = time.perf_counter() - t
            out.append({"figure": f"animation {kind}, fog and movers", "value": dt, "unit": "s",
                        "detail": (f"as animation {kind}, with the fog of a disc sensor of 8 cells (known at the end "
                                   f"{(known_at >= 0).mean():.0%}) and 20 movers, {path.stat().st_size / 1e6:.1f} MB")})
    return out


def disc_known_at(shape: tuple[int, int], frames: np.ndarray, frame_steps: np.ndarray, radius: int) -> np.ndarray:
    """int32 ``(H, W)``: the first recorded step at which a cell lay within ``radius`` cells of a robot."""
    h, w = shape
    known_at = np.full(h * w, -1, dtype=np.int32)
    dy, dx = np.mgrid[-radius:radius + 1, -radius:radius + 1]
    keep = dx * dx + dy * dy <= radius * radius
    dx, dy = dx[keep], dy[keep]
    for pos, step in zip(frames, frame_steps):
        x = (pos[:, 0:1] + dx[None, :]).ravel()
        y = (pos[:, 1:2] + dy[None, :]).ravel()
        inside = (x >= 0) & (x < w) & (y >= 0) & (y < h)
        flat = np.unique(y[inside] * w + x[inside])
        flat = flat[known_at[flat] < 0]
        known_at[flat] = step
    return known_at.reshape(h, w)


def figures_map(folder: Path) -> tuple[Path, tuple[int, int], tuple[int, int]]:
    """A 1024 x 1024 MovingAI map (about 20% blocked) in ``folder``, and a start and a goal far apart."""
    from swarmpath.world.maps import write_movingai

    blocked = random_blocked(1024, 0.2, 5)
    start, goal = (846, 124), (81, 1011)
    for x, y in (start, goal):
        blocked[y - 6 : y + 6, x - 6 : x + 6] = False
    return write_movingai(folder / "figures1024.map", blocked), start, goal


def fig_figures(args) -> list[dict]:
    import swarmpath

    repeats = 2 if args.quick else 5
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        path, start, goal = figures_map(folder)
        cell = lambda c: f"{c[0]},{c[1]}"  # noqa: E731
        base = [sys.executable, "-m", "swarmpath.cli", "run", str(path), "--start", cell(start), "--goal", cell(goal),
                "--quiet"]
        kinds = {"none": ["--no-figures"], "all": ["--animate"]}
        wall: dict[str, list[float]] = {k: [] for k in kinds}
        subprocess.run(base + ["--out", str(folder / "warm"), "--animate"], check=True, capture_output=True)
        for _ in range(repeats):  # in turn, so that the machine's load falls on both alike
            for kind, extra in kinds.items():
                t = time.perf_counter()
                subprocess.run(base + ["--out", str(folder / kind), *extra], check=True, capture_output=True)
                wall[kind].append(time.perf_counter() - t)
        cli = {k: float(np.median(v)) for k, v in wall.items()}
        # the same in this process, warm: the kernels loaded, matplotlib never imported
        kw = dict(start=start, goal=goal)
        swarmpath.run(path, out=folder / "w0", figures=True, animate=True, **kw)
        inner: dict[str, list[float]] = {"none": [], "all": []}
        for _ in range(repeats):
            for kind in inner:
                t = time.perf_counter()
                swarmpath.run(path, out=folder / f"p{kind}", figures=kind == "all", animate=kind == "all", **kw)
                inner[kind].append(time.perf_counter() - t)
        warm = {k: float(np.median(v)) for k, v in inner.items()}
        parts = figure_parts(folder, path, kw)
    return [
        {"figure": "figures 1024 cost ratio", "value": cli["all"] / cli["none"], "unit": "x",
         "detail": (f"swarmpath run --animate {cli['all']:.2f} s over --no-figures {cli['none']:.2f} s, "
                    f"median of {repeats} each, in turn")},
        {"figure": "figures 1024 cost ratio, warm process", "value": warm["all"] / warm["none"], "unit": "x",
         "detail": (f"swarmpath.run with figures and animation {warm['all']:.3f} s over without {warm['none']:.3f} s; "
                    + parts)},
    ]


def figure_parts(folder: Path, path: Path, kw: dict) -> str:
    """Seconds of each figure and of the GIF of one run, drawn again."""
    import swarmpath
    from swarmpath.viz import stills
    from swarmpath.viz.animate import MAX_FRAMES, write_animation

    o = swarmpath.run(path, figures=False, **kw)
    r, p = o.result, o.problem
    g = p.grid
    final = r.frames[-1] if r.frames is not None else None
    jobs = {
        "arena": lambda: stills.arena_figure(None, g).save(folder / "f.png"),
        "obstacle matrix": lambda: stills.obstacle_matrix_figure(g).save(folder / "f.png"),
        "power": lambda: stills.power_matrix_figure(r.power, g).save(folder / "f.png"),
        "path": lambda: stills.path_figure(g, r.path, r.trail, leader=r.leader, final=final,
                                           goal_tolerance=p.goal_tolerance).save(folder / "f.png"),
        "convergence": lambda: stills.convergence_figure(stills.swarm_charts(
            r.trail, g.goal_cell, leader=r.leader, frames=r.frames, frame_steps=r.frame_steps,
            goal_tolerance=p.goal_tolerance, goal_distance=p.goal_distance)).save(folder / "f.png"),
        f"gif of {min(len(r.frames), MAX_FRAMES)} frames": lambda: write_animation(
            [folder / "f.gif"], g, r.frames, r.frame_steps, r.trail, r.leader, goal_tolerance=p.goal_tolerance),
    }
    out = []
    for name, job in jobs.items():
        t = time.perf_counter()
        job()
        out.append(f"{name} {time.perf_counter() - t:.3f}")
    return "parts (s): " + ", ".join(out)


def fig_env(args) -> list[dict]:
    """The environments of issue 17: agent-steps per second with observations (``env_bench.py``)."""
    sys.path.insert(0, str(HERE.parent))
    from env_bench import figures

    return figures(args.quick)


FIGURES = {"idle": fig_idle, "compile": fig_compile, "swarm": fig_swarm, "field": fig_field, "run": fig_run,
           "memory": fig_memory, "animation": fig_animation, "figures": fig_figures, "env": fig_env,
           "3d": fig_3d}


def peak_rss() -> int:
    """Peak resident set size of this process, bytes."""
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024


def child(args) -> None:
    rows = FIGURES[args.child](args)
    for r in rows:
        r.setdefault("peak_rss", peak_rss())
    sys.stdout.write(json.dumps(rows) + "\n")


# --- the parent: run every figure in its own process ---------------------------------


def machine() -> dict:
    model = "unknown"
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                model = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    mem = os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES") if hasattr(os, "sysconf") else 0
    import numba

    return {"cpus": os.cpu_count(), "cpu": model, "memory_bytes": mem, "python": platform.python_version(),
            "numpy": np.__version__, "numba": numba.__version__,
            "load_average": list(os.getloadavg()) if hasattr(os, "getloadavg") else None}


def run_child(name: str, *extra: str, env: dict | None = None, quick: bool = False) -> list[dict]:
    cmd = [sys.executable, str(HERE), "--child", name, *extra] + (["--quick"] if quick else [])
    proc = subprocess.run(cmd, capture_output=True, text=True, env=env)
    if proc.returncode != 0:
        raise SystemExit(f"figure {name} {' '.join(extra)} failed:\n{proc.stderr}")
    return json.loads(proc.stdout.strip().splitlines()[-1])


def plan(quick: bool) -> list[tuple[str, tuple[str, ...], dict | None]]:
    jobs: list[tuple[str, tuple[str, ...], dict | None]] = [("idle", (), None)]
    with_cold = dict(os.environ, NUMBA_CACHE_DIR=tempfile.mkdtemp(prefix="swarmpath-numba-"))
    jobs += [("compile", ("--cold",), with_cold), ("compile", (), None)]
    for field in ("ring", "geodesic"):
        for robots in SWARM_STEPS:
            jobs.append(("swarm", ("--field", field, "--robots", str(robots)), None))
    for field in ("ring", "geodesic"):
        for size in (1024, 4096):
            jobs.append(("field", ("--field", field, "--size", str(size)), None))
    jobs += [("run", (), None), ("memory", ("--record", "none"), None), ("animation", (), None), ("figures", (), None)]
    jobs.append(("env", (), None))
    jobs.append(("3d", (), None))
    return jobs


def verdict(row: dict) -> str:
    key = row["figure"]
    for name, (target, unit, higher) in TARGETS.items():
        if key == name:
            ok = row["value"] >= target if higher else row["value"] <= target
            row["target"] = target
            row["met"] = bool(ok)
            shown = fmt(target, unit)
            return f"target {'>=' if higher else '<='} {shown}: {'met' if ok else 'NOT MET'}"
    return ""


def fmt(v: float, unit: str) -> str:
    if unit == "agent-steps/s":
        return f"{v / 1e6:.2f} M agent-steps/s"
    if unit == "robot-steps/s":
        return f"{v / 1e6:.1f} M robot-steps/s"
    if unit == "bytes":
        return f"{v / 2**20:.0f} MiB"
    if unit == "x":
        return f"{v:.2f}x"
    return f"{v * 1e3:.1f} ms" if v < 1 else f"{v:.2f} s"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--json", action="store_true", help="print the figures as one JSON document")
    ap.add_argument("--quick", action="store_true", help="fewer steps and seeds: a smoke run, not the figures")
    ap.add_argument("--only", choices=sorted(FIGURES), action="append", help="run only these figure groups")
    ap.add_argument("--child", choices=sorted(FIGURES), help=argparse.SUPPRESS)
    ap.add_argument("--field", default="geodesic", help=argparse.SUPPRESS)
    ap.add_argument("--robots", type=int, default=30, help=argparse.SUPPRESS)
    ap.add_argument("--size", type=int, default=1024, help=argparse.SUPPRESS)
    ap.add_argument("--record", default="none", help=argparse.SUPPRESS)
    ap.add_argument("--cold", action="store_true", help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.child:
        child(args)
        return 0
    info = machine()
    rows = []
    if not args.json:
        print(f"machine: {info['cpus']} cpus, {info['cpu']}, {info['memory_bytes'] / 2**30:.1f} GiB; python "
              f"{info['python']}, numpy {info['numpy']}, numba {info['numba']}; load average "
              f"{', '.join(f'{x:.2f}' for x in info['load_average'] or [])}", flush=True)
    for name, extra, env in plan(args.quick):
        if args.only and name not in args.only:
            continue
        for row in run_child(name, *extra, env=env, quick=args.quick):
            note = verdict(row)
            rows.append(row)
            if not args.json:
                print(f"{row['figure']:<42} {fmt(row['value'], row['unit']):>24}   peak {row['peak_rss'] / 2**20:6.0f} MiB"
                      f"   {row.get('detail', '')}{'   ' + note if note else ''}", flush=True)
    if args.json:
        print(json.dumps({"machine": info, "figures": rows}, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
