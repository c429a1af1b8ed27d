"""The batched env contract and the adapters every task shares (docs/env_contract.md, docs/reference/interfaces.md §3-§9)."""

from depp_envs.core.batched import BatchedMultiAgentEnv, Step, check_unknown_kwargs, resolve_episode_limit
from depp_envs.core.gym_adapter import GymmaEnv, JointActionEnv, make_gym_env
from depp_envs.core.parallel import ParallelEnvAdapter, make_env_functions
from depp_envs.core.random import CopyStreams
from depp_envs.core.wrappers import BatchedEnvWrapper, RewardMap, RewardMapParallelWrapper, TransformReward

__all__ = [
    "BatchedEnvWrapper",
    "BatchedMultiAgentEnv",
    "CopyStreams",
    "GymmaEnv",
    "JointActionEnv",
    "ParallelEnvAdapter",
    "RewardMap",
    "RewardMapParallelWrapper",
    "Step",
    "TransformReward",
    "check_unknown_kwargs",
    "make_env_functions",
    "make_gym_env",
    "resolve_episode_limit",
]
