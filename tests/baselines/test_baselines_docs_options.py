"""Each algorithm option is defined once (baselines/common/options.py); what derives from it is checked here.

The constructors (keyword checking, defaults, aliases, value checks, ``inspect.signature``), the
presets' checks, ``depp options`` and ``depp train --set``, and the option tables of
docs/baselines.md, which must be exactly what ``depp options`` prints.
"""

from __future__ import annotations

import inspect
import pydoc
from pathlib import Path

import numpy as np
import pytest

import baselines.configs as configs
from baselines.algos import ALGOS, DOP, IQL, LICA, OWQMIX, QMIX, QPLEX, RIIT, VMIX, Qatten
from baselines.cli import GENERATED_TABLE, main, options_listing, refresh_generated_tables
from baselines.common.options import Option, OptionTable, integer

DOCS = Path(__file__).resolve().parents[2] / "docs" / "baselines.md"
GAME = "matrix_games/NonMonotonic-v0"


def test_the_docs_tables_are_what_depp_options_prints():
    text = DOCS.read_text()
    commands = [m.group(2) for m in GENERATED_TABLE.finditer(text)]
    assert len(commands) >= 5 and any("common" in c for c in commands) and any("riit" in c for c in commands)
    fresh = refresh_generated_tables(text)
    assert fresh == text, (
        "docs/baselines.md: an option table differs from the definition; rewrite it with "
        'python -c "from pathlib import Path; from baselines.cli import refresh_generated_tables as r; '
        "p = Path('docs/baselines.md'); p.write_text(r(p.read_text()))\""
    )


def test_a_changed_default_makes_the_docs_check_fail(monkeypatch):
    text = DOCS.read_text()
    table = QMIX.option_table
    changed = OptionTable("QMIX", {**table.options, "mixing_embed_dim": table["mixing_embed_dim"].but(default=48)})
    monkeypatch.setattr(QMIX, "option_table", changed)
    fresh = refresh_generated_tables(text)
    assert fresh != text
    assert "| `QMIX` | `mixing_embed_dim` | `48` |" in fresh and "| `QMIX` | `mixing_embed_dim` | `32` |" in text


def test_the_signature_shows_every_option_with_its_default():
    for cls in {*ALGOS.values()}:
        params = inspect.signature(cls).parameters
        assert list(params)[:3] == ["policy", "env", "learning_rate"]
        assert all(p.kind is p.KEYWORD_ONLY for p in list(params.values())[3:])
        shown = {n: p.default for n, p in params.items() if n not in ("env", "_init_setup_model")}
        assert shown == cls.option_table.defaults(), cls.__name__
    assert inspect.signature(IQL).parameters["learning_rate"].default == 5e-4
    assert inspect.signature(IQL).parameters["td_lambda"].default == 0.0
    assert "entropy_coef" not in inspect.signature(VMIX).parameters and "ent_coef" in inspect.signature(VMIX).parameters
    assert "mixing_embed_dim: 'int' = 32" in pydoc.render_doc(QMIX)


def test_positional_use_and_the_class_defaults():
    model = QMIX("MlpPolicy", None, 5e-4, _init_setup_model=False)
    assert model.learning_rate == 5e-4 and model.policy_class is QMIX.policy_aliases["MlpPolicy"]
    assert IQL(_init_setup_model=False).batch_size == 32
    assert (VMIX(_init_setup_model=False).optimizer_name, VMIX(_init_setup_model=False).epsilon_start) == ("rmsprop", 0.5)


def test_every_default_passes_its_own_check():
    for cls in ALGOS.values():
        for option in cls.option_table:
            option.validate(cls.__name__, option.default)
            assert option.meaning and "\n" not in option.meaning, (cls.__name__, option.name)
            assert option.allowed and option.check is not None, (cls.__name__, option.name)
    with pytest.raises(TypeError, match="'loose': give the values it allows"):
        Option("loose", 1, "an option without a check")


