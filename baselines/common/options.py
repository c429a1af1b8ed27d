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
import math
import os
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from baselines.common.buffers import BUFFER_DTYPES

#: the policy aliases every algorithm has (``policy_aliases``)
POLICY_NAMES = ("RnnPolicy", "MlpPolicy")


@dataclass(frozen=True)
class Option:
    """One keyword of an algorithm's constructor.

    Attributes:
        name: the keyword.
        default: its default (the class's; ``option_defaults`` of a subclass change it).
        meaning: one line for ``depp options`` and the docs.
        type: the annotation shown by ``inspect.signature``.
        allowed: the values the check accepts, as a phrase (``"an int >= 1"``).
        check: returns True for an allowed value (an exception counts as False); every option has one.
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

    def __post_init__(self) -> None:
        if self.check is None or not self.allowed:
            raise TypeError(f"option {self.name!r}: give the values it allows (allowed=...) and their check (check=...)")

    def but(self, **changes: Any) -> Option:
        """This option with some fields changed (another default, meaning or storage)."""
        return dataclasses.replace(self, **changes)

    def accepts(self, value: Any) -> bool:
        """Whether the check accepts ``value``."""
        try:
            return bool(self.check(value))
        except (TypeError, ValueError):
            return False

    def validate(self, owner: str, value: Any) -> None:
        """Raise ValueError naming the option, the value and what is allowed when the check refuses ``value``."""
        if not self.accepts(value):
            called = f"{self.name} ({self.symbol})" if self.symbol else self.name
            raise ValueError(f"{owner}: {called} must be {self.allowed}, got {value!r}")


def is_int(value: Any) -> bool:
    """Python and numpy ints, not bools."""
    return isinstance(value, (int, np.integer)) and not isinstance(value, (bool, np.bool_))


def is_real(value: Any) -> bool:
    """Finite Python and numpy ints and floats, not bools or strings."""
    return isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(value, (bool, np.bool_)) and math.isfinite(value)


def is_flag(value: Any) -> bool:
    """Python and numpy bools."""
    return isinstance(value, (bool, np.bool_))


def _dict(value: Any) -> dict[str, Any]:
    return dict(value or {})


def _or_none(store: Callable[[Any], Any]) -> Callable[[Any], Any]:
    return lambda v: None if v is None else store(v)


def _checked(allowed: str, check: Callable[[Any], bool], none: bool) -> tuple[str, Callable[[Any], bool]]:
    if not none:
        return allowed, check
    return f"{allowed} or None", lambda v: v is None or check(v)


def integer(
    name: str, default: Any, meaning: str, *, low: int | None = None, choices: Sequence[int] = (), keep: bool = False, **fields: Any
) -> Option:
    """An int option (numpy ints too, never a bool): ``>= low``, or one of ``choices``; a None default allows None.

    ``keep``: stored as an int attribute.
    """
    none = default is None
    if choices:
        allowed = " or ".join(str(c) for c in choices)
        test = lambda v: is_int(v) and v in choices  # noqa: E731
    elif low is not None:
        allowed, test = f"an int >= {low}", lambda v: is_int(v) and v >= low
    else:
        allowed, test = "an int", is_int
    allowed, check = _checked(allowed, test, none)
    store = (_or_none(int) if none else int) if keep else None
    return Option(name, default, meaning, "int | None" if none else "int", allowed, check, store=store, **fields)


def real(
    name: str, default: Any, meaning: str, *, unit: bool = False, low: float | None = None, above: float | None = None,
    keep: bool = False, **fields: Any,
) -> Option:  # fmt: skip
    """A finite float option (ints and numpy numbers too, never a bool or a string); a None default allows None.

    ``unit``: it must lie in [0, 1]; ``low`` / ``above``: ``>= low`` / ``> above``; ``keep``: stored as a float attribute.
    """
    none = default is None
    if unit:
        allowed, test = "in [0, 1]", lambda v: is_real(v) and 0 <= v <= 1
    elif above is not None:
        allowed, test = f"a number > {above:g}", lambda v: is_real(v) and v > above
    elif low is not None:
        allowed, test = f"a number >= {low:g}", lambda v: is_real(v) and v >= low
    else:
        allowed, test = "a finite number", is_real
    allowed, check = _checked(allowed, test, none)
    store = (_or_none(float) if none else float) if keep else None
    return Option(name, default, meaning, "float | None" if none else "float", allowed, check, store=store, **fields)


def flag(name: str, default: bool | None, meaning: str, *, keep: bool = False, **fields: Any) -> Option:
    """A bool option (numpy bools too); a None default allows None. ``keep``: stored as a bool attribute."""
    none = default is None
    allowed, check = _checked("True or False", is_flag, none)
    store = (_or_none(bool) if none else bool) if keep else None
    return Option(name, default, meaning, "bool | None" if none else "bool", allowed, check, store=store, **fields)


def choice(name: str, default: str | None, meaning: str, choices: Sequence[str], **fields: Any) -> Option:
    """A str option that must be one of ``choices``; a None default allows None."""
    values = tuple(choices)
    allowed, check = _checked(f"one of {values}", lambda v: isinstance(v, str) and v in values, default is None)
    return Option(name, default, meaning, "str | None" if default is None else "str", allowed, check, **fields)


def mapping(name: str, meaning: str, *, keep: bool = True, **fields: Any) -> Option:
    """A dict option, default None; ``keep``: stored as a dict (``{}`` for None)."""
    check = lambda v: v is None or isinstance(v, Mapping)  # noqa: E731
    return Option(name, None, meaning, "dict[str, Any] | None", "a dict or None", check, store=_dict if keep else None, **fields)


def unused(option: Option, why: str) -> Option:
    """``option`` accepted (and checked) for the presets' sake only: nothing reads it, ``why`` says so."""
    return option.but(meaning=f"accepted for preset compatibility; {why}", store=None)


