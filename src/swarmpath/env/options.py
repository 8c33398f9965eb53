"""The options of the environments, validated once (:class:`EnvOptions`, :class:`RewardWeights`).

Every option is checked on construction; a bad one raises
:class:`~swarmpath.errors.InputError` naming the option and what is allowed.
"""

from __future__ import annotations

import inspect
import math
import os
from dataclasses import dataclass, fields
from dataclasses import field as dc_field
from typing import Any

import numpy as np

from ..errors import InputError
from ..fields import FIELDS
from ..run_options import ProblemOptions, parse_run_options
from ..sensing.sensors import SENSOR_MODELS
from ..world.generate import GENERATORS
from ..world.generate import VOXEL_FAMILIES
from .tasks import OWN_GOALS, TASKS

#: How episodes end for the robots (see :class:`EnvOptions`); ``never`` is the ``lifelong`` task's.
TERMINATIONS = ("each", "all", "leader", "never")
#: The generated families' sizes when ``family_size`` is not given: small arenas (about 20 to 50 cells a side).
DEFAULT_SIZES = {"rooms": {"rooms_x": 3, "rooms_y": 3, "room": 7}, "maze": {"cells": 6}, "cavity": {"size": 32},
                 "wall_gap": {"size": 32}, "rings": {"size": 33}, "comb": {},
                 **{f: {"n": 16} for f in VOXEL_FAMILIES}}
#: How observations are laid out (see :mod:`swarmpath.env.observations`).
LAYOUTS = ("dict", "flat")


def _number(value, name: str, *, low: float = 0.0) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)) or not (
            math.isfinite(value) and value >= low):
        raise InputError(f"must be a finite number >= {low:g}, got {value!r}", field=name)
    return float(value)


def _run_option(value, name: str, as_name: str | None = None):
    """``value`` checked against the bounds every front end shares (:mod:`swarmpath.run_options`);
    ``as_name`` is the run option whose bounds apply when the environment calls it otherwise."""
    if isinstance(value, bool):
        raise InputError(f"must be a number, got {value!r}", field=name)
    key = as_name or name
    checked = parse_run_options({key: value}, cls=ProblemOptions, label=lambda _: name)
    return getattr(checked, key)


def _integer(value, name: str, low: int, high: int) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or not low <= value <= high:
        raise InputError(f"must be an integer {low}..{high}, got {value!r}", field=name)
    return int(value)


@dataclass(frozen=True)
class RewardWeights:
    """The weights of a robot's reward at one step (:mod:`swarmpath.env.rewards`).

    ``reward = progress * (d(before) - d(after)) + arrival * [arrived now] - step - blocked * [move blocked]``,
    ``d`` the goal distance on the known map, cells. Every weight is >= 0.

    Parameters
    ----------
    progress : float
        Per cell of progress along the known-map distance to the goal.
    arrival : float
        Once, when the robot first enters the goal region.
    step : float
        Every step, until the robot has arrived.
    blocked : float
        Every step the robot's move was blocked (by the map's rules or another robot).
    """

    progress: float = 1.0
    arrival: float = 10.0
    step: float = 0.01
    blocked: float = 0.1

    def __post_init__(self) -> None:
        for f in fields(self):
            object.__setattr__(self, f.name, _number(getattr(self, f.name), f"rewards.{f.name}"))


