"""Policy-based core: GAE, tree-backup, adaptive entropy, Gumbel sampling, the on-policy
buffer, and RIIT (two-stage procedure, monotonic critic, SB3 surface), all against hand values."""

from __future__ import annotations

import math

import numpy as np
import pytest
import torch
from stable_baselines3.common.callbacks import BaseCallback, CheckpointCallback

import depp_envs
from baselines.algos import RIIT, make_algo
from baselines.common.buffers import EpisodeData, OnPolicyEpisodeBuffer
from baselines.common.exploration import (
    adaptive_entropy_loss,
    categorical_entropy,
    epsilon_mixed_probs,
    gumbel_max_sample,
    gumbel_softmax,
    masked_softmax,
)
from baselines.common.returns import gae_advantages, td_lambda_targets, tree_backup_targets
from baselines.configs import load_preset
from baselines.networks.critics import RIITCritic

SHAPED = "matrix_games/NonMonotonicShaped-v0"
DPP = "depp/DiscretePP-v0"


def t(x):
    return torch.tensor(x, dtype=torch.float64)


# ------------------------------------------------------------------------------ GAE
# γ = 0.9, λ = 0.5 (γλ = 0.45). Episode 0: 3 steps, truncated, r = [1, 2, 3], V = [0.5, 1.0, 1.5, 2.0]
#   δ_0 = 1 + .9*1.0 - .5 = 1.4, δ_1 = 2 + .9*1.5 - 1.0 = 2.35, δ_2 = 3 + .9*2.0 - 1.5 = 3.3
#   A_2 = 3.3, A_1 = 2.35 + .45*3.3 = 3.835, A_0 = 1.4 + .45*3.835 = 3.12575
# Episode 1: 2 steps, terminated, r = [1, 2], V = [0.5, 1.0, 1.5, 9 (padding)]
#   δ_0 = 1.4, δ_1 = 2 - 1.0 = 1.0; A_1 = 1.0, A_0 = 1.4 + .45*1.0 = 1.85, A_2 = 0 (padding)
def _gae_batch():
    rewards = t([[1.0, 2.0, 3.0], [1.0, 2.0, 0.0]])
    terminated = t([[0, 0, 0], [0, 1, 0]])
    mask = t([[1, 1, 1], [1, 1, 0]])
    values = t([[0.5, 1.0, 1.5, 2.0], [0.5, 1.0, 1.5, 9.0]])
    return rewards, terminated, mask, values


def test_gae_hand_computed_on_truncated_and_terminated_episodes():
    rewards, terminated, mask, values = _gae_batch()
    adv = gae_advantages(rewards, terminated, mask, values, gamma=0.9, gae_lambda=0.5)
    np.testing.assert_allclose(adv.numpy(), [[3.12575, 3.835, 3.3], [1.85, 1.0, 0.0]], atol=1e-12)
    # terminated version of episode 0: δ_2 = 3 - 1.5 = 1.5; A_1 = 2.35 + .45*1.5 = 3.025; A_0 = 1.4 + .45*3.025 = 2.76125
    adv_term = gae_advantages(rewards[:1], t([[0, 0, 1]]), mask[:1], values[:1], 0.9, 0.5)
    np.testing.assert_allclose(adv_term.numpy(), [[2.76125, 3.025, 1.5]], atol=1e-12)


@pytest.mark.parametrize("lam", [0.0, 0.5, 1.0])
def test_gae_plus_value_is_the_td_lambda_return(lam):
    rewards, terminated, mask, values = _gae_batch()
    adv = gae_advantages(rewards, terminated, mask, values, 0.9, lam)
    returns = td_lambda_targets(rewards, terminated, mask, values, 0.9, lam)
    np.testing.assert_allclose(((adv + values[:, :-1]) * mask).numpy(), returns.numpy(), atol=1e-12)


