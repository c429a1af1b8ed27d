"""Qatten, QPLEX, OW-QMIX and CW-QMIX on the shared core: training, SB3 surface, presets, CLI, bad input."""

from __future__ import annotations

import json
import pathlib

import numpy as np
import pytest
import torch
from stable_baselines3.common.callbacks import BaseCallback, CheckpointCallback

import baselines
from baselines.algos import CWQMIX, OWQMIX, QPLEX, WQMIX, Qatten, make_algo
from baselines.cli import main
from baselines.configs import load_preset
from baselines.experiments.matrix_games import central_q_table, q_tot_table, train_one
from baselines.policies import WeightedQMIXPolicy

SHAPED = "matrix_games/NonMonotonicShaped-v0"
DPP = "depp/DiscretePP-v0"
VARIANTS = [Qatten, QPLEX, OWQMIX, CWQMIX]


def small(cls, env=DPP, **kw):
    return cls(env=env, n_envs=2, batch_size=2, buffer_size=8, seed=0, **kw)


def greedy_rollout(model, env_id=DPP, steps=20, seed=5):
    import depp_envs

    env = depp_envs.make_batched(env_id, 2, seed=seed)
    step = env.reset(seed=seed)
    state, start, out = None, np.ones(2, bool), []
    for _ in range(steps):
        actions, state = model.predict(step.obs, state=state, episode_start=start, deterministic=True, action_masks=step.avail_actions)
        out.append(actions.copy())
        step = env.step(actions)
        start = step.terminated | step.truncated
    return np.stack(out)


@pytest.mark.parametrize("cls", VARIANTS)
def test_each_variant_trains_on_discrete_pp_and_battle(cls):
    for env_id in (DPP, "depp/Battle-3m-v0"):
        model = small(cls, env=env_id)
        model.learn(300)
        assert model._n_updates >= 1 and np.isfinite(model.logger.name_to_value["train/loss"])
        assert np.isfinite(model.logger.name_to_value["train/td_error_abs"])


@pytest.mark.parametrize("cls", VARIANTS)
def test_save_load_identical_greedy_actions_and_state(cls, tmp_path):
    model = small(cls)
    model.learn(300)
    model.save(tmp_path / "m")
    loaded = cls.load(tmp_path / "m.zip")
    assert type(loaded.policy) is type(model.policy)
    np.testing.assert_array_equal(greedy_rollout(model), greedy_rollout(loaded))
    assert loaded.num_timesteps == model.num_timesteps and loaded._n_updates == model._n_updates
    for key, value in model.policy.state_dict().items():  # online, target (and central) networks
        assert torch.equal(value, loaded.policy.state_dict()[key]), key
    s0, s1 = model.policy.optimizer.state_dict(), loaded.policy.optimizer.state_dict()
    assert s0["state"].keys() == s1["state"].keys()
    assert all(torch.equal(s0["state"][k]["exp_avg"], s1["state"][k]["exp_avg"]) for k in s0["state"])
    resumed = cls.load(tmp_path / "m.zip", env=DPP)
    resumed.learn(100, reset_num_timesteps=False)
    assert resumed._n_updates > model._n_updates


@pytest.mark.parametrize("cls", VARIANTS)
def test_same_seed_same_result(cls):
    def run():
        m = cls.from_preset(f"{cls.algo_name}_matrix", env=SHAPED, seed=3, batch_size=32)
        m.learn(32 * 20)
        return q_tot_table(m)

    np.testing.assert_array_equal(run(), run())


@pytest.mark.parametrize(
    "device", ["cpu", pytest.param("cuda", marks=pytest.mark.skipif(not torch.cuda.is_available(), reason="no CUDA device"))]
)
@pytest.mark.parametrize("cls", VARIANTS)
def test_every_tensor_follows_device(cls, device):
    model = cls(env=SHAPED, n_envs=4, batch_size=4, buffer_size=8, seed=0, device=device)
    model.learn(8)
    assert model._n_updates >= 1
    assert all(t.device.type == device for t in [*model.policy.parameters(), *model.policy.buffers()])
    assert q_tot_table(model).shape == (3, 3)
    actions, _ = model.predict(np.array([[1.0, 0.0], [1.0, 0.0]], np.float32), deterministic=True)
    assert actions.shape == (2,)


