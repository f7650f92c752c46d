"""Which runs of a study share a population, and which do not."""

from __future__ import annotations

import pytest
from repo_paths import STUDIES

from morl.cli import main
from morl.study.expand import expand
from morl.study.populations import (
    _member_bytes,
    best_population_size,
    parse_population,
    plan_tasks,
)
from morl.study.runner import run_study
from morl.study.validate import load_study, load_study_text
from morl.train_population import population_key

STUDY = """\
name: groups
output: {output}
envs:
  - id: morl/MOLunarLander-v0
  - id: morl/MOLunarLander-v0
    label: low-gravity
    kwargs: {gravity: -5.0}
agents:
  - preset: dqn
  - preset: dqn
    label: dqn-small-batch
    overrides: {batch_size: 32}
  - preset: dueling_dqn
  - preset: a2c
scalarizers:
  - name: gymnasium
  - name: thesis
  - name: linear
    params: {weights: [1, 10, 1, 0]}
seeds: [0, 1, 2]
steps: 3000
evaluation: {every: 0, episodes: 2}
pareto:
  reference: [-200, -2, -200, -100]
"""


def _runs(tmp_path):
    return expand(load_study_text(STUDY.replace("{output}", str(tmp_path / "results"))))


def _key(run):
    return (run.env_label, run.agent)


def test_runs_that_differ_only_in_scalarizer_and_seed_share_a_population(tmp_path):
    runs = _runs(tmp_path)
    assert len(runs) == 2 * 4 * 3 * 3
    tasks = plan_tasks(runs, 4, workers=2)
    assert sorted(run.run_id for task in tasks for run in task) == sorted(r.run_id for r in runs)
    populations = [task for task in tasks if len(task) > 1]
    # Per env and agent (not dueling): 9 runs in 3 populations of 3.
    assert sorted(len(task) for task in populations) == [3] * 18
    for task in populations:
        assert len({_key(run) for run in task}) == 1
        assert len({population_key(_config(run)) for run in task}) == 1
        assert len({(run.scalarizer_label, run.seed) for run in task}) == len(task)
    grouped = {_key(task[0]) for task in populations}
    assert grouped == {
        (env, agent)
        for env in ("morl/MOLunarLander-v0", "low-gravity")
        for agent in ("dqn", "dqn-small-batch", "a2c")
    }
    # The dueling head trains alone.
    alone = [task[0] for task in tasks if len(task) == 1]
    assert {run.agent for run in alone} == {"dueling_dqn"}
    assert len(alone) == 2 * 9


def _config(run):
    from morl.study.backends import training_config

    return training_config(run.config, run.hyperparameters)


def test_off_and_one_train_every_run_alone(tmp_path):
    runs = _runs(tmp_path)
    for population in ("off", 1):
        assert plan_tasks(runs, population, workers=2) == [[run] for run in runs]


def test_auto_balances_the_populations_over_the_workers():
    # The thesis study: 3 agents x 18 runs on 2 workers. Three populations of 18 would leave
    # one worker idle for the last; six of 9 keep both busy.
    assert best_population_size([18, 18, 18], workers=2, limit=32) == 9
    # One worker: the largest populations.
    assert best_population_size([18, 18, 18], workers=1, limit=32) == 18
    # Two runs on two workers gain nothing from sharing a process.
    assert best_population_size([2], workers=2, limit=32) == 1
    # The memory limit caps the size.
    assert best_population_size([54], workers=1, limit=8) == 8


def test_auto_plans_the_thesis_study_as_balanced_populations():
    studies = STUDIES
    runs = expand(load_study(studies / "weights.yaml"))
    tasks = plan_tasks(runs, "auto", workers=2)
    for task in tasks:
        assert len({run.agent for run in task}) == 1
    agents = ("basic_dqn", "dqn", "pdqn")
    sizes = {agent: sorted(len(t) for t in tasks if t[0].agent == agent) for agent in agents}
    # All three, basic_dqn's residual gradient (the thesis's BasicDQNLearner) included, train
    # as populations: each agent's 18 runs in populations of more than one.
    assert all(sum(sizes[agent]) == 18 for agent in agents)
    assert all(size > 1 for agent in agents for size in sizes[agent])


@pytest.mark.parametrize("value", ["0", "-2", "two", "3.5", ""])
def test_a_bad_population_value_is_refused(value, tmp_path, capsys):
    with pytest.raises(ValueError, match="expected auto, off or a population size K >= 1"):
        parse_population(value)
    study = tmp_path / "groups.yaml"
    study.write_text(STUDY.replace("{output}", str(tmp_path / "results")))
    assert main(["study", str(study), "--population", value]) == 2
    assert "--population" in capsys.readouterr().err
    assert not (tmp_path / "results").exists()


def test_population_values():
    assert parse_population("auto") == "auto"
    assert parse_population("off") == "off"
    assert parse_population("8") == 8


