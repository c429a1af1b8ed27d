"""Model files cannot run code: a zip in our format whose ``data`` carries a pickled object is
refused on every path that loads (``load``, ``depp eval``, resume in ``depp train``), the
algorithm is checked first, non-finite weights are refused, and ``trusted=True`` is the opt-in."""

from __future__ import annotations

import base64
import json
import zipfile
from pathlib import Path

import cloudpickle
import numpy as np
import pytest
import torch

from baselines import QMIX, VDN
from baselines.cli import main
from baselines.common.model_files import build_space, describe_space
from baselines.experiments.trial import TrialSpec, run_trial

GAME = "matrix_games/NonMonotonic-v0"


@pytest.fixture(autouse=True)
def _one_thread():
    torch.set_num_threads(1)


class _WritesMarker:
    """Unpickling this object creates a file: the payload of a malicious model file."""

    def __init__(self, marker: Path) -> None:
        self.marker = marker

    def __reduce__(self):
        return (Path.write_text, (self.marker, "code ran"))


def _saved(tmp_path: Path, name: str = "model.zip") -> Path:
    model = QMIX.from_preset("qmix_matrix", env=GAME, seed=0, batch_size=16, buffer_size=64)
    path = tmp_path / name
    model.save(path)
    return path


def _poison(path: Path, marker: Path, key: str = "observation_space") -> None:
    """Rewrite ``path``'s data part with a pickled payload under ``key``, SB3's ``:serialized:`` format."""
    with zipfile.ZipFile(path) as archive:
        parts = {name: archive.read(name) for name in archive.namelist()}
    data = json.loads(parts["data"])
    data[key] = {":type:": "<class 'object'>", ":serialized:": base64.b64encode(cloudpickle.dumps(_WritesMarker(marker))).decode()}
    parts["data"] = json.dumps(data).encode()
    with zipfile.ZipFile(path, "w") as archive:
        for name, content in parts.items():
            archive.writestr(name, content)


def test_saved_files_hold_no_pickled_entries_and_round_trip(tmp_path):
    path = _saved(tmp_path)
    data = json.loads(zipfile.ZipFile(path).read("data"))
    assert not [k for k, v in data.items() if isinstance(v, dict) and ":serialized:" in v]
    assert data["_saved_description"]["policy"] == "RnnPolicy"
    model = QMIX.load(path)
    obs = np.zeros((2, 2), dtype=np.float32)
    original = QMIX.from_preset("qmix_matrix", env=GAME, seed=0, batch_size=16, buffer_size=64)
    assert model.observation_space == original.observation_space and model.action_space == original.action_space
    assert model.predict(obs, deterministic=True)[0].tolist() == original.predict(obs, deterministic=True)[0].tolist()


@pytest.mark.parametrize("key", ["observation_space", "an_unused_key"])
def test_load_refuses_pickled_entries_and_runs_nothing(tmp_path, key):
    path, marker = _saved(tmp_path), tmp_path / "marker.txt"
    _poison(path, marker, key)
    with pytest.raises(ValueError, match=rf"holds pickled entries \({key}\).*trusted=True"):
        QMIX.load(path)
    with pytest.raises(ValueError, match="holds a 'qmix' model; load it with that algorithm's class, not VDN"):
        VDN.load(path)  # the algorithm is checked before anything else is read
    assert not marker.exists()


def test_depp_eval_refuses_it_in_one_line(tmp_path, capsys):
    path, marker = _saved(tmp_path), tmp_path / "marker.txt"
    _poison(path, marker)
    with pytest.raises(SystemExit) as exit_info:
        main(["eval", str(path), "--env", GAME, "--episodes", "1"])
    assert exit_info.value.code == 2
    err = capsys.readouterr().err
    assert err.startswith("depp: error: ") and "pickled entries" in err and err.count("\n") == 1
    assert not marker.exists()


def test_resume_skips_a_poisoned_checkpoint_and_runs_nothing(tmp_path):
    out, marker = tmp_path / "run", tmp_path / "marker.txt"
    spec = TrialSpec(algo="qmix", env=GAME, preset="qmix_matrix", overrides={"batch_size": 16, "buffer_size": 64}, seed=1,
                     steps=192, eval_every=64, checkpoint_every=64)  # fmt: skip
    run_trial(spec, out)
    (out / "results.json").unlink()
    newest = out / "checkpoints" / "qmix_192_steps.zip"
    _poison(newest, marker)
    lines: list[str] = []
    outcome = run_trial(spec, out, echo=lines.append)
    assert outcome.status == "resumed" and outcome.results["resumed_from"] == 128
    assert any("qmix_192_steps.zip is damaged" in line and "pickled entries" in line for line in lines)
    assert not marker.exists()


