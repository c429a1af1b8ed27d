"""IQL / VDN / QMIX: cadence, learning on the matrix games, determinism, presets and bad input."""

from __future__ import annotations

import copy

import numpy as np
import pytest
import torch
from stable_baselines3.common.logger import configure

import depp_envs
from baselines.algos import IQL, QMIX, VDN, make_algo
from baselines.common.buffers import EpisodeData
from baselines.configs import load_preset, preset_names
from baselines.experiments.matrix_games import q_tot_table, train_one

SHAPED = "matrix_games/NonMonotonicShaped-v0"
NONMONO = "matrix_games/NonMonotonic-v0"


def test_cadence_one_step_per_8_episodes_and_target_every_200_episodes():
    model = QMIX(env=depp_envs.make_batched(NONMONO, 8), n_envs=8, batch_size=8, buffer_size=64, seed=0)
    copies = []
    original = model.policy.update_target

    def counting_update():
        copies.append(model._episode_num)
        original()

    model.policy.update_target = counting_update
    model.learn(8 * 100)  # 100 iterations of 8 one-step episodes
    assert model._episode_num == 800
    assert model._n_updates == 100  # one gradient step per 8 episodes (buffer full from the first iteration)
    assert copies == [200, 400, 600, 800]  # every 25 training calls


def test_updates_per_iteration_and_warmup():
    model = VDN(env=NONMONO, n_envs=4, batch_size=16, buffer_size=64, updates_per_iteration=3, seed=0)
    model.learn(4 * 10)
    assert model._n_updates == 3 * (10 - 3)  # training starts once 16 episodes are stored (iteration 4)


@pytest.mark.parametrize("cls", [IQL, VDN, QMIX])
def test_each_algorithm_trains_on_discrete_pp_and_battle(cls):
    for env_id in ("depp/DiscretePP-v0", "depp/Battle-3m-v0"):
        model = cls(env=env_id, n_envs=2, batch_size=2, buffer_size=8, seed=0)
        model.learn(200)
        assert model._n_updates >= 1 and np.isfinite(model.logger.name_to_value["train/loss"])


def test_same_seed_same_result():
    def run():
        m = QMIX.from_preset("qmix_matrix", env=SHAPED, seed=3, batch_size=32)
        m.learn(32 * 40)
        return q_tot_table(m)

    np.testing.assert_array_equal(run(), run())


def test_padding_never_enters_the_loss():
    model = QMIX(env=depp_envs.make_batched("depp/DiscretePP-v0", 1), n_envs=1, batch_size=2, buffer_size=2, seed=0)
    N, O, S, A = model.n_agents, model.obs_dim, model.state_dim, model.n_actions
    rng = np.random.default_rng(0)
    lengths = np.array([3, 7])
    T = 7
    data = EpisodeData(
        rng.random((2, T + 1, N, O)).astype(np.float32),
        rng.random((2, T + 1, S)).astype(np.float32),
        np.ones((2, T + 1, N, A), bool),
        rng.integers(0, A, (2, T + 1, N)),
        rng.random((2, T)),
        lengths,
        np.array([False, True]),
        np.array([True, False]),
    )
    model.replay_buffer.add(data)
    batch = model.replay_buffer.gather(np.array([0, 1]))
    noisy = copy.deepcopy(batch)
    noisy.obs[0, 4:] = 50.0  # garbage on the short truncated episode's padding
    noisy.state[0, 4:] = -50.0
    noisy.reward[0, 3:] = 99.0
    noisy.actions[0, 4:] = A - 1
    losses = []
    for b in (batch, noisy):
        m = copy.deepcopy(model)
        m.set_logger(configure(None, []))
        m.replay_buffer.sample = lambda k, b=b: b
        m.train()
        losses.append(m.logger.name_to_value["train/loss"])
    assert losses[0] == pytest.approx(losses[1], rel=1e-6)


def test_qmix_learns_shaped_optimum_in_at_least_4_of_5_seeds():
    results = [train_one("qmix", "shaped", seed, steps=12_000) for seed in range(5)]
    assert sum(r.greedy == (0, 0) for r in results) >= 4, [r.greedy for r in results]
    best = [r for r in results if r.greedy == (0, 0)]
    assert all(abs(r.table[0, 0] - 12.0) < 1.0 for r in best)


def test_qmix_fails_the_unshaped_game_in_most_seeds():
    # Hu et al. Table 1: QMIX's monotonic Q_tot cannot represent the optimum; greedy is not (0, 0)
    results = [train_one("qmix", "nonmonotonic", seed, steps=12_000) for seed in range(5)]
    assert sum(r.greedy == (0, 0) for r in results) <= 2, [r.greedy for r in results]


def test_presets_load_by_name_and_match_the_spec():
    names = preset_names()
    for required in ("qmix", "qmix_large", "qmix_high_sample_efficiency", "qmix_predator_prey", "vdn", "iql", "qmix_matrix"):
        assert required in names
    q = load_preset("qmix")["params"]
    assert (q["lr"], q["batch_size"], q["buffer_size"], q["td_lambda"], q["epsilon_anneal_time"], q["batch_size_run"]) == (
        0.001,
        128,
        5000,
        0.6,
        100000,
        8,
    )
    large = load_preset("qmix_large")["params"]
    assert (large["rnn_hidden_dim"], large["mixing_embed_dim"], large["hypernet_embed"], large["lr"]) == (256, 64, 256, 0.001)
    pp = load_preset("qmix_predator_prey")["params"]
    assert (pp["buffer_size"], pp["td_lambda"], pp["obs_agent_id"], pp["t_max"]) == (1000, 0.5, False, 1050000)
    iql = load_preset("iql")["params"]
    assert (iql["lr"], iql["batch_size"], iql["td_lambda"]) == (0.0005, 32, 0.0)
    for name in names:
        model = make_algo(name, env=None, _init_setup_model=False)
        assert model.algo_name == load_preset(name)["algo"]
    m = QMIX.from_preset("qmix_large", env=SHAPED, batch_size=4)
    assert m.hidden_size == 256 and m.batch_size == 4 and m.policy.mixer.embed_dim == 64
    assert m.learning_rate == 0.001 and m.n_envs == 8 and m.exploration_steps == 100_000


