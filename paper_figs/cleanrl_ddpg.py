"""CleanRL's DDPG table on MuJoCo: HalfCheetah-v4, Walker2d-v4 and Hopper-v4, at 1M steps.

morl's ``ddpg`` preset holds CleanRL's ``ddpg_continuous_action.py`` defaults (256-256 ReLU
actor and critic, Adam 3e-4 for both, batch 256, tau 0.005, Gaussian exploration noise 0.1,
replay of 1M, 25k random warm-up steps, the actor updated every 2 critic steps, gamma 0.99).
CleanRL reports the training episodes' return (3 seeds, mean +- std); ours is given both ways:
the mean of the last 10 training episodes (up to 10k steps, CleanRL's kind of number) and the final
greedy evaluation, each a median over seeds.

The MuJoCo envs need the ``figs`` extra (``pip install -e '.[figs]'``; ``make figs`` installs
it). At the published budget the nine runs take about 85 minutes each here, two side by side
(about 200 steps/s each on 2026-12-21 with the numpy step; the DDPG update is compute-bound at
these sizes, see ``benchmarks/RESULTS.md``, "DDPG and TD3"), so 6 to 7 hours on 2 cores, longer
than one sitting. Finished runs are kept in git (``paper_figs/README.md``), so a later call
trains only the rest; each run also checkpoints every 50k steps (``morl study
--checkpoint-every``), so a killed study goes on from the runs' last checkpoints on the same
machine, not from their starts (a resumed run starts fresh env episodes there, recorded in its
run.json). The quick budget (30k steps, of which the preset's first 25k are random warm-up)
only shows that the pipeline runs. ``--finished-only`` trains nothing and writes the table and
figure from the runs finished so far (REPORT.md says how many, and keeps the script in its list
of those not run to the end).

    .venv/bin/python paper_figs/cleanrl_ddpg.py [--quick] [--finished-only]
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

from cleanrl import compare, table_numbers
from common import (
    Budget,
    parse_budget,
    study_file,
)

FULL = Budget(seeds=(0, 1, 2), steps=1_000_000, quick=False)
QUICK = Budget(seeds=(0,), steps=30_000, quick=True)
ENVS = {False: ("HalfCheetah-v4", "Walker2d-v4", "Hopper-v4"), True: ("HalfCheetah-v4",)}
CHECKPOINT_EVERY = 50_000  # steps between a run's checkpoints at the published budget
LAST_EPISODES = 10  # training episodes in ours beside CleanRL's number (1,000 steps each at most)
# Seed 004 is CleanRL's DDPG page without its results table (it shows PPO's): the numbers
# below are from that table on CleanRL's DDPG documentation page, not from the seeds.
SOURCE = "CleanRL's DDPG documentation, ddpg_continuous_action.py's results table (not in seed 004)"
PUBLISHED = {  # CleanRL's DDPG docs, ddpg_continuous_action.py, 3 seeds (mean +- std)
    "HalfCheetah-v4": (10374.07, 157.37),
    "Walker2d-v4": (1240.16, 390.10),
    "Hopper-v4": (1576.78, 818.98),
}


def study_text(name: str, envs: tuple[str, ...], budget: Budget) -> str:
    """The ``ddpg`` preset on the envs as one study file."""
    return study_file(
        "cleanrl_ddpg.py",
        name,
        budget,
        [{"id": env} for env in envs],
        # The numpy step trains these 256-256 nets faster than torch on a CPU (on HalfCheetah
        # on 2026-12-21, 3.5 against 5.0 ms a step); the backend changes no result and no
        # run id (an execution-only setting).
        [{"preset": "ddpg", "label": "cleanrl-ddpg", "overrides": {"backend": "numpy"}}],
        pareto={"reference": [-10000]},
    )


COLORS = {"cleanrl-ddpg": "tab:green"}
SOURCES = {"cleanrl-ddpg": SOURCE}
PUBLISHED_ROWS = {("cleanrl-ddpg", env): value for env, value in PUBLISHED.items()}


def report_numbers(rooted: Callable[[str], Path]) -> dict:
    """The published budget's numbers, from the folder ``rooted`` gives the study."""
    envs = ENVS[False]
    return table_numbers(
        rooted("cleanrl_ddpg"), FULL, envs, COLORS, PUBLISHED_ROWS, LAST_EPISODES, SOURCES
    )


def main() -> None:
    budget = parse_budget(__doc__.splitlines()[0], FULL, QUICK, offer_finished_only=True)
    envs = ENVS[budget.quick]
    name = "cleanrl_ddpg" + budget.suffix
    study = study_text(name, envs, budget)
    every = None if budget.quick else CHECKPOINT_EVERY
    compare(name, budget, study, envs, COLORS, PUBLISHED_ROWS, LAST_EPISODES, SOURCES, every)


if __name__ == "__main__":
    main()
