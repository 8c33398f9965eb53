"""Regenerate the "Local planning" section of ``docs/benchmarks.md``: the sensing swarm beside D* Lite.

Run from the repository root::

    python benchmarks/local.py --jobs 2                 # the section and docs/figures/local.png
    python benchmarks/local.py --rows 100 --jobs 2      # 100 rows of the shipped map (spread over its buckets)

Every row of the shipped MovingAI map (``../shared/maps/rmtst01.map.scen``,
``--rows K``: ``K`` rows spread over its buckets, :func:`swarmpath.bench.sample_rows`)
and ``--instances`` arenas of every generated family
(:func:`swarmpath.world.generate.suite`, the default size) is planned, for every
sensor radius ``R`` of ``--radii`` (model ``--model``, default ``los``), by
``dstar-lite`` (one robot) and by ``pso`` with ``--robots`` robots and each
follower rule of ``--followers`` (``paper``: Eq. 5.4; ``frontier``: see
:mod:`swarmpath.swarm.local`; one robot has no followers, so it is run once).
Goal tolerance 0, the problem's default step limit (the same for both planners),
seed ``i`` for row ``i``. Figures per set of rows, ``R``, planner and robots:

* success over the reachable rows;
* steps to the first arrival over the optimal length (medians over the solved rows);
* distance travelled by the robot that arrived first over the optimal length;
* the retraced path's length over the optimal length;
* the repair time per step (a run's repair seconds over its steps; median over runs, ms);
* ``vs D* Lite``: the median over rows of the swarm's first-arrival steps over
  ``dstar-lite``'s on the same row (below 1: the swarm arrives earlier).

``--walkers K`` adds ``K`` random walkers of one cell to every problem (placed
away from the start formation and the goal, seed ``i``). ``--check`` replays every run through a validating
:class:`swarmpath.sensing.LocalWorld` (every motion rule against the true map,
moves only onto cells sensed at that step) and counts violations; it keeps every
frame, so it is slower. Raw rows go to ``--results`` (CSV, a temporary folder
by default).
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import platform
import sys
import tempfile
import time
from dataclasses import dataclass
from multiprocessing import get_context
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from page import write_section  # noqa: E402
from report import DEFAULT_SCEN, ROOT, family_of, fmt, suite_order  # noqa: E402

from swarmpath import __version__  # noqa: E402
from swarmpath.bench import sample_rows  # noqa: E402
from swarmpath.errors import UnreachableGoalError  # noqa: E402
from swarmpath.planners import PlanHooks  # noqa: E402
from swarmpath.planners.solve import solve  # noqa: E402
from swarmpath.problem import problem_from_blocked  # noqa: E402
from swarmpath.sensing import LocalWorld, SensorModel  # noqa: E402
from swarmpath.swarm.simulate import Recording  # noqa: E402
from swarmpath.swarm.state import formation  # noqa: E402
from swarmpath.world.generate import suite  # noqa: E402
from swarmpath.world.maps import read_scen, scen_map_path  # noqa: E402
from swarmpath.world.movers import random_walkers  # noqa: E402
from swarmpath.world.sources import load_source  # noqa: E402

GENERATED = "generated families"
FIELDS = ("set", "label", "row", "radius", "planner", "followers", "robots", "optimal", "solved", "reason", "steps",
          "first_arrival", "walked_first", "walked_total", "path_length", "repair_s", "known_fraction", "violations")


@dataclass(frozen=True)
class Row:
    set: str  # the map's name or GENERATED
    label: str  # "rmtst01.map row 12", "maze-03"
    index: int
    blocked: np.ndarray
    start: tuple
    goal: tuple
    optimal: float


def scen_rows(path: Path, k: int | None) -> list[Row]:
    scen = sample_rows(read_scen(path), k)
    grids, out = {}, []
    for i, s in enumerate(scen):
        mp = scen_map_path(path, s)
        if mp not in grids:
            grids[mp] = load_source(mp).blocked
        out.append(Row(mp.name, f"{mp.name} row {s.row}", i, grids[mp], tuple(s.start), tuple(s.goal),
                       float(s.optimal)))
    return out


def generated_rows(instances: int, start: int) -> list[Row]:
    return [Row(GENERATED, a.name, start + i, a.blocked, a.start, a.goal, float(a.optimal))
            for i, a in enumerate(suite(instances))]


ROWS: list[Row] = []  # filled before the workers fork


def replay_violations(problem, result) -> int:
    """Motion-rule violations of every robot's walk, replayed through a validating world."""
    frames = result.frames
    world = LocalWorld(problem, frames[0], validate=True)
    for t in range(len(frames) - 1):
        world.sense(frames[t], t)
        world.move_movers(frames[t], frames[t + 1])
    return len(world.violations)


