"""Hyperparameter search in a study: Optuna trials over the study's one agent, run through the
study's backends (ask and tell), resumable from an SQLite file in the results folder.

A trial is one set of sampled hyperparameters, trained once per seed of the study. Each of its
runs is an ordinary run of the study: its id hashes its resolved settings and the driver writes
its usual folder. So a search killed at any moment resumes as a grid study does: finished runs
are read back from their folders, never trained again. A trial's state lives in Optuna's
storage (``search.sqlite3``): it is asked once, which stores its parameters (RUNNING), and told
once its runs are back (COMPLETE, PRUNED or FAIL). A resumed search first finishes the trials
that the killed driver left RUNNING, with their stored parameters, then asks new ones until the
storage holds ``search.trials`` trials. No trial is lost, and none runs twice.
"""

from __future__ import annotations

import json
import math
import sys
from collections import deque
from dataclasses import dataclass, field, replace
from multiprocessing.managers import BaseManager
from types import ModuleType
from typing import TYPE_CHECKING, Any, TextIO

import numpy as np

from morl.curves import episodes_to_solve, threshold_score
from morl.extras import require
from morl.study.backends import (
    RayBackend,
    RunPruned,
    default_workers,
    init_helper_process,
    make_backend,
)
from morl.study.drive import drive
from morl.study.expand import RunSpec, expand
from morl.study.schema import Search
from morl.study.search_space import encoded_choice, overrides_of
from morl.train import Callback

if TYPE_CHECKING:
    import optuna

    from morl.study.backends import RunOutcome
    from morl.study.layout import ResultsLayout
    from morl.study.schema import SearchObjective, SearchParameter
    from morl.study.validate import EnvInfo, LoadedStudy

STORAGE_FILE = "search.sqlite3"
_FINGERPRINT = "morl_search"  # the Optuna study's user attribute that pins what it searches


class SearchChangedError(ValueError):
    """The study file's search differs from the one its results folder holds."""


def optuna_module() -> ModuleType:
    """Optuna, imported where it is used: the search is an extra, ``morl-lab[search]``.

    Raises MissingExtraError (one line, naming the extra) where Optuna is not installed.
    """
    return require("optuna", extra="search", purpose="the hyperparameter search")


def check_search_extra() -> None:
    """Raise MissingExtraError unless all that a search uses imports: Optuna, and scikit-learn
    for the analysis's parameter importance (Optuna's fANOVA), checked before any trial runs."""
    optuna_module()
    require(
        "sklearn",
        package="scikit-learn",
        extra="search",
        purpose="the hyperparameter search's parameter importance (fANOVA)",
    )


@dataclass
class RunFacts:
    """What a trial's score needs of one finished run: its final evaluation and episode log."""

    run_id: str
    final: dict[str, Any]
    episodes: Any  # pandas DataFrame of episodes.csv


def read_run_facts(layout: ResultsLayout, run_id: str) -> RunFacts:
    """A finished run's facts, from its folder."""
    import pandas as pd

    directory = layout.run_dir(run_id)
    final = json.loads((directory / "final_evaluation.json").read_text())
    return RunFacts(run_id, final, pd.read_csv(directory / "episodes.csv"))


def episode_scores(episodes: Any, objectives: tuple[str, ...]) -> np.ndarray:
    """Each episode's score on the env's solved-threshold scale (its utility where the env has
    no such scale)."""
    score = threshold_score(episodes, objectives)
    column = episodes["utility"] if score is None else score
    return column.to_numpy(dtype=np.float64)


def solve_threshold(objective: SearchObjective, env: EnvInfo) -> float | None:
    """The score ``episodes_to_solve`` must reach: the objective's threshold, else the env's
    reward_threshold (validation refuses a search where neither is known)."""
    return env.reward_threshold if objective.threshold is None else objective.threshold


