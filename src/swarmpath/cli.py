"""The ``swarmpath`` command line: a thin shell over :mod:`swarmpath.run` and friends.

Bad input prints one line naming the file, the field and what is allowed, and
exits with status 2; no traceback.

Planner options are not listed here: every option of every registered
planner becomes a flag of ``run`` and ``bench`` (``--robots``, ``--c1``, ...;
booleans as ``--name/--no-name``), generated from the planners' declarations
when the command line is built, and ``--set KEY=VALUE`` reaches any option,
also of a planner registered after import. ``swarmpath planners`` lists them;
the help of ``run`` and ``bench`` shows only the options of the planners
``--planner`` names (the default planner when none), each with its own help.
"""

from __future__ import annotations

import inspect
import sys
from pathlib import Path
from typing import Any, Literal, Optional, get_origin

import typer
from rich.console import Console

from .cells import parse_cell, parse_point
from .errors import InputError, Stopped, SwarmpathError
from .planners import DEFAULT_PLANNER, parse_assignments, specs
from .stop import Stop
from .world.grid import MatrixValues

#: The exit status of a run stopped by --time-limit (as timeout(1) exits).
EXIT_STOPPED = 1

err = Console(stderr=True)
out = Console()
PANEL = "Planner options (swarmpath planners lists them)"


def _cell(value: Optional[str], name: str) -> Optional[tuple[int, int]]:
    return None if value is None else parse_cell(value, source=name)


def _point(value: Optional[str], name: str) -> Optional[tuple[int, ...]]:
    """A cell X,Y or, in a voxel world, a voxel X,Y,Z."""
    return None if value is None else parse_point(value, source=name)


def _flag(name: str) -> str:
    return "--" + name.replace("_", "-")


def _label(name: str) -> str:
    """An option as the command line spells it: ``goal_tolerance`` is ``--goal-tolerance``."""
    from .run_options import CLI_FLAGS

    return CLI_FLAGS.get(name) or (_flag(name) if name else name)


# --------------------------------------------------------------------------- generated planner flags


def _cli_type(annotation) -> type:
    if get_origin(annotation) is Literal:
        return str
    return annotation if annotation in (int, float, bool, str) else str


def planner_flag_params() -> list[inspect.Parameter]:
    """One keyword parameter ``opt_<name>`` (a typer option ``--name``) per option name
    of the registered planners; its help names the planners that have it."""
    owners: dict[str, list[tuple[str, Any]]] = {}
    for spec in specs():
        for name, info in spec.options.model_fields.items():
            owners.setdefault(name, []).append((spec.name, info))
    params = []
    for name, found in owners.items():
        kinds = {_cli_type(info.annotation) for _, info in found}
        kind = kinds.pop() if len(kinds) == 1 else str
        decls = (f"{_flag(name)}/--no-{name.replace('_', '-')}",) if kind is bool else (_flag(name),)
        help_text = f"{found[0][1].description} [{', '.join(p for p, _ in found)}]"
        params.append(inspect.Parameter(
            f"opt_{name}", inspect.Parameter.KEYWORD_ONLY, annotation=Optional[kind],
            default=typer.Option(None, *decls, help=help_text, show_default=False, rich_help_panel=PANEL)))
    return params


def _help_planners(args: list[str]) -> list[str]:
    """The planners a command line names with ``--planner X`` (or ``--planner=X``; commas
    separate several, as ``bench`` takes them), else the default planner."""
    chosen: list[str] = []
    for i, word in enumerate(args):
        if word == "--planner" and i + 1 < len(args):
            chosen = args[i + 1].split(",")
        elif word.startswith("--planner="):
            chosen = word.split("=", 1)[1].split(",")
    return [p.strip() for p in chosen if p.strip()] or [DEFAULT_PLANNER]