def run_task(task: tuple) -> list[dict]:
    """Every run of one row at one radius: dstar-lite, then pso for every robot count and follower rule."""
    i, radius, model, robots, followers, check, walkers = task
    row = ROWS[i]
    try:
        p = problem_from_blocked(row.blocked, row.start, row.goal, goal_tolerance=0.0, source=row.label)
    except UnreachableGoalError:
        return [{"set": row.set, "label": row.label, "row": i, "radius": radius, "planner": "unreachable"}]
    movers = ()
    if walkers:  # away from the largest swarm's formation and the goal
        cells = formation(~row.blocked, row.start, min(max(robots), int((~row.blocked).sum()) - 1), row.blocked)
        movers = random_walkers(walkers, row.blocked, [*cells.tolist(), row.goal], seed=i, margin=1)
    q = p.with_world(sensor=SensorModel(radius, model), movers=movers, mover_seed=i)
    hooks = PlanHooks(recording=Recording("all" if check else "none"))
    runs = [("dstar-lite", "", 1, {})]
    for n in robots:
        for f in (followers if n > 1 else followers[:1]):
            runs.append(("pso", f, n, {"robots": n, "followers": f}))
    out = []
    for planner, f, n, options in runs:
        r = solve(q, planner, options, rng=i, hooks=hooks)
        s = r.summary
        out.append({
            "set": row.set, "label": row.label, "row": i, "radius": radius, "planner": planner, "followers": f,
            "robots": n, "optimal": row.optimal, "solved": int(r.success), "reason": r.reason, "steps": r.steps,
            "first_arrival": s["first_arrival_step"], "walked_first": s["distance_travelled"]["first"],
            "walked_total": s["distance_travelled"]["total"], "path_length": r.path_length,
            "repair_s": s["repair_time_s"]["total"], "known_fraction": s["known_fraction"],
            "violations": replay_violations(q, r) if check else ""})
    return out


def _num(v):
    try:
        return float(v)
    except (TypeError, ValueError):
        return math.nan


def variant(r: dict) -> str:
    if r["planner"] == "dstar-lite":
        return "dstar-lite"
    return "pso" if int(r["robots"]) == 1 else f"pso {r['followers']}"


@dataclass
class Cell:
    set: str
    radius: float
    variant: str
    robots: int
    rows: list[dict]

    @property
    def solved(self) -> list[dict]:
        return [r for r in self.rows if int(r["solved"])]

    def median(self, key: str, over: str | None = "optimal") -> float:
        v = [_num(r[key]) / (_num(r[over]) if over else 1.0) for r in self.solved if not over or _num(r[over]) > 0]
        return float(np.median(v)) if v else math.nan


def cells_of(records: list[dict]) -> list[Cell]:
    by: dict[tuple, Cell] = {}
    for r in records:
        if r["planner"] == "unreachable":
            continue
        key = (r["set"], float(r["radius"]), variant(r), int(r["robots"]))
        by.setdefault(key, Cell(*key, []))
        by[key].rows.append(r)
    return sorted(by.values(), key=lambda c: (c.set == GENERATED, c.radius, c.variant != "dstar-lite", c.robots,
                                              c.variant))


