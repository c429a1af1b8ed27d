"""Every option of the algorithms, defined once.

An :class:`Option` is one constructor keyword (and preset key): its name, default, type, the
values it allows with the check that enforces them, a one-line meaning and the reference's key
names for it (pymarl2's ``lr``, ``batch_size_run``, ...). The groups below hold what every
algorithm has (:data:`COMMON`), what every agent-based one has (:data:`AGENT`) and what the
value-based (:data:`VALUE_BASED`) and actor-critic (:data:`ACTOR_CRITIC`) families add. Each
algorithm class lists the options it adds in ``options``, the defaults it changes in
``option_defaults`` and the inherited ones it does not take in ``without_options``;
:meth:`OptionTable.of` merges them along the class's bases.

From a class's :class:`OptionTable` derive: the constructor's keyword checking, default filling,
alias mapping and value checks (:meth:`OptionTable.resolve`), its ``inspect.signature``, the
checks of presets and of ``depp train --set``, ``depp options`` and the option tables of
docs/baselines.md (:func:`options_markdown`).
"""

from __future__ import annotations

import dataclasses
import difflib
import inspect
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from baselines.common.buffers import BUFFER_DTYPES


@dataclass(frozen=True)
class Option:
    """One keyword of an algorithm's constructor.

    Attributes:
        name: the keyword.
        default: its default (the class's; ``option_defaults`` of a subclass change it).
        meaning: one line for ``depp options`` and the docs.
        type: the annotation shown by ``inspect.signature``.
        allowed: the values the check accepts, as a phrase (``"an int >= 1"``); empty: not checked.
        check: returns True for an allowed value (an exception counts as False).
        aliases: the reference's key names for it, accepted as keywords and in presets.
        store: with it, the constructor keeps ``store(value)`` as the attribute ``attribute`` (default: ``name``).
        attribute: the attribute's name when it differs from the keyword.
        symbol: the paper's symbol for it, named beside the keyword in error messages (``w (α)``).
    """

    name: str
    default: Any
    meaning: str
    type: str = "Any"
    allowed: str = ""
    check: Callable[[Any], bool] | None = None
    aliases: tuple[str, ...] = ()
    store: Callable[[Any], Any] | None = None
    attribute: str = ""
    symbol: str = ""

    def but(self, **changes: Any) -> Option:
        """This option with some fields changed (another default, meaning or storage)."""
        return dataclasses.replace(self, **changes)

    def validate(self, owner: str, value: Any) -> None:
        """Raise ValueError naming the option, the value and what is allowed when the check refuses ``value``."""
        if self.check is None:
            return
        try:
            ok = bool(self.check(value))
        except (TypeError, ValueError):
            ok = False
        if not ok:
            called = f"{self.name} ({self.symbol})" if self.symbol else self.name
            raise ValueError(f"{owner}: {called} must be {self.allowed}, got {value!r}")


def _is_int(value: Any) -> bool:
    return isinstance(value, (int, np.integer)) and not isinstance(value, bool)


def _dict(value: Any) -> dict[str, Any]:
    return dict(value or {})


def integer(name: str, default: Any, meaning: str, *, low: int | None = None, keep: bool = False, **fields: Any) -> Option:
    """An int option; with ``low`` it must be an int >= low; ``keep``: stored as an int attribute."""
    if low is not None:
        fields.update(allowed=f"an int >= {low}", check=lambda v: _is_int(v) and v >= low)
    return Option(name, default, meaning, "int", store=int if keep else None, **fields)


def real(name: str, default: Any, meaning: str, *, unit: bool = False, keep: bool = False, **fields: Any) -> Option:
    """A float option; ``unit``: it must lie in [0, 1]; ``keep``: stored as a float attribute."""
    if unit:
        fields.update(allowed="in [0, 1]", check=lambda v: 0.0 <= float(v) <= 1.0)
    return Option(name, default, meaning, "float", store=float if keep else None, **fields)