def score_runs(
    objective: SearchObjective, env: EnvInfo, runs: list[RunFacts]
) -> tuple[float, dict[str, Any]]:
    """A trial's value from its runs (one per seed), and what it is made of.

    ``utility`` and an objective's name: the mean over seeds of the final evaluation's mean.
    ``episodes_to_solve``: the report's metric (``morl.curves.episodes_to_solve``) on the
    seeds' episode scores together; an unsolved trial scores its number of episodes.
    """
    if objective.metric == "episodes_to_solve":
        threshold = solve_threshold(objective, env)
        assert threshold is not None
        scores = [episode_scores(run.episodes, env.objectives) for run in runs]
        value, solved = episodes_to_solve(scores, threshold, objective.window)
        per_seed = [episodes_to_solve([s], threshold, objective.window)[0] for s in scores]
        return value, {"solved": solved, "per_seed": per_seed, "threshold": threshold}
    if objective.metric == "utility":
        per_seed = [float(run.final["utility_mean"]) for run in runs]
    else:
        index = list(runs[0].final["objectives"]).index(objective.metric)
        per_seed = [float(run.final["mean"][index]) for run in runs]
    return float(np.mean(per_seed)), {"per_seed": per_seed}


def trial_runs(loaded: LoadedStudy, number: int, overrides: dict[str, Any]) -> list[RunSpec]:
    """The runs of trial ``number``: the study's one agent with ``overrides`` added, once per
    seed, as ordinary study runs."""
    study = loaded.study
    agent = study.agents[0]
    trial_agent = agent.model_copy(
        update={
            "overrides": {**agent.overrides, **overrides},
            "label": f"{agent.label or agent.preset} trial {number}",
        }
    )
    return expand(replace(loaded, study=study.model_copy(update={"agents": [trial_agent]})))


def fingerprint(loaded: LoadedStudy) -> str:
    """What a search's trials depend on, as canonical JSON: a resumed search must match it."""
    study = loaded.study
    assert study.search is not None
    # Not the number of trials: a search may be extended (or cut short) by changing it.
    search = study.search.model_dump(mode="json", exclude_none=True, exclude={"trials"})
    pinned = {
        "search": search,
        "envs": [env.model_dump(mode="json") for env in study.envs],
        "agents": [agent.model_dump(mode="json") for agent in study.agents],
        "scalarizers": [s.model_dump(mode="json", by_alias=True) for s in study.scalarizers],
        "seeds": study.seeds,
        "steps": study.steps,
        "evaluation": study.evaluation.model_dump(mode="json"),
    }
    return json.dumps(pinned, sort_keys=True, separators=(",", ":"))


def storage_url(layout: ResultsLayout) -> str:
    """The SQLite URL of a study's search storage."""
    return f"sqlite:///{(layout.root / STORAGE_FILE).resolve()}"


def _sampler(search: Search, trials_so_far: int) -> Any:
    optuna = optuna_module()

    # A resumed search draws a fresh stream of its own, fixed by how far the search had got.
    seed = int(np.random.SeedSequence([search.sampler_seed, trials_so_far]).generate_state(1)[0])
    if search.sampler == "random":
        return optuna.samplers.RandomSampler(seed=seed)
    return optuna.samplers.TPESampler(seed=seed)


def _pruner(search: Search, eval_every: int) -> Any:
    optuna = optuna_module()

    spec = search.pruner
    if spec is None:
        return optuna.pruners.NopPruner()
    if spec.kind == "median":
        # Optuna counts warm-up in reported steps, which here are env steps.
        return optuna.pruners.MedianPruner(
            n_startup_trials=spec.startup_trials,
            n_warmup_steps=spec.warmup_evaluations * eval_every,
            interval_steps=1,
        )
    return optuna.pruners.SuccessiveHalvingPruner(
        min_resource=spec.min_evaluations * eval_every, reduction_factor=spec.reduction_factor
    )


