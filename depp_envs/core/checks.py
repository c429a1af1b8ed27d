"""Checks of configuration values, shared by every task: one wording for every error.

Each check returns the value as a plain Python type or raises a ``ValueError`` naming the env, the
key, the value and what is allowed (``"battle: reward_scale_rate must be a finite number > 0,
got 0"``). Numpy scalars count as the Python type they hold; bools are never numbers.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from typing import Any

import numpy as np


def _prefix(where: str) -> str:
    return f"{where}: " if where else ""


def is_integer(value: Any) -> bool:
    """True for Python and numpy integers, False for bools."""
    return isinstance(value, (int, np.integer)) and not isinstance(value, (bool, np.bool_))


def is_real(value: Any) -> bool:
    """True for Python and numpy integers and floats, False for bools, strings and complex numbers."""
    return isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(value, (bool, np.bool_))


def holds_bool(value: Any) -> bool:
    """True if ``value`` is a bool or a (nested) list / tuple holding one (numpy would make it an int)."""
    if isinstance(value, (bool, np.bool_)):
        return True
    return isinstance(value, (list, tuple)) and any(holds_bool(v) for v in value)


def check_bool(where: str, name: str, value: Any) -> bool:
    """``value`` as a bool; only True / False (or numpy bools) are accepted."""
    if not isinstance(value, (bool, np.bool_)):
        raise ValueError(f"{_prefix(where)}{name} must be True or False, got {value!r}")
    return bool(value)


def _bounds_text(minimum: float | None, maximum: float | None, above: float | None) -> str:
    parts = []
    if above is not None:
        parts.append(f"> {above:g}")
    if minimum is not None:
        parts.append(f">= {minimum:g}")
    if maximum is not None:
        parts.append(f"<= {maximum:g}")
    return " and ".join(parts)


def check_int(where: str, name: str, value: Any, *, minimum: int | None = None, maximum: int | None = None) -> int:
    """``value`` as an int within ``[minimum, maximum]`` (each bound optional)."""
    bounds = _bounds_text(minimum, maximum, None)
    wanted = f"an int {bounds}".rstrip()
    if not is_integer(value):
        raise ValueError(f"{_prefix(where)}{name} must be {wanted}, got {value!r}")
    if (minimum is not None and value < minimum) or (maximum is not None and value > maximum):
        raise ValueError(f"{_prefix(where)}{name} must be {wanted}, got {value!r}")
    return int(value)


def check_real(
    where: str,
    name: str,
    value: Any,
    *,
    minimum: float | None = None,
    maximum: float | None = None,
    above: float | None = None,
) -> float:
    """``value`` as a finite float within the bounds (``above``: strictly greater than)."""
    bounds = _bounds_text(minimum, maximum, above)
    wanted = f"a finite number {bounds}".rstrip()
    try:
        x = float(value) if is_real(value) else math.nan
    except OverflowError:  # an int beyond float's range
        x = math.inf
    if not math.isfinite(x):
        raise ValueError(f"{_prefix(where)}{name} must be {wanted}, got {value!r}")
    if (minimum is not None and x < minimum) or (maximum is not None and x > maximum) or (above is not None and x <= above):
        raise ValueError(f"{_prefix(where)}{name} must be {wanted}, got {value!r}")
    return x


def check_seed(where: str, seed: Any) -> int | None:
    """A reset seed: None or an int >= 0 (numpy integers included), as a Python int."""
    if seed is None:
        return None
    if not is_integer(seed) or seed < 0:
        raise ValueError(f"{_prefix(where)}seed must be None or an int >= 0, got {seed!r}")
    return int(seed)


def check_choice(where: str, name: str, value: Any, choices: Iterable[Any]) -> Any:
    """``value`` if it is one of ``choices`` (compared with ==, types checked: 1 is not "1")."""
    allowed = tuple(choices)
    if isinstance(value, np.generic) and not isinstance(value, np.bool_):
        value = value.item()  # numpy strings and integers compare as their Python type
    if not any(type(value) is type(c) and value == c for c in allowed):
        raise ValueError(f"{_prefix(where)}{name} must be one of {', '.join(repr(c) for c in allowed)}, got {value!r}")
    return value


def check_text(where: str, name: str, value: Any, *, optional: bool = False) -> str | None:
    """``value`` if it is a string (or None where ``optional``)."""
    if value is None and optional:
        return None
    if not isinstance(value, str):
        wanted = "a string or None" if optional else "a string"
        raise ValueError(f"{_prefix(where)}{name} must be {wanted}, got {value!r}")
    return value
