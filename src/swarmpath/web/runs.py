"""Runs of the web app: one worker thread per run, a live snapshot, pause, resume and cancel.

A run is planned exactly as ``swarmpath run`` plans it (the same problem, the
same planner, the same seed, so the same path), through the library's lower
pieces so that every step can be watched: the planner's ``on_step`` hook
publishes the agents' cells and the leader into the run's snapshot, waits
while the run is paused and sleeps the viewing delay. Cancel and the time cap
(``max_run_seconds`` of running time, pauses excluded) are the run's
:class:`~swarmpath.stop.Stop`, which the planner and the figure writers check
between bounded chunks of work: a run stops within a second in any phase, and
its slot is free as soon as it has stopped.
A planner whose agents do not move (a path planner) is replayed: one robot
walks its path through the same hook, step by step.

*Local planning.* With sensing, the hook's frame carries the planner's live
``known_at`` (the step each cell became known, -1 not yet); the cells known
before the published step are settled, so a viewer is sent only the cells
that became known since its last message (:meth:`Run.known_runs`, as runs of
flat cell indices ``[start, length, ...]``: a sensed disc is a few runs a
row), never the whole map again. The movers' cells come with every step.
The stream of :mod:`swarmpath.web.api` reads the snapshot; it never blocks the
worker, so a slow viewer cannot slow a run down.

*What the planner explores.* A frame's ``layers`` (the cells a search expanded, an ant
colony's pheromone) are kept as the planner's live arrays and drawn on request
(:meth:`Run.layer`); a path planner's result layers come with its walk. The planner's
``progress(done, total)`` hook says how far it is through its own budget (an ant colony counts
iterations, and may walk more steps than the map's step limit). A finished run's
:meth:`Run.replay` is its record step by step, for a replay in the page.

*3D.* A run on a 3D arena plans as ``swarmpath run`` plans a voxel world (the same seed, so the
same path) with every frame recorded, then shows the recorded frames step by step through the
same hook (positions of three coordinates), with the viewing delay, pause and cancel; it writes
the voxel world's figures (``view.html``, ``view3d.png``, the slices).

A finished run writes ``result.json``, ``trajectory.npz``, the figures,
``swarm.gif`` and its ``arena.toml`` into its own folder below the server's
data directory; files are served only by run id and a name of
:data:`RUN_FILES`.
"""

from __future__ import annotations

import logging
import re
import shutil
import threading
import time
import uuid
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import Stopped, SwarmpathError
from ..planners import AgentFrame, PlanHooks, PlannerOptions, PlanResult, get_spec
from ..planners.solve import solve
from ..problem import Problem
from ..run import RunOutput, result_record, write_outputs
from ..stop import Stop
from ..swarm.simulate import Recording
from ..world.arena import Arena
from ..world.arena_file import save_arena
from ..world.sources import Source
from .settings import WebSettings

log = logging.getLogger("swarmpath.web")

#: The only files a run folder may serve, in the order the page lists them.
RUN_FILES = ("result.json", "trajectory.npz", "swarm.gif", "path.png", "belief.png", "convergence.png", "arena.png",
             "obstacle_matrix.png", "power_matrix.png", "view.html", "view3d.png", "obstacles_slices.png",
             "power_slices.png", "arena.toml")
#: Further files a run folder may serve: the figures of a planner's own grid layers (``pheromone.png``...).
LAYER_FILE = re.compile(r"^[a-z][a-z0-9_]{0,40}\.png$")
#: Frames in which a path planner's search is shown spreading before its path is walked.
SEARCH_FRAMES = 40
#: States of a run that still hold a slot of ``max_concurrent_runs``.
ACTIVE = ("running", "paused", "writing")
#: States of a finished run.
FINISHED = ("done", "cancelled", "failed")
_RUN_ID = re.compile(r"^[0-9a-f]{32}$")
# matplotlib figures and GIF frames are written one run at a time
_WRITE_LOCK = threading.Lock()


class TooManyRunsError(SwarmpathError):
    """Every run slot is taken."""


class RunStateError(SwarmpathError):
    """The action does not apply to the run in its present state (pause a finished run, ...)."""


def grid_info(grid) -> dict[str, Any]:
    """``{"width", "height", "resolution"}`` of a grid, and ``depth`` for a voxel grid."""
    shape = grid.blocked.shape
    out = {"width": shape[-1], "height": shape[-2], "resolution": grid.resolution}
    if len(shape) == 3:
        out["depth"] = shape[0]
    return out