def open_search(loaded: LoadedStudy, layout: ResultsLayout) -> tuple[optuna.Study, Any]:
    """The study's Optuna study and its SQLite storage, created on first use; raises
    SearchChangedError when the storage holds a search of other settings."""
    optuna = optuna_module()

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    search = loaded.study.search
    assert search is not None
    layout.root.mkdir(parents=True, exist_ok=True)
    storage = optuna.storages.RDBStorage(storage_url(layout))
    name = loaded.study.name
    known = {summary.study_name for summary in optuna.get_all_study_summaries(storage)}
    trials_so_far = 0
    if name in known:
        existing = optuna.load_study(study_name=name, storage=storage)
        pinned = existing.user_attrs.get(_FINGERPRINT)
        if pinned != fingerprint(loaded):
            raise SearchChangedError(
                f"{layout.root / STORAGE_FILE} holds a search with other settings than this "
                "study file's (its search block, agent, env, scalarizer, seeds, steps or "
                "evaluation changed); run with --fresh to move the old results aside, or give "
                "the study another name"
            )
        trials_so_far = len(existing.trials)
    study = optuna.create_study(
        study_name=name,
        storage=storage,
        direction=search.objective.resolved_direction,
        sampler=_sampler(search, trials_so_far),
        pruner=_pruner(search, loaded.study.evaluation.every),
        load_if_exists=True,
    )
    if name not in known:
        study.set_user_attr(_FINGERPRINT, fingerprint(loaded))
    return study, storage


class PruningOracle:
    """Decides whether a trial is pruned, from its runs' intermediate evaluations; one lives
    beside the storage (in a manager process locally, as a Ray actor on Ray), and every run of
    the search asks it at each of its evaluations.

    A trial's intermediate value at a step is the mean over its seeds, reported to Optuna once
    every seed has reached that step; a run is never kept waiting for its siblings (on two
    workers they may not even be running), so it is told what Optuna's pruner says from what
    has been reported so far. Once pruned, a trial stays pruned for all of its runs.
    """

    def __init__(self, url: str, study_name: str, search: dict[str, Any], eval_every: int):
        optuna = optuna_module()

        optuna.logging.set_verbosity(optuna.logging.WARNING)
        spec = Search.model_validate(search)
        self.storage = optuna.storages.RDBStorage(url)
        self.study = optuna.load_study(
            study_name=study_name, storage=self.storage, pruner=_pruner(spec, eval_every)
        )
        self.study_id = self.storage.get_study_id_from_name(study_name)
        self.values: dict[tuple[int, int], dict[int, float]] = {}
        self.pruned: set[int] = set()

    def report(self, trial: int, seeds: int, seed: int, step: int, value: float) -> bool:
        """Take a run's intermediate ``value`` at ``step``; whether its trial is pruned."""
        optuna = optuna_module()

        if trial in self.pruned:
            return True
        trial_id = self.storage.get_trial_id_from_study_id_trial_number(self.study_id, trial)
        handle = optuna.trial.Trial(self.study, trial_id)
        if self.storage.get_trial(trial_id).state.is_finished():
            return False  # told already (its runs all came back); nothing left to prune
        reported = self.values.setdefault((trial, step), {})
        reported[seed] = float(value)
        if len(reported) == seeds:
            handle.report(float(np.mean(list(reported.values()))), step)
        if handle.should_prune():
            self.pruned.add(trial)
            return True
        return False


