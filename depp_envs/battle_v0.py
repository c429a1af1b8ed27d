"""PettingZoo-style module of the battle task: ``parallel_env``, ``raw_env`` and ``env``.

``parallel_env(map_name="8m", **kwargs)``: any ``BattleEnv`` keyword (SMAC's flags), plus
``render_mode``, ``max_cycles``, ``action_mask_in_obs`` and ``invalid_action`` (default ``"noop"``).
"""

from depp_envs.core.parallel import make_env_functions

parallel_env, raw_env, env = make_env_functions("depp_envs.battle.env:BattleEnv")

__all__ = ["env", "parallel_env", "raw_env"]