def test_trusted_is_the_opt_in_for_old_files(tmp_path):
    path = _saved(tmp_path)
    with zipfile.ZipFile(path) as archive:
        parts = {name: archive.read(name) for name in archive.namelist()}
    data = json.loads(parts["data"])  # an SB3-style file: the space pickled instead of described
    space = data["_saved_description"]["spaces"].pop("observation_space")
    data["observation_space"] = {":type:": "Box", ":serialized:": base64.b64encode(cloudpickle.dumps(build_space(space))).decode()}
    data.pop("_saved_description")
    data["policy_class"] = {
        ":type:": "class",
        ":serialized:": base64.b64encode(cloudpickle.dumps(QMIX.policy_aliases["RnnPolicy"])).decode(),
    }
    parts["data"] = json.dumps(data).encode()
    with zipfile.ZipFile(path, "w") as archive:
        for name, content in parts.items():
            archive.writestr(name, content)
    with pytest.raises(ValueError, match="pickled entries"):
        QMIX.load(path)
    model = QMIX.load(path, trusted=True, env=GAME)
    assert model.observation_space.shape == (2, 2)


def test_non_finite_weights_are_refused(tmp_path):
    model = QMIX.from_preset("qmix_matrix", env=GAME, seed=0, batch_size=16, buffer_size=64)
    with torch.no_grad():
        next(model.policy.parameters()).view(-1)[0] = float("nan")
    model.save(tmp_path / "nan.zip")
    with pytest.raises(ValueError, match="non-finite values"):
        QMIX.load(tmp_path / "nan.zip")


def test_depp_eval_refuses_non_finite_weights_in_one_line(tmp_path, capsys):
    # loaded silently, they would make depp eval report a mean return of 0.0
    model = QMIX.from_preset("qmix_matrix", env=GAME, seed=0, batch_size=16, buffer_size=64)
    with torch.no_grad():
        next(model.policy.parameters()).view(-1)[0] = float("inf")
    model.save(tmp_path / "inf.zip")
    with pytest.raises(SystemExit) as exit_info:
        main(["eval", str(tmp_path / "inf.zip"), "--env", GAME, "--episodes", "1"])
    assert exit_info.value.code == 2
    err = capsys.readouterr().err
    assert err.startswith("depp: error: ") and "non-finite values (NaN or inf)" in err and err.count("\n") == 1


def test_not_a_model_file(tmp_path):
    (tmp_path / "junk.zip").write_bytes(b"not a zip")
    with pytest.raises(ValueError, match="not a saved model"):
        QMIX.load(tmp_path / "junk.zip")


@pytest.mark.parametrize(
    "space",
    [
        __import__("gymnasium").spaces.Box(-1.0, np.inf, (2, 3), np.float32),
        __import__("gymnasium").spaces.Discrete(7, start=1),
        __import__("gymnasium").spaces.MultiDiscrete([3, 4]),
    ],
)
def test_space_descriptions_round_trip(space):
    assert build_space(json.loads(json.dumps(describe_space(space)))) == space


def test_unknown_space_descriptions_are_refused():
    with pytest.raises(ValueError, match="unknown space type 'Tuple'"):
        build_space({"type": "Tuple"})
    with pytest.raises(ValueError, match="Box dtype must be numeric"):
        build_space({"type": "Box", "low": [0], "high": [1], "dtype": "object"})


def test_policy_files_hold_no_pickles_and_refuse_pickled_ones(tmp_path):
    from stable_baselines3.common.policies import BasePolicy

    from baselines.policies.value_mixing import ValueMixingPolicy

    model = QMIX.from_preset("qmix_matrix", env=GAME, seed=0, batch_size=16, buffer_size=64)
    model.policy.save(tmp_path / "policy.pt")
    saved = torch.load(tmp_path / "policy.pt", weights_only=True)  # loads with no unpickling at all
    assert json.loads(saved["settings"])["policy_class"] == "ValueMixingPolicy"
    policy = ValueMixingPolicy.load(tmp_path / "policy.pt")
    assert policy.observation_space == model.policy.observation_space and policy.mixer_name == model.policy.mixer_name
    # SB3's own BasePolicy.save pickles the spaces: refused unless trusted
    BasePolicy.save(model.policy, str(tmp_path / "sb3.pt"))
    with pytest.raises(ValueError, match="holds pickled objects.*trusted=True"):
        ValueMixingPolicy.load(tmp_path / "sb3.pt")
    assert ValueMixingPolicy.load(tmp_path / "sb3.pt", trusted=True).n_agents == 2
    # a pickled payload never runs
    marker = tmp_path / "marker.txt"
    torch.save({"state_dict": {}, "data": _WritesMarker(marker)}, tmp_path / "evil.pt")
    with pytest.raises(ValueError, match="holds pickled objects"):
        ValueMixingPolicy.load(tmp_path / "evil.pt")
    assert not marker.exists()