@dataclass(frozen=True)
class EnvOptions:
    """What an environment simulates.

    Parameters
    ----------
    world : str, path, Arena, Source, bool array ``(Z, Y, X)`` or None
        An arena file or any map :func:`swarmpath.world.sources.load_source` reads (a map needs
        ``start`` and ``goal``; a ``.3dmap``, ``.npy`` volume or 3D arena is a voxel world), a
        blocked volume (a voxel world; needs ``start`` and ``goal``), or None for a generated
        ``family``. In a voxel world the robots have 27 actions (:mod:`swarmpath.env.core`).
    family : str
        With ``world`` None: a family of :data:`swarmpath.world.generate.GENERATORS`, a new arena
        of it at every reset (its seed: the reset's seed, else drawn from the environment's stream).
        The voxel families of :data:`swarmpath.world.generate.VOXEL_FAMILIES` (``cup``,
        ``floors``, ``pillars``, ``blobs``) give a voxel world; their ``family_size`` is ``{"n": side}``.
    family_size : dict or None
        Keyword arguments of the family's generator (e.g. ``{"cells": 6}`` for ``maze``); None:
        :data:`DEFAULT_SIZES`.
    start, goal : (int, int), (int, int, int) or None
        Cells ``(x, y)`` (voxels ``(x, y, z)`` in a voxel world) replacing the zones (required for maps).
    goal_tolerance : float or None
        Cells from the goal cell that count as arrived (None: 5% of the grid diagonal).
    robots : int
        Number of robots, the agents ``robot_0`` ... (1..100000).
    view : int
        ``R``: observations are ``(C, 2R + 1, 2R + 1)`` windows (1..32).
    sensing : float or None
        Robots sense the cells within ``sensing`` cells (None or 0: every robot knows the map).
    sensor_model : {"los", "disc"}
    movers : int
        Random walkers besides the arena's own moving obstacles (>= 0).
    field : {"geodesic", "ring"}
        The power field whose maximum names the leader (the PSO policy climbs it).
    max_steps : int or None
        Truncation: the episode's step limit (None: the problem's default step limit).
    rewards : RewardWeights
    observation : {"dict", "flat"}
        A ``Dict`` of ``window`` and ``vector``, or one flat ``Box`` (window first, C order).
    terminate : {"each", "all", "leader", "never"} or None
        ``each``: a robot terminates when it arrives and is parked there (it stays on its
        cell, takes no action); ``all``: every robot terminates once all have arrived
        (``mapf``: once every robot stands on its goal cell); ``leader`` (``swarm`` only):
        every robot terminates when the leader (the robot on the highest power) is within the
        goal tolerance, the stopping rule of ``swarmpath run``; ``never`` (``lifelong`` only):
        the episode ends at its step limit. None: ``each``, and ``never`` for ``lifelong``.
    task : {"swarm", "mapf", "lifelong"}
        What the robots are asked (:mod:`swarmpath.env.tasks`): ``swarm``, all to the one goal
        region; ``mapf``, each robot from its own start cell to its own goal cell (drawn from the
        reset's seed in the largest free region of the map); ``lifelong``, as ``mapf`` with a new
        goal for a robot that reaches its own. ``mapf`` and ``lifelong`` plan with full
        knowledge of a static map: they take no ``sensing``, ``movers``, ``start``, ``goal``
        or ``goal_tolerance``, and ignore the arena's zones.
    """

    world: Any = None
    family: str = "rooms"
    family_size: dict | None = None
    start: tuple[int, int] | None = None
    goal: tuple[int, int] | None = None
    goal_tolerance: float | None = None
    robots: int = 8
    view: int = 5
    sensing: float | None = None
    sensor_model: str = "los"
    movers: int = 0
    field: str = "geodesic"
    max_steps: int | None = None
    rewards: RewardWeights = dc_field(default_factory=RewardWeights)
    observation: str = "dict"
    terminate: str | None = None
    task: str = "swarm"

    def __post_init__(self) -> None:
        if self.task not in TASKS:
            raise InputError(f"must be one of {', '.join(TASKS)}, got {self.task!r}", field="task")
        if self.family_size is None:
            object.__setattr__(self, "family_size", dict(DEFAULT_SIZES.get(self.family, {})))
        if self.world is None:
            if self.family not in GENERATORS and self.family not in VOXEL_FAMILIES:
                raise InputError(f"must be one of {', '.join((*GENERATORS, *VOXEL_FAMILIES))}, got {self.family!r}",
                                 field="family")
            allowed = (["n"] if self.family in VOXEL_FAMILIES else
                       [p for p in inspect.signature(GENERATORS[self.family]).parameters if p != "seed"])
            if not isinstance(self.family_size, dict) or set(self.family_size) - set(allowed):
                raise InputError(f"must be a dict of the {self.family} generator's sizes ({', '.join(allowed)}), "
                                 f"got {self.family_size!r}", field="family_size")
            if self.family in VOXEL_FAMILIES:
                side = self.family_size.get("n", 16)
                if isinstance(side, bool) or not isinstance(side, (int, np.integer)) or not 12 <= side <= 512:
                    raise InputError(f"n, the side of a {self.family} world, must be an integer 12..512, got "
                                     f"{side!r}", field="family_size")
                object.__setattr__(self, "family_size", {"n": int(side)})
        elif isinstance(self.world, (str, os.PathLike)) and not os.path.exists(self.world):
            raise InputError("no such file", source=str(self.world), field="world")
        for name in ("start", "goal"):
            v = getattr(self, name)
            if v is not None:
                if not (isinstance(v, (tuple, list, np.ndarray)) and len(v) in (2, 3) and all(
                        isinstance(c, (int, np.integer)) and not isinstance(c, bool) for c in v)):
                    raise InputError(f"must be a cell (x, y), or a voxel (x, y, z) in a voxel world, of integers, "
                                     f"got {v!r}", field=name)
                object.__setattr__(self, name, tuple(int(c) for c in v))
        if self.goal_tolerance is not None:
            object.__setattr__(self, "goal_tolerance", _run_option(self.goal_tolerance, "goal_tolerance"))
        object.__setattr__(self, "robots", _integer(self.robots, "robots", 1, 100_000))
        object.__setattr__(self, "view", _integer(self.view, "view", 1, 32))
        if self.sensing is not None and self.sensing != 0:
            object.__setattr__(self, "sensing", _number(_run_option(self.sensing, "sensing"), "sensing", low=1.0))
        else:
            object.__setattr__(self, "sensing", None)
        if self.sensor_model not in SENSOR_MODELS:
            raise InputError(f"must be one of {', '.join(SENSOR_MODELS)}, got {self.sensor_model!r}",
                             field="sensor_model")
        object.__setattr__(self, "movers", _run_option(self.movers, "movers"))
        if self.field not in FIELDS:
            raise InputError(f"must be one of {', '.join(FIELDS)}, got {self.field!r}", field="field")
        if self.max_steps is not None:
            object.__setattr__(self, "max_steps", _run_option(self.max_steps, "max_steps", "steps"))
        if isinstance(self.rewards, dict):
            try:
                object.__setattr__(self, "rewards", RewardWeights(**self.rewards))
            except TypeError:
                raise InputError(f"allowed keys: progress, arrival, step, blocked; got {sorted(self.rewards)}",
                                 field="rewards") from None
        if not isinstance(self.rewards, RewardWeights):
            raise InputError(f"must be RewardWeights or a dict of weights, got {self.rewards!r}", field="rewards")
        if self.observation not in LAYOUTS:
            raise InputError(f"must be one of {', '.join(LAYOUTS)}, got {self.observation!r}", field="observation")
        if self.terminate is None:
            object.__setattr__(self, "terminate", "never" if self.task == "lifelong" else "each")
        allowed = {"swarm": ("each", "all", "leader"), "mapf": ("each", "all"), "lifelong": ("never",)}[self.task]
        if self.terminate not in allowed:
            raise InputError(f"with task {self.task!r} must be one of {', '.join(allowed)}, got {self.terminate!r}",
                             field="terminate")
        if self.task in OWN_GOALS:
            for name in ("start", "goal", "goal_tolerance", "sensing"):
                if getattr(self, name) is not None:
                    raise InputError(f"the {self.task} task draws every robot's start and goal cell and plans with "
                                     f"full knowledge; leave {name} unset", field=name)
            if self.movers:
                raise InputError(f"the {self.task} task runs on a static map; leave movers 0, got {self.movers}",
                                 field="movers")

    @property
    def own_goals(self) -> bool:
        """Whether every robot has its own goal cell (``mapf``, ``lifelong``)."""
        return self.task in OWN_GOALS

    @classmethod
    def from_kwargs(cls, **kwargs) -> EnvOptions:
        """Options from keywords; an unknown keyword is an error naming the allowed ones."""
        names = {f.name for f in fields(cls)}
        bad = sorted(set(kwargs) - names)
        if bad:
            raise InputError(f"unknown option {bad[0]!r}; allowed: {', '.join(sorted(names))}", field=bad[0])
        return cls(**kwargs)