def non_negative(name: str, default: float, meaning: str, **fields: Any) -> Option:
    """A float option that must be a number >= 0, stored as a float attribute."""
    fields.setdefault("store", float)
    ok = lambda v: not isinstance(v, bool) and isinstance(v, (int, float)) and v >= 0.0  # noqa: E731
    return Option(name, default, meaning, "float", "a float >= 0", ok, **fields)


def flag(name: str, default: bool | None, meaning: str, *, keep: bool = False, **fields: Any) -> Option:
    """A bool option; ``keep``: stored as a bool attribute."""
    return Option(name, default, meaning, "bool", store=bool if keep else None, **fields)


def choice(name: str, default: str | None, meaning: str, choices: Sequence[str], **fields: Any) -> Option:
    """A str option that must be one of ``choices``."""
    allowed = tuple(choices)
    return Option(name, default, meaning, "str", f"one of {allowed}", lambda v: v in allowed, **fields)


def mapping(name: str, meaning: str, *, keep: bool = True, **fields: Any) -> Option:
    """A dict option, default None; ``keep``: stored as a dict (``{}`` for None)."""
    return Option(name, None, meaning, "dict[str, Any] | None", store=_dict if keep else None, **fields)


def unused(option: Option, algorithm: str) -> Option:
    """``option`` accepted for the presets' sake only: ``algorithm`` does not read it."""
    return option.but(meaning=f"accepted for preset compatibility; {algorithm} does not use it", store=None)


def _positive_rate(value: Any) -> bool:
    from depp_envs.core.checks import is_real

    return callable(value) or (is_real(value) and float(value) > 0)  # NaN fails > 0 too


# ---------------------------------------------------------------------------------------------- the groups

#: the options of every algorithm (MultiAgentAlgorithm): run, buffer, cadence and SB3's own
COMMON: tuple[Option, ...] = (
    Option("policy", "RnnPolicy", "policy class or alias: `RnnPolicy` (GRU agents) or `MlpPolicy` (feed-forward)", "str | type"),
    Option(
        "learning_rate",
        1e-3,
        "learning rate of the agents (actor-critic: of the actor); SB3 schedules allowed",
        "float | Schedule",
        "a positive number or a schedule",
        _positive_rate,
        aliases=("lr",),
    ),  # fmt: skip
    integer(
        "n_envs",
        8,
        "episodes collected per iteration (rollout processes); env copies when `env` is an id",
        low=1,
        keep=True,
        aliases=("batch_size_run",),
    ),  # fmt: skip
    integer("buffer_size", 5000, "replay buffer capacity, in episodes", low=1, keep=True),
    integer("batch_size", 128, "episodes per training batch (at most `buffer_size`)", low=1, keep=True),
    real("gamma", 0.99, "discount", unit=True, keep=True),
    integer("target_update_interval", 200, "episodes between hard target copies", keep=True),
    real("grad_norm_clip", 10.0, "global L2 gradient-norm clip", keep=True),
    integer("updates_per_iteration", 1, "training calls per collection iteration (1 = pymarl2)", low=0, keep=True),
    integer("t_max", 10_050_000, "env steps of a run (`depp train`'s default `--steps`)", keep=True),
    integer("test_nepisode", 20, "greedy episodes per evaluation (`depp train`)", keep=True),
    integer("test_interval", 2000, "env steps between evaluations (`depp train`)", keep=True),
    flag("test_greedy", True, "evaluate greedily", keep=True),
    mapping("env_kwargs", "env configuration when `env` is a registered id"),
    mapping("policy_kwargs", "extra keyword arguments of the policy (SB3)", keep=False),
    integer("stats_window_size", 100, "episodes averaged in the `rollout/*` logs (SB3)"),
    Option("tensorboard_log", None, "TensorBoard log folder (SB3)", "str | None"),
    integer("verbose", 0, "0: quiet, 1: info (SB3)"),
    Option("seed", None, "seed of Python, NumPy, torch and the env copies (`seed + j`)", "int | None"),
    Option("device", "auto", "torch device (SB3's `auto`: CUDA when available)", "torch.device | str"),
)

