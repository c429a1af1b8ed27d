"""Maps as data (battle.md §2): units per side, spawn points, enemy order, episode limit, terrain.

A :class:`MapSpec` describes a SMAC map; :func:`compile_map` turns it (or a test
:class:`Scenario`, §8.5) into a :class:`BattleLayout`: the fixed slot order of the units (§7.1),
their lattice spawn points (§2.4), the enemy orders and the unit-type bits (§7.6). The engine and
the features only ever read a ``BattleLayout``.

Part 1 provides the 13 open-field maps; part 2 adds the other 10 SMAC maps as more table rows
(plus their terrain grids and enemy-order kinds).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from depp_envs.battle.terrain import MAP_SIZE, Terrain
from depp_envs.battle.units import AIR, STRUCTURE, UNIT_TABLE

# ---------------------------------------------------------------------------------------- map types

#: battle.md §7.6: ally bit order (also the index type order), enemy bit order by default and with
#: ``fix_type_bits=True``. Single-type map types have no bits.
MAP_TYPES: dict[str, dict[str, tuple[str, ...]]] = {
    "marines": {"order": ("marine",), "ally": (), "enemy": (), "enemy_fixed": ()},
    "stalkers": {"order": ("stalker",), "ally": (), "enemy": (), "enemy_fixed": ()},
    "zealots": {"order": ("zealot",), "ally": (), "enemy": (), "enemy_fixed": ()},
    "hydralisks": {"order": ("hydralisk",), "ally": (), "enemy": (), "enemy_fixed": ()},
    "colossus": {"order": ("colossus",), "ally": (), "enemy": (), "enemy_fixed": ()},
    "stalkers_and_zealots": {
        "order": ("stalker", "zealot"),
        "ally": ("stalker", "zealot"),
        "enemy": ("zealot", "stalker"),  # SMAC derives enemy bits from SC2 type ids (Zealot 73 < Stalker 74)
        "enemy_fixed": ("stalker", "zealot"),
    },
    "colossi_stalkers_zealots": {
        "order": ("colossus", "stalker", "zealot"),
        "ally": ("colossus", "stalker", "zealot"),
        "enemy": ("colossus", "stalker", "zealot"),
        "enemy_fixed": ("colossus", "stalker", "zealot"),
    },
    "MMM": {
        "order": ("marauder", "marine", "medivac"),
        "ally": ("marauder", "marine", "medivac"),
        "enemy": ("marauder", "marine", "medivac"),
        "enemy_fixed": ("marauder", "marine", "medivac"),
    },
    "bane": {
        "order": ("baneling", "zergling"),
        "ally": ("baneling", "zergling"),
        "enemy": ("baneling", "zergling"),
        "enemy_fixed": ("baneling", "zergling"),
    },
}


# ---------------------------------------------------------------------------------------- map table


@dataclass(frozen=True)
class Group:
    """Units created at one spawn point: ``units`` is a tuple of ``(unit name, count)``."""

    point: tuple[float, float]
    units: tuple[tuple[str, int], ...]


@dataclass(frozen=True)
class EnemyOrder:
    """The enemy side's order at reset (battle.md §2.2, §5).

    ``kind="attack_move"`` sends every enemy to ``point`` (acquiring targets on the way);
    ``kind="none"`` leaves them without an order (they still acquire targets in range).
    Part 2 adds the map-specific kinds (random point, attack the Colossi).
    """

    kind: str = "attack_move"
    point: tuple[float, float] | None = None


@dataclass(frozen=True)
class MapSpec:
    """One SMAC map: both sides' spawn groups, episode limit (agent steps), races, type bits, terrain."""

    name: str
    allies: tuple[Group, ...]
    enemies: tuple[Group, ...]
    limit: int
    races: tuple[str, str]
    map_type: str
    terrain: str
    enemy_order: EnemyOrder


def _same(point_a, point_e, units, limit, races, map_type, terrain="band", enemy_units=None) -> dict:
    return {
        "allies": (Group(point_a, units),),
        "enemies": (Group(point_e, enemy_units or units),),
        "limit": limit,
        "races": races,
        "map_type": map_type,
        "terrain": terrain,
        "enemy_order": EnemyOrder("attack_move", point_a),
    }


_A, _E = (9.0, 16.0), (23.0, 16.0)

