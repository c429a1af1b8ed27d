"""SB3 ``BasePolicy`` hierarchy for the multi-agent algorithms (docs/reference/interfaces.md §10.1)."""

from baselines.policies.actor_critic import (
    ActorCriticMixingPolicy,
    MlpActorCriticMixingPolicy,
    MlpValueMixingActorPolicy,
    ValueMixingActorPolicy,
)
from baselines.policies.base import MultiAgentPolicy
from baselines.policies.value_mixing import MlpValueMixingPolicy, MlpWeightedQMIXPolicy, ValueMixingPolicy, WeightedQMIXPolicy

__all__ = [
    "ActorCriticMixingPolicy",
    "MlpActorCriticMixingPolicy",
    "MlpValueMixingActorPolicy",
    "MlpValueMixingPolicy",
    "MlpWeightedQMIXPolicy",
    "MultiAgentPolicy",
    "ValueMixingActorPolicy",
    "ValueMixingPolicy",
    "WeightedQMIXPolicy",
]
