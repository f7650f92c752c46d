"""Hyperparameter search in studies: validation, the episodes-to-solve metric, the pruning
oracle on a real Optuna storage, resume after SIGKILL, and the local pool against Ray."""

from __future__ import annotations

import json
import os
import signal
import sqlite3
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import optuna
import pytest

from morl.curves import episodes_to_solve
from morl.study.errors import StudyValidationError
from morl.study.layout import DONE_MARKER
from morl.study.runner import run_study
from morl.study.search import PruningOracle
from morl.study.search_report import parameter_importance
from morl.study.search_space import overrides_of
from morl.study.validate import load_study_text

SEARCH = """\
name: {name}
output: {output}
envs: [{{id: CartPole-v1}}]
agents: [{{preset: dqn}}]
scalarizers: [{{name: linear, params: {{weights: [1]}}}}]
seeds: {seeds}
steps: {steps}
evaluation: {{every: 300, episodes: 2}}
search:
  trials: {trials}
  sampler_seed: 3
  parameters:
    learning_rate: {{type: float, low: 1.0e-4, high: 1.0e-2, log: true}}
    batch_size: {{type: int, low: 16, high: 64}}
    hidden_layers: {{type: int, low: 1, high: 2}}
    hidden_width: {{type: categorical, choices: [16, 32]}}
  objective: {{metric: {metric}}}
{extra}"""


def _study(tmp_path: Path, name: str, **fields: object) -> Path:
    values = {
        "name": name,
        "output": tmp_path / "results",
        "seeds": "[0]",
        "steps": 600,
        "trials": 2,
        "metric": "utility",
        "extra": "",
        **fields,
    }
    path = tmp_path / f"{name}.yaml"
    path.write_text(SEARCH.format(**values))
    return path


def _errors(text: str) -> str:
    with pytest.raises(StudyValidationError) as caught:
        load_study_text(text, source="s.yaml")
    return caught.value.report()


BASE = SEARCH.format(
    name="v", output="results", seeds="[0]", steps=600, trials=2, metric="utility", extra=""
)


@pytest.mark.parametrize(
    ("old", "new", "expected"),
    [
        (
            "learning_rate: {",
            "learnin_rate: {",
            "unknown hyperparameter of 'dqn' 'learnin_rate'; did you mean 'learning_rate'?",
        ),
        ("type: float,", "type: flaot,", "unknown parameter type 'flaot'; did you mean 'float'?"),
        ("low: 16, high: 64", "low: 64, high: 16", "low (64) must be below high (16)"),
        ("low: 1.0e-4", "low: 0.0", "a log-scale range needs low > 0, got 0"),
        ("low: 1, high: 2}", "low: 1.5, high: 2}", "an int parameter's low must be a whole number"),
        (
            "metric: utility",
            "metric: utilty",
            "unknown metric of CartPole-v1 'utilty'; did you mean 'utility'?",
        ),
        ("trials: 2", "trials: 0", "search.trials: must be greater than 0"),
        ("sampler_seed: 3", "sampler: cmaes", "unknown sampler 'cmaes'"),
        (
            "agents: [{preset: dqn}]",
            "agents: [{preset: dqn}, {preset: pdqn}]",
            "agents: a study with a search tunes one agent on one env with one scalarizer; "
            "agents gives 2",
        ),
        (
            "    hidden_width: {type: categorical, choices: [16, 32]}\n",
            "",
            "hidden_layers and hidden_width set hidden_sizes together",
        ),
        (
            "batch_size: {type: int, low: 16, high: 64}",
            "batch_size: {type: int, low: 0, high: 64}",
            "'dqn' refuses {'batch_size': 0}",
        ),
        (
            "choices: [16, 32]}",
            "choices: [16, 32], low: 1}",
            "a categorical parameter takes only choices; low belong to float and int",
        ),
    ],
)
def test_search_block_errors_name_the_field_and_what_is_allowed(old, new, expected):
    assert old in BASE
    report = _errors(BASE.replace(old, new))
    assert expected in report, report
    assert "s.yaml:" in report


