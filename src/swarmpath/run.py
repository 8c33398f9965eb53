"""The main job as one function: input -> problem -> planner -> outputs, in 2D or 3D.

The dimension is the input's: a map of cells or a voxel world (``.3dmap``, a 3D
arena, an ``.npy`` volume). The same options, problem, planners and result
contract serve both; only the figures differ (:func:`swarmpath.viz.stills.save_voxel_figures` draws
voxel worlds: ``view3d.png``, slices and ``view.html``).

:func:`run` mirrors ``swarmpath run`` for any registered planner::

    >>> import swarmpath
    >>> res = swarmpath.run("examples/arenas/open_field.toml", out=None, seed=1)  # doctest: +SKIP
    >>> res.result.success, res.result.path_length                             # doctest: +SKIP

Planner options come as ``options={...}`` or as keywords (``robots=30,
field="ring"``); both are checked against the planner's declaration
(:mod:`swarmpath.planners.options`).
"""

from __future__ import annotations

import os
import time
import warnings
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, Callable, Mapping

import numpy as np

from .errors import InputError
from .memory import check_memory, default_cap
from .outputs import run_folder, write_json, write_npz
from .planners import (DEFAULT_PLANNER, AgentFrame, PlanHooks, PlannerOptions, PlannerSpec, PlanResult, get_spec,
                       specs)
from .planners.contract import result_document
from .planners.contract import trajectory_arrays as _trajectory_arrays
from .planners.solve import check_dims, solve
from .sensing.setup import local_problem, mover_seed
from .problem import Problem, problem_from_arena, problem_from_blocked
from .run_options import labelled, parse_run_options
from .stop import NEVER, Stop
from .swarm.simulate import Recording
from .world.arena import Arena
from .world.grid import MatrixValues
from .world.sources import Source, load_source


@dataclass(frozen=True, eq=False)
class RunOutput:
    """A finished run: the problem, the planner's result, and what was written."""

    problem: Problem
    result: PlanResult
    seed: int
    wall_time_s: float
    source: Source | None
    record: dict[str, Any]
    files: list[Path] = field(default_factory=list)
    options: PlannerOptions | None = None
    notes: list[str] = field(default_factory=list)


def make_problem(source: Source | Arena, *, robots: int | None, values: MatrixValues,
                 start: tuple[int, ...] | None, goal: tuple[int, ...] | None,
                 goal_tolerance: float | None, steps: int | None) -> Problem:
    """The problem for a source: its zones, or the given start and goal cells (voxels in 3D).

    ``robots`` (when given) is checked against the start zone's free cells.
    """
    if isinstance(source, Arena):
        source = Source("", "arena", None, source, source.resolution)  # type: ignore[arg-type]
    if source.arena is not None:
        return problem_from_arena(source.arena, robots=robots, values=values, start=start, goal=goal,
                                  goal_tolerance=goal_tolerance, step_limit=steps, source=source.path)
    if start is None or goal is None:
        xyz = "X,Y,Z" if np.ndim(source.blocked) == 3 else "X,Y"
        raise InputError(f"a {source.kind} map has no start or goal zone; give both --start {xyz} and --goal {xyz}",
                         source=source.path, field="start" if start is None else "goal")
    return problem_from_blocked(source.blocked, start, goal, values=values, goal_tolerance=goal_tolerance,
                                step_limit=steps, resolution=source.resolution, source=source.path)


def as_source(source: str | os.PathLike | Arena | Source) -> Source:
    """Any input as a :class:`Source` (a path is read, an arena rasterised)."""
    if isinstance(source, (str, os.PathLike)):
        return load_source(source)
    if isinstance(source, Arena):
        from .world.grid import rasterise

        return Source("", "arena", rasterise(source)[0], source, source.resolution)
    return source


