"""Running the rows of a bench: one row's run, and many of them in processes or on a Dask cluster.

A row of a 2D map and a row of a voxel world run the same way: the grid's number of
dimensions chooses the planner's form (its 2D planner, or its registered 3D one).

Every problem runs with goal tolerance 0 (the exact goal cell) and a seed of
its own, :func:`row_seed`, derived from the bench seed, the map name and the
row with :class:`numpy.random.SeedSequence`: the result of a row does not
depend on which process or machine ran it, nor in which order.

Rows run in parallel processes on this machine (``jobs``,
:class:`concurrent.futures.ProcessPoolExecutor`, started by ``forkserver``) or
on a Dask distributed cluster (``scheduler``, the address of its scheduler;
the workers need swarmpath installed, with the ``dask`` extra). A planner
registered at run time (not by a built-in module or an entry point) is known
only to this process: bench it with ``jobs=1``.
"""

from __future__ import annotations

import hashlib
import math
import os
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from typing import Any, Callable, Iterator, Mapping, Sequence

import numpy as np

from ..errors import InputError, UnreachableGoalError
from ..planners import DEFAULT_PLANNER, PlanHooks, PlannerOptions, get_spec
from ..planners.solve import solve
from ..problem import problem_from_blocked
from ..sensing.setup import DEFAULT_SENSOR_MODEL, check_sensing, local_problem
from ..swarm.simulate import Recording
from .results import UNREACHABLE, BenchMap, BenchRow, RowResult


class BenchSettings:
    """How every row of a bench runs: the planner, its options, the bench seed.

    Parameters
    ----------
    seed : int
        Bench seed (>= 0); each row derives its own with :func:`row_seed`.
    planner : str
        A registered planner.
    options : mapping or PlannerOptions, optional
        The planner's options; keyword options (``robots=8, field="ring"``) are
        added to them. Validated by the planner's declaration.
    check_motion : bool
        Record every frame and count the motion-rule violations of each run with
        :func:`swarmpath.swarm.motion.check_transition` (slow; for the report).
    steps : int, optional
        Step limit of every run (default: the problem's, which scales with the map).
    sensing, sensor_model, movers
        Local planning (:func:`swarmpath.sensing.setup.local_problem`): the robots' sensing
        range in cells (None: full knowledge), ``los`` or ``disc``, random walkers.
    option_label : callable
        How option names appear in error messages.
    """

    def __init__(self, seed: int = 0, planner: str = DEFAULT_PLANNER, *,
                 options: Mapping[str, Any] | PlannerOptions | None = None, check_motion: bool = False,
                 steps: int | None = None, option_label: Callable[[str], str] = str, sensing: float | None = None,
                 sensor_model: str = DEFAULT_SENSOR_MODEL, movers: int = 0, **more: Any):
        if not isinstance(seed, (int, np.integer)) or isinstance(seed, bool) or seed < 0:
            raise InputError(f"must be an integer >= 0, got {seed!r}", field="seed")
        if steps is not None and (not isinstance(steps, (int, np.integer)) or isinstance(steps, bool) or steps < 1):
            raise InputError(f"must be an integer >= 1, got {steps!r}", field="steps")
        spec = get_spec(planner)
        if isinstance(options, PlannerOptions):
            options = options.to_dict()
        self.seed = int(seed)
        self.planner = spec.name
        self.options = spec.parse({**dict(options or {}), **more}, label=option_label)
        self.check_motion = bool(check_motion)
        self.steps = None if steps is None else int(steps)
        check_sensing(sensing, sensor_model)
        self.sensing = None if not sensing else float(sensing)
        self.sensor_model = sensor_model
        self.movers = int(movers)

    def __repr__(self) -> str:
        return (f"BenchSettings(seed={self.seed}, planner={self.planner!r}, options={self.options.to_dict()!r}, "
                f"check_motion={self.check_motion}, steps={self.steps}, sensing={self.sensing}, "
                f"sensor_model={self.sensor_model!r}, movers={self.movers})")

    def __eq__(self, other) -> bool:
        return isinstance(other, BenchSettings) and repr(self) == repr(other)