def planner_help_params(params: list, planners: list[str]) -> list:
    """The command's ``params`` as its help shows them for ``planners``: the generated
    planner flags of those planners only, each with the help of its own declaration
    (description, default, what is allowed); the other flags as they are."""
    import copy

    from .planners import get_spec
    from .planners.options import allowed_text

    chosen = [get_spec(name) for name in planners]  # an unknown name: one line naming the allowed ones
    panel = (f"Options of {', '.join(planners)} (--planner NAME --help: another planner's; "
             "swarmpath planners lists them all)")
    own: dict[str, str] = {}
    for spec in chosen:
        defaults = spec.options().to_dict()
        for name, info in spec.options.model_fields.items():
            text = f"{info.description} Default {defaults[name]!r}; allowed: {allowed_text(info)}."
            own.setdefault(name, text if len(chosen) == 1 else f"[{spec.name}] {text}")
    shown = []
    for param in params:
        name = param.name[4:] if param.name and param.name.startswith("opt_") else None
        if name is None:
            shown.append(param)
        elif name in own:
            param = copy.copy(param)
            param.help = own[name]
            param.rich_help_panel = panel
            shown.append(param)
    return shown


def _planner_help_command():
    """The command class of ``run`` and ``bench``: parsing sees every planner's flags; the help
    shows only those of the planners ``--planner`` names (the default planner when none)."""
    from typer.core import TyperCommand

    class PlannerHelpCommand(TyperCommand):
        def parse_args(self, ctx, args):
            ctx.meta["swarmpath.args"] = list(args)
            return super().parse_args(ctx, args)

        def format_help(self, ctx, formatter):
            ctx.meta["swarmpath.help"] = True
            try:
                return super().format_help(ctx, formatter)
            finally:
                ctx.meta.pop("swarmpath.help", None)

        def get_params(self, ctx):
            params = super().get_params(ctx)
            if not ctx.meta.get("swarmpath.help"):
                return params
            return planner_help_params(params, _help_planners(ctx.meta.get("swarmpath.args", [])))

    return PlannerHelpCommand


def _given_options(kwargs: dict[str, Any], assignments: list[str]) -> dict[str, Any]:
    """The planner options given on the command line: the generated flags and ``--set``. An
    option given both ways is an error: it is set once."""
    given = {k[4:]: v for k, v in kwargs.items() if k.startswith("opt_") and v is not None}
    for key, value in parse_assignments(assignments or []).items():
        if key in given:
            raise InputError(f"given twice, as {_flag(key)} {given[key]} and as --set {key}={value}; give it once",
                             field=_flag(key))
        given[key] = value
    return given


def _with_params(template, extra: list[inspect.Parameter]):
    """A command callback with ``template``'s parameters plus ``extra`` (its body is ``template``)."""
    base = inspect.signature(template, eval_str=True)
    fixed = [p for p in base.parameters.values() if p.kind is not p.VAR_KEYWORD]

    def callback(**kwargs):
        return template(**kwargs)

    callback.__name__ = template.__name__
    callback.__doc__ = template.__doc__
    callback.__signature__ = base.replace(parameters=[*fixed, *extra])
    return callback


# --------------------------------------------------------------------------- commands


