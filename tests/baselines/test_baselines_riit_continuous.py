"""RIIT with continuous actions on ``depp/ContinuousPP-3a-v0``: the deterministic squashed actor,
explicit bounds, float actions in the buffers, the critic on continuous actions, the SB3 surface, and
the clear errors for combinations that cannot run."""

from __future__ import annotations

import numpy as np
import pytest
import torch

import depp_envs
from baselines.algos import DOP, LICA, RIIT, VMIX, make_algo
from baselines.common.evaluation import evaluate
from baselines.configs import load_preset
from baselines.networks.critics import RIITCritic

CPP = "depp/ContinuousPP-3a-v0"


def cpp(n: int = 4, **kw):
    return depp_envs.make_batched(CPP, n, **kw)


def small(env=None, **kw):
    params = dict(n_envs=4, buffer_size=8, batch_size=4, off_buffer_size=16, off_batch_size=4, seed=0)
    params.update(kw)
    return RIIT(env=cpp() if env is None else env, **params)


def test_spaces_sizes_and_the_critic_on_continuous_actions():
    model = small()
    assert model.discrete_actions is False and model.entropy_coef == 0.0
    assert model.action_space.shape == (3, 2) and model.observation_space.shape == (3, 16)
    policy = model.policy
    # agent input: obs 16 + last action 2 + agent id 3; the actor outputs the 2 pre-tanh values
    assert (policy.action_dim, policy.input_dim, policy.actor.fc2.out_features) == (2, 16 + 2 + 3, 2)
    critic = policy.critic
    assert isinstance(critic, RIITCritic) and critic.action_dim == 2
    n, O, d, S, Hc, E = 3, 16, 2, model.state_dim, 128, 32
    mlp = (O + n + d) * Hc + Hc + Hc * Hc + Hc + Hc + 1
    mixer = (S * E * n + E * n) + (S * E + E) + (S * E + E) + (S * E + E) + (E + 1)
    assert S == 3 * 16 and sum(p.numel() for p in critic.parameters()) == mlp + mixer


def test_collected_actions_are_float_in_bounds_and_the_env_would_refuse_anything_else():
    env = cpp()
    assert env.clip_actions is False  # out-of-range actions raise: the policy's clamp is the only bound handling
    with pytest.raises(ValueError, match="outside"):
        env.reset(seed=0)
        env.step(np.full((4, 3, 2), 1.01, np.float32))
    model = small(env=cpp(), act_noise=3.0)  # huge noise: many actions land on the bounds
    model.learn(4 * 25 * 3)
    buf = model.replay_buffer
    assert buf.actions.dtype == np.float32 and buf.actions.shape == (8, 26, 3, 2)
    stored = buf.actions[: len(buf)]
    assert np.all(stored >= -1.0) and np.all(stored <= 1.0)
    at_bound = np.mean(np.abs(stored) == 1.0)
    assert 0.3 < at_bound < 0.95, at_bound  # clamped exactly to ±1, never beyond
    off = model.off_buffer  # 12 episodes; the on-policy ring of 8 holds the latest 8 of them
    assert len(off) == 12 and np.all(np.abs(off.actions[:12]) <= 1.0)
    assert torch.equal(off.sample_latest(8).actions, model.replay_buffer.latest(8).actions)


def test_noise_free_behaviour_is_the_squashed_actor_and_unroll_reproduces_the_stored_actions():
    model = small(act_noise=0.0, buffer_size=16)
    model.learn(4 * 25 * 2)  # 8 episodes < 16: no training yet, so the actor is the one that acted
    assert model._n_updates == 0
    batch = model.replay_buffer.latest(4)
    with torch.no_grad():
        mu, z = model.policy.unroll_actions(batch.obs, batch.actions)
    # every stored action, u_L included, is μ = tanh(z) (bounds [-1, 1]): step-wise acting and the
    # training unroll see the same inputs (obs, last continuous action, agent id)
    np.testing.assert_allclose(mu.numpy(), batch.actions.numpy(), atol=1e-5)
    np.testing.assert_allclose(mu.numpy(), np.tanh(z.numpy()), atol=1e-6)
    assert batch.actions.shape == (4, 26, 3, 2) and batch.mask.shape == (4, 25)


