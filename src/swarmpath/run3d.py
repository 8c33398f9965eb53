"""A run in a voxel world: voxel map -> problem -> the 3D swarm -> outputs.

:func:`swarmpath.run.run` hands a 3D source (a ``.3dmap`` or ``.npy`` volume) to
:func:`run_voxels`; the result contract is the 2D one with three coordinates:
``result.json`` (``path`` ``[[x, y, z], ...]``, ``grid`` with a ``depth``) and
``trajectory.npz`` (``positions`` ``(F, n, 3)``, ``blocked`` ``(Z, Y, X)``, ``trail``
``(T + 1, 3)``, ``path`` ``(k, 3)``). The figures are :mod:`swarmpath.viz.voxel`'s:
``view3d.png``, ``slices.png`` and the self-contained ``view.html``.
"""

from __future__ import annotations

import time
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from .errors import InputError
from .outputs import run_folder, write_json, write_npz
from .planners import get_spec, specs
from .planners.pso3d import VoxelPlanResult
from .planners.voxels import check_voxel_planner, plan_in_voxels
from .sensing.setup import DEFAULT_SENSOR_MODEL, check_sensing, mover_seed
from .stop import NEVER, Stop
from .swarm.simulate import Recording
from .voxel_problem import VoxelProblem, problem_from_arena3d, problem_from_voxels
from .world.grid import MatrixValues
from .world.sources import Source
from .world.voxel import check_voxel

#: Keys of a 3D ``result.json`` besides those of the 2D contract.
RESULT3_EXTRA = ("dims",)
#: The largest sensing range in a voxel world, voxels.
MAX_SENSING3 = 16


@dataclass(frozen=True, eq=False)
class VoxelRunOutput:
    """A finished 3D run, with the fields of :class:`swarmpath.run.RunOutput`."""

    problem: VoxelProblem
    result: VoxelPlanResult
    seed: int
    wall_time_s: float
    source: Source | None
    record: dict[str, Any]
    files: list[Path] = field(default_factory=list)
    options: Any = None


def _float(v: float) -> float | None:
    return float(v) if np.isfinite(v) else None


def result_document3(problem: VoxelProblem, result: VoxelPlanResult, *, seed: int, wall_time_s: float,
                     source_path: str = "", source_kind: str = "voxelmap") -> dict[str, Any]:
    """The ``result.json`` document of a 3D run."""
    sim = result.sim
    z, y, x = problem.grid.shape
    v = problem.grid.values
    trail = sim.trail.tolist() if sim is not None else [list(result.start)]
    doc = {
        "success": result.success, "status": result.status, "reason": result.reason, "planner": result.planner,
        "steps": result.steps, "path": result.path.tolist(), "path_length": result.path_length,
        "leader_trail": trail, "robots": result.robots, "seed": int(seed), "start": list(result.start),
        "end": list(result.end), "goal": list(problem.goal_cell), "goal_tolerance": problem.goal_tolerance,
        "goal_mode": "exact cell" if problem.goal_tolerance == 0 else "within tolerance",
        "step_limit": problem.step_limit,
        "grid": {"width": x, "height": y, "depth": z, "resolution": problem.grid.resolution},
        "input": source_path, "input_kind": source_kind,
        "matrix": {"obstacle": v.obstacle, "vicinity": v.vicinity, "start": v.start, "goal": v.goal,
                   "vicinity_depth": v.vicinity_depth},
        "parameters": result.parameters,
        "stats": {"optimal_length": _float(problem.start_distance)},
        "wall_time_s": wall_time_s, "dims": 3, **result.summary,
    }
    return doc


def trajectory_arrays3(problem: VoxelProblem, result: VoxelPlanResult) -> dict[str, np.ndarray]:
    """The arrays of a 3D ``trajectory.npz``."""
    sim = result.sim
    n = result.robots
    if sim is None:
        frames, steps = np.zeros((0, n, 3), np.int32), np.zeros(0, np.int64)
        trail, leader = np.array([result.start], np.int32), np.zeros(1, np.int64)
    else:
        frames = sim.frames if sim.frames is not None else np.zeros((0, n, 3), np.int32)
        steps, trail, leader = sim.frame_steps, sim.trail, sim.leader
    out = {"positions": frames.astype(np.int32), "steps": steps.astype(np.int64), "blocked": problem.grid.blocked,
           "leader": leader.astype(np.int64), "trail": trail.astype(np.int32), "path": result.path.astype(np.int32)}
    if result.movers is not None:  # the random walkers' voxels at every step (T + 1, K, 3)
        out["movers"] = result.movers.astype(np.int32)
    return out