def test_an_unknown_keyword_names_it_the_closest_and_the_valid_ones():
    with pytest.raises(TypeError) as info:
        QMIX(td_lamda=0.5)
    message = str(info.value)
    assert message.startswith("QMIX: unknown keyword 'td_lamda'; did you mean td_lambda")
    for valid in ("td_lambda", "mixing_embed_dim", "rnn_hidden_dim", "batch_size_run", "double_q"):
        assert valid in message
    with pytest.raises(TypeError, match="unknown keyword 'lambd'"):
        QMIX(lambd=0.5)  # the actor-critic alias is not a value-based one
    assert RIIT(lambd=0.3, _init_setup_model=False).td_lambda == 0.3


def test_aliases_map_and_a_keyword_given_twice_is_refused():
    model = QMIX(lr=2e-4, batch_size_run=3, rnn_hidden_dim=16, epsilon_anneal_time=9, _init_setup_model=False)
    assert (model.learning_rate, model.n_envs, model.hidden_size, model.exploration_steps) == (2e-4, 3, 16, 9)
    with pytest.raises(TypeError, match="'batch_size_run' given twice"):
        QMIX(n_envs=2, batch_size_run=3)


@pytest.mark.parametrize(
    "keywords, message",
    [
        ({"n_envs": 0}, "QMIX: n_envs must be an int >= 1, got 0"),
        ({"gamma": 1.5}, "QMIX: gamma must be in [0, 1], got 1.5"),
        ({"td_lambda": -0.1}, "QMIX: td_lambda must be in [0, 1], got -0.1"),
        ({"optimizer": "sgd"}, "QMIX: optimizer must be 'adam' or 'rmsprop', got 'sgd'"),
        ({"buffer_dtype": "int8"}, "QMIX: buffer_dtype must be one of ('auto', 'float32', 'float16', 'uint8'), got 'int8'"),
        ({"lr": "abc"}, "QMIX: learning_rate must be a positive number or a schedule, got 'abc'"),
    ],
)
def test_a_refused_value_names_the_option_the_value_and_what_is_allowed(keywords, message):
    with pytest.raises(ValueError) as info:
        QMIX(**keywords)
    assert str(info.value) == message


def test_a_subclass_declares_its_own_options_and_defaults():
    class Wide(QMIX):
        """QMIX with one more option and another default."""

        options = (integer("extra_width", 3, "a test option", low=1, keep=True),)
        option_defaults = {"mixing_embed_dim": 48}

    assert Wide(_init_setup_model=False).extra_width == 3 and Wide(extra_width=5, _init_setup_model=False).extra_width == 5
    assert Wide(env=GAME, n_envs=1, batch_size=1, buffer_size=2).policy.mixer.embed_dim == 48
    assert inspect.signature(Wide).parameters["extra_width"].default == 3
    with pytest.raises(ValueError, match="extra_width must be an int >= 1, got 0"):
        Wide(extra_width=0)
    with pytest.raises(TypeError, match="'mixing_embed_dims' is not one of its options"):
        type("Typo", (QMIX,), {"option_defaults": {"mixing_embed_dims": 8}})


def test_presets_are_checked_against_the_definition(tmp_path, monkeypatch):
    for name in configs.preset_names():
        configs.load_preset(name)  # every shipped preset's keys and values are accepted
    (tmp_path / "typo.yaml").write_text("algo: qmix\nparams:\n  td_lamda: 0.5\n")
    (tmp_path / "steep.yaml").write_text("algo: vdn\nparams:\n  gamma: 2\n")
    (tmp_path / "child.yaml").write_text("base: typo\nparams:\n  lr: 0.001\n")
    monkeypatch.setattr(configs, "CONFIG_DIR", tmp_path)
    configs._read.cache_clear()
    try:
        with pytest.raises(ValueError, match=r"preset 'typo' \(qmix\): unknown keyword 'td_lamda'; did you mean td_lambda"):
            configs.load_preset("typo")
        with pytest.raises(ValueError, match=r"preset 'child' \(qmix\): unknown keyword 'td_lamda'"):
            configs.load_preset("child")
        with pytest.raises(ValueError, match=r"preset 'steep' \(vdn\): gamma must be in \[0, 1\], got 2"):
            configs.load_preset("steep")
    finally:
        configs._read.cache_clear()