@pytest.mark.parametrize("cls", VARIANTS)
def test_sb3_callbacks(cls, tmp_path):
    model = small(cls)
    model.learn(200, callback=CheckpointCallback(save_freq=50, save_path=str(tmp_path), name_prefix="m"))
    files = sorted(p.name for p in tmp_path.iterdir())
    assert files and all(f.startswith("m_") and f.endswith("_steps.zip") for f in files)

    class StopAt(BaseCallback):
        def _on_step(self) -> bool:
            return self.n_calls < 5

    stopped = small(cls)
    stopped.learn(10_000, callback=StopAt())
    assert stopped.num_timesteps == 5 * 2


def test_wqmix_has_four_networks_and_one_optimiser():
    model = OWQMIX(env=SHAPED, n_envs=4, batch_size=4, buffer_size=8, seed=0)
    policy = model.policy
    assert isinstance(policy, WeightedQMIXPolicy)
    assert policy.mixer.__class__.__name__ == "QMixer" and policy.central_mixer.__class__.__name__ == "CentralQMixer"
    optimised = {id(p) for g in policy.optimizer.param_groups for p in g["params"]}
    for net in (policy.agent, policy.mixer, policy.central_agent, policy.central_mixer):
        assert all(id(p) in optimised for p in net.parameters())
    for net in (policy.target_agent, policy.target_mixer, policy.target_central_agent, policy.target_central_mixer):
        assert all(id(p) not in optimised and not p.requires_grad for p in net.parameters())
    model.learn(8, log_interval=0)  # no dump: the logger keeps the last values
    with torch.no_grad():
        next(policy.central_mixer.parameters()).add_(1.0)
    policy.update_target()
    for online, target in ((policy.central_agent, policy.target_central_agent), (policy.central_mixer, policy.target_central_mixer)):
        assert all(torch.equal(a, b) for a, b in zip(online.parameters(), target.parameters()))
    assert central_q_table(model).shape == (3, 3) and central_q_table(Qatten(env=SHAPED)) is None
    assert {"train/qmix_loss", "train/central_loss", "train/weight_mean"} <= set(model.logger.name_to_value)
    hidden = OWQMIX(env=SHAPED, central_rnn_hidden_dim=16).policy.central_agent.hidden_size
    assert hidden == 16  # honoured (the reference reads rnn_hidden_dim)


def test_policy_only_save_load(tmp_path):
    for cls in VARIANTS:
        model = small(cls)
        model.policy.save(str(tmp_path / "policy.pt"))
        policy = type(model.policy).load(str(tmp_path / "policy.pt"))
        obs = np.random.default_rng(0).random((3, model.n_agents, model.obs_dim)).astype(np.float32)
        np.testing.assert_array_equal(model.policy.predict(obs, deterministic=True)[0], policy.predict(obs, deterministic=True)[0])
        assert policy.mixer_kwargs == model.policy.mixer_kwargs


def test_weighting_keyword_and_reference_switch():
    assert OWQMIX(env=SHAPED).weighting == "optimistic" and CWQMIX(env=SHAPED).weighting == "central"
    assert WQMIX(env=SHAPED, weighting="central").algo_name == "cw_qmix"
    assert WQMIX(env=SHAPED, hysteretic_qmix=True).weighting == "optimistic"
    with pytest.raises(ValueError, match="contradicts the class"):
        OWQMIX(env=SHAPED, weighting="central")
    with pytest.raises(ValueError, match="contradicts hysteretic_qmix"):
        WQMIX(env=SHAPED, weighting="central", hysteretic_qmix=True)
    with pytest.raises(ValueError, match="weighting must be one of"):
        WQMIX(env=SHAPED, weighting="pessimistic")
    with pytest.raises(ValueError, match="w \\(α\\)"):
        OWQMIX(env=SHAPED, w=2.0)