#: the options of every agent-based algorithm, value-based and actor-critic alike
AGENT: tuple[Option, ...] = (
    Option(
        "optimizer",
        "adam",
        "optimiser of every network",
        "str",
        "'adam' or 'rmsprop'",
        lambda v: str(v).lower() in ("adam", "rmsprop"),
        store=lambda v: str(v).lower(),
        attribute="optimizer_name",
    ),  # fmt: skip
    mapping("optimizer_kwargs", "keyword arguments of the torch optimiser"),
    real("td_lambda", 0.6, "λ of the TD(λ) targets (0: one-step targets)", unit=True, keep=True),
    integer("hidden_size", 64, "agent network width (GRU hidden size)", keep=True, aliases=("rnn_hidden_dim",)),
    integer(
        "exploration_steps",
        100_000,
        "env steps over which ε anneals from `epsilon_start` to `epsilon_finish`",
        keep=True,
        aliases=("epsilon_anneal_time",),
    ),  # fmt: skip
    real("epsilon_start", 1.0, "ε at step 0", keep=True),
    real("epsilon_finish", 0.05, "ε after `exploration_steps`", keep=True),
    flag("obs_last_action", True, "agent input: the last action one-hot", keep=True),
    flag("obs_agent_id", True, "agent input: the agent-id one-hot", keep=True),
    flag("use_layer_norm", False, "LayerNorm in the agent network", keep=True),
    flag("use_orthogonal", False, "orthogonal initialisation of the agent network", keep=True),
    real("gain", 0.01, "gain of the orthogonal initialisation of the agent's output layer", keep=True),
    choice(
        "buffer_dtype",
        "auto",
        "storage of obs/state: `auto` = float16 where the space bounds allow it losslessly, `uint8` = quantised over the finite bounds",
        BUFFER_DTYPES,
        store=lambda v: v,
    ),  # fmt: skip
)

#: what the value-based algorithms add (IQL, VDN, QMIX, Qatten, QPLEX, OW / CW-QMIX)
VALUE_BASED: tuple[Option, ...] = (
    flag("double_q", True, "greedy next actions from the online agents, evaluated by the target agents", keep=True),
    flag("use_per", False, "prioritised replay: not implemented, only False is accepted"),
    flag("q_lambda", False, "the reference's Q(λ) target: refused (defective, docs/reference/algorithms.md §3); see `td_lambda`"),
    mapping("mixer_kwargs", "the mixer's keyword arguments (default: from the mixer options)"),
    real("per_alpha", 0.6, "accepted for preset fidelity; no effect (no prioritised replay)"),
    real("per_beta", 0.4, "accepted for preset fidelity; no effect (no prioritised replay)"),
    real("weight_decay", 0.0, "weight decay of the optimiser when non-zero (added to `optimizer_kwargs`)"),
)

#: what the actor-critic algorithms add (RIIT, VMIX, LICA, DOP); ε is off unless an algorithm sets it
ACTOR_CRITIC: tuple[Option, ...] = (
    real("td_lambda", 0.6, "λ of the critic's TD(λ) targets", unit=True, keep=True, aliases=("lambd",)),
    real("critic_lr", 1e-3, "learning rate of the critic and mixer (constant)", keep=True),
    real("entropy_coef", 0.0, "coefficient of the entropy term", keep=True),
    Option(
        "off_buffer_size",
        0,
        "capacity of the off-policy replay ring, in episodes (0: none)",
        "int",
        "an int >= 0",
        lambda v: not isinstance(v, bool) and int(v) >= 0,
        store=int,
    ),  # fmt: skip
    non_negative("act_noise", 0.1, "continuous actions: Gaussian exploration noise std over the action Box's half-width"),
    mapping("critic_kwargs", "the critic's keyword arguments (default: from the critic options)"),
)

#: the actor-critic defaults of the agent options: no ε-mixing
ACTOR_CRITIC_DEFAULTS: dict[str, Any] = {"epsilon_start": 0.0, "epsilon_finish": 0.0}

# ---------------------------------------------------------------------------------------------- options several algorithms share