def run_command(
    input: Path = typer.Argument(..., help="Arena file (.toml/.json/.yaml) or map (.map, ROS .yaml, .png/.bmp)."),
    out_dir: Path = typer.Option(Path("out"), "--out", "-o", help="Folder for result.json, trajectory.npz and figures."),
    planner: str = typer.Option(DEFAULT_PLANNER, help="Planner name (swarmpath planners lists them)."),
    assignments: list[str] = typer.Option([], "--set", help="A planner option KEY=VALUE (repeatable)."),
    seed: int = typer.Option(0, help="Random seed; the same seed gives the same result."),
    steps: Optional[int] = typer.Option(None, help="Step limit (default scales with the map)."),
    goal_tolerance: Optional[float] = typer.Option(None, help="Cells from the goal point that count as arrived; 0 = the exact cell (default 5% of the diagonal)."),
    start: Optional[str] = typer.Option(None, help="Start cell X,Y replacing the start zone (X,Y,Z in a voxel world)."),
    goal: Optional[str] = typer.Option(None, help="Goal cell X,Y replacing the goal zone (X,Y,Z in a voxel world)."),
    vicinity: Optional[int] = typer.Option(None, "--vicinity", help=f"Vicinity depth around obstacles in the obstacle matrix, cells (default {MatrixValues.vicinity_depth})."),
    sensor_range: Optional[int] = typer.Option(None, "--sensor-range", hidden=True, help="Deprecated: --vicinity."),
    sensing: Optional[float] = typer.Option(None, "--sensing", help="Local planning: each robot senses the cells within R cells (0 or absent: the whole map is known)."),
    sensor_model: Optional[str] = typer.Option(None, "--sensor-model", help="With --sensing: los (the default): only cells in line of sight (a lidar); disc: every cell in range."),
    movers: int = typer.Option(0, "--movers", help="Add K random walkers of one cell (besides the arena's own moving obstacles)."),
    record: Optional[str] = typer.Option(None, help="Positions to record: all (the default), leader, none or every:K."),
    figures: bool = typer.Option(True, help="Write the PNG figures."),
    animate: bool = typer.Option(False, "--animate", help="Also write swarm.gif."),
    video: Optional[str] = typer.Option(None, "--video", help="Also write the animation as gif (swarm.gif), mp4 (swarm.mp4, needs the video extra) or both."),
    fps: Optional[float] = typer.Option(None, "--fps", help="Frames a second of the animation (default 20)."),
    frame_size: Optional[str] = typer.Option(None, "--frame-size", help="Frame size of the animation, WIDTHxHEIGHT pixels (default: sized to the map)."),
    animate_obstacles: Optional[bool] = typer.Option(None, "--animate-obstacles/--no-animate-obstacles", help="Draw obstacles in the animation (the default)."),
    quiet: bool = typer.Option(False, "--quiet", "-q", help="No progress bar."),
    time_limit: Optional[float] = typer.Option(None, "--time-limit", metavar="SECONDS", help=(
        "Stop the run after SECONDS of planning and writing (compiling excluded), within a second; result.json "
        "says so (success false) and the exit status is 1.")),
    **planner_flags: Any,
) -> None:
    """Run a planner on an arena or a map and write the results into --out.

    Exit status: 0 the goal was reached, 1 the run ended without reaching it (result.json is written, with success false), 2 bad input (one line on stderr, nothing written)."""  # noqa: E501
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

    from .run import run as run_job

    depth = vicinity
    if sensor_range is not None:
        err.print("warning: --sensor-range is deprecated; it is the vicinity depth, --vicinity", highlight=False)
        depth = sensor_range if depth is None else depth
    kwargs = dict(
        out=out_dir, planner=planner, options=_given_options(planner_flags, assignments), seed=seed, steps=steps,
        goal_tolerance=goal_tolerance, start=_point(start, "--start"), goal=_point(goal, "--goal"),
        vicinity_depth=MatrixValues.vicinity_depth if depth is None else depth, record=record, figures=figures,
        animate=animate, animate_obstacles=animate_obstacles, video=video, fps=fps, frame_size=frame_size,
        option_label=_label, sensing=sensing, sensor_model=sensor_model, movers=movers,
    )
    # a stop is checked between bounded chunks of work: Ctrl-C and --time-limit take effect within a second
    kwargs.update({"time_limit": time_limit} if time_limit is not None else {"stop": Stop()})
    # bad input is said before anything is compiled
    kwargs["before_plan"] = lambda: compile_first(planner, kwargs["options"], spinner=not quiet)
    try:
        if quiet or not err.is_terminal:
            res = run_job(input, **kwargs)
        else:
            with Progress(TextColumn("[bold]steps"), BarColumn(), MofNCompleteColumn(), TimeElapsedColumn(),
                          console=err, transient=True) as bar:
                task = bar.add_task("run", total=None)

                def progress(k: int, limit: int) -> None:
                    bar.update(task, completed=k, total=limit)

                res = run_job(input, progress=progress, **kwargs)
    except Stopped as e:
        if e.reason != "time_limit":
            raise
        from .run import write_stopped

        write_stopped(out_dir, planner=planner, seed=seed, reason=e.reason, message=str(e))
        err.print(f"stopped: {e}; wrote {out_dir}/result.json (success false)", highlight=False, soft_wrap=True)
        return 1
    r = res.result
    for note in getattr(res, "notes", ()):
        err.print(f"note: {note}", highlight=False, soft_wrap=True, markup=False)
    extra = "".join(f", {k} {v:.4g}" if isinstance(v, float) else f", {k} {v}" for k, v in r.summary.items()
                    if isinstance(v, (str, int, float)) and not isinstance(v, bool))
    out.print(
        f"{'reached the goal' if r.success else 'stopped: ' + r.reason} in {r.steps} steps; "
        f"path {len(r.path)} cells, length {r.path_length:.3f}; {r.planner}, {r.robots} robot{'' if r.robots == 1 else 's'}{extra}, "
        f"seed {seed}; wall time {res.wall_time_s:.2f} s; wrote {out_dir}/",
        highlight=False, soft_wrap=True,
    )
    return 0 if r.success else 1


