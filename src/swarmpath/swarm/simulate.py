"""The one simulation loop: step the swarm, record, stop at the goal or the step limit.

Every swarm planner runs through :func:`simulate`. What is recorded is bounded
and chosen by :class:`Recording`: every frame (``all``), none (``none``), every
K-th (``every:K``) or only the leader (``leader``). The leaders' trail, the
leader index and the mask of visited cells are always kept: they are what the
path retrace needs. Memory is ``O(H W + n + steps)`` plus the recorded frames.

Three engines run the same loop. ``reference`` calls :func:`swarmpath.swarm.step`
(:mod:`swarmpath.swarm.reference`: vectorised numpy, written to be obviously correct) once per step;
``table`` the compiled step of any dimension (:mod:`swarmpath.swarm.table_engine`, the one the 3D
swarm runs on) once per step.
``fast`` (the default) runs blocks of steps in the compiled kernel of
:mod:`swarmpath.swarm.fast` (kernels in :mod:`swarmpath.kernels.swarm_step`), which gives the same trajectories bit for bit; it calls
back into Python only at block ends: for ``progress`` (every 64 steps), for
``on_step`` (every step, so a block is one step), when the frame buffer is
full, and when the leader stands on a cell whose ``at_goal`` is not known yet
(``at_goal`` is asked once per cell; pass ``goal_mask`` to answer for every cell
at once).
"""

from __future__ import annotations

import re
import time
from dataclasses import dataclass
from typing import Callable

import numpy as np

from ..errors import InputError
from ..stop import NEVER, Chunks, Stop
from .fast import ASK_GOAL, GOAL, FastSwarm
from .params import SwarmParams
from .reference import step
from .state import Arena2D, SwarmState, leader_of
from .table import TableWorld, draws, table_step
from .table_engine import TableEngine

ENGINES = ("fast", "table", "reference")
DEFAULT_ENGINE = "fast"
#: Largest number of steps the fast engine runs between two returns to Python.
BLOCK_STEPS = 4096
#: Bytes of frames the fast engine buffers between two returns to Python.
FRAME_BUFFER_BYTES = 64 << 20


@dataclass(frozen=True)
class Recording:
    """Which frames of robot positions to keep: ``all``, ``leader``, ``none`` or ``every:K``;
    ``max_bytes`` (0: no cap) is the memory the kept frames may take (:meth:`account`)."""

    mode: str = "all"
    every: int = 1
    max_bytes: int = 0

    def account(self, kept_bytes: int, step: int) -> None:
        """Stop the run with an :class:`~swarmpath.errors.InputError` naming ``record`` once the kept
        frames take more than ``max_bytes``."""
        if self.max_bytes and kept_bytes > self.max_bytes:
            raise InputError(f"the recorded frames passed the memory cap of {self.max_bytes / 2**20:.3g} MiB at "
                             f"step {step}; record fewer frames (every:K, leader or none)", field="record")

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
    trail: np.ndarray  # (steps + 1, dim) leader cell at each step
    leader: np.ndarray  # (steps + 1,) leader index at each step
    visited: np.ndarray  # (H, W) or (Z, Y, X) bool
    frames: np.ndarray | None  # (F, n, dim) recorded positions
    frame_steps: np.ndarray  # (F,) step of each frame
    final: SwarmState


StepFn = Callable[[SwarmState, Arena2D, SwarmParams, np.random.Generator, np.ndarray], SwarmState]


