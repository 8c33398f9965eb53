"""The planners that move in voxel worlds: every registered planner whose 3D module gave it a
voxel form (:func:`~swarmpath.planners.registry.register_3d`).

Each takes its 2D declaration's options (:func:`~swarmpath.planners.get_spec`), so the
flags of ``swarmpath run`` and ``bench`` are the same in both dimensions; the run and
the bench call :func:`plan_in_voxels` and never name a planner themselves.
"""

from __future__ import annotations

import numpy as np

from ..stop import NEVER, Stop
from ..errors import InputError
from ..swarm.simulate import Recording
from ..voxel_problem import VoxelProblem
from .pso3d import VoxelPlanResult
from .registry import get_spec, specs

def voxel_planners() -> list[str]:
    """The registered planners that plan in voxel worlds (``3`` in their ``dims``)."""
    return [s.name for s in specs() if 3 in s.dims]


def check_voxel_planner(name: str) -> None:
    """One clear error for a planner without a 3D form."""
    if 3 not in get_spec(name).dims:
        raise InputError(f"planner {name!r} has no 3D form; allowed in voxel worlds: {', '.join(voxel_planners())}",
                         field="planner")


def plan_in_voxels(name: str, problem: VoxelProblem, options, rng: np.random.Generator, *,
                   recording: Recording = Recording(), stop: Stop = NEVER) -> VoxelPlanResult:
    """Run planner ``name`` (its parsed ``options``) on the voxel ``problem`` through its registered
    3D form; ``stop`` is checked before and after, and inside as the planner checks it."""
    stop.check()
    check_voxel_planner(name)
    result = get_spec(name).plan3d(problem, options, rng, recording=recording, stop=stop)
    stop.check()
    return result