# ------------------------------------------------------------------------------ tree-backup
# γ = 0.9, λ_tb = 0.5 (γλ = 0.45), 3-step truncated episode: r = [1, 2, 3], Q̄_tot(s_t, u_t) = [1, 2, 3, 4],
# E_t = [0.5, 1.5, 2.5, 3.5], c_t = [0.2, 0.4, 0.6, 0.8]
#   δ_0 = 1 + .9*1.5 - 1 = 1.35, δ_1 = 2 + .9*2.5 - 2 = 2.25, δ_2 = 3 + .9*3.5 - 3 = 3.15
#   N = 2: y_0 = 1 + 1.35 + .45*c_1*δ_1 = 2.35 + .45*.4*2.25 = 2.755
#          y_1 = 2 + 2.25 + .45*c_2*δ_2 = 4.25 + .45*.6*3.15 = 5.1005
#          y_2 = 3 + 3.15 = 6.15 (no term beyond the episode)
#   N = 3: y_0 += .45² c_1 c_2 δ_2 = .2025*.24*3.15 = 0.15309 -> 2.90809
#   terminated: δ_2 = 3 - 3 = 0 -> y_2 = 3, y_1 = 4.25, y_0 (N = 2) = 2.755
def _tb(terminated_last: bool, n_steps: int, pad: bool = False):
    r = [[1.0, 2.0, 3.0]]
    q = [[1.0, 2.0, 3.0, 4.0]]
    e = [[0.5, 1.5, 2.5, 3.5]]
    c = [[0.2, 0.4, 0.6, 0.8]]
    d = [[0, 0, 1 if terminated_last else 0]]
    m = [[1, 1, 1]]
    if pad:  # a padded fourth transition with junk values must change nothing
        r, q, e, c, d, m = [[*r[0], 7.0]], [[*q[0], 5.0]], [[*e[0], 9.0]], [[*c[0], 1.0]], [[*d[0], 0]], [[1, 1, 1, 0]]
    return tree_backup_targets(t(r), t(d), t(m), t(q), t(e), t(c), gamma=0.9, tb_lambda=0.5, n_steps=n_steps)


def test_tree_backup_hand_computed():
    np.testing.assert_allclose(_tb(False, 2).numpy(), [[2.755, 5.1005, 6.15]], atol=1e-12)
    np.testing.assert_allclose(_tb(False, 3).numpy()[0, 0], 2.90809, atol=1e-12)
    np.testing.assert_allclose(_tb(True, 2).numpy(), [[2.755, 4.25, 3.0]], atol=1e-12)
    np.testing.assert_allclose(_tb(False, 2, pad=True).numpy(), [[2.755, 5.1005, 6.15, 0.0]], atol=1e-12)
    # N = 1 is the one-step expected-SARSA target r_t + γ E_{t+1}
    np.testing.assert_allclose(_tb(False, 1).numpy(), [[1 + 0.9 * 1.5, 2 + 0.9 * 2.5, 3 + 0.9 * 3.5]], atol=1e-12)


# ------------------------------------------------------------------------------ adaptive entropy, sampling
def test_adaptive_entropy_gradient_is_c_grad_log_h():
    c = 0.03
    logits = torch.log(t([1.0, 2.0, 3.0])).requires_grad_(True)  # π = [1/6, 2/6, 3/6]
    entropy = categorical_entropy(torch.softmax(logits, -1))
    loss = adaptive_entropy_loss(entropy, c)
    assert math.isclose(float(loss.detach()), -c, rel_tol=1e-12)  # value -c·H/H
    (grad,) = torch.autograd.grad(loss, logits)
    (grad_log_h,) = torch.autograd.grad(torch.log(categorical_entropy(torch.softmax(logits, -1))), logits)
    np.testing.assert_allclose(grad.numpy(), (-c * grad_log_h).numpy(), atol=1e-14)
    # by hand: ∂H/∂z_k = -π_k (log π_k + H), so ∂L/∂z_k = c π_k (log π_k + H) / H
    p = np.array([1, 2, 3]) / 6
    h = -(p * np.log(p)).sum()
    np.testing.assert_allclose(grad.numpy(), c * p * (np.log(p) + h) / h, atol=1e-14)