def cell_runs(flat: np.ndarray) -> list[int]:
    """Sorted flat cell indices as runs ``[start, length, start, length, ...]`` of consecutive ones.

    >>> cell_runs(np.array([3, 4, 5, 9, 11, 12]))
    [3, 3, 9, 1, 11, 2]
    """
    flat = np.asarray(flat, dtype=np.int64).reshape(-1)
    if not len(flat):
        return []
    breaks = np.flatnonzero(np.diff(flat) != 1) + 1
    starts = np.r_[0, breaks]
    lengths = np.diff(np.r_[starts, len(flat)])
    return np.stack([flat[starts], lengths], axis=1).reshape(-1).tolist()


@dataclass(frozen=True, eq=False)
class RunSpec:
    """Everything a run needs, validated before the run starts.

    Attributes
    ----------
    arena : Arena
        The arena as drawn, or a 3D arena (saved as the run's ``arena.toml``).
    problem : Problem
        Its planning problem (grid, zones, goal tolerance, step limit).
    planner : str
        The registered planner.
    options : PlannerOptions
        Its options, validated.
    seed : int
        The seed of the run's ``np.random.Generator``.
    delay_s : float
        Viewing delay after every step, seconds (0 runs at full speed).
    """

    arena: Arena
    problem: Problem
    planner: str
    options: PlannerOptions
    seed: int
    delay_s: float = 0.0

    @property
    def agents(self) -> int:
        return get_spec(self.planner).agents_of(self.options)

    @property
    def dims(self) -> int:
        """2, or 3 for a voxel world."""
        return self.problem.dims


