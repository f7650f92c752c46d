"""The thesis: BasicDQN, DQN, PDQN (and A2C, as a row) on the lander, under the standard weighting
(``gymnasium``) and the custom one (``thesis``: +-500 landing, +-50 leg-first), with the thesis's
settings: the ``basic_dqn``, ``dqn``, ``pdqn`` and ``a2c`` presets, which are its
ReinforcementLearning.jl agents (64-64-32 leaky ReLU, Glorot uniform, Adam 1e-3, batch 64,
replay from 100, epsilon 0.01 + 0.99 exp(-t / 3000), Huber loss; DQN and PDQN update every 4
steps and copy the target every 100, BasicDQN updates every step with no target and the
gradient through its bootstrap; PDQN's priorities are (Huber loss + 1e-10) ** 0.5, new ones at
100, drawn index by index, importance weights at a fixed beta of 0.5).
REPORT.md's settings table traces each to its line of the thesis.

Figures 4.1 to 4.6 (``out/thesis_fig4_{1..6}.png``), numbered as the thesis numbers them (001:281-305): 4.1
BasicDQN and 4.2 BasicDQN on the original and the custom lander, 4.3 and 4.4 DQN, 4.5 and 4.6
PDQN: per-episode reward and loss, the raw values faint and their running average over the
seeds as a line with a band (min to max over seeds). Figure 4.7 (``out/thesis_fig4_7.png``):
PDQN on the custom weighting over 4e5 steps. The A2C row runs in a study of its own
(``thesis-a2c``): the thesis stops it after 150,000 steps of its 16-env ``MultiThreadEnv``
(001:1027, 001:1081), 2.4M transitions. ``out/thesis.json``: the numbers behind the thesis's
claims. At the quick budget every name ends in ``-quick`` (``thesis_fig4_1-quick.png``, ...).

    .venv/bin/python paper_figs/thesis.py [--quick]
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import numpy as np
import pandas as pd
from common import (
    OUT,
    Budget,
    banded,
    final_evaluation,
    finished_runs,
    keep_runs,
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

from morl import scalarizers
from morl.runs import DEFAULT_METRICS_EVERY

FULL = Budget(seeds=(0, 1, 2), steps=150_000, quick=False)
QUICK = Budget(seeds=(0, 1), steps=30_000, quick=True)
LONG_STEPS = {False: 400_000, True: 60_000}  # figure 4.7's run
AGENTS = ("basic_dqn", "dqn", "pdqn", "a2c")  # a2c: the thesis's A2C setting, as a row
DQN_FAMILY = ("basic_dqn", "dqn", "pdqn")  # the agents of figures 4.1-4.6 and of the claims
A2C_ENVS = 16  # NENV of the thesis's A2C (001:1027)
EPISODES_CLAIMED = 2000  # "failing to converge after 2000 episodes" (001:37)
WEIGHTINGS = ("gymnasium", "thesis")
FIGURES = {  # the thesis's figure numbers, in its order (captions at 001:281-318)
    ("basic_dqn", "gymnasium"): "4_1",
    ("basic_dqn", "thesis"): "4_2",
    ("dqn", "gymnasium"): "4_3",
    ("dqn", "thesis"): "4_4",
    ("pdqn", "gymnasium"): "4_5",
    ("pdqn", "thesis"): "4_6",
    ("a2c", "gymnasium"): "a2c_gymnasium",  # not in the thesis's figures: drawn the same way
    ("a2c", "thesis"): "a2c_thesis",
}
# The thesis's claims (001:37, 001:307-313), by the names the report gives them.
ONLY_PDQN = "only PDQN on the standard lander converges"
DQN_NOT_MUCH_BETTER = "DQN is not much better than BasicDQN, though more stable"
CUSTOM_HARDER = "the custom lander is harder"
NO_CONVERGENCE_AT_2000 = "on the custom lander every DQN agent fails to converge after 2000 episodes, but finds a good solution"
PDQN_LONG = "PDQN on the custom lander at 4e5 steps reaches 600 or more, but also -200 or less"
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


def runs_of(tables: dict[str, tuple], agent: str, weighting: str) -> tuple:
    """The results folder and summary rows of ``agent``'s runs under ``weighting``."""
    root, runs = tables[agent]
    return root, runs[(runs["preset"] == agent) & (runs["scalarizer"] == weighting)]


def training_scores(log: pd.DataFrame) -> np.ndarray:
    """Each training episode's Gymnasium score: its vector return under the ``gymnasium``
    weighting (the training log holds the returns; the evaluations hold the score itself,
    which these weights give to float rounding)."""
    weights = scalarizers.get("gymnasium").weights
    returns = log[[column for column in log.columns if column.startswith("return_")]]
    returns = returns.to_numpy()  # in the env's reward order, as the weights are
    return returns @ np.asarray(weights, dtype=np.float64)


