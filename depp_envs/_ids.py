"""Every depp_envs id, registered at import (docs/reference/interfaces.md §2). One block per env family."""

from depp_envs.core.registration import register

# ---------------------------------------------------------------- Discrete Predator-Prey
_DPP_ENTRY = "depp_envs.predator_prey.env:DiscretePredatorPrey"
_DPP_MODULE = "depp_envs.discrete_pp_v0"

#: id -> (fixed keyword arguments, description)
DISCRETE_PP_IDS = {
    "depp/DiscretePP-v0": ({"preset": "pymarl2"}, "Discrete PP, pymarl2 setting: miscapture punishment 0 (DCG Fig. 2a)"),
    "depp/DiscretePP-punish-v0": ({"preset": "pred_prey_punish"}, "Discrete PP, punishment -2 (WQMIX pred_prey_punish, DCG Fig. 3)"),
    "depp/DiscretePP-punish1-v0": ({"preset": "dcg_punish_1"}, "Discrete PP, punishment -1 (DCG Fig. 2b)"),
    "depp/DiscretePP-punish1.25-v0": ({"preset": "dcg_punish_1_25"}, "Discrete PP, punishment -1.25 (DCG Fig. 2c)"),
    "depp/DiscretePP-punish1.5-v0": ({"preset": "dcg_punish_1_5"}, "Discrete PP, punishment -1.5 (DCG Fig. 2d)"),
}

_DPP_COORDINATION = "two predators must choose catch in the same step next to a stag; 8 agents, 5x5 views"
_DPP_PUNISHED = "relative overgeneralisation: a lone catch costs {p}, so agents learning from partners who explore learn never to catch"
#: id -> what makes it hard (the README's env table, ``depp envs --markdown``)
DISCRETE_PP_CHALLENGES = {
    "depp/DiscretePP-v0": _DPP_COORDINATION,
    "depp/DiscretePP-punish-v0": _DPP_PUNISHED.format(p=2),
    "depp/DiscretePP-punish1-v0": _DPP_PUNISHED.format(p=1),
    "depp/DiscretePP-punish1.25-v0": _DPP_PUNISHED.format(p=1.25),
    "depp/DiscretePP-punish1.5-v0": _DPP_PUNISHED.format(p=1.5),
}

for _env_id, (_kwargs, _description) in DISCRETE_PP_IDS.items():
    register(
        _env_id,
        entry_point=_DPP_ENTRY,
        module=_DPP_MODULE,
        kwargs=_kwargs,
        description=_description,
        challenge=DISCRETE_PP_CHALLENGES.get(_env_id, ""),
    )

__all__ = ["BATTLE_CHALLENGES", "DISCRETE_PP_CHALLENGES", "DISCRETE_PP_IDS", "register"]

