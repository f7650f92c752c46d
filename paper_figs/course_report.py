"""The course report: DQN with prioritized replay and a target network, and actor-critic
(one-step, n-step, full return), counted in episodes to solve.

- CartPole-v1, the tutorial setting (batch 64, epsilon x0.995 per episode, gamma 0.99, lr 5e-4,
  2 x 64, the target copied every 20 steps, no PER): the report needed 685 episodes;
- CartPole-v1, its tuned setting (batch 183, epsilon x0.946 per episode, gamma 0.8241, lr 8.6e-5,
  4 x 90, the target every 28 steps, PER alpha 0.308): 54 episodes;
- Acrobot-v1 with the tutorial setting: 154 episodes;
- MountainCar-v0 with the report's state discretisation (``morl/MountainCarDiscretised-v0``,
  500 steps) and PER: about -400, beside the undiscretised env with the same 500-step limit;
- the one-step / n-step / full-return actor-critic presets on CartPole-v1.

Where the report is silent, the tutorial's choices fill in (ReLU, epsilon from 1 to 0.01, a
gradient step every 4 transitions, replay of 100k from the first batch), and "solved" is
Gymnasium's reward threshold (CartPole-v1 475, Acrobot-v1 -100) over 100 training episodes.
Episodes to solve are counted as the report counts them (``morl.pareto.episodes_to_solve``):
on the seeds' mean curve (a masked mean where runs have different numbers of episodes), the
first episode at which the mean of the last 100 reaches the threshold, minus 100; each seed's
own count is given beside it.

    .venv/bin/python paper_figs/course_report.py [--quick]
"""

from __future__ import annotations

import numpy as np
from common import (
    OUT,
    Budget,
    banded,
    final_mean,
    finished_runs,
    median_spread,
    parse_budget,
    pyplot,
    run_log,
    run_study_text,
    run_wall_seconds,
    running_mean,
    study_file,
    write_numbers,
)

from morl.pareto import SOLVED_WINDOW, episodes_to_solve

FULL = Budget(seeds=(0, 1, 2), steps=300_000, quick=False)
QUICK = Budget(seeds=(0, 1), steps=30_000, quick=True)
TUTORIAL = {
    "hidden_sizes": [64, 64],
    "leaky_relu_slope": 0.0,
    "learning_rate": 5.0e-4,
    "batch_size": 64,
    "gamma": 0.99,
    "learning_starts": 64,
    "buffer_size": 100_000,
    "train_every": 4,
    "target_update_every": 20,
    "epsilon_schedule": "per_episode",
    "epsilon_start": 1.0,
    "epsilon_end": 0.01,
    "epsilon_decay": 0.995,
}
TUNED = dict(
    TUTORIAL,
    hidden_sizes=[90, 90, 90, 90],
    learning_rate=8.6e-5,
    batch_size=183,
    learning_starts=183,
    gamma=0.8241,
    target_update_every=28,
    epsilon_decay=0.946,
    priority_alpha=0.308,
)
# The report does not say what its target period of 20 counts. As environment steps (above)
# the target is copied every 5 gradient steps, close to no target network at all. The common
# PyTorch DQN tutorial with the same batch, learning rate, network and epsilon decay blends the
# target in softly instead (tau 1e-3 after each gradient step, one every 4 steps): this row
# tries that reading beside the report's.
TUTORIAL_SOFT = dict(TUTORIAL, target_update_every=4, tau=1e-3)
# (label, preset, settings, env, published episodes to solve or final return)
ENTRIES = (
    ("tutorial", "dqn", TUTORIAL, "CartPole-v1", {"episodes_to_solve": 685}),
    ("tutorial-soft-target", "dqn", TUTORIAL_SOFT, "CartPole-v1", {"episodes_to_solve": 685}),
    ("tuned", "pdqn", TUNED, "CartPole-v1", {"episodes_to_solve": 54}),
    ("tutorial", "dqn", TUTORIAL, "Acrobot-v1", {"episodes_to_solve": 154}),
    ("tutorial-per", "pdqn", TUTORIAL, "morl/MountainCarDiscretised-v0", {"final_return": -400}),
    ("tutorial-per", "pdqn", TUTORIAL, "MountainCar-v0", {}),
    ("ac_one_step", "ac_one_step", {}, "CartPole-v1", {}),
    ("ac_n_step", "ac_n_step", {}, "CartPole-v1", {}),
    ("ac_full_return", "ac_full_return", {}, "CartPole-v1", {}),
)


CARTPOLE_V0_THRESHOLD = 195.0
# The undiscretised baseline gets the discretised env's 500-step limit, so the two differ only
# in the observation.
ENV_KWARGS = {"MountainCar-v0": {"max_episode_steps": 500}}


