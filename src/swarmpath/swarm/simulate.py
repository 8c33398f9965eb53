"""The one simulation loop: step the swarm, record, stop at the goal or the step limit.

Every swarm planner runs through :func:`simulate`. What is recorded is bounded
and chosen by :class:`Recording`: every frame (``all``), none (``none``), every
K-th (``every:K``) or only the leader (``leader``). The leaders' trail, the
leader index and the mask of visited cells are always kept: they are what the
path retrace needs. Memory is ``O(H W + n + steps)`` plus the recorded frames.

One loop, :func:`run_engine`, runs every engine: an engine advances the swarm by up
to ``k`` steps per call (:meth:`Engine.advance`), writing the leader's trail, the
visited cells and the frames into the loop's buffers, and stops early when the
leader stands on a goal cell, on a cell whose ``at_goal`` is not known yet
(``at_goal`` is asked once per cell; ``goal_mask`` answers for every cell at
once), or when its own rule ends the run (the sensing swarms: a robot arrived,
the goal is cut off). The loop checks ``stop`` between calls, calls ``progress``
every 64 steps and ``on_step`` after every step (a call is then one step).

The engines of :func:`simulate`:

* ``fast`` (the default, 2D): blocks of steps in the compiled kernel of
  :mod:`swarmpath.swarm.fast` (:mod:`swarmpath.kernels.swarm_step`);
* ``table``: the compiled step of any dimension
  (:mod:`swarmpath.swarm.table_engine`), one call a step; the 3D engine;
* ``reference``: :func:`swarmpath.swarm.table.table_step`, the plain step every
  engine is held to bit for bit.

Engines that step from Python (``table``, ``reference``, the sensing swarms of
:mod:`swarmpath.swarm.local` and :mod:`swarmpath.swarm.local_voxels`) are a
:class:`Stepwise` engine over their one-step function.
"""

from __future__ import annotations

import re
import time
from dataclasses import dataclass
from typing import Callable

import numpy as np

from ..errors import InputError
from ..stop import NEVER, Chunks, Stop
from ..kernels.swarm_state import ASK_GOAL, FRAMES_FULL, GOAL, RAN
from .fast import FastSwarm
from .params import SwarmParams
from .state import Arena2D, SwarmState, leader_of
from .table import TableWorld, draws, table_step
from .table_engine import TableEngine

#: The status of an engine's call that found the goal cut off (the sensing swarms).
UNREACHABLE = 4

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


def check_engine(engine: str, allowed: tuple[str, ...] = ENGINES, where: str = "") -> str:
    """``engine`` if it names one of the ``allowed`` engines, else :class:`~swarmpath.errors.InputError`
    (``where``, if given, says what runs on only those: "with sensing or movers")."""
    if engine not in allowed:
        raise InputError(f"must be one of {', '.join(allowed)}{' ' + where if where else ''}, got {engine!r}",
                         field="engine")
    return engine


def _index(pos: np.ndarray) -> tuple:
    """The index of the cells ``pos`` ``(n, dim)`` into an array of the grid's shape (the cell reversed)."""
    return tuple(pos[:, a] for a in range(pos.shape[1] - 1, -1, -1))


class Stepwise:
    """An engine that steps from Python: ``step_once(rng)`` makes one step and returns the new
    positions ``(n, dim)`` and the leader; :meth:`advance` runs it up to ``k`` times.

    ``arrived()``, if given, ends the run at the goal after a step (a sensing swarm: some robot
    arrived); otherwise the leader's cell is looked up in the loop's ``goal_status``.
    ``unreachable()``, if given, is asked before every step and ends the run when True.
    ``state()`` gives the swarm's state now."""

    def __init__(self, step_once: Callable[[np.random.Generator], tuple[np.ndarray, int]],
                 state: Callable[[], SwarmState], *, arrived: Callable[[], bool] | None = None,
                 unreachable: Callable[[], bool] | None = None):
        self.step_once, self.state = step_once, state
        self.arrived, self.unreachable = arrived, unreachable
        self.steps = 0
        self.pos: np.ndarray | None = None

    #: Steps a call runs at most: one, so that ``stop`` is checked before every step (a step from
    #: Python may take long: the sensing swarms sense and repair their fields in it).
    max_block = 1

    def advance(self, rng: np.random.Generator, max_steps: int, *, trail: np.ndarray, leaders: np.ndarray,
                goal_status: np.ndarray, visited: np.ndarray, frames: np.ndarray | None = None,
                frame_every: int = 0) -> tuple[int, int, int]:
        """As :meth:`swarmpath.swarm.fast.FastSwarm.advance`: ``(steps, status, frames written)``."""
        nf = 0
        for i in range(max_steps):
            if self.unreachable is not None and self.unreachable():
                return i, UNREACHABLE, nf
            pos, lead = self.step_once(rng)
            self.pos = pos
            self.steps += 1
            at = _index(pos)
            visited[at] = True
            trail[i] = pos[lead]
            leaders[i] = lead
            if frame_every and self.steps % frame_every == 0:
                frames[nf] = pos
                nf += 1
            if self.arrived is not None:
                status = GOAL if self.arrived() else RAN
            else:
                known = goal_status[tuple(int(v) for v in pos[lead][::-1])]
                status = GOAL if known == 1 else ASK_GOAL if known < 0 else RAN
            if status == RAN and frames is not None and frame_every and nf == len(frames):
                status = FRAMES_FULL
            if status != RAN:
                return i + 1, status, nf
        return max_steps, RAN, nf