def planner_options(spec: PlannerSpec, options: Mapping[str, Any] | PlannerOptions | None,
                    more: Mapping[str, Any], *, label: Callable[[str], str] = str) -> PlannerOptions:
    """The planner's options from ``options`` and the keyword options ``more`` (which win)."""
    if isinstance(options, PlannerOptions):
        options = options.to_dict()
    return spec.parse({**dict(options or {}), **dict(more)}, label=label)


def run(
    source: str | os.PathLike | Arena | Source,
    *,
    out: str | os.PathLike | None = None,
    planner: str = DEFAULT_PLANNER,
    options: Mapping[str, Any] | PlannerOptions | None = None,
    seed: int = 0,
    steps: int | None = None,
    goal_tolerance: float | None = None,
    start: tuple[int, ...] | None = None,
    goal: tuple[int, ...] | None = None,
    vicinity_depth: int = MatrixValues.vicinity_depth,
    sensor_range: int | None = None,
    sensing: float | None = None,
    sensor_model: str | None = None,
    movers: int = 0,
    record: str | None = None,
    figures: bool = True,
    animate: bool = False,
    animate_obstacles: bool | None = None,
    video: str | None = None,
    fps: float | None = None,
    frame_size: str | tuple[int, int] | None = None,
    progress: Callable[[int, int], None] | None = None,
    on_step: Callable[[AgentFrame], None] | None = None,
    option_label: Callable[[str], str] = str,
    before_plan: Callable[[], None] | None = None,
    memory_cap: int | None = None,
    time_limit: float | None = None,
    stop: Stop | None = None,
    **planner_kwargs: Any,
) -> RunOutput:
    """Plan on ``source`` (a path, an :class:`Arena` or a :class:`Source`) and,
    when ``out`` is given, write ``result.json``, ``trajectory.npz`` and the figures there.

    Parameters
    ----------
    planner : str
        A registered planner (:func:`swarmpath.planners.names`).
    options, **planner_kwargs
        The planner's options (see its declaration); keywords win.
    seed : int
        Seed of the run's ``np.random.Generator``; the same seed, the same result.
    steps, goal_tolerance, start, goal
        The problem: step limit, cells from the goal that count as arrived,
        start and goal cells (``(x, y)``, or voxels ``(x, y, z)``) replacing the zones.
    vicinity_depth : int
        Depth of the obstacle matrix's vicinity layers, cells (``sensor_range``
        is its deprecated old name).
    sensing, sensor_model, movers
        Local planning: robots sense the cells within ``sensing`` cells (0 or None:
        full knowledge), in line of sight (``los``) or all of them (``disc``), and
        ``movers`` random walkers move besides the arena's own moving obstacles
        (:func:`swarmpath.sensing.setup.local_problem`).
    record : str
        Frames of moving agents to keep: ``all``, ``leader``, ``none`` or ``every:K``.
    figures : bool
        Write the PNG figures (``arena.png``, ``path.png``, ``convergence.png``...).
    animate, video : bool, str
        ``animate`` writes ``swarm.gif``; ``video`` is ``gif``, ``mp4`` (``swarm.mp4``, the
        ``video`` extra) or ``both``.
    fps, frame_size
        Frames a second of the animation, and its frame size ``"WxH"`` pixels (None: sized to the map).
    progress : callable, optional
        ``progress(done, total)`` as the run advances.
    on_step : callable, optional
        ``on_step(frame)`` (:class:`~swarmpath.planners.base.AgentFrame`) after every step of moving agents.
    option_label : callable
        How option names appear in error messages (the CLI passes ``--name``).

    Every option is checked against its bounds (:mod:`swarmpath.run_options`) before
    anything is read. An option the run would not use is an error naming it and why:
    ``sensor_model`` without ``sensing``, ``fps``, ``frame_size`` or ``animate_obstacles``
    without an animation, a planner option the chosen run ignores (such as ``followers``
    without sensing or movers). ``sensor_model``, ``record``, ``fps`` and
    ``animate_obstacles`` default to ``los``, ``all``, 20 and True.
    before_plan : callable, optional
        Called once the input, the options and the problem are checked, before
        planning (the CLI compiles the engine there, saying so).
    memory_cap : int, optional
        Bytes the run may take (default: half the machine's memory). A run whose
        estimate passes it is refused before it starts, naming the option to change
        (:mod:`swarmpath.memory`), and its recorded frames are held to it as it runs.
    time_limit : float, optional
        Seconds the planning and the writing may take (from the end of ``before_plan``);
        past it the run raises :class:`~swarmpath.errors.Stopped` within a second and
        writes nothing (an earlier run's files in ``out`` stay as they were).
    stop : Stop, optional
        A stop signal to cancel the run from another thread (:mod:`swarmpath.stop`);
        ``time_limit`` makes one when none is given.
    """
    if sensor_range is not None:
        warnings.warn("run(sensor_range=...) is deprecated: it is the vicinity depth, vicinity_depth=...",
                      DeprecationWarning, stacklevel=2)
        vicinity_depth = sensor_range
    with labelled(option_label):
        return _run(source, out=out, planner=planner, options=options, seed=seed, steps=steps,
                    goal_tolerance=goal_tolerance, start=start, goal=goal, vicinity_depth=vicinity_depth,
                    sensing=sensing, sensor_model=sensor_model, movers=movers, record=record, figures=figures,
                    animate=animate, animate_obstacles=animate_obstacles, video=video, fps=fps,
                    frame_size=frame_size, progress=progress, on_step=on_step, option_label=option_label,
                    before_plan=before_plan, memory_cap=memory_cap, time_limit=time_limit, stop=stop,
                    planner_kwargs=planner_kwargs)


