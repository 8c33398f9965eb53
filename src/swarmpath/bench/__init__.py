"""Benchmarks against optimal paths: the library side of ``swarmpath bench``.

A bench runs planners on many problems and appends one CSV row per problem
and planner as it finishes (:mod:`.results`: the rows and the file;
:mod:`.scenarios`: choosing rows; :mod:`.execute`: running them). The problems come from MovingAI
scenario files (``.scen`` and, for voxel worlds, ``.3dscen``, their map found beside them) through
:func:`bench`, or from any obstacle grids or volumes (for instance :mod:`swarmpath.generate`) through
:func:`bench_maps`. Both dimensions share the rows, the file (its ``dims`` column says which), the
summary, the processes and ``resume``; a voxel world is benched by the planners with a 3D form.

Every problem runs with goal tolerance 0 (the exact goal cell) and a seed of
its own, :func:`row_seed`, derived from the bench seed, the map name and the
row with :class:`numpy.random.SeedSequence`: the result of a row does not
depend on which process or machine ran it, nor in which order. A row can be
replayed alone with ``swarmpath run MAP --start X,Y --goal X,Y
--goal-tolerance 0 --seed <row_seed>`` (plus the bench's ``--planner``, its
options and ``--steps``).

The output (:data:`COLUMNS`) is a CSV file. Rows are appended as they finish,
each whole line with one ``write`` call on an unbuffered file, so a killed
bench leaves at most one partial last line. (The atomic writers of
:mod:`swarmpath.outputs` replace whole files; a file that grows row by row
cannot go through them.) With ``resume=True`` a partial last line is cut off
and the rows already present, by ``(planner, map, row)``, are skipped: an interrupted
bench (Ctrl-C, a killed process or machine) continues without losing or
repeating a row. The file does not record the options: resume with the same
seed, planner options and steps. Without ``resume`` an existing output is
refused, so that no result is mixed into another by mistake.

Rows run in parallel processes on this machine (``jobs``,
:class:`concurrent.futures.ProcessPoolExecutor`) or on a Dask distributed
cluster (``scheduler``, the address of its scheduler; the workers need
swarmpath installed).

A row whose goal cannot be reached from its start (MovingAI marks these with
optimal length 0) gets reason ``unreachable``; it is left out of the success
rate and the ratios.
"""

from __future__ import annotations

import os
from dataclasses import replace
from pathlib import Path
from typing import Any, Callable, Mapping, Sequence

from ..errors import InputError
from ..planners import DEFAULT_PLANNER, get_spec, specs
from ..run_options import ProblemOptions, labelled, parse_run_options
from .execute import (BenchSettings, check_jobs, connect, default_jobs, execute, execute_work, row_seed,
                      run_row)
from .results import (COLUMNS, HEADER, UNREACHABLE, BenchMap, BenchRow, BenchSummary, RowResult, _append,
                      read_results, summarise, summarise_by_planner)
from .scenarios import load_scenarios, sample_rows


def bench_maps(
    maps: Sequence[BenchMap],
    out: str | os.PathLike,
    settings: BenchSettings | Sequence[BenchSettings] | None = None,
    *,
    jobs: int | None = None,
    scheduler: str | None = None,
    resume: bool = False,
    progress: Callable[[int, int], None] | None = None,
    on_result: Callable[[RowResult], None] | None = None,
) -> BenchSummary:
    """Run every row of ``maps`` and append its CSV row to ``out`` as it finishes.

    Parameters
    ----------
    maps : sequence of BenchMap
        Grids and their rows; ``(map, row)`` must be unique.
    out : path
        The CSV file. It must not exist unless ``resume``.
    settings : BenchSettings or sequence of BenchSettings
        How every row runs (default :class:`BenchSettings`); with several (one a
        planner), every row runs once for each.
    jobs, scheduler
        Where rows run (see :func:`execute`); a scheduler address is
        connected to before ``out`` is touched.
    resume : bool
        Continue ``out``: cut a partial last line, skip rows already in it.
    progress : callable, optional
        ``progress(done, total)`` after each row (and once before the first).
    on_result : callable, optional
        Called with each :class:`RowResult` run now (with ``violations`` when checked).

    Returns
    -------
    BenchSummary
        Over every selected row in ``out``; ``by_planner`` holds one a planner.
    """
    out = Path(out)
    if settings is None:
        settings = BenchSettings()
    plan = [settings] if isinstance(settings, BenchSettings) else list(settings)
    names = [s.planner for s in plan]
    if len(set(names)) != len(names):
        raise InputError(f"planner {next(n for i, n in enumerate(names) if n in names[:i])!r} is given twice",
                         field="--planner")
    check_dims(maps, plan)
    rows = [r for m in maps for r in m.rows]
    keys = [r.key for r in rows]
    if len(set(keys)) != len(keys):
        dup = next(k for i, k in enumerate(keys) if k in keys[:i])
        raise InputError(f"problem {dup[1]} of map {dup[0]!r} is given twice", field="map")
    if out.is_dir():
        raise InputError("is a folder; expected a CSV file to write", source=str(out), field="--out")
    existing: list[RowResult] = []
    if out.exists():
        if not resume:
            raise InputError("already exists; continue it with --resume, or remove it", source=str(out), field="--out")
        existing = read_results(out, repair=True)
    wanted = {(s.planner, *k) for s in plan for k in keys}
    done = {r.run_key: r for r in existing if r.run_key in wanted}
    todo = [(s, r) for s in plan for r in rows if (s.planner, *r.key) not in done]
    total = len(plan) * len(rows)
    client = None
    if scheduler is not None:
        client = connect(scheduler) if isinstance(scheduler, str) else scheduler
    else:
        jobs = check_jobs(jobs)
    results = list(done.values())
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
        fd = os.open(out, os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o666)
    except OSError as e:
        if client is not None and client is not scheduler:
            client.close()
        raise InputError(f"cannot write the file: {e.strerror or e}", source=str(out), field="--out") from None
    try:
        if os.fstat(fd).st_size == 0:
            _append(fd, HEADER)
        if progress is not None:
            progress(len(done), total)
        for res in execute_work(maps, todo, jobs=jobs, scheduler=client):  # one pool for every planner
            _append(fd, res.csv_line())
            results.append(res)
            if on_result is not None:
                on_result(res)
            if progress is not None:
                progress(len(results), total)
    finally:
        os.close(fd)
        if client is not None and client is not scheduler:
            client.close()
    ran = {r.run_key for r in results} - set(done)
    summary = summarise(results, ran=len(ran))
    by = summarise_by_planner(results, ran)
    return replace(summary, by_planner={n: by[n] for n in names if n in by})  # in the order given


