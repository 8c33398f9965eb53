"""Single-agent Gymnasium views of the swarm, registered as ``"swarmpath/Swarm-v0"``.

``gymnasium.make("swarmpath/Swarm-v0", control=..., **options)`` (options:
:class:`~swarmpath.env.options.EnvOptions`, and ``render_mode``):

``control="leader"`` (the default; ``task="swarm"`` only)
    One learner steers one robot, the *steered* robot: the leader at reset (the robot on the
    highest power), the same robot for the whole episode. Every other robot follows the
    paper's PSO rule (:class:`~swarmpath.env.policies.PSOPolicy`, seeded by the reset's seed)
    and is parked when it arrives. Action ``Discrete(9)`` (:data:`swarmpath.cells.MOVES` order:
    0 stay, then N, NE, E, SE, S, SW, W, NW); the observation and the reward are the steered
    robot's (:mod:`.observations`, :mod:`.rewards`). The episode terminates when the steered
    robot enters the goal region, and is truncated at the step limit: the followers cannot
    finish the task for it.
``control="swarm"``
    One centralised controller moves every robot: action ``MultiDiscrete([9] * n)``; the
    observation holds every robot's, stacked (``window`` ``(n, C, S, S)`` and ``vector``
    ``(n, 4)``, or ``(n, C * S * S + 4)`` flat); the reward is the sum of the robots'. It
    terminates as ``terminate`` says (``each``: once every robot has arrived and is parked).
    In a voxel world the only control: ``MultiDiscrete([27] * n)``, windows
    ``(n, C, S, S, S)`` and vectors ``(n, 6)``.

``info`` holds ``outcome`` (int8 codes ``(n,)``: 0 stayed, 1 moved, 2 blocked by a rule, 3 by
a robot), ``leader``, ``steered`` (the steered robot; ``control="leader"``) and ``arrived``
(robots in the goal region so far); at the end of an episode also ``episode``, its figures
(:meth:`~swarmpath.env.core.SwarmCore.metrics`), and with ``control="leader"`` ``success``,
whether the steered robot arrived.
"""

from __future__ import annotations

from typing import ClassVar

import gymnasium
import numpy as np
from gymnasium import spaces

from ..errors import InputError
from .core import make_core
from .observations import observation_shapes, observation_space, observe_all
from .options import EnvOptions
from .parallel import with_max_cycles
from .policies import PSOPolicy
from .rendered import Rendered

ENV_ID = "swarmpath/Swarm-v0"
CONTROLS = ("leader", "swarm")


class SwarmGymEnv(Rendered, gymnasium.Env):
    """The swarm as one Gymnasium agent (module docstring)."""

    metadata: ClassVar[dict] = {"render_modes": ["rgb_array", "human"], "render_fps": 10}

    def __init__(self, control: str = "leader", render_mode: str | None = None, **kwargs):
        if control not in CONTROLS:
            raise InputError(f"must be one of {', '.join(CONTROLS)}, got {control!r}", field="control")
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise InputError(f"must be rgb_array, human or None, got {render_mode!r}", field="render_mode")
        self.env_options = EnvOptions.from_kwargs(**with_max_cycles(kwargs))
        if control == "leader" and (self.env_options.task != "swarm" or self.env_options.terminate != "each"):
            raise InputError("the leader view steers one robot of the swarm task, whose followers are parked "
                             "on arrival: leave task and terminate unset", field="control")
        self.control = control
        self.render_mode = render_mode
        self.core = make_core(self.env_options)
        o = self.env_options
        dims = self.core.dims
        if dims != 2 and (control == "leader" or render_mode is not None):
            raise InputError("a voxel world takes control='swarm' (the PSO followers of the leader view run on 2D "
                             "worlds) and no render_mode", field="control" if control == "leader" else "render_mode")
        n = o.robots
        actions = len(self.core.moves)
        one = observation_space(o.view, o.observation, dims)
        if control == "leader":
            self.observation_space = one
            self.action_space = spaces.Discrete(actions)
        else:
            shape, k = observation_shapes(o.view, dims)
            if o.observation == "dict":
                self.observation_space = spaces.Dict({
                    "window": spaces.Box(-1.0, 1.0, (n, *shape), np.float32),
                    "vector": spaces.Box(-1.0, 1.0, (n, k), np.float32)})
            else:
                self.observation_space = spaces.Box(-1.0, 1.0, (n, int(np.prod(shape)) + k), np.float32)
            self.action_space = spaces.MultiDiscrete(np.full(n, actions))
        self._policy: PSOPolicy | None = None

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        episode = int(seed) if seed is not None else int(self.np_random.integers(2**31))
        self.core.reset(episode)
        if self.control == "leader":
            self._policy = PSOPolicy(seed=episode)
            self._policy.reset(self.core)
            self.steered = int(self.core.leader)
        self._rendered_reset()
        return self._obs(), self._info(np.zeros(self.core.n, dtype=np.int8))

    def step(self, action):
        core = self.core
        if self.control == "leader":
            steered = self.steered
            actions = self._policy.actions(core)
            actions[steered] = int(action)
            res = core.step(actions)
            reward = float(res.rewards[steered])
            terminated = bool(core.arrived[steered])
            truncated = bool(core.t >= core.step_limit) and not terminated
        else:
            res = core.step(np.asarray(action, dtype=np.int64))
            reward = float(res.rewards.sum())
            if self.env_options.terminate == "each":  # the episode ends when every robot is parked
                terminated = bool(core.arrived.all() and not core.active.any())
            else:
                terminated = bool(res.terminated.any())
            truncated = bool(res.truncated.any()) and not terminated
        self._rendered_step()
        info = self._info(res.outcome)
        if terminated or truncated:
            info["episode"] = core.metrics()
            if self.control == "leader":
                info["success"] = terminated
        return self._obs(), reward, terminated, truncated, info

    def _obs(self):
        win, vec = observe_all(self.core)
        if self.control == "leader":
            i = self.steered
            if self.env_options.observation == "dict":
                return {"window": win[i].copy(), "vector": vec[i].copy()}
            return np.concatenate([win[i].reshape(-1), vec[i]])
        if self.env_options.observation == "dict":
            return {"window": win, "vector": vec}
        return np.concatenate([win.reshape(len(win), -1), vec], axis=1)

    def _info(self, outcome: np.ndarray) -> dict:
        info = {"outcome": outcome.copy(), "leader": int(self.core.leader), "arrived": int(self.core.arrived.sum())}
        if self.control == "leader":
            info["steered"] = self.steered
        return info


def register() -> None:
    """Register ``"swarmpath/Swarm-v0"`` with Gymnasium (once; importing :mod:`swarmpath.env` does it)."""
    if ENV_ID not in gymnasium.registry:
        gymnasium.register(id=ENV_ID, entry_point="swarmpath.env.gym:SwarmGymEnv", disable_env_checker=False)
