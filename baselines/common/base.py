"""``MultiAgentAlgorithm``: the SB3 surface of every algorithm (docs/reference/interfaces.md §10).

It subclasses SB3's ``BaseAlgorithm`` directly and provides, once for all algorithms: env
wrapping (batched env, registered id, PettingZoo ParallelEnv or factory), seeding, the learning
loop of docs/reference/algorithms.md §6 (collect ``n_envs`` episodes -> insert -> train), callbacks in SB3's
order, logging, atomic ``save`` and a ``load`` that checks the env against the saved sizes.
Subclasses define ``_setup_model`` (policy, buffers), ``_collect_iteration`` hooks and ``train``.
"""

from __future__ import annotations

import pathlib
import sys
import time
import warnings
from collections import deque
from typing import Any, ClassVar, TypeVar

import numpy as np
import torch
from gymnasium import spaces
from stable_baselines3.common import utils
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.save_util import recursive_setattr
from stable_baselines3.common.type_aliases import MaybeCallback
from stable_baselines3.common.utils import safe_mean

from baselines.common.adapters import to_batched
from baselines.common.options import COMMON, Option, OptionTable
from depp_envs.core.batched import BatchedMultiAgentEnv
from depp_envs.core.gym_adapter import joint_spaces

SelfMultiAgentAlgorithm = TypeVar("SelfMultiAgentAlgorithm", bound="MultiAgentAlgorithm")

#: the model's spaces: saved as descriptions, rebuilt at load
SPACE_ATTRIBUTES = ("observation_space", "action_space", "agent_observation_space", "agent_action_space", "state_space")
#: attributes save() leaves out because load() rebuilds them (spaces, the policy class from its alias,
#: the learning-rate schedule from learning_rate, the episode-info buffers at the next learn())
_REBUILT_AT_LOAD = ("policy_class", "lr_schedule", "ep_info_buffer", "ep_success_buffer", *SPACE_ATTRIBUTES)


def model_description(model: Any) -> dict[str, Any]:
    """The declarative part of a saved model: its policy alias and its spaces as plain data."""
    from baselines.common.model_files import describe_space

    alias = next((name for name, policy in type(model).policy_aliases.items() if policy is model.policy_class), None)
    if alias is None:
        raise ValueError(f"{type(model).__name__}: the policy {model.policy_class!r} has no alias in policy_aliases; it cannot be saved")
    return {
        "format": 1,
        "policy": alias,
        "spaces": {k: describe_space(getattr(model, k)) for k in SPACE_ATTRIBUTES if getattr(model, k, None) is not None},
    }


class _OptionDefault:
    """The default of the positional keywords in ``__init__``: the class's option default applies."""

    def __repr__(self) -> str:
        return "<the option's default>"


_UNSET: Any = _OptionDefault()


class NonFiniteLossError(FloatingPointError):
    """Raised when a loss or gradient norm is NaN or infinite; parameters are left as they were."""


def make_env(env: Any, n_envs: int = 1, env_kwargs: dict[str, Any] | None = None) -> BatchedMultiAgentEnv:
    """A batched env from a ``BatchedMultiAgentEnv`` (unchanged), a registered id or a PettingZoo env / factory."""
    if isinstance(env, BatchedMultiAgentEnv):
        return env
    if isinstance(env, str):
        import depp_envs

        kwargs = dict(env_kwargs or {})
        try:
            return depp_envs.make_batched(env, num_envs=n_envs, copy_outputs=False, **kwargs)
        except TypeError:
            return depp_envs.make_batched(env, num_envs=n_envs, **kwargs)
    return to_batched(env, n_envs=n_envs)