def _positive_rate(value: Any) -> bool:
    return callable(value) or (is_real(value) and value > 0)


def _device(value: Any) -> bool:
    import torch

    if isinstance(value, torch.device):
        return True
    if not isinstance(value, str):
        return False
    try:
        return value == "auto" or bool(torch.device(value))
    except RuntimeError:
        return False


# ---------------------------------------------------------------------------------------------- the groups

BUFFER_SIZE = integer("buffer_size", 5000, "replay buffer capacity, in episodes", low=1, keep=True)
BATCH_SIZE = integer("batch_size", 128, "episodes per training batch (at most `buffer_size`)", low=1, keep=True)
TARGET_UPDATE_INTERVAL = integer("target_update_interval", 200, "episodes between hard target copies", low=1, keep=True)

#: the options of every algorithm (MultiAgentAlgorithm): run, buffer, cadence and SB3's own
COMMON: tuple[Option, ...] = (
    Option(
        "policy", "RnnPolicy", "policy class or alias: `RnnPolicy` (GRU agents) or `MlpPolicy` (feed-forward)", "str | type",
        f"one of {POLICY_NAMES} or a policy class", lambda v: isinstance(v, type) or (isinstance(v, str) and v in POLICY_NAMES),
    ),
    Option(
        "learning_rate",
        1e-3,
        "learning rate of the agents (actor-critic: of the actor); SB3 schedules allowed",
        "float | Schedule",
        "a positive number or a schedule",
        _positive_rate,
        aliases=("lr",),
    ),
    integer(
        "n_envs",
        8,
        "episodes collected per iteration (rollout processes); env copies when `env` is an id",
        low=1,
        keep=True,
        aliases=("batch_size_run",),
    ),
    BUFFER_SIZE,
    BATCH_SIZE,
    real("gamma", 0.99, "discount", unit=True, keep=True),
    TARGET_UPDATE_INTERVAL,
    real("grad_norm_clip", 10.0, "global L2 gradient-norm clip", above=0, keep=True),
    integer("updates_per_iteration", 1, "training calls per collection iteration (1 = pymarl2)", low=0, keep=True),
    integer("t_max", 10_050_000, "env steps of a run (`depp train`'s default `--steps`)", low=1, keep=True),
    integer("test_nepisode", 20, "greedy episodes per evaluation (`depp train`)", low=1, keep=True),
    integer("test_interval", 2000, "env steps between evaluations (`depp train`)", low=1, keep=True),
    flag("test_greedy", True, "evaluate greedily", keep=True),
    mapping("env_kwargs", "env configuration when `env` is a registered id"),
    mapping("policy_kwargs", "extra keyword arguments of the policy (SB3)", keep=False),
    integer("stats_window_size", 100, "episodes averaged in the `rollout/*` logs (SB3)", low=1),
    Option(
        "tensorboard_log", None, "TensorBoard log folder (SB3)", "str | None", "a folder (str or os.PathLike) or None",
        lambda v: v is None or isinstance(v, (str, os.PathLike)),
    ),
    integer("verbose", 0, "0: quiet, 1: info (SB3)", low=0),
    integer("seed", None, "seed of Python, NumPy, torch and the env copies (`seed + j`)", low=0),
    Option(
        "device", "auto", "torch device (SB3's `auto`: CUDA when available)", "torch.device | str",
        "'auto', a torch.device or a device name ('cpu', 'cuda', 'cuda:1')", _device,
    ),
)  # fmt: skip

