"""Configuration of Discrete Predator-Prey: defaults, named presets and validation (docs/reference/discrete_pp.md §10-11).

The defaults are the values of pymarl2's ``stag_hunt.yaml`` (the "Discrete PP" setting), never
the reference code's own fallbacks. Keys that the reference knows but this implementation does not
support are accepted only at their default value, so that reference ``env_args`` can be passed
verbatim without silently changing the game.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from depp_envs.core.checks import check_bool, check_int, check_real

#: supported keys and their defaults (docs/reference/discrete_pp.md §10)
DEFAULTS: dict[str, Any] = {
    "world_shape": (10, 10),
    "n_agents": 8,
    "n_stags": 8,
    "n_hare": 0,
    "agent_obs": (2, 2),
    "capture_action": True,
    "capture_action_conditions": (2, 1),
    "capture_conditions": (0, 1),
    "capture_freezes": True,
    "capture_terminal": False,
    "remove_frozen": True,
    "miscapture_punishment": 0.0,
    "reward_stag": 10.0,
    "reward_hare": 1.0,
    "reward_collision": 0.0,
    "reward_time": 0.0,
    "episode_limit": 200,
    "p_stags_rest": 0.0,
    "p_hare_rest": 0.0,
    "prevent_cannibalism": True,
}

#: named presets: they differ only in ``miscapture_punishment`` (docs/reference/discrete_pp.md §11)
PRESETS: dict[str, dict[str, Any]] = {
    "pymarl2": {"miscapture_punishment": 0.0},
    "dcg_punish_1": {"miscapture_punishment": -1.0},
    "dcg_punish_1_25": {"miscapture_punishment": -1.25},
    "dcg_punish_1_5": {"miscapture_punishment": -1.5},
    "pred_prey_punish": {"miscapture_punishment": -2.0},
    "dcg_punish_2": {"miscapture_punishment": -2.0},
}

#: reference keys outside our scope: accepted only at these values
REFERENCE_ONLY: dict[str, Any] = {
    "agent_move_block": [0, 1, 2],
    "toroidal": False,
    "observe_state": False,
    "observe_walls": False,
    "observe_ids": False,
    "observe_one_hot": False,
    "directed_observations": False,
    "directed_cone_narrow": True,
    "directed_exta_actions": True,
    "mountain_slope": 0.0,
    "mountain_spawn": False,
    "mountain_agent_row": -1,
    "random_ghosts": False,
    "random_ghosts_prob": 0.5,
    "random_ghosts_mul": -1,
    "random_ghosts_indicator": False,
    "state_as_graph": False,
    "truncate_episodes": True,
    "intersection_global_view": False,
    "intersection_unknown": False,
    "print_caught_prey": False,
    "print_frozen_agents": False,
    "map_name": "stag_hunt",
}

#: reference keys whose value is ignored (pymarl passes a seed in env_args; use reset(seed=))
IGNORED_KEYS = ("seed",)

ENV_NAME = "discrete_pp"


@dataclass(frozen=True)
class DiscretePPConfig:
    """A validated configuration (every supported key of docs/reference/discrete_pp.md §10)."""

    world_shape: tuple[int, int]
    n_agents: int
    n_stags: int
    n_hare: int
    agent_obs: tuple[int, int]
    capture_action: bool
    capture_action_conditions: tuple[int, int]
    capture_conditions: tuple[int, int]
    capture_freezes: bool
    capture_terminal: bool
    remove_frozen: bool
    miscapture_punishment: float
    reward_stag: float
    reward_hare: float
    reward_collision: float
    reward_time: float
    episode_limit: int
    p_stags_rest: float
    p_hare_rest: float
    prevent_cannibalism: bool

    @property
    def n_prey(self) -> int:
        return self.n_stags + self.n_hare

    def as_dict(self) -> dict[str, Any]:
        return {name: getattr(self, name) for name in DEFAULTS}


def _int(name: str, value: Any, minimum: int) -> int:
    return check_int(ENV_NAME, name, value, minimum=minimum)


def _pair(name: str, value: Any, minimum: int) -> tuple[int, int]:
    if isinstance(value, (str, bytes)) or not hasattr(value, "__len__") or len(value) != 2:
        raise ValueError(f"{ENV_NAME}: {name} must be a pair of ints, e.g. [10, 10], got {value!r}")
    return (_int(f"{name}[0]", value[0], minimum), _int(f"{name}[1]", value[1], minimum))


def _bool(name: str, value: Any) -> bool:
    return check_bool(ENV_NAME, name, value)


def _real(name: str, value: Any) -> float:
    return check_real(ENV_NAME, name, value)


def _probability(name: str, value: Any) -> float:
    return check_real(ENV_NAME, name, value, minimum=0.0, maximum=1.0)


def _equals_default(value: Any, default: Any) -> bool:
    if isinstance(default, list):
        try:
            return sorted(int(v) for v in value) == sorted(default) and len(value) == len(default)
        except (TypeError, ValueError):
            return False
    if isinstance(default, bool):
        return isinstance(value, (bool, np.bool_)) and bool(value) == default
    if isinstance(default, str):
        return value == default
    if isinstance(value, (bool, np.bool_)):
        return False
    try:
        return float(value) == float(default)
    except (TypeError, ValueError):
        return False


def check_reference_keys(extra: dict[str, Any]) -> dict[str, Any]:
    """Accept reference-only keys at their default values; return what is left (unknown keys)."""
    left = {}
    for key, value in extra.items():
        if key in IGNORED_KEYS:
            continue
        if key in REFERENCE_ONLY:
            default = REFERENCE_ONLY[key]
            if not _equals_default(value, default):
                raise ValueError(
                    f"{ENV_NAME}: {key}={value!r} is not supported; this implementation only accepts the default "
                    f"{key}={default!r} (the reference option is outside the rules of docs/reference/discrete_pp.md)"
                )
            continue
        left[key] = value
    return left


def resolve_preset(preset: str | None) -> dict[str, Any]:
    """The keys fixed by a named preset (``None`` means ``"pymarl2"``)."""
    name = "pymarl2" if preset is None else preset
    if name not in PRESETS:
        raise ValueError(f"{ENV_NAME}: unknown preset {preset!r}; presets: {', '.join(PRESETS)}")
    return dict(PRESETS[name])


def build_config(values: dict[str, Any], episode_limit: int) -> DiscretePPConfig:
    """Validate the supported keys (``values`` holds every key of ``DEFAULTS`` but the episode limit)."""
    H, W = _pair("world_shape", values["world_shape"], 1)
    n_agents = _int("n_agents", values["n_agents"], 1)
    n_stags = _int("n_stags", values["n_stags"], 0)
    n_hare = _int("n_hare", values["n_hare"], 0)
    if n_stags + n_hare < 1:
        raise ValueError(f"{ENV_NAME}: there must be at least one prey, got n_stags={n_stags} and n_hare={n_hare}")
    entities = n_agents + n_stags + n_hare
    if entities > H * W:
        raise ValueError(
            f"{ENV_NAME}: {entities} entities (n_agents={n_agents}, n_stags={n_stags}, n_hare={n_hare}) do not fit "
            f"on a world_shape=[{H}, {W}] grid of {H * W} cells (at most one entity per cell)"
        )
    ry, rx = _pair("agent_obs", values["agent_obs"], 0)
    return DiscretePPConfig(
        world_shape=(H, W),
        n_agents=n_agents,
        n_stags=n_stags,
        n_hare=n_hare,
        agent_obs=(ry, rx),
        capture_action=_bool("capture_action", values["capture_action"]),
        capture_action_conditions=_pair("capture_action_conditions", values["capture_action_conditions"], 0),
        capture_conditions=_pair("capture_conditions", values["capture_conditions"], 0),
        capture_freezes=_bool("capture_freezes", values["capture_freezes"]),
        capture_terminal=_bool("capture_terminal", values["capture_terminal"]),
        remove_frozen=_bool("remove_frozen", values["remove_frozen"]),
        miscapture_punishment=_real("miscapture_punishment", values["miscapture_punishment"]),
        reward_stag=_real("reward_stag", values["reward_stag"]),
        reward_hare=_real("reward_hare", values["reward_hare"]),
        reward_collision=_real("reward_collision", values["reward_collision"]),
        reward_time=_real("reward_time", values["reward_time"]),
        episode_limit=int(episode_limit),
        p_stags_rest=_probability("p_stags_rest", values["p_stags_rest"]),
        p_hare_rest=_probability("p_hare_rest", values["p_hare_rest"]),
        prevent_cannibalism=_bool("prevent_cannibalism", values["prevent_cannibalism"]),
    )