def test_qatten_key_inputs_come_from_the_env_tensors():
    obs_model = Qatten(env=SHAPED)
    assert obs_model.policy.mixer.key_input_dim == obs_model.obs_dim
    sliced = Qatten(env=SHAPED, qatten_key_input="state_slice", agent_own_state_size=1, n_envs=4, batch_size=4, buffer_size=8)
    assert sliced.policy.mixer.key_input_dim == 1
    states = torch.arange(6.0).view(3, 2)
    assert sliced.key_features(torch.zeros(3, 2, 2), states).tolist() == [[[0.0], [1.0]], [[2.0], [3.0]], [[4.0], [5.0]]]
    sliced.learn(8)
    assert sliced._n_updates >= 1
    with pytest.raises(ValueError, match="agent_own_state_size must be an int >= 1 or None, got True"):
        Qatten(env=SHAPED, qatten_key_input="state_slice", agent_own_state_size=True)  # the reference's SMAC lookup
    with pytest.raises(ValueError, match="exceeds the state size"):
        Qatten(env=SHAPED, qatten_key_input="state_slice", agent_own_state_size=2)
    with pytest.raises(ValueError, match="qatten_key_input"):
        Qatten(env=SHAPED, qatten_key_input="smac")
    # the algorithms never import an environment package (docs/reference/algorithms.md §11.2)
    for name in ("qatten", "qplex", "wqmix"):
        text = (pathlib.Path(baselines.__file__).parent / "algos" / f"{name}.py").read_text()
        assert "import smac" not in text and "depp_envs" not in text and "matrix_games" not in text


def test_presets_match_the_spec_and_load():
    common = ("lr", "batch_size", "buffer_size", "td_lambda", "epsilon_anneal_time", "batch_size_run", "rnn_hidden_dim")
    for name in ("qatten", "qplex", "ow_qmix", "cw_qmix"):
        p = load_preset(name)["params"]
        assert tuple(p[k] for k in common) == (0.001, 128, 5000, 0.6, 100000, 8, 64), name
        assert p["optimizer"] == "adam" and p["target_update_interval"] == 200
        m = load_preset(f"{name}_matrix")["params"]
        assert (m["batch_size_run"], m["t_max"], m["obs_last_action"]) == (32, 50000, False)
        pp = load_preset(f"{name}_predator_prey")["params"]
        assert (pp["buffer_size"], pp["obs_agent_id"], pp["t_max"]) == (1000, False, 1050000)
    qa = load_preset("qatten")["params"]
    heads = (qa["n_attention_head"], qa["n_query_embedding_layer1"], qa["n_query_embedding_layer2"], qa["n_key_embedding_layer1"])
    assert heads == (4, 64, 32, 32)
    assert (qa["n_head_embedding_layer1"], qa["n_head_embedding_layer2"], qa["n_constrant_value"], qa["type"]) == (64, 4, 32, "weighted")
    qp = load_preset("qplex")["params"]
    assert (qp["num_kernel"], qp["adv_hypernet_layers"], qp["adv_hypernet_embed"], qp["hypernet_embed"]) == (4, 2, 64, 64)
    assert qp["is_minus_one"] and qp["weighted_head"] and qp["is_adv_attention"] and qp["is_stop_gradient"]
    ow, cw = load_preset("ow_qmix")["params"], load_preset("cw_qmix")["params"]
    assert (ow["w"], ow["hysteretic_qmix"], ow["central_loss"], ow["qmix_loss"]) == (0.1, True, 1, 1)
    assert (cw["hysteretic_qmix"], ow["central_mixing_embed_dim"], ow["mixing_embed_dim"], ow["hypernet_layers"]) == (False, 256, 32, 2)
    for name, cls in (("qatten", Qatten), ("qplex", QPLEX), ("ow_qmix", OWQMIX), ("cw_qmix", CWQMIX)):
        model = cls.from_preset(f"{name}_matrix", env=SHAPED, batch_size=8)
        assert type(model) is cls and model.n_envs == 32 and model.batch_size == 8
        assert type(make_algo(name, env=SHAPED)) is cls
        assert getattr(baselines, cls.__name__) is cls
    assert CWQMIX.from_preset("cw_qmix", env=SHAPED).weighting == "central"
    with pytest.raises(ValueError, match="is for 'cw_qmix'"):
        OWQMIX.from_preset("cw_qmix")
    with pytest.raises(TypeError, match="unknown keyword 'num_kernels'"):
        QPLEX(env=SHAPED, num_kernels=4)