#: The largest sensing range in a voxel world, voxels (its table of rays grows as R**3).
MAX_SENSING3 = 16


def _unused_run_options(*, sensing, sensor_model, movie, fps, frame_size, animate_obstacles, voxels: bool) -> None:
    """Refuse a run option the run would not use, naming it and why."""
    if sensor_model is not None and not sensing:
        raise InputError("is used only with --sensing R (robots that sense); without it the map is known",
                         field="sensor_model")
    for name, value in (("fps", fps), ("frame_size", frame_size), ("animate_obstacles", animate_obstacles)):
        if value is not None and not movie:
            raise InputError("is used only when an animation is written (--animate or --video)", field=name)
    if voxels and frame_size is not None:
        raise InputError("is not used in voxel worlds: their animation is sized to the world", field="frame_size")


def _run(source, *, out, planner, options, seed, steps, goal_tolerance, start, goal, vicinity_depth, sensing,
         sensor_model, movers, record, figures, animate, animate_obstacles, video, fps, frame_size, progress,
         on_step, option_label, before_plan, memory_cap, time_limit, stop, planner_kwargs) -> RunOutput:
    if not isinstance(seed, (int, np.integer)) or isinstance(seed, bool):
        raise InputError(f"must be an integer >= 0, got {seed!r}", field="seed")
    size = frame_size if not isinstance(frame_size, tuple) else "x".join(str(v) for v in frame_size)
    checked = parse_run_options(dict(seed=seed, steps=steps, goal_tolerance=goal_tolerance,
                                     vicinity_depth=vicinity_depth, sensing=sensing, sensor_model=sensor_model,
                                     movers=movers, record=record, fps=fps, frame_size=size))
    seed, sensing = int(checked.seed), checked.sensing
    movie = animation_options(animate, video, checked.fps, frame_size)
    source = as_source(source)
    voxels = source.blocked is not None and np.ndim(source.blocked) == 3
    _unused_run_options(sensing=sensing, sensor_model=sensor_model, movie=movie, fps=fps, frame_size=frame_size,
                        animate_obstacles=animate_obstacles, voxels=voxels)
    sensor_model, record, fps = checked.sensor_model, checked.record, checked.fps
    animate_obstacles = True if animate_obstacles is None else animate_obstacles
    if movie and Recording.parse(record).mode in ("none", "leader"):
        raise InputError("an animation needs recorded frames; use --record all or every:K", field="record")
    given = {**dict(options.to_dict() if isinstance(options, PlannerOptions) else options or {}), **planner_kwargs}
    dims = 3 if voxels else 2
    for name, cell in (("start", start), ("goal", goal)):
        if cell is not None and len(cell) != dims:
            want = "a voxel map needs a voxel X,Y,Z" if voxels else "a 2D map needs a cell X,Y"
            raise InputError(f"{want}, got {','.join(str(v) for v in cell)}", source=source.path or None,
                             field=option_label(name))
    arena_movers = source.arena.mover_specs() if source.arena is not None else ()
    if voxels:
        check_dims(planner, 3)
        if (movers or arena_movers) and not sensing:
            what = "random walkers" if movers else "the arena's moving obstacles"
            raise InputError(f"{what} in a voxel world meet robots that sense only; give --sensing R",
                             source=None if movers else source.path or None, field="movers" if movers else "sensing")
        if sensing and sensing > MAX_SENSING3:
            raise InputError(f"must be at most {MAX_SENSING3} voxels in a voxel world (its table of rays grows as "
                             f"R**3), got {sensing!r}", field="sensing")
        if sensing and not get_spec(planner).senses3d:
            able = ", ".join(s.name for s in specs() if s.senses3d)
            raise InputError(f"planner {planner!r} does not sense in voxel worlds; planners that do: {able}",
                             field="sensing")
    spec = get_spec(planner)
    opts = planner_options(spec, options, planner_kwargs, label=option_label)
    values = MatrixValues(vicinity_depth=vicinity_depth)
    recording = Recording.parse(record)
    t0 = time.perf_counter()
    problem = make_problem(source, robots=spec.agents_of(opts) if start is None else None, values=values,
                           start=start, goal=goal, goal_tolerance=goal_tolerance, steps=steps)
    if voxels:  # the voxel world's random walkers are placed by the planner that meets them
        problem = local_problem(problem, sensing=sensing, sensor_model=sensor_model, seed=seed)
        if movers or arena_movers:
            problem = replace(problem, movers=arena_movers, walkers=int(movers), mover_seed=mover_seed(seed))
    else:
        problem = local_problem(problem, sensing=sensing, sensor_model=sensor_model, movers=movers,
                                arena_movers=arena_movers, seed=seed)
    spec.check_used(opts, problem, given, label=option_label)
    cap = default_cap() if memory_cap is None else int(memory_cap)
    parts = check_memory(problem, spec, opts, recording, cap=cap, label=option_label,
                         cap_name="the cap" if memory_cap is not None else "the cap of half this machine's memory")
    recording = replace(recording, max_bytes=max(1, cap - sum(v for k, v in parts.items() if k != "frames")))
    stop = _stop_of(time_limit, stop, option_label)
    if before_plan is not None:  # the input and the problem are known to be good now
        before_plan()
    if time_limit is not None:  # the clock starts now, after any compiling
        stop = Stop(time_limit=time_limit)
    hooks = PlanHooks(recording=recording, progress=progress, on_step=on_step, stop=stop)
    result = solve(problem, spec, opts, rng=np.random.default_rng(seed), hooks=hooks)
    wall = time.perf_counter() - t0
    output = RunOutput(problem, result, int(seed), wall, source, {}, options=opts,
                       notes=_clamp_notes(problem, goal_tolerance, sensing, option_label))
    output.record.update(result_record(output))
    if out is not None:
        output.files.extend(write_outputs(Path(out), output, figures=figures, animate=animate,
                                          animate_obstacles=animate_obstacles, video=video, fps=fps,
                                          frame_size=frame_size, stop=stop))
    return output