def study_text(name: str, env: str, entries: list[tuple], budget: Budget) -> str:
    """One env's entries as a study file."""
    agents = [
        {"preset": preset, "label": label, "overrides": settings}
        for label, preset, settings, _, _ in entries
    ]
    kwargs = {"kwargs": ENV_KWARGS[env]} if env in ENV_KWARGS else {}
    return study_file("course_report.py", name, budget, [{"id": env, **kwargs}], agents)


def draw(panels: list[tuple[str, float, dict[str, list[np.ndarray]]]], budget: Budget) -> None:
    """One panel per env: each setting's training-episode return as the running mean of the
    solving window (``panels``: env, threshold, and each setting's curves over its seeds), the
    median over seeds in a min-max band, and the threshold."""
    plt = pyplot()
    figure, axes = plt.subplots(1, len(panels), figsize=(4.6 * len(panels), 3.8), squeeze=False)
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for axis, (env, threshold, by_label) in zip(axes[0], panels, strict=True):
        for color, (label, curves) in zip(colors, by_label.items(), strict=False):
            banded(axis, curves, color, label, first=1)  # episode 1 on (a log axis)
        axis.axhline(threshold, color="0.3", linestyle=":", label=f"solved ({threshold:g})")
        # Log episodes: a collapsed setting's thousands of short episodes beside a learning
        # one's hundreds.
        axis.set(title=env, xlabel="training episode (log scale)", xscale="log")
        axis.set_ylabel(f"return, running mean of {SOLVED_WINDOW} episodes")
        axis.legend(fontsize=7)
    figure.suptitle(
        f"The course report's settings in morl ({budget.label}); band: min-max over seeds",
        fontsize=10,
    )
    figure.tight_layout()
    figure.savefig(OUT / f"course_report{budget.suffix}.png", dpi=130)
    plt.close(figure)


def main() -> None:
    budget = parse_budget(__doc__.splitlines()[0], FULL, QUICK)
    suffix = budget.suffix
    rows, seconds, panels = [], 0.0, []
    envs = dict.fromkeys(entry[3] for entry in ENTRIES)
    for env in envs:
        entries = [entry for entry in ENTRIES if entry[3] == env]
        name = "course-" + env.split("/")[-1].lower().replace("-v", "v") + suffix
        root, wall = run_study_text(name, study_text(name, env, entries, budget))
        seconds += wall
        runs = finished_runs(root)
        threshold = float(runs["reward_threshold"].dropna().iloc[0])  # the env's, as resolved
        panels.append((env, threshold, {}))
        for label, preset, _, _, published in entries:
            chosen = runs[runs["agent"] == label]
            solved = chosen["episodes_to_solve"].to_numpy(dtype=float)
            scores = [
                run_log(root, run_id, "episodes")["utility"].to_numpy()
                for run_id in chosen["run_id"]
            ]
            curves = [running_mean(score, SOLVED_WINDOW) for score in scores]
            panels[-1][2][label] = curves
            over_seeds, over_seeds_solved = episodes_to_solve(scores, threshold)
            at_195 = (
                episodes_to_solve(scores, CARTPOLE_V0_THRESHOLD)
                if env == "CartPole-v1"
                else (None, False)
            )
            finals = [final_mean(root, run_id) for run_id in chosen["run_id"]]
            rows.append(
                {
                    "setting": label,
                    "preset": preset,
                    "env": env,
                    "published": published,
                    "threshold": threshold,
                    # The report's measure, on the seeds' mean curve; a lower bound (the run's
                    # episode count) where that curve never reaches the threshold.
                    "episodes_to_solve_mean_curve": over_seeds,
                    "mean_curve_solved": over_seeds_solved,
                    "episodes_to_solve_per_seed": [
                        None if np.isnan(x) else float(x) for x in solved
                    ],
                    # How close the unsolved get: each seed's best mean of 100 episodes.
                    "best_window_mean": median_spread(
                        [
                            float(curve[SOLVED_WINDOW - 1 :].max())
                            if len(curve) >= SOLVED_WINDOW
                            else float("nan")
                            for curve in curves
                        ]
                    ),
                    # CartPole-v0's threshold (195 over 100 episodes), for a report that may
                    # have counted with it: its own threshold is not stated.
                    "episodes_to_195": at_195[0] if at_195[1] else None,
                    "final_evaluation": median_spread(finals),
                    "wall_seconds": run_wall_seconds(chosen),
                }
            )
    draw(panels, budget)
    write_numbers(
        "course_report" + suffix, {"budget": budget.label, "wall_seconds": seconds, "rows": rows}
    )
    for row in rows:
        print(row["setting"], row["env"], row["published"], row["episodes_to_solve_mean_curve"])


if __name__ == "__main__":
    main()
