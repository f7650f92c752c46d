"""The TF-Agents DQN tutorial on CartPole: its settings as morl ``dqn`` overrides, the average
return over 10 greedy episodes every 1,000 steps beside a random policy's.

The tutorial's settings: CartPole-v0 (episodes of at most 200 steps), a 100-50 ReLU network,
Adam 1e-3, batch 64, 100 initial random steps, one collect step and one gradient step per
iteration, 10k iterations, squared TD loss, and TF-Agents' DqnAgent defaults for what it leaves
unset (epsilon-greedy 0.1, the target network updated every step, gamma 1). Its published
plot rises to the maximum of 200 within the 10k iterations.

    .venv/bin/python paper_figs/tutorial.py [--quick]
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import numpy as np
import pandas as pd
from common import (
    OUT,
    SUMMARY,
    Budget,
    evaluation_curves,
    final_mean,
    finished_runs,
    keep_runs,
    median_spread,
    parse_budget,
    pyplot,
    run_study_text,
    run_wall_seconds,
    study_file,
    write_numbers,
)

FULL = Budget(seeds=(0, 1, 2, 3, 4), steps=10_000, quick=False)
QUICK = Budget(seeds=(0, 1), steps=10_000, quick=True)
SETTINGS = {
    "hidden_sizes": [100, 50],
    "leaky_relu_slope": 0.0,  # ReLU
    "learning_rate": 1.0e-3,
    "batch_size": 64,
    "learning_starts": 100,
    "random_steps": 100,  # the tutorial's initial collect, with a random policy
    "train_every": 1,
    "gradient_steps": 1,
    "target_update_every": 1,
    "gamma": 1.0,
    "loss": "mse",
    "epsilon_start": 0.1,
    "epsilon_end": 0.1,
    "buffer_size": 100_000,
    # TF-Agents' TimeLimit wrapper ends an episode at CartPole-v0's 200 steps as a LAST step
    # that keeps its discount, so the target bootstraps there (the dqn preset's thesis setting
    # learns a time limit as terminal instead).
    "bootstrap_truncated": True,
}
PUBLISHED = 200.0  # the top of the tutorial's average-return plot, CartPole-v0's maximum


def study_text(name: str, budget: Budget) -> str:
    """The tutorial as a study file."""
    agent = {"preset": "dqn", "label": "tf-agents-tutorial", "overrides": SETTINGS}
    return study_file(
        "tutorial.py",
        name,
        budget,
        [{"id": "CartPole-v0"}],
        [agent],
        evaluation_every=1000,
        pareto={"reference": [0]},
    )


def main() -> None:
    budget = parse_budget(__doc__.splitlines()[0], FULL, QUICK)
    name = "tutorial" + budget.suffix
    root, seconds = run_study_text(name, study_text(name, budget))
    draw(root, budget, OUT / f"{name}.png")
    results = numbers(root, budget)
    results["wall_seconds"] = seconds
    write_numbers(name, results)
    if not budget.quick:
        keep_runs([root])
    print(results)


def report_numbers(rooted: Callable[[str], Path]) -> dict:
    """The published budget's numbers, from the folder ``rooted`` gives the study."""
    return numbers(rooted("tutorial"), FULL)


def random_return(root) -> float:
    """The random policy's average return, from the study's summary."""
    summary = pd.read_parquet(root / SUMMARY)
    return float(summary.loc[summary["agent"] == "random", "mean_reward"].iloc[0])


def draw(root, budget: Budget, path) -> None:
    """The tutorial's figure: each seed's average return beside the random policy's."""
    plt = pyplot()
    table = evaluation_curves(root, finished_runs(root)["run_id"])
    figure, axis = plt.subplots(figsize=(6, 4))
    for column in table.columns:
        axis.plot(table.index, table[column], color="tab:blue", alpha=0.25, linewidth=0.8)
    axis.plot(
        table.index, table.median(axis=1), color="tab:blue", label="morl dqn, median of seeds"
    )
    axis.axhline(random_return(root), color="0.4", linestyle="--", label="random policy")
    axis.axhline(PUBLISHED, color="tab:green", linestyle=":", label="the tutorial's plateau (200)")
    axis.set(xlabel="iteration (environment step)", ylabel="average return (10 episodes)")
    axis.set_title(f"TF-Agents DQN tutorial, CartPole-v0\n{budget.label}", fontsize=10)
    axis.legend(fontsize=8)
    figure.tight_layout()
    figure.savefig(path, dpi=130)
    plt.close(figure)


def numbers(root, budget: Budget) -> dict:
    """Every number of the tutorial's REPORT.md section, from the study's run files alone."""
    runs = finished_runs(root)
    table = evaluation_curves(root, runs["run_id"])
    finals = [final_mean(root, run_id) for run_id in runs["run_id"]]
    return {
        "budget": budget.label,
        "run_wall_seconds": run_wall_seconds(runs),
        "published": PUBLISHED,
        "final_average_return": median_spread(finals),
        "best_average_return": median_spread(list(table.max(axis=0))),
        "random_average_return": random_return(root),
        "first_step_at_published": {
            str(column): (
                float(table.index[np.argmax(table[column].to_numpy() >= PUBLISHED)])
                if (table[column] >= PUBLISHED).any()
                else None
            )
            for column in table.columns
        },
    }


if __name__ == "__main__":
    main()