MIXING_EMBED_DIM = integer("mixing_embed_dim", 32, "mixer embedding width E")
HYPERNET_EMBED = integer("hypernet_embed", 64, "hidden width Hh of the mixer's hypernetworks")
HYPERNET_LAYERS = integer("hypernet_layers", 2, "layers of the mixer's weight hypernetworks (1 or 2)")
MONOTONIC = flag("monotonic", True, "positive mixing weights (`|·|`); False is the paper's ablation")
POSITIVE = Option("positive", "abs", "the positive map of the mixing weights: `abs`, `softplus` or `quadratic`", "str")
#: the QMixer's sizes and options, as QMIX, WQMIX, RIIT and VMIX name them
QMIXER: tuple[Option, ...] = (MIXING_EMBED_DIM, HYPERNET_EMBED, HYPERNET_LAYERS, MONOTONIC, POSITIVE)
OFF_BATCH_SIZE = integer("off_batch_size", 64, "episodes per uniform batch of the off-policy ring", keep=True)
CRITIC_HIDDEN_DIM = integer("critic_hidden_dim", 128, "width of the per-agent critic network")

#: the families `depp options` accepts beside algorithm names
FAMILIES = ("common", "value-based", "actor-critic")


# ---------------------------------------------------------------------------------------------- a class's options


class OptionTable:
    """The options of one algorithm class, in order, with that class's defaults."""

    def __init__(self, owner: str, options: dict[str, Option]) -> None:
        self.owner = owner
        self.options = dict(options)
        self.aliases = {alias: o.name for o in self.options.values() for alias in o.aliases}

    @classmethod
    def of(cls, klass: type) -> OptionTable:
        """Merge ``options``, ``without_options`` and ``option_defaults`` along ``klass``'s bases, base first."""
        merged: dict[str, Option] = {}
        for base in reversed(klass.__mro__):
            own = base.__dict__
            for option in own.get("options", ()):
                merged[option.name] = option
            for name in own.get("without_options", ()):
                merged.pop(name)
            for name, default in own.get("option_defaults", {}).items():
                if name not in merged:
                    raise TypeError(f"{base.__name__}.option_defaults: {name!r} is not one of its options")
                merged[name] = merged[name].but(default=default)
        return cls(klass.__name__, merged)

    def __iter__(self) -> Iterator[Option]:
        return iter(self.options.values())

    def __contains__(self, name: object) -> bool:
        return name in self.options

    def __getitem__(self, name: str) -> Option:
        return self.options[name]

    def __len__(self) -> int:
        return len(self.options)

    def defaults(self) -> dict[str, Any]:
        """Every option's default."""
        return {o.name: o.default for o in self}

    def canonical(self, key: str) -> str:
        """The option a keyword stands for (an alias's option; any other key unchanged)."""
        return self.aliases.get(key, key)

    def keywords(self) -> list[str]:
        """Every accepted keyword, aliases included, sorted."""
        return sorted([*self.options, *self.aliases])

    def unknown(self, key: str, owner: str | None = None) -> TypeError:
        """The error for an unknown keyword: it names the keyword, the closest valid ones and all of them."""
        every = self.keywords()
        close = difflib.get_close_matches(key, every, n=3, cutoff=0.6)
        hint = f"; did you mean {' or '.join(close)}?" if close else ""
        return TypeError(f"{owner or self.owner}: unknown keyword {key!r}{hint} (valid keywords: {', '.join(every)})")

    def resolve(self, given: dict[str, Any], owner: str | None = None) -> dict[str, Any]:
        """Every option's value: ``given`` (aliases mapped, checked) over the defaults.

        TypeError for an unknown keyword or one given twice (as itself and an alias); ValueError
        for a value its check refuses.
        """
        owner = owner or self.owner
        values: dict[str, Any] = {}
        for key, value in given.items():
            name = self.canonical(key)
            if name not in self.options:
                raise self.unknown(key, owner)
            if name in values:
                raise TypeError(f"{owner}: {key!r} given twice (as {name!r} and an alias)")
            values[name] = value
        for name, value in values.items():
            self.options[name].validate(owner, value)
        return {**self.defaults(), **values}

    def signature(self) -> inspect.Signature:
        """The constructor's signature: ``policy``, ``env``, ``learning_rate`` positional, the rest keyword-only."""
        P = inspect.Parameter
        first = [P("policy", P.POSITIONAL_OR_KEYWORD, default=self["policy"].default, annotation=self["policy"].type)]
        first.append(P("env", P.POSITIONAL_OR_KEYWORD, default=None, annotation="Any"))
        lr = self["learning_rate"]
        first.append(P("learning_rate", P.POSITIONAL_OR_KEYWORD, default=lr.default, annotation=lr.type))
        rest = [P(o.name, P.KEYWORD_ONLY, default=o.default, annotation=o.type) for o in self if o.name not in ("policy", "learning_rate")]
        rest.append(P("_init_setup_model", P.KEYWORD_ONLY, default=True, annotation="bool"))
        return inspect.Signature([*first, *rest], return_annotation="None")


