"""The README's CartPole training command, run as written (at its stated budget), learns.

The command is read from README.md itself, so the example and its check cannot drift apart.
Its earlier form (the dqn preset, one gradient step per 4 transitions, learning rate 5e-4)
ended at a greedy reward of 9.3 with mean Q-values of 2.5 million, where no true value can
exceed 1 / (1 - gamma) = 100 (benchmarks/RESULTS.md, "CartPole DQN: why the README example
diverged").
"""

import csv
import json
import re
import shlex
import statistics

from repo_paths import README

from morl.cli import main
from morl.evaluate import evaluate_policy

SEEDS = (0, 1, 2)


def readme_cartpole_commands() -> list[list[str]]:
    """Each distinct ``morl train --env CartPole-v1`` command of the README (its arguments
    after ``morl``), without ``--out``, ``--overwrite`` and ``--resume``, which only say where
    the run goes."""
    text = README.read_text(encoding="utf-8").replace("\\\n", " ")
    commands: list[list[str]] = []
    for line in text.splitlines():
        match = re.match(r"\s*(?:\.venv/bin/)?morl (train --env CartPole-v1 .*)", line)
        if match is None:
            continue
        words = shlex.split(match.group(1), comments=True)
        argv: list[str] = []
        skip = False
        for word in words:
            if skip:
                skip = False
            elif word == "--out":
                skip = True
            elif word not in ("--overwrite", "--resume"):
                argv.append(word)
        if argv not in commands:
            commands.append(argv)
    return commands


def test_the_readme_shows_the_cartpole_command():
    commands = readme_cartpole_commands()
    assert commands, "README.md has no 'morl train --env CartPole-v1' command"
    for argv in commands:
        assert "--seed" not in argv  # the seeds below are the README's default (0) and two more


def test_readme_cartpole_command_learns_without_diverging(tmp_path):
    random_mean = evaluate_policy("CartPole-v1", {}, None, 20, seed=0).mean()
    assert 15 < random_mean < 30
    for k, argv in enumerate(readme_cartpole_commands()):
        finals = []
        for seed in SEEDS:
            out = tmp_path / f"command{k}-seed{seed}"
            status = main([*argv, "--seed", str(seed), "--out", str(out), "--no-progress"])
            assert status == 0
            final = json.loads((out / "final_evaluation.json").read_text())
            finals.append(final["utility_mean"])
            gamma = json.loads((out / "run.json").read_text())["agent_hyperparameters"]["gamma"]
            with (out / "metrics.csv").open(newline="") as handle:
                q_means = [float(row["q_mean"]) for row in csv.DictReader(handle)]
            # A reward of 1 per step bounds every true value by 1 / (1 - gamma); the replayed
            # batch's mean Q above it is the divergence the earlier example showed.
            assert q_means and max(q_means) < 1.0 / (1.0 - gamma), (argv, seed, max(q_means))
        # Learning: the median final greedy evaluation (not the best one) over the seeds is
        # at least ten times random play's.
        assert statistics.median(finals) > 10 * random_mean, (argv, finals)