def row_seed(seed: int, map_name: str, row: int) -> int:
    """The seed of one row: ``SeedSequence([seed, sha256(map_name)[:16] as 4 words, row])``,
    its first 64-bit state word.

    >>> row_seed(0, "rmtst01.map", 5) == row_seed(0, "rmtst01.map", 5) != row_seed(0, "rmtst01.map", 6)
    True
    """
    words = np.frombuffer(hashlib.sha256(map_name.encode("utf-8")).digest()[:16], dtype="<u4")
    ss = np.random.SeedSequence([int(seed), *(int(w) for w in words), int(row)])
    return int(ss.generate_state(1, np.uint64)[0])


def run_row(blocked: np.ndarray, row: BenchRow, settings: BenchSettings) -> RowResult:
    """Run the planner on one row and return its result (the function workers run).

    Parameters
    ----------
    blocked : bool array ``(H, W)`` or ``(Z, Y, X)``
        The obstacle grid of the row's map, or its voxel volume (the planner's
        registered 3D form plans there, :func:`~swarmpath.planners.solve.solve`).
    row : BenchRow
        The problem.
    settings : BenchSettings
        Planner, options, bench seed, motion check.
    """
    blocked = np.asarray(blocked, dtype=bool)
    dims = blocked.ndim
    base = dict(map=row.map, row=row.row, planner=settings.planner, dims=dims, bucket=row.bucket,
                start_x=row.start[0], start_y=row.start[1], start_z=row.start[2] if dims == 3 else None,
                goal_x=row.goal[0], goal_y=row.goal[1], goal_z=row.goal[2] if dims == 3 else None,
                optimal=float(row.optimal))
    t0 = time.perf_counter()
    seed = row_seed(settings.seed, row.map, row.row)
    recording = Recording("all" if settings.check_motion else "none")
    try:
        # a voxel planner finds out by itself that a goal cannot be reached (no goal distance searched)
        problem = problem_from_blocked(blocked, row.start, row.goal, goal_tolerance=0.0, step_limit=settings.steps,
                                       source=row.map, check_reachable=dims == 2)
        problem = local_problem(problem, sensing=settings.sensing, sensor_model=settings.sensor_model,
                                movers=settings.movers, seed=seed)
        r = solve(problem, settings.planner, settings.options, rng=np.random.default_rng(seed),
                  hooks=PlanHooks(recording=recording))
    except UnreachableGoalError:
        return RowResult(**base, success=False, path_length=math.nan, ratio=math.nan, steps=0,
                         reason=UNREACHABLE, wall_time_s=time.perf_counter() - t0)
    except InputError as e:  # e.g. too few free cells around the start for the robots
        return RowResult(**base, success=False, path_length=math.nan, ratio=math.nan, steps=0,
                         reason=f"invalid: {e.message}", wall_time_s=time.perf_counter() - t0)
    wall = time.perf_counter() - t0
    length = r.path_length
    if r.success:
        ratio = length / row.optimal if row.optimal > 0 else (1.0 if length == 0 else math.inf)
    else:
        ratio = math.nan
    if r.reason == UNREACHABLE:  # a planner that finds it out by itself
        return RowResult(**base, success=False, path_length=math.nan, ratio=math.nan, steps=0,
                         reason=UNREACHABLE, wall_time_s=wall)
    violations = None
    if settings.check_motion:
        from ..swarm.motion import count_violations

        violations = count_violations(blocked, r.frames) if r.frames is not None else 0
    iterations = r.stats.get("iterations")
    return RowResult(**base, success=r.success, path_length=length, ratio=ratio, steps=r.steps,
                     reason=r.reason, wall_time_s=wall, violations=violations,
                     iterations=None if iterations is None else int(iterations))