def mean_score_by_episode(log: pd.DataFrame, episodes: int) -> float:
    """A run's mean Gymnasium score over the 100 training episodes up to episode ``episodes``
    (or its last, if it has fewer): what "converged after 2000 episodes" reads."""
    scores = training_scores(log)[:episodes]
    return float(scores[-REWARD_WINDOW:].mean())


STUDIES = ("thesis", "thesis-a2c", "thesis-pdqn-long")  # the results folders, by suffix


def budgets(budget: Budget) -> dict[str, Budget]:
    """Each study's budget. The thesis's A2C steps a 16-env MultiThreadEnv for Conf.duration
    steps (001:1027, 001:1081): 16 transitions each, so its budget in transitions is 16 times
    the others'; figure 4.7's PDQN run is 4e5 steps (001:311)."""
    return {
        "thesis": budget,
        "thesis-a2c": Budget(budget.seeds, budget.steps * A2C_ENVS, budget.quick),
        "thesis-pdqn-long": Budget(budget.seeds, LONG_STEPS[budget.quick], budget.quick),
    }


def study_texts(budget: Budget) -> dict[str, str]:
    """The three study files, by study name (with the budget's suffix)."""
    chosen = budgets(budget)
    entries = {
        "thesis": (DQN_FAMILY, WEIGHTINGS),
        "thesis-a2c": (("a2c",), WEIGHTINGS),
        "thesis-pdqn-long": (("pdqn",), ("thesis",)),
    }
    return {
        study + budget.suffix: study_text(study + budget.suffix, *entries[study], chosen[study])
        for study in STUDIES
    }


def main() -> None:
    budget = parse_budget(__doc__.splitlines()[0], FULL, QUICK)
    roots, seconds = {}, 0.0
    for study, text in study_texts(budget).items():
        roots[study.removesuffix(budget.suffix)], took = run_study_text(study, text)
        seconds += took
    draw_figures(roots, budget)
    results = numbers(roots, budget)
    results["wall_seconds"] = seconds
    write_numbers(f"thesis{budget.suffix}", results)
    if not budget.quick:
        keep_runs(roots.values())
    for claim, result in results["claims"].items():
        print(f"{'holds' if result['holds'] else 'does not hold'}: {claim} ({result['values']})")


def report_numbers(rooted: Callable[[str], Path]) -> dict:
    """The published budget's numbers, from the folders ``rooted`` gives each study (the
    kept copies in git, for the test that recomputes REPORT.md)."""
    return numbers({study: rooted(study) for study in STUDIES}, FULL)


def tables_of(roots: dict) -> dict[str, tuple]:
    """Each agent's results folder and its finished runs' summary rows."""
    runs, a2c_runs = finished_runs(roots["thesis"]), finished_runs(roots["thesis-a2c"])
    return {agent: (roots["thesis"], runs) for agent in DQN_FAMILY} | {
        "a2c": (roots["thesis-a2c"], a2c_runs)
    }


def draw_figures(roots: dict, budget: Budget) -> None:
    """Figures 4.1 to 4.7 and the A2C rows' figures."""
    chosen, tables = budgets(budget), tables_of(roots)
    for (agent, weighting), number in FIGURES.items():
        agent_root, agent_runs = tables[agent]
        draw(
            agent_root,
            agent_runs,
            agent,
            weighting,
            OUT / f"thesis_fig{number}{budget.suffix}.png",
            chosen["thesis-a2c" if agent == "a2c" else "thesis"],
            f"Figure {number.replace('_', '.')}"
            if agent in DQN_FAMILY
            else "A2C (no thesis figure)",
        )
    long_root = roots["thesis-pdqn-long"]
    draw(
        long_root,
        finished_runs(long_root),
        "pdqn",
        "thesis",
        OUT / f"thesis_fig4_7{budget.suffix}.png",
        chosen["thesis-pdqn-long"],
        "Figure 4.7",
    )


def numbers(roots: dict, budget: Budget) -> dict:
    """Every number of the thesis's REPORT.md section, from the studies' run files alone (the
    results folders in ``roots``, or their kept copies in git)."""
    tables = tables_of(roots)
    results: dict = {
        "budget": budget.label,
        "a2c_budget": budgets(budget)["thesis-a2c"].label,
        "agents": {},
    }
    for agent in AGENTS:
        results["agents"][agent] = {
            weighting: group_numbers(*runs_of(tables, agent, weighting)) for weighting in WEIGHTINGS
        }
    long_root = roots["thesis-pdqn-long"]
    long_runs = finished_runs(long_root)
    results["long_wall_seconds"] = run_wall_seconds(long_runs)
    long_last = last_rewards(long_root, long_runs)
    dqn_runs = tables["dqn"][1]
    results["claims"] = claims(results["agents"], dqn_runs, long_last, LONG_STEPS[budget.quick])
    return results


