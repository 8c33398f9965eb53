"""The simulator as PettingZoo and Gymnasium environments, for people who learn swarm and multi-agent policies.

* :func:`parallel_env`, :func:`raw_env`, :func:`env`: PettingZoo's ``ParallelEnv``, its AEC view,
  and the AEC view with PettingZoo's checks, every robot an agent (:mod:`.parallel`); each works
  with no argument (a generated default world) and takes ``max_cycles``;
* tasks (:mod:`.tasks`): ``swarm`` (every robot to one goal region), ``mapf`` (each robot its own
  start and goal), ``lifelong`` (a new goal on arrival), with the episode figures ``isr``,
  ``csr``, ``soc``, ``makespan`` and ``throughput``;
* ``gymnasium.make("swarmpath/Swarm-v0", control="leader" | "swarm", ...)``: one learner steering
  one robot of the swarm, or one centralised ``MultiDiscrete`` over all robots (:mod:`.gym`);
  importing this package registers it (``gymnasium.make("swarmpath.env:swarmpath/Swarm-v0")``
  imports it);
* :mod:`.policies`: the paper's leader + PSO rule and a random policy, to set beside a learner;
* :mod:`.core`: the vectorised simulator every view steps, in a grid or a voxel world (``world``
  a ``.3dmap`` or a ``(Z, Y, X)`` volume, or ``family`` a voxel family: 27 actions);
  :mod:`.observations`, :mod:`.rewards`
  and :mod:`.options` document what an agent sees, earns and may set.

The page ``docs/environment.md`` has the channel table, the rewards, a comparison with POGEMA
and the throughput figures.
"""

from .core import SwarmCore, make_core
from .gym import register
from .options import EnvOptions, RewardWeights
from .parallel import SwarmParallelEnv, env, parallel_env, raw_env

register()

__all__ = ["EnvOptions", "RewardWeights", "SwarmCore", "SwarmParallelEnv", "env", "make_core", "parallel_env", "raw_env",
           "register"]