#: battle.md §2.1 / §2.2: the 13 open-field maps of part 1
MAPS: dict[str, MapSpec] = {
    name: MapSpec(name=name, **data)
    for name, data in {
        "3m": _same(_A, _E, (("marine", 3),), 60, ("T", "T"), "marines"),
        "8m": _same(_A, _E, (("marine", 8),), 120, ("T", "T"), "marines"),
        "25m": _same(_A, _E, (("marine", 25),), 150, ("T", "T"), "marines"),
        "2s3z": _same(_A, _E, (("stalker", 2), ("zealot", 3)), 120, ("P", "P"), "stalkers_and_zealots"),
        "3s5z": _same(_A, _E, (("stalker", 3), ("zealot", 5)), 150, ("P", "P"), "stalkers_and_zealots"),
        "5m_vs_6m": _same(_A, _E, (("marine", 5),), 70, ("T", "T"), "marines", enemy_units=(("marine", 6),)),
        "8m_vs_9m": _same(_A, _E, (("marine", 8),), 120, ("T", "T"), "marines", enemy_units=(("marine", 9),)),
        "10m_vs_11m": _same(_A, _E, (("marine", 10),), 150, ("T", "T"), "marines", enemy_units=(("marine", 11),)),
        "27m_vs_30m": _same(_A, _E, (("marine", 27),), 180, ("T", "T"), "marines", enemy_units=(("marine", 30),)),
        "3s5z_vs_3s6z": _same(
            _A, _E, (("stalker", 3), ("zealot", 5)), 170, ("P", "P"), "stalkers_and_zealots", enemy_units=(("stalker", 3), ("zealot", 6))
        ),
        "3s_vs_3z": _same(_A, _E, (("stalker", 3),), 150, ("P", "P"), "stalkers", "open", enemy_units=(("zealot", 3),)),
        "3s_vs_4z": _same(_A, _E, (("stalker", 3),), 200, ("P", "P"), "stalkers", "open", enemy_units=(("zealot", 4),)),
        "3s_vs_5z": _same(_A, _E, (("stalker", 3),), 250, ("P", "P"), "stalkers", "open", enemy_units=(("zealot", 5),)),
    }.items()
}


def map_names() -> list[str]:
    """The provided map names, in registry order."""
    return list(MAPS)


def get_map(name: str) -> MapSpec:
    """The :class:`MapSpec` of a map name, with a clear error for unknown names."""
    try:
        return MAPS[name]
    except KeyError:
        raise ValueError(f"unknown map_name {name!r}; available maps: {', '.join(MAPS)}") from None


# ---------------------------------------------------------------------------------------- scenarios


@dataclass
class Scenario:
    """A hand-placed battle for tests and experiments (battle.md §8.5).

    Args:
        units: ``(unit name, side, x, y)`` per unit, side ``"ally"`` or ``"enemy"``; slots follow this
            order within each side (allies first).
        terrain: ``"band"``, ``"open"`` or a 32-row grid.
        attack_point: enemy attack-move point (None: enemies get no order).
        enemy_ai: False makes enemies order-driven like allies (passive dummies unless ``orders`` say otherwise).
        orders: initial orders per slot: ``("attack", slot)``, ``("move", (x, y))`` or ``("stop",)``.
        termination: False disables win/loss/draw termination (the episode then ends only on the limit).
        limit: episode limit in agent steps.
        map_type: unit-type bits as for that SMAC map type (None: no bits if one unit type, else
            one bit per distinct type in type-id order, the same on both sides).
        races: ``(ally race, enemy race)``; None derives them from the first unit of each side.
        name: shown in reprs and renders.
    """

    units: list[tuple[str, str, float, float]]
    terrain: str | list[str] = "open"
    attack_point: tuple[float, float] | None = None
    enemy_ai: bool = False
    orders: dict[int, tuple] = field(default_factory=dict)
    termination: bool = True
    limit: int = 1000
    map_type: str | None = None
    races: tuple[str, str] | None = None
    name: str = "scenario"


# ---------------------------------------------------------------------------------------- compiled layout