def test_depp_options_lists_the_options_with_defaults_and_meanings(capsys):
    assert main(["options", "qmix"]) == 0
    out = capsys.readouterr().out
    assert out.startswith("QMIX (qmix): ")
    for option in QMIX.option_table:
        line = next(line for line in out.splitlines() if line.split()[:1] == [option.name])
        assert option.meaning in line
    assert "exploration_steps (epsilon_anneal_time)  100,000" in out
    assert main(["options", "ow_qmix", "--markdown", "--own"]) == 0
    out = capsys.readouterr().out
    assert out == options_listing(["ow_qmix"], markdown=True, own=True) + "\n"
    assert "| `central_mixer` |" in out and "`buffer_size`" not in out  # its own options only
    assert {row.split("|")[1].strip() for row in out.splitlines()[2:]} == {
        f"`{o.name}`" for o in OWQMIX.option_table if o.name not in QMIX.__mro__[1].option_table.options
    }


def test_depp_options_and_train_refuse_mistakes_in_one_line(tmp_path, one_line_error):
    err = one_line_error(["options", "qmixx"])
    assert "unknown algorithm or family 'qmixx'; did you mean qmix" in err and "families: common, value-based, actor-critic" in err
    err = one_line_error(["options", "nonsense"])
    assert "'nonsense'" in err and "algorithms: cw_qmix, dop" in err and "families: common, value-based, actor-critic" in err
    err = one_line_error(["train", "qmix", "--env", GAME, "--set", "td_lamda=0.3", "--out", str(tmp_path)])
    assert "--set (QMIX): unknown keyword 'td_lamda'; did you mean td_lambda" in err
    assert err.rstrip().endswith("? `depp options qmix` describes each")
    assert "double_q" not in err and len(err) < 200  # the close matches, not all the keywords
    assert not (tmp_path / "config.json").exists()  # refused before anything was built


@pytest.mark.parametrize(
    "setting, message",
    [
        ("positive=foo", "--set (QMIX): positive must be one of ('abs', 'softplus', 'quadratic'), got 'foo'"),
        ("hidden_size=x", "--set (QMIX): hidden_size must be an int >= 1, got 'x'"),
        ("rnn_hidden_dim=3.7", "--set (QMIX): hidden_size must be an int >= 1, got 3.7"),
        ("hypernet_embed=0", "--set (QMIX): hypernet_embed must be an int >= 1, got 0"),
        ("use_per=true", "--set (QMIX): prioritised replay (use_per=True) is not implemented"),
        ("mixer_kwargs={}", "--set (QMIX): mixing_embed_dim, hypernet_embed given together with mixer_kwargs"),  # the preset's
        ("batch_size=6000", "--set (QMIX): batch_size (6000) cannot exceed buffer_size (5000)"),  # against the preset's buffer
    ],
)
def test_depp_train_refuses_a_bad_value_in_one_line_before_writing_anything(setting, message, tmp_path, one_line_error):
    out = tmp_path / "run"
    err = one_line_error(["train", "qmix", "--env", GAME, "--set", setting, "--out", str(out), "--no-progress"])
    assert err.startswith(f"depp: error: {message}") and err.rstrip().endswith("`depp options qmix` describes each"), err
    assert "Traceback" not in err and not out.exists()


def test_depp_train_refuses_the_run_settings_through_set_and_a_bad_device(tmp_path, one_line_error):
    out = tmp_path / "run"
    err = one_line_error(["train", "qmix", "--env", GAME, "--set", "seed=3", "--out", str(out)])
    assert "--set seed: the run sets it (--seed" in err
    err = one_line_error(["train", "qmix", "--env", GAME, "--device", "nonsense", "--out", str(out)])
    assert "--set (QMIX): device must be 'auto', a torch.device or a device name" in err and "got 'nonsense'" in err
    assert not out.exists()