@dataclass
class PruningCheck(Callback):
    """The training callback of a search's run: at each evaluation it sends the run's value of
    the search's metric so far to the pruning oracle, and stops the run when told to."""

    oracle: Any  # a manager proxy of a PruningOracle, or a Ray actor handle of one
    on_ray: bool
    trial: int
    seeds: int
    seed: int
    metric: str
    objectives: tuple[str, ...]
    threshold: float | None
    window: int

    def value(self, run: Any, rows: list[dict]) -> float:
        """The metric on the run so far: the latest evaluation's mean, or the episodes to
        solve on the episodes so far (their number while unsolved)."""
        import pandas as pd

        if self.metric == "episodes_to_solve":
            assert self.threshold is not None
            if not run.episodes:
                return 0.0
            scores = episode_scores(pd.DataFrame(run.episodes), self.objectives)
            return episodes_to_solve([scores], self.threshold, self.window)[0]
        column = "utility" if self.metric == "utility" else f"return_{self.metric}"
        return float(np.mean([row[column] for row in rows]))

    def on_evaluation(self, run: Any, rows: list[dict]) -> None:
        """Report this evaluation; raise RunPruned when the trial is pruned."""
        step = int(run.agent.steps)
        budget = run.config.max_episodes
        if step >= run.config.steps or (budget is not None and len(run.episodes) >= budget):
            return  # the final evaluation: the trial is told its value by the driver
        value = self.value(run, rows)
        if self.on_ray:
            import ray

            stop = ray.get(
                self.oracle.report.remote(self.trial, self.seeds, self.seed, step, value)
            )
        else:
            stop = self.oracle.report(self.trial, self.seeds, self.seed, step, value)
        if stop:
            raise RunPruned(step)


def start_oracle(loaded: LoadedStudy, layout: ResultsLayout, pool: Any) -> tuple[Any, bool, Any]:
    """A pruning oracle for ``pool``'s workers: (handle, on_ray, stop)."""
    study = loaded.study
    assert study.search is not None
    args = (
        storage_url(layout),
        study.name,
        study.search.model_dump(mode="json", exclude_none=True),
        study.evaluation.every,
    )
    if isinstance(pool, RayBackend):
        import ray
        from ray.util.scheduling_strategies import NodeAffinitySchedulingStrategy

        # On the driver's node, where the SQLite file is.
        here = NodeAffinitySchedulingStrategy(ray.get_runtime_context().get_node_id(), soft=False)
        actor = ray.remote(num_cpus=0)(PruningOracle).options(scheduling_strategy=here)
        handle = actor.remote(*args)
        return handle, True, lambda: ray.kill(handle)
    import multiprocessing

    manager = OracleManager(ctx=multiprocessing.get_context("spawn"))
    manager.start(initializer=init_helper_process)
    return manager.PruningOracle(*args), False, manager.shutdown


class OracleManager(BaseManager):
    """The local backend's home of the pruning oracle: a manager process its workers reach."""


OracleManager.register("PruningOracle", PruningOracle)


@dataclass
class TrialWork:
    """A trial in flight: its Optuna trial, its runs and which of them are back."""

    trial: Any  # optuna.trial.Trial
    runs: list[RunSpec]
    back: dict[str, RunOutcome | None] = field(default_factory=dict)  # None: done earlier

    @property
    def complete(self) -> bool:
        """Whether every run of the trial is back."""
        return len(self.back) == len(self.runs)


def _suggest(trial: Any, name: str, parameter: SearchParameter) -> Any:
    """Optuna's value of one parameter for ``trial``: the stored one, else a new sample."""
    if parameter.type == "categorical":
        assert parameter.choices is not None
        return trial.suggest_categorical(name, [encoded_choice(c) for c in parameter.choices])
    if parameter.type == "int":
        step = 1 if parameter.step is None else int(parameter.step)
        return trial.suggest_int(
            name, int(parameter.low), int(parameter.high), log=parameter.log, step=step
        )
    return trial.suggest_float(
        name, float(parameter.low), float(parameter.high), log=parameter.log, step=parameter.step
    )