def test_pruning_needs_intermediate_evaluations_and_episodes_to_solve_a_threshold():
    report = _errors(BASE.replace("every: 300", "every: 0") + "  pruner: {kind: median}\n")
    assert "search.pruner: pruning needs intermediate evaluations" in report, report
    pendulum = BASE.replace("CartPole-v1", "Pendulum-v1").replace("preset: dqn", "preset: ddpg")
    pendulum = pendulum.replace("metric: utility", "metric: episodes_to_solve")
    pendulum = pendulum.replace("learning_rate:", "tau:")
    pendulum = pendulum.replace("    batch_size: {type: int, low: 16, high: 64}\n", "")
    pendulum = pendulum.replace("    hidden_layers: {type: int, low: 1, high: 2}\n", "")
    pendulum = pendulum.replace("    hidden_width: {type: categorical, choices: [16, 32]}\n", "")
    report = _errors(pendulum)
    assert "Pendulum-v1 has no reward_threshold; give the score to reach as threshold" in report


def test_pareto_may_be_left_out_only_with_a_search():
    loaded = load_study_text(BASE)
    assert loaded.study.pareto is None and "pareto" not in loaded.resolved()
    grid = BASE.split("search:")[0]
    assert "required key 'pareto' is missing" in _errors(grid)


def test_network_parameters_and_json_choices_become_overrides():
    loaded = load_study_text(BASE.replace("choices: [16, 32]", "choices: [16, 32]"))
    parameters = loaded.study.search.parameters
    overrides = overrides_of(
        {"learning_rate": 0.01, "batch_size": 20, "hidden_layers": 2, "hidden_width": 32},
        parameters,
    )
    assert overrides == {"learning_rate": 0.01, "batch_size": 20, "hidden_sizes": [32, 32]}


def test_episodes_to_solve_takes_the_masked_mean_over_runs_of_unequal_length():
    # Window 2, threshold 10. Run a: 0 0 20 20 (4 episodes); run b: 0 0 (2 episodes).
    # The masked mean is 0 0 20 20 (episodes 3 and 4 are a's alone), not 0 0 10 10: its
    # 2-episode means are 0, 10, 20, so it reaches 10 at episode 3, which is 3 - 2 = 1.
    value, solved = episodes_to_solve([[0, 0, 20, 20], [0, 0]], threshold=10, window=2)
    assert (value, solved) == (1.0, True)
    # Solved in the very first window: no episode before it.
    assert episodes_to_solve([[10, 10, 0]], threshold=10, window=2) == (0.0, True)
    # Never solved: the number of episodes, flagged unsolved; too few episodes for a window too.
    assert episodes_to_solve([[1, 2, 3], [1]], threshold=10, window=2) == (3.0, False)
    assert episodes_to_solve([[50]], threshold=10, window=2) == (1.0, False)
    # 54 episodes before the first 100-episode window that is all 500s; a window with any
    # earlier episode in it averages below 500.
    scores = np.r_[np.full(54, 20.0), np.full(100, 500.0)]
    assert episodes_to_solve([scores], threshold=500) == (54.0, True)
    # At 475, five episodes of 20 may share the window: (5 * 20 + 95 * 500) / 100 = 476.
    assert episodes_to_solve([scores], threshold=475) == (49.0, True)


def test_pruning_oracle_reports_the_seed_mean_and_prunes_a_trial_below_the_median(tmp_path):
    url = f"sqlite:///{tmp_path / 'search.sqlite3'}"
    study = optuna.create_study(study_name="s", storage=url, direction="maximize")
    finished = study.ask()
    for step, value in ((100, 10.0), (200, 30.0)):
        finished.report(value, step)
    study.tell(finished, 30.0)
    running = study.ask()
    search = load_study_text(BASE + "  pruner: {kind: median, startup_trials: 1}\n").study.search
    oracle = PruningOracle(url, "s", search.model_dump(mode="json", exclude_none=True), 100)
    # Seed 0 alone does not report the trial's value: its sibling may still come.
    assert oracle.report(running.number, 2, 0, 100, 30.0) is False
    stored = optuna.load_study(study_name="s", storage=url).trials[running.number]
    assert stored.intermediate_values == {}
    # With both seeds the mean (30 + 10) / 2 = 20 is reported; 20 >= the median 10 goes on.
    assert oracle.report(running.number, 2, 1, 100, 10.0) is False
    stored = optuna.load_study(study_name="s", storage=url).trials[running.number]
    assert stored.intermediate_values == {100: 20.0}
    # At step 200 the trial's best so far (20; Optuna's median rule compares the best) falls
    # below the finished trial's 30 there: pruned, and so for both seeds from now on.
    assert oracle.report(running.number, 2, 0, 200, 5.0) is False  # not reported yet
    assert oracle.report(running.number, 2, 1, 200, 5.0) is True
    assert oracle.report(running.number, 2, 0, 300, 99.0) is True


