"""Tuned settings: every entry makes a valid config, with its source; morl train and study
files select them, explicit overrides win, and an env without them is a clear error."""

from __future__ import annotations

import json

import pytest

from morl.agents import make_config
from morl.cli import main
from morl.hyperparams import (
    NoTunedSettingsError,
    overrides_for,
    tuned_entry,
    tuned_envs,
    tuned_settings,
)
from morl.study.errors import StudyValidationError
from morl.study.expand import expand
from morl.study.validate import load_study_text

DQN_FAMILY = ("basic_dqn", "dqn", "double_dqn", "pdqn", "n_step_dqn", "dueling_dqn")


@pytest.mark.parametrize("preset", DQN_FAMILY)
def test_every_tuned_entry_has_a_source_a_budget_and_a_valid_config(preset):
    envs = tuned_envs(preset)
    assert {"morl/MOLunarLander-v0", "CartPole-v1", "Acrobot-v1", "MountainCar-v0"} <= set(envs)
    for env_id in envs:
        entry = tuned_entry(preset, env_id)
        assert entry["source"] and entry["steps"] > 0
        settings = tuned_settings(preset, env_id)
        assert entry["settings"].items() <= settings.items() or preset in entry.get("presets", {})
        for refinement in entry.get("presets", {}).values():
            assert refinement["source"]
        config = make_config(preset, settings)
        for name, value in settings.items():
            got = getattr(config, name)
            assert (list(got) if isinstance(got, tuple) else got) == value, name
        # The preset's own option stays: pdqn is still prioritized under tuned settings.
        assert config.prioritized == (preset == "pdqn")


def test_explicit_overrides_win_and_the_preset_choice_adds_nothing():
    tuned = overrides_for("tuned", "dqn", "CartPole-v1", {"batch_size": 32})
    assert tuned["batch_size"] == 32 and tuned["train_every"] == 256
    assert overrides_for("preset", "dqn", "CartPole-v1", {"gamma": 0.9}) == {"gamma": 0.9}
    with pytest.raises(NoTunedSettingsError, match="no tuned settings of ddpg_family"):
        overrides_for("tuned", "td3", "Pendulum-v1")
    with pytest.raises(ValueError, match="allowed: preset, tuned"):
        overrides_for("best", "dqn", "CartPole-v1")


def test_morl_train_with_tuned_settings_trains_them_under_set(tmp_path, capsys):
    out = tmp_path / "run"
    args = ["train", "--env", "CartPole-v1", "--agent", "dqn", "--hyperparams", "tuned"]
    args += ["--steps", "300", "--eval-every", "0", "--eval-episodes", "1", "--no-progress"]
    assert main([*args, "--set", "batch_size=32", "--out", str(out)]) == 0
    trained = json.loads((out / "run.json").read_text())["agent_hyperparameters"]
    assert trained["batch_size"] == 32  # --set on top
    assert trained["train_every"] == 256 and trained["hidden_sizes"] == [256, 256]
    assert trained["init"] == "torch"  # CartPole's entry: PyTorch's initialisation
    assert trained["anneal_learning_rate"] is True
    # pdqn's refinement on the lander goes on top of the family's settings there.
    lander = overrides_for("tuned", "pdqn", "morl/MOLunarLander-v0")
    assert lander["learning_rate"] == 1.575e-4 and lander["double_q"] is True
    assert lander["anneal_learning_rate"] is True
    assert "anneal_learning_rate" not in overrides_for("tuned", "dqn", "morl/MOLunarLander-v0")
    assert lander["gradient_steps"] == 4  # the family's, under pdqn's refinement
    assert overrides_for("tuned", "dqn", "morl/MOLunarLander-v0")["gradient_steps"] == 4
    capsys.readouterr()
    bad = ["train", "--env", "Pendulum-v1", "--agent", "td3", "--hyperparams", "tuned"]
    assert main([*bad, "--steps", "10", "--out", str(tmp_path / "bad")]) == 2
    message = capsys.readouterr().err.strip()
    assert message.count("\n") == 0 and "no tuned settings" in message
    assert not (tmp_path / "bad").exists()


STUDY = """\
name: tuned
envs: [{{id: {env}}}]
agents:
  - {{preset: dqn, hyperparams: tuned, overrides: {{gamma: 0.9}}}}
  - {{preset: dqn}}
scalarizers: [{{name: linear, params: {{weights: [1]}}}}]
seeds: [0]
steps: 1000
pareto: {{reference: [0]}}
"""


def test_study_agents_take_the_tuned_settings_of_their_env():
    runs = expand(load_study_text(STUDY.format(env="CartPole-v1")))
    tuned, preset = runs
    assert tuned.agent == "dqn-tuned" and preset.agent == "dqn"
    assert tuned.config["overrides"]["train_every"] == 256
    assert tuned.hyperparameters["gamma"] == 0.9  # the entry's own override on top
    assert preset.config["overrides"] == {} and tuned.run_id != preset.run_id
    with pytest.raises(StudyValidationError) as caught:
        load_study_text(STUDY.format(env="Pendulum-v1").replace("dqn", "td3"))
    report = caught.value.report()
    assert "agents[0].hyperparams: no tuned settings of ddpg_family ('td3') for 'Pendulum-v1'" in (
        report
    )
