"""StarCraft-style micro battles: SMAC v1's maps and agent interface without StarCraft II.

- :class:`BattleEnv`: the batched core (B battles of one map), registered as ``depp/Battle-<map>-v0``;
- :class:`StarCraft2Env`: SMAC's single-battle ``MultiAgentEnv`` interface for pymarl-style code;
- :class:`Scenario`: hand-placed battles for tests and experiments.

Rules: docs/reference/battle.md; user guide: docs/battle.md.
"""

from depp_envs.battle.data.maps import MAPS, MapSpec, Scenario, get_map, map_names
from depp_envs.battle.engine.sim import BattleSim
from depp_envs.battle.env import BattleEnv, agent_names
from depp_envs.battle.smac import StarCraft2Env

__all__ = ["MAPS", "BattleEnv", "BattleSim", "MapSpec", "Scenario", "StarCraft2Env", "agent_names", "get_map", "map_names"]