def test_the_importance_table_has_one_row_per_parameter_and_ranks_the_one_that_matters():
    """Three searched parameters, an objective that depends on the learning rate alone."""
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    study = optuna.create_study(sampler=optuna.samplers.RandomSampler(seed=0))
    for _ in range(30):
        trial = study.ask()
        rate = trial.suggest_float("learning_rate", 1e-5, 1e-2, log=True)
        trial.suggest_int("batch_size", 16, 256)
        trial.suggest_categorical("gamma", [0.9, 0.99])
        study.tell(trial, float(np.log10(rate)))
    table, note = parameter_importance(study)
    assert sorted(table["parameter"]) == ["batch_size", "gamma", "learning_rate"]
    assert table.iloc[0]["parameter"] == "learning_rate" and table.iloc[0]["importance"] > 0.8
    assert table["importance"].sum() == pytest.approx(1.0)
    assert "fANOVA" in note
    assert parameter_importance(optuna.create_study())[0] is None  # no trial: no table


def _trials(results: Path, name: str) -> list[dict]:
    frame = optuna.load_study(
        study_name=name, storage=f"sqlite:///{results / name / 'search.sqlite3'}"
    ).trials
    return [
        {"number": t.number, "state": t.state.name, "params": t.params, "value": t.value}
        for t in frame
    ]


def test_seeded_search_gives_equal_trials_on_the_local_pool_and_on_ray(tmp_path, capsys):
    outcomes = {}
    extra = "  pruner: {kind: median, startup_trials: 2}\n"  # the oracle runs, prunes nothing
    for backend in ("local", "ray"):
        path = _study(tmp_path, f"search-{backend}", extra=extra)
        assert run_study(path, backend=backend, workers=2, progress=False) == 0
        outcomes[backend] = _trials(tmp_path / "results", f"search-{backend}")
    assert outcomes["local"] == outcomes["ray"]
    assert [trial["state"] for trial in outcomes["local"]] == ["COMPLETE", "COMPLETE"]
    assert outcomes["local"][0]["params"] != outcomes["local"][1]["params"]
    root = tmp_path / "results" / "search-local"
    for name in ("trials.csv", "best.yaml", "best_set.txt", "importance.csv", "report.md"):
        assert (root / name).is_file(), name
    for figure in ("search_history", "search_parallel", "search_importance"):
        assert (root / "figures" / f"{figure}.png").stat().st_size > 10_000
    best = max(outcomes["local"], key=lambda trial: trial["value"])
    line = (root / "best_set.txt").read_text()
    assert f"--set learning_rate={json.dumps(best['params']['learning_rate'])}" in line
    assert f"--set batch_size={best['params']['batch_size']}" in line
    # The best study file is a valid study of its own, with no search block.
    best_study = load_study_text((root / "best.yaml").read_text())
    assert best_study.study.search is None
    overrides = best_study.study.agents[0].overrides
    assert overrides["hidden_sizes"] == [best["params"]["hidden_width"]] * int(
        best["params"]["hidden_layers"]
    )
    report = (root / "report.md").read_text()
    assert "## Best trial" in report and "## Parameter importance" in report


def _done(runs: Path) -> set[str]:
    if not runs.is_dir():
        return set()
    return {d.name for d in runs.iterdir() if (d / DONE_MARKER).is_file()}


def _told(storage: Path) -> int:
    if not storage.is_file():
        return 0
    try:
        with sqlite3.connect(storage, timeout=1) as connection:
            rows = connection.execute(
                "SELECT COUNT(*) FROM trials WHERE state = 'COMPLETE'"
            ).fetchone()
    except sqlite3.Error:
        return 0
    return int(rows[0])


