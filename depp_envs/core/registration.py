"""One ``register()`` call puts a task in the PettingZoo registry (parallel and AEC) and the
Gymnasium registry under the same id (docs/reference/interfaces.md §2, §5)."""

from __future__ import annotations

import importlib
from dataclasses import dataclass, field
from typing import Any

import gymnasium
import pettingzoo

from depp_envs.core.batched import BatchedMultiAgentEnv
from depp_envs.core.parallel import ParallelEnvAdapter, construct_task


@dataclass(frozen=True)
class TaskSpec:
    """A registered task: its id, batched class, versioned module and fixed keyword arguments."""

    env_id: str
    entry_point: str
    module: str
    kwargs: dict[str, Any] = field(default_factory=dict)
    description: str = ""
    challenge: str = ""


_TASKS: dict[str, TaskSpec] = {}

#: epymarl's gymma mode by id alone (no extra ``env_args``): ``depp-gymma/Battle-3m-v0`` gives the team
#: reward (``common_reward=True``), ``depp-gymma-agents/Battle-3m-v0`` the team reward to every agent
#: (``common_reward=False``); likewise for ``matrix_games``
GYMMA_SUFFIX = "-gymma"
GYMMA_AGENTS_SUFFIX = "-gymma-agents"

# namespace of an id -> the package whose import registers it
_NAMESPACE_PACKAGES = {"depp": "depp_envs", "matrix_games": "matrix_games"}


def register(
    env_id: str,
    *,
    entry_point: str,
    module: str,
    kwargs: dict[str, Any] | None = None,
    description: str = "",
    challenge: str = "",
) -> None:
    """Register ``env_id`` in both registries.

    Args:
        env_id: ``namespace/Name-vN``, e.g. ``depp/DiscretePP-v0``.
        entry_point: ``"package.module:Class"`` of the ``BatchedMultiAgentEnv``.
        module: the PettingZoo-style versioned module exposing ``parallel_env`` and ``env``.
        kwargs: fixed configuration of this id (users may override any key).
        description: one line for ``depp envs``.
        challenge: what makes the task hard, one line for ``depp envs --markdown`` (the README's env table).
    """
    fixed = dict(kwargs or {})
    spec = TaskSpec(env_id, entry_point, module, fixed, description, challenge)
    _TASKS[env_id] = spec
    pettingzoo.register("parallel", env_id, entry_point=f"{module}:parallel_env", kwargs=dict(fixed))
    pettingzoo.register("aec", env_id, entry_point=f"{module}:env", kwargs=dict(fixed))
    namespace, name = env_id.split("/", 1)
    gym_ids = {
        env_id: {},
        f"{namespace}{GYMMA_SUFFIX}/{name}": {"api": "gymma"},
        f"{namespace}{GYMMA_AGENTS_SUFFIX}/{name}": {"api": "gymma", "per_agent_reward": True},
    }
    for gym_id, mode in gym_ids.items():
        if gym_id in gymnasium.registry:
            del gymnasium.registry[gym_id]
        gymnasium.register(
            gym_id,
            entry_point="depp_envs.core.gym_adapter:make_gym_env",
            vector_entry_point=None if mode else "depp_envs.core.gym_vector:make_joint_vector_env",
            kwargs={"batched_entry_point": entry_point, **mode, **fixed},
            # the per-agent variant returns a list of rewards (epymarl's contract), which Gymnasium's checker flags
            disable_env_checker=bool(mode.get("per_agent_reward")),
        )


def task_spec(env_id: str) -> TaskSpec:
    """The spec of a registered id, importing its package first (``matrix_games/...`` too)."""
    if env_id not in _TASKS:
        namespace = env_id.split("/", 1)[0] if "/" in env_id else ""
        package = _NAMESPACE_PACKAGES.get(namespace)
        if package is not None:
            importlib.import_module(package)
    if env_id not in _TASKS:
        import difflib

        known = registered_ids()  # every registry, matrix_games included
        close = difflib.get_close_matches(env_id, known, n=3, cutoff=0.6)
        hint = f"did you mean {' or '.join(close)}? " if close else ""
        raise ValueError(f"unknown env id {env_id!r}; {hint}({len(known)} ids are registered: `depp envs` lists them)")
    return _TASKS[env_id]


def registered_ids() -> list[str]:
    """All registered ids (importing both env packages first)."""
    for package in _NAMESPACE_PACKAGES.values():
        importlib.import_module(package)
    return sorted(_TASKS)


def make(env_id: str, **kwargs: Any) -> ParallelEnvAdapter:
    """The PettingZoo ParallelEnv of a registered id; any configuration key may be overridden."""
    spec = task_spec(env_id)
    module = importlib.import_module(spec.module)
    return module.parallel_env(**{**spec.kwargs, **kwargs})


def make_batched(env_id: str, num_envs: int = 1, seed: int | None = None, **kwargs: Any) -> BatchedMultiAgentEnv:
    """The batched core of a registered id with ``num_envs`` copies, reset with ``seed`` on first use.

    ``seed`` is stored and applied by the first ``reset()`` call that passes no seed of its own.
    """
    spec = task_spec(env_id)
    env = construct_task(spec.entry_point, num_envs=num_envs, **{**spec.kwargs, **kwargs})
    if seed is not None:
        env.seed(seed)
    return env