# ---------------------------------------------------------------------------------------------- listings


def format_default(value: Any) -> str:
    """A default as the docs write it: ``1e-3``, ``0.6``, ``1.0``, ``100,000``, ``"adam"``, ``True``."""
    if isinstance(value, bool) or value is None:
        return str(value)
    if isinstance(value, str):
        return f'"{value}"'
    if isinstance(value, int):
        return f"{value:,}" if abs(value) >= 10_000 else str(value)
    if isinstance(value, float) and value != 0 and abs(value) < 0.01:
        mantissa, exponent = f"{value:.6e}".split("e")
        return f"{mantissa.rstrip('0').rstrip('.')}e{int(exponent)}"
    if isinstance(value, float):
        return f"{value:.1f}" if value == int(value) else f"{value:g}"
    return repr(value)


def _keyword_cell(option: Option) -> str:
    aliases = f" ({', '.join(f'`{a}`' for a in option.aliases)})" if option.aliases else ""
    return f"`{option.name}`{aliases}"


def _allowed(option: Option) -> str:
    if option.allowed.startswith("in "):
        return f"{option.type} {option.allowed}"
    return option.allowed or option.type


def own_options(table: OptionTable, family: OptionTable | None) -> list[Option]:
    """The options of ``table`` that ``family`` lacks or defines otherwise (another default or meaning)."""
    if family is None:
        return list(table)
    return [o for o in table if family.options.get(o.name) != o]


def options_markdown(rows: Sequence[tuple[str, Sequence[Option]]]) -> str:
    """A Markdown table of ``(label, options)`` groups; with more than one group, a first column names each."""
    labelled = len(rows) > 1
    header = ["keyword (aliases)", "default", "type / allowed", "meaning"]
    if labelled:
        header.insert(0, "algorithm")
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    for label, options in rows:
        for option in options:
            cells = [_keyword_cell(option), f"`{format_default(option.default)}`", _allowed(option), option.meaning]
            if labelled:
                cells.insert(0, label)
            lines.append("| " + " | ".join(cell.replace("|", "\\|") for cell in cells) + " |")
    return "\n".join(lines)


def options_text(rows: Sequence[tuple[str, Sequence[Option]]]) -> str:
    """The plain listing of ``depp options``: one block per group, aligned columns, meaning last."""
    blocks = []
    for label, options in rows:
        cells = [(o.name + "".join(f" ({', '.join(o.aliases)})" for _ in o.aliases[:1]), format_default(o.default), _allowed(o), o.meaning)
                 for o in options]  # fmt: skip
        widths = [max([len(h), *(len(c[i]) for c in cells)]) for i, h in enumerate(("keyword", "default", "type / allowed"))]
        lines = [f"{label}: {len(options)} option(s)"]
        lines.append("  " + "  ".join(h.ljust(w) for h, w in zip(("keyword", "default", "type / allowed"), widths)) + "  meaning")
        lines += ["  " + "  ".join(c[i].ljust(widths[i]) for i in range(3)) + "  " + c[3] for c in cells]
        blocks.append("\n".join(lines))
    return "\n\n".join(blocks)
