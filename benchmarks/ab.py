"""A/B of two source trees: ``benchmarks/throughput.py`` run alternately for each, figure by figure.

Run from a checkout::

    python benchmarks/ab.py --base /work/main-ref/src --head src --only swarm --rounds 5

A shared machine's figures drift by up to 2x between runs, so the two trees are
measured in the same session, one after the other, many times: round ``r`` runs
``throughput.py --json`` for the base then the head (odd rounds: the head first,
so a slow spell does not always fall on the same tree). Each tree runs with
``PYTHONPATH=<tree>`` (ahead of any editable install) and its own
``benchmarks/throughput.py`` (``<tree>/../benchmarks/throughput.py``, this
checkout's when there is none); its numba cache is its own ``__pycache__``.
``throughput.py`` measures every figure in a fresh child process.

The table gives, per figure, the median over the rounds of the base and of the
head, ``head/base`` (the ratio of the medians), the median of the rounds' own
ratios (paired: both trees of a round saw the same machine), the best-of-N
ratio (best head over best base: noise only ever slows a run down), and a
verdict against ``--tolerance``: ``slower`` when the head is worse than the
base by more than the tolerance on the paired and the best-of-N ratio alike.
For ``robot-steps/s`` higher is better; for ``s`` and ``bytes`` lower is.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent

#: Units where a higher figure is better (all others: lower is better).
HIGHER_IS_BETTER = {"robot-steps/s"}


def script_for(tree: Path, given: str | None) -> Path:
    """The ``throughput.py`` that matches the source tree ``tree`` (its imports follow the tree's layout)."""
    if given:
        return Path(given).resolve()
    own = tree.parent / "benchmarks" / "throughput.py"
    return own if own.is_file() else HERE / "throughput.py"


def tree_env(tree: Path) -> dict:
    """The environment of a child that must import ``swarmpath`` from ``tree``."""
    env = dict(os.environ)
    env["PYTHONPATH"] = str(tree) + (os.pathsep + env["PYTHONPATH"] if env.get("PYTHONPATH") else "")
    env.pop("NUMBA_CACHE_DIR", None)  # each tree's cache is its own __pycache__
    return env


def check_tree(tree: Path) -> None:
    """Fail unless ``import swarmpath`` under :func:`tree_env` loads the package of ``tree``."""
    out = subprocess.run([sys.executable, "-c", "import swarmpath; print(swarmpath.__file__)"], env=tree_env(tree),
                         capture_output=True, text=True)
    if out.returncode != 0:
        raise SystemExit(f"cannot import swarmpath from {tree}:\n{out.stderr}")
    got = Path(out.stdout.strip()).resolve()
    if tree.resolve() not in got.parents:
        raise SystemExit(f"PYTHONPATH={tree} imports swarmpath from {got}, not from that tree")


def measure(tree: Path, script: Path, only: list[str], quick: bool) -> dict[str, dict]:
    """One ``throughput.py --json`` run for ``tree``: ``{figure: row}``."""
    cmd = [sys.executable, str(script), "--json", *(f"--only={o}" for o in only)] + (["--quick"] if quick else [])
    out = subprocess.run(cmd, env=tree_env(tree), capture_output=True, text=True)
    if out.returncode != 0:
        raise SystemExit(f"{' '.join(cmd)} failed for {tree}:\n{out.stderr}{out.stdout}")
    doc = json.loads(out.stdout[out.stdout.index("{"):])
    return {row["figure"]: row for row in doc["figures"]}


def summarise(base: list[dict], head: list[dict], tolerance: float) -> list[dict]:
    """Per figure (in the order of the first base round): medians, ratios and a verdict."""
    rows = []
    for fig, first in base[0].items():
        b = [r[fig]["value"] for r in base if fig in r]
        h = [r[fig]["value"] for r in head if fig in r]
        if not b or not h:
            continue
        higher = first["unit"] in HIGHER_IS_BETTER
        paired = [y / x for x, y in zip(b, h) if x]
        best = (max(h) / max(b)) if higher else (min(h) / min(b))
        med = statistics.median(h) / statistics.median(b)
        # a "speed" factor > 1 when the head is better, whatever the unit
        speed = [r if higher else 1 / r for r in (statistics.median(paired), best)]
        verdict = "slower" if all(s < 1 - tolerance for s in speed) else (
            "faster" if all(s > 1 + tolerance for s in speed) else "same")
        rows.append({"figure": fig, "unit": first["unit"], "base": statistics.median(b), "head": statistics.median(h),
                     "ratio": med, "paired": statistics.median(paired), "best": best, "rounds": len(paired),
                     "verdict": verdict, "base_values": b, "head_values": h})
    return rows


def fmt(v: float, unit: str) -> str:
    if unit == "robot-steps/s":
        return f"{v / 1e6:.2f} M/s"
    if unit == "bytes":
        return f"{v / 2**20:.0f} MiB"
    return f"{v * 1e3:.1f} ms" if v < 1 else f"{v:.2f} s"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--base", required=True, type=Path, help="source tree of the base (the folder holding swarmpath/)")
    ap.add_argument("--head", required=True, type=Path, help="source tree of the head")
    ap.add_argument("--only", action="append", default=None,
                    help="figure groups of throughput.py (swarm, field, run, ...; default: swarm)")
    ap.add_argument("--rounds", type=int, default=5, help="runs of each tree, alternated (default 5)")
    ap.add_argument("--tolerance", type=float, default=0.05, help="relative difference called noise (default 0.05)")
    ap.add_argument("--quick", action="store_true", help="throughput.py --quick (a smoke run, not the figures)")
    ap.add_argument("--base-script", help="throughput.py to run for the base (default: the tree's own)")
    ap.add_argument("--head-script", help="throughput.py to run for the head (default: the tree's own)")
    ap.add_argument("--json", type=Path, help="also write every round's figures and the summary here")
    args = ap.parse_args(argv)
    only = args.only or ["swarm"]
    trees = {"base": args.base.resolve(), "head": args.head.resolve()}
    scripts = {"base": script_for(trees["base"], args.base_script), "head": script_for(trees["head"], args.head_script)}
    for name, tree in trees.items():
        check_tree(tree)
        print(f"{name}: {tree} ({scripts[name]})", flush=True)
    runs: dict[str, list[dict]] = {"base": [], "head": []}
    for r in range(args.rounds):
        for name in (("base", "head") if r % 2 == 0 else ("head", "base")):
            runs[name].append(measure(trees[name], scripts[name], only, args.quick))
            shown = ", ".join(f"{f.split(' ', 1)[-1]} {fmt(row['value'], row['unit'])}"
                              for f, row in runs[name][-1].items())
            print(f"round {r + 1}/{args.rounds} {name}: {shown}", flush=True)
    rows = summarise(runs["base"], runs["head"], args.tolerance)
    print(f"\nmedians over {args.rounds} rounds (alternated); ratios head/base; tolerance {args.tolerance:.0%}")
    print(f"{'figure':<28} {'base':>12} {'head':>12} {'head/base':>10} {'paired':>8} {'best-of-N':>10}  verdict")
    for row in rows:
        print(f"{row['figure']:<28} {fmt(row['base'], row['unit']):>12} {fmt(row['head'], row['unit']):>12} "
              f"{row['ratio']:>10.3f} {row['paired']:>8.3f} {row['best']:>10.3f}  {row['verdict']}")
    if args.json:
        args.json.write_text(json.dumps({"base": str(trees["base"]), "head": str(trees["head"]), "runs": runs,
                                         "summary": rows}, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
