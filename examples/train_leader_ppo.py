"""Train the leader view with Stable-Baselines3 PPO, and set it beside a random leader and the PSO swarm.

Needs the ``rl`` extra (``pip install -e '.[rl]'``). One learner steers one robot of a swarm of
``--robots`` on an arena file (``swarmpath/Swarm-v0``, ``control="leader"``); the other robots
follow the paper's PSO rule. An episode succeeds when the steered robot reaches the goal region
before the step limit. The script trains for ``--timesteps`` steps, then plays ``--episodes``
evaluation episodes on seeds the training never saw with three leaders:

* ``ppo``: the trained policy, deterministic;
* ``random``: a uniform action every step;
* ``pso``: the steered robot moved by the PSO rule, as every other robot is.

It prints one line per leader and writes the learning curve (the success rate and mean return
of the training episodes, in windows of ``--window`` episodes) to ``--plot``::

    python examples/train_leader_ppo.py --plot docs/figures/env_ppo_leader.png
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

ARENA = Path(__file__).resolve().parent / "arenas" / "cluttered.toml"


def make_env(args, seed: int = 0):
    import gymnasium

    import swarmpath.env  # noqa: F401  (registers swarmpath/Swarm-v0)

    env = gymnasium.make("swarmpath/Swarm-v0", control="leader", world=args.world, robots=args.robots,
                         view=args.view, observation="flat", max_steps=args.max_steps)
    env.reset(seed=seed)
    return env


def make_curve():
    """An SB3 callback that keeps the success, return and end step of every training episode."""
    from stable_baselines3.common.callbacks import BaseCallback

    class Curve(BaseCallback):
        def __init__(self):
            super().__init__()
            self.success: list[bool] = []
            self.returns: list[float] = []
            self.steps: list[int] = []
            self._ret = 0.0

        def _on_step(self) -> bool:
            self._ret += float(self.locals["rewards"][0])
            if self.locals["dones"][0]:
                self.success.append(bool(self.locals["infos"][0].get("success", False)))
                self.returns.append(self._ret)
                self.steps.append(self.num_timesteps)
                self._ret = 0.0
            return True

    return Curve()


def evaluate(env, leader: str, episodes: int, seed0: int, model=None) -> tuple[float, float]:
    """``(success rate, mean steps)`` of ``episodes`` episodes from seeds ``seed0, seed0 + 1, ...``."""
    from swarmpath.env.policies import PSOPolicy

    core = env.unwrapped.core
    rng = np.random.default_rng(seed0)
    wins, steps = [], []
    for k in range(episodes):
        obs, info = env.reset(seed=seed0 + k)
        shadow = PSOPolicy(seed=seed0 + k)  # the steered robot's move by the rule
        done = False
        while not done:
            if leader == "ppo":
                a = int(model.predict(obs, deterministic=True)[0])
            elif leader == "random":
                a = int(rng.integers(9))
            else:
                a = int(shadow.actions(core)[info["steered"]])
            obs, _, term, trunc, info = env.step(a)
            done = term or trunc
        wins.append(bool(info["success"]))
        steps.append(core.t)
    return float(np.mean(wins)), float(np.mean(steps))


def plot(curve, window: int, path: Path, lines: dict) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    s = np.asarray(curve.success, dtype=float)
    r = np.asarray(curve.returns)
    x = np.asarray(curve.steps)
    k = max(1, min(window, len(s)))
    kernel = np.ones(k) / k
    fig, ax = plt.subplots(figsize=(7, 3.6))
    ax.plot(x[k - 1:], np.convolve(s, kernel, mode="valid"), color="tab:blue", label="PPO (training episodes)")
    for name, (rate, colour) in lines.items():
        ax.axhline(rate, color=colour, linestyle="--", label=f"{name} (evaluation)")
    ax.set_xlabel("environment steps")
    ax.set_ylabel(f"success rate (last {k} episodes)")
    ax.set_ylim(-0.03, 1.03)
    ax2 = ax.twinx()
    ax2.plot(x[k - 1:], np.convolve(r, kernel, mode="valid"), color="tab:grey", alpha=0.5)
    ax2.set_ylabel("mean return", color="tab:grey")
    ax.legend(loc="center right", fontsize=8)
    ax.set_title("Leader view: the steered robot must reach the goal")
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--world", default=str(ARENA), help="arena file (default: examples/arenas/cluttered.toml)")
    p.add_argument("--robots", type=int, default=6, help="robots in the swarm, the steered one included")
    p.add_argument("--view", type=int, default=3, help="observation window radius R, cells")
    p.add_argument("--max-steps", type=int, default=200, help="step limit of an episode")
    p.add_argument("--timesteps", type=int, default=20_000, help="PPO training steps")
    p.add_argument("--episodes", type=int, default=50, help="evaluation episodes per leader")
    p.add_argument("--seed", type=int, default=0, help="seed of the training (PPO, episodes)")
    p.add_argument("--window", type=int, default=10, help="episodes per point of the learning curve")
    p.add_argument("--plot", type=Path, default=None, help="write the learning curve here (PNG)")
    args = p.parse_args(argv)
    from swarmpath.errors import InputError

    try:
        env = make_env(args, seed=args.seed)
    except InputError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    try:
        import torch
        from stable_baselines3 import PPO
    except ImportError:
        print("error: needs stable-baselines3: pip install -e '.[rl]'", file=sys.stderr)
        return 2
    torch.set_num_threads(1)
    t0 = time.perf_counter()
    model = PPO("MlpPolicy", env, n_steps=1024, batch_size=256, learning_rate=1e-3, gamma=0.98, ent_coef=0.01,
                seed=args.seed, verbose=0, device="cpu")
    curve = make_curve()
    model.learn(total_timesteps=args.timesteps, callback=curve)
    took = time.perf_counter() - t0
    print(f"{Path(args.world).name}: {args.robots} robots, view {args.view}, {args.timesteps} PPO steps in {took:.0f} s, "
          f"{len(curve.success)} training episodes")
    evaluation = make_env(args)
    rates = {}
    for leader in ("ppo", "random", "pso"):
        rate, steps = evaluate(evaluation, leader, args.episodes, 10_000, model)
        rates[leader] = rate
        print(f"  {leader:7s} success {rate:.2f}  mean steps {steps:6.1f}  ({args.episodes} episodes, seeds 10000..)")
    if args.plot is not None:
        plot(curve, args.window, args.plot, {"random": (rates["random"], "tab:red"), "pso": (rates["pso"], "tab:green")})
        print(f"  learning curve: {args.plot}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
