"""``depp train`` / ``depp eval`` / ``depp reproduce matrix-games`` (small budgets)."""

from __future__ import annotations

import json

import pytest

from baselines.cli import main

SHAPED = "matrix_games/NonMonotonicShaped-v0"


def test_train_then_eval(tmp_path, capsys):
    out = tmp_path / "run"
    code = main(["train", "qmix", "--env", SHAPED, "--preset", "qmix_matrix", "--set", "batch_size=16", "--set", "buffer_size=64",
                 "--steps", "640", "--eval-every", "320", "--checkpoint-every", "320", "--out", str(out),
                 "--seed", "1", "--no-progress"])  # fmt: skip
    assert code == 0
    results = json.loads((out / "results.json").read_text())
    assert results["algo"] == "qmix" and results["num_timesteps"] >= 640 and results["gradient_steps"] > 0
    assert results["overrides"] == {"batch_size": 16, "buffer_size": 64}
    assert "mean_reward" in results["final_eval"] and len(results["evaluations"]) >= 2
    assert (out / "model.zip").exists() and (out / "progress.csv").exists() and (out / "evaluations.npz").exists()
    assert sorted(p.name for p in (out / "checkpoints").iterdir()) == ["qmix_320_steps.zip", "qmix_640_steps.zip"]
    capsys.readouterr()
    assert main(["eval", str(out / "model.zip"), "--env", SHAPED, "--episodes", "3"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["n_episodes"] == 3 and report["mean_length"] == 1.0


@pytest.mark.render
def test_eval_render_without_a_display_is_one_line(tmp_path, monkeypatch, one_line_error):
    import pygame

    from baselines import QMIX

    QMIX.from_preset("qmix_matrix", env=SHAPED, seed=0, batch_size=16, buffer_size=64).save(tmp_path / "m.zip")
    argv = ["eval", str(tmp_path / "m.zip"), "--env", SHAPED, "--episodes", "1", "--render"]
    for name in ("DISPLAY", "WAYLAND_DISPLAY", "SDL_VIDEODRIVER"):
        monkeypatch.delenv(name, raising=False)
    pygame.display.quit()  # SDL picks its driver again, now without a screen to find
    err = one_line_error(argv)
    assert "--render: render_mode='human' needs a display" in err and "--record out.gif" in err
    # a memory-only driver asked for on purpose (as in CI scripts) is honoured
    monkeypatch.setenv("SDL_VIDEODRIVER", "dummy")
    pygame.display.quit()
    assert main(argv) == 0
    pygame.display.quit()


def test_user_mistakes_are_one_line_with_suggestions(tmp_path, one_line_error):
    out = ["--out", str(tmp_path), "--steps", "10"]
    err = one_line_error(["train", "qmixx", "--env", SHAPED, *out])
    assert "unknown algorithm 'qmixx'; did you mean qmix" in err
    err = one_line_error(["train", "qmix", "--env", "depp/Battle-3n-v0", *out])
    assert "unknown env id 'depp/Battle-3n-v0'; did you mean depp/Battle-3m-v0" in err
    err = one_line_error(["train", "qmix", "--env", SHAPED, "--set", "td_lamda=0.3", *out])
    assert "unknown keyword 'td_lamda'; did you mean td_lambda" in err and "`depp options qmix` describes each" in err
    assert "double_q" not in err and len(err) < 200  # the close matches, not every keyword
    err = one_line_error(["train", "qmix", "--env", SHAPED, "--set", "lr=abc", *out])
    assert "learning_rate must be a positive number or a schedule, got 'abc'" in err
    with pytest.raises(ValueError, match="unknown algorithm"):  # --debug: the exception itself
        main(["--debug", "train", "qmixx", "--env", SHAPED, *out])


def test_train_bad_inputs(tmp_path, capsys):
    with pytest.raises(SystemExit, match="is for 'vdn'"):
        main(["train", "qmix", "--preset", "vdn", "--env", SHAPED, "--out", str(tmp_path)])
    with pytest.raises(SystemExit, match="KEY=VALUE"):
        main(["train", "qmix", "--env", SHAPED, "--set", "nonsense", "--out", str(tmp_path)])
    capsys.readouterr()
    with pytest.raises(SystemExit) as exit_info:
        main(["eval", str(tmp_path / "missing.zip"), "--env", SHAPED])
    assert exit_info.value.code == 2
    err = capsys.readouterr().err
    assert err.startswith("depp: error: ") and "is not a saved model" in err and err.count("\n") == 1


def test_reproduce_matrix_games_small(tmp_path, capsys):
    assert (
        main(
            ["reproduce", "matrix-games", "--out", str(tmp_path), "--seeds", "1", "--steps", "640", "--workers", "1", "--algos", "qmix,iql"]
        )
        == 0
    )
    text = (tmp_path / "matrix_games.md").read_text()
    assert "## nonmonotonic game" in text and "## shaped game" in text and "QMIX (ours" in text and "IQL (ours" in text
    assert "Paper, QMIX's learned Q_tot" in text
    data = json.loads((tmp_path / "matrix_games.json").read_text())
    assert len(data["runs"]) == 6 and all(len(r["table"]) == 3 for r in data["runs"])  # 2 algorithms x 3 games
    assert "report written to" in capsys.readouterr().out


def test_reproduce_matrix_games_shows_its_progress_and_refuses_empty_runs(tmp_path, capsys, one_line_error):
    argv = ["reproduce", "matrix-games", "--out", str(tmp_path), "--seeds", "1", "--steps", "320", "--workers", "1", "--algos", "qmix"]
    assert main(argv) == 0
    captured = capsys.readouterr()
    lines = [line for line in captured.out.splitlines() if line.startswith("QMIX on the")]
    assert sorted(line.split(",")[0] for line in lines) == [
        "QMIX on the nonmonotonic game",
        "QMIX on the shaped game",
        "QMIX on the wqmix game",
    ]
    assert "matrix games" in captured.err and "3/3" in captured.err  # the bar, on stderr
    for bad, message in (
        (["--seeds", "0"], "seeds must be a positive int, got 0"),
        (["--steps", "0"], "steps must be a positive int, got 0"),
    ):
        err = one_line_error(["reproduce", "matrix-games", "--out", str(tmp_path), "--algos", "qmix", *bad])
        assert message in err
