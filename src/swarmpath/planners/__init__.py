"""Planners by name. Every planner follows :class:`~swarmpath.planners.base.Planner`
and passes the conformance suite in ``tests/test_planners.py``."""

from __future__ import annotations

from typing import Callable

from ..errors import PlannerNotFoundError
from .base import APPROXIMATE, FAILED, SOLVED, Planner, PlanResult
from .pso import PSOPlanner

#: name -> factory taking keyword options and returning a planner
PLANNERS: dict[str, Callable[..., Planner]] = {"pso": PSOPlanner}
DEFAULT_PLANNER = "pso"


def get_planner(name: str, **options) -> Planner:
    """The planner registered as ``name``, built with ``options``."""
    try:
        factory = PLANNERS[name]
    except KeyError:
        raise PlannerNotFoundError(f"unknown planner {name!r}; allowed: {', '.join(PLANNERS)}", field="planner") from None
    return factory(**options)


def register(name: str, factory: Callable[..., Planner]) -> None:
    """Add a planner to the registry."""
    PLANNERS[name] = factory


__all__ = ["PLANNERS", "DEFAULT_PLANNER", "get_planner", "register", "Planner", "PlanResult", "SOLVED", "APPROXIMATE", "FAILED", "PSOPlanner"]
