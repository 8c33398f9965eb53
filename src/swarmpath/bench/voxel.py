"""Benchmarks in voxel worlds: ``swarmpath bench`` on ``.3dscen`` files, and on generated volumes.

Every problem runs with goal tolerance 0 and its own seed (:func:`~swarmpath.bench.execute.row_seed`
of the bench seed, the map name and the row), in parallel processes (``jobs``). The
result is a CSV file of :data:`COLUMNS3`, written atomically once every row has run
(a 3D bench is minutes, not hours: there is no resume). The motion rules are counted
on every recorded step (:func:`~swarmpath.swarm.voxel.count_violations3`).
"""

from __future__ import annotations

import csv
import io
import math
import os
import time
from collections.abc import Callable, Mapping, Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import astuple, dataclass, fields
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import InputError
from ..outputs import atomic_write_text
from .execute import row_seed
from .results import UNREACHABLE, BenchSummary, summarise


@dataclass(frozen=True)
class VoxelRow:
    """One problem: a named volume ``(Z, Y, X)``, start and goal voxels, the optimal length."""

    map: str
    row: int
    blocked: np.ndarray
    start: tuple[int, int, int]
    goal: tuple[int, int, int]
    optimal: float
    family: str = ""


@dataclass(frozen=True)
class VoxelRowResult:
    """One finished row (the CSV columns)."""

    map: str
    family: str
    row: int
    planner: str
    field: str
    start_x: int
    start_y: int
    start_z: int
    goal_x: int
    goal_y: int
    goal_z: int
    optimal: float
    success: bool
    path_length: float
    ratio: float
    steps: int
    reason: str
    wall_time_s: float
    violations: int

    @property
    def reachable(self) -> bool:
        return self.reason != UNREACHABLE


#: The columns of a 3D bench CSV.
COLUMNS3 = tuple(f.name for f in fields(VoxelRowResult))


def run_voxel_row(row: VoxelRow, options: Mapping[str, Any], seed: int, steps: int | None = None,
                  planner: str = "pso") -> VoxelRowResult:
    """Run a 3D planner (:func:`~swarmpath.planners.voxels.voxel_planners`) on one row (goal
    tolerance 0) and measure it."""
    from ..planners import get_spec
    from ..planners.voxels import plan_in_voxels
    from ..swarm.voxel import count_violations3
    from ..voxel_problem import problem_from_voxels

    opts = get_spec(planner).parse(dict(options))
    field = getattr(opts, "field", "")
    s, g = row.start, row.goal
    t0 = time.perf_counter()
    problem = problem_from_voxels(row.blocked, s, g, goal_tolerance=0.0, step_limit=steps, check_reachable=False)
    if planner == "pso" and not problem.reachable:  # astar finds out by itself, without the goal distance
        return VoxelRowResult(row.map, row.family, row.row, planner, field, *s, *g, row.optimal, False, math.nan,
                              math.nan, 0, UNREACHABLE, time.perf_counter() - t0, 0)
    res = plan_in_voxels(planner, problem, opts, np.random.default_rng(row_seed(seed, row.map, row.row)))
    wall = time.perf_counter() - t0
    if res.reason == UNREACHABLE:
        return VoxelRowResult(row.map, row.family, row.row, planner, field, *s, *g, row.optimal, False, math.nan,
                              math.nan, 0, UNREACHABLE, wall, 0)
    frames = res.sim.frames if res.sim is not None else None
    bad = count_violations3(problem.grid.blocked, frames) if frames is not None else 0
    ratio = res.path_length / row.optimal if res.success and row.optimal > 0 else math.nan
    return VoxelRowResult(row.map, row.family, row.row, planner, field, *s, *g, row.optimal, res.success,
                          res.path_length, ratio, res.steps, res.reason, wall, bad)


def _run(args):
    return run_voxel_row(*args)


def run_voxel_rows(rows: Sequence[VoxelRow], options: Mapping[str, Any], *, seed: int = 0,
                   steps: int | None = None, jobs: int | None = None,
                   progress: Callable[[int, int], None] | None = None,
                   planner: str = "pso") -> list[VoxelRowResult]:
    """Every row of ``rows`` with ``planner``, in ``jobs`` processes (1: in this one), in the order given."""
    jobs = jobs or max(1, min(len(os.sched_getaffinity(0)), 8))
    work = [(r, dict(options), seed, steps, planner) for r in rows]
    out: list[VoxelRowResult] = []
    if jobs == 1 or len(work) < 2:
        for k, w in enumerate(work):
            out.append(_run(w))
            if progress:
                progress(k + 1, len(work))
        return out
    with ProcessPoolExecutor(max_workers=jobs) as pool:
        for k, r in enumerate(pool.map(_run, work)):
            out.append(r)
            if progress:
                progress(k + 1, len(work))
    return out


def write_rows3(path: str | os.PathLike, results: Sequence[VoxelRowResult]) -> Path:
    """The CSV of ``results`` (NaN as an empty field), written atomically."""
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(COLUMNS3)
    for r in results:
        w.writerow(["" if isinstance(v, float) and math.isnan(v) else
                    (f"{v:.6f}" if isinstance(v, float) else v) for v in astuple(r)])
    return atomic_write_text(path, buf.getvalue())


def scen3d_rows(scen_paths: Sequence[str | os.PathLike], sample: int | None = None) -> list[VoxelRow]:
    """The rows of ``.3dscen`` files, each map read once from beside its scenario file."""
    from ..world.maps.voxel import read_3dscen, read_voxels, scen3d_map_path

    rows: list[VoxelRow] = []
    for sp in scen_paths:
        name, probs = read_3dscen(sp)
        blocked = read_voxels(scen3d_map_path(sp, name))
        zs, ys, xs = blocked.shape
        if sample is not None:
            idx = np.unique(np.linspace(0, len(probs) - 1, min(sample, len(probs))).round().astype(int))
            probs = [probs[i] for i in idx] if probs else []
        for p in probs:
            for what, c in (("start", p.start), ("goal", p.goal)):
                if not (c[0] < xs and c[1] < ys and c[2] < zs):
                    raise InputError(f"problem {p.row}: {what} {c} lies outside the {xs} x {ys} x {zs} map",
                                     source=str(sp))
            rows.append(VoxelRow(Path(name).name, p.row, blocked, p.start, p.goal, p.optimal))
    return rows


def bench_voxels(scen_paths: Sequence[str | os.PathLike], out: str | os.PathLike, *, options: Mapping[str, Any]
                 | None = None, seed: int = 0, steps: int | None = None, sample: int | None = None,
                 jobs: int | None = None, progress: Callable[[int, int], None] | None = None,
                 plans: Sequence[tuple[str, Mapping[str, Any]]] | None = None) -> BenchSummary:
    """``swarmpath bench`` on ``.3dscen`` files: run every (or ``sample``) row, write the CSV ``out``.

    ``plans`` are ``(planner, options)`` pairs, run one after the other over the rows
    (default: ``pso`` with ``options``)."""
    if Path(out).exists():
        raise InputError("the output exists; a 3D bench writes a new file", source=str(out))
    rows = scen3d_rows(scen_paths, sample)
    results = []
    for name, opts in plans or [("pso", options or {})]:
        results += run_voxel_rows(rows, opts, seed=seed, steps=steps, jobs=jobs, progress=progress, planner=name)
    write_rows3(out, results)
    return summarise(results, ran=len(results))  # type: ignore[arg-type]