def compile_first(planner: str, options: dict[str, Any], *, spinner: bool = True) -> None:
    """When a run of ``planner`` would compile the engine, say so in one line (stderr) and
    compile it now, with a spinner and the time elapsed on a terminal. A bad planner name
    or option is said first (and nothing compiled)."""
    from .planners import get_spec
    from .warmup import NOTICE, engine_cached

    get_spec(planner).parse(options, label=_label)
    if engine_cached(planner):
        return
    err.print(NOTICE if planner == "pso" else f"compiling the {planner} planner's kernels once", highlight=False)
    _warm([planner], spinner)


def _warm(planners: list[str], spinner: bool):
    from .warmup import warmup

    if not spinner or not err.is_terminal:
        return warmup(planners)
    from rich.progress import Progress, SpinnerColumn, TextColumn, TimeElapsedColumn

    with Progress(SpinnerColumn(), TextColumn("[bold]compiling[/bold] {task.description}"), TimeElapsedColumn(),
                  console=err, transient=True) as bar:
        task = bar.add_task("", total=None)
        return warmup(planners, progress=lambda done, total, label: bar.update(
            task, description=f"{label} ({done + 1}/{total})" if done < total else "done"))


def warmup_command(
    planner: list[str] = typer.Option([], "--planner", help="A planner to compile for (repeatable; default pso)."),
    every: bool = typer.Option(False, "--all", help="Compile for every registered planner."),
) -> None:
    """Compile the engine ahead (numba kernels, cached on disk): fields, searches, the swarm step
    on one and two threads, path tidying; --all also every other planner's kernels."""
    from .planners import get_spec, names
    from .warmup import NOTICE, engine_cached

    chosen = names() if every else (planner or ["pso"])
    for name in chosen:
        get_spec(name)
    if not all(engine_cached(name) for name in chosen):
        err.print(NOTICE if chosen == ["pso"] else f"compiling the kernels of {', '.join(chosen)} once",
                  highlight=False)
    done = _warm(list(chosen), spinner=True)
    what = "the swarm engine" if chosen == ["pso"] else f"the kernels of {', '.join(chosen)}"
    if done.compiled:
        out.print(f"compiled {what} ({done.compiled} kernels) in {done.seconds:.1f} s; later runs load it from "
                  "the cache", highlight=False, soft_wrap=True)
    else:
        out.print(f"{what} was compiled already: loaded from the cache in {done.seconds:.1f} s",
                  highlight=False, soft_wrap=True)
    for part in done.skipped:
        out.print(f"skipped {part.describe()}", markup=False, highlight=False, soft_wrap=True)
    for part in done.failed:
        err.print(f"warning: {part.planner}: {part.label} failed ({part.error}); its runs will compile on first use",
                  markup=False, highlight=False, soft_wrap=True)


def planners_command(
    name: Optional[str] = typer.Argument(None, help="A planner: show its options in full."),
    json_out: bool = typer.Option(False, "--json", help="Print the planners and the JSON Schema of their options."),
) -> None:
    """List the registered planners and their options."""
    import json

    from .planners import get_spec
    from .planners.options import allowed_text

    chosen = [get_spec(name)] if name else specs()
    if json_out:
        doc = [{"name": s.name, "description": s.description, "knowledge": s.knowledge,
                "moves_agents": s.moves_agents, "dims": list(s.dims), "options": s.options.json_schema()}
               for s in chosen]
        sys.stdout.write(json.dumps(doc if name is None else doc[0], indent=2) + "\n")
        return
    for s in chosen:
        out.print(f"[bold]{s.name}[/bold]: {s.description} (knows: {s.knowledge}; plans in "
                  f"{' and '.join(f'{d}D' for d in s.dims)})", soft_wrap=True)
        defaults = s.options().to_dict()
        for key, info in s.options.model_fields.items():
            out.print(f"  {_flag(key)} {defaults[key]!r}  {info.description} Allowed: {allowed_text(info)}.",
                      highlight=False, soft_wrap=True)


