"""Where a study's time goes: one population and one solo run of a study file, as its workers
train them, part by part.

Loads the study, plans its tasks as ``--population auto`` does for ``--workers`` workers, and
trains, in this process and one after the other, the first planned population of ``--agent``
(its members' settings, steps and evaluation schedule are the study's) and then that
population's first run alone (only that, where the plan trains the agent's runs alone). Each is then saved as the study's driver saves a finished run,
into a temporary folder. Every part below is timed by wrapping the method that does it (no
profiler in the loop); a part inside another is indented under it, and a part entered again
from within itself is counted once.

    OMP_NUM_THREADS=1 .venv/bin/python benchmarks/study_profile.py studies/weights.yaml --agent pdqn

``--steps`` shortens every run (the study's own budget otherwise).
"""

from __future__ import annotations

import argparse
import functools
import tempfile
import time
from collections import defaultdict
from collections.abc import Callable
from pathlib import Path

from morl import evaluate, train, train_population
from morl.agents import replay
from morl.agents.dqn import learner, population, prioritized
from morl.env_batch import EnvBatch
from morl.study.backends import execute_task
from morl.study.expand import expand
from morl.study.populations import plan_tasks
from morl.study.validate import load_study

# (owner, method, label, depth): the parts, in the order they are printed.
PARTS = [
    (learner.DQNLearner, "act", "acting", 0),
    (population.PopulationLearner, "act", "acting", 0),
    (learner.DQNLearner, "observe", "storing and learning", 0),
    (population.PopulationLearner, "observe", "storing and learning", 0),
    (learner.DQNLearner, "train_step", "gradient steps", 1),
    (population.PopulationLearner, "train_step", "gradient steps", 1),
    (replay.ReplayBuffer, "sample", "replay sampling", 2),
    (prioritized.StackedPrioritizedReplay, "sample", "replay sampling", 2),
    (prioritized.PrioritizedReplayBuffer, "update_priorities", "priority updates", 2),
    (prioritized.StackedPrioritizedReplay, "update_priorities", "priority updates", 2),
    (EnvBatch, "step", "env steps of training", 0),
    (train.PeriodicEvaluation, "evaluate", "evaluations (periodic and final)", 0),
    (train.PeriodicEvaluation, "final", "evaluations (periodic and final)", 0),
    (train_population, "_evaluate_together", "evaluations (periodic and final)", 0),
    (evaluate, "evaluate_episodes", "  their episodes, one policy", 1),
    (evaluate, "evaluate_episodes_together", "  their episodes, played together", 1),
    (train.MetricsLog, "log", "metrics rows", 0),
    (train.EpisodeTracker, "end_episodes", "episode records", 0),
]


class PartTimer:
    """Wraps each part's method so that its time adds to its label (outermost call only)."""

    def __init__(self) -> None:
        self.spent: dict[str, float] = defaultdict(float)
        self.active: set[str] = set()
        self.in_evaluation = 0
        self.saved: list[tuple[object, str, Callable]] = []

    def wrap(self, owner: object, name: str, label: str) -> None:
        original = getattr(owner, name)
        evaluation = label.startswith("evaluations")

        @functools.wraps(original)
        def timed(*args, **kwargs):
            # An env step inside an evaluation is the evaluation's, not training's.
            if label == "env steps of training" and self.in_evaluation:
                return original(*args, **kwargs)
            if label in self.active:
                return original(*args, **kwargs)
            self.active.add(label)
            self.in_evaluation += evaluation
            start = time.perf_counter()
            try:
                return original(*args, **kwargs)
            finally:
                self.spent[label] += time.perf_counter() - start
                self.in_evaluation -= evaluation
                self.active.discard(label)

        self.saved.append((owner, name, original))
        setattr(owner, name, timed)

    def __enter__(self) -> PartTimer:
        for owner, name, label, _ in PARTS:
            self.wrap(owner, name, label)
        return self

    def __exit__(self, *exc: object) -> None:
        for owner, name, original in reversed(self.saved):
            setattr(owner, name, original)


def profile_task(task: list, folder: Path) -> tuple[float, float, dict[str, float]]:
    """Train ``task`` (its runs as a worker trains them) and save each result as the driver
    does: (training seconds, saving seconds, seconds by part)."""
    arguments = [(run.run_id, run.config, run.hyperparameters, None, None) for run in task]
    with PartTimer() as timer:
        start = time.perf_counter()
        outcomes = execute_task(arguments)
        trained = time.perf_counter() - start
    failed = [outcome.error for outcome in outcomes if not outcome.ok]
    if failed:
        raise SystemExit(f"a run failed: {failed[0]}")
    start = time.perf_counter()
    for run, outcome in zip(task, outcomes, strict=True):
        outcome.result.save(folder / run.run_id)
    return trained, time.perf_counter() - start, dict(timer.spent)


def report(name: str, members: int, steps: int, trained: float, saved: float, spent: dict) -> None:
    """Print one task's table: seconds, share of training, us per member-step."""
    member_steps = members * steps
    print(
        f"\n{name}: {members} run(s) x {steps} steps, {trained:.1f} s of training "
        f"({trained / member_steps * 1e6:.1f} us per member-step), {saved:.2f} s to save"
    )
    print("| part | s | share of training | us per member-step |")
    print("| --- | --- | --- | --- |")
    printed = set()
    for _, _, label, depth in PARTS:
        if label in printed:
            continue
        printed.add(label)
        seconds = spent.get(label, 0.0)
        indent = "&nbsp;&nbsp;" * depth
        print(
            f"| {indent}{label.strip()} | {seconds:.1f} | {seconds / trained:.1%} | "
            f"{seconds / member_steps * 1e6:.1f} |"
        )
    timed = sum(spent.get(label, 0.0) for label in {p[2] for p in PARTS if p[3] == 0})
    print(
        f"| the rest (the loop, callbacks, set-up) | {trained - timed:.1f} | "
        f"{(trained - timed) / trained:.1%} | {(trained - timed) / member_steps * 1e6:.1f} |"
    )


def main() -> None:
    """Plan the study, profile its first population of the agent and that population's first
    run alone, and print both tables."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("study", type=Path)
    parser.add_argument("--agent", default="pdqn", help="the preset whose population to profile")
    parser.add_argument("--workers", type=int, default=2, help="the workers the plan is for")
    parser.add_argument("--steps", type=int, default=None, help="shorten every run to this")
    args = parser.parse_args()

    runs = expand(load_study(args.study))
    if args.steps is not None:
        for run in runs:
            run.config["steps"] = args.steps
    tasks = plan_tasks(runs, "auto", args.workers)
    mine = [t for t in tasks if t[0].config["agent"] == args.agent]
    if not mine:
        raise SystemExit(f"the study has no run of {args.agent!r}")
    task = next((t for t in mine if len(t) > 1), None)
    steps = int(mine[0][0].config["steps"])
    with tempfile.TemporaryDirectory() as folder:
        if task is None:
            print(f"the plan trains every {args.agent} run alone ({len(mine)} runs)")
        else:
            trained, saved, spent = profile_task(task, Path(folder) / "population")
            report(f"population of {args.agent}", len(task), steps, trained, saved, spent)
        trained, saved, spent = profile_task(mine[0][:1], Path(folder) / "solo")
        report(f"solo {args.agent} run", 1, steps, trained, saved, spent)


if __name__ == "__main__":
    main()