def test_search_killed_midway_resumes_with_every_trial_done_exactly_once(tmp_path):
    path = _study(tmp_path, "killed", seeds="[0, 1]", trials=4)
    root = tmp_path / "results" / "killed"
    command = [sys.executable, "-m", "morl.cli", "study", str(path), "--no-progress"]
    command += ["--workers", "2"]
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    first = subprocess.Popen(
        command, cwd=tmp_path, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE
    )
    deadline = time.monotonic() + 180
    while _told(root / "search.sqlite3") < 1 and first.poll() is None:
        assert time.monotonic() < deadline, "no trial finished in time"
        time.sleep(0.05)
    first.send_signal(signal.SIGKILL)
    first.wait()
    assert first.returncode == -signal.SIGKILL, first.stderr.read().decode()
    before = _trials(tmp_path / "results", "killed")
    done_before = _done(root / "runs")
    assert 1 <= sum(t["state"] == "COMPLETE" for t in before) < 4, before
    kept = {run: (root / "runs" / run / DONE_MARKER).read_bytes() for run in done_before}

    second = subprocess.run(command, cwd=tmp_path, env=env, capture_output=True, text=True)
    assert second.returncode == 0, second.stderr
    after = _trials(tmp_path / "results", "killed")
    # Four trials, numbered once each, all complete with every parameter set; the ones told
    # before the kill unchanged, and those it left running finished with the parameters they
    # had been given (a kill in the middle of an ask leaves only some stored: the resumed
    # driver keeps those and samples the rest).
    assert [t["number"] for t in after] == [0, 1, 2, 3]
    assert all(t["state"] == "COMPLETE" for t in after), after
    names = {"learning_rate", "batch_size", "hidden_layers", "hidden_width"}
    assert all(set(t["params"]) == names for t in after), after
    for old in before:
        stored = after[old["number"]]["params"]
        assert {name: stored[name] for name in old["params"]} == old["params"]
        if old["state"] == "COMPLETE":
            assert after[old["number"]] == old
    # Every run once: the resumed driver trained only what was not done, and finished runs
    # were not touched.
    trained_now = [line.split()[2] for line in second.stdout.splitlines() if line.startswith("[")]
    assert len(trained_now) == len(set(trained_now))
    assert set(trained_now).isdisjoint(done_before)
    assert _done(root / "runs") == done_before | set(trained_now)
    study = optuna.load_study(study_name="killed", storage=f"sqlite:///{root / 'search.sqlite3'}")
    needed = {run for trial in study.trials for run in trial.user_attrs["run_ids"]}
    assert needed == _done(root / "runs")
    for run, marker in kept.items():
        assert (root / "runs" / run / DONE_MARKER).read_bytes() == marker

    # A changed search refuses to mix with the stored one, and says how to go on.
    changed = path.read_text().replace("high: 64", "high: 96")
    path.write_text(changed)
    third = subprocess.run(command, cwd=tmp_path, env=env, capture_output=True, text=True)
    assert third.returncode == 2
    assert "holds a search with other settings" in third.stderr and "--fresh" in third.stderr


def test_a_trial_with_a_pruned_run_is_told_pruned_and_one_with_a_failed_run_failed(tmp_path):
    from morl.study.backends import RunOutcome
    from morl.study.layout import ResultsLayout
    from morl.study.search import SearchScheduler, open_search

    path = _study(tmp_path, "told", seeds="[0, 1]", trials=3)
    loaded = load_study_text(path.read_text())
    layout = ResultsLayout(tmp_path / "results" / "told")
    study, storage = open_search(loaded, layout)
    scheduler = SearchScheduler(loaded, layout, study, storage)
    first, second = scheduler.next_task(), scheduler.next_task()
    assert first[0].seed == 0 and second[0].seed == 1  # trial 0's two runs
    scheduler.finished(
        first[0], RunOutcome(first[0].run_id, None, "pruned at step 300", None, 1.0, True, 300)
    )
    assert study.trials[0].state.name == "RUNNING"  # its other seed is still out
    scheduler.finished(
        second[0], RunOutcome(second[0].run_id, None, "pruned at step 600", None, 1.0, True, 600)
    )
    assert study.trials[0].state.name == "PRUNED"
    assert study.trials[0].user_attrs["pruned_at_step"] == 300
    third, fourth = scheduler.next_task(), scheduler.next_task()  # trial 1, asked now
    scheduler.finished(third[0], RunOutcome(third[0].run_id, None, "ValueError: boom"))
    scheduler.finished(
        fourth[0], RunOutcome(fourth[0].run_id, None, "pruned at step 300", None, 1.0, True, 300)
    )
    # A pruned sibling makes the trial pruned; errors alone fail it, with the error kept.
    assert study.trials[1].state.name == "PRUNED"
    for task in (scheduler.next_task(), scheduler.next_task()):
        scheduler.finished(task[0], RunOutcome(task[0].run_id, None, "ValueError: boom"))
    assert study.trials[2].state.name == "FAIL"
    assert study.trials[2].user_attrs["error"] == "ValueError: boom"
    assert scheduler.next_task() is None and len(study.trials) == 3