@dataclass
class BattleLayout:
    """Everything the engine and the features need about one map, with units in slot order (§7.1)."""

    name: str
    terrain: Terrain
    type_ids: np.ndarray  # (U,) int
    is_enemy: np.ndarray  # (U,) bool
    base_x: np.ndarray  # (U,) spawn points before jitter
    base_y: np.ndarray
    n_agents: int
    n_enemies: int
    limit: int
    races: tuple[str, str]
    map_type: str
    unit_type_bits: int
    bit_index: np.ndarray  # (U,) index of the unit's type bit (-1: no bits)
    enemy_ai: bool
    amove_x: np.ndarray  # (U,) attack-move point (nan: no attack-move order)
    amove_y: np.ndarray
    initial_orders: dict[int, tuple]
    termination: bool
    jitter_allowed: np.ndarray  # (U,) bool (structures get no spawn jitter)
    random_params: int = 0  # uniforms drawn per reset for the map's random parameters (§8.2)
    type_names: list[str] = field(default_factory=list)

    @property
    def n_units(self) -> int:
        return int(self.type_ids.shape[0])

    @property
    def max_reward(self) -> float:
        """battle.md §2.1 before the reward_death_value / reward_win terms: enemy HP + shields."""
        enemy = self.type_ids[self.n_agents :]
        return float(np.sum(UNIT_TABLE.hp[enemy] + UNIT_TABLE.shield[enemy]))


def lattice_offsets(pitch: float, mirror: bool) -> np.ndarray:
    """§2.4 S3: candidate offsets (i p, j p), -12 <= i, j <= 12, by (radius, angle in [0, 2 pi))."""
    cands = []
    for i in range(-12, 13):
        for j in range(-12, 13):
            angle = math.atan2(j, i) % (2 * math.pi)
            cands.append((i * i + j * j, angle, i, j))
    cands.sort()
    offsets = np.array([(i * pitch, j * pitch) for _, _, i, j in cands], dtype=np.float64)
    return -offsets if mirror else offsets


def _spawn_group(point, type_ids: list[int], mirror: bool, terrain: Terrain) -> list[tuple[float, float]]:
    radii = [UNIT_TABLE.radius[t] for t in type_ids if UNIT_TABLE.mobility[t] != AIR]
    if not radii:
        radii = [UNIT_TABLE.radius[t] for t in type_ids]
    pitch = 2.0 * max(radii) + 0.05
    offsets = lattice_offsets(pitch, mirror)
    px, py = point
    used = np.zeros(len(offsets), dtype=bool)
    points = []
    for t in type_ids:
        for k in range(len(offsets)):
            if used[k]:
                continue
            x, y = px + offsets[k, 0], py + offsets[k, 1]
            inside = 0.0 <= x < MAP_SIZE and 0.0 <= y < MAP_SIZE
            if inside and terrain.traversable(int(UNIT_TABLE.mobility[t]), np.array([x]), np.array([y]))[0]:
                used[k] = True
                points.append((x, y))
                break
        else:
            raise ValueError(f"no free spawn point for a {UNIT_TABLE.names[t]} around {point}")
    return points


def _bits(map_type: str, fix_type_bits: bool) -> tuple[tuple[str, ...], tuple[str, ...]]:
    spec = MAP_TYPES[map_type]
    return spec["ally"], spec["enemy_fixed"] if fix_type_bits else spec["enemy"]


def compile_map(spec: MapSpec, *, fix_type_bits: bool = False, path_planning: bool = True) -> BattleLayout:
    """Slot order, spawn points, enemy orders and type bits of a SMAC map."""
    if spec.map_type not in MAP_TYPES:
        raise ValueError(f"unknown map_type {spec.map_type!r}; known: {', '.join(MAP_TYPES)}")
    terrain = Terrain(spec.terrain, path_planning=path_planning)
    order = MAP_TYPES[spec.map_type]["order"]

    def rank(name: str) -> int:
        return order.index(name) if name in order else 0

    sides = []
    for mirror, groups in ((False, spec.allies), (True, spec.enemies)):
        entries = []  # (type rank, group index, spawn slot, type id, x, y)
        for g_index, group in enumerate(groups):
            names = sorted((name for name, count in group.units for _ in range(count)), key=rank)
            type_ids = [UNIT_TABLE.id_of(n) for n in names]
            points = _spawn_group(group.point, type_ids, mirror, terrain)
            for slot, (t, (x, y)) in enumerate(zip(type_ids, points)):
                entries.append((rank(UNIT_TABLE.names[t]), g_index, slot, t, x, y))
        entries.sort(key=lambda e: e[:3])
        sides.append(entries)
    allies, enemies = sides
    units = allies + enemies
    type_ids = np.array([e[3] for e in units], dtype=np.int64)
    n_a, n_e = len(allies), len(enemies)
    ally_bits, enemy_bits = _bits(spec.map_type, fix_type_bits)
    bit_index = np.full(n_a + n_e, -1, dtype=np.int64)
    for k, t in enumerate(type_ids):
        bits = ally_bits if k < n_a else enemy_bits
        if bits:
            bit_index[k] = bits.index(UNIT_TABLE.names[t])
    amove_x = np.full(n_a + n_e, np.nan)
    amove_y = np.full(n_a + n_e, np.nan)
    if spec.enemy_order.kind == "attack_move":
        amove_x[n_a:], amove_y[n_a:] = spec.enemy_order.point
    elif spec.enemy_order.kind != "none":
        raise NotImplementedError(f"enemy order kind {spec.enemy_order.kind!r} (simulator part 2)")
    return BattleLayout(
        name=spec.name,
        terrain=terrain,
        type_ids=type_ids,
        is_enemy=np.arange(n_a + n_e) >= n_a,
        base_x=np.array([e[4] for e in units]),
        base_y=np.array([e[5] for e in units]),
        n_agents=n_a,
        n_enemies=n_e,
        limit=spec.limit,
        races=spec.races,
        map_type=spec.map_type,
        unit_type_bits=len(ally_bits),
        bit_index=bit_index,
        enemy_ai=True,
        amove_x=amove_x,
        amove_y=amove_y,
        initial_orders={},
        termination=True,
        jitter_allowed=UNIT_TABLE.mobility[type_ids] != STRUCTURE,
        type_names=[UNIT_TABLE.names[t] for t in type_ids],
    )