class SearchScheduler:
    """Hands the backend loop one run at a time, asking Optuna for a new trial whenever the
    runs of the trials in flight are all handed out, and tells each trial once its runs are
    back."""

    def __init__(
        self,
        loaded: LoadedStudy,
        layout: ResultsLayout,
        study: optuna.Study,
        storage: Any,
        oracle: tuple[Any, bool] | None = None,
    ) -> None:
        TrialState = optuna_module().trial.TrialState

        self.loaded, self.layout, self.study, self.storage = loaded, layout, study, storage
        self.oracle = oracle
        search = loaded.study.search
        assert search is not None
        self.search = search
        self.env = loaded.envs[0]
        self.pending: deque[RunSpec] = deque()
        self.waiting: dict[str, list[TrialWork]] = {}  # run id -> trials that need it
        self.asked = len(study.trials)
        # Trials a killed driver left running go first, with the parameters they were given
        # (a driver killed while a trial was being asked may have left some unset: Optuna's
        # suggest gives back those stored and samples only the rest).
        for frozen in study.get_trials(deepcopy=False, states=(TrialState.RUNNING,)):
            self._start(self._trial_of(frozen.number))

    @property
    def total_runs(self) -> int:
        """Runs of the whole search when every trial trains all its seeds."""
        return self.search.trials * len(self.loaded.study.seeds)

    def _trial_of(self, number: int) -> Any:
        optuna = optuna_module()

        study_id = self.storage.get_study_id_from_name(self.study.study_name)
        trial_id = self.storage.get_trial_id_from_study_id_trial_number(study_id, number)
        return optuna.trial.Trial(self.study, trial_id)

    def _start(self, trial: Any) -> None:
        params = {
            name: _suggest(trial, name, parameter)
            for name, parameter in self.search.parameters.items()
        }
        overrides = overrides_of(params, self.search.parameters)
        runs = [
            self._with_pruning(run, trial.number)
            for run in trial_runs(self.loaded, trial.number, overrides)
        ]
        work = TrialWork(trial, runs)
        trial.set_user_attr("overrides", overrides)
        trial.set_user_attr("run_ids", [run.run_id for run in runs])
        for run in runs:
            if self.layout.is_done(run.run_id):
                work.back[run.run_id] = None
                continue
            if run.run_id not in self.waiting:
                self.pending.append(run)
            self.waiting.setdefault(run.run_id, []).append(work)
        if work.complete:
            self._tell(work)

    def _with_pruning(self, run: RunSpec, number: int) -> RunSpec:
        if self.oracle is None:
            return run
        objective = self.search.objective
        check = PruningCheck(
            self.oracle[0],
            self.oracle[1],
            number,
            len(self.loaded.study.seeds),
            run.seed,
            objective.metric,
            self.env.objectives,
            solve_threshold(objective, self.env),
            objective.window,
        )
        return replace(run, pruning=check)

    def next_task(self) -> list[RunSpec] | None:
        """The next run to train, asking a new trial when none is pending; None when the
        search has nothing more to hand out."""
        while not self.pending and self.asked < self.search.trials:
            trial = self.study.ask()
            self.asked += 1
            self._start(trial)
        return [self.pending.popleft()] if self.pending else None

    def finished(self, run: RunSpec, outcome: RunOutcome) -> None:
        """Take a run's outcome; tell the trials it completes."""
        for work in self.waiting.pop(run.run_id, []):
            work.back[run.run_id] = outcome
            if work.complete:
                self._tell(work)

    def _tell(self, work: TrialWork) -> None:
        TrialState = optuna_module().trial.TrialState

        outcomes = [outcome for outcome in work.back.values() if outcome is not None]
        trial = work.trial
        if any(outcome.pruned for outcome in outcomes):
            steps = [o.pruned_at for o in outcomes if o.pruned and o.pruned_at is not None]
            trial.set_user_attr("pruned_at_step", min(steps) if steps else None)
            self.study.tell(trial, state=TrialState.PRUNED)
        elif any(not outcome.ok for outcome in outcomes):
            errors = [outcome.error for outcome in outcomes if not outcome.ok]
            trial.set_user_attr("error", str(errors[0]))
            self.study.tell(trial, state=TrialState.FAIL)
        else:
            facts = [read_run_facts(self.layout, run.run_id) for run in work.runs]
            value, parts = score_runs(self.search.objective, self.env, facts)
            for key, item in parts.items():
                trial.set_user_attr(key, item)
            if math.isfinite(value):
                self.study.tell(trial, value)
            else:
                trial.set_user_attr("error", f"its {self.search.objective.metric} is {value}")
                self.study.tell(trial, state=TrialState.FAIL)


