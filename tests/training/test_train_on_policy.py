"""Actor-critic agents through the same loop, checkpoints, commands and studies as the DQN family."""

from __future__ import annotations

import json
import shlex
import sys

import numpy as np
import pytest

from morl.agents import OnPolicyLearner
from morl.agents.checkpoint import load_agent, read_checkpoint
from morl.cli import main
from morl.train import TrainConfig, train


def _config(**changes) -> TrainConfig:
    settings = {
        "env_id": "CartPole-v1",
        "agent": "a2c",
        "steps": 640,
        "seed": 2,
        "eval_every": 0,
        "eval_episodes": 2,
        "num_envs": 4,
    }
    settings.update(changes)
    return TrainConfig(**settings)


def test_a2c_trains_through_the_loop_and_its_checkpoint_names_the_algorithm():
    result = train(_config(), progress=False)
    assert result.config.num_envs == 4
    assert result.agent_hyperparameters["n_steps"] == 10
    assert read_checkpoint(result.checkpoint)["algorithm"] == "actor_critic"
    agent, metadata = load_agent(result.checkpoint)
    assert isinstance(agent, OnPolicyLearner) and agent.steps == 640
    assert agent.updates == 640 // (10 * 4)
    assert metadata["train_config"]["agent"] == "a2c"
    # The metrics log holds the actor-critic's own metrics.
    assert {"policy_loss", "value_loss", "entropy"} <= set(result.metrics[-1])


def test_the_preset_chooses_the_number_of_envs_unless_told():
    result = train(_config(num_envs=None, steps=320), progress=False)
    assert result.config.num_envs == 16  # the thesis's A2C


def test_a_seeded_ppo_run_repeats_exactly():
    runs = [
        train(_config(agent="ppo", steps=1024, overrides={"n_steps": 64}), progress=False)
        for _ in range(2)
    ]
    assert runs[0].episodes == runs[1].episodes
    first, _ = load_agent(runs[0].checkpoint)
    second, _ = load_agent(runs[1].checkpoint)
    for a, b in zip(first.network.parameters(), second.network.parameters(), strict=True):
        np.testing.assert_array_equal(a.detach().numpy(), b.detach().numpy())


def test_continuous_ppo_trains_evaluates_and_renders(tmp_path, capsys):
    out = tmp_path / "run"
    config = _config(
        env_id="morl/MOLunarLanderContinuous-v0",
        agent="ppo",
        steps=512,
        num_envs=2,
        scalarizer={"name": "gymnasium", "params": {}},
        overrides={"n_steps": 64},
    )
    result = train(config, progress=False, out_dir=out)
    assert "gymnasium_score_mean" in result.final_evaluation
    assert main(["eval", str(out), "--episodes", "1"]) == 0
    assert "gymnasium score" in capsys.readouterr().out
    assert main(["render", str(out), "--out", str(tmp_path / "ep.gif"), "--max-steps", "20"]) == 0
    assert (tmp_path / "ep.gif").stat().st_size > 0


def test_an_interrupted_run_resumes_to_more_steps(tmp_path):
    out = tmp_path / "run"
    train(_config(steps=400), progress=False, out_dir=out)
    resumed = train(_config(steps=800), progress=False, out_dir=out, existing="resume")
    assert resumed.final_evaluation["step"] == 800
    steps = [row["step"] for row in resumed.episodes]
    assert steps == sorted(steps) and steps[-1] <= 800
    assert json.loads((out / "run.json").read_text())["records"]["resumed_at_step"] == 400


@pytest.mark.parametrize("preset", ["ac_one_step", "ac_n_step", "ac_full_return"])
def test_the_course_report_variants_train(preset):
    result = train(_config(agent=preset, steps=300, num_envs=None), progress=False)
    agent, _ = load_agent(result.checkpoint)
    assert agent.num_envs == 1 and agent.updates > 0


def test_a_study_runs_dqn_and_ppo_side_by_side(tmp_path, capsys):
    study = tmp_path / "study.yaml"
    study.write_text(
        f"""\
name: mixed
output: {tmp_path / "results"}
envs:
  - id: morl/MOLunarLander-v0
agents:
  - preset: dqn
  - preset: ppo
    overrides: {{n_steps: 32}}
scalarizers:
  - name: gymnasium
seeds: [0]
steps: 256
num_envs: 2
evaluation: {{every: 0, episodes: 1}}
pareto:
  objectives: [landing, shaping]
  reference: [-150, -500]
"""
    )
    assert main(["study", str(study), "--no-progress", "--workers", "1", "--no-analysis"]) == 0
    runs = list((tmp_path / "results" / "mixed" / "runs").iterdir())
    algorithms = sorted(read_checkpoint(run / "checkpoint.pt")["algorithm"] for run in runs)
    assert algorithms == ["actor_critic", "dqn_family"]
    # Each run records the study driver's command line, not its worker's.
    for run in runs:
        records = json.loads((run / "run.json").read_text())["records"]
        assert records["command"] == shlex.join(sys.argv)


def test_every_algorithm_implements_the_agent_protocol():
    from morl.agents import ALGORITHMS, Agent

    cases = (
        ("dqn", "CartPole-v1"),
        ("ppo", "morl/MOLunarLanderContinuous-v0"),
        ("td3", "morl/MOLunarLanderContinuous-v0"),
    )
    for preset, env_id in cases:
        result = train(_config(agent=preset, env_id=env_id, steps=64, num_envs=1), progress=False)
        agent, _ = load_agent(result.checkpoint)
        assert isinstance(agent, Agent)
    spaces = {name: algorithm.spaces_in_words() for name, algorithm in ALGORITHMS.items()}
    assert spaces == {
        "dqn_family": "Discrete",
        "actor_critic": "Discrete or Box (1-D)",
        "ddpg_family": "Box (1-D)",
    }