def run_voxels(source: Source, *, out: str | Path | None = None, planner: str = "pso",
               options: Mapping[str, Any] | None = None, seed: int = 0, steps: int | None = None,
               goal_tolerance: float | None = None, start=None, goal=None,
               vicinity_depth: int = MatrixValues.vicinity_depth, record: str = "all", figures: bool = True,
               option_label=str, videos: tuple[str, ...] = (), fps: float = 20.0,
               before_plan=None, stop: Stop = NEVER, time_limit: float | None = None, sensing: float | None = None,
               sensor_model: str = "los", movers: int = 0) -> VoxelRunOutput:
    """Plan in the voxel world of ``source`` (``blocked`` ``(Z, Y, X)``) and write the outputs into ``out``.

    The planners of :func:`~swarmpath.planners.voxels.voxel_planners` move in 3D (the swarm,
    ``pso``, and the A* baseline, ``astar``), with their 2D options. ``start`` and
    ``goal`` are voxels ``(x, y, z)``, required for a voxel map (it has no zones); a 3D
    arena file has its zones, which they replace when given. ``videos``
    (``gif``, ``mp4``) writes ``swarm.gif`` / ``swarm.mp4`` at ``fps``
    (:func:`swarmpath.viz.voxel.write_voxel_animation`). ``before_plan`` is called once the
    options and the voxels are checked, before anything is searched (the CLI compiles there).
    ``stop`` (or ``time_limit``, seconds from the end of ``before_plan``) stops the run as in
    :func:`swarmpath.run.run`: between the swarm's steps and the files written. ``sensing``
    (voxels) and ``sensor_model`` give the robot a sensor (:func:`~swarmpath.sensing.setup.check_sensing`),
    for the planners whose voxel form senses (``dstar-lite``, ``pso``); ``movers`` random walkers
    (:mod:`swarmpath.world.voxel_movers`) move among the robots of a sensing ``pso``.
    """
    check_voxel_planner(planner)
    zones = source.arena is not None  # a 3D arena file
    for name, cell in (("start", start), ("goal", goal)):
        if cell is None and not zones:
            raise InputError(f"a voxel map has no zones; give --{name} X,Y,Z", source=source.path, field=name)
        if cell is not None and len(cell) != 3:
            raise InputError(f"a voxel map needs a voxel X,Y,Z, got {','.join(str(v) for v in cell)}",
                             source=source.path, field=name)
    if not isinstance(seed, (int, np.integer)) or isinstance(seed, bool) or seed < 0:
        raise InputError(f"must be an integer >= 0, got {seed!r}", field="seed")
    spec = get_spec(planner)
    sensor = check_sensing(sensing, sensor_model or DEFAULT_SENSOR_MODEL)
    if sensor is not None and sensor.radius > MAX_SENSING3:
        raise InputError(f"must be at most {MAX_SENSING3} voxels in a voxel world (its table of rays grows as R**3), "
                         f"got {sensing!r}", field="sensing")
    if sensor is not None and not spec.senses3d:
        able = ", ".join(s.name for s in specs() if s.senses3d)
        raise InputError(f"planner {planner!r} does not sense in voxel worlds; planners that do: {able}",
                         field="sensing")
    if isinstance(movers, bool) or not isinstance(movers, (int, np.integer)) or movers < 0:
        raise InputError(f"must be a number of random walkers >= 0, got {movers!r}", field="movers")
    if movers and sensor is None:
        raise InputError("random walkers in a voxel world meet robots that sense only; give --sensing R",
                         field="movers")
    opts = spec.parse(dict(options or {}), label=option_label)
    recording = Recording.parse(record)
    if not zones:
        for name, cell in (("start", start), ("goal", goal)):
            check_voxel(cell, source.blocked, name, source.path or None)
    if before_plan is not None:
        before_plan()
    if time_limit is not None:  # the clock starts now, after any compiling
        stop = Stop(time_limit=time_limit)
    t0 = time.perf_counter()
    values = MatrixValues(vicinity_depth=vicinity_depth)
    if zones:
        problem = problem_from_arena3d(source.arena, robots=getattr(opts, "robots", 1), values=values, start=start, goal=goal,
                                       goal_tolerance=goal_tolerance, step_limit=steps, source=source.path)
    else:
        problem = problem_from_voxels(source.blocked, start, goal, values=values, goal_tolerance=goal_tolerance,
                                      step_limit=steps, resolution=source.resolution, source=source.path)
    if sensor is not None:
        problem = replace(problem, sensor=sensor, walkers=int(movers), mover_seed=mover_seed(seed))
    result = plan_in_voxels(planner, problem, opts, np.random.default_rng(seed), recording=recording, stop=stop)
    wall = time.perf_counter() - t0
    output = VoxelRunOutput(problem, result, int(seed), wall, source, {}, options=opts)
    output.record.update(result_document3(problem, result, seed=seed, wall_time_s=wall, source_path=source.path,
                                          source_kind=source.kind))
    if out is not None:
        output.files.extend(write_outputs3(Path(out), output, figures=figures, videos=videos, fps=fps, stop=stop))
    return output


#: The files a voxel run writes by these names (besides ``<layer>_slices.png``).
RUN_OUTPUTS3 = ("result.json", "trajectory.npz", "view3d.png", "obstacles_slices.png", "power_slices.png",
                "view.html", "swarm.gif", "swarm.mp4")


def write_outputs3(out: Path, output, *, figures: bool = True, videos: tuple[str, ...] = (),
                   fps: float = 20.0, stop: Stop = NEVER) -> list[Path]:
    """``result.json``, ``trajectory.npz``, (``figures``) the 3D figures and the ``videos``, in place
    of an earlier run's files in ``out`` (:func:`swarmpath.outputs.run_folder`); ``stop`` is checked
    between files, and a stopped run leaves ``out`` as it was."""
    out = Path(out)
    with run_folder(out, RUN_OUTPUTS3) as tmp:
        names = [f.name for f in _write_files3(tmp, output, figures=figures, videos=videos, fps=fps, stop=stop)]
    return [out / n for n in names]


def _write_files3(out: Path, output, *, figures: bool, videos: tuple[str, ...], fps: float, stop: Stop) -> list[Path]:
    p, r = output.problem, output.result
    files = [write_json(out / "result.json", output.record), write_npz(out / "trajectory.npz",
                                                                      trajectory_arrays3(p, r))]
    stop.check()
    if figures:
        from .viz.voxel import save_voxel_figures

        files += save_voxel_figures(out, p, r)
        stop.check()
    if videos and r.sim is not None and r.sim.frames is not None:
        from .viz.voxel import write_voxel_animation

        files += write_voxel_animation([out / f"swarm.{kind}" for kind in videos], p.grid.blocked, r.sim.frames,
                                       path=r.path, fps=fps)
    return files