def check_engine(engine: str, allowed: tuple[str, ...] = ENGINES, where: str = "") -> str:
    """``engine`` if it names one of the ``allowed`` engines, else :class:`~swarmpath.errors.InputError`
    (``where``, if given, says what runs on only those: "with sensing or movers")."""
    if engine not in allowed:
        raise InputError(f"must be one of {', '.join(allowed)}{' ' + where if where else ''}, got {engine!r}",
                         field="engine")
    return engine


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
    step_fn: StepFn | None = None,
    engine: str = DEFAULT_ENGINE,
    goal_mask: np.ndarray | None = None,
    stop: Stop = NEVER,
) -> Simulation:
    """Step the swarm until the leader satisfies ``at_goal(cell)`` or ``step_limit`` steps.

    Parameters
    ----------
    world, state, params, rng
        The arena, the start state, the PSO parameters and the random stream.
    step_limit : int
        Largest number of steps.
    at_goal : callable
        ``at_goal(cell)`` for a cell ``(x, y)``: True stops the run.
    recording : Recording
        Which frames of positions to keep.
    progress : callable, optional
        ``progress(k)`` every 64 steps and at the goal.
    on_step : callable, optional
        ``on_step(state)`` after every step.
    step_fn : callable, optional
        A step function with the signature of :func:`swarmpath.swarm.step`; when
        given, the plain Python loop calls it (``engine`` is then ignored).
    engine : {"fast", "table", "reference"}
        The compiled 2D engine, the compiled step of any dimension
        (:mod:`swarmpath.swarm.table_engine`, the 3D engine, one call a step) or
        :func:`swarmpath.swarm.step`; the same results.
    goal_mask : bool (H, W), optional
        ``at_goal`` evaluated on every cell, if the caller has it (see
        :meth:`~swarmpath.problem.Problem.goal_mask`); it must agree with ``at_goal``.
    stop : Stop
        Checked between blocks of steps (:mod:`swarmpath.stop`); a block takes a fraction of a second.
    """
    check_engine(engine)
    if isinstance(world, TableWorld):  # any dimension: the step written over the move table
        return _simulate_table(world, state, params, rng, step_limit=step_limit, at_goal=at_goal,
                               recording=recording, on_step=on_step, engine=engine, stop=stop)
    if step_fn is None and engine == "fast":
        return _simulate_fast(world, state, params, rng, step_limit=step_limit, at_goal=at_goal,
                              recording=recording, progress=progress, on_step=on_step, goal_mask=goal_mask,
                              stop=stop)
    n = len(state.positions)
    if step_fn is None and engine == "table":  # the compiled step keeps its own occupancy
        table = TableEngine(TableWorld.of_arena(world), state.positions)

        def advance(st):
            return table.step(st, params, *draws(rng, n, 2))
    else:
        fn = step if step_fn is None else step_fn
        occupancy = np.full(world.shape, -1, dtype=np.int32)
        occupancy[state.positions[:, 1], state.positions[:, 0]] = np.arange(n, dtype=np.int32)

        def advance(st):
            return fn(st, world, params, rng, occupancy)
    return run_steps(world.power, world.goal_cell, state, advance, step_limit=step_limit, at_goal=at_goal,
                     recording=recording, progress=progress, on_step=on_step, stop=stop)


def _simulate_table(world: TableWorld, state: SwarmState, params: SwarmParams, rng: np.random.Generator, *,
                    step_limit: int, at_goal, recording: Recording, on_step, engine: str, stop: Stop) -> Simulation:
    """:func:`simulate` of a :class:`~swarmpath.swarm.table.TableWorld` (a grid or a volume): the
    compiled step of any dimension (``fast``, ``table``), or its plain form (``reference``); both
    draw the same numbers (:func:`~swarmpath.swarm.table.draws`) and give the same run."""
    n, dim = np.shape(state.positions)
    if engine == "reference":
        def advance(st):
            return table_step(st, world, params, *draws(rng, n, dim))
    else:
        fast = TableEngine(world, state.positions)

        def advance(st):
            return fast.step(st, params, *draws(rng, n, dim))
    return run_steps(world.power, world.goal_cell, state, advance, step_limit=step_limit, at_goal=at_goal,
                     recording=recording, on_step=on_step, stop=stop)


def run_steps(power: np.ndarray, goal_cell, state: SwarmState, advance: Callable[[SwarmState], SwarmState], *,
              step_limit: int, at_goal: Callable[[np.ndarray], bool], recording: Recording = Recording(),
              progress: Callable[[int], None] | None = None,
              on_step: Callable[[SwarmState], None] | None = None, stop: Stop = NEVER) -> Simulation:
    """The loop of every engine that steps from Python, on a grid or a volume: ``advance(state)``
    makes one step; the leader of each new state (highest ``power``, ties nearest ``goal_cell``)
    is the trail's next cell; stops as :func:`simulate` does (``stop`` checked every step).
    Cells are ``(x, y)`` or ``(x, y, z)``, ``power`` is indexed by the cell reversed."""
    pos = state.positions
    n, dim = pos.shape

    def index(p):
        return tuple(p[:, a] for a in range(dim - 1, -1, -1))

    visited = np.zeros(power.shape, dtype=bool)
    visited[index(pos)] = True
    trail = [pos[state.leader].copy()]
    leaders = [state.leader]
    frames, frame_steps = [], []
    if recording.keeps(0, False):
        frames.append(pos.copy())
        frame_steps.append(0)
    reason = "goal" if at_goal(trail[0]) else "step_limit"
    k = 0
    while reason != "goal" and k < step_limit:
        stop.check()
        state = advance(state)
        k += 1
        pos = state.positions
        visited[index(pos)] = True
        lead = leader_of(power[index(pos)], pos, goal_cell)
        trail.append(pos[lead].copy())
        leaders.append(lead)
        done = at_goal(pos[lead])
        if done:
            reason = "goal"
        if recording.keeps(k, done or k == step_limit):
            frames.append(pos.copy())
            frame_steps.append(k)
            recording.account(len(frames) * frames[0].nbytes, k)
        if on_step is not None:
            on_step(state)
        if progress is not None and (k % 64 == 0 or done):
            progress(k)
    return Simulation(
        reason=reason,
        steps=k,
        trail=np.asarray(trail, dtype=np.int64).reshape(-1, dim),
        leader=np.asarray(leaders, dtype=np.int64),
        visited=visited,
        frames=np.asarray(frames, dtype=np.int32).reshape(-1, n, dim) if frames else None,
        frame_steps=np.asarray(frame_steps, dtype=np.int64),
        final=state,
    )


