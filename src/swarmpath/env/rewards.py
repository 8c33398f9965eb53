"""The robots' rewards at one step, documented term by term.

For robot ``i`` at a step from cell ``p`` to cell ``q`` (``q == p`` when it stayed or
its move was blocked)::

    r_i = progress * (d(p) - d(q))          # cells gained along the known map's goal distance
        + arrival  * [i entered the goal region for the first time]
        - step     * [i had not arrived before this step]
        - blocked  * [i's move was blocked: a rule of the map or another robot]

``d`` is the goal distance over the *known* map (unknown cells free) as it stood when
the robot chose its move: the :class:`~swarmpath.sensing.RepairableGeodesic` field over
the swarm's belief with sensing or movers, the problem's exact goal distance without.
Progress is 0 where ``d`` is infinite (a cell the known map cuts off). A straight move
straight down the field earns ``progress``, a diagonal one ``sqrt(2) * progress``.
Parked robots (``terminate="each"``, arrived) earn 0. The weights are
:class:`~swarmpath.env.options.RewardWeights`. The simulator computes them in one compiled
pass (:func:`swarmpath.kernels.env_moves.settle_rewards`); :func:`step_rewards` is the plain
numpy statement of the same sum, and ``tests/test_env.py`` checks the two agree every step.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..kernels.env_moves import BLOCKED_ROBOT, BLOCKED_RULE
from .options import RewardWeights


def step_rewards(weights: RewardWeights, d_before: np.ndarray, d_after: np.ndarray, arrived_now: np.ndarray,
                 paying: np.ndarray, outcome: np.ndarray) -> np.ndarray:
    """float64 ``(n,)``: every robot's reward (module docstring); ``paying`` marks the robots
    that pay the step cost (not arrived before this step)."""
    with np.errstate(invalid="ignore"):
        gain = d_before - d_after
    gain = np.where(np.isfinite(gain), gain, 0.0)
    blocked = (outcome == BLOCKED_RULE) | (outcome == BLOCKED_ROBOT)
    return (weights.progress * gain + weights.arrival * arrived_now - weights.step * paying
            - weights.blocked * blocked)


@dataclass(frozen=True, eq=False)
class StepOutcome:
    """What one step did, one entry a robot (arrays ``(n,)``)."""

    outcome: np.ndarray  # int8 codes of swarmpath.env.core.OUTCOMES
    rewards: np.ndarray  # float64
    arrived_now: np.ndarray  # bool: entered the goal region for the first time
    terminated: np.ndarray  # bool
    truncated: np.ndarray  # bool