def _clamp_notes(problem: Problem, goal_tolerance: float | None, sensing: float,
                 label: Callable[[str], str]) -> list[str]:
    """What the grid changed of the options given: a range past its diagonal is the diagonal."""
    notes = []
    if goal_tolerance is not None and goal_tolerance > problem.goal_tolerance:
        notes.append(f"{label('goal_tolerance')} {goal_tolerance:g} is past the grid's diagonal; the diagonal, "
                     f"{problem.goal_tolerance:.4g}, takes in every cell just as well")
    if sensing and problem.sensor is not None and sensing > problem.sensor.radius:
        notes.append(f"{label('sensing')} {sensing:g} is past the grid's diagonal; the diagonal, "
                     f"{problem.sensor.radius:.4g}, senses every cell in reach just as well")
    return notes
def _stop_of(time_limit: float | None, stop: Stop | None, label: Callable[[str], str]) -> Stop:
    """The run's stop from ``time_limit`` and ``stop`` (checked: one clear error names the option)."""
    if time_limit is not None and stop is not None:
        raise InputError("give a time limit or a stop, not both (Stop(time_limit=...) has both)",
                         field=label("time_limit"))
    if time_limit is not None:
        try:
            return Stop(time_limit=time_limit)
        except InputError as e:
            raise InputError(e.message, field=label("time_limit")) from None
    return NEVER if stop is None else stop


