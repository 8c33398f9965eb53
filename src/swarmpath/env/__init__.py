"""The simulator as PettingZoo and Gymnasium environments (issue 17), for people who learn swarm policies.

* :func:`parallel_env`: a PettingZoo ``ParallelEnv``, every robot an agent (:mod:`.parallel`);
* ``gymnasium.make("swarmpath/Swarm-v0", control="leader" | "swarm", ...)``: one learner steering
  the leader, or one centralised ``MultiDiscrete`` over all robots (:mod:`.gym`); importing
  this package registers it (``gymnasium.make("swarmpath.env:swarmpath/Swarm-v0")`` imports it);
* :mod:`.policies`: the paper's leader + PSO rule and a random policy, to set beside a learner;
* :mod:`.core`: the vectorised simulator both are views of; :mod:`.observations`, :mod:`.rewards`
  and :mod:`.options` document what an agent sees, earns and may set.

The page ``docs/environment.md`` has the channel table, the rewards, a comparison with POGEMA
and the throughput figures.
"""

from .core import SwarmCore
from .gym import register
from .options import EnvOptions, RewardWeights
from .parallel import SwarmParallelEnv, env, parallel_env, raw_env

register()

__all__ = ["EnvOptions", "RewardWeights", "SwarmCore", "SwarmParallelEnv", "env", "parallel_env", "raw_env", "register"]
