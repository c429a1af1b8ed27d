"""SB3 ``BasePolicy`` hierarchy for the multi-agent algorithms (interfaces.md §10.1)."""

from baselines.policies.base import MultiAgentPolicy
from baselines.policies.value_mixing import MlpValueMixingPolicy, MlpWeightedQMIXPolicy, ValueMixingPolicy, WeightedQMIXPolicy

__all__ = ["MlpValueMixingPolicy", "MlpWeightedQMIXPolicy", "MultiAgentPolicy", "ValueMixingPolicy", "WeightedQMIXPolicy"]
