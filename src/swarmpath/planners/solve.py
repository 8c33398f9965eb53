"""Solving one problem with one planner: the step every front end shares.

:func:`solve` shows the planner the problem as it may see it (its
``knowledge``), runs it with the caller's generator, and gives results without
an agent record the walk of their path, so every result has the same shape.
"""

from __future__ import annotations

from typing import Any, Mapping

import numpy as np

from ..stop import active
from .base import PlanHooks, PlanResult
from .options import PlannerOptions
from .registry import PlannerSpec, get_spec


def solve(problem, planner: str | PlannerSpec, options: Mapping[str, Any] | PlannerOptions | None = None, *,
          rng: np.random.Generator | int = 0, hooks: PlanHooks | None = None) -> PlanResult:
    """Plan ``problem`` with ``planner`` (a name or spec) and ``options``.

    Parameters
    ----------
    problem : Problem
        The problem (with its goal distance; ``grid``-knowledge planners get it blind).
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
    with active(hooks.stop):  # searches deep below the planner (a goal distance) see the stop too
        result = spec.build(options, hooks).plan(spec.problem_for(problem), gen)
    return result.with_walk(hooks.recording)
