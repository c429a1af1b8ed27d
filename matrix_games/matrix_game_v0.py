"""PettingZoo-style module of the matrix games: ``parallel_env``, ``raw_env`` and ``env``.

``parallel_env(payoff="nonmonotonic", **kwargs)``; any ``MatrixGame`` keyword, plus
``render_mode``, ``max_cycles``, ``action_mask_in_obs`` and ``invalid_action`` (default ``"noop"``).
"""

from depp_envs.core.parallel import make_env_functions

parallel_env, raw_env, env = make_env_functions("matrix_games.env:MatrixGame")

__all__ = ["env", "parallel_env", "raw_env"]
