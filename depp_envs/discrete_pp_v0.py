"""PettingZoo-style module of Discrete Predator-Prey: ``parallel_env``, ``raw_env`` and ``env``.

``parallel_env(**kwargs)`` accepts every configuration key of
:class:`depp_envs.predator_prey.DiscretePredatorPrey` (``preset``, ``miscapture_punishment``, ...)
plus ``render_mode``, ``max_cycles``, ``action_mask_in_obs`` and ``invalid_action`` (default
``"noop"``: an unavailable action is executed as ``stay``)::

    from depp_envs import discrete_pp_v0
    env = discrete_pp_v0.parallel_env(preset="pred_prey_punish", render_mode="rgb_array")
    observations, infos = env.reset(seed=0)
"""

from depp_envs.core.parallel import make_env_functions

parallel_env, raw_env, env = make_env_functions("depp_envs.predator_prey.env:DiscretePredatorPrey")

__all__ = ["env", "parallel_env", "raw_env"]