def _simulate_fast(world, state, params, rng, *, step_limit, at_goal, recording, progress, on_step, goal_mask,
                   stop=NEVER):
    """:func:`simulate` with :class:`swarmpath.swarm.fast.FastSwarm` (the same loop, in blocks)."""
    h, w = world.shape
    n = len(state.positions)
    pos0 = np.asarray(state.positions)
    visited = np.zeros((h, w), dtype=bool)
    visited[pos0[:, 1], pos0[:, 0]] = True
    if goal_mask is not None:
        if np.shape(goal_mask) != (h, w):
            raise ValueError(f"goal_mask has shape {np.shape(goal_mask)}, the world {(h, w)}")
        goal_status = np.ascontiguousarray(goal_mask, dtype=bool).view(np.int8)
    else:
        goal_status = np.full((h, w), -1, dtype=np.int8)
    trails = [np.asarray(pos0[state.leader], dtype=np.int64).reshape(1, 2)]
    leaders = [np.array([state.leader], dtype=np.int64)]
    frames, frame_steps = [], []
    every = {"all": 1, "every": recording.every}.get(recording.mode, 0)
    if recording.keeps(0, False):
        frames.append(np.asarray(pos0, dtype=np.int32).copy())
        frame_steps.append(np.zeros(1, dtype=np.int64))
    reason = "goal" if at_goal(trails[0][0]) else "step_limit"
    fast = FastSwarm(world, state, params)
    block_cap = 64 if progress is not None else BLOCK_STEPS
    trail_buf = np.zeros((block_cap, 2), dtype=np.int64)
    leader_buf = np.zeros(block_cap, dtype=np.int64)
    frame_cap = 0
    if every:
        frame_cap = max(1, min(block_cap // every + 1, FRAME_BUFFER_BYTES // max(8 * n, 1)))
    frame_buf = np.zeros((frame_cap, n, 2), dtype=np.int32) if every else None
    chunks = Chunks(first=16, cap=block_cap)  # blocks a fraction of a second long between two checks
    k = 0
    while reason != "goal" and k < step_limit:
        stop.check()
        block = min(step_limit - k, block_cap if stop is NEVER else chunks.size)
        if on_step is not None:
            block = 1
        if progress is not None:
            block = min(block, 64 - k % 64)
        t = time.perf_counter()
        steps, status, nf = fast.advance(rng, block, trail=trail_buf, leaders=leader_buf,
                                         goal_status=goal_status, visited=visited,
                                         frames=frame_buf, frame_every=every)
        start = k
        k += steps
        chunks.done(steps, time.perf_counter() - t)
        trails.append(trail_buf[:steps].copy())
        leaders.append(leader_buf[:steps].copy())
        if nf:
            frames.extend(frame_buf[:nf].copy())
            recording.account(len(frames) * frame_buf[0].nbytes, k)
            first = (start // every + 1) * every
            frame_steps.append(np.arange(first, first + every * nf, every, dtype=np.int64))
        if status == GOAL:
            reason = "goal"
        elif status == ASK_GOAL:
            x, y = (int(v) for v in trail_buf[steps - 1])
            hit = bool(at_goal(trail_buf[steps - 1].copy()))
            goal_status[y, x] = 1 if hit else 0
            if hit:
                reason = "goal"
        if on_step is not None:
            on_step(fast.state())
        if progress is not None and (k % 64 == 0 or reason == "goal"):
            progress(k)
    if every and k > 0 and k % every != 0:  # the last step is always kept
        frames.append(fast.pos.astype(np.int32))
        frame_steps.append(np.array([k], dtype=np.int64))
    final = fast.state() if k > 0 else state
    return Simulation(
        reason=reason,
        steps=k,
        trail=np.concatenate(trails).reshape(-1, 2),
        leader=np.concatenate(leaders),
        visited=visited,
        frames=np.stack(frames).reshape(-1, n, 2) if frames else None,
        frame_steps=np.concatenate(frame_steps) if frame_steps else np.zeros(0, dtype=np.int64),
        final=final,
    )
