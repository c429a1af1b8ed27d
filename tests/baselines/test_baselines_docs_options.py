"""Each algorithm option is defined once (baselines/common/options.py); what derives from it is checked here.

The constructors (keyword checking, defaults, aliases, value checks, ``inspect.signature``), the
presets' checks, ``depp options`` and ``depp train --set``, and the option tables of
docs/baselines.md, which must be exactly what ``depp options`` prints.
"""

from __future__ import annotations

import inspect
import pydoc
from pathlib import Path

import pytest

import baselines.configs as configs
from baselines.algos import ALGOS, IQL, OWQMIX, QMIX, RIIT, VMIX
from baselines.cli import GENERATED_TABLE, main, options_listing, refresh_generated_tables
from baselines.common.options import OptionTable, integer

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
            assert bool(option.allowed) == (option.check is not None), (cls.__name__, option.name)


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


def test_depp_options_and_train_refuse_mistakes_in_one_line(tmp_path, capsys):
    for argv, expected in (
        (["options", "qmixx"], "unknown algorithm 'qmixx'; did you mean qmix"),
        (["train", "qmix", "--env", GAME, "--set", "td_lamda=0.3", "--out", str(tmp_path)], "`depp options qmix` describes each"),
    ):
        capsys.readouterr()
        with pytest.raises(SystemExit) as exit_info:
            main(argv)
        assert exit_info.value.code == 2
        err = capsys.readouterr().err
        assert err.startswith("depp: error: ") and err.count("\n") == 1 and expected in err, err
    assert "unknown keyword 'td_lamda'; did you mean td_lambda" in err and "double_q" in err
    assert not (tmp_path / "config.json").exists()  # refused before anything was built
