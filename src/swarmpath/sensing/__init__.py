"""Local planning: what robots sense, the map they share, and fields repaired on it.

* :mod:`.sensors`: :class:`SensorModel` (radius ``R`` in cells, ``los`` or ``disc``)
  and its cached footprint tables;
* :mod:`.belief`: :class:`Belief`, the swarm's shared map (unknown cells free),
  updated each step into :class:`Changes`;
* :mod:`.fields`: :class:`RepairableGeodesic` and :class:`RepairableRing`, the
  fields of the believed map, repaired from each step's changes and equal bit
  for bit to a full build on that map;
* :mod:`.world`: :class:`LocalWorld`, the world every local planner moves in
  (the true map, the movers, the shared map, the moves allowed, the records).

A step of a sensing run::

    changes = belief.update(positions, true_blocked, movers, step)
    stats = field.apply(changes)                   # complete: the whole field exact, or
    stats = field.apply(changes, watch=positions)  # bounded: exact where the robots read
    # re-read the power of the personal bests (field.power_at), or of those in field.changed
"""

from .belief import Belief, Changes
from .fields import (
    REPAIRABLE,
    RepairableField,
    RepairableGeodesic,
    RepairableRing,
    RepairStats,
    repairable_field,
)
from .sensors import SENSOR_MODELS, Footprint, SensorModel, ray_occluders, sensor_table
from .world import FullSight, LocalWorld

__all__ = [
    "REPAIRABLE",
    "SENSOR_MODELS",
    "Belief",
    "Changes",
    "Footprint",
    "FullSight",
    "LocalWorld",
    "RepairStats",
    "RepairableField",
    "RepairableGeodesic",
    "RepairableRing",
    "SensorModel",
    "ray_occluders",
    "repairable_field",
    "sensor_table",
]
