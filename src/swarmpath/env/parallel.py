"""The PettingZoo ``ParallelEnv``: every robot an agent (``robot_0``, ``robot_1``, ...).

>>> from swarmpath.env import parallel_env
>>> env = parallel_env(robots=4, view=3)
>>> obs, infos = env.reset(seed=0)
>>> sorted(obs)[:2], obs["robot_0"]["window"].shape
(['robot_0', 'robot_1'], (5, 7, 7))
>>> obs, rewards, terms, truncs, infos = env.step({a: 0 for a in env.agents})
>>> infos["robot_0"]["outcome"]
'stayed'

Actions are ``Discrete(9)``, indices into :data:`swarmpath.cells.MOVES`: 0 stay, 1 N, 2 NE,
3 E, 4 SE, 5 S, 6 SW, 7 W, 8 NW (clockwise on screen from north; N is towards row 0); in a voxel
world ``Discrete(27)``, indices into :data:`swarmpath.cells.MOVES3`. The
simulator (:class:`~swarmpath.env.core.SwarmCore`) applies the motion rules; a refused move
leaves the robot where it is, ``infos[agent]["outcome"]`` says why (``blocked_rule``: a wall,
the edge, a cut corner, an unsensed cell or a mover; ``blocked_robot``: another robot holds or
claims the cell, or the move would swap or cross) and the reward counts it.

Observations, rewards and terminations: :mod:`.observations`, :mod:`.rewards`,
:class:`~swarmpath.env.options.EnvOptions`; the tasks (``swarm``, ``mapf``, ``lifelong``):
:mod:`.tasks`. ``state()`` is the centralised critic's global state
(:func:`~swarmpath.env.observations.global_state`); ``state_space`` is known before the first
reset. ``infos[agent]`` holds ``outcome``, ``cell`` ``(x, y)``, ``goal`` ``(x, y)`` (tuples), ``arrived``
and ``leader`` (whether the robot is the swarm's leader; robot 0 in the tasks with own goals);
at the step an agent terminates or is truncated, also ``episode``: the episode's figures
(:meth:`~swarmpath.env.core.SwarmCore.metrics`) as they stand at that step, the final ones for
every agent of the step that ends the episode.

The module-level constructors follow PettingZoo's convention: :func:`parallel_env` (this
environment), :func:`raw_env` (the AEC view, :func:`pettingzoo.utils.parallel_to_aec`) and
:func:`env` (the AEC view with PettingZoo's order and bounds checks). With no argument each
gives the default world, a generated ``rooms`` arena of 3 x 3 rooms, a new one every reset;
``max_cycles`` is PettingZoo's name of the step limit ``max_steps``.
"""

from __future__ import annotations

from typing import ClassVar

import numpy as np
from gymnasium import spaces
from pettingzoo import AECEnv, ParallelEnv
from pettingzoo.utils import wrappers
from pettingzoo.utils.conversions import parallel_to_aec_wrapper

from ..errors import InputError

from .core import OUTCOMES, make_core
from .observations import global_state, observation_shapes, observation_space, observe_all, state_space
from .options import EnvOptions
from .rendered import Rendered


#: The outcome names by code, as an object array (one gather names every robot's outcome).
_OUTCOME_NAMES = np.array([OUTCOMES[c] for c in range(len(OUTCOMES))], dtype=object)


