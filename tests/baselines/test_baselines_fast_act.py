"""The compiled acting step (baselines.networks.fast_act) against the policy's torch path."""

from __future__ import annotations

import numpy as np
import pytest
import torch

import depp_envs
from baselines.algos import QMIX
from baselines.networks import fast_act
from baselines.networks.agents import RNNAgent

E = 8


def _policy(**kwargs):
    env = depp_envs.make_batched("depp/Battle-3m-v0", E)
    return QMIX("RnnPolicy", env=env, n_envs=E, batch_size=4, buffer_size=8, seed=0, **kwargs).policy


def _inputs(policy, seed: int):
    rng = np.random.default_rng(seed)
    N, O, A = policy.n_agents, policy.obs_dim, policy.n_actions
    obs = (rng.random((E, N, O)) < 0.6) * rng.uniform(-1, 1, (E, N, O))  # sparse, as env features are
    last = rng.integers(-1, A, (E, N))  # -1: no previous action (episode start)
    avail = rng.random((E, N, A)) < 0.5
    avail[..., 0] = True
    hidden = torch.randn(E * N, policy.hidden_size)
    return obs.astype(np.float32), last, avail, hidden


def _both_paths(policy, obs, last, avail, hidden, epsilon, deterministic=False, seed=0):
    out = {}
    for compiled in (True, False):
        policy.compiled_acting = compiled
        torch.manual_seed(seed)  # the same random draws for both
        out[compiled] = policy.act(obs, last, avail, hidden, epsilon, deterministic)
    policy.compiled_acting = True
    return out[True], out[False]


@pytest.mark.parametrize(
    "kwargs", [{}, {"obs_last_action": False}, {"obs_agent_id": False}, {"obs_last_action": False, "obs_agent_id": False}]
)
@pytest.mark.parametrize("epsilon", [0.0, 0.5])
def test_compiled_act_equals_the_torch_path(kwargs, epsilon):
    policy = _policy(**kwargs)
    assert policy._fast_act
    with torch.no_grad():  # non-trivial weights everywhere (the default init leaves biases small)
        for p in policy.agent.parameters():
            p.normal_(0.0, 0.5)
    for seed in range(3):
        obs, last, avail, hidden = _inputs(policy, seed)
        (a_fast, h_fast), (a_torch, h_torch) = _both_paths(policy, obs, last, avail, hidden, epsilon, seed=seed)
        torch.testing.assert_close(h_fast, h_torch, rtol=1e-5, atol=1e-5)
        np.testing.assert_array_equal(a_fast, a_torch)
        assert a_fast.shape == (E, policy.n_agents) and a_fast.dtype == np.int64
        assert avail[np.arange(E)[:, None], np.arange(policy.n_agents)[None, :], a_fast].all()


def test_deterministic_ignores_epsilon_and_draws_nothing():
    policy = _policy()
    obs, last, avail, hidden = _inputs(policy, 5)
    torch.manual_seed(0)
    greedy, _ = policy.act(obs, last, avail, hidden, 0.0, False)
    state = torch.get_rng_state()
    again, _ = policy.act(obs, last, avail, hidden, 1.0, True)
    np.testing.assert_array_equal(again, greedy)
    assert torch.equal(torch.get_rng_state(), state)  # no draws on the greedy path


def test_full_exploration_picks_every_available_action_and_nothing_else():
    policy = _policy()
    obs, last, avail, hidden = _inputs(policy, 7)
    seen = np.zeros_like(avail)
    for _ in range(300):
        actions, _ = policy.act(obs, last, avail, hidden, 1.0, False)
        picked = np.zeros_like(avail)
        np.put_along_axis(picked, actions[..., None], True, axis=-1)
        assert not (picked & ~avail).any()
        seen |= picked
    np.testing.assert_array_equal(seen, avail)  # 300 uniform draws over at most 9 actions reach every one


def test_parameter_updates_are_seen():
    policy = _policy()
    obs, last, avail, hidden = _inputs(policy, 3)
    policy.act(obs, last, avail, hidden, 0.0, True)  # views taken
    with torch.no_grad():  # in place, as an optimiser step
        for p in policy.agent.parameters():
            p.add_(torch.randn_like(p))
    (a_fast, h_fast), (a_torch, h_torch) = _both_paths(policy, obs, last, avail, hidden, 0.0)
    torch.testing.assert_close(h_fast, h_torch, rtol=1e-5, atol=1e-5)
    np.testing.assert_array_equal(a_fast, a_torch)
    policy.agent.fc2.weight = torch.nn.Parameter(torch.randn_like(policy.agent.fc2.weight))  # a new storage
    policy.agent.load_state_dict(policy.target_agent.state_dict())  # and a copy into the others
    (a_fast, h_fast), (a_torch, h_torch) = _both_paths(policy, obs, last, avail, hidden, 0.0)
    torch.testing.assert_close(h_fast, h_torch, rtol=1e-5, atol=1e-5)
    np.testing.assert_array_equal(a_fast, a_torch)


def test_agents_it_does_not_cover_use_the_torch_path():
    assert not fast_act.supports(RNNAgent(10, 8, 3, use_layer_norm=True))
    assert not fast_act.supports(RNNAgent(10, 8, 3).double())
    assert fast_act.supports(RNNAgent(10, 8, 3))
    policy = _policy(use_layer_norm=True)
    assert not policy._fast_act
    obs, last, avail, hidden = _inputs(policy, 1)
    actions, h = policy.act(obs, last, avail, hidden, 0.1, False)
    assert actions.shape == (E, policy.n_agents) and h.shape == hidden.shape


def test_mismatched_hidden_state_is_a_clear_error():
    policy = _policy()
    obs, last, avail, hidden = _inputs(policy, 2)
    with pytest.raises(ValueError, match="hidden must be"):
        policy.act(obs, last, avail, hidden[:-1], 0.0, True)
    with pytest.raises(ValueError, match="avail must hold"):
        policy.act(obs, last, avail[:, :, :-1], hidden, 0.0, True)


def test_out_of_range_last_actions_are_a_clear_error():
    policy = _policy()
    obs, last, avail, hidden = _inputs(policy, 2)
    last[0, 0] = policy.n_actions  # would index past the action block of fc1's weight
    with pytest.raises(ValueError, match="last_actions must be in"):
        policy.act(obs, last, avail, hidden, 0.0, True)


def test_a_row_without_available_actions_gets_action_0_on_both_paths():
    policy = _policy()
    obs, last, avail, hidden = _inputs(policy, 4)
    avail[2, 1] = False
    (a_fast, _), (a_torch, _) = _both_paths(policy, obs, last, avail, hidden, 0.3)
    np.testing.assert_array_equal(a_fast, a_torch)
    assert a_fast[2, 1] == 0
