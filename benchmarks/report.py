"""Regenerate the section ``fields`` of ``docs/benchmarks.md``: the paper's swarm with both fields against optimal paths.

Run from anywhere (paths default to this repository)::

    python benchmarks/report.py --jobs 2

It benches every row of the MovingAI scenario file(s) (default
``examples/maps/rmtst01.map.scen``, relative to the repository) and a suite of
generated hard arenas (:mod:`swarmpath.generate`, optimal lengths from
:func:`swarmpath.search.geodesic.geodesic_distance`), for the fields ``ring`` and
``geodesic``, with goal tolerance 0. Every run records all frames and is
checked against every motion rule with :func:`swarmpath.swarm.motion.check_transition`
(``--no-check-motion`` skips that). The raw CSV files go to ``--results`` (a
temporary folder by default); ``--resume`` continues them.
"""

from __future__ import annotations

import argparse
import math
import platform
import sys
import tempfile
import time
from dataclasses import dataclass, replace
from pathlib import Path

from swarmpath import __version__
from swarmpath.bench import (
    BenchMap,
    BenchRow,
    BenchSettings,
    RowResult,
    bench_maps,
    load_scenarios,
    read_results,
    row_seed,
    summarise,
)
from swarmpath.errors import InputError
from swarmpath.world.generate import GENERATORS, GeneratedArena, suite

sys.path.insert(0, str(Path(__file__).resolve().parent))
from page import write_section  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
DEFAULT_SCEN = "examples/maps/rmtst01.map.scen"
FIELDS = ("ring", "geodesic")
#: Targets of the geodesic field on every map and family (issue 3).
TARGET_SUCCESS, TARGET_MEDIAN, TARGET_P95 = 1.0, 1.0005, 1.01
#: Rows of the real map grouped by bucket for the second table.
BUCKET_GROUPS = ((0, 9), (10, 19), (20, 29), (30, 39), (40, 49))


@dataclass
class Cell:
    """Measured figures of one suite (map or family) under one field."""

    suite: str
    kind: str  # "map" or "family"
    field: str
    results: list[RowResult]
    violations: int | None = None
    checked: int = 0


#: What each family is, for the page.
NOTES = {
    "cavity": "U-shaped cavity around the start, opening away from the goal",
    "wall_gap": "wall across the arena, one gap of 2-3 cells 1-2 cells from one end",
    "rings": "concentric rings (spacing 5) around the goal, openings on alternating sides",
    "comb": "comb of dead-end pockets open towards the start, the way round at the far end",
    "rooms": "rooms of 9 x 9 cells (15 x 15 when large), doors 2 wide on a random spanning tree plus 15% extra",
    "maze": "perfect maze, corridors 2 wide",
}
#: Generator keyword arguments of the large tier.
LARGE = {"cavity": {"size": 256}, "wall_gap": {"size": 256}, "rings": {"size": 201},
         "comb": {"width": 240, "height": 160}, "rooms": {"rooms_x": 12, "rooms_y": 10, "room": 15},
         "maze": {"cells": 40}}


def generated_arenas(instances: int, large: int, seed: int) -> list[GeneratedArena]:
    """``instances`` arenas of every family at the default size, named ``family-NN``, and ``large`` at
    the sizes of :data:`LARGE`, named ``family-large-NN``."""
    arenas = suite(instances, seed)
    if large:
        arenas += [replace(a, name=f"{a.family}-large-{a.name.rsplit('-', 1)[1]}")
                   for a in suite(large, seed, sizes=LARGE)]
    return arenas


