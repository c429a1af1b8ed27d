"""PettingZoo-style module of Continuous Predator-Prey: ``parallel_env``, ``raw_env`` and ``env``.

``parallel_env(scenario="3a", action_mode="continuous", **kwargs)`` takes any
``ContinuousPredatorPrey`` keyword plus ``render_mode``, ``max_cycles``, ``action_mask_in_obs``
(discrete mode only) and ``invalid_action`` (default ``"noop"``). ``env(**kwargs)`` wraps the AEC
env with PettingZoo's ``ClipOutOfBoundsWrapper`` in the continuous mode and
``AssertOutOfBoundsWrapper`` in the discrete mode, then ``OrderEnforcingWrapper``.
"""

from __future__ import annotations

from typing import Any

from depp_envs.core.parallel import make_env_functions

_ENTRY = "depp_envs.continuous_pp.env:ContinuousPredatorPrey"

parallel_env, raw_env, _continuous_env = make_env_functions(_ENTRY, continuous=True)
_, _, _discrete_env = make_env_functions(_ENTRY, continuous=False)


def env(**kwargs: Any) -> Any:
    """Wrapped AEC env: out-of-bounds clipping (continuous) or checking (discrete) + order enforcing."""
    if kwargs.get("action_mode", "continuous") == "discrete":
        return _discrete_env(**kwargs)
    return _continuous_env(**kwargs)


__all__ = ["env", "parallel_env", "raw_env"]