def animation_options(animate: bool, video: str | None, fps: float, frame_size, *,
                      label: Callable[[str], str] = str) -> dict[str, Any] | None:
    """The checked animation options: ``{"formats", "fps", "frame_size"}``, or None when there is
    no animation to write. An MP4 without the ``video`` extra is one clear error, said now;
    ``label`` names the options in messages (``--frame-size`` in the CLI)."""
    from .viz.animate import parse_frame_size, video_formats
    from .viz.video import video_extra

    try:
        formats = video_formats(video)
        if not isinstance(fps, (int, float)) or isinstance(fps, bool) or not 0 < fps <= 100:
            raise InputError(f"must be a number of frames a second in (0, 100], got {fps!r}", field="fps")
        size = parse_frame_size(frame_size)
    except InputError as e:
        raise InputError(e.message, source=e.source, field=label(e.field) if e.field else e.field) from None
    if animate and "gif" not in formats:
        formats = ("gif", *formats)
    if not formats:
        return None
    if "mp4" in formats:
        video_extra("swarm.mp4")
    return {"formats": formats, "fps": float(fps), "frame_size": size}


def result_record(output: RunOutput) -> dict[str, Any]:
    """The ``result.json`` document of a run."""
    src = output.source
    return result_document(output.problem, output.result, seed=output.seed, wall_time_s=output.wall_time_s,
                           source_path=src.path if src else "", source_kind=src.kind if src else "arena")


def trajectory_arrays(output: RunOutput) -> dict[str, np.ndarray]:
    """The arrays of ``trajectory.npz``."""
    return _trajectory_arrays(output.problem, output.result)


#: The files a run writes by these names (besides a figure per planner layer, ``<layer>.png``).
def write_stopped(out: str | os.PathLike, *, planner: str, seed: int, reason: str, message: str) -> Path:
    """The ``result.json`` of a run stopped before it finished (``reason`` ``time_limit`` or
    ``cancelled``): success false, the reason and why, in place of the earlier run's files in ``out``."""
    with run_folder(Path(out), RUN_OUTPUTS) as tmp:
        write_json(tmp / "result.json", {"success": False, "status": "stopped", "reason": reason,
                                         "message": message, "planner": planner, "seed": int(seed)})
    return Path(out) / "result.json"


RUN_OUTPUTS = ("result.json", "trajectory.npz", "arena.png", "obstacle_matrix.png", "power_matrix.png", "path.png",
               "belief.png", "convergence.png", "swarm.gif", "swarm.mp4", "view3d.png", "obstacles_slices.png",
               "power_slices.png", "view.html")


