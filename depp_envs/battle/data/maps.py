"""Maps as data (docs/reference/battle.md §2): units per side, spawn points, enemy order, episode limit, terrain.

A :class:`MapSpec` describes a SMAC map; :func:`compile_map` turns it (or a test
:class:`Scenario`, §8.5) into a :class:`BattleLayout`: the fixed slot order of the units (§7.1),
their lattice spawn points (§2.4), the enemy orders and the unit-type bits (§7.6). The engine and
the features only ever read a ``BattleLayout``.

The 13 open-field maps come first; the SMAC maps with walls are more table rows (their grids are
in :mod:`depp_envs.battle.data.layouts`) with the enemy-order kinds they need.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from depp_envs.battle.data.units import AIR, STRUCTURE, UNIT_TABLE
from depp_envs.battle.world.terrain import MAP_SIZE, Terrain
from depp_envs.core.checks import is_integer, is_real

# ---------------------------------------------------------------------------------------- map types

#: docs/reference/battle.md §7.6: ally bit order (also the index type order), enemy bit order by default and with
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
    """The enemy side's order at reset (docs/reference/battle.md §2.2, §5).

    ``kind="attack_move"`` sends every enemy to ``point`` (acquiring targets on the way);
    ``kind="none"`` leaves them without an order (they still acquire targets in range);
    ``kind="random_point"`` attack-moves to ``point + u * span`` with u ~ U[0, 1) drawn at each
    reset (2m_vs_1z, §2.2 / §8.2); ``kind="attack_colossi"`` makes every enemy attack the nearest
    alive ally Colossus (2c_vs_64zg, §5 E7).
    """

    kind: str = "attack_move"
    point: tuple[float, float] | None = None
    span: tuple[float, float] = (0.0, 0.0)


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

#: docs/reference/battle.md §2.1 / §2.2: the 13 open-field maps
MAPS: dict[str, MapSpec] = {
    name: MapSpec(name=name, **data)
    for name, data in {
        "3m": _same(_A, _E, (("marine", 3),), 60, ("T", "T"), "marines"),
        "8m": _same(_A, _E, (("marine", 8),), 120, ("T", "T"), "marines"),
        "25m": _same(_A, _E, (("marine", 25),), 150, ("T", "T"), "marines"),
        "2s3z": _same(_A, _E, (("stalker", 2), ("zealot", 3)), 120, ("P", "P"), "stalkers_and_zealots"),
        "3s5z": _same(_A, _E, (("stalker", 3), ("zealot", 5)), 150, ("P", "P"), "stalkers_and_zealots"),
        "1c3s5z": _same(_A, _E, (("colossus", 1), ("stalker", 3), ("zealot", 5)), 180, ("P", "P"), "colossi_stalkers_zealots"),
        "MMM": _same(_A, _E, (("medivac", 1), ("marauder", 2), ("marine", 7)), 150, ("T", "T"), "MMM"),
        "MMM2": _same(
            _A,
            _E,
            (("medivac", 1), ("marauder", 2), ("marine", 7)),
            180,
            ("T", "T"),
            "MMM",
            enemy_units=(("medivac", 1), ("marauder", 3), ("marine", 8)),
        ),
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


def _special(allies, enemies, limit, races, map_type, terrain, order) -> dict:
    return {
        "allies": tuple(Group(p, u) for p, u in allies),
        "enemies": tuple(Group(p, u) for p, u in enemies),
        "limit": limit,
        "races": races,
        "map_type": map_type,
        "terrain": terrain,
        "enemy_order": order,
    }


#: docs/reference/battle.md §2.1 / §2.2: maps with walls whose units and mechanics exist in the engine
MAPS.update(
    {
        name: MapSpec(name=name, **data)
        for name, data in {
            "2s_vs_1sc": _special(
                [((11.12, 10.34), (("stalker", 1),)), ((16.98, 10.37), (("stalker", 1),))],
                [((13.92, 20.04), (("spine_crawler", 1),))],
                300, ("P", "Z"), "stalkers", "2s_vs_1sc", EnemyOrder("none"),
            ),
            "corridor": _special(
                [((19.04, 19.12), (("zealot", 6),))],
                [((27.91, 28.24), (("zergling", 24),))],
                400, ("P", "Z"), "zealots", "corridor", EnemyOrder("attack_move", (4.47, 4.33)),
            ),
            "6h_vs_8z": _special(
                [((14.60, 9.49), (("hydralisk", 6),))],
                [((14.41, 16.76), (("zealot", 8),))],
                150, ("Z", "P"), "hydralisks", "6h_vs_8z", EnemyOrder("attack_move", (14.60, 9.49)),
            ),
            "2c_vs_64zg": _special(
                [((16.0, 16.0), (("colossus", 2),))],
                [((16.0, 9.0), (("zergling", 64),))],
                400, ("P", "Z"), "colossus", "2c_vs_64zg", EnemyOrder("attack_colossi"),
            ),
            "so_many_baneling": _special(
                [((11.47, 12.02), (("zealot", 7),))],
                [((27.91, 28.24), (("baneling", 32),))],
                100, ("P", "Z"), "zealots", "so_many_baneling", EnemyOrder("attack_move", (4.47, 4.33)),
            ),
            "bane_vs_bane": _special(
                [((16.0, 11.0), (("zergling", 20),)), ((16.0, 8.0), (("baneling", 4),))],
                [((16.0, 21.0), (("zergling", 20),)), ((16.0, 24.0), (("baneling", 4),))],
                200, ("Z", "Z"), "bane", "octagon", EnemyOrder("attack_move", (16.0, 8.0)),
            ),
            "2m_vs_1z": _special(
                [((13.0, 12.0), (("marine", 1),)), ((19.0, 12.0), (("marine", 1),))],
                [((16.0, 19.0), (("zealot", 1),))],
                150, ("T", "P"), "marines", "octagon", EnemyOrder("random_point", (13.0, 12.0), (6.0, 0.0)),
            ),
        }.items()
    }
)  # fmt: skip


# ---------------------------------------------------------------------------------------- custom maps

_CUSTOM_KEYS = {"name", "allies", "enemies", "limit", "terrain", "enemy_order", "races", "map_type"}
_ORDER_KINDS = ("attack_move", "none", "random_point", "attack_colossi")


#: the most units one side may have (SMAC's largest side is 2c_vs_64zg's 64 Zerglings)
MAX_UNITS_PER_SIDE = 128


def _is_pair_of_reals(value) -> bool:
    if isinstance(value, np.ndarray):
        value = value.tolist()
    return isinstance(value, (list, tuple)) and len(value) == 2 and all(is_real(v) for v in value)


def _check_mobile_ally(name: str, where: str) -> None:
    # allies are agents; SMAC defines no agent features (cooldown normaliser, moves) for structures
    if UNIT_TABLE.mobility[UNIT_TABLE.id_of(name)] == STRUCTURE:
        raise ValueError(f"{where}: {name!r} is a static structure and can only be an enemy (allies are agents)")


def _point(value, where: str) -> tuple[float, float]:
    if not _is_pair_of_reals(value):
        raise ValueError(f"custom map: {where} must be a point [x, y] of two numbers, got {value!r}")
    x, y = float(value[0]), float(value[1])
    if not (0.0 <= x < MAP_SIZE and 0.0 <= y < MAP_SIZE):
        raise ValueError(f"custom map: {where} {value!r} lies outside the map [0, {MAP_SIZE})^2")
    return x, y


def _groups(value, side: str) -> tuple[Group, ...]:
    if not isinstance(value, (list, tuple)) or not value:
        raise ValueError(f"custom map: '{side}' must be a non-empty list of groups {{'point': [x, y], 'units': {{name: count}}}}")
    groups = []
    total = 0
    for k, g in enumerate(value):
        where = f"{side}[{k}]"
        if not isinstance(g, dict) or set(g) != {"point", "units"}:
            raise ValueError(f"custom map: {where} must be a dict with exactly the keys 'point' and 'units', got {g!r}")
        units = g["units"]
        items = list(units.items()) if isinstance(units, dict) else units
        if not isinstance(items, (list, tuple)) or not items:
            raise ValueError(f"custom map: {where}['units'] must map unit names to counts, e.g. {{'marine': 3}}")
        parsed = []
        for item in items:
            if not isinstance(item, (list, tuple)) or len(item) != 2:
                raise ValueError(f"custom map: {where}['units'] entry {item!r} must be (unit name, count)")
            name, count = item
            if not isinstance(name, str):
                raise ValueError(f"custom map: {where}['units']: unit names must be strings, got {name!r}")
            if side == "allies":
                _check_mobile_ally(name, f"custom map: {where}")
            else:
                UNIT_TABLE.id_of(name)
            if not is_integer(count) or not 1 <= count <= MAX_UNITS_PER_SIDE:
                raise ValueError(f"custom map: {where}: the count of {name!r} must be an int in [1, {MAX_UNITS_PER_SIDE}], got {count!r}")
            total += int(count)
            parsed.append((name, int(count)))
        groups.append(Group(_point(g["point"], f"{where}['point']"), tuple(parsed)))
    if total > MAX_UNITS_PER_SIDE:
        raise ValueError(f"custom map: '{side}' has {total} units; a side may have at most {MAX_UNITS_PER_SIDE}")
    return tuple(groups)


def custom_map(data) -> MapSpec:
    """A :class:`MapSpec` from the user-defined map format (a dict, or a path to a JSON file).

    Keys: ``allies`` and ``enemies`` (lists of spawn groups ``{"point": [x, y], "units": {name:
    count}}``), ``limit`` (episode limit in agent steps), optional ``terrain`` (``"band"``,
    ``"open"`` (default), a SMAC layout name such as ``"corridor"``, or 32 strings of 32 cells in
    the §2.3 legend, row y = 31 first), optional ``enemy_order`` (``{"kind": "attack_move", "point":
    [x, y]}`` (default: the first ally group's point), ``{"kind": "none"}``, ``{"kind":
    "random_point", "point": [x, y], "span": [dx, dy]}`` or ``{"kind": "attack_colossi"}``),
    optional ``races`` (``["T", "Z"]``; default: the race of each side's first unit), optional
    ``map_type`` (a SMAC map type for its type bits; default: one bit per distinct unit type,
    none if there is only one), optional ``name``.
    """
    if isinstance(data, (str, bytes)) or hasattr(data, "__fspath__"):
        import json
        from pathlib import Path

        path = Path(data)
        try:
            data = json.loads(path.read_text())
        except (OSError, ValueError) as exc:
            raise ValueError(f"custom map: cannot read JSON map file {str(path)!r}: {exc}") from None
    if not isinstance(data, dict):
        raise ValueError(f"custom map: map must be a dict or a path to a JSON file, got {type(data).__name__}")
    unknown = set(data) - _CUSTOM_KEYS
    if unknown:
        raise ValueError(f"custom map: unknown keys {sorted(unknown)}; allowed: {sorted(_CUSTOM_KEYS)}")
    for key in ("allies", "enemies", "limit"):
        if key not in data:
            raise ValueError(f"custom map: missing required key {key!r}")
    allies = _groups(data["allies"], "allies")
    enemies = _groups(data["enemies"], "enemies")
    limit = data["limit"]
    if not is_integer(limit) or limit < 1:
        raise ValueError(f"custom map: 'limit' must be a positive int (agent steps), got {limit!r}")
    name = data.get("name", "custom")
    if not isinstance(name, str) or not name:
        raise ValueError(f"custom map: 'name' must be a non-empty string, got {name!r}")
    terrain = data.get("terrain", "open")
    if isinstance(terrain, (list, tuple)):
        terrain = list(terrain)
        if not all(isinstance(row, str) for row in terrain):
            raise ValueError(f"custom map: 'terrain' as a grid must be {MAP_SIZE} strings, got {terrain!r}")
    elif not isinstance(terrain, str):
        raise ValueError(f"custom map: 'terrain' must be a layout name or a grid of {MAP_SIZE} strings, got {terrain!r}")
    try:
        Terrain(terrain)
    except ValueError as exc:
        raise ValueError(f"custom map: bad 'terrain': {exc}") from None
    order = data.get("enemy_order", {"kind": "attack_move", "point": list(allies[0].point)})
    if not isinstance(order, dict) or order.get("kind") not in _ORDER_KINDS:
        raise ValueError(f"custom map: 'enemy_order' must be a dict with 'kind' one of {_ORDER_KINDS}, got {order!r}")
    kind = order["kind"]
    extra = set(order) - {"kind", "point", "span"}
    if extra:
        raise ValueError(f"custom map: unknown enemy_order keys {sorted(extra)}")
    point = _point(order["point"], "enemy_order['point']") if kind in ("attack_move", "random_point") else None
    span = (0.0, 0.0)
    if kind == "random_point":
        sp = order.get("span")
        ok = _is_pair_of_reals(sp) and all(math.isfinite(float(v)) and float(v) >= 0.0 for v in sp)
        if not ok:
            raise ValueError(f"custom map: a random_point order needs 'span': [dx, dy], two finite numbers >= 0, got {sp!r}")
        span = (float(sp[0]), float(sp[1]))
    names = [n for side in (allies, enemies) for g in side for n, _ in g.units]
    if kind == "attack_colossi" and not any(n == "colossus" for g in allies for n, _ in g.units):
        raise ValueError("custom map: an 'attack_colossi' enemy order needs at least one ally Colossus")
    races = data.get("races")
    if races is None:
        races = tuple(UNIT_TABLE.rows[UNIT_TABLE.id_of(side[0].units[0][0])].race for side in (allies, enemies))
    elif not (isinstance(races, (list, tuple)) and len(races) == 2 and all(r in ("T", "P", "Z") for r in races)):
        raise ValueError(f"custom map: 'races' must be two of 'T', 'P', 'Z', got {races!r}")
    map_type = data.get("map_type", "auto")
    if map_type != "auto":
        if map_type not in MAP_TYPES:
            raise ValueError(f"custom map: unknown map_type {map_type!r}; known: {', '.join(MAP_TYPES)} (or omit it)")
        missing = sorted(set(names) - set(MAP_TYPES[map_type]["order"]))
        if missing:
            raise ValueError(f"custom map: map_type {map_type!r} does not cover the unit types {missing}")
    return MapSpec(
        name=name,
        allies=allies,
        enemies=enemies,
        limit=int(limit),
        races=(str(races[0]), str(races[1])),
        map_type=map_type,
        terrain=terrain,
        enemy_order=EnemyOrder(kind, point, span),
    )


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
    """A hand-placed battle for tests and experiments (docs/reference/battle.md §8.5).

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
    random_span: tuple[float, float] = (0.0, 0.0)  # random_point order: enemy goal = amove + u * span
    enemy_order_kind: str = "attack_move"  # "attack_colossi": §5 E7 replaces the enemy AI
    type_names: list[str] = field(default_factory=list)

    @property
    def n_units(self) -> int:
        return int(self.type_ids.shape[0])

    @property
    def max_reward(self) -> float:
        """docs/reference/battle.md §2.1 before the reward_death_value / reward_win terms: enemy HP + shields."""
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
    if spec.map_type == "auto":  # custom maps: one bit per distinct unit type (type-id order), none if one type
        distinct = sorted({UNIT_TABLE.id_of(n) for side in (spec.allies, spec.enemies) for g in side for n, _ in g.units})
        names = tuple(UNIT_TABLE.names[t] for t in distinct)
        bits = names if len(names) > 1 else ()
        type_spec = {"order": names, "ally": bits, "enemy": bits, "enemy_fixed": bits}
    elif spec.map_type not in MAP_TYPES:
        raise ValueError(f"unknown map_type {spec.map_type!r}; known: {', '.join(MAP_TYPES)}")
    else:
        type_spec = MAP_TYPES[spec.map_type]
    terrain = Terrain(spec.terrain, path_planning=path_planning)
    order = type_spec["order"]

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
    ally_bits, enemy_bits = type_spec["ally"], type_spec["enemy_fixed" if fix_type_bits else "enemy"]
    bit_index = np.full(n_a + n_e, -1, dtype=np.int64)
    for k, t in enumerate(type_ids):
        bits = ally_bits if k < n_a else enemy_bits
        if bits:
            bit_index[k] = bits.index(UNIT_TABLE.names[t])
    amove_x = np.full(n_a + n_e, np.nan)
    amove_y = np.full(n_a + n_e, np.nan)
    random_params = 0
    random_span = (0.0, 0.0)
    if spec.enemy_order.kind in ("attack_move", "random_point"):
        amove_x[n_a:], amove_y[n_a:] = spec.enemy_order.point
        if spec.enemy_order.kind == "random_point":
            random_params, random_span = 1, spec.enemy_order.span
    elif spec.enemy_order.kind not in ("none", "attack_colossi"):
        raise NotImplementedError(f"enemy order kind {spec.enemy_order.kind!r}")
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
        random_params=random_params,
        random_span=random_span,
        enemy_order_kind=spec.enemy_order.kind,
        type_names=[UNIT_TABLE.names[t] for t in type_ids],
    )


def compile_scenario(scenario: Scenario, *, fix_type_bits: bool = False, path_planning: bool = True) -> BattleLayout:
    """The :class:`BattleLayout` of a hand-placed :class:`Scenario` (units at their given points)."""
    for k, unit in enumerate(scenario.units):
        if len(unit) != 4 or unit[1] not in ("ally", "enemy"):
            raise ValueError(f"scenario unit {k} must be (unit name, 'ally' | 'enemy', x, y), got {unit!r}")
        if unit[1] == "ally":
            _check_mobile_ally(unit[0], f"scenario unit {k}")
        else:
            UNIT_TABLE.id_of(unit[0])
    allies = [u for u in scenario.units if u[1] == "ally"]
    enemies = [u for u in scenario.units if u[1] == "enemy"]
    if not allies or not enemies:
        raise ValueError("a scenario needs at least one ally and one enemy unit")
    if max(len(allies), len(enemies)) > MAX_UNITS_PER_SIDE:
        raise ValueError(
            f"a scenario side may have at most {MAX_UNITS_PER_SIDE} units, got {len(allies)} allies and {len(enemies)} enemies"
        )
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