def schema_command(output: Optional[Path] = typer.Argument(None, help="Write the arena JSON Schema here (default: print)."),
                   dims: int = typer.Option(2, "--dims", help="2: arena files; 3: 3D arena files (with a depth).")) -> None:
    """Print or write the JSON Schema of arena files."""
    import json

    from .outputs import atomic_write_text
    from .world.arena_file import json_schema

    if dims not in (2, 3):
        raise InputError(f"must be 2 or 3, got {dims}", field="--dims")
    text = json.dumps(json_schema(dims), indent=2) + "\n"
    if output is None:
        sys.stdout.write(text)
    else:
        atomic_write_text(output, text)


def convert_command(
    input: Path = typer.Argument(..., help="Arena file (.toml/.json/.yaml) or map (.map, ROS .yaml, .png/.bmp/.pgm)."),
    output: Path = typer.Argument(..., help="File to write; its extension picks the format unless --to is given."),
    start: Optional[str] = typer.Option(None, help="Start cell X,Y (a voxel X,Y,Z in 3D): a one-cell start zone (needed for map -> arena)."),
    goal: Optional[str] = typer.Option(None, help="Goal cell X,Y (a voxel X,Y,Z in 3D): a one-cell goal zone (needed for map -> arena)."),
    to: Optional[str] = typer.Option(None, help="arena, movingai, ros or image (default from the extension: .map movingai, .pgm ros, .png/.bmp image, .toml/.json/.yaml arena)."),
    resolution: Optional[float] = typer.Option(None, help="Cells per unit of the output (default: the input's)."),
    threshold: float = typer.Option(128, help="Image input: pixels with luminance below this (0..255) are blocked."),
) -> None:
    """Convert between arena files, MovingAI maps, ROS map YAML + PGM and images."""
    from .world.convert import convert as convert_file

    files = convert_file(input, output, start=_point(start, "--start"), goal=_point(goal, "--goal"),
                         resolution=resolution, threshold=threshold, to=to)
    out.print(f"wrote {', '.join(str(f) for f in files)}", highlight=False, soft_wrap=True)


def _generator_help() -> str:
    from .world.generate_files import families, generator_parameters

    fams = families()
    text = "; ".join(f"{f}: " + ", ".join(f"{k}={v}" for k, v in generator_parameters(f).items())
                     for f, d in fams.items() if d == 2)
    return f"A generator parameter KEY=VALUE of a 2D family (repeatable); with their defaults: {text}."


def generate_command(
    family: str = typer.Argument(..., metavar="FAMILY", help="2D: cavity, wall_gap, rings, comb, rooms, maze, cups, office, spiral; "
                                          "3D: cup, floors, pillars, blobs."),
    out_path: Path = typer.Argument(..., metavar="OUT", help="The map file (.map, or .3dmap for a 3D family; "
                                                           "appended when missing); the scenario file goes beside it."),
    size: Optional[str] = typer.Option(None, "--size", help="WxH (comb, cups), N (cavity, wall_gap, rings, spiral, "
                                                            "and the 3D cube's side, default 32)."),
    seed: int = typer.Option(0, help="Seed of the arena and of the drawn problems; the same seed writes the same files."),
    problems: int = typer.Option(1, "--problems", help="Rows of the scenario file: the family's own start and goal, "
                                                       "then pairs drawn by the seed (1..10000)."),
    assignments: list[str] = typer.Option([], "--set", help=_generator_help()),
) -> None:
    """Generate a hard arena and write it as a benchmark map with a scenario file of optimal lengths
    (MovingAI .map + .map.scen in 2D, .3dmap + .3dmap.3dscen in 3D)."""
    from .world.generate_files import generate_files

    made = generate_files(family, out_path, seed=seed, size=size, params=parse_assignments(assignments or []),
                          problems=problems)
    out.print(made.line(), highlight=False, soft_wrap=True)