def bench(
    scen_paths: Sequence[str | os.PathLike],
    out: str | os.PathLike,
    *,
    sample: int | None = None,
    seed: int = 0,
    planners: Sequence[str] | str = DEFAULT_PLANNER,
    options: Mapping[str, Any] | None = None,
    steps: int | None = None,
    jobs: int | None = None,
    scheduler: str | None = None,
    resume: bool = False,
    progress: Callable[[int, int], None] | None = None,
    option_label: Callable[[str], str] = str,
    sensing: float | None = None,
    sensor_model: str | None = None,
    movers: int = 0,
    **planner_options: Any,
) -> BenchSummary:
    """``swarmpath bench``: run the rows of MovingAI scenario files (``.scen``, ``.3dscen``) into the CSV file ``out``.

    ``sample`` rows of each file (spread over its buckets, see
    :func:`sample_rows`), or all, for each of ``planners``. ``options`` and the
    keyword options go to every planner that declares them (an option no
    chosen planner has is an error); a key ``"PLANNER.KEY"`` goes to that
    planner only. The other parameters as in :class:`BenchSettings` and
    :func:`bench_maps`.
    """
    with labelled(option_label):  # the bounds every front end shares
        parse_run_options(dict(seed=seed, steps=steps, sensing=sensing, sensor_model=sensor_model, movers=movers),
                          cls=ProblemOptions)
        if sensor_model is not None and sensor_model != "los" and not sensing:
            raise InputError("is used only with --sensing R (robots that sense); without it the map is known",
                             field="sensor_model")
    sensor_model = sensor_model or "los"
    names = [planners] if isinstance(planners, str) else list(planners)
    plan = settings_for(names, {**dict(options or {}), **planner_options}, seed=seed, steps=steps,
                        option_label=option_label, sensing=sensing, sensor_model=sensor_model, movers=movers)
    maps = load_scenarios(scen_paths, sample)
    return bench_maps(maps, out, plan, jobs=jobs, scheduler=scheduler, resume=resume, progress=progress)


def check_dims(maps: Sequence[BenchMap], plan: Sequence[BenchSettings]) -> None:
    """One clear error when a voxel world is benched by a planner without a 3D form, or with
    sensing or movers (2D only)."""
    if not any(m.blocked.ndim == 3 for m in maps):
        return
    voxel = [s for s in specs() if 3 in s.dims]
    for s in plan:
        if 3 not in get_spec(s.planner).dims:
            raise InputError(f"planner {s.planner!r} has no 3D form; allowed for .3dscen files: "
                             f"{', '.join(v.name for v in voxel)}", field="--planner")
        if s.sensing or s.movers:
            raise InputError("a .3dscen bench plans with the whole volume known: no --sensing or --movers",
                             field="--sensing" if s.sensing else "--movers")


def settings_for(planners: Sequence[str], options: Mapping[str, Any], *, seed: int = 0, steps: int | None = None,
                 option_label: Callable[[str], str] = str, **world: Any) -> list[BenchSettings]:
    """One :class:`BenchSettings` a planner, each with the options of ``options`` it declares
    (keys ``"PLANNER.KEY"`` for one planner only)."""
    if not planners:
        raise InputError("give at least one planner", field="--planner")
    specs = [get_spec(p) for p in planners]
    for key in options:
        target, _, name = key.rpartition(".")
        if target and target not in planners:
            raise InputError(f"option {key!r} names planner {target!r}, which is not benched "
                             f"({', '.join(planners)})", field=option_label(name))
        if not target and not any(name in s.options.model_fields for s in specs):
            raise InputError(f"unknown field: no benched planner ({', '.join(planners)}) has an option {name!r}",
                             field=option_label(name))
    out = []
    for s in specs:
        mine = {k: v for k, v in options.items() if "." not in k and k in s.options.model_fields}
        mine.update({k.partition(".")[2]: v for k, v in options.items() if k.partition(".")[0] == s.name and "." in k})
        out.append(BenchSettings(seed=seed, planner=s.name, options=mine, steps=steps, option_label=option_label,
                                 **world))
    return out


__all__ = ["COLUMNS", "HEADER", "UNREACHABLE", "BenchMap", "BenchRow", "BenchSettings", "BenchSummary", "RowResult",
           "bench", "bench_maps", "check_dims", "check_jobs", "connect", "default_jobs", "execute", "execute_work",
           "load_scenarios", "read_results", "row_seed", "run_row", "sample_rows", "settings_for", "summarise",
           "summarise_by_planner"]
