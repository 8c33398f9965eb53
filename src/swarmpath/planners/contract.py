"""The result contract every planner's run writes: ``result.json`` and ``trajectory.npz``.

:func:`result_document` is the ``result.json`` document of a problem and a
result; :func:`trajectory_arrays` the arrays of ``trajectory.npz``. The same
seed gives the same document but for ``wall_time_s`` (so the phase timings of
:attr:`~swarmpath.planners.base.PlanResult.timings` stay out of it). Both are
planner-neutral: a result without an agent record is written as one robot
walking its path (:meth:`~swarmpath.planners.base.PlanResult.with_walk`).
:func:`check_documents` says what is wrong with a pair of them (the checker and
the tests use it).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..problem import Problem
from .base import STATUSES, PlanResult

#: Keys every ``result.json`` has.
RESULT_KEYS = ("success", "status", "reason", "planner", "steps", "path", "path_length", "leader_trail", "robots",
               "seed", "start", "end", "goal", "goal_tolerance", "goal_mode", "step_limit", "grid", "input",
               "input_kind", "matrix", "parameters", "stats", "wall_time_s", "dims")
#: Arrays every ``trajectory.npz`` has.
TRAJECTORY_KEYS = ("positions", "steps", "blocked", "leader", "trail", "path")


def _json_ready(value: Any) -> Any:
    if isinstance(value, dict):
        return {str(k): _json_ready(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_json_ready(v) for v in value]
    if isinstance(value, np.ndarray):
        return _json_ready(value.tolist())
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def result_document(problem: Problem, result: PlanResult, *, seed: int, wall_time_s: float,
                    source_path: str = "", source_kind: str = "arena") -> dict[str, Any]:
    """The ``result.json`` document of ``result`` (walked, see the module docstring) on ``problem``."""
    r, p = result.with_walk(), problem
    values = p.grid.values
    doc = {
        "success": r.success,
        "status": r.status,
        "reason": r.reason,
        "planner": r.planner,
        "steps": r.steps,
        "path": r.path.tolist(),
        "path_length": r.path_length,
        "leader_trail": r.trail.tolist(),
        "robots": r.robots,
        "seed": int(seed),
        "start": list(r.start),
        "end": list(r.end),
        "goal": list(p.goal_cell),
        "goal_tolerance": p.goal_tolerance,
        "goal_mode": "exact cell" if p.goal_tolerance == 0 else "within tolerance",
        "step_limit": p.step_limit,
        "grid": {**dict(zip(("width", "height", "depth"), p.grid.size)), "resolution": p.grid.resolution},
        "input": source_path,
        "input_kind": source_kind,
        "matrix": {"obstacle": values.obstacle, "vicinity": values.vicinity, "start": values.start,
                   "goal": values.goal, "vicinity_depth": values.vicinity_depth},
        "parameters": _json_ready(r.parameters),
        "stats": _json_ready(r.stats),
        "wall_time_s": wall_time_s,
        "dims": p.dims,
    }
    for k, v in r.summary.items():
        doc.setdefault(k, _json_ready(v))
    return doc


def trajectory_arrays(problem: Problem, result: PlanResult) -> dict[str, np.ndarray]:
    """The arrays of ``trajectory.npz``, ``d`` the dimension: ``positions`` ``(F, n, d)`` int32 at
    ``steps`` ``(F,)``, ``blocked`` (the grid's shape), ``leader`` ``(T + 1,)``, ``trail`` ``(T + 1, d)``,
    ``path`` ``(k, d)``; with local planning also ``known_at`` (the grid's shape) int32 and ``movers``
    ``(T + 1, K, d)``."""
    r = result.with_walk()
    n = r.robots
    frames = r.frames if r.frames is not None else np.zeros((0, n, problem.dims), dtype=np.int32)
    out = {
        "positions": frames.astype(np.int32),
        "steps": r.frame_steps.astype(np.int64),
        "blocked": problem.grid.blocked,
        "leader": r.leader.astype(np.int64),
        "trail": r.trail.astype(np.int32),
        "path": r.path.astype(np.int32),
    }
    # local planning: when each cell became known (-1 never), and the moving obstacles' cells
    if r.agents.known_at is not None:
        out["known_at"] = np.asarray(r.agents.known_at, dtype=np.int32)
    if r.agents.movers is not None:
        out["movers"] = np.asarray(r.agents.movers, dtype=np.int32)
    return out


def check_documents(doc: dict[str, Any], arrays: dict[str, np.ndarray], problem: Problem) -> list[str]:
    """What ``doc`` (``result.json``) and ``arrays`` (``trajectory.npz``) break of the contract."""
    bad = [f"result.json has no {k!r}" for k in RESULT_KEYS if k not in doc]
    bad += [f"trajectory.npz has no {k!r}" for k in TRAJECTORY_KEYS if k not in arrays]
    if bad:
        return bad
    shape, d = problem.grid.shape, problem.dims
    if doc["dims"] != d:
        bad.append(f"dims is {doc['dims']!r}, the grid has {d}")
    if doc["status"] not in STATUSES:
        bad.append(f"status {doc['status']!r} is not one of {', '.join(STATUSES)}")
    if doc["success"] != (doc["status"] == "solved"):
        bad.append("success does not match status")
    if len(doc["leader_trail"]) != doc["steps"] + 1:
        bad.append(f"leader_trail has {len(doc['leader_trail'])} cells for {doc['steps']} steps")
    if doc["path"] and doc["path"][0] != doc["start"]:
        bad.append("the path does not begin at start")
    if doc["path"] and doc["path"][-1] != doc["end"]:
        bad.append("the path does not end at end")
    pos, steps = arrays["positions"], arrays["steps"]
    if pos.ndim != 3 or pos.shape[2] != d or pos.shape[1] != doc["robots"] or pos.dtype.kind != "i":
        bad.append(f"positions has shape {pos.shape} ({pos.dtype}), expected (F, {doc['robots']}, {d}) int")
    if steps.shape != (len(pos),):
        bad.append(f"steps has shape {steps.shape} for {len(pos)} frames")
    if arrays["blocked"].shape != shape or arrays["blocked"].dtype != bool:
        bad.append(f"blocked has shape {arrays['blocked'].shape} ({arrays['blocked'].dtype}), expected {shape} bool")
    if arrays["leader"].shape != (doc["steps"] + 1,):
        bad.append(f"leader has shape {arrays['leader'].shape}, expected ({doc['steps'] + 1},)")
    if arrays["trail"].tolist() != doc["leader_trail"] or arrays["path"].tolist() != doc["path"]:
        bad.append("trail or path differ between result.json and trajectory.npz")
    if len(pos) and len(steps) and not (np.diff(steps) > 0).all():
        bad.append("frame steps are not increasing")
    if len(pos) and len(steps) == len(pos):
        lead = arrays["leader"][steps]
        if not (pos[np.arange(len(pos)), lead] == arrays["trail"][steps]).all():
            bad.append("the leader's recorded position is not the trail")
    return bad