def stepper(world: TableWorld, state: SwarmState, params: SwarmParams, engine: str) -> Stepwise:
    """The :class:`Stepwise` engine of ``world`` from ``state``: the compiled step of any dimension
    (``table``) or :func:`~swarmpath.swarm.table.table_step` (``reference``); both draw the same
    numbers (:func:`~swarmpath.swarm.table.draws`) and give the same run."""
    n, dim = np.shape(state.positions)
    now = {"state": state}
    compiled = TableEngine(world, state.positions) if engine != "reference" else None

    def step_once(rng):
        st = now["state"]
        st = table_step(st, world, params, *draws(rng, n, dim)) if compiled is None else \
            compiled.step(st, params, *draws(rng, n, dim))
        now["state"] = st
        pos = st.positions
        return pos, leader_of(world.power[_index(pos)], pos, world.goal_cell)

    return Stepwise(step_once, lambda: now["state"])


def simulate(
    world: Arena2D | TableWorld,
    state: SwarmState,
    params: SwarmParams,
    rng: np.random.Generator,
    *,
    step_limit: int,
    at_goal: Callable[[np.ndarray], bool],
    recording: Recording = Recording(),
    progress: Callable[[int], None] | None = None,
    on_step: Callable[[SwarmState], None] | None = None,
    engine: str = DEFAULT_ENGINE,
    goal_mask: np.ndarray | None = None,
    stop: Stop = NEVER,
) -> Simulation:
    """Step the swarm until the leader satisfies ``at_goal(cell)`` or ``step_limit`` steps.

    Parameters
    ----------
    world, state, params, rng
        The world (a 2D :class:`~swarmpath.swarm.state.Arena2D`, or a
        :class:`~swarmpath.swarm.table.TableWorld` of a grid or a volume), the start state,
        the PSO parameters and the random stream.
    step_limit : int
        Largest number of steps.
    at_goal : callable
        ``at_goal(cell)`` for a cell ``(x, y)`` or ``(x, y, z)``: True stops the run.
    recording : Recording
        Which frames of positions to keep.
    progress : callable, optional
        ``progress(k)`` every 64 steps and at the goal.
    on_step : callable, optional
        ``on_step(state)`` after every step.
    engine : {"fast", "table", "reference"}
        The compiled 2D engine (a :class:`~swarmpath.swarm.table.TableWorld` runs ``table``
        instead), the compiled step of any dimension, or
        :func:`~swarmpath.swarm.table.table_step`; the same results (module notes).
    goal_mask : bool array of the grid's shape, optional
        ``at_goal`` evaluated on every cell, if the caller has it (see
        :meth:`~swarmpath.problem.Problem.goal_mask`); it must agree with ``at_goal``.
    stop : Stop
        Checked between calls of the engine (:mod:`swarmpath.stop`); a call takes a fraction of a second.
    """
    check_engine(engine)
    if isinstance(world, TableWorld) or engine != "fast":
        table = world if isinstance(world, TableWorld) else TableWorld.of_arena(world)
        eng = stepper(table, state, params, engine)
    else:
        eng = FastSwarm(world, state, params)
    done = bool(at_goal(np.asarray(state.positions)[state.leader]))
    report = None if on_step is None else (lambda k: on_step(eng.state()))
    return run_engine(eng, state, rng, np.shape(world.power), step_limit=step_limit, at_goal=at_goal,
                      goal_at_start=done, recording=recording, progress=progress, on_step=report,
                      goal_mask=goal_mask, stop=stop)