def test_depp_options_own_names_the_inherited_options_an_algorithm_does_not_accept(capsys):
    assert main(["options", "vmix", "--own"]) == 0
    out = capsys.readouterr().out
    assert "  not accepted: target_update_interval, critic_lr, entropy_coef\n" in out
    assert main(["options", "vmix"]) == 0
    assert "not accepted" not in capsys.readouterr().out  # the full listing: nothing is compared
    assert main(["options", "riit", "--own"]) == 0
    assert "not accepted" not in capsys.readouterr().out
    markdown = options_listing(["riit", "vmix"], markdown=True, own=True)
    assert markdown.endswith("\n\n`VMIX` does not accept: `target_update_interval`, `critic_lr`, `entropy_coef`.")
    assert options_listing(["qmix"]).endswith(
        "\n\naliases in parentheses: the reference's key names (pymarl2's lr, rnn_hidden_dim, ...), "
        "accepted as keywords, in presets and by --set"
    )
    with pytest.raises(TypeError, match="Bad.without_options: 'critic_lrr' is not one of its inherited options"):
        type("Bad", (VMIX,), {"without_options": ("critic_lrr",)})


def test_help_shows_readable_defaults_and_annotations():
    text = pydoc.render_doc(QMIX)
    assert "object object at" not in text and "<the option's default>" in text
    assert "depp options" in text and "aliases" in text
    assert inspect.signature(OWQMIX).parameters["hysteretic_qmix"].annotation == "bool | None"
    assert inspect.signature(QMIX).parameters["seed"].annotation == "int | None"


#: bad values of each kind of option: (class, keywords, the exact message)
BAD_VALUES = [
    # integers: not a str, float, None or bool; ranges
    (QMIX, {"hidden_size": "x"}, "QMIX: hidden_size must be an int >= 1, got 'x'"),
    (QMIX, {"hidden_size": None}, "QMIX: hidden_size must be an int >= 1, got None"),
    (QMIX, {"hidden_size": 3.7}, "QMIX: hidden_size must be an int >= 1, got 3.7"),
    (QMIX, {"rnn_hidden_dim": True}, "QMIX: hidden_size must be an int >= 1, got True"),
    (QMIX, {"hidden_size": 0}, "QMIX: hidden_size must be an int >= 1, got 0"),
    (QMIX, {"verbose": "x"}, "QMIX: verbose must be an int >= 0, got 'x'"),
    (QMIX, {"verbose": -1}, "QMIX: verbose must be an int >= 0, got -1"),
    (QMIX, {"target_update_interval": -1}, "QMIX: target_update_interval must be an int >= 1, got -1"),
    (QMIX, {"t_max": 0}, "QMIX: t_max must be an int >= 1, got 0"),
    (QMIX, {"epsilon_anneal_time": -5}, "QMIX: exploration_steps must be an int >= 0, got -5"),
    (QMIX, {"seed": "abc"}, "QMIX: seed must be an int >= 0 or None, got 'abc'"),
    (QMIX, {"seed": 1.5}, "QMIX: seed must be an int >= 0 or None, got 1.5"),
    (DOP, {"tb_step": 0}, "DOP: tb_step must be an int >= 1, got 0"),
    (RIIT, {"off_buffer_size": 5000.7}, "RIIT: off_buffer_size must be an int >= 0, got 5000.7"),
    (RIIT, {"off_buffer_size": "7"}, "RIIT: off_buffer_size must be an int >= 0, got '7'"),
    (RIIT, {"off_batch_size": 0}, "RIIT: off_batch_size must be an int >= 1, got 0"),
    (VMIX, {"hypernet_layers": 3}, "VMIX: hypernet_layers must be 1 or 2, got 3"),
    (RIIT, {"hypernet_layers": True}, "RIIT: hypernet_layers must be 1 or 2, got True"),
    (QPLEX, {"adv_hypernet_layers": 0}, "QPLEX: adv_hypernet_layers must be 1 or 2, got 0"),
    (OWQMIX, {"central_mixing_embed_dim": 0}, "OWQMIX: central_mixing_embed_dim must be an int >= 1, got 0"),
    (Qatten, {"agent_own_state_size": 0}, "Qatten: agent_own_state_size must be an int >= 1 or None, got 0"),
    # reals: not a str or bool, finite, ranges
    (QMIX, {"gamma": "0.5"}, "QMIX: gamma must be in [0, 1], got '0.5'"),
    (QMIX, {"gamma": True}, "QMIX: gamma must be in [0, 1], got True"),
    (QMIX, {"gamma": float("nan")}, "QMIX: gamma must be in [0, 1], got nan"),
    (QMIX, {"epsilon_start": 5}, "QMIX: epsilon_start must be in [0, 1], got 5"),
    (QMIX, {"epsilon_finish": -0.1}, "QMIX: epsilon_finish must be in [0, 1], got -0.1"),
    (QMIX, {"grad_norm_clip": -1}, "QMIX: grad_norm_clip must be a number > 0, got -1"),
    (QMIX, {"grad_norm_clip": 0}, "QMIX: grad_norm_clip must be a number > 0, got 0"),
    (QMIX, {"weight_decay": -1}, "QMIX: weight_decay must be a number >= 0, got -1"),
    (QMIX, {"per_alpha": "high"}, "QMIX: per_alpha must be in [0, 1], got 'high'"),
    (QMIX, {"lr": float("inf")}, "QMIX: learning_rate must be a positive number or a schedule, got inf"),
    (QMIX, {"lr": True}, "QMIX: learning_rate must be a positive number or a schedule, got True"),
    (LICA, {"critic_lr": 0}, "LICA: critic_lr must be a number > 0, got 0"),
    (LICA, {"entropy_coef": -0.1}, "LICA: entropy_coef must be a number >= 0, got -0.1"),
    (RIIT, {"entropy_coef": "x"}, "RIIT: entropy_coef must be a number >= 0 or None, got 'x'"),
    (RIIT, {"act_noise": -0.1}, "RIIT: act_noise must be a number >= 0, got -0.1"),
    (VMIX, {"ent_coef": float("inf")}, "VMIX: ent_coef must be a number >= 0, got inf"),
    (OWQMIX, {"w": 2}, "OWQMIX: w (α) must be in [0, 1], got 2"),
    # flags: not a str or int
    (QMIX, {"obs_agent_id": "no"}, "QMIX: obs_agent_id must be True or False, got 'no'"),
    (QMIX, {"double_q": 1}, "QMIX: double_q must be True or False, got 1"),
    (OWQMIX, {"hysteretic_qmix": "yes"}, "OWQMIX: hysteretic_qmix must be True or False or None, got 'yes'"),
    (QPLEX, {"is_minus_one": False}, "QPLEX: is_minus_one must be True (False is not implemented), got False"),
    # choices
    (QMIX, {"positive": "foo"}, "QMIX: positive must be one of ('abs', 'softplus', 'quadratic'), got 'foo'"),
    (Qatten, {"type": "plain"}, "Qatten: type must be one of ('weighted',), got 'plain'"),
    (QMIX, {"optimizer": 3}, "QMIX: optimizer must be 'adam' or 'rmsprop', got 3"),
    (QMIX, {"policy": "CnnPolicy"}, "QMIX: policy must be one of ('RnnPolicy', 'MlpPolicy') or a policy class, got 'CnnPolicy'"),
    (QMIX, {"device": "gpu0"}, "QMIX: device must be 'auto', a torch.device or a device name ('cpu', 'cuda', 'cuda:1'), got 'gpu0'"),
    # mappings and paths
    (QMIX, {"mixer_kwargs": [1]}, "QMIX: mixer_kwargs must be a dict or None, got [1]"),
    (QMIX, {"tensorboard_log": 3}, "QMIX: tensorboard_log must be a folder (str or os.PathLike) or None, got 3"),
]