def test_masked_softmax_entropy_and_epsilon_mixing_by_hand():
    avail = torch.tensor([[True, True, False]])
    probs = masked_softmax(torch.log(t([[1.0, 3.0, 100.0]])), avail)
    np.testing.assert_allclose(probs.numpy(), [[0.25, 0.75, 0.0]], atol=1e-12)
    np.testing.assert_allclose(categorical_entropy(probs).numpy(), [-(0.25 * math.log(0.25) + 0.75 * math.log(0.75))], atol=1e-12)
    # (1 - ε) π̃ + ε U(avail), ε = 0.2: [.8*.25 + .1, .8*.75 + .1, 0]
    np.testing.assert_allclose(epsilon_mixed_probs(probs, avail, 0.2).numpy(), [[0.3, 0.7, 0.0]], atol=1e-12)
    assert categorical_entropy(torch.zeros(1, 3)).item() == 0.0  # padding: 0, never NaN


def test_gumbel_max_samples_the_masked_softmax_and_never_an_unavailable_action():
    gen = torch.Generator().manual_seed(0)
    logits = torch.log(torch.tensor([0.2, 0.3, 0.5, 0.0001])).expand(40_000, 4)
    avail = torch.tensor([True, True, True, False]).expand(40_000, 4)
    draws = gumbel_max_sample(logits, avail, gen)
    freq = np.bincount(draws.numpy(), minlength=4) / draws.numel()
    assert freq[3] == 0.0
    np.testing.assert_allclose(freq[:3], [0.2, 0.3, 0.5], atol=0.01)
    hard = gumbel_softmax(torch.zeros(5, 4, requires_grad=True), avail[:5], tau=0.5, hard=True, generator=gen)
    assert torch.allclose(hard.detach().sum(-1), torch.ones(5)) and hard.detach()[:, 3].abs().sum() == 0
    assert set(hard.detach().round().unique().tolist()) <= {0.0, 1.0}


def _episodes(k: int, start: int) -> EpisodeData:
    """k one-step episodes whose reward is their insertion number."""
    return EpisodeData(
        obs=np.zeros((k, 2, 1, 1), np.float32),
        state=np.zeros((k, 2, 1), np.float32),
        avail=np.ones((k, 2, 1, 2), bool),
        actions=np.zeros((k, 2, 1), np.int64),
        reward=np.arange(start, start + k, dtype=np.float64)[:, None],
        lengths=np.ones(k, np.int64),
        terminated=np.ones(k, bool),
        truncated=np.zeros(k, bool),
    )


def test_on_policy_buffer_latest_wraps_around():
    from gymnasium import spaces

    box = spaces.Box(-1.0, 1.0, (1,), np.float32)
    buf = OnPolicyEpisodeBuffer(5, 1, 1, box, box, spaces.Discrete(2), seed=0)
    buf.add(_episodes(4, 0))
    buf.add(_episodes(3, 4))  # ring of 5 now holds insertions 2..6, write position 2
    assert buf.latest(4).reward[:, 0].tolist() == [3.0, 4.0, 5.0, 6.0]


# ------------------------------------------------------------------------------ RIIT
def small_riit(env=SHAPED, **kw):
    params = dict(n_envs=8, buffer_size=16, batch_size=8, off_buffer_size=64, off_batch_size=8, seed=0)
    params.update(kw)
    return RIIT(env=env, **params)


def _snapshot(module: torch.nn.Module) -> dict[str, torch.Tensor]:
    return {k: v.detach().clone() for k, v in module.state_dict().items()}


def _changed(before: dict[str, torch.Tensor], module: torch.nn.Module) -> set[str]:
    return {k for k, v in module.state_dict().items() if not torch.equal(v, before[k])}


def test_riit_stages_each_change_only_their_parameters():
    model = small_riit()
    model.learn(8 * 3)  # fills the buffers (and trains a little)
    policy = model.policy
    batch = model.replay_buffer.latest(model.batch_size)
    actor, critic, target = _snapshot(policy.actor), _snapshot(policy.critic), _snapshot(policy.target_critic)
    model.train_critic(batch, td_lambda=model.td_lambda)
    assert _changed(actor, policy.actor) == set()
    assert _changed(critic, policy.critic) == set(critic)  # every critic and mixer tensor moved
    assert _changed(target, policy.target_critic) == set()
    critic = _snapshot(policy.critic)
    model.train_actor(batch)
    assert _changed(critic, policy.critic) == set()  # gradients through Q_tot(s, π) never update the critic
    # one-step episodes: the GRU's recurrent weights get no gradient (zero hidden state), the rest moves
    assert {"fc1.weight", "fc2.weight", "fc2.bias"} <= _changed(actor, policy.actor)
    assert _changed(target, policy.target_critic) == set()
    assert all(p.grad is None for p in policy.critic_parameters())


