"""The planner protocol shared by every planner, and the result they return.

A planner (as in OMPL) is kept apart from the problem it solves and from the
result: :class:`Planner` is a name and ``plan(problem, rng) -> PlanResult``.
:class:`PlanResult` carries what every planner has (status, reason, path,
start, end, parameters, timings) and, for planners whose agents move on the
grid, an :class:`AgentRecord` (the leader's trail, the leader index, recorded
frames, the cells visited). What a planner is told while it runs, and may
report back, is :class:`PlanHooks`: which frames to keep, a progress callback,
a per-step callback for live viewers and the run's stop signal.
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field, replace
from typing import Any, Callable, Protocol, runtime_checkable

import numpy as np

from ..cells import octile_length
from ..problem import Problem
from ..stop import NEVER, Stop
from ..swarm.simulate import Recording

#: The result statuses: reached the goal; stopped elsewhere with a valid path; found nothing.
SOLVED, APPROXIMATE, FAILED = "solved", "approximate", "failed"
STATUSES = (SOLVED, APPROXIMATE, FAILED)


@dataclass(frozen=True)
class AgentFrame:
    """The agents after one step, as a live viewer sees them.

    Attributes
    ----------
    step : int
        Steps done so far (0 before the first).
    positions : int array ``(n, 2)``
        Every agent's cell ``(x, y)``.
    leader : int
        Index of the leading agent (the one whose cell the trail records).
    known_at : int32 array ``(H, W)`` or None
        Local planning with sensing: the step at which each cell became known, -1 not yet
        (a read-only view that the planner keeps updating; the cells known before ``step``
        are settled). None: full knowledge.
    movers : int array ``(m, 2)`` or None
        Local planning: the cells the moving obstacles cover now (None: no movers).
    layers : dict of str to float array ``(H, W)``, or None
        The grids the planner is building, by name, as :attr:`PlanResult.layers` names them
        (``expanded``: the cells its search has expanded, NaN elsewhere; ``pheromone``...):
        what it has explored so far. Arrays the planner may keep updating; a viewer copies
        what it keeps. None: the planner reports none.
    """

    step: int
    positions: np.ndarray
    leader: int = 0
    known_at: np.ndarray | None = None
    movers: np.ndarray | None = None
    layers: dict[str, np.ndarray] | None = None

    @classmethod
    def local(cls, step: int, positions: np.ndarray, leader: int, world,
              layers: dict[str, np.ndarray] | None = None) -> "AgentFrame":
        """The frame of a local planner after ``step``: the agents' cells (copied), what its
        :class:`~swarmpath.sensing.world.LocalWorld` ``world`` knows (with sensing), the
        cells its movers cover now and the planner's ``layers``; what the web app draws live
        as the fog, the movers and the search."""
        movers = np.concatenate(world.movers.footprints()) if world.movers is not None else None
        known = world.known_at if world.sensor is not None else None
        return cls(int(step), np.array(positions, copy=True), int(leader), known_at=known, movers=movers,
                   layers=layers)


@dataclass(frozen=True)
class PlanHooks:
    """What a front end asks of a run: frames to keep, progress, live steps.

    Attributes
    ----------
    recording : Recording
        Which frames of the agents' positions to keep (planners whose agents move).
    progress : callable or None
        ``progress(done, total)``: steps or iterations done out of the budget.
    on_step : callable or None
        ``on_step(frame)`` with an :class:`AgentFrame` after every step of
        moving agents; it may raise to stop the run (the exception propagates).
    stop : Stop
        The run's stop signal (cancel, time limit): every planner calls its
        ``check()`` between bounded chunks of work, well under a second apart,
        which raises :class:`~swarmpath.errors.Stopped` (:data:`~swarmpath.stop.NEVER`:
        no stop).
    """

    recording: Recording = field(default_factory=Recording)
    progress: Callable[[int, int], None] | None = None
    on_step: Callable[[AgentFrame], None] | None = None
    stop: Stop = NEVER


@dataclass(frozen=True, eq=False)
class AgentRecord:
    """What agents that move on the grid did, step by step.

    Attributes
    ----------
    trail : int array ``(steps + 1, dims)``
        The leading agent's cell at each step.
    leader : int array ``(steps + 1,)``
        The leading agent's index at each step.
    robots : int
        Number of agents.
    frames : int array ``(F, robots, dims)`` or None
        Recorded positions; ``frame_steps`` ``(F,)`` says at which steps.
    frame_steps : int array ``(F,)``
    visited : bool array over the grid or None
        The cells some agent stood on.
    known_at : int32 array over the grid or None
        Local planning: the step at which each cell became known to the agents, -1 never.
    movers : int array ``(steps + 1, K, 2)`` or None
        Local planning: the cell of each of ``K`` moving obstacles at every step.
    """

    trail: np.ndarray
    leader: np.ndarray
    robots: int
    frames: np.ndarray | None = None
    frame_steps: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.int64))
    visited: np.ndarray | None = None
    known_at: np.ndarray | None = None
    movers: np.ndarray | None = None

    @property
    def steps(self) -> int:
        return len(self.trail) - 1

    @classmethod
    def of(cls, sim, robots: int) -> "AgentRecord":
        """The record of a swarm's run (a :class:`~swarmpath.swarm.simulate.Simulation`) of ``robots``."""
        return cls(trail=sim.trail, leader=sim.leader, robots=int(robots), frames=sim.frames,
                   frame_steps=sim.frame_steps, visited=sim.visited)

    @classmethod
    def walk(cls, path: np.ndarray, recording: Recording = Recording()) -> "AgentRecord":
        """One robot walking ``path`` ``(k, dims)``, one cell a step: the record of a path planner."""
        cells = np.asarray(path, dtype=np.int64)
        cells = cells.reshape(-1, cells.shape[-1] if cells.ndim == 2 else 2)
        k = len(cells) - 1
        if recording.mode == "all":  # the steps recording.keeps keeps, without a call a step
            keep = np.arange(k + 1)
        elif recording.mode == "every":
            keep = np.unique(np.append(np.arange(0, k + 1, recording.every), k))
        else:
            keep = np.zeros(0, dtype=np.int64)
        frames = cells[keep].astype(np.int32).reshape(-1, 1, cells.shape[1]) if len(keep) else None
        visited = None
        return cls(trail=cells.copy(), leader=np.zeros(len(cells), dtype=np.int64), robots=1, frames=frames,
                   frame_steps=np.asarray(keep, dtype=np.int64), visited=visited)