@pytest.mark.parametrize("cls, keywords, message", BAD_VALUES, ids=[f"{c.__name__}-{next(iter(k))}" for c, k, _ in BAD_VALUES])
def test_a_bad_value_of_each_kind_is_refused_before_anything_is_built(cls, keywords, message, monkeypatch):
    from stable_baselines3.common.base_class import BaseAlgorithm

    def never(*args, **kwargs):
        raise AssertionError("SB3's constructor ran before the check")

    monkeypatch.setattr(BaseAlgorithm, "__init__", never)
    with pytest.raises(ValueError) as info:
        cls(env=GAME, **keywords)
    assert str(info.value) == message


def test_numpy_scalars_are_accepted_and_stored_as_python_values():
    model = QMIX(hidden_size=np.int64(8), gamma=np.float32(0.5), obs_agent_id=np.bool_(False), seed=np.int32(3), _init_setup_model=False)
    assert (model.hidden_size, model.gamma, model.obs_agent_id) == (8, 0.5, False)
    assert (type(model.hidden_size), type(model.gamma), type(model.obs_agent_id)) == (int, float, bool)
    assert QMIX(lr=lambda progress: 1e-3 * progress, _init_setup_model=False).learning_rate(0.5) == 5e-4  # a schedule


@pytest.mark.parametrize(
    "cls, keywords, message",
    [
        (QMIX, {"mixer_kwargs": {"mixing_embed_dim": 8}, "mixing_embed_dim": 16},
         "QMIX: mixing_embed_dim given together with mixer_kwargs, which replaces the network options; "
         "put it in mixer_kwargs or leave mixer_kwargs out"),
        (RIIT, {"critic_kwargs": {}, "critic_hidden_dim": 16, "hypernet_layers": 2},
         "RIIT: critic_hidden_dim, hypernet_layers given together with critic_kwargs"),
        (DOP, {"critic_kwargs": {}, "critic_hidden_dim": 16}, "DOP: critic_hidden_dim given together with critic_kwargs"),
        (OWQMIX, {"policy_kwargs": {"central_rnn_hidden_dim": 8}, "central_rnn_hidden_dim": 16},
         "OWQMIX: central_rnn_hidden_dim given both as an option and in policy_kwargs; give each once"),
        (QMIX, {"weight_decay": 0.1, "optimizer_kwargs": {"weight_decay": 0.2}},
         "QMIX: weight_decay given both as an option (0.1) and in optimizer_kwargs (0.2); give it once"),
        (RIIT, {"riit_online": True, "off_buffer_size": 5000},
         "RIIT: off_buffer_size=5000 with riit_online=True, which has no off-policy stage; leave off_buffer_size out or 0"),
        (LICA, {"epsilon_start": 0.5}, "LICA: epsilon_start=0.5, but LICA samples its policy without ε-mixing"),
        (RIIT, {"epsilon_finish": 0.05}, "RIIT: epsilon_finish=0.05, but RIIT samples its policy without ε-mixing"),
        (OWQMIX, {"double_q": False}, "OWQMIX: double_q=False, but OWQMIX's greedy next actions always come from the online"),
        (Qatten, {"n_key_embedding_layer1": 16}, "Qatten: n_key_embedding_layer1 (16) must equal n_query_embedding_layer2 (32)"),
        (Qatten, {"qatten_key_input": "state_slice"}, "Qatten: qatten_key_input='state_slice' needs agent_own_state_size"),
    ],
)  # fmt: skip
def test_a_given_value_that_would_go_unread_is_refused(cls, keywords, message):
    with pytest.raises(ValueError) as info:
        cls(_init_setup_model=False, **keywords)
    assert str(info.value).startswith(message), str(info.value)