class Run:
    """One run: its spec, folder, state and the live snapshot of the swarm.

    Attributes read by other threads are guarded by a lock; :meth:`snapshot`
    and :meth:`info` return plain JSON-ready copies.
    """

    def __init__(self, run_id: str, folder: Path, spec: RunSpec, settings: WebSettings):
        self.id = run_id
        self.folder = folder
        self.spec = spec
        self.settings = settings
        self.created = time.time()
        self._lock = threading.Lock()
        self.state = "running"
        self.step = 0
        self.positions: np.ndarray | None = None  # (n, dims) cells at self.step
        self.leader = 0
        self.trail: list[list[int]] = []  # leader cell at each step
        sensor = getattr(spec.problem, "sensor", None)
        self.sensing = None if sensor is None else {"range": float(sensor.radius), "model": sensor.model}
        self.known_at: np.ndarray | None = None  # the planner's live known_at (read-only), then the final one
        self.known_settled = -1  # the cells with known_at <= this are settled
        self.movers: list[list[int]] = []  # the cells the movers cover now
        self.progress: tuple[int, int] | None = None  # the planner's (done, total) of its own budget
        self.layers: dict[str, np.ndarray] = {}  # the planner's grids: live views while it runs, then its result's
        self.result: PlanResult | None = None
        self.version = 0  # bumped on every change a viewer should see
        self.summary: dict[str, Any] | None = None
        self.path: list[list[int]] = []
        self.files: list[str] = []
        self.error: str | None = None
        self.stop = Stop(time_limit=settings.max_run_seconds)  # cancel and the time cap, checked in every phase
        self._resume = threading.Event()
        self._resume.set()
        self._t0 = 0.0
        self._paused_s = 0.0
        self.thread: threading.Thread | None = None

    # ------------------------------------------------------------------ control
    def pause(self) -> None:
        with self._lock:
            if self.state != "running":
                raise RunStateError(f"only a running run can be paused; this one is {self.state}")
            self._resume.clear()
            self.state = "paused"
            self.version += 1

    def resume(self) -> None:
        with self._lock:
            if self.state != "paused":
                raise RunStateError(f"only a paused run can be resumed; this one is {self.state}")
            self.state = "running"
            self.version += 1
            self._resume.set()

    def cancel(self) -> None:
        with self._lock:
            if self.state not in ACTIVE:
                raise RunStateError(f"only a running, paused or writing run can be cancelled; this one is {self.state}")
            self.stop.cancel()

    # ------------------------------------------------------------------ views
    @property
    def dims(self) -> int:
        return self.spec.dims

    @property
    def step_limit(self) -> int:
        return self.spec.problem.step_limit

    def snapshot(self, trail_from: int = 0) -> dict[str, Any]:
        """The swarm now: step, robot cells ``[[x, y], ...]`` (``[[x, y, z], ...]`` in 3D), leader index, and the
        leader trail from index ``trail_from`` on."""
        with self._lock:
            return {
                "version": self.version, "state": self.state, "step": self.step,
                "positions": self.positions.tolist() if self.positions is not None else [],
                "leader": self.leader, "trail_from": trail_from, "trail": self.trail[trail_from:],
                "trail_len": len(self.trail), "movers": list(self.movers), "known_to": self.known_settled,
                "progress": list(self.progress) if self.progress else None, "layers": sorted(self.layers),
            }

    def known_runs(self, after: int, upto: int) -> tuple[list[int], int]:
        """The cells that became known after step ``after`` up to ``upto`` (settled, see the module
        docstring), as :func:`cell_runs`, and the step they reach (``upto``)."""
        with self._lock:
            known = self.known_at
        if known is None or upto <= after:
            return [], max(after, upto) if known is not None else after
        k = known.reshape(-1)
        return cell_runs(np.flatnonzero((k > after) & (k <= upto))), upto

    def info(self) -> dict[str, Any]:
        """The run's state, parameters, result summary and downloadable files."""
        with self._lock:
            grid = self.spec.problem.grid
            return {
                "id": self.id, "state": self.state, "step": self.step, "step_limit": self.step_limit,
                "robots": self.spec.agents, "seed": self.spec.seed, "planner": self.spec.planner,
                "options": self.spec.options.to_dict(), "created": self.created, "error": self.error,
                "sensing": self.sensing, "movers": len(getattr(self.spec.problem, "movers", ())),
                "dims": self.dims, "grid": grid_info(grid),
                "goal_cell": list(self.spec.problem.goal_cell), "goal_tolerance": self.spec.problem.goal_tolerance,
                "result": dict(self.summary) if self.summary else None,
                "path": list(self.path),
                "files": list(self.files),
            }

    # ------------------------------------------------------------------ worker side
    def _publish(self, step: int, positions: np.ndarray, leader: int, known_at: np.ndarray | None = None,
                 movers: np.ndarray | None = None, layers: dict[str, np.ndarray] | None = None) -> None:
        with self._lock:
            if layers:
                self.layers.update({k: v for k, v in layers.items() if v is not None})
            self.step = step
            self.positions = positions.copy()
            self.leader = int(leader)
            if known_at is not None:
                self.known_at = known_at
                self.known_settled = step - 1  # the planner senses at `step` after this
            if movers is not None:
                self.movers = np.asarray(movers).reshape(-1, 2).tolist()
            self.trail.append([int(v) for v in positions[leader]])
            self.version += 1

    def _set(self, **changes) -> None:
        with self._lock:
            for k, v in changes.items():
                setattr(self, k, v)
            self.version += 1

    def on_step(self, frame: AgentFrame) -> None:
        """The planner's hook after every step: publish, then honour cancel, time cap, pause and delay."""
        self._publish(int(frame.step), np.asarray(frame.positions), int(frame.leader), frame.known_at, frame.movers,
                      frame.layers)
        self._wait()

    def _wait(self) -> None:
        """Honour cancel, the time cap, pause and the viewing delay (the worker's side)."""
        self.stop.check()
        if not self._resume.is_set():
            t = time.perf_counter()
            while not self._resume.wait(0.05):
                if self.stop.cancelled:
                    break
                if time.perf_counter() - t > self.settings.max_pause_seconds:
                    self._set(error=f"paused longer than {self.settings.max_pause_seconds:g} s")
                    self.stop.cancel()
            paused = time.perf_counter() - t
            self._paused_s += paused
            self.stop.exclude(paused)
            self.stop.check()
        if self.spec.delay_s > 0:
            self.stop.wait(self.spec.delay_s)

    def on_progress(self, done: int, total: int) -> None:
        """The planner's progress hook: ``done`` of ``total`` in its own budget's unit."""
        with self._lock:
            self.progress = (int(done), int(total))

    def _replay(self, result: PlanResult) -> None:
        """Show a path planner's search spreading in the order it went (when the planner says,
        :attr:`~swarmpath.planners.PlanResult.explored`), then walk its path through
        :meth:`on_step`, so the page shows it move, with the layers its search left."""
        explored = result.explored
        if explored is not None and np.shape(explored) == self.spec.problem.grid.shape and explored.max() > 0:
            ranks = np.asarray(explored)
            last = int(ranks.max())
            for k in range(1, SEARCH_FRAMES + 1):
                upto = -(-last * k // SEARCH_FRAMES)
                self._show_layers({"expanded": np.where((ranks > 0) & (ranks <= upto), ranks, np.nan)})
        agents = result.agents
        for k, cell in enumerate(agents.trail):
            self.on_step(AgentFrame(k, np.asarray(cell).reshape(1, 2), 0, layers=result.layers))

    def _show_layers(self, layers: dict[str, np.ndarray]) -> None:
        """Publish grids alone (no step), then honour cancel, time cap, pause and delay."""
        with self._lock:
            self.layers.update(layers)
            self.version += 1
        self._wait()

    def layer(self, name: str) -> np.ndarray | None:
        """A copy of the planner's grid ``name`` as it is now (live while the run goes on), NaN on
        blocked cells."""
        with self._lock:
            layer = self.layers.get(name)
        if layer is None:
            return None
        out = np.array(layer, dtype=np.float64, copy=True)
        blocked = self.spec.problem.grid.blocked
        if out.shape == blocked.shape:
            out[blocked] = np.nan
        return out

    def replay(self) -> dict[str, Any] | None:
        """A finished run, step by step, for a replay: ``steps`` (the recorded steps), ``frames``
        (every agent's cell at each of them), ``leader`` and ``trail`` (a step each), ``known_at``
        (flat, row by row; None without sensing) and ``movers`` (a step each, or None). None
        before the planner has finished."""
        with self._lock:
            result = self.result
        if result is None:
            return None
        a = result.with_walk().agents
        frames, steps = a.frames, a.frame_steps
        if frames is None or not len(steps):
            frames, steps = a.trail[:, None, :], np.arange(len(a.trail))
        return {
            "steps": np.asarray(steps).tolist(), "frames": np.asarray(frames).tolist(),
            "leader": np.asarray(a.leader).tolist(), "trail": np.asarray(a.trail).tolist(),
            "known_at": None if a.known_at is None else np.asarray(a.known_at).reshape(-1).tolist(),
            "movers": None if a.movers is None else np.asarray(a.movers).tolist(),
            "path": result.path.tolist(),
        }

    def work(self) -> None:
        """Plan, stream, and write the outputs (runs in the run's own thread)."""
        self._t0 = time.perf_counter()
        return self._guarded(self._plan_and_write)

    def _plan_and_write(self) -> None:
        """Plan with the live hooks, replay a path planner's walk (or, in a voxel world, whose
        planners take no live hooks, the recorded frames), write the files."""
        spec, problem = self.spec, self.spec.problem
        pspec = get_spec(spec.planner)
        hooks = PlanHooks(recording=Recording("all", max_bytes=self.settings.max_run_memory),
                          on_step=self.on_step, progress=self.on_progress, stop=self.stop)
        result = solve(problem, pspec, spec.options, rng=np.random.default_rng(spec.seed), hooks=hooks)
        if problem.dims == 3:
            self._replay_frames(result)
        elif not pspec.moves_agents:
            self._replay(result)
        wall = time.perf_counter() - self._t0 - self._paused_s
        source = Source("web arena", "arena", problem.grid.blocked, spec.arena, spec.arena.resolution)
        output = RunOutput(problem, result, spec.seed, wall, source, {}, options=spec.options)
        output.record.update(result_record(output))
        summary = {k: output.record[k] for k in ("success", "status", "reason", "planner", "steps", "path_length",
                                                "start", "end", "goal", "robots", "seed", "wall_time_s")}
        summary.update(result.summary)
        with self._lock:  # the planner's trail is the record; it matches what was streamed
            self.trail = result.trail.tolist()
            self.step = int(result.steps)
            if self.sensing is not None and result.agents is not None and result.agents.known_at is not None:
                self.known_at = np.array(result.agents.known_at)  # the last sensing included
                self.known_settled = int(np.iinfo(np.int32).max)
            self.summary = summary
            self.path = result.path.tolist()
            self.result = result
            self.layers = {k: v for k, v in result.layers.items() if np.ndim(v) == 2}
            self.state = "writing"
            self.version += 1
        while not _WRITE_LOCK.acquire(timeout=0.05):  # waiting for another run's figures: still stoppable
            self.stop.check()
        try:
            write_outputs(self.folder, output, figures=self.settings.figures,
                          animate=self.settings.figures and problem.dims == 2, stop=self.stop)
            save_arena(spec.arena, self.folder / "arena.toml")
        finally:
            _WRITE_LOCK.release()
        files = [n for n in RUN_FILES if (self.folder / n).is_file()]
        files += sorted(p.name for p in self.folder.glob("*.png") if LAYER_FILE.match(p.name) and p.name not in files)
        self._set(state="done", files=files)

    def _replay_frames(self, result: PlanResult) -> None:
        """Show a finished run's recorded frames (or its leader's trail) step by step through :meth:`on_step`."""
        if result.frames is not None and len(result.frame_steps):
            for frame, step in zip(result.frames, result.frame_steps):
                self.on_step(AgentFrame(int(step), np.asarray(frame), int(result.leader[int(step)])))
        else:
            for k, cell in enumerate(np.asarray(result.trail)):
                self.on_step(AgentFrame(k, cell.reshape(1, -1), 0))

    def _guarded(self, work) -> None:
        """Run ``work``, turning a stop, bad input or a bug into the run's final state."""
        try:
            work()
        except Stopped as e:
            if e.reason == "cancelled":
                self._set(state="cancelled")
            else:
                where = f"at step {self.step}" if self.state != "writing" else "while writing the figures"
                self._set(state="failed", error=(
                    f"stopped {where}: the run time cap of {self.settings.max_run_seconds:g} s was "
                    "reached; lower the step limit, the delay or the grid size"))
        except SwarmpathError as e:
            self._set(state="failed", error=str(e))
        except Exception as e:  # a bug: report it on the page, keep the server up
            log.exception("run %s failed", self.id)
            self._set(state="failed", error=f"internal error: {type(e).__name__}: {e}")


class RunManager:
    """All runs of one app, below ``root`` (one folder per run id)."""

    def __init__(self, settings: WebSettings, root: Path):
        self.settings = settings
        self.root = Path(root)
        self.root.mkdir(parents=True, exist_ok=True)
        self._runs: dict[str, Run] = {}
        self._lock = threading.Lock()

    def start(self, spec: RunSpec) -> Run:
        """Start a run in its own thread; raise :class:`TooManyRunsError` when every slot is taken."""
        with self._lock:
            active = sum(1 for r in self._runs.values() if r.state in ACTIVE)
            if active >= self.settings.max_concurrent_runs:
                raise TooManyRunsError(
                    f"{active} runs are in progress, the most this server allows at once "
                    f"(max_concurrent_runs = {self.settings.max_concurrent_runs}); wait for one to finish or cancel it")
            self._prune()
            run_id = uuid.uuid4().hex
            folder = self.root / run_id
            folder.mkdir()
            run = Run(run_id, folder, spec, self.settings)
            self._runs[run_id] = run
        run.thread = threading.Thread(target=run.work, name=f"swarmpath-run-{run_id[:8]}", daemon=True)
        run.thread.start()
        return run

    def _prune(self) -> None:
        done = sorted((r for r in self._runs.values() if r.state in FINISHED), key=lambda r: r.created)
        while done and len(self._runs) >= self.settings.max_kept_runs:
            old = done.pop(0)
            del self._runs[old.id]
            if old.folder.parent == self.root:
                shutil.rmtree(old.folder, ignore_errors=True)

    def get(self, run_id: str) -> Run | None:
        if not _RUN_ID.match(run_id):
            return None
        with self._lock:
            return self._runs.get(run_id)

    def all(self) -> list[Run]:
        with self._lock:
            return sorted(self._runs.values(), key=lambda r: r.created)

    def file(self, run_id: str, name: str) -> Path | None:
        """The path of file ``name`` of run ``run_id`` if the run wrote it (one of :data:`RUN_FILES`, or a
        layer figure matching :data:`LAYER_FILE`)."""
        run = self.get(run_id)
        if run is None or not (name in RUN_FILES or LAYER_FILE.match(name)) or name not in run.files:
            return None
        path = run.folder / name
        return path if path.is_file() else None

    def shutdown(self, timeout: float = 5.0) -> None:
        """Cancel every active run and wait up to ``timeout`` seconds for the threads."""
        for run in self.all():
            try:
                run.cancel()
            except RunStateError:
                pass
            run._resume.set()
        deadline = time.monotonic() + timeout
        for run in self.all():
            if run.thread is not None:
                run.thread.join(max(0.0, deadline - time.monotonic()))
