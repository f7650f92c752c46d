"""Population training: several runs of one sweep trained together, in lockstep, in one process.

The runs must differ only in their scalarizer and seed (``population_problem`` says why a set
of runs cannot share a population). Each member is set up exactly as its solo run
(``morl.train.open_run``: its own envs, seeds, agent, callbacks and logs); a
population of their family (``morl.agents.make_population``) then moves the members' parameters into stacked arrays, so that acting and
every gradient step are one batched call for all of them. The members' envs step one after the
other, each member's episodes, evaluations and metrics go through its own callbacks, and each
member ends with its own ``RunResult``, the one its solo run would return.

Failure is per member: a member whose loss turns NaN or infinite ends with its
``NonFiniteLossError`` (its last good weights are kept) while the others train on.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from morl.runs import RunResult, TrainConfig
from morl.train import (
    EpisodeTracker,
    InterruptAtStepBoundary,
    RunSession,
    TrainingInterrupted,
    open_run,
    train,
)

# What members may differ in; everything else of their TrainConfig must be equal.
MEMBER_FIELDS = ("scalarizer", "seed")


def population_key(config: TrainConfig) -> str:
    """The part of a run's config that members of one population share, as a string: runs with
    equal keys differ only in scalarizer and seed."""
    import json

    shared = {k: v for k, v in config.resolved().to_dict().items() if k not in MEMBER_FIELDS}
    return json.dumps(shared, sort_keys=True, default=str)


def joins_auto_populations(config: TrainConfig) -> bool:
    """Whether ``--population auto`` puts this run in a population (where its family's
    populations were measured to pay; an explicit size groups any family that has them)."""
    from morl.agents import forms_auto_populations, make_config

    return forms_auto_populations(make_config(config.agent, config.overrides))


def population_problem(configs: Sequence[TrainConfig]) -> str | None:
    """Why these runs cannot train as one population, or None when they can.

    They must share every setting but scalarizer and seed, and be of a family that trains in
    populations, with settings its population implements (``morl.agents.population_problem``:
    the DQN family with a plain Q-network and targets, the actor-critic family on the numpy
    path with updates at fixed steps, the DDPG family on the numpy path), and a warm-up that
    lets n-step replays fill together.
    """
    from morl.agents import make_config
    from morl.agents import population_problem as agent_population_problem

    if not configs:
        return "a population needs at least one run"
    key = population_key(configs[0])
    for index, config in enumerate(configs[1:], start=1):
        if population_key(config) != key:
            return (
                f"run {index} differs from run 0 in more than {' and '.join(MEMBER_FIELDS)}: "
                "members share the env, agent, hyperparameters and schedule"
            )
    first = configs[0]
    if first.max_episodes is not None:
        return (
            "the members of a population step together, but an episode budget (max_episodes) "
            "ends each member at its own step"
        )
    agent_config = make_config(first.agent, first.overrides)
    problem = agent_population_problem(agent_config, first.device)
    if problem is None:
        problem = _replay_filling_problem(agent_config, first)
    return problem


def _replay_filling_problem(agent_config: Any, config: TrainConfig) -> str | None:
    """Why the members' gradient steps might fall due at different steps, or None.

    With n-step returns a replay grows by each episode's end at its own pace (the last n - 1
    transitions of an episode arrive together), so members' replays can differ by up to
    num_envs * (n - 1) transitions. Their gradient steps start together only if the warm-up
    leaves every replay a full batch by then.
    """
    from morl.agents import recommended_num_envs

    n_step = getattr(agent_config, "n_step", 1)
    if n_step <= 1:
        return None
    num_envs = config.num_envs or recommended_num_envs(config.agent)
    least = agent_config.batch_size + num_envs * (n_step - 1)
    if agent_config.learning_starts < least:
        return (
            f"with n_step={n_step} and {num_envs} envs the members' replays fill at their own "
            f"pace, and their first gradient steps could fall at different steps (allowed: "
            f"learning_starts >= batch_size + num_envs * (n_step - 1) = {least})"
        )
    return None


def train_population(
    configs: Sequence[TrainConfig], *, progress: bool = False, command: str | None = None
) -> list[RunResult | Exception]:
    """Train the runs ``configs`` as one population; returns each run's ``RunResult``, or the
    exception that ended that run alone (a NaN loss, say), in the order given.

    A member is its solo run: bit for bit on the numpy backend (the CPU default), and within
    float32 rounding on the torch backend, whose batched matmuls round differently (a
    population of one trains there as ``train`` does, so it is bit-identical too). Nothing is
    written to disk: the caller (the study driver) writes each result.
    """
    from morl.agents import make_config, make_population

    problem = population_problem(configs)
    if problem is not None:
        raise ValueError(f"these runs cannot train as one population: {problem}")
    first = configs[0]
    backend = make_config(first.agent, first.overrides).backend
    if len(configs) == 1 and (backend == "torch" or first.device != "cpu"):
        try:
            return [train(first, progress=progress, command=command)]
        except Exception as error:  # as a member's failure, not the caller's
            return [error]
    sessions: list[RunSession] = []
    outcomes: list[RunResult | Exception | None] = [None] * len(configs)
    try:
        for config in configs:
            sessions.append(open_run(config, progress=False, command=command))
        population = make_population([session.run.agent for session in sessions])
        for session in sessions:
            session.start()
        _collect_population(sessions, population, progress)
        # The final evaluations not taken yet, together (finish then reuses them).
        final = [
            k
            for k, session in enumerate(sessions)
            if k not in population.failed and session.evaluation.is_final_due(session.run)
        ]
        _evaluate_together(sessions, population, final)
        for k, session in enumerate(sessions):
            if k in population.failed:
                outcomes[k] = population.failed[k]
                continue
            try:
                session.finish()
            except Exception as error:  # e.g. an evaluation that failed: this member alone
                outcomes[k] = error
    finally:
        for session in sessions:
            session.close()
    for k, session in enumerate(sessions):
        if outcomes[k] is None:
            outcomes[k] = session.result()
    return outcomes  # type: ignore[return-value]


def _collect_population(sessions: list[RunSession], population: Any, progress: bool) -> None:
    """Step every member's envs in lockstep until the runs' last step; a member that fails on
    the way (``population.failed``) has its session closed at once."""
    from tqdm import tqdm

    from morl.envs.lander_batch import BATCH_PAYS_FROM, LanderBatch

    runs = [session.run for session in sessions]
    count, total = len(runs), runs[0].config.steps
    # Every member's env arrays (observations, rewards, end flags) are rows of stacked
    # arrays, and so are its episode returns and lengths: acting is one stacked forward pass,
    # and the per-step bookkeeping one array operation for all members.
    stacked = _StackedEnvArrays([run.envs for run in runs])
    # All members' landers stepped as one batch where that pays: their trajectories are those
    # of their own envs, bit for bit. (A failed member's landers go on with no-op actions,
    # unread.)
    envs = [env for run in runs for env in run.envs.envs]
    landers = LanderBatch.adopt(envs) if len(envs) >= BATCH_PAYS_FROM else None
    flat = stacked.flat_views() if landers is not None else ()
    trackers = [EpisodeTracker(run) for run in runs]
    returns = np.stack([tracker.returns for tracker in trackers])
    lengths = np.stack([tracker.lengths for tracker in trackers])
    for k, tracker in enumerate(trackers):
        tracker.returns, tracker.lengths = returns[k], lengths[k]
    steps = [tracker.step for tracker in trackers]
    obs = stacked.obs
    # Due evaluations are collected here by the members' PeriodicEvaluation callbacks and played
    # together after each step (see _evaluate_together).
    due: list[Any] = []
    for session in sessions:
        session.evaluation.deferred = due
    index_of = {id(run): k for k, run in enumerate(runs)}
    bar = tqdm(
        total=total * count,
        unit="step",
        disable=not progress,
        dynamic_ncols=True,
        mininterval=0.5,
        desc=f"population of {count}",
    )
    try:
        with InterruptAtStepBoundary() as interrupt:
            while population.steps < total and population.active:
                if interrupt.requested:
                    raise TrainingInterrupted
                before = population.steps
                actions = population.act(obs)
                active = population.active
                for k in active:
                    steps[k].actions = actions[k]
                if landers is not None:
                    landers.step_into(actions.reshape(len(envs), *actions.shape[2:]), *flat)
                else:
                    for k in active:
                        runs[k].envs.step(actions[k])
                population.observe(steps)
                for k in population.failed:
                    sessions[k].close()  # idempotent: once per failed member in effect
                # EpisodeTracker.after_step for every member at once (rows of failed members
                # change too, unread).
                returns += stacked.rewards
                lengths += 1
                done = stacked.terminated | stacked.truncated
                if done.any():
                    for k in np.flatnonzero(done.any(axis=1)):
                        if k not in population.failed:
                            trackers[k].end_episodes(done[k])
                obs[...] = stacked.after
                for k in population.active:
                    runs[k].notify("on_step", before)
                if due:
                    members = [index_of[id(run)] for run in due]
                    due.clear()
                    _evaluate_together(sessions, population, members)
                bar.update(len(population.active) * (population.steps - before))
                if progress and population.failed:
                    bar.set_postfix(failed=len(population.failed), refresh=False)
    finally:
        bar.close()


def _evaluate_together(sessions: list[RunSession], population: Any, members: list[int]) -> None:
    """Play the evaluation episodes of ``members`` at once, their greedy actions from one
    stacked forward pass, and log each member's as its own evaluation (the episodes and
    returns its solo run gets). An error there fails those members alone."""
    from morl.evaluate import evaluate_episodes_together
    from morl.train import evaluation_discount

    members = [k for k in members if k not in population.failed]
    if not members:
        return
    config = sessions[members[0]].run.config
    seeds = [sessions[k].run.config.seed for k in members]
    try:
        results = evaluate_episodes_together(
            config.env_id,
            config.env_kwargs,
            lambda obs: population.greedy_actions(obs, members),
            config.eval_episodes,
            seeds,
            discount=evaluation_discount(sessions[members[0]].run),
        )
    except Exception as error:
        for k in members:
            population.failed[k] = error  # trains no further
            sessions[k].close()
        return
    for k, evaluation in zip(members, results, strict=True):
        session = sessions[k]
        session.evaluation.record(session.run, evaluation)


class _StackedEnvArrays:
    """The arrays of K ``EnvBatch``es of one shape as rows of [K, n, ...] arrays: each batch's
    own arrays become views of its row, so its ``step`` writes into them in place."""

    names = ("obs", "next_obs", "_after", "rewards", "terminated", "truncated")

    def __init__(self, batches: list[Any]) -> None:
        for name in self.names:
            stacked = np.stack([getattr(batch, name) for batch in batches])
            for k, batch in enumerate(batches):
                setattr(batch, name, stacked[k])
            setattr(self, name.lstrip("_"), stacked)

    def flat_views(self) -> tuple[np.ndarray, ...]:
        """The next observations, rewards, end flags and next observations to act on as
        [K * n, ...] views, in ``LanderBatch.step_into``'s order."""
        views = []
        for name in ("next_obs", "rewards", "terminated", "truncated", "after"):
            array = getattr(self, name)
            view = array.view()
            view.shape = (array.shape[0] * array.shape[1], *array.shape[2:])  # never a copy
            views.append(view)
        return tuple(views)
