"""Every script in examples/ runs with --quick and does what it says; the README's generated parts are current."""

from __future__ import annotations

import importlib.util
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parent.parent
EXAMPLES = ROOT / "examples"
README = ROOT / "README.md"

SCRIPTS = [
    "01_pettingzoo_battle",
    "02_gymnasium_sb3_ppo",
    "03_supersuit_ppo_parameter_sharing",
    "04_qmix_battle_python_api",
    "05_qmix_mpe2_simple_spread",
    "06_record_gif_mp4",
    "07_epymarl_gymma",
    "08_benchmarl_task",
]


def load_example(name: str):
    spec = importlib.util.spec_from_file_location(f"example_{name}", EXAMPLES / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # so that pickle finds the module's classes (BenchMARL pickles its task)
    spec.loader.exec_module(module)
    return module


def test_the_examples_exist_take_quick_and_are_listed_in_the_readme():
    assert sorted(p.stem for p in EXAMPLES.glob("*.py")) == SCRIPTS
    readme = README.read_text()
    for name in SCRIPTS:
        text = (EXAMPLES / f"{name}.py").read_text()
        assert '"--quick"' in text and "def main(argv" in text, name
        assert f"examples/{name}.py" in readme, f"README does not list examples/{name}.py"


# ------------------------------------------------------------------ 1. PettingZoo loop with masks
def test_01_pettingzoo_battle_runs_as_a_script():
    done = subprocess.run(
        [sys.executable, str(EXAMPLES / "01_pettingzoo_battle.py"), "--quick"], capture_output=True, text=True, timeout=120
    )
    assert done.returncode == 0, done.stderr
    assert "episode 0:" in done.stdout and "episode 1:" in done.stdout and "unavailable actions sent: 0" in done.stdout


def test_01_pettingzoo_battle_plays_whole_battles_with_available_actions_only():
    example = load_example("01_pettingzoo_battle")
    result = example.main(["--quick", "--seed", "3"])
    assert len(result["returns"]) == 2 and result["episode_limit"] == 60
    assert all(1 <= n <= 60 for n in result["lengths"])
    for ret, won in zip(result["returns"], result["wins"]):
        assert 0.0 <= ret <= 20.0 + 1e-6  # SMAC's reward: only positive, a won 3m battle sums to exactly 20
        if won:
            assert ret == pytest.approx(20.0, abs=1e-6)
    assert result["invalid_actions"] == 0  # every action came from the mask
    again = example.main(["--quick", "--seed", "3"])
    assert again["returns"] == result["returns"] and again["lengths"] == result["lengths"]


# ------------------------------------------------------------------ 2. gym.make + SB3 PPO on the joint adapter
def test_02_ppo_on_the_joint_env_saves_a_model_that_predicts_joint_actions(tmp_path):
    gym = pytest.importorskip("gymnasium")
    from stable_baselines3 import PPO

    result = load_example("02_gymnasium_sb3_ppo").main(["--quick", "--out", str(tmp_path)])
    assert result["model_path"].exists() and result["num_timesteps"] >= 256
    assert result["episode_limit"] == 50 and all(1 <= n <= 50 for n in result["lengths"])
    for ret in result["returns"]:  # punishment 0: every reward is +10 per stag, at most 4 stags per episode
        assert 0 <= ret <= 40 and ret % 10 == 0
    model = PPO.load(result["model_path"])
    env = gym.make("depp_envs:depp/DiscretePP-v0")
    obs, _ = env.reset(seed=11)
    action, _ = model.predict(obs, deterministic=True)
    assert action.shape == (8,) and env.action_space.contains(action)
    assert env.action_space == gym.spaces.MultiDiscrete([6] * 8)


# ------------------------------------------------------------------ 3. SuperSuit + PPO, parameter sharing
def test_03_supersuit_seeding_gives_distinct_copies_and_repeats_under_the_seed():
    pytest.importorskip("supersuit")
    example = load_example("03_supersuit_ppo_parameter_sharing")
    vec, first = example.make_vec_env(5, 2)
    assert vec.num_envs == 16 and first.shape == (16, 75)
    assert not np.array_equal(first[:8], first[8:])  # copy 1 is not a clone of copy 0
    _, again = example.make_vec_env(5, 2)
    _, other = example.make_vec_env(6, 2)
    np.testing.assert_array_equal(first, again)
    np.testing.assert_array_equal(first[8:], other[:8])  # copy 1 of seed 5 = copy 0 of seed 6 (seed + i)
    assert not np.array_equal(first[:8], other[:8])


def test_03_supersuit_ppo_trains_one_shared_policy_that_acts_for_every_predator(tmp_path):
    pytest.importorskip("supersuit")
    from stable_baselines3 import PPO

    import depp_envs

    result = load_example("03_supersuit_ppo_parameter_sharing").main(["--quick", "--out", str(tmp_path)])
    assert result["model_path"].exists() and result["num_timesteps"] >= 512
    assert 1 <= result["episode_length"] <= 16 and 0 <= result["episode_return"] <= 40 and result["episode_return"] % 10 == 0
    # VecMonitor: SB3 saw whole episodes (16 agent rows x 32 steps of 16-step episodes), each a team return
    returns = result["training_episode_returns"]
    assert len(returns) >= 16 and all(0 <= r <= 40 and r % 10 == 0 for r in returns)
    model = PPO.load(result["model_path"])
    env = depp_envs.make("depp/DiscretePP-v0")
    observations, _ = env.reset(seed=2)
    actions, _ = model.predict(np.stack([observations[a] for a in env.agents]), deterministic=True)
    assert actions.shape == (8,) and all(env.action_space("predator_0").contains(int(u)) for u in actions)


# ------------------------------------------------------------------ 4. QMIX from the Python API
def test_04_qmix_battle_trains_saves_loads_and_picks_available_actions(tmp_path):
    import depp_envs
    from baselines import QMIX

    result = load_example("04_qmix_battle_python_api").main(["--quick", "--out", str(tmp_path)])
    assert result["model_path"].exists() and result["num_timesteps"] >= 600
    summary = result["summary"]
    assert summary["n_episodes"] == 4 and 1 <= summary["mean_length"] <= 60
    assert 0.0 <= summary["mean_return"] <= 20.0 + 1e-6 and 0.0 <= summary["win_rate"] <= 1.0
    assert result["chosen_available"] and all(result["chosen_available"]) and 1 <= result["hand_played_length"] <= 60
    model = QMIX.load(result["model_path"])
    assert (model.n_agents, model.obs_dim, model.n_actions, model.episode_limit) == (3, 30, 9, 60)
    env = depp_envs.make("depp/Battle-3m-v0")
    observations, infos = env.reset(seed=4)
    masks = np.stack([infos[a]["action_mask"] for a in env.agents]).astype(bool)
    obs = np.stack([observations[a] for a in env.agents])
    actions, _ = model.predict(obs, deterministic=True, action_masks=masks)
    assert all(masks[i, actions[i]] for i in range(3))


# ------------------------------------------------------------------ 5. QMIX on mpe2 simple_spread
def test_05_qmix_on_mpe2_simple_spread(tmp_path):
    pytest.importorskip("mpe2")
    from baselines import QMIX

    example = load_example("05_qmix_mpe2_simple_spread")
    result = example.main(["--quick", "--out", str(tmp_path)])
    assert (result["n_agents"], result["n_actions"], result["episode_limit"]) == (3, 5, 25)
    summary = result["summary"]
    assert summary["n_episodes"] == 4 and summary["mean_length"] == 25.0  # simple_spread only ends at max_cycles
    assert np.isfinite(summary["mean_return"]) and summary["mean_return"] <= 0.0  # minus distances and collisions
    model = QMIX.load(result["model_path"])
    env = example.make_spread()
    observations, _ = env.reset(seed=1)
    actions, _ = model.predict(np.stack([observations[a] for a in env.possible_agents]), deterministic=True)
    assert actions.shape == (3,) and all(0 <= int(u) < 5 for u in actions)


# ------------------------------------------------------------------ 6. GIF and MP4
def _gif_frames(path: Path) -> tuple[int, tuple[int, int], int]:
    from PIL import Image

    with Image.open(path) as image:
        durations = []
        for index in range(image.n_frames):
            image.seek(index)
            durations.append(image.info["duration"])
            image.convert("RGB").load()  # decodes every frame
        return image.n_frames, image.size, sum(durations)


def _mp4_frames(path: Path) -> tuple[int, tuple[int, int]]:
    import imageio_ffmpeg

    reader = imageio_ffmpeg.read_frames(str(path))
    meta = next(reader)
    width, height = meta["size"]
    count = 0
    for frame in reader:
        assert len(frame) == width * height * 3
        count += 1
    return count, (width, height)


def test_06_recordings_decode_with_one_frame_per_step_plus_one(tmp_path, monkeypatch):
    for module in ("PIL", "imageio_ffmpeg", "pygame"):
        pytest.importorskip(module)
    monkeypatch.setenv("SDL_VIDEODRIVER", "dummy")
    result = load_example("06_record_gif_mp4").main(["--quick", "--out", str(tmp_path)])
    gif, mp4 = result["recordings"]["random.gif"], result["recordings"]["random.mp4"]
    steps = gif["episode_length"]
    assert result["episode_limit"] == 20  # --quick cuts the battles at 20 steps
    assert 1 <= steps <= 20 and mp4["episode_length"] == steps  # the same seeded episode twice
    # the battle renderer prints the step number, so no two frames are alike: L + 1 frames in both files
    n, size, duration = _gif_frames(tmp_path / "random.gif")
    assert (n, size, duration) == (steps + 1, (640, 668), (steps + 1) * 120)  # 8 fps -> 12 hundredths of a second
    assert _mp4_frames(tmp_path / "random.mp4") == (steps + 1, (640, 668))
    # the trained model, through `depp eval --record`: the same greedy episode in both files
    gif_n, gif_size, _ = _gif_frames(tmp_path / "qmix.gif")
    mp4_n, mp4_size = _mp4_frames(tmp_path / "qmix.mp4")
    assert gif_n == mp4_n and 2 <= gif_n <= 21 and gif_size == mp4_size == (640, 668)


def test_06_depp_eval_record_refuses_other_suffixes(tmp_path):
    from baselines.cli import main

    with pytest.raises(SystemExit, match=r"\.gif, \.mp4"):
        main(["eval", str(tmp_path / "missing.zip"), "--env", "depp/Battle-3m-v0", "--record", str(tmp_path / "out.avi")])


# ------------------------------------------------------------------ 7. epymarl's gymma loop
EXPECTED_DPP_COMMAND = (
    'python src/main.py --config=qmix --env-config=gymma with env_args.time_limit=200 env_args.key="depp_envs:depp-gymma/DiscretePP-v0"'
)
EXPECTED_DPP_IPPO_COMMAND = (
    "python src/main.py --config=ippo --env-config=gymma with env_args.time_limit=200 "
    'env_args.key="depp_envs:depp-gymma-agents/DiscretePP-v0" common_reward=False'
)


def test_07_epymarl_command_and_episode_loop():
    done = subprocess.run([sys.executable, str(EXAMPLES / "07_epymarl_gymma.py"), "--quick"], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert done.stdout.splitlines()[:2] == [EXPECTED_DPP_COMMAND, EXPECTED_DPP_IPPO_COMMAND]
    example = load_example("07_epymarl_gymma")
    result = example.main(["--quick"])
    assert result["command"] == EXPECTED_DPP_COMMAND and (result["n_agents"], result["n_actions"]) == (8, 6)
    for episode in result["episodes"]:
        # Discrete PP ends early only when every predator is frozen or every stag caught; else at 200 steps
        assert episode["length"] == 200 and episode["episode_limit"] and not episode["terminal"]
        assert all(isinstance(v, (bool, int, float)) for v in episode["info"].values())  # epymarl sums them
        assert episode["return"] % 10 == 0 and 0 <= episode["return"] <= 40
    battle = example.main(["--quick", "--env", "depp/Battle-3m-v0"])
    assert "env_args.time_limit=60 " in battle["command"] and 'env_args.key="depp_envs:depp-gymma/Battle-3m-v0"' in battle["command"]
    for episode in battle["episodes"]:
        assert 1 <= episode["length"] <= 60 and episode["terminal"] == (episode["length"] < 60 or not episode["episode_limit"])


# ------------------------------------------------------------------ README: generated env table, pictures
def _between(text: str, start: str, end: str) -> str:
    match = re.search(re.escape(start) + r"\n(.*?)\n" + re.escape(end), text, flags=re.S)
    assert match, f"README.md has no {start} ... {end} block"
    return match.group(1).strip()


def test_readme_env_table_is_the_output_of_depp_envs_markdown(capsys):
    from baselines.cli import main

    main(["envs", "--markdown"])
    printed = capsys.readouterr().out.strip()
    assert _between(README.read_text(), "<!-- env-table -->", "<!-- /env-table -->") == printed, (
        "README.md's env table is stale: run python scripts/update_readme_env_table.py"
    )


def test_readme_keeps_the_ci_commands():
    """.ci/run reads one bash block after each marker: the quick start installs this package editable
    with the test tools and every extra the default suite exercises, pinning the CPU torch wheel
    through the constraints file, and then runs the main job; the test command is pytest."""
    text = README.read_text()
    commands = {}
    for marker in ("quickstart-command", "test-command"):
        match = re.search(rf"<!-- {marker} -->\n```bash\n([^\n]+)\n```", text)
        assert match, f"README.md lost the {marker} block"
        commands[marker] = match.group(1)
    quick = re.fullmatch(
        r'pip install -c constraints-cpu\.txt -e "\.\[([a-z,]+)\]" && depp reproduce matrix-games', commands["quickstart-command"]
    )
    assert quick, commands["quickstart-command"]
    assert {"dev", "render", "supersuit", "plot", "ray"} <= set(quick.group(1).split(","))  # numba is a core dependency
    assert commands["test-command"] == "pytest"
    ci = (ROOT / ".ci" / "run").read_text()
    assert "readme_command quickstart-command" in ci and "readme_command test-command" in ci


def test_readme_pictures_are_the_scripts_output(tmp_path, monkeypatch):
    for module in ("PIL", "pygame"):
        pytest.importorskip(module)
    from PIL import Image

    monkeypatch.setenv("SDL_VIDEODRIVER", "dummy")
    spec = importlib.util.spec_from_file_location("render_pictures", ROOT / "scripts" / "render_pictures.py")
    script = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(script)
    written = script.main(["--out", str(tmp_path)])
    readme = README.read_text()
    assert sorted(p.name for p in written) == sorted(script.PICTURES)
    for path in written:
        committed = ROOT / "docs" / "images" / path.name
        assert f"docs/images/{path.name}" in readme
        fresh, old = np.asarray(Image.open(path).convert("RGB")), np.asarray(Image.open(committed).convert("RGB"))
        assert fresh.shape == old.shape
        # the same scene; a few pixels may differ where another pygame-ce draws the text differently
        assert np.mean(np.all(fresh == old, axis=-1)) > 0.97, f"{committed} is stale: run scripts/render_pictures.py"


def test_fidelity_doc_names_only_tests_that_exist():
    import ast

    text = (ROOT / "docs" / "fidelity.md").read_text()
    tokens = re.findall(r"`([^`\s]*::[^`\s]+)`", text)
    assert len(tokens) > 100  # every family's table names its tests
    current, missing, defined = "", [], {}
    for token in tokens:
        path, _, name = token.rpartition("::")
        current = path or current  # `::name` continues the previous file
        if current not in defined:
            source = ROOT / "tests" / current
            tree = ast.parse(source.read_text()) if source.exists() else ast.Module(body=[], type_ignores=[])
            defined[current] = {n.name for n in ast.walk(tree) if isinstance(n, ast.FunctionDef)}
        if name not in defined[current]:
            missing.append(f"{current}::{name}")
    assert not missing, f"docs/fidelity.md names tests that do not exist: {missing}"


# ------------------------------------------------------------------ 8. BenchMARL task class
def test_08_benchmarl_example_without_benchmarl_says_how_to_install(monkeypatch, capsys):
    example = load_example("08_benchmarl_task")
    monkeypatch.setattr(example, "TaskClass", None)
    assert example.main(["--quick"]) == 2
    assert "pip install benchmarl" in capsys.readouterr().err


# ------------------------------------------------------------------ the examples extra
#: distributions of the modules the examples import, beyond the core dependencies
EXAMPLE_DISTRIBUTIONS = {"supersuit": "supersuit", "mpe2": "mpe2"}
#: what example 06 needs through depp_envs.core.recording (GIF and MP4 writing, drawing)
RECORDING_DISTRIBUTIONS = {"pygame-ce", "Pillow", "imageio-ffmpeg"}
#: installed on their own, as example 08 says: BenchMARL pins TorchRL below the torchrl extra's release
SEPARATE_INSTALLS = {"benchmarl", "torchrl"}
OUR_PACKAGES = {"depp_envs", "matrix_games", "baselines"}


def _requirement_names(text: str) -> set[str]:
    return {re.split(r"[<>=!~\[ ;]", line.strip(), maxsplit=1)[0] for line in text.strip().splitlines() if line.strip()}


def test_the_examples_extra_lists_exactly_what_the_examples_import():
    import configparser

    config = configparser.ConfigParser()
    config.read(ROOT / "setup.cfg")
    core = {name.replace("-", "_").lower() for name in _requirement_names(config["options"]["install_requires"])}
    imported = set()
    for script in EXAMPLES.glob("*.py"):
        for module in re.findall(r"^\s*(?:from|import) ([A-Za-z_]\w*)", script.read_text(), flags=re.M):
            if module not in sys.stdlib_module_names and module not in OUR_PACKAGES and module.lower() not in core:
                imported.add(module)
    assert imported - SEPARATE_INSTALLS == set(EXAMPLE_DISTRIBUTIONS), "an example imports a module the extra does not cover"
    expected = {EXAMPLE_DISTRIBUTIONS[m] for m in imported - SEPARATE_INSTALLS} | RECORDING_DISTRIBUTIONS
    assert _requirement_names(config["options.extras_require"]["examples"]) == expected


def test_the_readme_architecture_map_names_real_folders():
    block = re.search(r"## Architecture\n\n```\n(.*?)```", README.read_text(), flags=re.S)
    assert block, "README.md has no Architecture block"
    parents: list[str] = []
    named = 0
    for line in block.group(1).splitlines():
        if not line.strip() or line.startswith(" " * 20):  # a continued description
            continue
        depth = (len(line) - len(line.lstrip())) // 2
        # the names before the description: "core/", "networks/, policies/", "features.py, env.py"
        names = re.match(r"\s*((?:[\w.]+/?(?:, )?)+)", line).group(1).split(", ")
        for name in names:
            path = ROOT.joinpath(*parents[:depth], name)
            assert path.exists(), f"README's architecture map names {path.relative_to(ROOT)}, which does not exist"
            named += 1
        if len(names) == 1 and names[0].endswith("/"):
            parents = parents[:depth] + [names[0]]
    assert named >= 20
