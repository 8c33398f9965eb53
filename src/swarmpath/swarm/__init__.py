"""The swarm (paper sections 4.3 and 5): a leader and PSO followers as arrays.

:mod:`.params` (PSO parameters), :mod:`.state` (the swarm's arrays, the world
view a step needs, the formation, the leader rule), :mod:`.motion` (the rules
every robot obeys, and their checker), :mod:`.table` (the step of any dimension
in plain Python: the reference), :mod:`.fast` and :mod:`.table_engine` (the
compiled engines, bit for bit the reference) and :mod:`.simulate` (the one loop:
step, record, stop).
"""

from .params import SwarmParams
from .state import Arena2D, SwarmState, formation, init_swarm, leader_of

__all__ = ["SwarmParams", "SwarmState", "Arena2D", "formation", "init_swarm", "leader_of"]
