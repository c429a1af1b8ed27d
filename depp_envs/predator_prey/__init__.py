"""Discrete Predator-Prey (DCG's stag hunt with joint capture and miscapture punishment).

    >>> from depp_envs.predator_prey import DiscretePredatorPrey
    >>> env = DiscretePredatorPrey(num_envs=64, preset="pred_prey_punish")
    >>> step = env.reset(seed=0)            # step.obs: [64, 8, 75], step.state: [64, 300]

Rules: ``docs/reference/discrete_pp.md``; user guide: ``docs/discrete_pp.md``.
"""

from depp_envs.predator_prey.config import DEFAULTS, PRESETS, REFERENCE_ONLY, DiscretePPConfig
from depp_envs.predator_prey.env import DiscretePredatorPrey

__all__ = ["DEFAULTS", "PRESETS", "REFERENCE_ONLY", "DiscretePPConfig", "DiscretePredatorPrey"]
