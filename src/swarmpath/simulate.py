"""The one simulation loop: step the swarm, record, stop at the goal or the step limit.

Every swarm planner runs through :func:`simulate`. What is recorded is bounded
and chosen by :class:`Recording`: every frame (``all``), none (``none``), every
K-th (``every:K``) or only the leader (``leader``). The leaders' trail, the
leader index and the mask of visited cells are always kept: they are what the
path retrace needs.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from typing import Callable

import numpy as np

from .errors import InputError
from .swarm import Arena2D, SwarmParams, SwarmState, leader_of, step


@dataclass(frozen=True)
class Recording:
    """Which frames of robot positions to keep: ``all``, ``leader``, ``none`` or ``every:K``."""

    mode: str = "all"
    every: int = 1

    @classmethod
    def parse(cls, text: str) -> "Recording":
        text = text.strip().lower()
        if text in ("all", "leader", "none"):
            return cls(text, 1)
        m = re.fullmatch(r"every:(\d+)", text)
        if m and int(m.group(1)) >= 1:
            return cls("every", int(m.group(1)))
        raise InputError(f"must be all, leader, none or every:K with K >= 1, got {text!r}", field="record")

    def __str__(self) -> str:
        return f"every:{self.every}" if self.mode == "every" else self.mode

    def keeps(self, k: int, last: bool) -> bool:
        if self.mode == "all":
            return True
        if self.mode == "every":
            return k % self.every == 0 or last
        return False


@dataclass(frozen=True, eq=False)
class Simulation:
    """What a run of the swarm produced."""

    reason: str  # "goal" or "step_limit"
    steps: int
    trail: np.ndarray  # (steps + 1, 2) leader cell at each step
    leader: np.ndarray  # (steps + 1,) leader index at each step
    visited: np.ndarray  # (H, W) bool
    frames: np.ndarray | None  # (F, n, 2) recorded positions
    frame_steps: np.ndarray  # (F,) step of each frame
    final: SwarmState


StepFn = Callable[[SwarmState, Arena2D, SwarmParams, np.random.Generator, np.ndarray], SwarmState]


def simulate(
    world: Arena2D,
    state: SwarmState,
    params: SwarmParams,
    rng: np.random.Generator,
    *,
    step_limit: int,
    at_goal: Callable[[np.ndarray], bool],
    recording: Recording = Recording(),
    progress: Callable[[int], None] | None = None,
    on_step: Callable[[SwarmState], None] | None = None,
    step_fn: StepFn = step,
) -> Simulation:
    """Step the swarm until the leader satisfies ``at_goal(cell)`` or ``step_limit`` steps.

    ``progress(k)`` is called every few steps; ``on_step(state)`` after every step.
    """
    h, w = world.shape
    n = len(state.positions)
    occupancy = np.full((h, w), -1, dtype=np.int32)
    occupancy[state.positions[:, 1], state.positions[:, 0]] = np.arange(n, dtype=np.int32)
    visited = np.zeros((h, w), dtype=bool)
    visited[state.positions[:, 1], state.positions[:, 0]] = True
    trail = [state.positions[state.leader].copy()]
    leaders = [state.leader]
    frames, frame_steps = [], []
    if recording.keeps(0, False):
        frames.append(state.positions.copy())
        frame_steps.append(0)
    reason = "goal" if at_goal(trail[0]) else "step_limit"
    k = 0
    while reason != "goal" and k < step_limit:
        state = step_fn(state, world, params, rng, occupancy)
        k += 1
        pos = state.positions
        visited[pos[:, 1], pos[:, 0]] = True
        lead = leader_of(world.power[pos[:, 1], pos[:, 0]], pos, world.goal_cell)
        trail.append(pos[lead].copy())
        leaders.append(lead)
        done = at_goal(pos[lead])
        if done:
            reason = "goal"
        if recording.keeps(k, done or k == step_limit):
            frames.append(pos.copy())
            frame_steps.append(k)
        if on_step is not None:
            on_step(state)
        if progress is not None and (k % 64 == 0 or done):
            progress(k)
    if recording.mode == "leader":
        frames = []
    return Simulation(
        reason=reason,
        steps=k,
        trail=np.asarray(trail, dtype=np.int64).reshape(-1, 2),
        leader=np.asarray(leaders, dtype=np.int64),
        visited=visited,
        frames=np.asarray(frames, dtype=np.int32).reshape(-1, n, 2) if frames else None,
        frame_steps=np.asarray(frame_steps, dtype=np.int64),
        final=state,
    )