def test_continuous_actions_refused():
    for cls in VARIANTS:
        with pytest.raises(ValueError, match="needs discrete actions"):
            cls(env="depp/ContinuousPP-3a-v0")


@pytest.mark.parametrize("algo", ["qatten", "qplex", "ow_qmix", "cw_qmix"])
def test_depp_train_and_eval(algo, tmp_path, capsys):
    out = tmp_path / "run"
    code = main(["train", algo, "--env", SHAPED, "--preset", f"{algo}_matrix", "--set", "batch_size=16", "--set", "buffer_size=64",
                 "--steps", "320", "--eval-every", "320", "--checkpoint-every", "320", "--out", str(out), "--no-progress"])  # fmt: skip
    assert code == 0
    results = json.loads((out / "results.json").read_text())
    assert results["algo"] == algo and results["gradient_steps"] > 0
    capsys.readouterr()
    assert main(["eval", str(out / "model.zip"), "--env", SHAPED, "--episodes", "2"]) == 0
    assert json.loads(capsys.readouterr().out)["n_episodes"] == 2


# ------------------------------------------------------------------------------ matrix games (docs/reference/algorithms.md §9.4, §12.11)


@pytest.mark.parametrize("algo", ["ow_qmix", "cw_qmix"])
def test_wqmix_finds_the_optimum_of_the_non_monotonic_game(algo):
    # the WQMIX paper's claim: the weighting recovers (0, 0), which QMIX's monotonic Q_tot misses
    results = [train_one(algo, "nonmonotonic", seed) for seed in range(5)]
    found = [r for r in results if r.greedy == (0, 0)]
    assert len(found) >= 3, [r.greedy for r in results]
    assert all(r.table[0, 0] == r.table.max() for r in found)  # Q_tot ranks the optimum first


@pytest.mark.slow
@pytest.mark.parametrize("algo", ["qatten", "qplex", "vdn"])
def test_report_outcome_on_the_non_monotonic_game(algo, capsys):
    # no claim to check: record how many seeds find (0, 0) (docs/baselines.md lists the measured counts)
    results = [train_one(algo, "nonmonotonic", seed) for seed in range(5)]
    with capsys.disabled():
        print(f"\n{algo}: greedy joint actions {[r.greedy for r in results]}")
    assert all(np.isfinite(r.table).all() for r in results)


@pytest.mark.slow
@pytest.mark.parametrize("algo", ["qatten", "qplex", "ow_qmix", "cw_qmix"])
def test_variants_learn_the_shaped_optimum(algo):
    results = [train_one(algo, "shaped", seed) for seed in range(5)]
    assert sum(r.greedy == (0, 0) for r in results) >= 3, [r.greedy for r in results]


def test_reproduce_covers_the_variants(tmp_path, capsys):
    args = ["reproduce", "matrix-games", "--out", str(tmp_path), "--seeds", "1", "--steps", "320", "--workers", "1"]
    assert main([*args, "--algos", "qatten,qplex,cw_qmix"]) == 0
    text = (tmp_path / "matrix_games.md").read_text()
    for name in ("Qatten (ours", "QPLEX (ours", "CW-QMIX (ours", "CW-QMIX's unrestricted central Q̂*", "seeds that found (0,0)"):
        assert name in text, name
    runs = json.loads((tmp_path / "matrix_games.json").read_text())["runs"]
    assert {r["algo"] for r in runs} == {"qatten", "qplex", "cw_qmix"} and all(len(r["table"]) == 3 for r in runs)
    assert all(("central_table" in r) == (r["algo"] == "cw_qmix") for r in runs)
    with pytest.raises(SystemExit, match="unknown matrix-game algorithm 'qmixx'"):
        main([*args, "--algos", "qmix,qmixx"])
    from baselines.experiments.matrix_games import ALL_ALGOS, DEFAULT_ALGOS, resolve_algos

    assert resolve_algos("all") == ALL_ALGOS and resolve_algos("default") == DEFAULT_ALGOS
    assert set(ALL_ALGOS) == {"qmix", "vdn", "iql", "qatten", "qplex", "ow_qmix", "cw_qmix", "riit", "vmix", "lica", "dop"}