def test_policy_files_refuse_non_finite_weights_and_other_classes(tmp_path):
    from baselines.policies.value_mixing import ValueMixingPolicy, WeightedQMIXPolicy

    model = QMIX.from_preset("qmix_matrix", env=GAME, seed=0, batch_size=16, buffer_size=64)
    model.policy.save(tmp_path / "policy.pt")
    with pytest.raises(ValueError, match="holds a 'ValueMixingPolicy' policy, not a WeightedQMIXPolicy"):
        WeightedQMIXPolicy.load(tmp_path / "policy.pt")
    with torch.no_grad():
        next(model.policy.parameters()).view(-1)[0] = float("nan")
    model.policy.save(tmp_path / "nan.pt")
    with pytest.raises(ValueError, match="non-finite values"):
        ValueMixingPolicy.load(tmp_path / "nan.pt")


@pytest.mark.parametrize("name", ["IQL", "VDN", "QMIX", "Qatten", "QPLEX", "OWQMIX", "CWQMIX", "VMIX", "LICA", "DOP", "RIIT"])
def test_every_policy_round_trips_through_its_file(tmp_path, name):
    import baselines

    env = "depp/ContinuousPP-3a-v0" if name == "RIIT" else GAME
    model = getattr(baselines, name)(env=env, seed=0)
    model.policy.save(tmp_path / "policy.pt")
    policy = type(model.policy).load(tmp_path / "policy.pt")
    obs = np.random.default_rng(0).random((1, model.n_agents, model.obs_dim)).astype(np.float32)
    np.testing.assert_array_equal(model.policy.predict(obs, deterministic=True)[0], policy.predict(obs, deterministic=True)[0])
    assert all(torch.equal(a, b) for a, b in zip(model.policy.state_dict().values(), policy.state_dict().values()))


def test_learning_rate_schedules_are_saved_without_pickles(tmp_path):
    from stable_baselines3.common.utils import LinearSchedule

    model = QMIX.from_preset("qmix_matrix", env=GAME, seed=0, batch_size=16, buffer_size=64, learning_rate=LinearSchedule(1e-3, 1e-4, 0.5))
    model.save(tmp_path / "linear.zip")
    data = json.loads(zipfile.ZipFile(tmp_path / "linear.zip").read("data"))
    assert data["_saved_description"]["learning_rate"] == {"type": "linear", "start": 1e-3, "end": 1e-4, "end_fraction": 0.5}
    assert not [k for k, v in data.items() if isinstance(v, dict) and ":serialized:" in v]
    loaded = QMIX.load(tmp_path / "linear.zip", env=GAME)  # no trusted=True needed
    assert loaded.lr_schedule(1.0) == pytest.approx(1e-3) and loaded.lr_schedule(0.0) == pytest.approx(1e-4)
    assert isinstance(model.learning_rate, LinearSchedule)  # the saved model keeps its own schedule
    # a Python function cannot be written down: saved as its current value, with a warning
    lambda_model = QMIX.from_preset("qmix_matrix", env=GAME, seed=0, batch_size=16, buffer_size=64, learning_rate=lambda p: 2e-3 * p)
    with pytest.warns(UserWarning, match="is a Python callable.*saved as its current value 0.002"):
        lambda_model.save(tmp_path / "lambda.zip")
    assert QMIX.load(tmp_path / "lambda.zip").lr_schedule(0.3) == pytest.approx(2e-3)


def test_a_numpy_learning_rate_is_a_number_not_a_callable(tmp_path):
    import warnings

    model = QMIX.from_preset("qmix_matrix", env=GAME, seed=0, batch_size=16, buffer_size=64, learning_rate=np.float32(1e-3))
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no "is a Python callable" warning
        model.save(tmp_path / "m.zip")
    assert QMIX.load(tmp_path / "m.zip").lr_schedule(0.5) == pytest.approx(1e-3)