def test_riit_two_stage_cadence_and_target_copies():
    model = small_riit(target_update_interval=32)
    copies = []
    original = model.policy.update_target

    def counting():
        copies.append(model._episode_num)
        original()

    model.policy.update_target = counting
    model.learn(8 * 10)  # 10 iterations of 8 one-step episodes
    # iteration 1 stores 8 < buffer_size 16; from iteration 2: off critic + on critic + actor = 3 steps
    assert model._n_updates == 9 * 3
    assert copies == [32, 64]
    online = small_riit(riit_online=True, off_buffer_size=0, target_update_interval=1)
    online.learn(8 * 4)  # uniform 8 of the 16-ring from iteration 1: critic + actor, target every call
    assert online.off_buffer is None and online._n_updates == 4 * 2


def test_riit_critic_is_monotonic_and_the_ablation_is_not():
    gen = torch.Generator().manual_seed(0)
    for monotonic in (True, False):
        critic = RIITCritic(3, 4, 5, 6, monotonic=monotonic)
        qs = torch.randn(256, 3, generator=gen, requires_grad=True)
        q_tot = critic.mixer(qs, torch.randn(256, 6, generator=gen))
        (grad,) = torch.autograd.grad(q_tot.sum(), qs)
        assert bool((grad >= 0).all()) == monotonic


def test_riit_critic_parameter_count_matrix_game():
    model = small_riit()
    n, A, S, O, Hc, E = 2, 3, model.state_dim, model.obs_dim, 128, 32
    mlp = (O + n + A) * Hc + Hc + Hc * Hc + Hc + Hc + 1
    mixer = (S * E * n + E * n) + (S * E + E) + (S * E + E) + (S * E + E) + (E + 1)
    assert (model.n_agents, model.n_actions) == (n, A)
    assert sum(p.numel() for p in model.policy.critic.parameters()) == mlp + mixer
    assert model.policy.critic.mixer.monotonic is True  # abs on by default
    assert RIIT(env=SHAPED, monotonic=False, seed=0).policy.critic.mixer.monotonic is False


def test_riit_save_load_predict_and_both_optimizers(tmp_path):
    model = small_riit()
    model.learn(8 * 4)
    model.save(tmp_path / "riit")
    loaded = RIIT.load(tmp_path / "riit.zip")
    obs = np.random.default_rng(0).random((5, model.n_agents, model.obs_dim)).astype(np.float32)
    np.testing.assert_array_equal(model.predict(obs, deterministic=True)[0], loaded.predict(obs, deterministic=True)[0])
    for name in ("optimizer", "critic_optimizer"):
        s0, s1 = getattr(model.policy, name).state_dict(), getattr(loaded.policy, name).state_dict()
        assert s0["state"] and all(torch.equal(s0["state"][k]["exp_avg"], s1["state"][k]["exp_avg"]) for k in s0["state"])
    assert loaded.policy.critic_optimizer.param_groups[0]["eps"] == 1e-7
    resumed = RIIT.load(tmp_path / "riit.zip", env=SHAPED)
    before = resumed._n_updates
    resumed.learn(8 * 2, reset_num_timesteps=False)
    assert resumed._n_updates > before


def test_riit_callbacks_and_stochastic_predict_respects_masks(tmp_path):
    model = small_riit(env=DPP, n_envs=2, buffer_size=2, batch_size=1, off_buffer_size=4, off_batch_size=1)

    class Stop(BaseCallback):
        def _on_step(self) -> bool:
            return self.num_timesteps < 20

    model.learn(1000, callback=[CheckpointCallback(10, str(tmp_path), name_prefix="r"), Stop()])
    assert model.num_timesteps == 20 and sorted(p.name for p in tmp_path.glob("r_*.zip")) == ["r_20_steps.zip"]  # every 10 vector steps
    obs = np.zeros((model.n_agents, model.obs_dim), np.float32)
    masks = np.zeros((model.n_agents, model.n_actions), bool)
    masks[:, 2] = True
    for _ in range(5):
        actions, _ = model.predict(obs, action_masks=masks)
        assert (actions == 2).all()


