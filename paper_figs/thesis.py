"""The thesis: BasicDQN, DQN, PDQN (and A2C, as a row) on the lander, under the standard weighting
(``gymnasium``) and the custom one (``thesis``: +-500 landing, +-50 leg-first), with the thesis's
settings (the DQN family's defaults: 64-64-32 leaky ReLU, Adam 1e-3, batch 64, replay from 100,
epsilon to 0.01 over 3,000 steps, an update every 4 steps, the target every 100, Huber loss).

Figures 4.1 to 4.6 (``out/thesis_fig4_{1..6}.png``): per-episode reward and loss of each agent
and weighting, the raw values faint and their running average over the seeds as a line with a
band (min to max over seeds). Figure 4.7 (``out/thesis_fig4_7.png``): PDQN on the custom
weighting over a longer run. ``out/thesis.json``: the numbers behind the thesis's four claims.
At the quick budget every name ends in ``-quick`` (``thesis_fig4_1-quick.png``, ...).

    .venv/bin/python paper_figs/thesis.py [--quick]
"""

from __future__ import annotations

import numpy as np
import pandas as pd
from common import (
    OUT,
    Budget,
    banded,
    final_evaluation,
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

from morl.runs import DEFAULT_METRICS_EVERY

FULL = Budget(seeds=(0, 1, 2), steps=150_000, quick=False)
QUICK = Budget(seeds=(0, 1), steps=30_000, quick=True)
LONG_STEPS = {False: 400_000, True: 60_000}  # figure 4.7's run
AGENTS = ("basic_dqn", "dqn", "pdqn", "a2c")  # a2c: the thesis's A2C setting, as a row
DQN_FAMILY = ("basic_dqn", "dqn", "pdqn")  # the agents of figures 4.1-4.6
WEIGHTINGS = ("gymnasium", "thesis")
FIGURES = {  # the thesis's figure numbers, in its order
    ("basic_dqn", "gymnasium"): "4_1",
    ("dqn", "gymnasium"): "4_2",
    ("pdqn", "gymnasium"): "4_3",
    ("basic_dqn", "thesis"): "4_4",
    ("dqn", "thesis"): "4_5",
    ("pdqn", "thesis"): "4_6",
    ("a2c", "gymnasium"): "a2c_gymnasium",  # not in the thesis's figures: drawn the same way
    ("a2c", "thesis"): "a2c_thesis",
}
SOLVED = 200.0  # Gymnasium's reward threshold of LunarLander: what "converges" is taken as
REWARD_WINDOW = 100  # episodes in the running average of the reward
LOSS_WINDOW = 20  # rows of metrics.csv in the running average of the loss


def study_text(
    name: str, agents: tuple[str, ...], weightings: tuple[str, ...], budget: Budget
) -> str:
    """The study file of one reproduction."""
    return study_file(
        "thesis.py",
        name,
        budget,
        [{"id": "morl/MOLunarLander-v0"}],
        [{"preset": agent} for agent in agents],
        scalarizers=tuple({"name": weighting} for weighting in weightings),
        pareto={"objectives": ["landing", "leg_first"], "reference": [-150, -1.5]},
    )


def draw(
    root, runs: pd.DataFrame, agent: str, weighting: str, path, budget: Budget, title: str
) -> None:
    """One thesis figure: reward per episode and loss per logged update, over the seeds."""
    plt = pyplot()
    chosen = runs[(runs["preset"] == agent) & (runs["scalarizer"] == weighting)]
    figure, (reward_axis, loss_axis) = plt.subplots(1, 2, figsize=(11, 4))
    rewards, reward_curves, losses, loss_curves = [], [], [], []
    for run_id in chosen["run_id"]:
        episodes = run_log(root, run_id, "episodes")["utility"].to_numpy()
        rewards.append(episodes)
        reward_curves.append(running_mean(episodes, REWARD_WINDOW))
        loss = run_log(root, run_id, "metrics")["loss"].dropna().to_numpy()
        losses.append(loss)
        loss_curves.append(running_mean(loss, LOSS_WINDOW))
    banded(reward_axis, reward_curves, "tab:blue", f"running mean of {REWARD_WINDOW}", rewards)
    banded(loss_axis, loss_curves, "tab:red", f"running mean of {LOSS_WINDOW}", losses)
    reward_axis.set(xlabel="episode", ylabel=f"episode reward ({weighting} weighting)")
    loss_name = "actor-critic loss" if agent == "a2c" else "TD loss (Huber)"
    loss_axis.set(
        xlabel=f"row of metrics.csv (every {DEFAULT_METRICS_EVERY} updates)", ylabel=loss_name
    )
    if agent in DQN_FAMILY:
        loss_axis.set_yscale("log")  # the actor-critic loss can be negative
    for axis in (reward_axis, loss_axis):
        axis.legend(loc="best", fontsize=8)
    figure.suptitle(
        f"{title}: {agent} on the lander, {weighting} weighting\n{budget.label}; band: min-max over seeds",
        fontsize=10,
    )
    figure.tight_layout()
    figure.savefig(path, dpi=130)
    plt.close(figure)


def landing_rate(final: dict) -> float:
    """Share of the final evaluation's episodes that landed (landing return +100)."""
    index = final["objectives"].index("landing")
    returns = np.asarray(final["returns"], dtype=np.float64)[:, index]
    return float((returns > 0).mean())


def main() -> None:
    budget = parse_budget(__doc__.splitlines()[0], FULL, QUICK)
    suffix = budget.suffix
    root, seconds = run_study_text(
        f"thesis{suffix}", study_text(f"thesis{suffix}", AGENTS, WEIGHTINGS, budget)
    )
    long_budget = Budget(budget.seeds, LONG_STEPS[budget.quick], budget.quick)
    long_root, long_seconds = run_study_text(
        f"thesis-pdqn-long{suffix}",
        study_text(f"thesis-pdqn-long{suffix}", ("pdqn",), ("thesis",), long_budget),
    )
    runs = finished_runs(root)
    for (agent, weighting), number in FIGURES.items():
        draw(
            root,
            runs,
            agent,
            weighting,
            OUT / f"thesis_fig{number}{suffix}.png",
            budget,
            f"Figure {number.replace('_', '.')}"
            if agent in DQN_FAMILY
            else "A2C (no thesis figure)",
        )
    long_runs = finished_runs(long_root)
    draw(
        long_root,
        long_runs,
        "pdqn",
        "thesis",
        OUT / f"thesis_fig4_7{suffix}.png",
        long_budget,
        "Figure 4.7",
    )

    def finals(agent: str, weighting: str, root_=root, runs_=runs) -> list[dict]:
        chosen = runs_[(runs_["preset"] == agent) & (runs_["scalarizer"] == weighting)]
        return [final_evaluation(root_, run_id) for run_id in chosen["run_id"]]

    numbers: dict = {"budget": budget.label, "wall_seconds": seconds + long_seconds, "agents": {}}
    for agent in AGENTS:
        entry = {}
        for weighting in WEIGHTINGS:
            results = finals(agent, weighting)
            chosen = runs[(runs["preset"] == agent) & (runs["scalarizer"] == weighting)]
            last = [
                run_log(root, run_id, "episodes")["utility"].to_numpy()[-REWARD_WINDOW:]
                for run_id in chosen["run_id"]
            ]
            entry[weighting] = {
                "final_gymnasium_score": median_spread(
                    [r["gymnasium_score_mean"] for r in results]
                ),
                "final_utility": median_spread([r["utility_mean"] for r in results]),
                "final_landing_rate": median_spread([landing_rate(r) for r in results]),
                "last_episodes_reward_std": median_spread([float(np.std(x)) for x in last]),
                "wall_seconds": run_wall_seconds(chosen),
            }
        numbers["agents"][agent] = entry
    scores = {
        a: numbers["agents"][a]["gymnasium"]["final_gymnasium_score"]["median"] for a in AGENTS
    }
    stability = {
        a: numbers["agents"][a]["gymnasium"]["last_episodes_reward_std"]["median"] for a in AGENTS
    }
    rates = {
        a: {w: numbers["agents"][a][w]["final_landing_rate"]["median"] for w in WEIGHTINGS}
        for a in AGENTS
    }
    standard = runs[runs["scalarizer"] == "gymnasium"]
    trained = {
        a: int(np.isfinite(standard[standard["preset"] == a]["solved_episode"]).sum())
        for a in AGENTS
    }
    long_last = np.concatenate(
        [
            run_log(long_root, run_id, "episodes")["utility"].to_numpy()[-REWARD_WINDOW:]
            for run_id in long_runs["run_id"]
        ]
    )
    numbers["long_wall_seconds"] = run_wall_seconds(long_runs)
    numbers["claims"] = {
        "only PDQN on the standard lander converges": {
            "measure": f"median final Gymnasium score >= {SOLVED:g} for pdqn only (beside: "
            f"seeds whose mean of {REWARD_WINDOW} training episodes reached {SOLVED:g})",
            "values": {"final score": scores, "seeds solved in training": trained},
            "holds": scores["pdqn"] >= SOLVED
            and all(scores[a] < SOLVED for a in AGENTS if a != "pdqn"),
        },
        "DQN is not much better than BasicDQN, though more stable": {
            "measure": "dqn's median final score less than 50 above basic_dqn's, and a smaller spread (std) of its last 100 training episode rewards",
            "values": {"final score": scores, "last-100 std": stability},
            "holds": scores["dqn"] - scores["basic_dqn"] < 50
            and stability["dqn"] < stability["basic_dqn"],
        },
        "the custom lander is harder": {
            "measure": "lower median final landing rate under the thesis weighting than under gymnasium, for every agent",
            "values": rates,
            "holds": all(rates[a]["thesis"] < rates[a]["gymnasium"] for a in AGENTS),
        },
        "PDQN on the custom lander at 4e5 steps reaches 600 or more, but also -200 or less": {
            # The thesis writes "600 or more, but also -200 or more"; read as episodes that
            # also fall to -200 or below, and "consistently" as at least a quarter at >= 600.
            "measure": f"share of the last {REWARD_WINDOW} training episodes (all seeds) with reward >= 600 (at least 0.25, for 'consistently') and <= -200 (any; the thesis's '-200 or more' read as '-200 or below'), at {LONG_STEPS[budget.quick]:,} steps",
            "values": {
                ">= 600": float((long_last >= 600).mean()),
                "<= -200": float((long_last <= -200).mean()),
            },
            "holds": bool((long_last >= 600).mean() >= 0.25 and (long_last <= -200).mean() > 0),
        },
    }
    write_numbers(f"thesis{suffix}", numbers)
    for claim, result in numbers["claims"].items():
        print(f"{'holds' if result['holds'] else 'does not hold'}: {claim} ({result['values']})")


if __name__ == "__main__":
    main()
