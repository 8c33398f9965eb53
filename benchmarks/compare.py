"""Regenerate the planner comparison of ``docs/benchmarks.md``: every planner on the same maps.

Run from the repository root::

    python benchmarks/compare.py --jobs 2

Every planner variant (``--planners``, default all registered: ``astar``, ``pso``
with the ``geodesic`` field, ``pso-ring`` with the paper's field, ``apf``,
``aco``, ``ga``, ``sa``) runs with its default options and budget on:

* every row of the shipped MovingAI map (``examples/maps/rmtst01.map.scen``);
* the generated families of :mod:`swarmpath.world.generate` at the default size
  (10 seeds each) and large (3 seeds each), as ``benchmarks/report.py`` makes them;
* 100 random 20 x 30 grids with 20% of the cells blocked, from the top-left to
  the bottom-right corner (the setting of published comparisons on one small grid).

Goal tolerance 0, one seed a row (:func:`swarmpath.bench.row_seed`). Runs of
planners whose agents move record every frame and are checked against every
motion rule (``--no-check-motion`` skips that). The section ``planners`` of the
page and the figure ``docs/figures/planners.png`` are rewritten; the raw CSV
files go to ``--results`` (a temporary folder by default), ``--resume``
continues them.
"""

from __future__ import annotations

import argparse
import math
import platform
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from page import write_section  # noqa: E402
from report import (  # noqa: E402
    DEFAULT_SCEN,
    ROOT,
    family_of,
    fmt,
    generated_arenas,
    generated_maps,
    suite_order,
)

from swarmpath import __version__  # noqa: E402
from swarmpath.bench import (  # noqa: E402
    BenchMap,
    BenchRow,
    BenchSettings,
    RowResult,
    bench_maps,
    load_scenarios,
    read_results,
    summarise,  # noqa: E402
)
from swarmpath.errors import InputError  # noqa: E402
from swarmpath.planners import get_spec, names  # noqa: E402
from swarmpath.problem import reachable_cells  # noqa: E402

#: label -> (planner, options): what the table compares, in its order
VARIANTS = {
    "astar": ("astar", {}),
    "pso": ("pso", {}),
    "pso-ring": ("pso", {"field": "ring"}),
    "apf": ("apf", {}),
    "aco": ("aco", {}),
    "ga": ("ga", {}),
    "sa": ("sa", {}),
}
#: targets of the issue: (success on the real map, success on every family, median ratio, p95 ratio, median s/row)
META_TARGETS = (0.99, 0.95, 1.05, 1.15, 1.0)
RANDOM_SHAPE, RANDOM_DENSITY, RANDOM_COUNT = (20, 30), 0.2, 100
#: A*, PSO and ACO on one 20 x 30 grid with 20% obstacles, as published (path length in steps)
PUBLISHED = {"astar": 37, "pso": 48, "aco": 64}