def compile_scenario(scenario: Scenario, *, fix_type_bits: bool = False, path_planning: bool = True) -> BattleLayout:
    """The :class:`BattleLayout` of a hand-placed :class:`Scenario` (units at their given points)."""
    for k, unit in enumerate(scenario.units):
        if len(unit) != 4 or unit[1] not in ("ally", "enemy"):
            raise ValueError(f"scenario unit {k} must be (unit name, 'ally' | 'enemy', x, y), got {unit!r}")
        UNIT_TABLE.id_of(unit[0])
    allies = [u for u in scenario.units if u[1] == "ally"]
    enemies = [u for u in scenario.units if u[1] == "enemy"]
    if not allies or not enemies:
        raise ValueError("a scenario needs at least one ally and one enemy unit")
    units = allies + enemies
    terrain = Terrain(scenario.terrain, path_planning=path_planning)
    type_ids = np.array([UNIT_TABLE.id_of(u[0]) for u in units], dtype=np.int64)
    n_a, n_e = len(allies), len(enemies)
    bit_index = np.full(n_a + n_e, -1, dtype=np.int64)
    if scenario.map_type is not None:
        ally_bits, enemy_bits = _bits(scenario.map_type, fix_type_bits)
        for k, t in enumerate(type_ids):
            bits = ally_bits if k < n_a else enemy_bits
            if bits:
                bit_index[k] = bits.index(UNIT_TABLE.names[t])
        n_bits = len(ally_bits)
        map_type = scenario.map_type
    else:
        distinct = sorted(set(type_ids.tolist()))
        n_bits = len(distinct) if len(distinct) > 1 else 0
        if n_bits:
            bit_index[:] = [distinct.index(t) for t in type_ids]
        map_type = "scenario"
    races = scenario.races or (UNIT_TABLE.rows[type_ids[0]].race, UNIT_TABLE.rows[type_ids[n_a]].race)
    amove_x = np.full(n_a + n_e, np.nan)
    amove_y = np.full(n_a + n_e, np.nan)
    if scenario.attack_point is not None:
        amove_x[n_a:], amove_y[n_a:] = scenario.attack_point
    for slot in scenario.orders:
        if not 0 <= slot < n_a + n_e:
            raise ValueError(f"scenario order for slot {slot}: slots are 0..{n_a + n_e - 1}")
    return BattleLayout(
        name=scenario.name,
        terrain=terrain,
        type_ids=type_ids,
        is_enemy=np.arange(n_a + n_e) >= n_a,
        base_x=np.array([float(u[2]) for u in units]),
        base_y=np.array([float(u[3]) for u in units]),
        n_agents=n_a,
        n_enemies=n_e,
        limit=int(scenario.limit),
        races=races,
        map_type=map_type,
        unit_type_bits=n_bits,
        bit_index=bit_index,
        enemy_ai=bool(scenario.enemy_ai),
        amove_x=amove_x,
        amove_y=amove_y,
        initial_orders=dict(scenario.orders),
        termination=bool(scenario.termination),
        jitter_allowed=UNIT_TABLE.mobility[type_ids] != STRUCTURE,
        type_names=[UNIT_TABLE.names[t] for t in type_ids],
    )
