"""Continuous Predator-Prey (FACMAC 3a / 6a / 9a) with the heuristic prey (docs/reference/continuous_pp.md).

>>> from depp_envs.continuous_pp import ContinuousPredatorPrey
>>> env = ContinuousPredatorPrey("3a", num_envs=256)
>>> step = env.reset(seed=0)
>>> step.obs.shape, step.state.shape
((256, 3, 16), (256, 48))
"""

from depp_envs.continuous_pp.env import (
    ACTION_MODES,
    DISCRETE_DIRECTIONS,
    SCENARIOS,
    ContinuousPredatorPrey,
    catch_reward,
)
from depp_envs.continuous_pp.physics import ParticleWorld
from depp_envs.continuous_pp.prey import HeuristicPrey

__all__ = [
    "ACTION_MODES",
    "DISCRETE_DIRECTIONS",
    "SCENARIOS",
    "ContinuousPredatorPrey",
    "HeuristicPrey",
    "ParticleWorld",
    "catch_reward",
]