class SwarmParallelEnv(Rendered, ParallelEnv):
    """The swarm as a PettingZoo parallel environment (module docstring).

    Parameters
    ----------
    render_mode : {None, "rgb_array", "human"}
    **options
        :class:`~swarmpath.env.options.EnvOptions` (or ``options=EnvOptions(...)``).
    """

    metadata: ClassVar[dict] = {"render_modes": ["rgb_array", "human"], "name": "swarmpath_swarm_v0", "render_fps": 10}

    def __init__(self, render_mode: str | None = None, options: EnvOptions | None = None, **kwargs):
        self.env_options = options if options is not None else EnvOptions.from_kwargs(**with_max_cycles(kwargs))
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise InputError(f"must be one of {', '.join(self.metadata['render_modes'])} or None, got "
                             f"{render_mode!r}", field="render_mode")
        self.render_mode = render_mode
        self.core = make_core(self.env_options)
        if render_mode is not None and self.core.dims != 2:
            raise InputError("drawing a voxel world is not supported; leave render_mode unset", field="render_mode")
        n = self.env_options.robots
        self.possible_agents = [f"robot_{i}" for i in range(n)]
        self.agents: list[str] = []
        self._index = {a: i for i, a in enumerate(self.possible_agents)}
        self._obs_space = observation_space(self.env_options.view, self.env_options.observation, self.core.dims)
        self._act_space = spaces.Discrete(len(self.core.moves))
        shape, k = observation_shapes(self.env_options.view, self.core.dims)
        self._row = int(np.prod(shape)) + k
        self._rng = np.random.default_rng()

    def observation_space(self, agent: str) -> spaces.Space:
        return self._obs_space

    def action_space(self, agent: str) -> spaces.Space:
        return self._act_space

    @property
    def state_space(self) -> spaces.Box:
        return state_space(self.core.map_shape)

    def reset(self, seed: int | None = None, options: dict | None = None):
        """Start an episode. ``seed`` fixes it (the generated arena, the movers); without one the
        episode's seed is drawn from the environment's own stream."""
        if seed is not None:
            self._rng = np.random.default_rng(seed)
            episode = int(seed)
        else:
            episode = int(self._rng.integers(2**31))
        self.core.reset(episode)
        self.agents = list(self.possible_agents)
        self._rendered_reset()
        idx = self._live_indices(self.agents)
        obs = self._observations(self.agents, idx)
        return obs, self._infos(self.agents, idx, np.zeros(self.core.n, dtype=np.int8))

    def step(self, actions: dict):
        core = self.core
        a = np.zeros(core.n, dtype=np.int64)
        if actions:
            index = self._index
            a[np.fromiter(map(index.__getitem__, actions), np.int64, len(actions))] = \
                np.fromiter(actions.values(), np.int64, len(actions))
        live = self.agents
        idx = self._live_indices(live)
        res = core.step(a)
        obs = self._observations(live, idx)
        rewards = dict(zip(live, res.rewards[idx].tolist()))  # idx: a slice or a list
        terms = dict(zip(live, res.terminated[idx].tolist()))
        truncs = dict(zip(live, res.truncated[idx].tolist()))
        infos = self._infos(live, idx, res.outcome)
        if res.terminated.any() or res.truncated.any():
            self.agents = [x for x in live if not (terms[x] or truncs[x])]
            episode = core.metrics()
            for x in live:
                if terms[x] or truncs[x]:
                    infos[x]["episode"] = dict(episode)
        self._rendered_step()
        return obs, rewards, terms, truncs, infos

    def _live_indices(self, agents: list[str]):
        """The robots' indices of ``agents``: a slice of every robot when all are live (robot_i is
        index i; no gather, no copy), else a list."""
        if len(agents) == self.core.n:
            return slice(None)
        return [self._index[x] for x in agents]

    def _observations(self, agents: list[str], idx: list[int] | None = None) -> dict:
        # a new buffer every step: the observations handed out are views of it, never overwritten
        buf = np.empty((self.core.n, self._row), dtype=np.float32)
        win, vec = observe_all(self.core, buf)
        idx = self._live_indices(agents) if idx is None else idx
        # views of the buffer, one a robot (no copy of the live robots' rows)
        rows, wins, vecs = list(buf), list(win), list(vec)
        if not isinstance(idx, slice):
            rows, wins, vecs = ([x[i] for i in idx] for x in (rows, wins, vecs))
        if self.env_options.observation == "flat":
            return dict(zip(agents, rows))
        return {a: {"window": w, "vector": v} for a, w, v in zip(agents, wins, vecs)}

    def _infos(self, agents: list[str], idx: list[int], outcome: np.ndarray) -> dict:
        core = self.core
        # cells as tuples: per-agent lists would be containers the garbage collector tracks, and
        # its collections cost as much as the rest of the step at 256 agents
        pos = list(zip(*core.positions[idx].T.tolist()))
        names = _OUTCOME_NAMES[outcome[idx]].tolist()
        arrived = core.arrived[idx].tolist()
        lead = self.possible_agents[core.leader]
        goals = list(zip(*core.goals[idx].T.tolist()))
        return {a: {"outcome": o, "cell": c, "goal": g, "arrived": r, "leader": a == lead}
                for a, o, c, g, r in zip(agents, names, pos, goals, arrived)}

    def state(self) -> np.ndarray:
        return global_state(self.core)


def with_max_cycles(kwargs: dict) -> dict:
    """``kwargs`` with PettingZoo's ``max_cycles`` given as ``max_steps`` (one of the two, not both)."""
    if "max_cycles" not in kwargs:
        return kwargs
    kwargs = dict(kwargs)
    cycles = kwargs.pop("max_cycles")
    if kwargs.get("max_steps") is not None:
        raise InputError("is the step limit max_steps under PettingZoo's name: give one of the two",
                         field="max_cycles")
    kwargs["max_steps"] = cycles
    return kwargs


def parallel_env(**options) -> SwarmParallelEnv:
    """A :class:`SwarmParallelEnv` of ``options`` (:class:`~swarmpath.env.options.EnvOptions`,
    ``render_mode`` and ``max_cycles``, the step limit)."""
    return SwarmParallelEnv(**options)


def raw_env(**options) -> AECEnv:
    """The AEC view of :func:`parallel_env` ``(**options)``: agents act in turn, the simulator
    steps once all live agents have chosen (:func:`pettingzoo.utils.parallel_to_aec`)."""
    return parallel_to_aec_wrapper(parallel_env(**options))


def env(**options) -> AECEnv:
    """:func:`raw_env` with PettingZoo's checks of order (no step before reset) and of the
    actions' bounds."""
    return wrappers.OrderEnforcingWrapper(wrappers.AssertOutOfBoundsWrapper(raw_env(**options)))