def test_riit_presets_and_bad_input():
    p = load_preset("riit")["params"]
    assert (p["lr"], p["critic_lr"], p["optimizer_kwargs"]["eps"], p["buffer_size"], p["batch_size"]) == (1e-3, 1e-3, 1e-7, 128, 32)
    assert (p["off_buffer_size"], p["off_batch_size"], p["lambd"], p["entropy_coef"], p["critic_hidden_dim"]) == (5000, 64, 0.6, 0.03, 128)
    assert (p["hypernet_layers"], p["mixing_embed_dim"], p["monotonic"], p["target_update_interval"]) == (1, 32, True, 200)
    online = load_preset("riit_online")["params"]
    assert online["riit_online"] is True and online["target_update_interval"] == 1
    assert load_preset("riit_predator_prey")["params"]["off_buffer_size"] == 1000
    m = make_algo("riit_matrix", env=SHAPED, batch_size=8, buffer_size=16, off_batch_size=8)
    assert (m.n_envs, m.obs_last_action, m.td_lambda, m.policy.critic_lr) == (32, False, 0.6, 1e-3)
    with pytest.raises(TypeError, match="unknown keyword"):
        RIIT(env=SHAPED, not_a_key=1)
    with pytest.raises(ValueError, match="entropy_coef=0.03 with continuous actions"):  # deterministic continuous actor
        RIIT(env=depp_envs.make_batched("depp/ContinuousPP-3a-v0", 1), entropy_coef=0.03)


# ------------------------------------------------------------------------------ VMIX
def test_vmix_one_step_per_iteration_on_the_newest_episodes_with_one_optimizer():
    from baselines.algos import VMIX

    model = VMIX(env=SHAPED, n_envs=8, seed=0)
    assert (model.buffer_size, model.batch_size, model.td_lambda, model.vf_coef, model.ent_coef) == (8, 8, 0.8, 0.1, 0.01)
    assert isinstance(model.policy.optimizer, torch.optim.RMSprop) and model.policy.critic_optimizer is None
    assert model.policy.actor.fc2.out_features == model.n_actions + 1  # logits and the value head V_i
    actor, mixer = _snapshot(model.policy.actor), _snapshot(model.policy.critic)
    model.learn(8 * 5)
    assert model._n_updates == 5
    assert {"fc2.weight", "fc2.bias"} <= _changed(actor, model.policy.actor)
    assert _changed(mixer, model.policy.critic)  # the single optimiser steps the mixer too
    # ε-mixed behaviour: 0.5 -> 0 over 100k steps
    assert math.isclose(model.exploration_schedule(0), 0.5) and math.isclose(model.exploration_schedule(50_000), 0.25)
    assert model.exploration_schedule(200_000) == 0.0
    with pytest.raises(TypeError, match="VMIX: unknown keyword 'critic_lr'"):  # one optimiser: a critic rate would go unread
        VMIX(env=SHAPED, critic_lr=1e-3)


def test_vmix_value_mixer_is_monotonic_and_the_ablation_is_not():
    from baselines.algos import VMIX

    gen = torch.Generator().manual_seed(1)
    for monotonic in (True, False):
        model = VMIX(env=SHAPED, monotonic=monotonic, seed=0)
        values = torch.randn(256, 2, generator=gen, requires_grad=True)
        v_tot = model.policy.mix_values(values, torch.randn(256, model.state_dim, generator=gen))
        (grad,) = torch.autograd.grad(v_tot.sum(), values)
        assert bool((grad >= 0).all()) == monotonic
        assert len(model.policy.critic.hyper_w_1) == 3  # 2 hypernet layers: Linear -> ReLU -> Linear


