"""The SB3 surface: save/load, callbacks, logger keys, progress bar, predict contract, PettingZoo envs."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from stable_baselines3.common.callbacks import BaseCallback, CallbackList, CheckpointCallback
from stable_baselines3.common.logger import configure

import depp_envs
from baselines.algos import IQL, QMIX, VDN
from baselines.common.adapters import PettingZooBatchedEnv
from baselines.common.evaluation import MultiAgentEvalCallback, evaluate_multiagent_policy
from baselines.policies import ValueMixingPolicy

SHAPED = "matrix_games/NonMonotonicShaped-v0"
DPP = "depp/DiscretePP-v0"


def small(cls=QMIX, env=DPP, **kw):
    return cls(env=env, n_envs=2, batch_size=2, buffer_size=8, seed=0, **kw)


def greedy_rollout(model, env_id=DPP, steps=30, seed=5):
    env = depp_envs.make_batched(env_id, 2, seed=seed)
    step = env.reset(seed=seed)
    state, start, out = None, np.ones(2, bool), []
    for _ in range(steps):
        actions, state = model.predict(step.obs, state=state, episode_start=start, deterministic=True, action_masks=step.avail_actions)
        out.append(actions.copy())
        step = env.step(actions)
        start = step.terminated | step.truncated
    return np.stack(out)


@pytest.mark.parametrize("cls", [IQL, VDN, QMIX])
def test_save_load_identical_greedy_actions_and_optimizer_state(cls, tmp_path):
    model = small(cls)
    model.learn(600)
    model.save(tmp_path / "m")
    loaded = cls.load(tmp_path / "m.zip")
    np.testing.assert_array_equal(greedy_rollout(model), greedy_rollout(loaded))
    assert loaded.num_timesteps == model.num_timesteps and loaded._n_updates == model._n_updates
    s0, s1 = model.policy.optimizer.state_dict(), loaded.policy.optimizer.state_dict()
    assert s0["state"].keys() == s1["state"].keys()
    assert all(torch.equal(s0["state"][k]["exp_avg"], s1["state"][k]["exp_avg"]) for k in s0["state"])
    for key, value in model.policy.target_agent.state_dict().items():
        assert torch.equal(value, loaded.policy.target_agent.state_dict()[key])


def test_resume_continues_the_run(tmp_path):
    model = small()
    model.learn(400)
    model.save(tmp_path / "m.zip")
    resumed = QMIX.load(tmp_path / "m.zip", env=DPP)
    steps_before, updates_before = resumed.num_timesteps, resumed._n_updates
    resumed.learn(400, reset_num_timesteps=False)
    assert resumed.num_timesteps >= steps_before + 400
    assert resumed._n_updates > updates_before
    assert resumed.exploration_rate < model.exploration_rate  # ε continued from the saved step count


def test_policy_only_save_load(tmp_path):
    model = small()
    model.policy.save(str(tmp_path / "policy.pt"))
    policy = ValueMixingPolicy.load(str(tmp_path / "policy.pt"))
    obs = np.random.default_rng(0).random((model.n_agents, model.obs_dim)).astype(np.float32)
    a0, _ = model.policy.predict(obs, deterministic=True)
    a1, _ = policy.predict(obs, deterministic=True)
    np.testing.assert_array_equal(a0, a1)


def test_load_with_mismatched_env_is_a_clear_error(tmp_path):
    model = small(env=SHAPED)
    model.save(tmp_path / "m.zip")
    with pytest.raises(ValueError, match="does not match the model's spaces.*n_agents: model 2 vs env 8"):
        QMIX.load(tmp_path / "m.zip", env=DPP)
    with pytest.raises(ValueError, match="holds a 'qmix' model"):
        VDN.load(tmp_path / "m.zip")
    with pytest.raises(ValueError, match="does not match"):
        model.set_env(DPP)


def test_checkpoint_callback_writes_atomic_files(tmp_path):
    model = small()
    model.learn(400, callback=CheckpointCallback(save_freq=50, save_path=str(tmp_path), name_prefix="qmix"))
    files = sorted(p.name for p in tmp_path.iterdir())
    assert "qmix_100_steps.zip" in files and "qmix_400_steps.zip" in files
    assert not any(".tmp" in f for f in files)
    QMIX.load(tmp_path / "qmix_400_steps.zip")


class Recorder(BaseCallback):
    def __init__(self, stop_after: int | None = None):
        super().__init__()
        self.events: list[str] = []
        self.stop_after = stop_after
        self.seen_locals: set[str] = set()

    def _on_training_start(self):
        self.events.append("training_start")

    def _on_rollout_start(self):
        self.events.append("rollout_start")

    def _on_step(self):
        self.events.append("step")
        self.seen_locals |= set(self.locals)
        return self.stop_after is None or self.n_calls < self.stop_after

    def _on_rollout_end(self):
        self.events.append("rollout_end")

    def _on_training_end(self):
        self.events.append("training_end")


def test_callback_order_and_locals():
    rec = Recorder()
    small(env=SHAPED).learn(6, callback=rec)  # 3 iterations of 2 one-step episodes
    assert rec.events == ["training_start"] + ["rollout_start", "step", "rollout_end"] * 3 + ["training_end"]
    assert {"new_obs", "rewards", "dones", "infos", "actions"} <= rec.seen_locals


def test_callback_returning_false_stops_training():
    rec = Recorder(stop_after=7)
    model = small(env=SHAPED)
    model.learn(10_000, callback=CallbackList([rec]))
    assert rec.events.count("step") == 7 and model.num_timesteps == 14 and rec.events[-1] == "training_end"


def test_progress_bar_runs():
    small(env=SHAPED).learn(40, progress_bar=True)


def test_logger_keys(tmp_path):
    model = small(env="depp/Battle-3m-v0")
    model.set_logger(configure(str(tmp_path), ["csv"]))
    model.learn(300)
    header = (tmp_path / "progress.csv").read_text().splitlines()[0].split(",")
    for key in ("rollout/ep_rew_mean", "rollout/ep_len_mean", "rollout/exploration_rate", "rollout/win_rate", "train/loss",
                "train/td_error_abs", "train/grad_norm", "train/learning_rate", "time/fps", "time/total_timesteps"):  # fmt: skip
        assert key in header, key


def test_tensorboard_log_writes_the_scalars_the_csv_logger_records(tmp_path):
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator  # the dev extra has tensorboard

    model = small(env="depp/Battle-3m-v0", tensorboard_log=str(tmp_path / "tb"))
    model.learn(300, tb_log_name="qmix_run")  # SB3's layout: <tensorboard_log>/<tb_log_name>_<n>
    run_dir = tmp_path / "tb" / "qmix_run_1"
    assert list(run_dir.glob("events.out.tfevents.*"))
    events = EventAccumulator(str(run_dir))
    events.Reload()
    tags = set(events.Tags()["scalars"])
    for key in ("rollout/ep_rew_mean", "rollout/win_rate", "rollout/exploration_rate", "train/loss", "train/td_error_abs"):
        assert key in tags, key
    assert "time/episodes" not in tags  # recorded with exclude="tensorboard"

    # the same run logged to CSV and TensorBoard at once: the same values at the same steps
    both = small(env="depp/Battle-3m-v0")
    both.set_logger(configure(str(tmp_path / "both"), ["csv", "tensorboard"]))
    both.learn(300)
    rows = (tmp_path / "both" / "progress.csv").read_text().splitlines()
    header = rows[0].split(",")
    csv_loss = [
        (int(float(r[header.index("time/total_timesteps")])), float(r[header.index("train/loss")]))
        for r in (row.split(",") for row in rows[1:])
        if r[header.index("train/loss")]
    ]
    events = EventAccumulator(str(tmp_path / "both"))
    events.Reload()
    tb_loss = [(e.step, e.value) for e in events.Scalars("train/loss")]
    assert csv_loss and [step for step, _ in tb_loss] == [step for step, _ in csv_loss]
    np.testing.assert_allclose([v for _, v in tb_loss], [v for _, v in csv_loss], rtol=1e-6)


def test_eval_callback_and_evaluate(tmp_path):
    model = small(env=SHAPED)
    cb = MultiAgentEvalCallback(
        SHAPED, n_eval_episodes=3, eval_freq=5, log_path=str(tmp_path), best_model_save_path=str(tmp_path), verbose=0
    )
    model.learn(40, callback=cb)
    assert (tmp_path / "evaluations.npz").exists() and (tmp_path / "best_model.zip").exists()
    assert "eval/mean_reward" in model.logger.name_to_value or cb.evaluations_results
    mean, std = evaluate_multiagent_policy(model, SHAPED, n_eval_episodes=4)
    assert np.isfinite(mean) and std >= 0
    returns, lengths = evaluate_multiagent_policy(model, SHAPED, n_eval_episodes=5, return_episode_rewards=True)
    assert len(returns) == 5 and lengths == [1] * 5


def test_predict_contract():
    model = small()
    N, O, A, H = model.n_agents, model.obs_dim, model.n_actions, model.hidden_size
    obs = np.zeros((N, O), np.float32)
    actions, (h, a_prev) = model.predict(obs, deterministic=True)
    assert actions.shape == (N,) and actions.dtype == np.int64
    assert h.shape == (1, N, H) and h.dtype == np.float32 and a_prev.shape == (N,)
    batch_obs = np.zeros((3, N, O), np.float32)
    masks = np.zeros((3, N, A), bool)
    masks[..., 2] = True
    for deterministic in (True, False):
        model.exploration_rate = 1.0
        acts, state = model.predict(batch_obs, deterministic=deterministic, action_masks=masks)
        assert acts.shape == (3, N) and np.all(acts == 2)  # unavailable actions are never returned
    acts, state = model.predict({"observation": batch_obs, "action_mask": masks}, state=state, episode_start=np.array([1, 0, 0], bool))
    assert np.all(acts == 2)
    with pytest.raises(ValueError, match="observation must have shape"):
        model.predict(np.zeros((N + 1, O)))
    with pytest.raises(ValueError, match="at least one available action"):
        model.predict(obs, action_masks=np.zeros((N, A)))


def test_episode_start_resets_recurrent_state():
    model = small()
    obs = np.random.default_rng(1).random((1, model.n_agents, model.obs_dim)).astype(np.float32)
    _, state = model.predict(obs, deterministic=True)
    _, fresh = model.predict(obs, state=state, episode_start=np.array([True]), deterministic=True)
    _, first = model.predict(obs, deterministic=True)
    np.testing.assert_allclose(fresh[0], first[0])


def test_third_party_pettingzoo_env_mpe2_simple_spread(tmp_path):
    mpe2 = pytest.importorskip("mpe2")
    import importlib

    # mpe2 1.2 ships simple_spread_v4, earlier releases simple_spread_v3 (same keywords)
    names = [n for n in ("simple_spread_v4", "simple_spread_v3") if importlib.util.find_spec(f"mpe2.{n}") is not None]
    assert names, "mpe2 has no simple_spread module"
    simple_spread = importlib.import_module(f"mpe2.{names[0]}")

    factory = lambda: simple_spread.parallel_env(N=3, max_cycles=25, continuous_actions=False)  # noqa: E731
    model = VDN(env=factory, n_envs=2, batch_size=2, buffer_size=8, seed=0)
    assert isinstance(model.env, PettingZooBatchedEnv) and model.env.num_envs == 2
    assert model.n_agents == 3 and model.n_actions == 5 and model.episode_limit == 25
    model.learn(200)
    assert model._n_updates >= 1 and model.replay_buffer.truncated[: len(model.replay_buffer)].all()
    model.save(tmp_path / "vdn_spread.zip")
    loaded = VDN.load(tmp_path / "vdn_spread.zip", env=[factory])
    assert loaded.n_agents == 3 and mpe2 is not None