class MultiAgentAlgorithm(BaseAlgorithm):
    """Abstract base of the cooperative MARL algorithms (SB3 ``BaseAlgorithm`` subclass).

    The constructor's keywords are the class's options (:attr:`option_table`, built from
    :data:`baselines.common.options.COMMON` and what each subclass adds): ``depp options ALGO``
    and the tables of docs/baselines.md list them with defaults, allowed values and meanings, and
    the reference's key names (``lr``, ``rnn_hidden_dim``, ``batch_size_run``, ...) are accepted
    as aliases. Every value is checked before anything is built (:meth:`check_options`). ``env``
    is a ``BatchedMultiAgentEnv``, a registered id, a PettingZoo ParallelEnv / factory, or None
    (build later with ``set_env``, or load for ``predict`` only). A subclass declares ``options``
    (the ones it adds), ``option_defaults`` (the defaults it changes) and ``without_options``
    (inherited ones it does not take), checks what spans several options in
    :meth:`_check_combinations` and reads its values in :meth:`_apply_options`.
    """

    policy_aliases: ClassVar[dict[str, type]] = {}
    #: the algorithm's preset name (``from_preset`` checks presets against it)
    algo_name: ClassVar[str] = ""
    #: the options this class adds (a redefined one replaces the inherited definition)
    options: ClassVar[tuple[Option, ...]] = COMMON
    #: the inherited options whose default this class changes
    option_defaults: ClassVar[dict[str, Any]] = {}
    #: inherited options this class does not accept
    without_options: ClassVar[tuple[str, ...]] = ()
    #: every option of the class with its defaults (derived from the three above)
    option_table: ClassVar[OptionTable]
    #: the keyword the network options are gathered into when it is None (``mixer_kwargs``, ``critic_kwargs``)
    network_kwargs: ClassVar[str] = ""
    #: the options gathered into ``network_kwargs``
    network_options: ClassVar[tuple[str, ...]] = ()

    def __init_subclass__(cls, **kwargs: Any) -> None:
        super().__init_subclass__(**kwargs)
        cls.option_table = OptionTable.of(cls)
        # a subclass with its own __init__ keeps the signature Python reads from it
        cls.__signature__ = None if "__init__" in cls.__dict__ else cls.option_table.signature()

    def __init__(
        self,
        policy: str | type | Any = _UNSET,
        env: Any = None,
        learning_rate: float | Any = _UNSET,
        *,
        _init_setup_model: bool = True,
        **kwargs: Any,
    ) -> None:
        if policy is not _UNSET:
            kwargs["policy"] = policy
        if learning_rate is not _UNSET:
            kwargs["learning_rate"] = learning_rate
        table = type(self).option_table
        values = type(self).check_options(kwargs)
        self.algo_name = type(self).algo_name  # saved in ``data``: load checks it
        self._apply_options(values)
        rate = values["learning_rate"]
        super().__init__(
            values["policy"],
            env=None,
            learning_rate=rate if callable(rate) else float(rate),
            policy_kwargs=values["policy_kwargs"],
            stats_window_size=values["stats_window_size"],
            tensorboard_log=values["tensorboard_log"],
            verbose=values["verbose"],
            device=values["device"],
            support_multi_env=True,
            monitor_wrapper=False,
            seed=values["seed"],
        )
        if not hasattr(self, "observation_space"):
            self.observation_space = None  # type: ignore[assignment]
            self.action_space = None  # type: ignore[assignment]
        for option in table:
            if option.store is not None:
                setattr(self, option.attribute or option.name, option.store(values[option.name]))
        # env metadata as plain attributes, saved in ``data`` so that ``load`` rebuilds without an env
        self.n_agents: int | None = None
        self.obs_dim: int | None = None
        self.state_dim: int | None = None
        self.n_actions: int | None = None
        self.episode_limit: int | None = None
        self.discrete_actions: bool | None = None
        self.agent_observation_space: spaces.Box | None = None
        self.agent_action_space: spaces.Space | None = None
        self.state_space: spaces.Box | None = None
        self.env_id: str | None = env if isinstance(env, str) else None
        self.exploration_rate = 0.0
        self._last_target_update_episode = 0
        self.collector = None
        self.replay_buffer = None
        if env is not None:
            self._attach_env(self._wrap_env(env, n_envs=self.n_envs, env_kwargs=self.env_kwargs))
        if _init_setup_model:
            self._setup_model()

    @classmethod
    def check_options(cls, given: dict[str, Any], owner: str | None = None) -> dict[str, Any]:
        """Every option's value for the keywords ``given`` (aliases mapped, defaults filled), all checked.

        Nothing is built: the constructor, the presets and ``depp train --set`` call it first.
        TypeError for an unknown keyword or one given twice; ValueError (naming ``owner``, default
        the class, the option, the value and what is allowed) for a value or a combination refused.
        """
        owner = owner or cls.__name__
        values = cls.option_table.resolve(given, owner)
        cls._check_combinations(values, cls.option_table.given(given), owner)
        return values

    @classmethod
    def _check_combinations(cls, values: dict[str, Any], given: frozenset[str], owner: str) -> None:
        """Refuse values that each pass their check but not together (``given``: the options given explicitly).

        Here: ``batch_size`` at most ``buffer_size``, and no network option given beside an explicit
        ``network_kwargs`` dict (which replaces them).
        """
        if values["batch_size"] > values["buffer_size"]:
            raise ValueError(f"{owner}: batch_size ({values['batch_size']}) cannot exceed buffer_size ({values['buffer_size']})")
        key = cls.network_kwargs
        clash = [name for name in cls.network_options if name in given] if key and values[key] is not None else []
        if clash:
            raise ValueError(
                f"{owner}: {', '.join(clash)} given together with {key}, which replaces the network options; "
                f"put {'them' if len(clash) > 1 else 'it'} in {key} or leave {key} out"
            )

    def _apply_options(self, values: dict[str, Any]) -> None:
        """Read the resolved option values (all of them, defaults filled) before the attributes are set.

        A subclass keeps derived attributes, may rewrite values (the stored attributes are taken
        from ``values`` afterwards), then calls ``super()``; its checks are in
        :meth:`_check_combinations`, which ran before. Here:
        the network options are gathered into ``network_kwargs`` when that is None.
        """
        key = type(self).network_kwargs
        if key and values[key] is None:
            values[key] = {name: values[name] for name in type(self).network_options}

    # ------------------------------------------------------------------------------ env handling
    @staticmethod
    def _wrap_env(
        env: Any, verbose: int = 0, monitor_wrapper: bool = True, n_envs: int = 1, env_kwargs: dict | None = None
    ) -> BatchedMultiAgentEnv:  # type: ignore[override]
        """Any accepted env -> ``BatchedMultiAgentEnv`` (ours unchanged; PettingZoo through the adapter)."""
        return make_env(env, n_envs=n_envs, env_kwargs=env_kwargs)

    def _check_env(self, env: BatchedMultiAgentEnv) -> None:
        """Refuse envs the algorithm cannot run (subclasses extend)."""

    def _require_discrete_actions(self, env: BatchedMultiAgentEnv) -> None:
        """The check of every discrete-action algorithm: a clear error for a continuous action space."""
        if not env.discrete:
            raise ValueError(
                f"{type(self).__name__} needs discrete actions, but {type(env).__name__} has a continuous action space "
                f"{env.action_space}; use the task's discrete mode (e.g. depp/ContinuousPP's discrete actions) "
                "or a continuous-action algorithm"
            )

    def _agent_policy_kwargs(self) -> dict[str, Any]:
        """Keywords every multi-agent policy takes: env sizes, the agent network and the optimiser."""
        return dict(
            n_agents=self.n_agents,
            state_dim=self.state_dim,
            n_actions=self.n_actions,
            hidden_size=self.hidden_size,
            obs_last_action=self.obs_last_action,
            obs_agent_id=self.obs_agent_id,
            use_layer_norm=self.use_layer_norm,
            use_orthogonal=self.use_orthogonal,
            gain=self.gain,
            optimizer=self.optimizer_name,
            optimizer_kwargs=self.optimizer_kwargs,
        )

    def _attach_env(self, env: BatchedMultiAgentEnv) -> None:
        self._check_env(env)
        self.env = env  # type: ignore[assignment]
        self.observation_space, self.action_space = joint_spaces(env)
        self.n_agents = env.n_agents
        self.obs_dim = env.obs_dim
        self.state_dim = env.state_dim
        self.n_actions = env.n_actions
        self.episode_limit = env.episode_limit
        self.discrete_actions = env.discrete
        self.agent_observation_space = env.observation_space
        self.agent_action_space = env.action_space
        self.state_space = env.state_space
        self.collector = None

    def _check_compatible(self, env: BatchedMultiAgentEnv) -> None:
        """Clear error when ``env`` does not match the sizes the networks were built for."""
        saved = {
            "n_agents": self.n_agents,
            "obs_dim": self.obs_dim,
            "state_dim": self.state_dim,
            "n_actions": self.n_actions,
            "discrete actions": self.discrete_actions,
            "action shape": None if self.agent_action_space is None else self.agent_action_space.shape,
        }
        given = {
            "n_agents": env.n_agents,
            "obs_dim": env.obs_dim,
            "state_dim": env.state_dim,
            "n_actions": env.n_actions,
            "discrete actions": env.discrete,
            "action shape": env.action_space.shape,
        }
        diff = [f"{k}: model {saved[k]} vs env {given[k]}" for k in saved if saved[k] is not None and saved[k] != given[k]]
        if diff:
            raise ValueError(
                f"{type(self).__name__}: the env does not match the model's spaces ({'; '.join(diff)}); "
                "use the env the model was trained on"
            )

    def set_env(self, env: Any, force_reset: bool = True) -> None:
        """Attach a (compatible) env for further training or evaluation."""
        wrapped = self._wrap_env(env, n_envs=self.n_envs, env_kwargs=self.env_kwargs)
        self._check_compatible(wrapped)
        episode_limit = self.episode_limit
        self._attach_env(wrapped)
        if self.replay_buffer is not None and wrapped.episode_limit > (episode_limit or 0):
            self._build_buffers()

    def get_env(self) -> BatchedMultiAgentEnv | None:  # type: ignore[override]
        return self.env  # type: ignore[return-value]

    def set_random_seed(self, seed: int | None = None) -> None:
        """Seed Python, NumPy and torch and the action space; the env copies get ``seed + j`` at reset."""
        if seed is None:
            return
        utils.set_random_seed(seed, using_cuda=self.device.type == torch.device("cuda").type)
        if self.action_space is not None:
            self.action_space.seed(seed)

    def _require_metadata(self) -> None:
        if self.n_agents is None:
            raise ValueError(f"{type(self).__name__}: no env given; pass env=... (or load a saved model) before building the networks")

    # ------------------------------------------------------------------------------ model
    def _setup_model(self) -> None:
        self._require_metadata()
        self._setup_lr_schedule()
        self.set_random_seed(self.seed)
        self._build_policy()
        self.policy = self.policy.to(self.device)
        self._build_buffers()

    def _build_policy(self) -> None:
        raise NotImplementedError

    def _build_buffers(self) -> None:
        raise NotImplementedError

    def _get_torch_save_params(self) -> tuple[list[str], list[str]]:
        return ["policy", "policy.optimizer"], []

    # ------------------------------------------------------------------------------ learning
    def _setup_learn(  # type: ignore[override]
        self,
        total_timesteps: int,
        callback: MaybeCallback = None,
        reset_num_timesteps: bool = True,
        tb_log_name: str = "run",
        progress_bar: bool = False,
    ) -> tuple[int, BaseCallback]:
        if self.env is None:
            raise ValueError(f"{type(self).__name__}: learn() needs an env; pass env=... or call set_env(env)")
        self.start_time = time.time_ns()
        if self.ep_info_buffer is None or reset_num_timesteps:
            self.ep_info_buffer = deque(maxlen=self._stats_window_size)
            self.ep_success_buffer = deque(maxlen=self._stats_window_size)
        if reset_num_timesteps:
            self.num_timesteps = 0
            self._episode_num = 0
            self._last_target_update_episode = 0
        else:
            total_timesteps += self.num_timesteps
        self._total_timesteps = total_timesteps
        self._num_timesteps_at_start = self.num_timesteps
        if not self._custom_logger:
            self._logger = utils.configure_logger(self.verbose, self.tensorboard_log, tb_log_name, reset_num_timesteps)
        if reset_num_timesteps or self.collector is None:
            self._reset_collector()
        return total_timesteps, self._init_callback(callback, progress_bar)

    def _reset_collector(self) -> None:
        raise NotImplementedError

    def learn(  # type: ignore[override]
        self: SelfMultiAgentAlgorithm,
        total_timesteps: int,
        callback: MaybeCallback = None,
        log_interval: int = 1,
        tb_log_name: str | None = None,
        reset_num_timesteps: bool = True,
        progress_bar: bool = False,
    ) -> SelfMultiAgentAlgorithm:
        """Train for at least ``total_timesteps`` joint env steps (the last iteration finishes its episodes).

        Each iteration: collect ``n_envs`` episodes (``on_step`` after every vector step), insert them,
        and run ``updates_per_iteration`` training calls once the buffer holds ``batch_size`` episodes.
        """
        total_timesteps, callback = self._setup_learn(
            total_timesteps, callback, reset_num_timesteps, tb_log_name or type(self).__name__, progress_bar
        )
        callback.on_training_start(locals(), globals())
        iteration = 0
        while self.num_timesteps < total_timesteps:
            self._update_current_progress_remaining(self.num_timesteps, total_timesteps)
            callback.on_rollout_start()
            continue_training = self._collect_and_store(callback)
            callback.on_rollout_end()
            if not continue_training:
                break
            iteration += 1
            self._update_learning_rate(self._optimizers())
            self._train_iteration()
            if log_interval and iteration % log_interval == 0:
                self.dump_logs()
        callback.on_training_end()
        return self

    def _optimizers(self) -> list[torch.optim.Optimizer]:
        return [self.policy.optimizer]

    def _collect_and_store(self, callback: BaseCallback) -> bool:
        raise NotImplementedError

    def _train_iteration(self) -> None:
        """``updates_per_iteration`` training calls once the buffer holds a batch, with target copies on cadence."""
        if len(self.replay_buffer) < self.batch_size:
            return
        for _ in range(self.updates_per_iteration):
            self.policy.set_training_mode(True)
            self.train()
            self._maybe_update_target()

    def _maybe_update_target(self) -> None:
        """Copy the target networks every ``target_update_interval`` episodes."""
        if self._episode_num - self._last_target_update_episode >= self.target_update_interval:
            self.policy.update_target()
            self._last_target_update_episode = self._episode_num

    def train(self) -> None:
        """One training call (one gradient step per optimiser); defined by each algorithm."""
        raise NotImplementedError

    def _make_step_hook(self, callback: BaseCallback):
        num_envs = self.env.num_envs

        def step_hook(new_obs: np.ndarray, rewards: np.ndarray, dones: np.ndarray, infos: dict, actions: np.ndarray) -> bool:
            self.num_timesteps += num_envs
            callback.update_locals(locals())
            return bool(callback.on_step())

        return step_hook

    def _record_episodes(self, infos: list[dict[str, float]]) -> None:
        elapsed = (time.time_ns() - self.start_time) / 1e9
        for entry in infos:
            self.ep_info_buffer.append({"r": entry["r"], "l": entry["l"], "t": elapsed})
            if "won" in entry:
                self.ep_success_buffer.append(entry["won"])
        self._episode_num += len(infos)

    def _gradient_step(self, loss: torch.Tensor, optimizer: torch.optim.Optimizer, params: list[torch.nn.Parameter]) -> float:
        """Backward, clip to ``grad_norm_clip``, step; refuses non-finite losses before touching the parameters."""
        step = self._n_updates + 1
        if not torch.isfinite(loss):
            raise NonFiniteLossError(
                f"{type(self).__name__}: non-finite loss ({loss.item()}) at gradient step {step} (num_timesteps={self.num_timesteps}); "
                "training stopped before updating the parameters (saved checkpoints are intact). "
                "Lower the learning rate or check the rewards"
            )
        optimizer.zero_grad(set_to_none=True)
        loss.backward()
        grad_norm = torch.nn.utils.clip_grad_norm_(params, self.grad_norm_clip)
        if not torch.isfinite(grad_norm):
            optimizer.zero_grad(set_to_none=True)
            raise NonFiniteLossError(
                f"{type(self).__name__}: non-finite gradient norm at gradient step {step} (num_timesteps={self.num_timesteps}); "
                "training stopped before updating the parameters (saved checkpoints are intact)"
            )
        optimizer.step()
        self._n_updates += 1
        return float(grad_norm)

    def dump_logs(self) -> None:
        """Record ``time/*`` and ``rollout/*`` (SB3 keys plus ``rollout/win_rate``) and dump."""
        elapsed = max((time.time_ns() - self.start_time) / 1e9, sys.float_info.epsilon)
        fps = int((self.num_timesteps - self._num_timesteps_at_start) / elapsed)
        self.logger.record("time/episodes", self._episode_num, exclude="tensorboard")
        if self.ep_info_buffer:
            self.logger.record("rollout/ep_rew_mean", safe_mean([e["r"] for e in self.ep_info_buffer]))
            self.logger.record("rollout/ep_len_mean", safe_mean([e["l"] for e in self.ep_info_buffer]))
        if self.ep_success_buffer:
            self.logger.record("rollout/win_rate", safe_mean(list(self.ep_success_buffer)))
        self.logger.record("rollout/exploration_rate", self.exploration_rate)
        self.logger.record("time/fps", fps)
        self.logger.record("time/time_elapsed", int(elapsed), exclude="tensorboard")
        self.logger.record("time/total_timesteps", self.num_timesteps, exclude="tensorboard")
        self.logger.dump(step=self.num_timesteps)

    # ------------------------------------------------------------------------------ predict
    def predict(  # type: ignore[override]
        self,
        observation: np.ndarray | dict[str, np.ndarray],
        state: tuple[np.ndarray, np.ndarray] | None = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = False,
        action_masks: np.ndarray | None = None,
    ) -> tuple[np.ndarray, tuple[np.ndarray, np.ndarray]]:
        """Actions for ``(n_agents, O)`` or ``(n_envs, n_agents, O)`` observations; see docs/reference/interfaces.md §10.5."""
        self.policy.exploration_rate = self.exploration_rate
        return self.policy.predict(observation, state, episode_start, deterministic, action_masks)

    # ------------------------------------------------------------------------------ save / load
    def _excluded_save_params(self) -> list[str]:
        # what load() rebuilds from the declarative description instead of unpickling
        return [
            *super()._excluded_save_params(),
            "replay_buffer",
            "collector",
            "exploration_schedule",
            "_eval_env",
            *_REBUILT_AT_LOAD,
        ]

    def save(self, path: str | pathlib.Path | Any, exclude: list[str] | None = None, include: list[str] | None = None) -> None:
        """SB3's zip with a ``data`` part that is plain JSON (spaces and the policy described, not
        pickled), written atomically (temporary file in the same folder, then renamed)."""
        from baselines.common.model_files import describe_schedule

        self._saved_description = model_description(self)
        schedule = self.learning_rate
        described = describe_schedule(schedule)
        if described is None:  # a Python callable: saved as the rate it gives now, with a warning
            now = float(self.lr_schedule(self._current_progress_remaining))
            warnings.warn(
                f"{type(self).__name__}.save: the learning-rate schedule {schedule!r} is a Python callable, which a model file "
                f"cannot hold without pickling it; saved as its current value {now:g}, the constant rate a loaded model "
                "trains on (SB3's ConstantSchedule and LinearSchedule are saved as they are)",
                stacklevel=2,
            )
            described = {"type": "constant", "value": now}
        self._saved_description["learning_rate"] = described
        self.learning_rate = described["value"] if described["type"] == "constant" else described["start"]  # no pickle in data
        try:
            if not isinstance(path, (str, pathlib.Path)):
                super().save(path, exclude=exclude, include=include)
                return
            final = pathlib.Path(path)
            if final.suffix == "":
                final = final.with_suffix(".zip")
            from baselines.common.files import atomic_path

            with atomic_path(final) as tmp:
                super().save(tmp, exclude=exclude, include=include)
        finally:
            del self._saved_description
            self.learning_rate = schedule

    @classmethod
    def load(  # type: ignore[override]
        cls: type[SelfMultiAgentAlgorithm],
        path: str | pathlib.Path | Any,
        env: Any = None,
        device: torch.device | str = "auto",
        custom_objects: dict[str, Any] | None = None,
        print_system_info: bool = False,
        force_reset: bool = True,
        trusted: bool = False,
        **kwargs: Any,
    ) -> SelfMultiAgentAlgorithm:
        """Rebuild a saved model; without ``env`` it supports ``predict``, with ``env`` training resumes (optimiser included).

        Loading never runs code from the file: the algorithm named in it is checked first, the
        ``data`` part is read as plain JSON (spaces and the policy are rebuilt from their
        description), the tensors with ``torch.load(weights_only=True)``, and non-finite weights
        are refused. A file whose ``data`` holds pickled entries (SB3's ``":serialized:"``, which
        depp-marl never writes) is refused with a ``ValueError`` unless ``trusted=True``, which
        unpickles them as SB3 does: only for files you trust.
        """
        from baselines.common.model_files import read_model_file

        data, params, pytorch_variables = read_model_file(
            path, cls.algo_name, cls.__name__, device=device, trusted=trusted,
            custom_objects=custom_objects, print_system_info=print_system_info,
        )  # fmt: skip
        description = data.pop("_saved_description", None)
        policy: Any = data.pop("policy_class", None)
        if description is not None:
            from baselines.common.model_files import rebuild_spaces

            policy = description["policy"]
            if policy not in cls.policy_aliases:
                raise ValueError(f"{path}: unknown policy {policy!r} for {cls.__name__}; known: {', '.join(cls.policy_aliases)}")
            data.update(rebuild_spaces(description["spaces"]))
            if "learning_rate" in description:
                from baselines.common.model_files import build_schedule

                data["learning_rate"] = build_schedule(description["learning_rate"])
        elif policy is None:
            raise ValueError(f"{path}: the model file describes no policy")
        model = cls(policy=policy, env=None, device=device, _init_setup_model=False)
        model.__dict__.update(data)
        model.__dict__.update(kwargs)
        model.env = None
        if env is not None:
            wrapped = cls._wrap_env(env, n_envs=model.n_envs, env_kwargs=model.env_kwargs)
            model._check_compatible(wrapped)
            model._attach_env(wrapped)
        model._setup_model()
        model.set_parameters(params, exact_match=True, device=device)
        if pytorch_variables is not None:
            for name, value in pytorch_variables.items():
                if value is not None:
                    recursive_setattr(model, f"{name}.data", value.data)
        return model

    @classmethod
    def from_preset(cls: type[SelfMultiAgentAlgorithm], name: str, env: Any = None, **overrides: Any) -> SelfMultiAgentAlgorithm:
        """Build the algorithm with a shipped preset (``baselines/configs/<name>.yaml``), then ``overrides``."""
        from baselines.configs import load_preset

        preset = load_preset(name)
        if cls.algo_name and preset["algo"] != cls.algo_name:
            raise ValueError(
                f"preset {name!r} is for {preset['algo']!r}, not {cls.algo_name!r}; "
                f"use baselines.algos.make_algo({name!r}, ...) or the matching class"
            )
        canonical = cls.option_table.canonical
        # an override replaces the preset's entry whichever spelling either uses (lr / learning_rate, ...)
        overridden = {canonical(k) for k in overrides}
        params = {k: v for k, v in preset["params"].items() if canonical(k) not in overridden}
        params.update(overrides)
        return cls(env=env, **params)


MultiAgentAlgorithm.option_table = OptionTable.of(MultiAgentAlgorithm)
MultiAgentAlgorithm.__signature__ = MultiAgentAlgorithm.option_table.signature()