#: λ of the TD(λ) targets (value-based: of Q_tot; actor-critic: of the critic)
TD_LAMBDA = real("td_lambda", 0.6, "λ of the TD(λ) targets (0: one-step targets)", unit=True, keep=True)

#: the options of every agent-based algorithm, value-based and actor-critic alike
AGENT: tuple[Option, ...] = (
    Option(
        "optimizer",
        "adam",
        "optimiser of every network",
        "str",
        "'adam' or 'rmsprop'",
        lambda v: isinstance(v, str) and v.lower() in ("adam", "rmsprop"),
        store=lambda v: v.lower(),
        attribute="optimizer_name",
    ),  # fmt: skip
    mapping("optimizer_kwargs", "keyword arguments of the torch optimiser"),
    TD_LAMBDA,
    integer("hidden_size", 64, "agent network width (GRU hidden size)", low=1, keep=True, aliases=("rnn_hidden_dim",)),
    integer(
        "exploration_steps",
        100_000,
        "env steps over which ε anneals from `epsilon_start` to `epsilon_finish` (0: `epsilon_finish` at once)",
        low=0,
        keep=True,
        aliases=("epsilon_anneal_time",),
    ),  # fmt: skip
    real("epsilon_start", 1.0, "ε at step 0", unit=True, keep=True),
    real("epsilon_finish", 0.05, "ε after `exploration_steps`", unit=True, keep=True),
    flag("obs_last_action", True, "agent input: the last action one-hot", keep=True),
    flag("obs_agent_id", True, "agent input: the agent-id one-hot", keep=True),
    flag("use_layer_norm", False, "LayerNorm in the agent network", keep=True),
    flag("use_orthogonal", False, "orthogonal initialisation of the agent network", keep=True),
    real("gain", 0.01, "gain of the orthogonal initialisation of the agent's output layer", above=0, keep=True),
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
    mapping("mixer_kwargs", "the mixer's keyword arguments (default: from the mixer options, which are then not given)"),
    unused(real("per_alpha", 0.6, "prioritised replay's α", unit=True), "not read (no prioritised replay)"),
    unused(real("per_beta", 0.4, "prioritised replay's β", unit=True), "not read (no prioritised replay)"),
    real("weight_decay", 0.0, "weight decay of the optimiser when non-zero (added to `optimizer_kwargs`)", low=0),
)

#: what the actor-critic algorithms add (RIIT, VMIX, LICA, DOP); ε is off unless an algorithm sets it
ACTOR_CRITIC: tuple[Option, ...] = (
    BUFFER_SIZE.but(meaning="capacity of the on-policy ring, in episodes (the newest ones)"),
    BATCH_SIZE.but(meaning="episodes per on-policy batch (at most `buffer_size`): the newest ones or a uniform draw, by algorithm"),
    TD_LAMBDA.but(meaning="λ of the critic's TD(λ) targets", aliases=("lambd",)),
    real("critic_lr", 1e-3, "learning rate of the critic and mixer (constant)", above=0, keep=True),
    real("entropy_coef", 0.0, "coefficient of the entropy term", low=0, keep=True),
    mapping("critic_kwargs", "the critic's keyword arguments (default: from the critic options, which are then not given)"),
)

#: the actor-critic defaults of the agent options: no ε-mixing
ACTOR_CRITIC_DEFAULTS: dict[str, Any] = {"epsilon_start": 0.0, "epsilon_finish": 0.0}

# ---------------------------------------------------------------------------------------------- options several algorithms share

