"""Regenerate the "Voxel worlds (3D)" section of ``docs/benchmarks.md``.

Run from the repository root::

    python benchmarks/voxel.py --jobs 2              # the section
    python benchmarks/voxel.py --instances 2 --sizes 24 --no-page   # a smoke run, printed only

For each family of :mod:`swarmpath.world.generate` (cup, floors, pillars,
blobs), each side of ``--sizes`` and seeds ``0 .. --instances - 1``, the volume is
written as a MovingAI ``.3dmap`` with a one-row ``.3dmap.3dscen`` beside it (into
``--data``, a temporary folder by default); the optimal length of the row comes from
the independent search (scipy's Dijkstra on the 26-neighbour move graph,
:func:`swarmpath.search.geodesic.voxel_distance_oracle`). The scenario files are then
benched as ``swarmpath bench FILES.3dscen --field F`` does
(:func:`swarmpath.bench.bench_maps`, with the motion rules checked), once for ``ring`` and once for
``geodesic``: 30 robots, goal tolerance 0, the default step limit, the row's own
seed; and once more with each baseline (``--planner astar``, ``--planner apf``). Figures per family, size and
field (or baseline): success, median and 95th percentile of
path length over optimal (solved rows), median steps, median wall time of a row
(field, swarm and path), and the motion-rule violations counted on every step.
"""

from __future__ import annotations

import argparse
import math
import platform
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from page import write_section

from swarmpath import __version__
from swarmpath.bench import BenchSettings, bench_maps, load_scenarios
from swarmpath.search.oracle import voxel_distance_oracle
from swarmpath.world.maps.voxel import VoxelScenario, write_3dmap, write_3dscen
from swarmpath.world.generate import VOXEL_FAMILIES, generate_voxels

ROOT = Path(__file__).resolve().parents[1]
FIELDS = ("geodesic", "ring")
#: What the table's third column names: the swarm on each field, then the baselines.
METHODS = (*FIELDS, "astar", "apf")


def make_scenarios(folder: Path, sizes, instances: int) -> list[Path]:
    """Write every generated volume and its one-row scenario file; return the scenario files."""
    folder.mkdir(parents=True, exist_ok=True)
    out = []
    for family in VOXEL_FAMILIES:
        for n in sizes:
            for seed in range(instances):
                b, s, g = generate_voxels(family, n, np.random.default_rng([seed, n, VOXEL_FAMILIES.index(family)]))
                name = f"{family}-{n}-{seed}.3dmap"
                write_3dmap(folder / name, b)
                d = voxel_distance_oracle(b, s)[g[2], g[1], g[0]]
                write_3dscen(folder / (name + ".3dscen"), name, [VoxelScenario(0, name, s, g, float(d), 1.0)])
                out.append(folder / (name + ".3dscen"))
    return out


def _fmt(v: float, digits: int = 3) -> str:
    return "-" if v is None or (isinstance(v, float) and math.isnan(v)) else f"{v:.{digits}f}"


def table(rows) -> tuple[str, dict]:
    """The markdown table over (family, size, field) of ``(field or planner, RowResult)`` pairs, and the
    totals per field."""
    keys = sorted({(r.map.split("-")[0], int(r.map.split("-")[1]), m) for m, r in rows},
                  key=lambda k: (VOXEL_FAMILIES.index(k[0]), k[1], METHODS.index(k[2])))
    lines = [("| family | side | field / planner | success | ratio median | ratio p95 | steps median | time median (s) | "
              "violations |"), "|---|---:|---|---:|---:|---:|---:|---:|---:|"]
    totals = {}
    for fam, n, field in keys:
        sel = [r for m, r in rows if r.map.startswith(f"{fam}-{n}-") and m == field]
        lines.append(_line(f"{fam} | {n} | {field}", sel))
    for field in METHODS:
        sel = [r for m, r in rows if m == field]
        if sel:
            lines.append(_line(f"**all** | | **{field}**", sel))
            totals[field] = _stats(sel)
    return "\n".join(lines), totals