def run_engine(engine, state: SwarmState, rng: np.random.Generator, shape: tuple[int, ...], *, step_limit: int,
               at_goal: Callable[[np.ndarray], bool] | None, goal_at_start: bool,
               recording: Recording = Recording(), progress: Callable[[int], None] | None = None,
               on_step: Callable[[int], None] | None = None, goal_mask: np.ndarray | None = None,
               stop: Stop = NEVER) -> Simulation:
    """The one simulation loop (module notes): run ``engine`` (a
    :class:`~swarmpath.swarm.fast.FastSwarm` or a :class:`Stepwise`) from ``state`` until the
    goal, the engine's own end or ``step_limit`` steps.

    ``at_goal(cell)`` answers for a leader's cell the first time the engine stands on it
    (``goal_mask``, if given, answers for every cell at once); ``goal_at_start`` is whether the
    run is at the goal before its first step. ``on_step(k)`` is called after every step.
    ``shape`` is the grid's, ``(H, W)`` or ``(Z, Y, X)``."""
    pos0 = np.asarray(state.positions)
    n, dim = pos0.shape
    visited = np.zeros(shape, dtype=bool)
    visited[_index(pos0)] = True
    if goal_mask is not None:
        if np.shape(goal_mask) != tuple(shape):
            raise ValueError(f"goal_mask has shape {np.shape(goal_mask)}, the world {tuple(shape)}")
        goal_status = np.ascontiguousarray(goal_mask, dtype=bool).view(np.int8)
    else:
        goal_status = np.full(shape, -1, dtype=np.int8)
    trails = [np.asarray(pos0[state.leader], dtype=np.int64).reshape(1, dim)]
    leaders = [np.array([state.leader], dtype=np.int64)]
    frames, frame_steps = [], []
    every = {"all": 1, "every": recording.every}.get(recording.mode, 0)
    if recording.keeps(0, False):
        frames.append(np.asarray(pos0, dtype=np.int32).copy())
        frame_steps.append(np.zeros(1, dtype=np.int64))
    reason = "goal" if goal_at_start else "step_limit"
    block_cap = 64 if progress is not None else BLOCK_STEPS
    trail_buf = np.zeros((block_cap, dim), dtype=np.int64)
    leader_buf = np.zeros(block_cap, dtype=np.int64)
    frame_cap = 0
    if every:
        frame_cap = max(1, min(block_cap // every + 1, FRAME_BUFFER_BYTES // max(4 * dim * n, 1)))
    frame_buf = np.zeros((frame_cap, n, dim), dtype=np.int32) if every else None
    block_cap = min(block_cap, getattr(engine, "max_block", block_cap))
    chunks = Chunks(first=16, cap=block_cap)  # calls a fraction of a second long between two checks
    k = 0
    while reason != "goal" and k < step_limit:
        stop.check()
        block = min(step_limit - k, block_cap if stop is NEVER else chunks.size)
        if on_step is not None:
            block = 1
        if progress is not None:
            block = min(block, 64 - k % 64)
        t = time.perf_counter()
        steps, status, nf = engine.advance(rng, block, trail=trail_buf, leaders=leader_buf,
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
        elif status == UNREACHABLE:
            reason = "unreachable"
        elif status == ASK_GOAL:
            cell = trail_buf[steps - 1].copy()
            hit = bool(at_goal(cell))
            goal_status[tuple(int(v) for v in cell[::-1])] = 1 if hit else 0
            if hit:
                reason = "goal"
        if steps and on_step is not None:
            on_step(k)
        if progress is not None and steps and (k % 64 == 0 or reason == "goal"):
            progress(k)
        if reason == "unreachable":
            break
    if every and k > 0 and k % every != 0:  # the last step is always kept
        frames.append(np.asarray(engine.pos, dtype=np.int32))
        frame_steps.append(np.array([k], dtype=np.int64))
    return Simulation(
        reason=reason,
        steps=k,
        trail=np.concatenate(trails).reshape(-1, dim),
        leader=np.concatenate(leaders),
        visited=visited,
        frames=np.stack(frames).reshape(-1, n, dim) if frames else None,
        frame_steps=np.concatenate(frame_steps) if frame_steps else np.zeros(0, dtype=np.int64),
        final=engine.state() if k > 0 else state,
    )