def run_search(
    loaded: LoadedStudy,
    layout: ResultsLayout,
    opened: tuple[optuna.Study, Any] | None = None,
    *,
    backend: str = "local",
    address: str | None = None,
    workers: int | None = None,
    progress: bool = True,
    out: TextIO | None = None,
) -> list[RunOutcome]:
    """Run the study's search to ``search.trials`` trials (resuming a killed one); returns
    the outcomes of the runs that failed. ``opened``: ``open_search``'s study and storage, if
    the caller has them already."""
    out = out or sys.stdout
    study, storage = opened or open_search(loaded, layout)
    search = loaded.study.search
    assert search is not None
    head = (
        f"{loaded.study.name}: search of {search.trials} trials x {len(loaded.study.seeds)} "
        f"seeds, {len(study.trials)} trials begun earlier"
    )
    pool = make_backend(backend, address, workers or (default_workers() if not address else None))
    stop_oracle = None
    oracle = None
    try:
        try:
            if search.pruner is not None:
                handle, on_ray, stop_oracle = start_oracle(loaded, layout, pool)
                oracle = (handle, on_ray)
            scheduler = SearchScheduler(loaded, layout, study, storage, oracle)
        except BaseException:
            pool.close(abort=True)
            raise
        where = f"backend {backend}" + (f" at {address}" if address else "")
        print(f"{head} ({where}, {pool.workers} workers)", file=out, flush=True)
        return drive(
            pool,
            scheduler,
            total=scheduler.total_runs,
            already=_runs_already(study),
            desc=loaded.study.name,
            layout=layout,
            progress=progress,
            out=out,
        )
    finally:
        if stop_oracle is not None:
            try:
                stop_oracle()
            except Exception:  # a Ray instance already shut down took its actor with it
                pass


def _runs_already(study: optuna.Study) -> int:
    TrialState = optuna_module().trial.TrialState

    finished = (TrialState.COMPLETE, TrialState.PRUNED, TrialState.FAIL)
    return sum(len(t.user_attrs.get("run_ids", [])) for t in study.trials if t.state in finished)


def trials_frame(study: optuna.Study) -> Any:
    """One row per trial: number, state, value, parameters and the overrides they stand for."""
    import pandas as pd

    rows = []
    for trial in study.trials:
        row: dict[str, Any] = {
            "trial": trial.number,
            "state": trial.state.name.lower(),
            "value": math.nan if trial.value is None else float(trial.value),
        }
        row.update({f"param_{name}": value for name, value in trial.params.items()})
        for key in ("solved", "pruned_at_step", "error"):
            if key in trial.user_attrs:
                row[key] = trial.user_attrs[key]
        row["overrides"] = json.dumps(trial.user_attrs.get("overrides", {}), sort_keys=True)
        row["run_ids"] = " ".join(trial.user_attrs.get("run_ids", []))
        rows.append(row)
    return pd.DataFrame(rows)


def set_line(overrides: dict[str, Any]) -> str:
    """``--set name=value ...`` for ``morl train``, values in the command line's grammar."""
    parts = []
    for name, value in overrides.items():
        text = value if isinstance(value, str) else json.dumps(value, separators=(",", ":"))
        parts.append(f"--set {name}={text}")
    return " ".join(parts)


def completed_trials(study: optuna.Study) -> list[Any]:
    """The trials that finished with a value."""
    TrialState = optuna_module().trial.TrialState

    return study.get_trials(deepcopy=False, states=(TrialState.COMPLETE,))