class Later:
    """A value made when it is first read: ``make()``, called once, for a grid a planner can build
    from what it keeps but that few callers read (a search's footprint). A :class:`Layers` entry
    or :attr:`PlanResult.explored` may be given as one; reading them gives the value."""

    __slots__ = ("make", "_value")

    def __init__(self, make: Callable[[], Any]):
        self.make = make

    def get(self):
        """The value (made on the first call)."""
        try:
            return self._value
        except AttributeError:
            self._value = self.make()
            return self._value


class Layers(Mapping):
    """A planner's grids by name (:attr:`PlanResult.layers`): a read-only mapping whose values may
    be given as :class:`Later`, each made the first time it is read and then kept."""

    def __init__(self, grids: Mapping[str, Any]):
        self._grids = dict(grids)

    def __getitem__(self, name: str):
        value = self._grids[name]
        return value.get() if isinstance(value, Later) else value

    def __iter__(self) -> Iterator[str]:
        return iter(self._grids)

    def __len__(self) -> int:
        return len(self._grids)

    def __repr__(self) -> str:
        return f"Layers({sorted(self._grids)})"


class _Made:
    """The :attr:`PlanResult.explored` field: a :class:`Later` given for it is made on first read."""

    def __set_name__(self, owner, name: str) -> None:
        self.slot = "_" + name

    def __get__(self, obj, owner=None):
        if obj is None:
            return None  # the field's default
        value = obj.__dict__[self.slot]
        return value.get() if isinstance(value, Later) else value

    def __set__(self, obj, value) -> None:
        obj.__dict__[self.slot] = value