def random_grids(count: int = RANDOM_COUNT, seed: int = 0) -> list[BenchMap]:
    """``count`` grids of :data:`RANDOM_SHAPE` with :data:`RANDOM_DENSITY` blocked, each solvable
    from the top-left to the bottom-right cell (seeds ``seed``, ``seed + 1``, ... skipping the unsolvable)."""
    h, w = RANDOM_SHAPE
    out, k = [], seed
    while len(out) < count:
        rng = np.random.default_rng(k)
        blocked = rng.random((h, w)) < RANDOM_DENSITY
        blocked[0, 0] = blocked[h - 1, w - 1] = False
        if reachable_cells(blocked, (0, 0))[h - 1, w - 1]:
            from swarmpath.search.geodesic import geodesic_distance

            optimal = float(geodesic_distance(blocked, (w - 1, h - 1))[0, 0])
            name = f"random-{k:03d}"
            out.append(BenchMap(name, blocked, (BenchRow(name, 0, int(optimal // 4), (0, 0), (w - 1, h - 1), optimal),),
                                name))
        k += 1
    return out


@dataclass
class Cell:
    """One planner variant on one suite (the real map, a family, the random grids)."""

    variant: str
    suite: str
    results: list[RowResult]
    violations: int | None = None
    checked: int = 0


def suite_of(name: str) -> str:
    if name.startswith("random-"):
        return "random-20x30"
    return name if name.endswith(".map") else family_of(name)


def targets(c: Cell) -> str:
    s = summarise(c.results)
    if not s.reachable:
        return ""
    planner = VARIANTS[c.variant][0]
    if c.variant == "astar":
        ok = s.success_rate == 1.0 and s.ratio_p95 <= 1.0 + 1e-5 and not c.violations
        if c.suite.endswith(".map"):
            ok = ok and s.time_median <= 0.005
        return "met" if ok else "**missed**"
    if planner in ("aco", "ga", "sa"):
        real, fam, med, p95, secs = META_TARGETS
        need = real if c.suite.endswith(".map") else fam
        ok = s.success_rate >= need and s.ratio_median <= med and s.ratio_p95 <= p95 and not c.violations
        if c.suite.endswith(".map"):
            ok = ok and s.time_median <= secs
        if c.suite == "random-20x30":
            return ""
        return "met" if ok else "**missed**"
    return ""


def row(c: Cell) -> str:
    s = summarise(c.results)
    rate = f"{100 * s.success_rate:.1f}% ({s.solved}/{s.reachable})" if s.reachable else "-"
    its = [r.iterations for r in c.results if r.reachable and r.iterations is not None]
    viol = "-" if c.violations is None else f"{c.violations} ({c.checked} runs)"
    return (f"| {c.variant} | {c.suite} | {s.rows} | {rate} | {fmt(s.ratio_median, 4)} | {fmt(s.ratio_p95, 4)} | "
            f"{fmt(s.time_median, 4)} | {fmt(float(np.median(its)), 0) if its else '-'} | {viol} | {targets(c)} |")


def figure(cells: list[Cell], variants: list[str], out: Path) -> Path:
    """Box plots of the ratio per planner, and the success rate per planner and suite."""
    from matplotlib.figure import Figure

    from swarmpath.outputs import atomic_write_with

    suites = sorted({c.suite for c in cells}, key=lambda s: (not s.endswith(".map"), s == "random-20x30",
                                                             suite_order(s)))
    fig = Figure(figsize=(13, 5.2), dpi=110, layout="constrained")
    ax1, ax2 = fig.subplots(1, 2, width_ratios=(1, 1.5))
    data = [[r.ratio for c in cells if c.variant == v for r in c.results if r.success] for v in variants]
    ax1.boxplot([d if d else [math.nan] for d in data], tick_labels=variants, showfliers=True, whis=(5, 95))
    ax1.set_ylabel("path length / optimal (solved rows; whiskers 5-95%)")
    ax1.set_title("Path length against the optimum, every row")
    ax1.axhline(1.0, color="grey", lw=0.8)
    ax1.grid(alpha=0.3, axis="y")
    grid = np.full((len(variants), len(suites)), np.nan)
    for c in cells:
        s = summarise(c.results)
        if s.reachable:
            grid[variants.index(c.variant), suites.index(c.suite)] = s.success_rate
    im = ax2.imshow(grid, cmap="RdYlGn", vmin=0, vmax=1, aspect="auto")
    ax2.set_xticks(range(len(suites)), suites, rotation=60, ha="right", fontsize=8)
    ax2.set_yticks(range(len(variants)), variants)
    for i in range(len(variants)):
        for j in range(len(suites)):
            if np.isfinite(grid[i, j]):
                ax2.text(j, i, f"{100 * grid[i, j]:.0f}", ha="center", va="center", fontsize=7)
    ax2.set_title("Success rate (%) per suite")
    fig.colorbar(im, ax=ax2, shrink=0.8)
    out.parent.mkdir(parents=True, exist_ok=True)
    return atomic_write_with(out, lambda tmp: fig.savefig(tmp, format="png"))


def random_lines(cells: list[Cell], variants: list[str]) -> list[str]:
    lines = ["| planner | solved | mean path length | mean ratio to optimal | published (one grid, its own setting) |",
             "|---|---|---|---|---|"]
    for v in variants:
        rs = [r for c in cells if c.variant == v and c.suite == "random-20x30" for r in c.results]
        if not rs:
            continue
        ok = [r for r in rs if r.success]
        length = np.mean([r.path_length for r in ok]) if ok else math.nan
        ratio = np.mean([r.ratio for r in ok]) if ok else math.nan
        pub = PUBLISHED.get(VARIANTS[v][0] if v != "pso-ring" else "", "")
        lines.append(f"| {v} | {len(ok)}/{len(rs)} | {fmt(length, 2)} | {fmt(ratio, 4)} | {pub} |")
    return lines


def render(cells: list[Cell], variants: list[str], args, elapsed: float, figure_path: Path) -> str:
    optimal = [r.optimal for c in cells if c.suite == "random-20x30" for r in c.results]
    out = [
        "## Planners compared on the same maps",
        "",
        f"`python benchmarks/compare.py --jobs {args.jobs}` (this run: swarmpath {__version__}, Python "
        f"{platform.python_version()}, {args.jobs} processes, {elapsed / 60:.1f} minutes in all).",
        "",
        f"![ratio distribution per planner, success rate per suite]({figure_path.relative_to(args.out.parent)})",
        "",
        "Ratio: path length over the optimal length, over the rows the planner solved (goal tolerance 0). "
        "Time: median wall time of a row (problem set-up, planning, path), one process a row. Iterations: the "
        "planner's own (generations, colony iterations, temperature steps), median. Violations: motion rules "
        "broken between consecutive frames of planners whose agents move (path planners' paths are checked "
        "for validity by the planners' checker). Targets: `astar` 100% success, ratio 1.000 and at "
        "most 5 ms a row on the real map; `aco`, `ga`, `sa` at least 99% success on the real map and 95% on "
        "every family, median ratio at most 1.05, 95th percentile at most 1.15, median time at most 1 s a row "
        "of the real map. `apf` and `pso-ring` (the paper's field) are reported as they are.",
        "",
        "| planner | suite | rows | success | median ratio | p95 ratio | median time (s) | iterations | "
        "motion-rule violations | targets |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for v in variants:
        for c in sorted((c for c in cells if c.variant == v),
                        key=lambda c: (not c.suite.endswith(".map"), c.suite == "random-20x30", suite_order(c.suite))):
            out.append(row(c))
    out += [
        "",
        f"### {RANDOM_COUNT} random {RANDOM_SHAPE[0]} x {RANDOM_SHAPE[1]} grids, {int(100 * RANDOM_DENSITY)}% blocked",
        "",
        f"From the top-left to the bottom-right cell; optimal lengths {fmt(min(optimal), 1)}-{fmt(max(optimal), 1)} "
        f"(mean {fmt(float(np.mean(optimal)), 2)}; octile lengths, 8 moves, no corner cutting). A published "
        "comparison on one 20 x 30 grid with 20% obstacles reports paths of A* 37, PSO 48 and ACO 64 steps, "
        "under its own move rules: the ratios, not the lengths, are what compare.",
        "",
        *random_lines(cells, variants),
        "",
        "### What is run",
        "",
        *[f"- `{v}`: planner `{VARIANTS[v][0]}` ({get_spec(VARIANTS[v][0]).description})"
          + (f" with {', '.join(f'`{k}={x}`' for k, x in VARIANTS[v][1].items())}" if VARIANTS[v][1] else "")
          + ", default options and budget; knows: " + get_spec(VARIANTS[v][0]).knowledge + "." for v in variants],
        f"- The real map: every row of `{DEFAULT_SCEN}`; generated families: {args.instances} arenas each at the "
        f"default size and {args.large} large (`benchmarks/report.py` `LARGE`), seeds 0..; random grids: seeds "
        f"0.. skipping the unsolvable.",
        "- `knows: grid` planners get the problem without its exact goal distance: they see the occupancy grid "
        "and the straight-line or octile distance to the goal only, so the table does not measure Dijkstra.",
        "",
    ]
    return "\n".join(out)


def run_variant(variant: str, maps: list[BenchMap], csv: Path, args, bar, task) -> list[Cell]:
    planner, options = VARIANTS[variant]
    spec = get_spec(planner)
    check = args.check_motion and spec.moves_agents
    violations: dict[str, int] = {}
    checked: dict[str, int] = {}

    def on_result(r: RowResult) -> None:
        if r.violations is not None:
            g = suite_of(r.map)
            violations[g] = violations.get(g, 0) + r.violations
            checked[g] = checked.get(g, 0) + 1

    start = bar.tasks[task].completed
    settings = BenchSettings(seed=args.seed, planner=planner, options=options, check_motion=check)
    bench_maps(maps, csv, settings, jobs=args.jobs, resume=args.resume,
               progress=lambda done, total: bar.update(task, completed=start + done), on_result=on_result)
    keys = {r.key for m in maps for r in m.rows}
    cells: dict[str, Cell] = {}
    for r in read_results(csv):
        if r.key in keys:
            g = suite_of(r.map)
            cells.setdefault(g, Cell(variant, g, [])).results.append(r)
    for g, c in cells.items():
        c.checked = checked.get(g, 0)
        c.violations = violations.get(g) if check else None
    return list(cells.values())


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--planners", help=f"comma-separated variants (default every registered one of {', '.join(VARIANTS)})")
    p.add_argument("--instances", type=int, default=10, help="generated arenas per family (default 10)")
    p.add_argument("--large", type=int, default=3, help="large generated arenas per family (default 3)")
    p.add_argument("--random", type=int, default=RANDOM_COUNT, help=f"random grids (default {RANDOM_COUNT})")
    p.add_argument("--sample", type=int, help="rows of the real map (default all)")
    p.add_argument("--seed", type=int, default=0, help="bench seed and generator base seed (default 0)")
    p.add_argument("--jobs", type=int, default=2, help="parallel processes (default 2)")
    p.add_argument("--no-check-motion", dest="check_motion", action="store_false",
                   help="do not record frames and check the motion rules of moving agents")
    p.add_argument("--results", type=Path, help="folder for the raw CSV files (default: a temporary folder)")
    p.add_argument("--resume", action="store_true", help="continue the CSV files in --results")
    p.add_argument("--out", type=Path, default=ROOT / "docs" / "benchmarks.md", help="the page to write into")
    args = p.parse_args(argv)
    from rich.console import Console
    from rich.progress import (
        BarColumn,
        MofNCompleteColumn,
        Progress,
        TextColumn,
        TimeElapsedColumn,
    )

    err = Console(stderr=True)
    try:
        registered = set(names())
        wanted = [v.strip() for v in args.planners.split(",")] if args.planners else \
            [v for v in VARIANTS if VARIANTS[v][0] in registered]
        for v in wanted:
            if v not in VARIANTS or VARIANTS[v][0] not in registered:
                raise InputError(f"unknown planner variant {v!r}; allowed: "
                                 f"{', '.join(k for k in VARIANTS if VARIANTS[k][0] in registered)}", field="--planners")
        if args.resume and args.results is None:
            raise InputError("needs --results DIR, the folder of the CSV files to continue", field="--resume")
        real = load_scenarios([ROOT / DEFAULT_SCEN], args.sample)
        maps = real + generated_maps(generated_arenas(args.instances, args.large, args.seed)) + random_grids(args.random)
        total = len(wanted) * sum(len(m.rows) for m in maps)
        t0 = time.perf_counter()
        cells: list[Cell] = []
        with tempfile.TemporaryDirectory(prefix="swarmpath-compare-") as tmp:
            folder = args.results or Path(tmp)
            folder.mkdir(parents=True, exist_ok=True)
            with Progress(TextColumn("[bold]{task.description}"), BarColumn(), MofNCompleteColumn(),
                          TimeElapsedColumn(), console=err, transient=True) as bar:
                task = bar.add_task("rows", total=total)
                for v in wanted:
                    bar.update(task, description=v)
                    cells += run_variant(v, maps, folder / f"{v}.csv", args, bar, task)
        elapsed = time.perf_counter() - t0
        fig_path = args.out.parent / "figures" / "planners.png"
        figure(cells, wanted, fig_path)
        write_section(args.out, "planners", render(cells, wanted, args, elapsed, fig_path))
    except InputError as e:
        err.print(f"error: {e.describe()}", highlight=False, soft_wrap=True)
        return 2
    for c in cells:
        s = summarise(c.results)
        print(f"{c.variant} {c.suite}: {s.line().split(': ', 1)[1]}")
    print(f"wrote {args.out} and {fig_path} in {elapsed / 60:.1f} min")
    return 0


if __name__ == "__main__":
    sys.exit(main())
