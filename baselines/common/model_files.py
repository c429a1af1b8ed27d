"""Reading a saved model without running code from it.

A model file is SB3's zip: a ``data`` part (JSON), ``policy.pth`` / ``policy.optimizer.pth`` /
``pytorch_variables.pth`` (tensors). SB3 stores the objects JSON cannot hold (spaces, classes,
schedules) as pickled ``":serialized:"`` entries and unpickles them at load, which runs whatever
code the file carries. depp-marl writes none: ``save`` describes the spaces and names the policy
by its alias (:func:`describe_space`, ``MultiAgentAlgorithm.save``), and :func:`read_model_file`
reads ``data`` with ``json`` only, after checking which algorithm the file is for, and the tensors
with ``torch.load(weights_only=True)``; it refuses non-finite weights.
"""

from __future__ import annotations

import io
import json
import math
import pathlib
import zipfile
from typing import Any

import numpy as np
import torch
from gymnasium import spaces

SERIALIZED = ":serialized:"


def describe_space(space: spaces.Space) -> dict[str, Any]:
    """A Box, Discrete or MultiDiscrete as plain data (what :func:`build_space` rebuilds)."""
    if isinstance(space, spaces.Box):
        return {"type": "Box", "low": space.low.tolist(), "high": space.high.tolist(), "dtype": str(space.dtype)}
    if isinstance(space, spaces.Discrete):
        return {"type": "Discrete", "n": int(space.n), "start": int(space.start)}
    if isinstance(space, spaces.MultiDiscrete):
        return {"type": "MultiDiscrete", "nvec": space.nvec.tolist(), "start": space.start.tolist()}
    raise ValueError(f"cannot describe a {type(space).__name__} space in a model file (Box, Discrete and MultiDiscrete can be)")


def describe_schedule(schedule: Any) -> dict[str, Any] | None:
    """A learning rate (a number, or SB3's ``ConstantSchedule`` / ``LinearSchedule`` / ``FloatSchedule``) as plain data.

    None for any other callable: a Python function cannot be written down without pickling it.
    """
    from stable_baselines3.common.utils import ConstantSchedule, FloatSchedule, LinearSchedule

    from depp_envs.core.checks import is_real

    if is_real(schedule):
        return {"type": "constant", "value": float(schedule)}
    if isinstance(schedule, FloatSchedule):
        return describe_schedule(schedule.value_schedule)
    if isinstance(schedule, ConstantSchedule):
        return {"type": "constant", "value": float(schedule.val)}
    if isinstance(schedule, LinearSchedule):
        return {"type": "linear", "start": float(schedule.start), "end": float(schedule.end), "end_fraction": float(schedule.end_fraction)}
    return None


def build_schedule(description: Any) -> float | Any:
    """The learning rate of a :func:`describe_schedule` description; a ``ValueError`` for anything else."""
    from stable_baselines3.common.utils import LinearSchedule

    kind = description.get("type") if isinstance(description, dict) else None
    try:
        if kind == "constant":
            return float(description["value"])
        if kind == "linear":
            return LinearSchedule(float(description["start"]), float(description["end"]), float(description["end_fraction"]))
    except (KeyError, TypeError) as error:
        raise ValueError(f"malformed learning-rate description {description!r}: {error}") from error
    raise ValueError(f"unknown learning-rate description {description!r} in a model file (constant and linear are known)")


def build_space(description: Any) -> spaces.Space:
    """The space of a :func:`describe_space` description; a ``ValueError`` for anything else."""
    if not isinstance(description, dict):
        raise ValueError(f"a space description must be a mapping, got {type(description).__name__}")
    kind = description.get("type")
    try:
        if kind == "Box":
            dtype = np.dtype(description["dtype"])
            if dtype.kind not in "fiu":
                raise ValueError(f"Box dtype must be numeric, got {dtype}")
            low = np.asarray(description["low"], dtype=dtype)
            high = np.asarray(description["high"], dtype=dtype)
            return spaces.Box(low, high, low.shape, dtype)
        if kind == "Discrete":
            return spaces.Discrete(int(description["n"]), start=int(description["start"]))
        if kind == "MultiDiscrete":
            return spaces.MultiDiscrete(
                np.asarray(description["nvec"], dtype=np.int64), start=np.asarray(description["start"], dtype=np.int64)
            )
    except (KeyError, TypeError) as error:
        raise ValueError(f"malformed {kind} space description: {error}") from error
    raise ValueError(f"unknown space type {kind!r} in a model file (Box, Discrete and MultiDiscrete are known)")


