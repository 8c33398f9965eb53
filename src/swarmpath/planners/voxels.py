"""The planners that move in voxel worlds, by name: the swarm (``pso``) and the baselines (``astar``,
``apf``).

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

#: The planners with a 3D form.
VOXEL_PLANNERS = ("pso", "astar", "apf")


def check_voxel_planner(name: str) -> None:
    """One clear error for a planner without a 3D form."""
    if name not in VOXEL_PLANNERS:
        raise InputError(f"planner {name!r} has no 3D form; allowed in voxel worlds: {', '.join(VOXEL_PLANNERS)}",
                         field="planner")


def plan_in_voxels(name: str, problem: VoxelProblem, options, rng: np.random.Generator, *,
                   recording: Recording = Recording(), stop: Stop = NEVER) -> VoxelPlanResult:
    """Run planner ``name`` (its parsed ``options``) on the voxel ``problem``; ``stop`` is checked
    every step of the swarm (``pso``) and before and after the others' one search or descent."""
    stop.check()
    check_voxel_planner(name)
    if name == "astar":
        from .astar3d import plan_voxels_astar

        return _checked(plan_voxels_astar(problem, options), stop)
    if name == "apf":
        from .apf3d import plan_voxels_apf

        return _checked(plan_voxels_apf(problem, options, rng), stop)
    from .pso3d import plan_voxels

    return plan_voxels(problem, options, rng, recording=recording, stop=stop)


def _checked(result: VoxelPlanResult, stop: Stop) -> VoxelPlanResult:
    stop.check()
    return result