def bench_command(
    scen: list[Path] = typer.Argument(..., help="MovingAI .scen (2D) or .3dscen (voxel) files; each map is found beside its scenario file."),
    out_csv: Path = typer.Option(..., "--out", "-o", help="CSV file of results, one row appended per problem."),
    planner: str = typer.Option(DEFAULT_PLANNER, help="Planner name, or several separated by commas: the same rows for each."),
    assignments: list[str] = typer.Option([], "--set", help="A planner option KEY=VALUE, or PLANNER.KEY=VALUE for one planner (repeatable)."),
    sample: Optional[int] = typer.Option(None, help="Run K rows of each file, spread over its buckets (default all)."),
    seed: int = typer.Option(0, help="Bench seed; each row derives its own from (seed, map, row)."),
    steps: Optional[int] = typer.Option(None, help="Step limit of every run (default scales with the map)."),
    jobs: Optional[int] = typer.Option(None, help="Parallel processes (default: all cores)."),
    scheduler: Optional[str] = typer.Option(None, help="Run on the Dask cluster with this scheduler address."),
    resume: bool = typer.Option(False, "--resume", help="Continue an interrupted --out file, skipping rows in it."),
    sensing: Optional[float] = typer.Option(None, "--sensing", help="Local planning: each robot senses the cells within R cells (0 or absent: the whole map is known)."),
    sensor_model: Optional[str] = typer.Option(None, "--sensor-model", help="With --sensing: los (the default): only cells in line of sight (a lidar); disc: every cell in range."),
    movers: int = typer.Option(0, "--movers", help="Add K random walkers of one cell (besides the arena's own moving obstacles)."),
    quiet: bool = typer.Option(False, "--quiet", "-q", help="No progress bar."),
    **planner_flags: Any,
) -> None:
    """Run planners on benchmark scenarios (goal tolerance 0) and compare with the optimal lengths."""
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn, TimeRemainingColumn

    from .bench import bench as run_bench

    given = _given_options(planner_flags, [])
    given.update(parse_assignments(assignments or []))
    kwargs = dict(sample=sample, seed=seed, planners=[p.strip() for p in planner.split(",") if p.strip()],
                  sensing=sensing, sensor_model=sensor_model, movers=movers,
                  options=given, steps=steps, jobs=jobs, scheduler=scheduler, resume=resume, option_label=_label)
    if quiet or not err.is_terminal:
        summary = run_bench(scen, out_csv, **kwargs)
    else:
        with Progress(TextColumn("[bold]rows"), BarColumn(), MofNCompleteColumn(), TimeElapsedColumn(),
                      TimeRemainingColumn(), console=err, transient=True) as bar:
            task = bar.add_task("bench", total=None)
            summary = run_bench(scen, out_csv, progress=lambda k, n: bar.update(task, completed=k, total=n), **kwargs)
    parts = summary.by_planner if len(summary.by_planner) > 1 else {"": summary}
    for name, s in parts.items():
        out.print((f"{name}: " if name else "") + s.line(), highlight=False, soft_wrap=True)


def bench_sim_command(
    json_out: bool = typer.Option(False, "--json", help="Print the figures as JSON."),
    quick: bool = typer.Option(False, "--quick", help="Fewer steps and seeds: a smoke run, not the figures."),
    only: Optional[list[str]] = typer.Option(
        None, "--only", help="Only these figure groups (repeatable): idle, compile, swarm, field, run, memory, animation, figures, env, 3d."),
) -> None:
    """Measure throughput: swarm steps, field builds, a 30-robot run, memory, animations (benchmarks/throughput.py)."""
    import runpy

    script = Path(__file__).resolve().parents[2] / "benchmarks" / "throughput.py"
    if not script.is_file():
        raise InputError("bench-sim runs benchmarks/throughput.py of a source checkout; it is not installed here",
                         source=str(script))
    bench = runpy.run_path(str(script))
    for group in only or []:
        if group not in bench["FIGURES"]:
            raise InputError(f"unknown figure group {group!r}; allowed: {', '.join(bench['FIGURES'])}", field="--only")
    rc = bench["main"](["--json"] * json_out + ["--quick"] * quick + [a for g in only or [] for a in ("--only", g)])
    if rc:
        raise typer.Exit(rc)


