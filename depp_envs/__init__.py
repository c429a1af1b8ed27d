"""depp-marl environments: Discrete and Continuous Predator-Prey and StarCraft-style micro battles.

Importing the package registers every id in PettingZoo's and Gymnasium's registries::

    import depp_envs
    env = depp_envs.make("depp/DiscretePP-v0")                  # PettingZoo ParallelEnv
    batched = depp_envs.make_batched("depp/DiscretePP-v0", 64)  # the batched numpy core

    import gymnasium as gym
    env = gym.make("depp_envs:depp/DiscretePP-v0")              # joint-action gymnasium.Env
"""

from depp_envs import _ids  # noqa: F401  (registers every id)
from depp_envs.core.batched import BatchedMultiAgentEnv, Step
from depp_envs.core.registration import make, make_batched, register, registered_ids, task_spec

__version__ = "0.1.0"

__all__ = ["BatchedMultiAgentEnv", "Step", "__version__", "make", "make_batched", "register", "registered_ids", "task_spec"]