# ---- battle (depp_envs/battle, docs/reference/battle.md): one id per SMAC map, open-field maps first
_BATTLE_MAPS = (
    "3m", "8m", "25m", "2s3z", "3s5z", "5m_vs_6m", "8m_vs_9m", "10m_vs_11m", "27m_vs_30m",
    "3s5z_vs_3s6z", "3s_vs_3z", "3s_vs_4z", "3s_vs_5z",
    "1c3s5z", "2s_vs_1sc", "2m_vs_1z", "corridor", "6h_vs_8z", "2c_vs_64zg", "so_many_baneling", "bane_vs_bane",
    "MMM", "MMM2",
)  # fmt: skip
#: map -> what makes it hard; "Easy" / "Hard" / "Super Hard" are the classes of Hu et al.'s tables
BATTLE_CHALLENGES = {
    "3m": "focus fire with 3 agents, equal armies (SMAC's introductory map)",
    "8m": "focus fire with 8 agents, equal armies",
    "25m": "25 agents and 31 actions each, equal armies",
    "2s3z": "Easy: two unit types; Zealots in front, Stalkers behind",
    "3s5z": "Easy: two unit types, 8 agents",
    "5m_vs_6m": "Hard: one Marine short; focus fire and pull damaged Marines back",
    "8m_vs_9m": "Hard: one Marine short, 8 agents",
    "10m_vs_11m": "Easy: one Marine short, 10 agents",
    "27m_vs_30m": "Super Hard: three Marines short, 27 agents, 1170-dim state",
    "3s5z_vs_3s6z": "Super Hard: one Zealot short, two unit types",
    "3s_vs_3z": "kiting: ranged Stalkers against melee Zealots",
    "3s_vs_4z": "kiting against one more Zealot",
    "3s_vs_5z": "Hard: kite 5 Zealots with 3 Stalkers for up to 250 steps",
    "1c3s5z": "Easy: three unit types, Colossus splash damage",
    "MMM": "three Terran types; the Medivac heals (its actions target allies)",
    "MMM2": "Super Hard: outnumbered Terran army with a Medivac healer",
    "2s_vs_1sc": "Easy: take turns drawing the static Spine Crawler's fire",
    "2m_vs_1z": "kite one Zealot with two Marines",
    "corridor": "Super Hard: 6 Zealots vs 24 Zerglings; hold the choke point between walls",
    "6h_vs_8z": "Super Hard: 6 Hydralisks vs 8 Zealots; focus fire while kiting",
    "2c_vs_64zg": "Hard: 2 Colossi vs 64 Zerglings; cliff walking, 70 actions",
    "so_many_baneling": "7 Zealots vs 32 Banelings; spread out against splash explosions",
    "bane_vs_bane": "Hard: Banelings and Zerglings on both sides, 24 agents",
}
for _map in _BATTLE_MAPS:
    register(
        f"depp/Battle-{_map}-v0",
        entry_point="depp_envs.battle.env:BattleEnv",
        module="depp_envs.battle_v0",
        kwargs={"map_name": _map},
        description=f"SMAC map {_map} (micro battle, no StarCraft II)",
        challenge=BATTLE_CHALLENGES.get(_map, ""),
    )
register(
    "depp/Battle-custom-v0",
    entry_point="depp_envs.battle.env:BattleEnv",
    module="depp_envs.battle_v0",
    kwargs={"map_name": "custom"},
    description="user-defined micro battle: make(..., map=<dict or JSON path>) (docs/battle.md)",
    challenge="whatever your map sets up",
)

# ---------------------------------------------------------------- Continuous Predator-Prey
# FACMAC 3a / 6a / 9a with the heuristic prey; "-discrete" ids use the 5-action extension.
_CPP_ENTRY = "depp_envs.continuous_pp.env:ContinuousPredatorPrey"
_CPP_MODULE = "depp_envs.continuous_pp_v0"
for _scenario, (_n, _m, _l) in {"3a": (3, 1, 2), "6a": (6, 2, 4), "9a": (9, 3, 6)}.items():
    register(
        f"depp/ContinuousPP-{_scenario}-v0",
        entry_point=_CPP_ENTRY,
        module=_CPP_MODULE,
        kwargs={"scenario": _scenario, "action_mode": "continuous"},
        description=f"FACMAC continuous predator-prey {_scenario}: {_n} predators, {_m} prey, {_l} landmarks; Box(-1, 1, (2,)) forces",
        challenge="continuous 2-D forces; each prey flees to the point farthest from the predators, "
        "so they must close in together; view radius 1.5",
    )
    register(
        f"depp/ContinuousPP-{_scenario}-discrete-v0",
        entry_point=_CPP_ENTRY,
        module=_CPP_MODULE,
        kwargs={"scenario": _scenario, "action_mode": "discrete"},
        description=f"continuous predator-prey {_scenario} with 5 discrete unit forces (extension, not comparable with FACMAC)",
        challenge="the continuous task's pursuit with 5 fixed pushes instead of free forces",
    )
# ---------------------------------------------------------------- end Continuous Predator-Prey
