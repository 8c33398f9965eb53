"""Regenerate the "Local planning" section of ``docs/benchmarks.md``: the sensing swarm beside D* Lite.

Run from the repository root::

    python benchmarks/local.py --jobs 2                  # the section, docs/figures/local.png, local_strip.png
    python benchmarks/local.py --instances 2 --jobs 2    # a quicker, smaller run

Rows: ``--instances`` arenas of every dead-end-rich family (:data:`FAMILIES`: combs
of deep pockets opening away from the goal, office floors, spirals, cups, rooms
with doors in their corners, branching mazes) at each of its three sizes. Every
row is planned with a sensor of radius ``--radius`` (model ``los``), goal
tolerance 0 and the problem's default step limit, by

* ``dstar-lite``: one D* Lite robot with the same sensor;
* ``pso`` with ``--robots`` robots and each rule of ``--followers`` (``frontier``,
  the default with sensing; ``dstar``: N D* Lite robots sharing one map from the
  swarm's start cells; ``nearest``: nearest-frontier exploration, Yamauchi 1998,
  with the same N; ``paper``: Eq. 5.4);
* ``pso frontier`` with every robot count of ``--sweep`` (the plot).

Figures per family and planner: success; the median first-arrival step (the
first robot on the goal cell); the *head start* (the steps by which the swarm's
best-placed start cell is nearer the goal than the start cell, counted on the
true map in moves); the *net ratio*, the swarm's first-arrival step over
D* Lite's less the head start (below 1: the swarm arrives earlier); the worst
row's net ratio; the run time. ``--check`` replays every run through a
validating :class:`swarmpath.sensing.LocalWorld` (every motion rule against the
true map, moves only onto cells sensed at that step) and counts violations.
Raw rows go to ``--results`` (CSV, a temporary folder by default).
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
from collections import deque
from multiprocessing import get_context
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from page import write_section  # noqa: E402
from report import ROOT, fmt  # noqa: E402

from swarmpath import __version__  # noqa: E402
from swarmpath.cells import MOVES  # noqa: E402
from swarmpath.planners import PlanHooks, get_spec  # noqa: E402
from swarmpath.planners.solve import solve  # noqa: E402
from swarmpath.sensing import LocalWorld, SensorModel  # noqa: E402
from swarmpath.swarm.motion import legal_move_bits  # noqa: E402
from swarmpath.swarm.simulate import Recording  # noqa: E402
from swarmpath.world.generate import GENERATORS  # noqa: E402

#: family -> (generator, its three sizes: small, medium, large)
FAMILIES = {
    "comb": ("comb", [dict(width=60, height=40), dict(width=120, height=80), dict(width=200, height=120)]),
    "office": ("office", [dict(rooms=5, room=6, floors=2), dict(rooms=8, room=7, floors=3),
                          dict(rooms=12, room=8, floors=4)]),
    "spiral": ("spiral", [dict(size=49, corridor=2, pockets=4), dict(size=81, corridor=3, pockets=5),
                          dict(size=121, corridor=3, pockets=6)]),
    "cups": ("cups", [dict(width=80, height=60), dict(width=160, height=100), dict(width=240, height=160)]),
    "rooms": ("rooms", [dict(rooms_x=5, rooms_y=4, room=9, far_doors=True),
                        dict(rooms_x=7, rooms_y=5, room=11, far_doors=True),
                        dict(rooms_x=9, rooms_y=7, room=12, far_doors=True)]),
    "maze": ("maze", [dict(cells=8, branching=True), dict(cells=12, branching=True),
                      dict(cells=16, branching=True)]),
}
SIZE_NAMES = ("s", "m", "l")
FIELDS = ("family", "size", "label", "seed", "planner", "rule", "robots", "optimal", "limit", "solved", "reason",
          "steps", "first_arrival", "head_start", "seconds", "violations")


def arena(family: str, size: int, seed: int):
    gen, sizes = FAMILIES[family]
    return GENERATORS[gen](seed, **sizes[size])


def step_distance(blocked: np.ndarray, goal: tuple[int, int]) -> np.ndarray:
    """Moves from every cell to ``goal`` on the true map (8 moves, no corner cutting; -1 unreachable)."""
    h, w = blocked.shape
    bits = legal_move_bits(blocked)
    out = np.full((h, w), -1, dtype=np.int64)
    gx, gy = goal
    out[gy, gx] = 0
    q = deque([(gx, gy)])
    while q:  # the moves are symmetric, so a search from the goal gives the steps to it
        x, y = q.popleft()
        b, d = int(bits[y, x]), out[y, x] + 1
        for m in range(1, 9):
            if b >> m & 1:
                nx, ny = x + MOVES[m, 0], y + MOVES[m, 1]
                if out[ny, nx] < 0:
                    out[ny, nx] = d
                    q.append((nx, ny))
    return out


def replay_violations(problem, result) -> int:
    """Motion-rule violations of every robot's walk, replayed through a validating world."""
    frames = result.agents.frames
    world = LocalWorld(problem, frames[0], validate=True)
    for t in range(len(frames) - 1):
        world.sense(frames[t], t)
        world.move_movers(frames[t], frames[t + 1])
    return len(world.violations)