def test_exploration_noise_has_the_stated_scale():
    model = small(act_noise=0.1)
    policy = model.policy
    obs = np.random.default_rng(0).normal(size=(2000, 3, 16)).astype(np.float32)
    last = policy.initial_last_actions(2000)
    hidden = policy.init_hidden(2000 * 3)
    mu, _ = policy.act(obs, last, np.ones((2000, 3, 0), bool), hidden, 0.0, deterministic=True)
    noisy, _ = policy.act(obs, last, np.ones((2000, 3, 0), bool), hidden, 0.0, deterministic=False)
    inside = np.abs(mu) < 0.6  # far from the bounds, the clamp never acts
    assert abs(np.std((noisy - mu)[inside]) - 0.1) < 0.01
    assert np.all(np.abs(noisy) <= 1.0)


def test_training_steps_are_finite_and_each_stage_changes_only_its_parameters():
    model = small()
    model.learn(4 * 25 * 2)  # 8 episodes: both stages have run
    assert model._n_updates > 0
    values = model.logger.name_to_value
    policy = model.policy
    batch = model.replay_buffer.latest(4)
    actor = {k: v.clone() for k, v in policy.actor.state_dict().items()}
    critic = {k: v.clone() for k, v in policy.critic.state_dict().items()}
    loss = model.train_critic(batch, td_lambda=model.td_lambda)
    assert np.isfinite(loss)
    assert all(torch.equal(v, actor[k]) for k, v in policy.actor.state_dict().items())
    assert all(not torch.equal(v, critic[k]) for k, v in policy.critic.state_dict().items())
    critic = {k: v.clone() for k, v in policy.critic.state_dict().items()}
    actor_loss = model.train_actor(batch)
    assert np.isfinite(actor_loss)
    assert all(torch.equal(v, critic[k]) for k, v in policy.critic.state_dict().items())
    moved = {k for k, v in policy.actor.state_dict().items() if not torch.equal(v, actor[k])}
    assert {"fc1.weight", "fc2.weight", "rnn.weight_hh_l0"} <= moved
    assert all(p.grad is None for p in policy.critic_parameters())
    for key in ("train/critic_loss", "train/actor_loss", "train/pi_q_mean", "train/preact_sq_mean"):
        assert np.isfinite(model.logger.name_to_value.get(key, values.get(key, np.nan))), key


def test_actor_loss_by_hand_on_a_fixed_critic():
    # actor loss = -Σ m Q_tot(s, μ) / Σ m + action_reg · Σ m mean(z²) / Σ m, recomputed from the parts
    model = small(action_reg=0.5)
    model.learn(4 * 25 * 2)
    batch = model.replay_buffer.latest(4)
    policy = model.policy
    with torch.no_grad():
        mu, z = policy.unroll_actions(batch.obs, batch.actions)
        q = policy.critic(batch.obs[:, :-1], batch.state[:, :-1], mu[:, :-1])
        m = batch.mask
        expected = float(-(q * m).sum() / m.sum() + 0.5 * ((z[:, :-1] ** 2).mean((-1, -2)) * m).sum() / m.sum())
    assert abs(model.train_actor(batch) - expected) < 1e-5


def test_same_seed_same_run():
    # as in SB3, the seed is applied at construction (torch's global stream drives the noise)
    a = small(seed=7)
    a.learn(4 * 25 * 3)
    b = small(seed=7)
    b.learn(4 * 25 * 3)
    c = small(seed=8)
    c.learn(4 * 25 * 3)
    assert not np.array_equal(a.replay_buffer.actions, c.replay_buffer.actions)
    np.testing.assert_array_equal(a.replay_buffer.actions, b.replay_buffer.actions)
    assert all(torch.equal(x, y) for x, y in zip(a.policy.state_dict().values(), b.policy.state_dict().values(), strict=True))


