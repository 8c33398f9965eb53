"""Making a problem local: the sensing range, the sensor model and the moving obstacles of a run.

One function for every front end (``swarmpath run``, the bench, the web app):
:func:`local_problem` gives a problem its world, from the options a user
writes (``--sensing R --sensor-model los|disc --movers K``) and the movers its
arena file declares.
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import InputError
from ..problem import Problem
from ..world.movers import random_walkers
from .sensors import SENSOR_MODELS, SensorModel

#: The default sensor model: only cells in line of sight, as a lidar would.
DEFAULT_SENSOR_MODEL = "los"


def mover_seed(seed: int) -> int:
    """The seed of the movers' own stream for a run of ``seed``: a child of it, so that the
    movers never draw from the planner's stream and every planner meets the same movers."""
    return int(np.random.SeedSequence([int(seed), 0x6D6F76]).generate_state(1, np.uint32)[0])


def check_sensing(sensing: float | None, sensor_model: str = DEFAULT_SENSOR_MODEL) -> SensorModel | None:
    """The sensor of ``--sensing R --sensor-model M`` (None for 0 or absent: full knowledge)."""
    if sensing is None or sensing == 0:
        return None
    if isinstance(sensing, bool) or not isinstance(sensing, (int, float, np.integer, np.floating)) \
            or not math.isfinite(sensing) or sensing < 1:
        raise InputError(f"must be a range in cells >= 1, or 0 for full knowledge, got {sensing!r}", field="sensing")
    if sensor_model not in SENSOR_MODELS:
        raise InputError(f"must be one of {', '.join(SENSOR_MODELS)}, got {sensor_model!r}", field="sensor_model")
    return SensorModel(float(sensing), sensor_model)


def local_problem(problem: Problem, *, sensing: float | None = None, sensor_model: str = DEFAULT_SENSOR_MODEL,
                  movers: int = 0, arena_movers: tuple = (), seed: int = 0) -> Problem:
    """``problem`` with its world: robots sensing within ``sensing`` cells (``sensor_model``),
    the arena's moving obstacles (``arena_movers``, in cells) and ``movers`` random walkers of one
    cell placed from the movers' own stream (:func:`mover_seed`) away from the start and the goal.
    Without sensing and movers it is returned as it is (full knowledge of a static map)."""
    sensor = check_sensing(sensing, sensor_model)
    if isinstance(movers, bool) or not isinstance(movers, (int, np.integer)) or movers < 0:
        raise InputError(f"must be a number of random walkers >= 0, got {movers!r}", field="movers")
    if sensor is None and not movers and not arena_movers:
        return problem
    if sensor is not None and sensor.radius > max(1.0, problem.grid.diagonal):
        # a range past the grid's diagonal senses what the diagonal senses: every cell it could
        sensor = SensorModel(max(1.0, problem.grid.diagonal), sensor.model)
    seed_m = mover_seed(seed)
    walkers: tuple = ()
    if movers:
        avoid = np.array([*problem.start_cells(), problem.goal_cell], dtype=np.int64)
        walkers = random_walkers(int(movers), problem.grid.blocked, avoid, seed=seed_m)
    return problem.with_world(sensor=sensor, movers=(*arena_movers, *walkers), mover_seed=seed_m)