def run_task(task: tuple) -> list[dict]:
    """Every run of one row: dstar-lite, pso with every rule, pso frontier with every robot count."""
    family, size, seed, radius, robots, rules, sweep, check = task
    a = arena(family, size, seed)
    q = a.problem(goal_tolerance=0.0).with_world(sensor=SensorModel(radius, "los"))
    steps_to = step_distance(a.blocked, a.goal)
    start_steps = int(steps_to[a.start[1], a.start[0]])
    hooks = PlanHooks(recording=Recording("all" if check else "none"))
    runs = [("dstar-lite", "", 1)] + [("pso", r, robots) for r in rules]
    runs += [("pso", "frontier", n) for n in sweep if n != robots or "frontier" not in rules]
    out = []
    pso = get_spec("pso")
    for planner, rule, n in runs:
        options = {} if planner == "dstar-lite" else {"robots": n, "followers": rule}
        head = 0
        if planner == "pso":
            cells = pso.factory(pso.options(**options), None).initial_cells(q)
            head = start_steps - int(steps_to[cells[:, 1], cells[:, 0]].min())
        t = time.perf_counter()
        r = solve(q, planner, options, rng=seed, hooks=hooks)
        seconds = time.perf_counter() - t
        out.append({
            "family": family, "size": SIZE_NAMES[size], "label": f"{family}-{SIZE_NAMES[size]}-{seed:02d}",
            "seed": seed, "planner": planner, "rule": rule, "robots": n, "optimal": round(a.optimal, 3),
            "limit": q.step_limit, "solved": int(r.success), "reason": r.reason, "steps": r.steps,
            "first_arrival": r.summary["first_arrival_step"], "head_start": head, "seconds": round(seconds, 3),
            "violations": replay_violations(q, r) if check else ""})
    return out


def _num(v) -> float:
    try:
        return float(v)
    except (TypeError, ValueError):
        return math.nan


def variant(r: dict) -> str:
    return "dstar-lite" if r["planner"] == "dstar-lite" else f"pso {r['rule']}"


def net_ratios(records: list[dict], rule: str, robots: int, family: str | None = None) -> list[float]:
    """The swarm's first arrival over D* Lite's less the head start, on every row both solved."""
    base = {r["label"]: r for r in records if r["planner"] == "dstar-lite"}
    out = []
    for r in records:
        if r["planner"] != "pso" or r["rule"] != rule or int(r["robots"]) != robots:
            continue
        if family is not None and r["family"] != family:
            continue
        b = base.get(r["label"])
        if b is None or not int(b["solved"]):
            continue
        if not int(r["solved"]):
            out.append(math.inf)
            continue
        out.append(_num(r["first_arrival"]) / max(_num(b["first_arrival"]) - _num(r["head_start"]), 1.0))
    return out


def _median(v) -> float:
    v = [x for x in v if not math.isnan(x)]
    return float(np.median(v)) if v else math.nan