def test_vmix_save_load_predict_and_presets(tmp_path):
    from baselines.algos import VMIX

    model = VMIX(env=DPP, n_envs=2, buffer_size=2, batch_size=2, seed=0)
    model.learn(400)
    model.save(tmp_path / "vmix.zip")
    loaded = VMIX.load(tmp_path / "vmix.zip")
    obs = np.random.default_rng(1).random((3, model.n_agents, model.obs_dim)).astype(np.float32)
    np.testing.assert_array_equal(model.predict(obs, deterministic=True)[0], loaded.predict(obs, deterministic=True)[0])
    s0, s1 = model.policy.optimizer.state_dict(), loaded.policy.optimizer.state_dict()
    assert s0["state"] and all(torch.equal(s0["state"][k]["square_avg"], s1["state"][k]["square_avg"]) for k in s0["state"])
    p = load_preset("vmix")["params"]
    assert (p["optimizer"], p["lr"], p["buffer_size"], p["batch_size"], p["td_lambda"]) == ("rmsprop", 1e-3, 8, 8, 0.8)
    assert (p["epsilon_start"], p["epsilon_finish"], p["epsilon_anneal_time"], p["hypernet_layers"]) == (0.5, 0.0, 100000, 2)
    assert make_algo("vmix_matrix", env=SHAPED).n_envs == 32
    assert make_algo("vmix_predator_prey", env=None, _init_setup_model=False).obs_agent_id is False


# ------------------------------------------------------------------------------ CLI
@pytest.mark.parametrize(
    ("algo", "key", "value"),
    [("riit", "monotonic", False), ("vmix", "monotonic", False), ("lica", "entropy_coef", 0.03), ("dop", "tb_step", 2)],
)
def test_depp_train_eval_and_reproduce_policy_based(algo, key, value, tmp_path, capsys):
    import json

    from baselines.cli import main

    out = tmp_path / "run"
    code = main(["train", algo, "--env", SHAPED, "--preset", f"{algo}_matrix", "--set", f"{key}={str(value).lower()}", "--steps", "640",
                 "--eval-every", "320", "--out", str(out), "--seed", "1", "--no-progress"])  # fmt: skip
    assert code == 0
    results = json.loads((out / "results.json").read_text())
    assert results["algo"] == algo and results["gradient_steps"] > 0 and results["overrides"] == {key: value}
    capsys.readouterr()
    assert main(["eval", str(out / "model.zip"), "--env", SHAPED, "--episodes", "2"]) == 0
    assert json.loads(capsys.readouterr().out)["n_episodes"] == 2
    argv = ["reproduce", "matrix-games", "--out", str(tmp_path / "mg"), "--seeds", "1", "--steps", "640", "--workers", "1", "--algos", algo]
    assert main(argv) == 0
    text = (tmp_path / "mg" / "matrix_games.md").read_text()
    assert f"{algo.upper()} (ours" in text