def test_options_an_algorithm_does_not_read_are_unknown_keywords():
    for cls, name in ((Qatten, "mixing_embed_dim"), (Qatten, "hypernet_embed"), (QPLEX, "mixing_embed_dim"),
                      (VMIX, "critic_lr"), (VMIX, "target_update_interval"), (VMIX, "entropy_coef"),
                      (VMIX, "off_buffer_size"), (LICA, "off_buffer_size"), (LICA, "act_noise"), (DOP, "act_noise")):  # fmt: skip
        with pytest.raises(TypeError, match=f"{cls.__name__}: unknown keyword '{name}'"):
            cls(**{name: cls.option_table.defaults().get(name, 1)})
    # what stays: riit_online without an explicit ring (the default's is not built), the mixer options without mixer_kwargs
    assert RIIT(riit_online=True, _init_setup_model=False).off_buffer_size == 0
    assert QMIX(mixer_kwargs={"mixing_embed_dim": 8}, _init_setup_model=False).mixer_kwargs == {"mixing_embed_dim": 8}


def test_vmix_has_no_critic_lr_and_reads_its_options_from_their_storage():
    model = VMIX(env=GAME, n_envs=1, buffer_size=2, batch_size=2, monotonic=False, seed=0)
    assert not hasattr(model, "critic_lr") and not hasattr(model, "entropy_coef") and not hasattr(model, "target_update_interval")
    assert model.monotonic is False and model.policy.critic_kwargs["monotonic"] is False
    assert RIIT(monotonic=False, _init_setup_model=False).monotonic is False
