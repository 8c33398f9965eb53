"""The planner protocol shared by every planner, and the result they return."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Protocol, runtime_checkable

import numpy as np

from ..problem import Problem

SOLVED, APPROXIMATE, FAILED = "solved", "approximate", "failed"


@dataclass(frozen=True, eq=False)
class PlanResult:
    """What a planner returns.

    Attributes
    ----------
    planner : str
        The registered name of the planner.
    status : str
        ``solved`` (reached the goal), ``approximate`` (stopped elsewhere with a
        valid path) or ``failed``.
    reason : str
        Why it stopped: ``goal``, ``step_limit``, ...
    steps : int
        Time steps simulated.
    path : int array ``(k, 2)``
        Cells from the start to where the planner ended.
    start, end : tuple of int
        First and last cell of the path.
    trail : int array ``(steps + 1, 2)``
        The momentary leader's cell at each step.
    leader : int array ``(steps + 1,)``
        The leader's index at each step.
    frames : int array ``(F, n, 2)`` or None
        Recorded robot positions; ``frame_steps`` ``(F,)`` says at which steps.
    power : float array ``(H, W)``
        The power matrix the planner used (None if it used none).
    parameters : dict
        Every parameter used, JSON-ready.
    """

    planner: str
    status: str
    reason: str
    steps: int
    path: np.ndarray
    start: tuple[int, int]
    end: tuple[int, int]
    trail: np.ndarray
    leader: np.ndarray
    robots: int
    frames: np.ndarray | None = None
    frame_steps: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.int64))
    power: np.ndarray | None = None
    visited: np.ndarray | None = None
    parameters: dict[str, Any] = field(default_factory=dict)

    @property
    def success(self) -> bool:
        return self.status == SOLVED

    @property
    def path_length(self) -> float:
        from ..cells import octile_length

        return octile_length(self.path)


@runtime_checkable
class Planner(Protocol):
    """A planner: a name and ``plan(problem, rng) -> PlanResult``."""

    name: str

    def plan(self, problem: Problem, rng: np.random.Generator) -> PlanResult: ...
