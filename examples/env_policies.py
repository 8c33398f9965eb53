"""The paper's PSO rule and a random policy in the PettingZoo environment, side by side.

Run from a checkout (needs only swarmpath and its ``env`` extra, no learning library)::

    python examples/env_policies.py                                   # the shipped paper_figure1 arena
    python examples/env_policies.py examples/arenas/cluttered.toml --robots 20 --seed 3
    python examples/env_policies.py examples/maps/rmtst01.map --start 1,23 --goal 172,41 --sensing 8

Each policy runs one episode from ``reset(seed)`` with ``terminate="leader"`` (the episode ends
when the swarm's leader is within the goal tolerance, the stopping rule of ``swarmpath run``)
and prints whether it succeeded, its steps, the robots that reached the goal region, the
moves the environment refused and the summed reward.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from swarmpath.cells import parse_cell
from swarmpath.env import parallel_env
from swarmpath.env.policies import PSOPolicy, RandomPolicy, run_episode
from swarmpath.errors import InputError

HERE = Path(__file__).resolve().parent


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("world", nargs="?", default=str(HERE / "arenas" / "paper_figure1.toml"),
                    help="an arena file or a map (a map needs --start and --goal)")
    ap.add_argument("--robots", type=int, default=30)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--start", help="X,Y (maps)")
    ap.add_argument("--goal", help="X,Y (maps)")
    ap.add_argument("--sensing", type=float, default=None, help="sensing range R, cells (default: full knowledge)")
    ap.add_argument("--movers", type=int, default=0, help="random walkers")
    ap.add_argument("--max-steps", type=int, default=None)
    a = ap.parse_args(argv)
    try:
        options = {"world": a.world, "robots": a.robots, "sensing": a.sensing, "movers": a.movers,
                   "max_steps": a.max_steps, "terminate": "leader",
                   "start": parse_cell(a.start, source="--start") if a.start else None,
                   "goal": parse_cell(a.goal, source="--goal") if a.goal else None}
        print(f"{Path(a.world).name}: {a.robots} robots, seed {a.seed}"
              + (f", sensing {a.sensing:g}" if a.sensing else "") + (f", {a.movers} movers" if a.movers else ""))
        for name, policy in (("pso", PSOPolicy(seed=a.seed)), ("random", RandomPolicy(seed=a.seed))):
            env = parallel_env(**options)
            r = run_episode(env, policy, seed=a.seed)
            print(f"  {name:6s}  success {r['success']!s:5s}  steps {r['steps']:5d}  arrived {r['arrived']:4d}"
                  f"  blocked moves {r['blocked']:6d}  return {r['return']:10.1f}")
    except InputError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