def test_predict_save_load_and_evaluate(tmp_path):
    model = small()
    model.learn(4 * 25 * 2)
    obs = np.random.default_rng(1).normal(size=(5, 3, 16)).astype(np.float32)
    actions, (h, a_prev) = model.predict(obs, deterministic=True)
    assert actions.shape == (5, 3, 2) and actions.dtype == np.float32 and np.all(np.abs(actions) <= 1.0)
    assert h.shape == (1, 15, 64) and a_prev.shape == (15, 2)
    np.testing.assert_array_equal(a_prev.reshape(5, 3, 2), actions)
    single, _ = model.predict(obs[0], deterministic=True)
    assert single.shape == (3, 2)
    # the next step reads the previous continuous action; episode_start resets it (and h) to zero
    nxt, _ = model.predict(obs, state=(h, a_prev), deterministic=True)
    fresh, _ = model.predict(obs, state=(h, a_prev), episode_start=np.ones(5, bool), deterministic=True)
    np.testing.assert_array_equal(fresh, actions)
    assert not np.array_equal(nxt, actions)
    with pytest.raises(ValueError, match="action_masks must be None"):
        model.predict(obs, action_masks=np.ones((5, 3, 5), bool))
    with pytest.raises(ValueError, match="a_prev"):
        model.predict(obs, state=(h, np.zeros(15, np.int64)))
    model.save(tmp_path / "riit_cpp")
    loaded = RIIT.load(tmp_path / "riit_cpp.zip")
    np.testing.assert_array_equal(loaded.predict(obs, deterministic=True)[0], actions)
    assert loaded.entropy_coef == 0.0 and loaded.discrete_actions is False
    resumed = RIIT.load(tmp_path / "riit_cpp.zip", env=cpp())
    before = resumed._n_updates
    resumed.learn(4 * 25 * 2, reset_num_timesteps=False)
    assert resumed._n_updates > before
    result = evaluate(model, cpp(2), n_eval_episodes=4, seed=0)
    assert result["n_episodes"] == 4 and result["mean_length"] == 25.0 and np.isfinite(result["mean_return"])
    with pytest.raises(ValueError, match="action shape|discrete actions"):
        RIIT.load(tmp_path / "riit_cpp.zip", env=cpp(action_mode="discrete"))


def test_preset_and_bad_combinations():
    p = load_preset("riit_cpp")["params"]
    assert (p["batch_size_run"], p["t_max"], p["act_noise"], p["action_reg"], p["off_buffer_size"], p["lambd"]) == (
        4,
        2_000_000,
        0.1,
        0.001,
        5000,
        0.6,
    )
    assert p["entropy_coef"] is None  # resolved by the action space: none for the deterministic actor
    model = make_algo("riit_cpp", env=CPP, buffer_size=8, batch_size=4, off_batch_size=4)
    assert model.n_envs == 4 and model.entropy_coef == 0.0 and model.policy.act_noise == 0.1
    discrete_mode = make_algo("riit_cpp", env=cpp(action_mode="discrete"), buffer_size=8, batch_size=4, off_batch_size=4)
    assert discrete_mode.entropy_coef == 0.03 and discrete_mode.discrete_actions is True
    with pytest.raises(ValueError, match="entropy_coef=0.03 with continuous actions"):
        RIIT(env=cpp(), entropy_coef=0.03)
    with pytest.raises(ValueError, match="riit_cpp"):
        RIIT.from_preset("riit", env=CPP)  # the discrete preset's adaptive entropy has no meaning here
    for cls in (VMIX, LICA, DOP):
        with pytest.raises(ValueError, match="needs discrete actions"):
            cls(env=cpp())
    with pytest.raises(ValueError, match="act_noise"):
        small(act_noise=-0.1)
    with pytest.raises(ValueError, match="action_reg"):
        small(action_reg=-1.0)
    # the discrete default is unchanged: adaptive entropy 0.03, and CPP's discrete mode still works
    assert RIIT(env="matrix_games/NonMonotonicShaped-v0", seed=0).entropy_coef == 0.03
    discrete = small(env=cpp(action_mode="discrete"))
    assert discrete.discrete_actions is True and discrete.entropy_coef == 0.03 and discrete.policy.action_dim == 5