def write_outputs(out: Path, output: RunOutput, *, figures: bool = True, animate: bool = False,
                  animate_obstacles: bool = True, video: str | None = None, fps: float = 20.0,
                  frame_size: str | tuple[int, int] | None = None, stop: Stop = NEVER) -> list[Path]:
    """Write every output file of a run into ``out``: ``result.json``, ``trajectory.npz``, the
    figures, and ``swarm.gif`` / ``swarm.mp4`` as ``animate`` and ``video`` ask.

    The files are written into a temporary folder and then take the place of the earlier run's
    files in ``out`` (:func:`swarmpath.outputs.run_folder`): a folder used again holds the files of
    the last run only, and a run stopped while writing (``stop``, checked before every figure and
    frame) leaves ``out`` as it was."""
    out = Path(out)
    with run_folder(out, RUN_OUTPUTS) as tmp:
        names = [p.name for p in _write_files(tmp, output, figures=figures, animate=animate,
                                              animate_obstacles=animate_obstacles, video=video, fps=fps,
                                              frame_size=frame_size, stop=stop)]
    return [out / n for n in names]


def _write_files(out: Path, output: RunOutput, *, figures: bool, animate: bool, animate_obstacles: bool,
                 video: str | None, fps: float, frame_size, stop: Stop) -> list[Path]:
    movie = animation_options(animate, video, fps, frame_size)
    files = [write_json(out / "result.json", output.record), write_npz(out / "trajectory.npz", trajectory_arrays(output))]
    r, p = output.result, output.problem
    if p.dims == 3:
        return files + _write_voxel_files(out, p, r, figures=figures, movie=movie, stop=stop)
    arena = output.source.arena if output.source else None
    # local planning: what was known when (a run that sensed), the moving obstacles' cells
    known_at = r.agents.known_at if r.agents is not None and p.sensor is not None else None
    track = r.agents.movers if r.agents is not None else None
    offsets = None
    if track is not None:
        from .viz.fog import mover_offsets

        offsets = mover_offsets(p.movers) if len(p.movers) == np.shape(track)[1] else None
    # one robot walking the planner's path (a path planner's record): its trail is the path
    trail_is_path = r.robots == 1 and np.array_equal(np.asarray(r.trail), np.asarray(r.path))
    if figures:
        from .viz.fog import mover_cells
        from .viz.stills import save_figures

        from .viz.words import run_title

        title = run_title(r.success, r.reason, r.steps, r.path_length)
        swarm = r.robots > 1
        files += save_figures(out, p.grid, r.power, r.path, r.trail, arena=arena, title=title, layers=r.layers,
                              history=r.stats.get("history"), leader=r.leader, frames=r.frames,
                              frame_steps=r.frame_steps, robots=r.robots, goal_tolerance=p.goal_tolerance,
                              goal_distance=p.goal_distance if swarm and p.knows_distance else None,
                              known_at=known_at, movers=None if track is None else mover_cells(
                                  track, r.steps, offsets, p.grid.shape),
                              mover_count=None if track is None else int(np.shape(track)[1]),
                              trail_is_path=trail_is_path, stop=stop)
    if movie and r.frames is not None:
        from .viz.animate import write_animation

        files += write_animation([out / f"swarm.{kind}" for kind in movie["formats"]], p.grid, r.frames,
                                 r.frame_steps, r.trail, r.leader, obstacles=animate_obstacles, fps=movie["fps"],
                                 frame_size=movie["frame_size"], goal_tolerance=p.goal_tolerance, arena=arena,
                                 title=f"{r.planner}, {r.robots} robot{'s' if r.robots != 1 else ''}",
                                 known_at=known_at, movers=track, mover_offsets=offsets, trail_is_path=trail_is_path,
                                 stop=stop)
    return files


def _write_voxel_files(out: Path, p: Problem, r: PlanResult, *, figures: bool, movie, stop: Stop) -> list[Path]:
    """The figures and animations of a voxel world's run."""
    files: list[Path] = []
    stop.check()
    if figures:
        from .viz.stills import save_voxel_figures

        files += save_voxel_figures(out, p, r)
        stop.check()
    if movie and r.frames is not None:
        from .viz.animate import write_voxel_animation

        files += write_voxel_animation([out / f"swarm.{kind}" for kind in movie["formats"]], p.grid.blocked, r.frames,
                                       path=r.path, fps=movie["fps"])
    return files