@dataclass(frozen=True, eq=False)
class PlanResult:
    """What a planner returns.

    Attributes
    ----------
    planner : str
        The registered name of the planner.
    status : str
        ``solved`` (reached the goal), ``approximate`` (stopped elsewhere with a
        valid path) or ``failed`` (no path; ``path`` holds at most the start).
    reason : str
        Why it stopped: ``goal``, ``step_limit``, ``unreachable``, ``budget``, ...
    path : int array ``(k, dims)``
        Cells ``(x, y)`` or voxels ``(x, y, z)`` from the start to where the planner ended.
    start, end : tuple of int
        First and last cell of the path.
    parameters : dict
        Every option used, JSON-ready.
    timings : dict
        Seconds spent, by phase (``plan_s`` at least), JSON-ready.
    agents : AgentRecord or None
        The agents' motion, for planners whose agents move on the grid.
    layers : mapping of str to array over the grid
        Grids the planner built, by name (``power`` for a potential field,
        ``pheromone`` for an ant colony...): a dict, or :class:`Layers` when some are made
        only when read.
    stats : dict
        Planner-specific figures, JSON-ready (``iterations``, ``evaluations``,
        ``history``: the best length per iteration...).
    summary : dict
        Keys the planner adds to the top level of ``result.json``, JSON-ready.
    explored : int array over the grid or None
        The order of the planner's search: the rank (1, 2, ...) in which it expanded each
        cell, 0 for a cell it never expanded; what a viewer replays to show the search
        spreading. None: the planner does not say. A planner may give it as a :class:`Later`,
        made when first read.
    """

    planner: str
    status: str
    reason: str
    path: np.ndarray
    start: tuple[int, ...]
    end: tuple[int, ...]
    parameters: dict[str, Any] = field(default_factory=dict)
    timings: dict[str, float] = field(default_factory=dict)
    agents: AgentRecord | None = None
    layers: Mapping[str, np.ndarray] = field(default_factory=dict)
    stats: dict[str, Any] = field(default_factory=dict)
    summary: dict[str, Any] = field(default_factory=dict)
    explored: np.ndarray | None = _Made()

    def __post_init__(self) -> None:
        if self.status not in STATUSES:
            raise ValueError(f"status must be one of {', '.join(STATUSES)}, got {self.status!r}")
        object.__setattr__(self, "start", tuple(int(v) for v in self.start))
        object.__setattr__(self, "end", tuple(int(v) for v in self.end))
        object.__setattr__(self, "path", np.asarray(self.path, dtype=np.int64).reshape(-1, len(self.start)))

    @property
    def success(self) -> bool:
        return self.status == SOLVED

    @property
    def dims(self) -> int:
        """The dimension of the grid planned on: 2 or 3."""
        return len(self.start)

    @property
    def path_length(self) -> float:
        return octile_length(self.path)

    def with_walk(self, recording: Recording = Recording()) -> "PlanResult":
        """This result with an agent record: its own, or one robot walking the path."""
        if self.agents is not None:
            return self
        return replace(self, agents=AgentRecord.walk(self.path, recording),
                       explored=self.__dict__["_explored"])  # as given: a Later stays one

    # the agent record's fields, as the result of a swarm planner has them
    @property
    def steps(self) -> int:
        return self.agents.steps if self.agents is not None else max(len(self.path) - 1, 0)

    @property
    def trail(self) -> np.ndarray:
        return self.agents.trail if self.agents is not None else np.asarray(self.path)

    @property
    def leader(self) -> np.ndarray:
        return self.agents.leader if self.agents is not None else np.zeros(len(self.path), dtype=np.int64)

    @property
    def robots(self) -> int:
        return self.agents.robots if self.agents is not None else 1

    @property
    def frames(self) -> np.ndarray | None:
        return self.agents.frames if self.agents is not None else None

    @property
    def frame_steps(self) -> np.ndarray:
        return self.agents.frame_steps if self.agents is not None else np.zeros(0, dtype=np.int64)

    @property
    def visited(self) -> np.ndarray | None:
        return self.agents.visited if self.agents is not None else None

    @property
    def power(self) -> np.ndarray | None:
        return self.layers.get("power")


@runtime_checkable
class Planner(Protocol):
    """A planner: a name and ``plan(problem, rng) -> PlanResult``."""

    name: str

    def plan(self, problem: Problem, rng: np.random.Generator) -> PlanResult: ...


def failed(planner: str, problem: Problem, reason: str, parameters: dict | None = None, **extra) -> PlanResult:
    """The result of a planner that found no path: the path is the start cell alone."""
    start = tuple(int(v) for v in problem.start_point)
    return PlanResult(planner=planner, status=FAILED, reason=reason, path=np.array([start], dtype=np.int64),
                      start=start, end=start, parameters=dict(parameters or {}), **extra)