def serve_command(
    host: str = typer.Option("127.0.0.1", help="Address to bind; the default accepts only local connections."),
    port: int = typer.Option(8000, help="TCP port."),
    data_dir: Optional[Path] = typer.Option(None, help="Folder for run outputs (default: a temporary one, removed on exit)."),
    max_run_memory: int = typer.Option(1024, "--max-run-memory", min=16, max=1 << 20,
                                       help="MiB a run may take; a run whose estimate passes it is refused."),
) -> None:
    """Start the web app: draw an arena, run a planner and watch it live in the browser."""
    from .web import WebSettings
    from .web.server import serve as serve_app

    serve_app(host, port, data_dir=data_dir, settings=WebSettings(max_run_memory=max_run_memory << 20),
              echo=lambda s: out.print(s, highlight=False, soft_wrap=True))


def _print_version(value: bool) -> None:
    if value:
        from . import __version__

        out.print(f"swarmpath {__version__}", highlight=False)
        raise typer.Exit()


def _root(version: bool = typer.Option(False, "--version", callback=_print_version, is_eager=True,
                                        help="Print the version and exit.")) -> None:
    """Path planning for robot swarms with PSO on potential fields, and other planners."""


def build_app() -> typer.Typer:
    """The command line, with a flag for every option of the planners registered now."""
    app = typer.Typer(add_completion=False, no_args_is_help=True, pretty_exceptions_enable=False,
                      help="Path planning for robot swarms with PSO on potential fields, and other planners.\n\n"
                           "Exit status: 0 done (run: the goal reached), 1 a run that ended without reaching the "
                           "goal, 2 bad input (one line on stderr).")
    app.callback()(_root)
    flags = planner_flag_params()
    app.command("run", cls=_planner_help_command())(_with_params(run_command, flags))
    app.command("planners")(planners_command)
    app.command("schema")(schema_command)
    app.command("convert")(convert_command)
    app.command("bench", cls=_planner_help_command())(_with_params(bench_command, flags))
    app.command("bench-sim")(bench_sim_command)
    app.command("generate")(generate_command)
    app.command("serve")(serve_command)
    app.command("warmup")(warmup_command)
    return app


def _click_errors() -> tuple[tuple[type, ...], tuple[type, ...]]:
    """``(ClickException classes, Abort classes)`` of click and of the copy of click
    that newer typer releases carry (``typer._click``): usage errors come from either."""
    import importlib

    usage, abort = [], []
    for name in ("click.exceptions", "typer._click.exceptions"):
        try:
            mod = importlib.import_module(name)
        except ImportError:
            continue
        usage += [c for c in (getattr(mod, "ClickException", None),) if c is not None]
        abort += [c for c in (getattr(mod, "Abort", None),) if c is not None]
    return tuple(usage), tuple(abort)


def main(argv: list[str] | None = None) -> int:
    """Entry point: run the CLI, turning swarmpath errors into one line and exit status 2."""
    try:
        rc = build_app()(args=argv, standalone_mode=False)
    except InputError as e:
        err.print(f"error: {e.describe()}", highlight=False, soft_wrap=True, markup=False)
        return 2
    except Stopped as e:
        err.print(f"stopped: {e}; nothing written", highlight=False, soft_wrap=True)
        return EXIT_STOPPED
    except SwarmpathError as e:
        err.print(f"error: {e}", highlight=False, soft_wrap=True, markup=False)
        return 2
    except SystemExit as e:  # typer/click exits (e.g. --help)
        return int(e.code or 0)
    except Exception as e:  # click usage errors
        usage, abort = _click_errors()
        if isinstance(e, usage):  # one line, as every other error
            ctx = getattr(e, "ctx", None)
            where = ctx.command_path if ctx is not None else "swarmpath"
            message = " ".join(e.format_message().split())
            err.print(f"error: {message} (see '{where} --help')", highlight=False, soft_wrap=True, markup=False)
            return e.exit_code
        if isinstance(e, abort):
            err.print("aborted")
            return 130
        raise
    if rc == 130:  # Ctrl-C: typer returns the status instead of raising
        err.print("interrupted; nothing written (files of an earlier run in --out are as they were)")
    return rc if isinstance(rc, int) else 0


if __name__ == "__main__":
    sys.exit(main())