# ------------------------------------------------------------------------------ LICA
def test_lica_critic_shapes_target_cadence_save_load(tmp_path):
    from baselines.algos import LICA

    model = LICA(env=SHAPED, n_envs=8, buffer_size=16, batch_size=8, target_update_interval=3, seed=0)
    n, A, S, E, Hl = 2, 3, model.state_dim, 64, 64
    expected = (S * Hl + Hl + Hl * n * A * E + n * A * E) + (S * E + E) + (S * Hl + Hl + Hl * E + E) + (S * Hl + Hl + Hl + 1)
    assert sum(p.numel() for p in model.policy.critic.parameters()) == expected
    assert (model.learning_rate, model.critic_lr, model.entropy_coef, model.td_lambda) == (2.5e-3, 5e-4, 0.06, 0.6)
    copies = []
    original = model.policy.update_target

    def counting():
        copies.append(model._n_updates // 2)  # critic updates so far (each call: critic + actor step)
        original()

    model.policy.update_target = counting
    model.learn(8 * 8)  # the buffer holds batch_size from iteration 1: 8 training calls
    assert model._n_updates == 8 * 2 and copies == [3, 6]
    assert all(p.grad is None for p in model.policy.critic_parameters())  # the actor step never updates the critic
    model.save(tmp_path / "lica.zip")
    loaded = LICA.load(tmp_path / "lica.zip")
    obs = np.random.default_rng(2).random((3, model.n_agents, model.obs_dim)).astype(np.float32)
    np.testing.assert_array_equal(model.predict(obs, deterministic=True)[0], loaded.predict(obs, deterministic=True)[0])
    s0, s1 = model.policy.critic_optimizer.state_dict(), loaded.policy.critic_optimizer.state_dict()
    assert all(torch.equal(s0["state"][k]["exp_avg"], s1["state"][k]["exp_avg"]) for k in s0["state"])
    p = load_preset("lica")["params"]
    assert (p["lr"], p["critic_lr"], p["batch_size"], p["buffer_size"], p["entropy_coef"]) == (0.0025, 0.0005, 32, 128, 0.06)


# ------------------------------------------------------------------------------ DOP
def test_dop_floored_policy_and_credit_weights_by_hand():
    from baselines.algos.dop import floored_policy
    from baselines.networks.mixers import QMixer

    # softmax(log [1, 3, 4]) = [.125, .375, .5]; ε = 0.2, A = 3: .8·π + .2/3 = [.16667, .36667, .46667];
    # the third action unavailable: renormalise [.16667, .36667] / .53333 = [.3125, .6875]
    pi = floored_policy(torch.log(t([[1.0, 3.0, 4.0]])), torch.tensor([[True, True, False]]), 0.2)
    np.testing.assert_allclose(pi.numpy(), [[0.3125, 0.6875, 0.0]], atol=1e-12)
    mixer = QMixer(2, 1, mixing_embed_dim=2, hypernet_layers=1).double()
    with torch.no_grad():
        for layer in (mixer.hyper_w_1, mixer.hyper_w_final):
            layer.weight.zero_()
        mixer.hyper_w_1.bias.copy_(t([1.0, -2.0, 3.0, 4.0]))  # |W1| = [[1, 2], [3, 4]]
        mixer.hyper_w_final.bias.copy_(t([1.0, -1.0]))  # |W_final| = [1, 1]
    # k = [1 + 2, 3 + 4] / 10
    np.testing.assert_allclose(mixer.credit_weights(t([[0.5]])).detach().numpy(), [[0.3, 0.7]], atol=1e-12)


def test_dop_critic_steps_per_time_index_target_cadence_and_save_load(tmp_path):
    from baselines.algos import DOP

    model = DOP(env=SHAPED, n_envs=8, buffer_size=16, batch_size=8, off_buffer_size=64, off_batch_size=8, target_update_interval=3, seed=0)
    assert isinstance(model.policy.optimizer, torch.optim.RMSprop) and model.grad_norm_clip == 20.0
    copies = []
    original = model.policy.update_target

    def counting():
        copies.append(model._n_updates)
        original()

    model.policy.update_target = counting
    model.learn(8 * 6)  # one-step episodes: per call one critic step (one time index) and one actor step
    assert model._n_updates == 6 * 2 and len(copies) == 2  # copies after critic steps 3 and 6
    model.save(tmp_path / "dop.zip")
    loaded = DOP.load(tmp_path / "dop.zip")
    obs = np.random.default_rng(3).random((3, model.n_agents, model.obs_dim)).astype(np.float32)
    np.testing.assert_array_equal(model.predict(obs, deterministic=True)[0], loaded.predict(obs, deterministic=True)[0])
    s0, s1 = model.policy.critic_optimizer.state_dict(), loaded.policy.critic_optimizer.state_dict()
    assert s0["state"] and all(torch.equal(s0["state"][k]["square_avg"], s1["state"][k]["square_avg"]) for k in s0["state"])
    # 5-step episodes: one critic step per valid time index (5), then one actor step
    env = depp_envs.make_batched(DPP, 2, episode_limit=5)
    dpp = DOP(env=env, n_envs=2, buffer_size=2, batch_size=2, off_buffer_size=2, off_batch_size=2, seed=0)
    dpp.learn(10)
    assert dpp._n_updates == 5 + 1
    p = load_preset("dop")["params"]
    assert (p["lr"], p["critic_lr"], p["tb_lambda"], p["tb_step"], p["target_update_interval"], p["entropy_coef"]) == (
        5e-4,
        5e-4,
        0.93,
        5,
        600,
        0.0,
    )