def generated_maps(arenas: list[GeneratedArena]) -> list[BenchMap]:
    """The generated arenas as bench maps: one row (row 0) per arena, bucket = optimal // 4."""
    maps = []
    for a in arenas:
        row = BenchRow(a.name, 0, int(a.optimal // 4), a.start, a.goal, a.optimal)
        maps.append(BenchMap(a.name, a.blocked, (row,), a.name))
    return maps


def family_of(name: str) -> str:
    return name.rsplit("-", 1)[0]


def suite_order(name: str) -> tuple:
    base = name.split("-")[0]
    return (list(GENERATORS).index(base) if base in GENERATORS else -1, name)


def fmt(v: float, digits: int = 3) -> str:
    return "-" if not math.isfinite(v) else f"{v:.{digits}f}"


def table_row(c: Cell) -> str:
    s = summarise(c.results)
    viol = "not checked" if c.violations is None else f"{c.violations} ({c.checked} runs)"
    rate = f"{100 * s.success_rate:.1f}% ({s.solved}/{s.reachable})" if s.reachable else "-"
    target = ""
    if c.field == "geodesic":
        ok = (s.reachable and s.success_rate >= TARGET_SUCCESS and s.ratio_median <= TARGET_MEDIAN
              and s.ratio_p95 <= TARGET_P95 and not c.violations)
        runs = sum(r.reachable for r in c.results)
        target = ("**missed**" if not ok else "met" if c.checked >= runs
                  else "met (motion not checked)" if not c.checked else "met (motion partly checked)")
    rows = f"{s.rows}" + (f" ({s.unreachable} unreachable)" if s.unreachable else "")
    ratios = [r.ratio for r in c.results if r.success]
    worst = max(ratios) if ratios else math.nan
    return (f"| {c.suite} | {c.field} | {rows} | {rate} | {fmt(s.ratio_median, 4)} | {fmt(s.ratio_p95, 4)} | "
            f"{fmt(worst, 4)} | "
            f"{fmt(s.steps_median, 0)} | {fmt(s.time_median)} | {viol} | {target} |")


def bucket_table(cells: list[Cell]) -> list[str]:
    lines = ["| map | buckets | optimal length | field | rows | success | median ratio | p95 ratio | median steps |",
             "|---|---|---|---|---|---|---|---|---|"]
    for c in cells:
        for lo, hi in BUCKET_GROUPS:
            rs = [r for r in c.results if lo <= r.bucket <= hi]
            if not rs:
                continue
            s = summarise(rs)
            opt = [r.optimal for r in rs if r.reachable]
            span = f"{min(opt):.0f}-{max(opt):.0f}" if opt else "-"
            rate = f"{100 * s.success_rate:.1f}%" if s.reachable else "-"
            lines.append(f"| {c.suite} | {lo}-{hi} | {span} | {c.field} | {s.rows} | {rate} | "
                         f"{fmt(s.ratio_median, 4)} | {fmt(s.ratio_p95, 4)} | {fmt(s.steps_median, 0)} |")
    return lines


def family_lines(arenas: list[GeneratedArena]) -> list[str]:
    groups: dict[str, list[GeneratedArena]] = {}
    for a in arenas:
        groups.setdefault(family_of(a.name), []).append(a)
    lines = []
    for g in sorted(groups, key=suite_order):
        arr = groups[g]
        shapes = sorted({f"{a.shape[1]} x {a.shape[0]}" for a in arr})
        opt = [a.optimal for a in arr]
        seeds = sorted(a.seed for a in arr)
        lines.append(f"  - `{g}` ({len(arr)}): {NOTES.get(arr[0].family, '')}; {', '.join(shapes)} cells; "
                     f"optimal length {min(opt):.0f}-{max(opt):.0f}; seeds {seeds[0]}..{seeds[-1]}.")
    return lines


def render(cells: list[Cell], args, elapsed: float, scen_names: list[str], arenas: list[GeneratedArena]) -> str:
    cmd = "python benchmarks/report.py --jobs 2"
    header = ("| map / family | field | rows | success | median ratio | p95 ratio | max ratio | median steps "
              "| median time (s) "
              "| motion-rule violations | geodesic targets |")
    out = [
        "## Fields: the paper's swarm against optimal paths",
        "",
        "Regenerate this section from the repository root with",
        "",
        "```sh",
        cmd,
        "```",
        "",
        f"(`--scen FILE` points at other MovingAI scenario files, default `{DEFAULT_SCEN}` relative to the "
        "repository; `--results DIR` keeps the raw CSV files, `--resume` continues them; "
        "`python benchmarks/report.py --help` lists the rest).",
        "",
        f"This run: swarmpath {__version__}, Python {platform.python_version()}, {args.jobs} processes, "
        f"{elapsed / 60:.1f} minutes in all; {args.robots} robots, bench seed {args.seed}, goal tolerance 0 "
        "(the exact goal cell), default step limit (at least 1000 steps, 4 (W + H) and 3 x the optimal "
        "length + 100).",
        "",
        "### Results",
        "",
        "Ratio is the retraced path length over the optimal length, over the rows that reached the goal. "
        "Steps and times are medians over all reachable rows (failed runs run to the step limit). "
        "Violations count every motion rule broken (robot in an obstacle or off the grid, jump, corner cut, "
        "two robots in a cell, swap, crossing) between consecutive frames of every checked run. "
        f"Geodesic targets: 100% success, median ratio 1.000, 95th percentile at most {TARGET_P95}, "
        "no violations.",
        "",
        header,
        "|" + "---|" * 11,
    ]
    out += [table_row(c) for c in cells]
    above = [(c, r) for c in cells if c.field == "geodesic" for r in c.results if r.success and r.ratio > 1 + 1e-4]
    if above:
        out += ["", "Geodesic rows more than 1e-4 above the optimal length (replay each with the command given):", ""]
        for c, r in above:
            out.append(f"- {r.map} row {r.row}: ratio {r.ratio:.4f} (path {r.path_length:.4f}, optimal "
                       f"{r.optimal:g}); `swarmpath run {args.map_dir(r.map) if c.kind == 'map' else r.map + '.toml'} "
                       f"--start {r.start_x},{r.start_y} --goal {r.goal_x},{r.goal_y} --goal-tolerance 0 "
                       f"--seed {row_seed(args.seed, r.map, r.row)} --robots {args.robots}`")
    maps = [c for c in cells if c.kind == "map"]
    if maps:
        out += ["", "#### The real map by path length", ""]
        out += bucket_table(maps)
    unreachable = sorted({(r.map, r.row) for c in maps for r in c.results if not r.reachable})
    out += [
        "",
        "### What is run",
        "",
        f"- Every row of {', '.join(f'`{n}`' for n in scen_names)} (MovingAI benchmark, see "
        "`examples/maps/README.md`): start and goal cells, optimal length from the `.scen` file.",
    ]
    if unreachable:
        out.append(
            "- Rows whose goal cannot be reached from the start (the `.scen` file gives them optimal length 0, "
            "and `geodesic_distance` agrees) are reported as `unreachable` and left out of the success rate "
            "and ratios: " + ", ".join(f"{m} row {r}" for m, r in unreachable) + ".")
    out += [
        f"- The generated suite: {args.instances} arenas of each family at the default size "
        f"(`swarmpath.world.generate.suite({args.instances}, seed={args.seed})`) and {args.large} large ones "
        f"(`suite({args.large}, seed={args.seed}, sizes=LARGE)`, `LARGE` in `benchmarks/report.py`), "
        "optimal lengths from `swarmpath.search.geodesic.geodesic_distance`:",
        *family_lines(arenas),
        f"- Each row runs the planner `pso` ({args.robots} robots; default PSO parameters w 0.5, C1 1.5, C2 2.0, "
        "v_max 2) with a seed of its own, `swarmpath.bench.row_seed(seed, map, row)` (NumPy `SeedSequence`), "
        "so every row can be replayed alone: "
        "`swarmpath run MAP --start X,Y --goal X,Y --goal-tolerance 0 --seed <row_seed>` (for a generated arena, save `arena.to_arena()` with `swarmpath.save_arena` as `NAME.toml` first).",
        "",
        "### Reading it",
        "",
    ]
    ring = {k: summarise([r for c in cells if c.field == "ring" and c.kind == k for r in c.results])
            for k in ("map", "family")}
    if ring["map"].rows or ring["family"].rows:
        out.append(
            f"- `ring` is the paper's field: concentric circles around the goal that ignore obstacles. It reached "
            f"the goal on {ring['map'].solved} of {ring['map'].reachable} reachable rows of the real map and on "
            f"{ring['family'].solved} of {ring['family'].reachable} generated arenas. Its leader climbs straight "
            "towards the goal and stalls against the first wall, cavity or pocket across that line (the "
            "limitation the paper's section 7 names); it succeeds when the way is (nearly) straight. The "
            "generated arenas are built so that it is not.")
    out += [
        "- `geodesic` gives each cell the power `P0 / (1 + g)^2` of its shortest path length `g` to the goal "
        "around obstacles: no local minima, so the leader always reaches the goal, and the retraced path keeps "
        "the length of its climb. Ratios above 1 by less than 1e-5 on the real map come from the optimal "
        "lengths printed with 6 significant digits in the `.scen` file.",
    ]
    if above:
        out.append(
            "- The leader takes the neighbour of highest power, that is the one nearest the goal, which is not "
            "always a neighbour on a shortest path: beside a corner a diagonal neighbour can be nearer the goal "
            "than the straight one by less than the extra sqrt 2 - 1 its move costs. The rows listed under the "
            "table took such a step. Choosing, among the neighbours of higher power, the one of least "
            "move cost + distance to the goal makes every climb a shortest path.")
    out.append("")
    return "\n".join(out)


def run_suite(name_maps: list[BenchMap], kind: str, field: str, csv: Path, args, bar, task) -> list[Cell]:
    """Bench ``name_maps`` under ``field`` into ``csv``; one :class:`Cell` per map (kind "map") or family."""
    violations: dict[str, int] = {}
    checked: dict[str, int] = {}
    group = (lambda m: m) if kind == "map" else family_of

    def on_result(r: RowResult) -> None:
        if r.violations is not None:
            g = group(r.map)
            violations[g] = violations.get(g, 0) + r.violations
            checked[g] = checked.get(g, 0) + 1

    start = bar.tasks[task].completed

    def progress(done: int, total: int) -> None:
        bar.update(task, completed=start + done)

    settings = BenchSettings(seed=args.seed, planner="pso", field=field, robots=args.robots,
                             check_motion=args.check_motion)
    bench_maps(name_maps, csv, settings, jobs=args.jobs, resume=args.resume, progress=progress, on_result=on_result)
    results = read_results(csv)
    keys = {r.key for m in name_maps for r in m.rows}
    results = [r for r in results if r.key in keys]
    cells: dict[str, Cell] = {}
    for r in results:
        g = group(r.map)
        cells.setdefault(g, Cell(g, kind, field, []))
        cells[g].results.append(r)
    for g, c in cells.items():
        c.checked = checked.get(g, 0)
        c.violations = violations.get(g)  # rows resumed from the file were not checked in this run
    return [cells[g] for g in sorted(cells, key=suite_order)]


def _relative(path: Path) -> str:
    """``path`` relative to the repository when it can be (``examples/maps/...``), else absolute."""
    import os

    full = os.path.abspath(path)  # keeps symbolic links, as the user named the path
    rel = os.path.relpath(full, ROOT)
    return rel if not rel.startswith("../../") else full


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--scen", action="append", type=Path,
                   help=f"MovingAI .scen file (repeatable; default {DEFAULT_SCEN}, relative to the repository)")
    p.add_argument("--instances", type=int, default=10, help="generated arenas per family (default 10)")
    p.add_argument("--large", type=int, default=3, help="large generated arenas per family (default 3)")
    p.add_argument("--seed", type=int, default=0, help="bench seed and generator base seed (default 0)")
    p.add_argument("--robots", type=int, default=30, help="robots per run (default 30)")
    p.add_argument("--jobs", type=int, default=2, help="parallel processes (default 2)")
    p.add_argument("--fields", default=",".join(FIELDS), help="comma-separated fields (default ring,geodesic)")
    p.add_argument("--no-check-motion", dest="check_motion", action="store_false",
                   help="do not record frames and check the motion rules (faster)")
    p.add_argument("--results", type=Path, help="folder for the raw CSV files (default: a temporary folder)")
    p.add_argument("--resume", action="store_true", help="continue the CSV files in --results")
    p.add_argument("--out", type=Path, default=ROOT / "docs" / "benchmarks.md", help="the page to write")
    args = p.parse_args(argv)
    scens = args.scen or [Path(DEFAULT_SCEN)]
    scens = [s if s.is_absolute() else (ROOT / s) for s in scens]
    fields = [f.strip() for f in args.fields.split(",") if f.strip()]
    from rich.console import Console
    from rich.progress import (
        BarColumn,
        MofNCompleteColumn,
        Progress,
        TextColumn,
        TimeElapsedColumn,
        TimeRemainingColumn,
    )

    err = Console(stderr=True)
    try:
        if args.instances < 1:
            raise InputError(f"must be an integer >= 1, got {args.instances}", field="--instances")
        if args.resume and args.results is None:
            raise InputError("needs --results DIR, the folder of the CSV files to continue", field="--resume")
        real = load_scenarios(scens)
        sources = {m.name: m.source for m in real}
        args.map_dir = lambda name: _relative(Path(sources[name]))
        if args.large < 0:
            raise InputError(f"must be an integer >= 0, got {args.large}", field="--large")
        arenas = generated_arenas(args.instances, args.large, args.seed)
        gen = generated_maps(arenas)
        total = len(fields) * (sum(len(m.rows) for m in real) + len(gen))
        t0 = time.perf_counter()
        with tempfile.TemporaryDirectory(prefix="swarmpath-bench-") as tmp:
            folder = args.results or Path(tmp)
            folder.mkdir(parents=True, exist_ok=True)
            cells: list[Cell] = []
            with Progress(TextColumn("[bold]{task.description}"), BarColumn(), MofNCompleteColumn(),
                          TimeElapsedColumn(), TimeRemainingColumn(), console=err, transient=True) as bar:
                task = bar.add_task("rows", total=total)
                for field in fields:
                    bar.update(task, description=f"{field}: maps")
                    cells += run_suite(real, "map", field, folder / f"maps-{field}.csv", args, bar, task)
                    bar.update(task, description=f"{field}: generated")
                    cells += run_suite(gen, "family", field, folder / f"generated-{field}.csv", args, bar, task)
        elapsed = time.perf_counter() - t0
        order = {f: i for i, f in enumerate(fields)}
        cells.sort(key=lambda c: (c.kind != "map", suite_order(c.suite), order[c.field]))
        text = render(cells, args, elapsed, sorted({m.name for m in real}), arenas)
        write_section(args.out, "fields", text)
    except InputError as e:
        err.print(f"error: {e.describe()}", highlight=False, soft_wrap=True)
        return 2
    for c in cells:
        s = summarise(c.results)
        viol = "" if c.violations is None else f", {c.violations} violations in {c.checked} checked runs"
        print(f"{c.suite} {c.field}: {s.line().split(': ', 1)[1]}{viol}")
    print(f"wrote {args.out} in {elapsed / 60:.1f} min")
    return 0


if __name__ == "__main__":
    sys.exit(main())