def _stats(sel) -> dict:
    ok = [r for r in sel if r.success]
    ratios = np.array([r.ratio for r in ok])
    return {"rows": len(sel), "solved": len(ok),
            "median": float(np.median(ratios)) if len(ratios) else math.nan,
            "p95": float(np.percentile(ratios, 95)) if len(ratios) else math.nan,
            "steps": float(np.median([r.steps for r in sel])), "time": float(np.median([r.wall_time_s for r in sel])),
            "violations": int(sum(r.violations or 0 for r in sel))}


def _line(label: str, sel) -> str:
    s = _stats(sel)
    return (f"| {label} | {s['solved']}/{s['rows']} ({100 * s['solved'] / s['rows']:.0f}%) | {_fmt(s['median'])} | "
            f"{_fmt(s['p95'])} | {s['steps']:.0f} | {s['time']:.3f} | {s['violations']} |")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--sizes", type=int, nargs="+", default=[32, 64, 128], help="sides of the volumes, voxels")
    ap.add_argument("--instances", type=int, default=5, help="seeds per family and size")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--data", type=Path, default=None, help="folder for the .3dmap/.3dscen files (default: temporary)")
    ap.add_argument("--page", type=Path, default=ROOT / "docs" / "benchmarks.md")
    ap.add_argument("--no-page", action="store_true", help="print only")
    args = ap.parse_args(argv)
    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory() as tmp:
        folder = args.data or Path(tmp) / "voxel"
        maps = load_scenarios(make_scenarios(folder, args.sizes, args.instances))
        rows = []
        for field in METHODS:
            settings = (BenchSettings(planner=field, check_motion=True) if field in ("astar", "apf") else
                        BenchSettings(planner="pso", options={"field": field}, check_motion=True))
            summary = bench_maps(maps, Path(tmp) / f"{field}.csv", settings, jobs=args.jobs,
                                 on_result=lambda r, m=field: rows.append((m, r)))
            print(f"{field}: {summary.line()}", flush=True)
    text, totals = table(rows)
    total = time.perf_counter() - t0
    g = totals.get("geodesic", {})
    head = (f"**geodesic: {g.get('solved')}/{g.get('rows')} solved, ratio median {_fmt(g.get('median'))}, "
            f"p95 {_fmt(g.get('p95'))}, {g.get('violations')} violations.**")
    md = f"""## Voxel worlds (3D)

{head}

{text}

Regenerate: `python benchmarks/voxel.py --jobs 2` (sizes {', '.join(map(str, args.sizes))}, {args.instances} seeds
per family and size; {total:.0f} s on {platform.machine()} with 2 jobs, swarmpath {__version__}).

Each volume is written as a MovingAI `.3dmap` with a one-row `.3dmap.3dscen`, whose optimal
length comes from scipy's Dijkstra on the 26-neighbour move graph (an independent search), and
the scenario files are benched as `swarmpath bench *.3dscen --field F` does: the `pso` planner,
30 robots, goal tolerance 0, the default step limit, each row's own seed. The ratio is the
retraced path's length over the optimal one (solved rows); the time is a row's wall time
(field, swarm and path); violations are motion-rule breaks counted on every step. `astar` is
the baseline on the same rows and moves (`--planner astar`: 26-neighbour A*, octile heuristic,
one robot walking the path, its steps the path's moves); its time is the search and the walk,
without a field. `apf` is the classic potential field (`--planner apf`: Khatib's potential,
steepest descent, random-walk escapes, the walk tidied through the voxels it visited; one robot,
its steps the tidied path's moves, the row's own seed). Families
(`swarmpath.world.generate`): `cup`, an upturned cup around the start opening away from
the goal; `floors`, stacked floors with one hole each on alternating sides; `pillars`, random
vertical pillars; `blobs`, random spheres. `ring` is the paper's field with spheres for
circles: it has no way out of a cup or through a floor, as in 2D.
"""
    print(md)
    if not args.no_page:
        write_section(args.page, "voxel", md)
        print(f"wrote the voxel section of {args.page}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
