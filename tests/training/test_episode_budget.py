"""An episode budget: a run ends after ``max_episodes`` training episodes when they come
before its steps (a study agent's ``episodes``), and earlier runs keep their ids."""

from __future__ import annotations

import pytest

from morl.runs import TrainConfig
from morl.study.expand import expand, run_id
from morl.study.validate import load_study_text
from morl.train import train
from morl.train_population import population_problem

STUDY = """\
name: budget
output: {output}
envs: [{{id: CartPole-v1}}]
agents:
  - preset: ac_one_step
    episodes: 12
  - preset: ac_one_step
scalarizers: [{{name: linear, params: {{weights: [1]}}}}]
seeds: [0]
steps: 20000
evaluation: {{every: 0, episodes: 2}}
pareto: {{reference: [0]}}
"""


def test_a_run_ends_after_its_episode_budget(tmp_path):
    config = TrainConfig(
        env_id="CartPole-v1", agent="ac_one_step", steps=20_000, max_episodes=12,
        eval_every=0, eval_episodes=2,
    )  # fmt: skip
    result = train(config, out_dir=tmp_path / "run")
    assert len(result.episodes) == 12
    assert result.episodes[-1]["step"] < 20_000  # the steps stayed an upper bound only
    assert result.final_evaluation["step"] == result.episodes[-1]["step"]


def test_the_steps_stay_the_upper_bound():
    config = TrainConfig(
        env_id="CartPole-v1", agent="ac_one_step", steps=300, max_episodes=10_000,
        eval_every=0, eval_episodes=1,
    )  # fmt: skip
    result = train(config)
    assert result.final_evaluation["step"] == 300 and len(result.episodes) < 10_000


def test_a_study_agent_s_episodes_reach_its_runs_and_leave_other_ids_alone(tmp_path):
    runs = expand(load_study_text(STUDY.format(output=tmp_path)))
    budgets = sorted(run.config.get("max_episodes", 0) for run in runs)
    assert budgets == [0, 12]  # a run without an episode budget has no such field
    budgeted = next(run for run in runs if run.config.get("max_episodes") == 12)
    plain = next(run for run in runs if "max_episodes" not in run.config)
    assert budgeted.agent != plain.agent  # told apart in tables
    # A run without an episode budget has the id it had before the field existed, also when
    # its config names the default.
    with_default = {**plain.config, "max_episodes": None}
    assert run_id(with_default, plain.hyperparameters) == plain.run_id
    assert budgeted.run_id != plain.run_id


def test_an_episode_budget_cannot_train_as_a_population():
    configs = [
        TrainConfig(env_id="CartPole-v1", agent="dqn", max_episodes=5, seed=s) for s in (0, 1)
    ]
    assert "episode budget" in population_problem(configs)


@pytest.mark.parametrize("bad", [0, -3])
def test_a_bad_episode_budget_is_refused(bad):
    with pytest.raises(ValueError, match="max_episodes"):
        TrainConfig(env_id="CartPole-v1", max_episodes=bad)


def test_a_checkpointed_run_that_ended_by_its_episodes_reads_back_as_finished(tmp_path):
    from morl.study.backends import train_resumable

    config = TrainConfig(
        env_id="CartPole-v1", agent="ac_one_step", steps=20_000, max_episodes=6,
        eval_every=0, eval_episodes=1,
    )  # fmt: skip
    folder = tmp_path / "partial"
    first = train_resumable(config, folder, every=100)
    assert len(first.episodes) == 6
    stamp = (folder / "episodes.csv").stat().st_mtime_ns
    # A driver killed before recording it calls again: the run is read back, not resumed.
    again = train_resumable(config, folder, every=100)
    assert len(again.episodes) == 6
    assert again.final_evaluation == first.final_evaluation
    assert (folder / "episodes.csv").stat().st_mtime_ns == stamp
