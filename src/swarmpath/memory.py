"""How much memory a run will take, estimated before it starts, and the cap it must stay under.

:func:`estimate` adds up the parts of a run that grow with its input: the arrays kept per
cell of the grid (the planner declares how many bytes a cell costs it,
:attr:`~swarmpath.planners.registry.PlannerSpec.bytes_per_cell`, measured peaks of its runs
with a margin), what sensing keeps per cell, and the recorded frames of moving agents at the
step limit (every agent's cell at every kept step, with the copy made when they are put
together). :func:`check_memory` refuses a run whose estimate passes the cap, with one line
naming the option that would bring it down. The command line's cap is half the machine's
memory (:func:`default_cap`); the web app's is a setting (1 GiB a run by default).

A planner whose needs differ declares them (:attr:`PlannerSpec.memory`: the ants of ACO keep
a tabu list each and walk tours of their own length, estimated as an iteration's worth of
steps per free cell). As the estimate of such a planner is not an upper bound, a run is also
held to the cap while it records:
:meth:`swarmpath.swarm.simulate.Recording.account` stops such a run with the same kind of
message once its frames pass the cap.
"""

from __future__ import annotations

import os
from typing import Callable

from .errors import InputError
from .planners.registry import PlannerSpec
from .planners.options import PlannerOptions
from .problem import Problem
from .swarm.simulate import Recording

#: Bytes a sensing run keeps per cell besides the planner's own: the shared map, the step each
#: cell became known, the repaired field and its queue.
SENSING_BYTES_PER_CELL = 160
#: Bytes of one recorded frame per agent and step: two int32 coordinates, and the copy made when
#: the frames are put together into one array.
FRAME_BYTES_PER_AGENT = 2 * 4 * 2
#: Bytes of the leader's trail per step: its cell (two int64) and its index.
TRAIL_BYTES_PER_STEP = 24


def default_cap() -> int:
    """Half the machine's physical memory, bytes (1 GiB where the system does not say)."""
    try:
        return os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES") // 2
    except (ValueError, OSError, AttributeError):
        return 1 << 30


def gib(n: float) -> str:
    """Bytes as a short text: ``1.5 GiB``, ``300 MiB``."""
    if n >= 2**30:
        return f"{n / 2**30:.1f} GiB"
    return f"{n / 2**20:.0f} MiB" if n >= 10 * 2**20 else f"{n / 2**20:.2g} MiB"


def estimate(problem: Problem, spec: PlannerSpec, options: PlannerOptions, recording: Recording) -> dict[str, int]:
    """The run's memory by part, bytes: ``grid``, ``sensing``, ``frames`` and ``trail`` (and, not
    bytes, ``steps``: the steps the estimate allows for)."""
    cells = int(problem.grid.blocked.size)
    own = dict(spec.memory(options, problem)) if spec.memory is not None else {}
    steps = int(own.get("steps", problem.step_limit))
    parts = {"grid": int(own.get("grid", cells * spec.bytes_per_cell)), "trail": (steps + 1) * TRAIL_BYTES_PER_STEP}
    if problem.sensor is not None:
        parts["sensing"] = cells * SENSING_BYTES_PER_CELL
    if spec.moves_agents and recording.mode in ("all", "every"):
        kept = steps // recording.every + 2
        parts["frames"] = kept * spec.agents_of(options) * FRAME_BYTES_PER_AGENT
    parts["steps"] = steps
    return parts


def check_memory(problem: Problem, spec: PlannerSpec, options: PlannerOptions, recording: Recording, *,
                 cap: int, cap_name: str, label: Callable[[str], str] = str) -> dict[str, int]:
    """The estimate (:func:`estimate`); an :class:`~swarmpath.errors.InputError` naming the option to
    change when its total passes ``cap`` bytes (``cap_name`` says whose cap it is)."""
    parts = estimate(problem, spec, options, recording)
    steps = parts.pop("steps")
    total = sum(parts.values())
    if total <= cap:
        return parts
    big = max(parts, key=parts.get)
    agents = spec.agents_of(options)
    if big == "frames":
        field = "record"
        fix = (f"record fewer frames ({label('record')} every:K, leader or none) or give a lower "
               f"{label('steps')}")
        what = f"frames of {agents} agent{'s' if agents != 1 else ''} over {steps} steps"
    elif big == "sensing":
        field, fix, what = "sensing", "plan on a smaller map", "sensing"
    elif big == "trail":
        field, fix, what = "steps", f"give a lower {label('steps')}", "the trail"
    else:
        field, fix, what = None, "plan on a smaller map (or with a planner that keeps less per cell)", \
            f"{problem.grid.blocked.size} cells"
    raise InputError(f"the run would need about {gib(total)} ({what}: {gib(parts[big])}), more than {cap_name} "
                     f"of {gib(cap)}; {fix}", field=label(field) if field else None)
