"""YAML presets (docs/reference/algorithms.md §7), loadable by name: ``load_preset("qmix")``.

A preset file holds ``algo`` (the algorithm name), an optional ``base`` preset it extends, a
``description`` and ``params`` (constructor keywords, in the reference's key names). Loading checks
the params against the algorithm's options (baselines/common/options.py): an unknown key, a value
an option's check refuses or values refused together is a ValueError naming the preset.
"""

from __future__ import annotations

from functools import cache
from pathlib import Path
from typing import Any

import yaml

CONFIG_DIR = Path(__file__).resolve().parent


def preset_names() -> list[str]:
    """Every shipped preset name."""
    return sorted(p.stem for p in CONFIG_DIR.glob("*.yaml"))


@cache
def _read(name: str) -> dict[str, Any]:
    path = CONFIG_DIR / f"{name}.yaml"
    if not path.is_file():
        raise ValueError(f"unknown preset {name!r}; available presets: {', '.join(preset_names())}")
    with path.open() as fh:
        raw = yaml.safe_load(fh) or {}
    if "algo" not in raw and "base" not in raw:
        raise ValueError(f"preset {name!r} ({path}) names no 'algo' and no 'base'")
    return raw


def load_preset(name: str) -> dict[str, Any]:
    """``{"name", "algo", "description", "params"}`` of preset ``name`` with its ``base`` chain merged."""
    chain: list[dict[str, Any]] = []
    seen: set[str] = set()
    current: str | None = name
    while current is not None:
        if current in seen:
            raise ValueError(f"preset {name!r}: circular 'base' chain through {current!r}")
        seen.add(current)
        raw = _read(current)
        chain.append(raw)
        current = raw.get("base")
    params: dict[str, Any] = {}
    algo = None
    for raw in reversed(chain):
        params.update(raw.get("params") or {})
        algo = raw.get("algo", algo)
    check_params(name, algo, params)
    return {"name": name, "algo": algo, "description": chain[0].get("description", ""), "params": params}


def check_params(name: str, algo: Any, params: dict[str, Any]) -> None:
    """Refuse a preset whose algorithm is unknown or whose params its options do not accept (names and values)."""
    from baselines.algos import algo_class

    try:
        algo_class(str(algo)).check_options(params, owner=f"preset {name!r} ({algo})")
    except (TypeError, ValueError, NotImplementedError) as error:
        raise ValueError(str(error) if str(error).startswith("preset") else f"preset {name!r}: {error}") from error