def against(cell: Cell, base: dict[tuple, dict], key: str = "first_arrival") -> float:
    """Median over rows solved by both of the cell's ``key`` over dstar-lite's on the same row."""
    v = []
    for r in cell.solved:
        b = base.get((r["set"], float(r["radius"]), int(r["row"])))
        if b is not None and int(b["solved"]) and _num(b[key]) > 0:
            v.append(_num(r[key]) / _num(b[key]))
    return float(np.median(v)) if v else math.nan


def baseline(records: list[dict]) -> dict[tuple, dict]:
    return {(r["set"], float(r["radius"]), int(r["row"])): r for r in records if r["planner"] == "dstar-lite"}


def pct(x: float) -> str:
    return "-" if not math.isfinite(x) else f"{100 * (1 - x):+.0f}%".replace("+", "")


def _find(cells: list[Cell], s: str, r: float, v: str, n: int) -> Cell | None:
    return next((c for c in cells if c.set == s and c.radius == r and c.variant == v and c.robots == n), None)


def _ratio(cells, base, s, r, rule, n, key="first_arrival") -> float:
    c = _find(cells, s, r, "pso" if n == 1 else f"pso {rule}", n)
    return against(c, base, key) if c is not None else math.nan


def answer(cells: list[Cell], base: dict, sets: list[str], radii: list[float], robots: list[int]) -> list[str]:
    """The section's first lines: earlier or shorter than one D* Lite robot, by how much, growing how."""
    r = 4.0 if 4.0 in radii else radii[len(radii) // 2]
    many = [n for n in robots if n > 1]
    if not many:
        return []
    mid = 30 if 30 in many else many[len(many) // 2]

    def earlier(s, n, rule="paper", key="first_arrival"):
        return pct(_ratio(cells, base, s, r, rule, n, key))

    lines = [f"**At R = {r:g}, {mid} robots (the paper's follower rule) reach the goal "
             + " and ".join(f"{earlier(s, mid)} earlier on {s}" for s in sets)
             + " than one D* Lite robot with the same sensor** (median over rows of the swarm's first-arrival steps "
             "over dstar-lite's on the same row); "
             + "; ".join(f"{n} robots: " + " / ".join(earlier(s, n) for s in sets) for n in many if n != mid)
             + ". The retraced path is " + " / ".join(earlier(s, mid, key="path_length") for s in sets)
             + f" shorter at {mid} robots. One robot (the leader alone on the repaired field) is D* Lite's equal: "
             + " / ".join(fmt(_ratio(cells, base, s, r, "paper", 1), 2) for s in sets)
             + ". The gain grows with the robots: more sensors find the walls and dead ends before the leader walks "
             "into them, and the robot that finds the better way leads. With the `frontier` follower rule: "
             + "; ".join(f"{s} " + ", ".join(f"{n} robots {earlier(s, n, 'frontier')}" for n in many)
                         for s in sets) + " earlier."]
    lines += ["", ("First-arrival steps over dstar-lite's (median over rows; below 1: the swarm arrives earlier), "
                   "paper / frontier rule:"), "",
              "| rows | R | " + " | ".join(f"{n} robot{'s' if n > 1 else ''}" for n in robots) + " |",
              "|---|---|" + "---|" * len(robots)]
    for s in sets:
        for rr in radii:
            vals = []
            for n in robots:
                if n == 1:
                    vals.append(fmt(_ratio(cells, base, s, rr, "paper", 1), 2))
                else:
                    vals.append(f"{fmt(_ratio(cells, base, s, rr, 'paper', n), 2)} / "
                                f"{fmt(_ratio(cells, base, s, rr, 'frontier', n), 2)}")
            lines.append(f"| {s} | {rr:g} | " + " | ".join(vals) + " |")
    return lines


def target_line(cells: list[Cell], sets: list[str]) -> list[str]:
    out = []
    for c in cells:
        if c.set == GENERATED and c.radius == 4 and c.robots == 30:
            d = next((b for b in cells if b.set == GENERATED and b.radius == 4 and b.variant == "dstar-lite"), None)
            if d is None:
                continue
            med_pso = float(np.median([_num(r["first_arrival"]) for r in c.solved])) if c.solved else math.nan
            med_d = float(np.median([_num(r["first_arrival"]) for r in d.solved])) if d.solved else math.nan
            below = 1 - med_pso / med_d
            ok = "met" if below >= 0.10 and len(c.solved) == len(c.rows) else "not met"
            out.append(f"- Target \"30 robots, R = 4: median steps to first arrival on the generated families at "
                       f"least 10% below dstar-lite's\", `{c.variant}` followers: median {med_pso:.1f} against "
                       f"{med_d:.1f} steps, {100 * below:.1f}% below: **{ok}**.")
    return out


def family_table(records: list[dict], radius: float, robots: int) -> list[str]:
    want = [r for r in records if r["set"] == GENERATED and float(r["radius"]) == radius
            and r["planner"] != "unreachable" and (r["planner"] == "dstar-lite" or int(r["robots"]) == robots)]
    fams = sorted({family_of(r["label"]) for r in want}, key=suite_order)
    variants = sorted({variant(r) for r in want}, key=lambda v: (v != "dstar-lite", v))
    lines = ["| family | optimal | " + " | ".join(variants) + " |", "|---|---|" + "---|" * len(variants)]
    for f in fams:
        rs = [r for r in want if family_of(r["label"]) == f]
        opt = float(np.median([_num(r["optimal"]) for r in rs if r["planner"] == "dstar-lite"]))
        vals = []
        for v in variants:
            x = [_num(r["first_arrival"]) for r in rs if variant(r) == v and int(r["solved"])]
            n = len([r for r in rs if variant(r) == v])
            vals.append(f"{np.median(x):.0f}" + ("" if len(x) == n else f" ({len(x)}/{n} solved)") if x else "-")
        lines.append(f"| {f} | {opt:.1f} | " + " | ".join(vals) + " |")
    return lines


def table(cells: list[Cell], base: dict, check: bool) -> list[str]:
    head = ("| rows | R | planner | robots | success | steps / optimal | walked (first) / optimal | "
            "walked (all) / optimal | path / optimal | repair ms / step | steps vs dstar-lite |")
    if check:
        head += " violations |"
    lines = [head, "|" + "---|" * (11 + check)]
    for c in cells:
        n, k = len(c.rows), len(c.solved)
        rep = [1e3 * _num(r["repair_s"]) / max(int(r["steps"]), 1) for r in c.rows]
        line = (f"| {c.set} | {c.radius:g} | {c.variant} | {c.robots} | {100 * k / n:.1f}% ({k}/{n}) | "
                f"{fmt(c.median('first_arrival'))} | {fmt(c.median('walked_first'))} | "
                f"{fmt(c.median('walked_total'), 2)} | {fmt(c.median('path_length'))} | "
                f"{fmt(float(np.median(rep)), 3)} | {'-' if c.variant == 'dstar-lite' else fmt(against(c, base))} |")
        if check:
            line += f" {sum(int(_num(r['violations']) or 0) for r in c.rows)} |"
        lines.append(line)
    return lines


def figure(cells: list[Cell], base: dict, sets: list[str], out: Path) -> Path:
    """First-arrival steps over dstar-lite's against the number of robots, per set, radius and follower rule."""
    from matplotlib.figure import Figure

    from swarmpath.outputs import atomic_write_with

    fig = Figure(figsize=(5.2 * len(sets), 4.2), dpi=110, layout="constrained")
    axes = np.atleast_1d(fig.subplots(1, len(sets), sharey=True))
    styles = {"paper": "-", "frontier": "--"}
    for ax, s in zip(axes, sets):
        radii = sorted({c.radius for c in cells if c.set == s})
        for j, r in enumerate(radii):
            colour = f"C{j}"
            one = [c for c in cells if c.set == s and c.radius == r and c.variant == "pso"]
            for rule, ls in styles.items():
                pts = [(c.robots, against(c, base)) for c in one]
                pts += [(c.robots, against(c, base)) for c in cells
                        if c.set == s and c.radius == r and c.variant == f"pso {rule}"]
                if len(pts) > len(one):
                    pts.sort()
                    ax.plot([p[0] for p in pts], [p[1] for p in pts], ls, marker="o", color=colour,
                            label=f"R = {r:g}, {rule}")
        ax.axhline(1.0, color="grey", lw=0.8)
        ax.set_xscale("log")
        ax.set_xlabel("robots")
        ax.set_title(s)
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("first-arrival steps / dstar-lite's (median over rows)")
    axes[-1].legend(fontsize=8)
    out.parent.mkdir(parents=True, exist_ok=True)
    return atomic_write_with(out, lambda tmp: fig.savefig(tmp, format="png"))


def render(records: list[dict], args, elapsed: float, figure_path: Path, subset: str) -> str:
    cells = cells_of(records)
    base = baseline(records)
    sets = sorted({c.set for c in cells}, key=lambda s: s == GENERATED)
    unreachable = len([r for r in records if r["planner"] == "unreachable"])
    cmd = ("python benchmarks/local.py --jobs 2" + (f" --rows {args.rows}" if args.rows else "")
           + (f" --walkers {args.walkers}" if args.walkers else "") + (" --check" if args.check else ""))
    lines = [
        "## Local planning: the sensing swarm beside one D* Lite robot", "",
        "Does the swarm's shared sensing make arrival earlier, or the path shorter, than one D* Lite robot?", "",
        *answer(cells, base, sets, sorted({c.radius for c in cells}), sorted({c.robots for c in cells})), "",
        *target_line(cells, sets), "",
        (f"Regenerate this section and `docs/figures/local.png` from the repository root with `{cmd}` "
         f"(this run: swarmpath {__version__}, Python {platform.python_version()}, {args.jobs} processes, "
         f"{elapsed / 60:.1f} minutes in all). Rows: {subset}; {unreachable} unreachable (row, R) pairs left out. "
         f"Sensor model `{args.model}`, goal tolerance 0, the problem's default step limit, seed i for row i"
         + (f"; {args.walkers} random walkers in every problem (seed i)." if args.walkers else ", no movers.")), "",
        f"![first-arrival steps over dstar-lite's against robots]({figure_path.relative_to(args.out.parent)})", "",
        "### How the figures are measured", "",
        ("Steps to first arrival: steps until the first robot (leader or follower) stands on the goal cell. "
         "Walked: the octile distance the robot that arrived first travelled, and every robot's summed. Path: "
         "the retraced path (cells some robot stood on, from the start to the arrival). Repair: the seconds "
         "the field repairs took over the run's steps (median over runs; dstar-lite: its replans). "
         "`steps vs dstar-lite`: the median over rows solved by both of the swarm's first-arrival steps over "
         "dstar-lite's. Medians of ratios are over the solved rows. The robots start in the formation around "
         "the start cell (the nearest free cells by path length), so with many robots some start a few cells "
         "nearer the goal: part of what the swarm gains is that head start, the rest is what the followers "
         "sense for the leader. `pso` with one robot is the leader alone climbing the repaired field."), "",
        "### Results", "",
        *table(cells, base, args.check), "",
        "### First arrival per generated family (R = 4, 30 robots; medians, steps)", "",
        *family_table(records, 4.0, 30), "",
    ]
    return "\n".join(lines)


def read_csv(path: Path) -> list[dict]:
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


def main(argv: list[str] | None = None) -> int:
    global ROWS
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--jobs", type=int, default=2, help="parallel processes (default 2)")
    ap.add_argument("--scen", type=Path, default=ROOT / DEFAULT_SCEN, help="MovingAI scenario file")
    ap.add_argument("--rows", type=int, default=None, help="rows of the scenario file, spread over its buckets "
                                                           "(default all)")
    ap.add_argument("--instances", type=int, default=10, help="arenas of every generated family (default 10)")
    ap.add_argument("--radii", default="2,4,8", help="sensor radii R, cells (default 2,4,8)")
    ap.add_argument("--robots", default="1,10,30,100", help="swarm sizes (default 1,10,30,100)")
    ap.add_argument("--followers", default="paper,frontier", help="pso follower rules (default paper,frontier)")
    ap.add_argument("--model", choices=["los", "disc"], default="los", help="sensor model (default los)")
    ap.add_argument("--check", action="store_true", help="replay every run through a validating world")
    ap.add_argument("--walkers", type=int, default=0, help="random walkers of one cell in every problem (default 0)")
    ap.add_argument("--results", type=Path, default=None, help="folder of the raw CSV (default: a temporary one)")
    ap.add_argument("--from-csv", type=Path, default=None,
                    help="render the section from the local.csv of an earlier run (its options too)")
    ap.add_argument("--out", type=Path, default=ROOT / "docs" / "benchmarks.md", help="the page to rewrite")
    args = ap.parse_args(argv)
    radii = [float(v) for v in args.radii.split(",")]
    robots = [int(v) for v in args.robots.split(",")]
    followers = [v.strip() for v in args.followers.split(",")]
    t0 = time.perf_counter()
    if args.from_csv is not None:
        records = read_csv(args.from_csv)
        meta = args.from_csv.with_suffix(".json")
        elapsed = json.loads(meta.read_text())["seconds"] if meta.exists() else math.nan
    else:
        ROWS = []
        if args.scen.exists():
            ROWS += scen_rows(args.scen, args.rows)
        else:
            print(f"{args.scen} not found: the generated arenas only", file=sys.stderr)
        ROWS += generated_rows(args.instances, len(ROWS))
        tasks = [(i, r, args.model, robots, followers, args.check, args.walkers) for r in radii
                 for i in range(len(ROWS))]
        results = args.results or Path(tempfile.mkdtemp(prefix="swarmpath-local-"))
        results.mkdir(parents=True, exist_ok=True)
        out_csv = results / "local.csv"
        records = []
        with open(out_csv, "w", newline="") as fh:
            w = csv.DictWriter(fh, FIELDS, restval="")
            w.writeheader()
            with get_context("fork").Pool(args.jobs) as pool:
                for k, recs in enumerate(pool.imap_unordered(run_task, tasks, chunksize=1)):
                    for r in recs:
                        w.writerow(r)
                    fh.flush()
                    records += [{k2: ("" if v is None else v) for k2, v in r.items()} for r in recs]
                    if (k + 1) % 50 == 0 or k + 1 == len(tasks):
                        print(f"{k + 1}/{len(tasks)} tasks, {time.perf_counter() - t0:.0f} s", file=sys.stderr)
        print(f"raw rows: {out_csv}", file=sys.stderr)
        elapsed = time.perf_counter() - t0
        out_csv.with_suffix(".json").write_text(json.dumps({"seconds": elapsed}))
        records = read_csv(out_csv)
    n_scen = len({r["label"] for r in records if r["set"] != GENERATED})
    n_gen = len({r["label"] for r in records if r["set"] == GENERATED})
    every = len(read_scen(args.scen)) if args.scen.exists() else n_scen
    pace = "" if not math.isfinite(elapsed) else (
        f"; a subset: every row would take about {elapsed * (every + n_gen) / max(n_scen + n_gen, 1) / 60:.0f} "
        "minutes at this run's pace")
    subset = (f"{n_scen} rows of `{args.scen.name}`" + (f" (`--rows {args.rows}`, spread over its buckets{pace})"
                                                         if args.rows else " (all)")
              + f" and {n_gen} generated arenas ({args.instances} of every family, the default size)")
    fig_path = args.out.parent / "figures" / "local.png"
    cells = cells_of(records)
    figure(cells, baseline(records), sorted({c.set for c in cells}, key=lambda s: s == GENERATED), fig_path)
    write_section(args.out, "local", render(records, args, elapsed, fig_path, subset))
    print(f"wrote the section 'local' of {args.out} and {fig_path}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
