"""Solving one problem with one planner: the step every front end shares.

:func:`solve` shows the planner the problem as it may see it (its
``knowledge``), runs it with the caller's generator, and gives results without
an agent record the walk of their path, so every result has the same shape.
"""

from __future__ import annotations

from typing import Any, Mapping

import numpy as np

from ..errors import InputError
from ..stop import active
from .base import PlanHooks, PlanResult
from .options import PlannerOptions
from .registry import PlannerSpec, get_spec, specs


def solve(problem, planner: str | PlannerSpec, options: Mapping[str, Any] | PlannerOptions | None = None, *,
          rng: np.random.Generator | int = 0, hooks: PlanHooks | None = None) -> PlanResult:
    """Plan ``problem`` with ``planner`` (a name or spec) and ``options``, in 2D or 3D.

    Parameters
    ----------
    problem : Problem
        The problem (with its goal distance; ``grid``-knowledge planners get it blind). A
        problem in a voxel world goes to the planner's voxel form
        (:attr:`~swarmpath.planners.registry.PlannerSpec.plan3d`); a planner without one is a
        clear error naming those that have one.
    planner : str or PlannerSpec
    options : mapping or PlannerOptions, optional
        The planner's options (validated by its declaration).
    rng : np.random.Generator or int
        The run's random stream, or a seed for one.
    hooks : PlanHooks, optional
        Recording, progress and live-step callbacks, and the run's stop (also the
        :func:`~swarmpath.stop.current_stop` while the planner runs).
    """
    spec = get_spec(planner) if isinstance(planner, str) else planner
    hooks = hooks or PlanHooks()
    gen = rng if isinstance(rng, np.random.Generator) else np.random.default_rng(rng)
    hooks.stop.check()
    with active(hooks.stop):  # searches deep below the planner (a goal distance) see the stop too
        if problem.dims == 3:
            check_dims(spec, 3)
            result = spec.plan3d(spec.problem_for(problem), spec.parse(options), gen, recording=hooks.recording,
                                 stop=hooks.stop)
        else:
            result = spec.build(options, hooks).plan(spec.problem_for(problem), gen)
    hooks.stop.check()
    return result.with_walk(hooks.recording)


def dims_planners(dims: int) -> list[str]:
    """The registered planners that plan in ``dims`` dimensions."""
    return [s.name for s in specs() if dims in s.dims]


def check_dims(spec: PlannerSpec | str, dims: int) -> None:
    """One clear error for a planner that does not plan in ``dims`` dimensions."""
    spec = get_spec(spec) if isinstance(spec, str) else spec
    if dims not in spec.dims:
        raise InputError(f"planner {spec.name!r} has no {dims}D form; allowed in voxel worlds: "
                         f"{', '.join(dims_planners(dims))}", field="planner")