def rebuild_spaces(descriptions: Any) -> dict[str, spaces.Space]:
    """``{attribute: space}`` from the ``spaces`` part of a saved description."""
    if not isinstance(descriptions, dict):
        raise ValueError("the model file's space descriptions must be a mapping")
    return {str(name): build_space(d) for name, d in descriptions.items()}


def _pickled_entries(data: dict[str, Any]) -> list[str]:
    def holds(value: Any) -> bool:
        if isinstance(value, dict):
            return SERIALIZED in value or any(holds(v) for v in value.values())
        if isinstance(value, list):
            return any(holds(v) for v in value)
        return False

    return sorted(name for name, value in data.items() if holds(value))


def check_finite(tensors: dict[str, Any], where: str) -> None:
    """Refuse ``tensors`` (a nested dict / list of tensors) holding NaN or inf, naming the first such entry."""

    def walk(prefix: str, value: Any) -> None:
        if isinstance(value, torch.Tensor):
            if value.is_floating_point() and not bool(torch.isfinite(value).all()):
                raise ValueError(f"{where}: non-finite values (NaN or inf) in {prefix}; the model is refused")
        elif isinstance(value, dict):
            for key, item in value.items():
                walk(f"{prefix}.{key}" if prefix else str(key), item)
        elif isinstance(value, (list, tuple)):
            for i, item in enumerate(value):
                walk(f"{prefix}[{i}]", item)

    walk("", tensors)


def read_model_file(
    path: str | pathlib.Path | Any,
    algo_name: str,
    class_name: str,
    device: torch.device | str = "auto",
    trusted: bool = False,
    custom_objects: dict[str, Any] | None = None,
    print_system_info: bool = False,
) -> tuple[dict[str, Any], dict[str, Any], dict[str, Any] | None]:
    """``(data, params, pytorch_variables)`` of a model file for ``algo_name`` (see the module docstring).

    Raises ``ValueError`` for a file that is not a model, is for another algorithm, holds pickled
    entries (unless ``trusted``) or non-finite weights.
    """
    from stable_baselines3.common.utils import get_device

    where = str(path) if isinstance(path, (str, pathlib.Path)) else "model file"
    try:
        archive = zipfile.ZipFile(path)
    except (OSError, zipfile.BadZipFile) as error:
        raise ValueError(f"{where}: not a saved model ({error})") from error
    with archive:
        names = archive.namelist()
        if "data" not in names:
            raise ValueError(f"{where}: not a saved model (no data part in the zip)")
        try:
            data = json.loads(archive.read("data").decode("utf-8"))
        except (UnicodeDecodeError, ValueError) as error:
            raise ValueError(f"{where}: the data part is not JSON ({error})") from error
        if not isinstance(data, dict):
            raise ValueError(f"{where}: the data part is not a JSON object")
        saved_algo = data.get("algo_name")  # before anything else is looked at
        if not isinstance(saved_algo, str):
            raise ValueError(f"{where} is not a depp-marl model (its data part names no algorithm)")
        if saved_algo != algo_name:
            raise ValueError(f"{where} holds a {saved_algo!r} model; load it with that algorithm's class, not {class_name}")
        pickled = _pickled_entries(data)
        if pickled and trusted:
            from stable_baselines3.common.save_util import load_from_zip_file

            trusted_data, params, variables = load_from_zip_file(
                path, device=device, custom_objects=custom_objects, print_system_info=print_system_info
            )
            check_finite(params or {}, where)
            return trusted_data, params, variables
        if pickled:
            raise ValueError(
                f"{where}: the data part holds pickled entries ({', '.join(pickled)}), and unpickling them could run "
                "code from the file; depp-marl never writes such entries. Load it with trusted=True only if you trust the file"
            )
        for name, value in data.items():
            if isinstance(value, float) and not math.isfinite(value) and name in ("learning_rate", "gamma"):
                raise ValueError(f"{where}: {name} is {value}")
        map_location = get_device(device)
        params: dict[str, Any] = {}
        variables: dict[str, Any] | None = None
        for name in names:
            if not name.endswith(".pth"):
                continue
            try:
                tensors = torch.load(io.BytesIO(archive.read(name)), map_location=map_location, weights_only=True)
            except Exception as error:  # torch's unpickler refuses anything but tensors and plain containers
                raise ValueError(f"{where}: {name} is not a plain tensor file ({type(error).__name__}: {error})") from error
            if name == "pytorch_variables.pth":
                variables = tensors
            else:
                params[name[: -len(".pth")]] = tensors
    if not params:
        raise ValueError(f"{where}: not a saved model (no parameters in the zip)")
    check_finite(params, where)
    if variables is not None:
        check_finite(variables, where)
    return data, params, variables