def default_jobs() -> int:
    """All cores this process may use."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover - not Linux
        return os.cpu_count() or 1


_WORKER_MAPS: dict[str, np.ndarray] = {}


def _init_worker(grids: dict[str, np.ndarray]) -> None:
    _WORKER_MAPS.clear()
    _WORKER_MAPS.update(grids)


def _run_in_worker(map_name: str, row: BenchRow, settings: BenchSettings) -> RowResult:
    return _run_row_sharing_cores(_WORKER_MAPS[map_name], row, settings)


def _run_row_sharing_cores(blocked: np.ndarray, row: BenchRow, settings: BenchSettings) -> RowResult:
    """:func:`run_row` where other rows run at the same time: its swarm steps on one thread."""
    from ..swarm.fast import one_thread_per_run

    with one_thread_per_run():
        return run_row(blocked, row, settings)


def check_jobs(jobs: int | None) -> int:
    """``jobs`` validated (>= 1), or all cores when None."""
    jobs = default_jobs() if jobs is None else jobs
    if not isinstance(jobs, (int, np.integer)) or isinstance(jobs, bool) or jobs < 1:
        raise InputError(f"must be an integer >= 1, got {jobs!r}", field="--jobs")
    return int(jobs)


def connect(scheduler: str):
    """A :class:`dask.distributed.Client` of the scheduler at address ``scheduler``.

    Raises
    ------
    InputError
        When no scheduler answers there within 10 s.
    """
    try:
        from dask.distributed import Client
    except ImportError:
        raise InputError("a Dask cluster needs the 'dask' extra: pip install 'swarmpath[dask]'",
                         field="--scheduler") from None
    try:
        return Client(scheduler, timeout="10s", set_as_default=False)
    except (OSError, TimeoutError, ValueError, TypeError) as e:
        raise InputError(f"cannot connect to the Dask scheduler at {scheduler!r}: {e}", field="--scheduler") from None


def execute(maps: Sequence[BenchMap], rows: Sequence[BenchRow], settings: BenchSettings | Sequence[BenchSettings], *,
            jobs: int | None = None, scheduler=None) -> Iterator[RowResult]:
    """Run ``rows`` (each on the map named by ``row.map``) and yield their results as they finish;
    with several settings (planners), every row runs once for each.

    Parameters
    ----------
    maps : sequence of BenchMap
        The grids the rows name.
    rows : sequence of BenchRow
        The problems.
    settings : BenchSettings or sequence of BenchSettings
        How every row runs.
    jobs : int, optional
        Processes on this machine (default all cores; 1 runs in this process).
    scheduler : str or dask.distributed.Client, optional
        Run on this Dask cluster instead (an address is connected to and closed
        at the end; a client is left open). Each map is sent once to every worker.
    """
    work = [(s, r) for s in ([settings] if isinstance(settings, BenchSettings) else settings) for r in rows]
    yield from execute_work(maps, work, jobs=jobs, scheduler=scheduler)


def execute_work(maps: Sequence[BenchMap], work: Sequence[tuple[BenchSettings, BenchRow]], *,
                 jobs: int | None = None, scheduler=None) -> Iterator[RowResult]:
    """:func:`execute` of ``(settings, row)`` pairs: rows of several planners in one pool of processes."""
    grids = {m.name: m.blocked for m in maps}
    for _, r in work:
        if r.map not in grids:
            raise InputError(f"row {r.row} names map {r.map!r}, which is not given", field="map")
    if scheduler is not None:
        yield from _execute_dask(grids, work, scheduler)
        return
    jobs = check_jobs(jobs)
    if jobs == 1 or len(work) <= 1:
        for s, r in work:
            yield run_row(grids[r.map], r, s)
        return
    import multiprocessing

    used = {r.map for _, r in work}
    # forkserver: workers start clean, whatever threads (progress bars, clients) this process runs
    pool = ProcessPoolExecutor(max_workers=min(jobs, len(work)), mp_context=multiprocessing.get_context("forkserver"),
                               initializer=_init_worker, initargs=({k: v for k, v in grids.items() if k in used},))
    try:
        futures = [pool.submit(_run_in_worker, r.map, r, s) for s, r in work]
        for fut in as_completed(futures):
            yield fut.result()
    finally:
        pool.shutdown(wait=True, cancel_futures=True)


def _execute_dask(grids: dict[str, np.ndarray], work: Sequence[tuple[BenchSettings, BenchRow]],
                  scheduler) -> Iterator[RowResult]:
    from dask.distributed import as_completed as dask_completed

    client = connect(scheduler) if isinstance(scheduler, str) else scheduler
    futures = []
    try:
        used = sorted({r.map for _, r in work})
        remote = {name: client.scatter(grids[name], broadcast=True, hash=False) for name in used}
        futures = [client.submit(_run_row_sharing_cores, remote[r.map], r, s, pure=False) for s, r in work]
        for fut in dask_completed(futures, loop=client.loop):
            yield fut.result()
    finally:
        if futures:
            client.cancel(futures)
        if client is not scheduler:
            client.close()