def table(records: list[dict], rules: list[str], robots: int, families: list[str]) -> list[str]:
    lines = ["| family | planner | robots | success | arrival (median steps) | net ratio (median) | "
             "net ratio (worst row) | head start (median steps) | run time (median s) |",
             "|---|---|---|---|---|---|---|---|---|"]
    variants = [("dstar-lite", "", 1)] + [("pso", r, robots) for r in rules]
    for f in families:
        for planner, rule, n in variants:
            rs = [r for r in records if r["family"] == f and r["planner"] == planner and r["rule"] == rule
                  and int(r["robots"]) == n]
            if not rs:
                continue
            k = sum(int(r["solved"]) for r in rs)
            arr = _median([_num(r["first_arrival"]) for r in rs if int(r["solved"])])
            if planner == "pso":
                ratios = net_ratios(records, rule, n, f)
                net, worst = fmt(_median(ratios), 2), fmt(max(ratios), 2) if ratios else "-"
                head = f"{_median([_num(r['head_start']) for r in rs]):.0f}"
            else:
                net = worst = head = "-"
            lines.append(f"| {f} | {variant(rs[0])} | {n} | {100 * k / len(rs):.0f}% ({k}/{len(rs)}) | "
                         f"{arr:.0f} | {net} | {worst} | {head} | {_median([_num(r['seconds']) for r in rs]):.2f} |")
    return lines


def targets(records: list[dict], robots: int, families: list[str]) -> list[str]:
    """The target lines: the default rule at least 10% earlier per family median, never 5% later on a row."""
    out = []
    every = [r for r in records if r["planner"] == "pso" and r["rule"] == "frontier" and int(r["robots"]) == robots]
    solved = sum(int(r["solved"]) for r in every)
    out.append(f"- Every row reached by the swarm ({robots} robots, `frontier`) within the default step limit: "
               f"{solved}/{len(every)}: **{'met' if solved == len(every) else 'not met'}**.")
    meds = {f: _median(net_ratios(records, "frontier", robots, f)) for f in families}
    worst = max((max(net_ratios(records, "frontier", robots, f), default=math.nan) for f in families),
                default=math.nan)
    ok = all(m <= 0.90 for m in meds.values())
    out.append("- Net ratio per family median at most 0.90 (at least 10% earlier than one D* Lite robot): "
               + ", ".join(f"{f} {fmt(m, 2)}" for f, m in meds.items()) + f": **{'met' if ok else 'not met'}**.")
    out.append(f"- No row more than 5% later (worst net ratio at most 1.05): worst {fmt(worst, 3)}: "
               f"**{'met' if worst <= 1.05 else 'not met'}**.")
    dl = [r for r in records if r["planner"] == "dstar-lite"]
    k = sum(int(r["solved"]) for r in dl)
    out.append(f"- One D* Lite robot arrives on every row within the default step limit: {k}/{len(dl)}: "
               f"**{'met' if k == len(dl) else 'not met'}**.")
    for rule in ("dstar", "nearest"):
        other = {f: _median(net_ratios(records, rule, robots, f)) for f in families}
        wins = [f for f in families if other[f] < meds[f]]
        out.append(f"- `frontier` at least as fast as `{rule}` ({'N D* Lite robots' if rule == 'dstar' else 'nearest-frontier exploration'}) "
                   "per family median: " + (f"**not met** on {', '.join(wins)}" if wins else "**met**") + ".")
    return out