def group_numbers(root: Path, chosen: pd.DataFrame) -> dict:
    """The numbers of one group of runs (an agent under one weighting, over its seeds) that
    the claims and the report read."""
    finals = [final_evaluation(root, run_id) for run_id in chosen["run_id"]]
    logs = [run_log(root, run_id, "episodes") for run_id in chosen["run_id"]]
    last = [log["utility"].to_numpy()[-REWARD_WINDOW:] for log in logs]
    return {
        "final_gymnasium_score": median_spread([r["gymnasium_score_mean"] for r in finals]),
        "final_utility": median_spread([r["utility_mean"] for r in finals]),
        "final_landing_rate": median_spread([landing_rate(r) for r in finals]),
        "last_episodes_reward_std": median_spread([float(np.std(x)) for x in last]),
        "training_episodes": median_spread([len(log) for log in logs]),
        "score_at_2000_episodes": median_spread(
            [mean_score_by_episode(log, EPISODES_CLAIMED) for log in logs]
        ),
        "wall_seconds": run_wall_seconds(chosen),
    }


def last_rewards(root: Path, runs: pd.DataFrame) -> np.ndarray:
    """The last 100 training episodes' rewards of every run in ``runs``, one array: what the
    claim about figure 4.7 counts."""
    return np.concatenate(
        [
            run_log(root, run_id, "episodes")["utility"].to_numpy()[-REWARD_WINDOW:]
            for run_id in runs["run_id"]
        ]
    )


def claims(agents: dict, runs: pd.DataFrame, long_last: np.ndarray, long_steps: int) -> dict:
    """The thesis's claims about its three DQN agents (001:37, 001:307-313), each with its
    measure, the values it rests on, and whether it holds here."""

    def each(name: str, weighting: str = "gymnasium") -> dict[str, float]:
        return {a: agents[a][weighting][name]["median"] for a in DQN_FAMILY}

    scores, stability = each("final_gymnasium_score"), each("last_episodes_reward_std")
    rates = {
        a: {w: agents[a][w]["final_landing_rate"]["median"] for w in WEIGHTINGS} for a in DQN_FAMILY
    }
    standard = runs[runs["scalarizer"] == "gymnasium"]
    trained = {
        a: int(np.isfinite(standard[standard["preset"] == a]["solved_episode"]).sum())
        for a in DQN_FAMILY
    }
    at_2000 = each("score_at_2000_episodes", "thesis")
    episodes = each("training_episodes", "thesis")
    custom_rates = {a: rates[a]["thesis"] for a in DQN_FAMILY}
    high, low = float((long_last >= 600).mean()), float((long_last <= -200).mean())
    return {
        ONLY_PDQN: {
            "measure": f"median final Gymnasium score >= {SOLVED:g} for pdqn only (beside: "
            f"seeds whose mean of {REWARD_WINDOW} training episodes reached {SOLVED:g})",
            "values": {"final score": scores, "seeds solved in training": trained},
            "holds": scores["pdqn"] >= SOLVED
            and all(scores[a] < SOLVED for a in DQN_FAMILY if a != "pdqn"),
        },
        DQN_NOT_MUCH_BETTER: {
            "measure": "dqn's median final score less than 50 above basic_dqn's, and a smaller spread (std) of its last 100 training episode rewards",
            "values": {"final score": scores, "last-100 std": stability},
            "holds": scores["dqn"] - scores["basic_dqn"] < 50
            and stability["dqn"] < stability["basic_dqn"],
        },
        CUSTOM_HARDER: {
            "measure": "lower median final landing rate under the thesis weighting than under gymnasium, for every DQN agent",
            "values": rates,
            "holds": all(rates[a]["thesis"] < rates[a]["gymnasium"] for a in DQN_FAMILY),
        },
        NO_CONVERGENCE_AT_2000: {
            # 001:37. "Converge" as for the standard lander: a mean Gymnasium score of 200 over
            # 100 training episodes; "a good solution": its final greedy policy lands.
            "measure": f"under the thesis weighting, each agent's median (over seeds) mean Gymnasium score of the {REWARD_WINDOW} training episodes up to episode {EPISODES_CLAIMED} (or the run's last) below {SOLVED:g}, and a median final landing rate above 0",
            "values": {
                f"mean score at episode {EPISODES_CLAIMED}": at_2000,
                "training episodes": episodes,
                "final landing rate": custom_rates,
            },
            # Runs whose episodes last longer than the thesis's end before episode 2000: then
            # the claim cannot be judged at its episode, and says so (None).
            "holds": all(at_2000[a] < SOLVED and custom_rates[a] > 0 for a in DQN_FAMILY)
            if all(episodes[a] >= EPISODES_CLAIMED for a in DQN_FAMILY)
            else None,
        },
        PDQN_LONG: {
            # The thesis writes "600 or more, but also -200 or more"; read as episodes that
            # also fall to -200 or below, and "consistently" as at least a quarter at >= 600.
            "measure": f"share of the last {REWARD_WINDOW} training episodes (all seeds) with reward >= 600 (at least 0.25, for 'consistently') and <= -200 (any; the thesis's '-200 or more' read as '-200 or below'), at {long_steps:,} steps",
            "values": {">= 600": high, "<= -200": low},
            "holds": bool(high >= 0.25 and low > 0),
        },
    }


if __name__ == "__main__":
    main()