def test_defaults_are_the_papers():
    m = QMIX(env=SHAPED)
    assert (m.optimizer_name, m.learning_rate, m.td_lambda, m.buffer_size, m.batch_size, m.n_envs, m.hidden_size) == (
        "adam",
        1e-3,
        0.6,
        5000,
        128,
        8,
        64,
    )
    assert (m.exploration_steps, m.epsilon_start, m.epsilon_finish, m.target_update_interval, m.grad_norm_clip, m.gamma) == (
        100_000,
        1.0,
        0.05,
        200,
        10.0,
        0.99,
    )
    i = IQL(env=SHAPED)
    assert (i.learning_rate, i.batch_size, i.td_lambda) == (5e-4, 32, 0.0) and i.policy.mixer is None
    r = QMIX(env=SHAPED, optimizer="rmsprop", lr=5e-4, batch_size_run=4, rnn_hidden_dim=32, epsilon_anneal_time=50)
    assert isinstance(r.policy.optimizer, torch.optim.RMSprop) and r.learning_rate == 5e-4 and r.n_envs == 4 and r.hidden_size == 32
    assert not QMIX(env=SHAPED, monotonic=False).policy.mixer.monotonic


def test_bad_input_errors():
    with pytest.raises(ValueError, match="needs discrete actions"):
        QMIX(env="depp/ContinuousPP-3a-v0")
    with pytest.raises(ValueError, match="unknown preset 'qmix_nope'"):
        QMIX.from_preset("qmix_nope")
    with pytest.raises(TypeError, match="unknown keyword 'learning_rat'"):
        QMIX(env=SHAPED, learning_rat=1e-3)
    with pytest.raises(ValueError, match="is for 'vdn'"):
        QMIX.from_preset("vdn")
    with pytest.raises(ValueError, match="q_lambda"):
        QMIX(env=SHAPED, q_lambda=True)
    with pytest.raises(ValueError, match="optimizer"):
        QMIX(env=SHAPED, optimizer="sgd")
    with pytest.raises(ValueError, match="batch_size"):
        QMIX(env=SHAPED, batch_size=10, buffer_size=5)
    with pytest.raises(ValueError, match="unknown algorithm"):
        make_algo("qmixx")
    with pytest.raises(ValueError, match="learn\\(\\) needs an env"):
        QMIX(env=None, _init_setup_model=False).learn(10)


def test_non_finite_loss_stops_with_the_step_and_leaves_parameters(tmp_path):
    model = QMIX(env=SHAPED, n_envs=4, batch_size=4, buffer_size=8, seed=0)
    model.learn(8)
    model.save(tmp_path / "good.zip")
    before = {k: v.clone() for k, v in model.policy.state_dict().items()}
    original = model.replay_buffer.sample

    def poisoned(k):
        batch = original(k)
        batch.reward[:] = float("nan")
        return batch

    model.replay_buffer.sample = poisoned
    with pytest.raises(FloatingPointError, match=r"non-finite loss .* at gradient step \d+"):
        model.learn(8, reset_num_timesteps=False)
    after = model.policy.state_dict()
    assert all(torch.equal(before[k], after[k]) for k in before)
    QMIX.load(tmp_path / "good.zip")  # the checkpoint on disk is intact


@pytest.mark.parametrize(
    "device", ["cpu", pytest.param("cuda", marks=pytest.mark.skipif(not torch.cuda.is_available(), reason="no CUDA device"))]
)
@pytest.mark.parametrize("cls", [IQL, VDN, QMIX])
def test_one_training_step_on_each_device(cls, device):
    model = cls(env=SHAPED, n_envs=4, batch_size=4, buffer_size=8, seed=0, device=device)
    model.learn(4)
    assert model._n_updates == 1
    assert all(p.device.type == device for p in model.policy.parameters())
    actions, _ = model.predict(np.array([[1.0, 0.0], [1.0, 0.0]], np.float32), deterministic=True)
    assert actions.shape == (2,)


def test_from_preset_overrides_win_whatever_the_spelling():
    """A preset key given again under its canonical name or its pymarl2 alias is replaced, not doubled."""
    from baselines.algos import QMIX

    preset = QMIX.from_preset("qmix", env="matrix_games/NonMonotonic-v0")
    assert preset.n_envs == 8 and preset.exploration_steps == 100_000  # the qmix preset (docs/reference/algorithms.md §presets)
    model = QMIX.from_preset("qmix", env="matrix_games/NonMonotonic-v0", n_envs=2, exploration_steps=100, learning_rate=5e-4)
    assert (model.n_envs, model.exploration_steps, model.learning_rate) == (2, 100, 5e-4)
    model = QMIX.from_preset("qmix", env="matrix_games/NonMonotonic-v0", batch_size_run=3, epsilon_anneal_time=7, lr=2e-4)
    assert (model.n_envs, model.exploration_steps, model.learning_rate) == (3, 7, 2e-4)
