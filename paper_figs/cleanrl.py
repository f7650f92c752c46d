"""CleanRL's DQN and PPO tables on CartPole-v1, Acrobot-v1 and MountainCar-v0, at 500k steps.

DQN with CleanRL's ``dqn.py`` defaults as ``dqn`` overrides (a 120-84 ReLU network, Adam
2.5e-4, replay of 10k, batch 128, learning from 10k steps, a gradient step every 10, the target
copied every 500, epsilon linear from 1 to 0.05 over half the run, squared TD loss); PPO is
morl's ``ppo`` preset (CleanRL's ``ppo.py`` classic-control defaults) with CleanRL's Adam
epsilon 1e-5 and its value-loss weight: CleanRL halves the squared error before its
coefficient 0.5, so morl's ``value_coef`` is 0.25. One difference is left: CleanRL clips the
value loss (the larger of the clipped and unclipped errors), which morl's ``clip_range_value``
(stable-baselines3's form) does not do the same way, so it stays off. CleanRL reports the
training episodes' return; ours is given both ways: the mean of the last 100 training episodes
(CleanRL's kind of number) and the final greedy evaluation, each a median over seeds.

CleanRL's DDPG table, on MuJoCo tasks, is ``cleanrl_ddpg.py``'s (it needs the ``figs`` extra).

    .venv/bin/python paper_figs/cleanrl.py [--quick]
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

from common import (
    OUT,
    Budget,
    final_mean,
    finished_runs,
    finished_so_far,
    keep_runs,
    last_episodes,
    median_spread,
    parse_budget,
    pyplot,
    run_study_text,
    run_wall_seconds,
    study_file,
    training_panel,
    write_numbers,
)

FULL = Budget(seeds=(0, 1, 2), steps=500_000, quick=False)
QUICK = Budget(seeds=(0, 1), steps=60_000, quick=True)
ENVS = ("CartPole-v1", "Acrobot-v1", "MountainCar-v0")
DQN_SETTINGS = {
    "hidden_sizes": [120, 84],
    "leaky_relu_slope": 0.0,
    "learning_rate": 2.5e-4,
    "buffer_size": 10_000,
    "batch_size": 128,
    "learning_starts": 10_000,
    "train_every": 10,
    "gradient_steps": 1,
    "target_update_every": 500,
    "epsilon_start": 1.0,
    "epsilon_end": 0.05,
    "epsilon_schedule": "linear",
    "loss": "mse",
    # dqn.py stores terminations, not truncations, as its replay's dones: a time limit is
    # bootstrapped (the dqn preset's thesis setting learns it as terminal instead).
    "bootstrap_truncated": True,
}
AGENTS = {"cleanrl-dqn": "tab:blue", "cleanrl-ppo": "tab:orange"}  # label: colour
WINDOW = 100  # training episodes in ours beside CleanRL's number
PPO_SETTINGS = {"adam_eps": 1e-5, "value_coef": 0.25}
# Where each published row comes from: the PPO table is in seed 004 (lines 120-122); the DQN
# table is not in the seeds but on CleanRL's DQN documentation page (dqn.py's results).
SOURCES = {
    "cleanrl-dqn": "CleanRL's DQN documentation, dqn.py's results table (not in the seeds)",
    "cleanrl-ppo": "seed 004:120-122",
}
PUBLISHED = {  # CleanRL's reported episodic returns at 500k steps (mean +- std over seeds)
    ("cleanrl-dqn", "CartPole-v1"): (488.69, 16.11),
    ("cleanrl-dqn", "Acrobot-v1"): (-91.54, 7.20),
    ("cleanrl-dqn", "MountainCar-v0"): (-194.95, 8.48),
    ("cleanrl-ppo", "CartPole-v1"): (488.75, 18.40),
    ("cleanrl-ppo", "Acrobot-v1"): (-82.48, 5.93),
    ("cleanrl-ppo", "MountainCar-v0"): (-200.0, 0.0),
}


def study_text(name: str, budget: Budget) -> str:
    """Both agents on the three envs as one study file."""
    settings = dict(DQN_SETTINGS, epsilon_decay_steps=budget.steps // 2)
    agents = [
        {"preset": "dqn", "label": "cleanrl-dqn", "overrides": settings},
        {"preset": "ppo", "label": "cleanrl-ppo", "overrides": PPO_SETTINGS},
    ]
    return study_file("cleanrl.py", name, budget, [{"id": env} for env in ENVS], agents)


def compare(
    name: str,
    budget: Budget,
    study: str,
    envs: tuple[str, ...],
    agents: dict[str, str],
    published: dict[tuple[str, str], tuple[float, float]],
    window: int,
    sources: dict[str, str],
    checkpoint_every: int | None = None,
) -> None:
    """Run the study file ``study`` and set each (agent, env) beside CleanRL's published
    training return (``published``: mean and std over seeds): a figure, one panel per env
    (``agents`` maps each label to its colour), and ``out/<name>.json`` (``table_numbers``;
    ``sources`` says where each agent's published numbers come from).
    ``checkpoint_every``: the study's mid-run checkpoints (``morl study --checkpoint-every``).
    With ``budget.finished_only`` nothing is trained: the runs finished so far are reported,
    and the numbers say how many there are."""
    if budget.finished_only:
        root, seconds = finished_so_far(name, study), None
    else:
        root, seconds = run_study_text(name, study, checkpoint_every)
    draw_table(root, budget, envs, agents, published, window, OUT / f"{name}.png")
    results = table_numbers(root, budget, envs, agents, published, window, sources)
    results["wall_seconds"] = seconds
    write_numbers(name, results)
    if not budget.quick:
        keep_runs([root])
    for row in results["rows"]:
        print(row["agent"], row["env"], row["published"], row["training_return"])


def _chosen(runs, env: str, agent: str):
    return runs[(runs["env"] == env) & (runs["agent"] == agent)]


def draw_table(root, budget: Budget, envs, agents, published, window: int, path) -> None:
    """One panel per env: each agent's training return beside CleanRL's."""
    plt = pyplot()
    runs = finished_runs(root)
    figure, axes = plt.subplots(1, len(envs), figsize=(max(5 * len(envs), 6.5), 4.2), squeeze=False)
    for axis, env in zip(axes[0], envs, strict=True):
        for agent, color in agents.items():
            chosen = _chosen(runs, env, agent)
            if chosen.empty:  # only with --finished-only: no run of this pair has finished
                axis.text(
                    0.5, 0.5, f"{agent}: no finished run yet", ha="center", transform=axis.transAxes
                )
                continue
            # CleanRL's number is a training-episode return, so ours is drawn the same way.
            training_panel(axis, root, chosen["run_id"], budget.steps, window, color, agent)
            mean, _ = published[(agent, env)]
            axis.axhline(mean, color=color, linestyle=":", label=f"CleanRL {agent[8:]} (training)")
        axis.set(
            title=env,
            xlabel="environment step",
            ylabel="return (median of seeds; band: min-max)",
        )
        if axis.get_legend_handles_labels()[0]:
            axis.legend(fontsize=7)
    names = " and ".join(agent[8:].upper() for agent in agents)
    figure.suptitle(f"CleanRL's {names} settings in morl\n{budget.label}", fontsize=10)
    figure.tight_layout()
    figure.savefig(path, dpi=130)
    plt.close(figure)


def table_numbers(root, budget: Budget, envs, agents, published, window: int, sources) -> dict:
    """Every number of the table's REPORT.md section, from the study's run files alone: ours
    as the mean of the last ``window`` training episodes (CleanRL's kind of number) and as the
    final greedy evaluation, each a median over seeds."""
    runs = finished_runs(root)
    rows = []
    for env in envs:
        for agent in agents:
            chosen = _chosen(runs, env, agent)
            if chosen.empty:
                continue
            last = [
                float(last_episodes(root, run_id, "return_reward", window).mean())
                for run_id in chosen["run_id"]
            ]
            finals = [final_mean(root, run_id) for run_id in chosen["run_id"]]
            mean, spread = published[(agent, env)]
            rows.append(
                {
                    "agent": agent,
                    "env": env,
                    "published": mean,
                    "published_std": spread,
                    "source": sources[agent],
                    "last_training_episodes": window,
                    "training_return": median_spread(last),
                    "final_evaluation": median_spread(finals),
                    "wall_seconds": run_wall_seconds(chosen),
                }
            )
    planned = len(budget.seeds) * len(envs) * len(agents)
    return {
        "budget": budget.label,
        "rows": rows,
        "runs": {"finished": len(runs), "planned": planned},
    }


def report_numbers(rooted: Callable[[str], Path]) -> dict:
    """The published budget's numbers, from the folder ``rooted`` gives the study."""
    return table_numbers(rooted("cleanrl"), FULL, ENVS, AGENTS, PUBLISHED, WINDOW, SOURCES)


def main() -> None:
    budget = parse_budget(__doc__.splitlines()[0], FULL, QUICK)
    name = "cleanrl" + budget.suffix
    compare(name, budget, study_text(name, budget), ENVS, AGENTS, PUBLISHED, WINDOW, SOURCES)


if __name__ == "__main__":
    main()