MIXING_EMBED_DIM = integer("mixing_embed_dim", 32, "mixer embedding width E", low=1)
HYPERNET_EMBED = integer("hypernet_embed", 64, "hidden width Hh of the mixer's hypernetworks", low=1)
HYPERNET_LAYERS = integer("hypernet_layers", 2, "layers of the mixer's weight hypernetworks", choices=(1, 2))
MONOTONIC = flag("monotonic", True, "positive mixing weights (`|·|`); False is the paper's ablation", keep=True)
#: the positive maps of the QMixer (baselines.networks.mixers.positive_map)
POSITIVE_MAPS = ("abs", "softplus", "quadratic")
POSITIVE = choice("positive", "abs", "the positive map of the mixing weights", POSITIVE_MAPS)
#: the QMixer's sizes and options, as QMIX, WQMIX, RIIT and VMIX name them
QMIXER: tuple[Option, ...] = (MIXING_EMBED_DIM, HYPERNET_EMBED, HYPERNET_LAYERS, MONOTONIC, POSITIVE)
#: the off-policy ring beside the on-policy one (RIIT, DOP)
OFF_BUFFER_SIZE = integer("off_buffer_size", 0, "capacity of the off-policy replay ring, in episodes (0: none)", low=0, keep=True)
OFF_BATCH_SIZE = integer("off_batch_size", 64, "episodes per uniform batch of the off-policy ring", low=1, keep=True)
CRITIC_HIDDEN_DIM = integer("critic_hidden_dim", 128, "width of the per-agent critic network", low=1)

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
                if name not in merged:
                    raise TypeError(f"{base.__name__}.without_options: {name!r} is not one of its inherited options")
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

    def unknown(self, key: str, owner: str | None = None, *, listing: bool = True) -> TypeError:
        """The error for an unknown keyword: it names the keyword, the closest valid ones and (``listing``) all of them."""
        every = self.keywords()
        close = difflib.get_close_matches(key, every, n=3, cutoff=0.6)
        hint = f"; did you mean {' or '.join(close)}?" if close else ""
        every_one = f" (valid keywords: {', '.join(every)})" if listing else ""
        return TypeError(f"{owner or self.owner}: unknown keyword {key!r}{hint}{every_one}")

    def given(self, keywords: Iterator[str] | Sequence[str]) -> frozenset[str]:
        """The options that ``keywords`` (aliases included) name."""
        return frozenset(self.canonical(k) for k in keywords)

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


def not_accepted(table: OptionTable, family: OptionTable | None) -> list[str]:
    """The options of ``family`` that ``table`` does not accept (its class's ``without_options``)."""
    return [] if family is None else [name for name in family.options if name not in table]


#: the note under a listing that shows aliases
ALIASES_NOTE = (
    "aliases in parentheses: the reference's key names (pymarl2's lr, rnn_hidden_dim, ...), accepted as keywords, in presets and by --set"
)


def options_markdown(rows: Sequence[tuple[str, Sequence[Option]]], absent: Mapping[str, Sequence[str]] | None = None) -> str:
    """A Markdown table of ``(label, options)`` groups; with more than one group, a first column names each.

    ``absent``: per label, the inherited options it does not accept, listed under the table.
    """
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
    refused = [(label, names) for label, names in (absent or {}).items() if names]
    if refused:
        lines.append("")
        lines += [f"{label} does not accept: {', '.join(f'`{n}`' for n in names)}." for label, names in refused]
    return "\n".join(lines)


def options_text(rows: Sequence[tuple[str, Sequence[Option]]], absent: Mapping[str, Sequence[str]] | None = None) -> str:
    """The plain listing of ``depp options``: one block per group, aligned columns, meaning last.

    ``absent``: per label, the inherited options it does not accept (a line "not accepted: ..." under its block).
    """
    blocks = []
    for label, options in rows:
        cells = [(o.name + "".join(f" ({', '.join(o.aliases)})" for _ in o.aliases[:1]), format_default(o.default), _allowed(o), o.meaning)
                 for o in options]  # fmt: skip
        widths = [max([len(h), *(len(c[i]) for c in cells)]) for i, h in enumerate(("keyword", "default", "type / allowed"))]
        lines = [f"{label}: {len(options)} option(s)"]
        lines.append("  " + "  ".join(h.ljust(w) for h, w in zip(("keyword", "default", "type / allowed"), widths)) + "  meaning")
        lines += ["  " + "  ".join(c[i].ljust(widths[i]) for i in range(3)) + "  " + c[3] for c in cells]
        names = (absent or {}).get(label, ())
        if names:
            lines.append(f"  not accepted: {', '.join(names)}")
        blocks.append("\n".join(lines))
    if any(o.aliases for _, options in rows for o in options):
        blocks.append(ALIASES_NOTE)
    return "\n\n".join(blocks)