def figure(records: list[dict], sweep: list[int], families: list[str], out: Path) -> Path:
    """Net first-arrival ratio against the number of robots, one line a family."""
    from matplotlib.figure import Figure

    from swarmpath.outputs import atomic_write_with

    fig = Figure(figsize=(6.4, 4.4), dpi=110, layout="constrained")
    ax = fig.subplots()
    for j, f in enumerate(families):
        pts = [(n, _median(net_ratios(records, "frontier", n, f))) for n in sweep]
        pts = [p for p in pts if math.isfinite(p[1])]
        if pts:
            ax.plot([p[0] for p in pts], [p[1] for p in pts], marker="o", color=f"C{j}", label=f)
    ax.axhline(1.0, color="grey", lw=0.8)
    ax.axhline(0.9, color="grey", lw=0.8, ls=":")
    ax.set_xscale("log")
    ax.set_xticks(sweep, [str(n) for n in sweep])
    ax.set_xlabel("robots (pso, frontier rule)")
    ax.set_ylabel("first arrival / one D* Lite robot's less the head start\n(median over rows)")
    ax.set_title("Where adding robots helps (R = 4, line of sight)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    out.parent.mkdir(parents=True, exist_ok=True)
    return atomic_write_with(out, lambda tmp: fig.savefig(tmp, format="png"))


def strip(out: Path, radius: float, robots: int, panels: int = 5) -> Path:
    """Frames of one comb run (medium comb, seed 0) side by side, the unsensed cells fogged."""
    from PIL import Image

    from swarmpath.outputs import atomic_write_with
    from swarmpath.viz.colours import PALETTE
    from swarmpath.viz.frames import FramePainter

    a = arena("comb", 1, 0)
    q = a.problem(goal_tolerance=0.0).with_world(sensor=SensorModel(radius, "los"))
    r = solve(q, "pso", {"robots": robots}, rng=0, hooks=PlanHooks(recording=Recording("all")))
    frames = r.agents.frames
    pick = np.unique(np.linspace(0, len(frames) - 1, panels).round().astype(int))
    painter = FramePainter(q.grid, r.agents.trail, title="",
                           total=r.steps, robots=robots, known_at=r.agents.known_at, panel_side=300)
    right = painter.layout.panel[2] + 12  # every frame but the last without its legend
    imgs = [painter.paint(frames[k], int(r.agents.frame_steps[k]))[0].copy() for k in pick]
    imgs = [im[:, :right] for im in imgs[:-1]] + imgs[-1:]
    rgb = np.concatenate([PALETTE[i] for i in imgs], axis=1)
    out.parent.mkdir(parents=True, exist_ok=True)
    return atomic_write_with(out, lambda tmp: Image.fromarray(rgb).save(tmp, format="PNG"))


def render(records: list[dict], args, elapsed: float, figure_path: Path, strip_path: Path | None) -> str:
    families = [f for f in FAMILIES if any(r["family"] == f for r in records)]
    rules = [v.strip() for v in args.followers.split(",")]
    sweep = [int(v) for v in args.sweep.split(",")]
    n_rows = len({r["label"] for r in records})
    viol = sum(int(_num(r["violations"]) or 0) for r in records if r["violations"] not in ("", None))
    cmd = "python benchmarks/local.py --jobs 2" + (f" --instances {args.instances}" if args.instances != 3 else "") + (
        " --check" if args.check else "")
    lines = [
        "## Local planning: the sensing swarm beside one D* Lite robot and team baselines", "",
        (f"Robots with a sensor of radius {args.radius:g} (line of sight) on {n_rows} dead-end-rich arenas: "
         f"{args.instances} of every family at three sizes. `pso frontier` is the default with sensing; "
         "`pso dstar` is N D* Lite robots sharing one map from the swarm's start cells, `pso nearest` "
         "nearest-frontier exploration (Yamauchi 1998) with the same N, `pso paper` the paper's followers. "
         "Net ratio: the swarm's first-arrival step over one D* Lite robot's less the swarm's head start "
         "(below 1: earlier)."), "",
        *table(records, rules, args.robots, families), "",
        (f"Regenerate this section, `docs/figures/local.png` and `docs/figures/local_strip.png` from the "
         f"repository root with `{cmd}` (this run: swarmpath {__version__}, Python {platform.python_version()}, "
         f"{args.jobs} processes, {elapsed / 60:.1f} minutes in all). Goal tolerance 0, the problem's default step "
         "limit, seed i for instance i, no movers."), "",
        *targets(records, args.robots, families),
        *([f"- Motion-rule and sensing violations over every robot's every step (`--check`): {viol}."]
          if args.check else []), "",
        "![first arrival over one D* Lite robot's against the number of robots](figures/local.png)", "",
        *([f"![frames of one comb run](figures/{strip_path.name})", "",
           (f"Frames of the medium comb, seed 0, {args.robots} robots (`frontier`): the fog over the cells no "
            "robot has sensed lifts as the robots spread over the pockets; the leader walks down the field.")]
          if strip_path is not None else []), "",
        "### How the figures are measured", "",
        ("First arrival: the step at which the first robot (leader or not) stands on the goal cell. Head start: "
         "the swarm starts in a formation of the free cells nearest the start cell, so its best-placed robot "
         "may be some moves nearer the goal (counted on the true map: 8 moves, no corner cutting); those moves "
         "are taken off D* Lite's arrival before the ratio, so the head start counts against the swarm. The "
         "worst row is the largest net ratio over the family's rows (inf: the swarm did not arrive). The "
         "default step limit with a sensor is at least the number of free cells connected to the goal. Run "
         "time: the whole plan, one process."), "",
        "### Robots against arrival (`pso frontier`, net ratio, median over rows)", "",
        "| family | " + " | ".join(f"{n} robot{'s' if n != 1 else ''}" for n in sweep) + " |",
        "|---|" + "---|" * len(sweep),
        *[f"| {f} | " + " | ".join(fmt(_median(net_ratios(records, 'frontier', n, f)), 2) for n in sweep) + " |"
          for f in families], "",
    ]
    return "\n".join(lines)


def read_csv(path: Path) -> list[dict]:
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--jobs", type=int, default=2, help="parallel processes (default 2)")
    ap.add_argument("--instances", type=int, default=3, help="arenas of every family and size (default 3)")
    ap.add_argument("--families", default=",".join(FAMILIES), help="families (default all)")
    ap.add_argument("--radius", type=float, default=4.0, help="sensor radius R, cells (default 4)")
    ap.add_argument("--robots", type=int, default=30, help="robots of the team runs (default 30)")
    ap.add_argument("--followers", default="frontier,dstar,nearest,paper",
                    help="pso rules of the team runs (default frontier,dstar,nearest,paper)")
    ap.add_argument("--sweep", default="1,5,10,30,100", help="robot counts of pso frontier (default 1,5,10,30,100)")
    ap.add_argument("--check", action="store_true", help="replay every run through a validating world")
    ap.add_argument("--results", type=Path, default=None, help="folder of the raw CSV (default: a temporary one)")
    ap.add_argument("--from-csv", type=Path, default=None, help="render the section from an earlier run's local.csv")
    ap.add_argument("--out", type=Path, default=ROOT / "docs" / "benchmarks.md", help="the page to rewrite")
    args = ap.parse_args(argv)
    families = [f.strip() for f in args.families.split(",")]
    unknown = [f for f in families if f not in FAMILIES]
    if unknown:
        ap.error(f"unknown family {unknown[0]!r}; allowed: {', '.join(FAMILIES)}")
    rules = [v.strip() for v in args.followers.split(",")]
    sweep = [int(v) for v in args.sweep.split(",")]
    t0 = time.perf_counter()
    if args.from_csv is not None:
        records = read_csv(args.from_csv)
        meta = args.from_csv.with_suffix(".json")
        elapsed = json.loads(meta.read_text())["seconds"] if meta.exists() else math.nan
    else:
        tasks = [(f, s, k, args.radius, args.robots, rules, sweep, args.check)
                 for s in (2, 1, 0) for f in families for k in range(args.instances)]
        results = args.results or Path(tempfile.mkdtemp(prefix="swarmpath-local-"))
        results.mkdir(parents=True, exist_ok=True)
        out_csv = results / "local.csv"
        with open(out_csv, "w", newline="") as fh:
            w = csv.DictWriter(fh, FIELDS, restval="")
            w.writeheader()
            with get_context("fork").Pool(args.jobs) as pool:
                for k, recs in enumerate(pool.imap_unordered(run_task, tasks, chunksize=1)):
                    w.writerows(recs)
                    fh.flush()
                    print(f"{k + 1}/{len(tasks)} rows, {time.perf_counter() - t0:.0f} s", file=sys.stderr)
        print(f"raw rows: {out_csv}", file=sys.stderr)
        elapsed = time.perf_counter() - t0
        out_csv.with_suffix(".json").write_text(json.dumps({"seconds": elapsed}))
        records = read_csv(out_csv)
    fig_path = args.out.parent / "figures" / "local.png"
    figure(records, sweep, [f for f in FAMILIES if f in families], fig_path)
    strip_path = strip(args.out.parent / "figures" / "local_strip.png", args.radius, args.robots) \
        if "comb" in families else None
    write_section(args.out, "local", render(records, args, elapsed, fig_path, strip_path))
    print(f"wrote the section 'local' of {args.out}, {fig_path}" + (f" and {strip_path}" if strip_path else ""),
          file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