FAILING = """\
name: sick-member
output: {output}
envs:
  - id: morl/MOLunarLander-v0
agents:
  - preset: dqn
    overrides: {learning_starts: 100}
scalarizers:
  - name: linear
    sweep:
      # The last weight overflows the scalarized reward to inf: that member's loss is not
      # finite from its first update on.
      list: [[1, 0, 1, 1], [5, 50, 1, 1], [1, 0, 3.0e+38, 1]]
seeds: [0]
steps: 600
evaluation: {every: 0, episodes: 1}
pareto:
  objectives: [landing, leg_first]
  reference: [-150, -1.5]
"""


def test_a_members_nan_loss_fails_its_run_alone_in_a_study(tmp_path, capsys):
    import json

    study = tmp_path / "sick.yaml"
    study.write_text(FAILING.replace("{output}", str(tmp_path / "results")))
    status = main(
        [
            "study",
            str(study),
            "--no-progress",
            "--no-analysis",
            "--population",
            "3",
            "--workers",
            "1",
        ]
    )
    assert status == 1
    out = capsys.readouterr().out
    assert "1 population of 3 runs" in out
    assert "sick-member: 2/3 runs done, 1 failed" in out
    runs = tmp_path / "results" / "sick-member" / "runs"
    errors = list(runs.glob("*/error.json"))
    assert len(errors) == 1
    record = json.loads(errors[0].read_text())
    assert record["error"].startswith("NonFiniteLossError: non-finite TD loss")
    assert record["config"]["scalarizer"]["params"]["weights"][2] == 3.0e38
    assert len(list(runs.glob("*/done.json"))) == 2


def test_dry_run_shows_the_planned_populations(tmp_path, capsys):
    import yaml

    studies = STUDIES
    study = yaml.safe_load((studies / "weights.yaml").read_text())
    path = tmp_path / "weights.yaml"
    path.write_text(yaml.safe_dump({**study, "output": str(tmp_path / "results")}))
    assert main(["study", str(path), "--dry-run", "--workers", "2"]) == 0
    assert "--population auto: 6 populations of 9 runs" in capsys.readouterr().out
    assert main(["study", str(path), "--dry-run", "--population", "off"]) == 0
    assert "--population" not in capsys.readouterr().out
    assert not (tmp_path / "results").exists()


TD3_STUDY = """\
name: td3-sweep
output: {output}
envs:
  - id: morl/MOLunarLanderContinuous-v0
agents:
  - preset: td3_lander
scalarizers:
  - name: gymnasium
  - name: thesis
seeds: [0, 1, 2]
steps: 3000
evaluation: {every: 0, episodes: 2}
pareto:
  reference: [-200, -2, -200, -100]
"""


def test_ddpg_runs_form_populations_only_when_asked_for_a_size(tmp_path):
    runs = expand(load_study_text(TD3_STUDY.replace("{output}", str(tmp_path / "results"))))
    # auto leaves them alone: a TD3 population was measured slower than its solo runs.
    assert plan_tasks(runs, "auto", workers=1) == [[run] for run in runs]
    tasks = plan_tasks(runs, 3, workers=1)
    assert sorted(len(task) for task in tasks) == [3, 3]


SWEEP_STUDY = """\
name: sweep
output: {output}
envs:
  - id: morl/MOLunarLander-v0
agents:
  - preset: ppo
    overrides: {n_steps: 32}
scalarizers:
  - name: gymnasium
  - name: thesis
seeds: [0, 1]
steps: 1600
evaluation: {every: 800, episodes: 2}
pareto:
  reference: [-200, -2, -200, -100]
"""


def test_a_ppo_sweep_in_populations_writes_the_runs_it_writes_alone(tmp_path, capsys):
    results = {}
    for population in ("off", "auto"):
        study = tmp_path / f"{population}.yaml"
        study.write_text(SWEEP_STUDY.replace("{output}", str(tmp_path / population)))
        status = run_study(study, workers=1, population=population, progress=False, analyse=False)
        assert status == 0
        runs = tmp_path / population / "sweep" / "runs"
        results[population] = {
            run.name: tuple(
                (run / name).read_bytes()
                for name in ("final_evaluation.json", "episodes.csv", "evaluations.csv")
            )
            for run in runs.iterdir()
            if (run / "done.json").is_file()
        }
    assert "1 population of 4 runs" in capsys.readouterr().out
    assert len(results["off"]) == 4
    assert results["auto"] == results["off"]


def test_an_on_policy_members_memory_is_its_rollout_not_a_replay_of_every_step(tmp_path):
    text = SWEEP_STUDY.replace("{output}", str(tmp_path)).replace("steps: 1600", "steps: 1000000")
    ppo_run = expand(load_study_text(text))[0]
    dqn_text = text.replace("preset: ppo\n    overrides: {n_steps: 32}", "preset: dqn")
    dqn_run = expand(load_study_text(dqn_text))[0]
    # PPO keeps 32 steps x 16 envs; DQN's replay holds up to its buffer_size transitions.
    assert _member_bytes(ppo_run) < 65 * 2**20 < _member_bytes(dqn_run)
