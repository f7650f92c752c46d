"""Load a study file and check all of it before anything runs.

Two passes: the schema (types, keys, required fields), then the meaning: that every env, agent
and scalarizer exists, that weights fit the envs' objectives, and that the Pareto objectives and
reference point agree. Either pass reports all of its problems at once, with lines.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml
from pydantic import ValidationError

from morl import limits
from morl.env_batch import rendering_kwarg_problem
from morl.fronts import KNOWN_FRONT_ENVS
from morl.messages import suggest, unknown_name
from morl.study import registry, schema
from morl.study.errors import (
    Location,
    StudyIssue,
    StudyValidationError,
    compose_yaml,
    construct_yaml,
    duplicate_keys,
    raise_issues,
    size_issues,
)
from morl.study.schema import ScalarizerSpec, Study, describe, issues_from_pydantic
from morl.study.search_space import (
    NETWORK_PARAMETERS,
    extreme_overrides,
    network_parameters_problem,
)


@dataclass(frozen=True)
class EnvInfo:
    """What the study needs to know of one env: its objectives and its solved threshold."""

    env_id: str
    kwargs: dict[str, Any]
    objectives: tuple[str, ...]
    reward_threshold: float | None
    action_space: Any = None
    # The env's documented bounds (low, high) of an episode's return vector, if any.
    return_bounds: tuple[tuple[float, ...], tuple[float, ...]] | None = None
    observation_space: Any = None


@dataclass(frozen=True)
class LoadedStudy:
    """A validated study, the facts of its envs, and its Pareto objectives resolved."""

    study: Study
    envs: tuple[EnvInfo, ...]
    pareto_objectives: tuple[str, ...]
    weights: tuple[tuple[tuple[float, ...], ...] | None, ...]  # per scalarizer: sweep points
    params: tuple[dict[str, Any], ...]  # per scalarizer: its params, objective names filled in

    def resolved(self) -> dict[str, Any]:
        """The study with every default filled in, as written to ``results/<name>/study.yaml``."""
        data = self.study.model_dump(mode="json", by_alias=True, exclude_none=True)
        if "pareto" in data:
            data["pareto"] = {"objectives": list(self.pareto_objectives), **data["pareto"]}
        return data


BYTES_PER_RUN = 100
"""A study file may have this many bytes, and as many YAML values with its aliases expanded,
for each run it may make: 1 MB at the default limit of runs, ten times what a file that lists
every seed and weight vector of 10,000 runs needs."""


def load_study(path: str | Path, max_runs: int | None = None) -> LoadedStudy:
    """Read, parse and validate the study file at ``path``; raise StudyValidationError.

    ``max_runs``: the most runs the study may make (also the most seeds, and weight vectors per
    sweep, and a hundredth of the file's bytes); None: ``morl.limits.RUNS``, 10,000 unless
    MORL_MAX_RUNS says otherwise. Every size is checked before anything of that size exists.
    """
    path = Path(path)
    runs = _max_runs(max_runs, str(path))
    try:
        text = _read_text(path, BYTES_PER_RUN * runs, runs)
    except OSError as error:
        raise StudyValidationError(
            str(path), [StudyIssue((), f"cannot read: {error}")], [None]
        ) from None
    except UnicodeDecodeError as error:
        bad = error.object[error.start : error.start + 1].hex()
        raise StudyValidationError(
            str(path),
            [
                StudyIssue(
                    (),
                    f"not a text file: byte 0x{bad} at offset {error.start} is not UTF-8 "
                    "(allowed: a YAML study file in UTF-8 text)",
                )
            ],
            [None],
        ) from None
    return load_study_text(text, source=str(path), max_runs=runs)


def _max_runs(max_runs: int | None, source: str) -> int:
    if max_runs is not None:
        return max_runs
    try:
        return limits.RUNS.value()
    except limits.LimitError as error:
        raise StudyValidationError(source, [StudyIssue((), str(error))], [None]) from None


def _per_run_allowance(runs: int) -> str:
    return f"{BYTES_PER_RUN} for each of the {runs:,} {limits.RUNS.what} allowed; " + (
        limits.RUNS.how_to_raise()
    )


def _read_text(path: Path, max_bytes: int, runs: int) -> str:
    # Read at most one byte past the limit: the path may be a huge file, or /dev/zero.
    with path.open("rb") as file:
        data = file.read(max_bytes + 1)
    if len(data) > max_bytes:
        size = path.stat().st_size if path.is_file() else 0
        has = f"has {size:,} bytes" if size > max_bytes else f"has more than {max_bytes:,} bytes"
        message = (
            f"the file {has}, above the limit of {max_bytes:,} bytes per study file "
            f"({_per_run_allowance(runs)})"
        )
        raise StudyValidationError(str(path), [StudyIssue((), message)], [None])
    return data.decode("utf-8")


def load_study_text(text: str, source: str = "<study>", max_runs: int | None = None) -> LoadedStudy:
    """Validate a study given as YAML text; ``source`` names it in messages, and ``max_runs``
    is as in :func:`load_study`."""
    runs = _max_runs(max_runs, source)
    if len(text) > BYTES_PER_RUN * runs:
        message = (
            f"the text has {len(text):,} characters, above the limit of "
            f"{BYTES_PER_RUN * runs:,} per study file ({_per_run_allowance(runs)})"
        )
        raise StudyValidationError(source, [StudyIssue((), message)], [None])
    try:
        root = compose_yaml(text)
        too_large, too_large_lines = size_issues(
            root, BYTES_PER_RUN * runs, _per_run_allowance(runs)
        )
        if too_large:
            raise StudyValidationError(source, too_large, too_large_lines)
        duplicates, duplicate_lines = duplicate_keys(root)
        if duplicates:
            raise StudyValidationError(source, duplicates, duplicate_lines)
        data = construct_yaml(root)
    except yaml.YAMLError as error:
        mark = getattr(error, "problem_mark", None)
        line = mark.line + 1 if mark is not None else None
        problem = getattr(error, "problem", None) or str(error)
        raise StudyValidationError(
            source, [StudyIssue((), f"not valid YAML: {problem}")], [line]
        ) from None
    if not isinstance(data, dict):
        raise StudyValidationError(
            source,
            [StudyIssue((), f"a study file is a mapping of keys, got {describe(data)}")],
            [1 if root is not None else None],
        )
    try:
        study = Study.model_validate(data)
    except ValidationError as error:
        raise_issues(source, root, issues_from_pydantic(error))
        raise  # unreachable: pydantic never raises without errors
    issues: list[StudyIssue] = list(_non_finite(data, ()))
    if issues:
        raise_issues(source, root, issues)
    _check_sizes(study, runs, issues)
    raise_issues(source, root, issues)
    loaded = _check_meaning(study, issues, runs)
    raise_issues(source, root, issues)
    assert loaded is not None
    return loaded


def _non_finite(value: Any, location: Location) -> list[StudyIssue]:
    # Every run's config is stored as JSON, which has no NaN or infinity.
    if isinstance(value, float) and not math.isfinite(value):
        return [StudyIssue(location, f"{value} is not allowed; numbers must be finite")]
    if isinstance(value, dict):
        return [i for key, item in value.items() for i in _non_finite(item, (*location, key))]
    if isinstance(value, list):
        return [
            i for index, item in enumerate(value) for i in _non_finite(item, (*location, index))
        ]
    return []


def _check_sizes(study: Study, runs: int, issues: list[StudyIssue]) -> None:
    """What each run would be given (steps, envs, evaluation episodes) and the number of seeds
    and trials, against the limits: each within the limit, before any is used."""
    if problem := limits.RUNS.problem(
        len(study.seeds), f"{len(study.seeds):,} seeds (each one run or more)", runs
    ):
        issues.append(StudyIssue(("seeds",), problem))
    budgets = [(("steps",), study.steps)] + [
        (("agents", index, "steps"), agent.steps)
        for index, agent in enumerate(study.agents)
        if agent.steps is not None
    ]
    for location, steps in budgets:
        if problem := limits.STEPS.problem(steps, f"{steps:,} steps"):
            issues.append(StudyIssue(location, problem))
    if study.num_envs is not None:
        if problem := limits.NUM_ENVS.problem(study.num_envs, f"{study.num_envs:,} envs"):
            issues.append(StudyIssue(("num_envs",), problem))
    episodes = study.evaluation.episodes
    if problem := limits.EVAL_EPISODES.problem(episodes, f"{episodes:,} episodes"):
        issues.append(StudyIssue(("evaluation", "episodes"), problem))
    if study.search is not None:
        trials = study.search.trials
        count = trials * len(study.seeds)
        subject = f"{trials:,} trials of {len(study.seeds):,} seeds each ({count:,} runs)"
        if problem := limits.RUNS.problem(count, subject, runs):
            issues.append(StudyIssue(("search", "trials"), problem))


def _runs_problem(
    study: Study, weights: tuple[tuple[tuple[float, ...], ...] | None, ...], runs: int
) -> str | None:
    """The refusal where the grid makes more than ``runs`` runs, counted without making them."""
    if study.search is not None:
        return None  # counted as trials x seeds in _check_sizes
    entries = [scalarizer_entry_name(spec) for spec in study.scalarizers]
    points = [1 if sweep is None else len(sweep) for sweep in weights]
    pairs = sum(
        count
        for agent in study.agents
        for entry, count in zip(entries, points, strict=True)
        if agent.scalarizers is None or entry in agent.scalarizers
    )
    envs, seeds = len(study.envs), len(study.seeds)
    total = envs * pairs * seeds
    if total <= runs:
        return None
    return (
        f"the study makes {total:,} runs ({envs} env{'s' if envs != 1 else ''} x {pairs:,} "
        f"agent-scalarizer pair{'s' if pairs != 1 else ''} x {seeds:,} "
        f"seed{'s' if seeds != 1 else ''}), above the limit of {runs:,} {limits.RUNS.what} "
        f"({limits.RUNS.how_to_raise()})"
    )


def _check_meaning(study: Study, issues: list[StudyIssue], runs: int) -> LoadedStudy | None:
    envs = [
        _check_env(index, spec.id, spec.kwargs, issues) for index, spec in enumerate(study.envs)
    ]
    presets = registry.agent_presets()
    for index, agent in enumerate(study.agents):
        if agent.preset not in presets:
            issues.append(
                StudyIssue(
                    ("agents", index, "preset"), unknown_name("agent preset", agent.preset, presets)
                )
            )
        hyperparameters = registry.agent_hyperparameters(
            agent.preset if agent.preset in presets else None
        )
        unknown = [key for key in agent.overrides if key not in hyperparameters]
        for key in unknown:
            issues.append(
                StudyIssue(
                    ("agents", index, "overrides", key),
                    unknown_name("hyperparameter", key, hyperparameters),
                )
            )
        if agent.preset not in presets:
            continue
        if not unknown:
            tuned = agent.hyperparams == "tuned"
            # Tuned settings differ by env, so each env's are checked; the preset's are one.
            for env in [env for env in envs if env is not None] if tuned else [None]:
                try:
                    overrides = _agent_overrides(agent, env)
                except ValueError as error:  # no tuned settings for this env
                    issues.append(StudyIssue(("agents", index, "hyperparams"), str(error)))
                    continue
                problem = registry.agent_problem(agent.preset, overrides)
                if problem is not None:
                    issues.append(StudyIssue(("agents", index, "overrides"), problem))
        for env in envs:
            problem = env and registry.agent_action_space_problem(agent.preset, env.action_space)
            if problem:
                issues.append(StudyIssue(("agents", index, "preset"), f"{env.env_id}: {problem}"))
    known_envs = [env for env in envs if env is not None]
    params = tuple(_with_objective_names(spec, known_envs) for spec in study.scalarizers)
    weights = tuple(
        _check_scalarizer(index, spec, spec_params, known_envs, issues, runs)
        for index, (spec, spec_params) in enumerate(zip(study.scalarizers, params, strict=True))
    )
    if not issues and (problem := _runs_problem(study, weights, runs)):
        issues.append(StudyIssue((), problem))
    pareto_objectives = _check_pareto(study, known_envs, issues)
    if not issues:
        _check_agent_scalarizer_pairs(study, known_envs, params, weights, issues)
    if not issues:
        _check_replays(study, known_envs, issues)
    if study.search is not None and not issues:
        _check_search(study, known_envs, weights, issues)
    if issues:
        return None
    return LoadedStudy(study, tuple(known_envs), pareto_objectives, weights, params)


def _check_replays(study: Study, envs: list[EnvInfo], issues: list[StudyIssue]) -> None:
    """Each run's replay memory against limits.REPLAY_GIB, estimated as the agent would size
    it: otherwise a long run would fail only once it starts, after the study had begun."""
    from morl.agents import make_config
    from morl.agents.dqn.prioritized import PrioritizedReplayBuffer
    from morl.agents.replay import ReplayBuffer, replay_capacity, transition_bytes

    for index, agent in enumerate(study.agents):
        for env in envs:
            config = make_config(agent.preset, _agent_overrides(agent, env))
            shape = getattr(env.observation_space, "shape", None)
            if not hasattr(config, "buffer_size") or shape is None:
                continue  # an on-policy agent keeps one rollout, sized by n_steps
            steps = agent.steps or study.steps
            capacity = replay_capacity(config.buffer_size, config.batch_size, steps)
            continuous = getattr(env.action_space, "shape", ()) or ()
            prioritized = bool(getattr(config, "prioritized", False))
            overhead = (PrioritizedReplayBuffer if prioritized else ReplayBuffer).OVERHEAD_BYTES
            per_transition = overhead + transition_bytes(
                shape,
                len(env.objectives),
                tuple(continuous),
                action_dtype="float32" if continuous else "int64",
                per_objective_discounts=getattr(config, "objective_gammas", None) is not None,
            )
            problem = limits.replay_problem(capacity, per_transition)
            if problem is not None:
                where = ("agents", index, "steps") if agent.steps else ("steps",)
                if config.buffer_size is not None:
                    where = ("agents", index, "overrides", "buffer_size")
                issues.append(
                    StudyIssue(where, f"agent {agent.preset!r} on {env.env_id}: {problem}")
                )
                return


def _agent_overrides(agent: Any, env: EnvInfo | None) -> dict[str, Any]:
    """An agent entry's overrides on ``env``: its tuned settings there (if it asks for them)
    under its own overrides."""
    from morl.hyperparams import overrides_for

    env_id = env.env_id if env is not None else ""
    return overrides_for(agent.hyperparams, agent.preset, env_id, agent.overrides)


def _check_agent_scalarizer_pairs(
    study: Study,
    envs: list[EnvInfo],
    params: tuple[dict[str, Any], ...],
    weights: tuple[Any, ...],
    issues: list[StudyIssue],
) -> None:
    """Every agent must be able to train with every scalarizer (e.g. scalar mode needs a linear
    one); otherwise each such run would fail only once it starts."""
    from morl import scalarizers
    from morl.agents import make_config, recommended_num_envs

    built = []
    for spec, spec_params, points in zip(study.scalarizers, params, weights, strict=True):
        first = dict(spec_params) if points is None else {**spec_params, "weights": list(points[0])}
        built.append(scalarizers.get(spec.name, **first))
    entries = [scalarizer_entry_name(spec) for spec in study.scalarizers]
    names = list(dict.fromkeys(entries))
    for index, agent in enumerate(study.agents):
        if agent.scalarizers is not None:
            wrong = False
            for name in agent.scalarizers:
                if name not in entries:
                    message = unknown_name("scalarizer entry", name, names)
                elif entries.count(name) > 1:
                    message = (
                        f"{name!r} names {entries.count(name)} scalarizer entries; give them "
                        "labels to choose between them"
                    )
                else:
                    continue
                wrong = True
                issues.append(StudyIssue(("agents", index, "scalarizers"), message))
            if wrong:
                continue
        config = make_config(agent.preset, _agent_overrides(agent, envs[0] if envs else None))
        num_envs = study.num_envs or recommended_num_envs(agent.preset)
        if problem := config.num_envs_problem(num_envs):
            where = ("num_envs",) if study.num_envs else ("agents", index, "overrides")
            issues.append(StudyIssue(where, f"agent {agent.preset!r}: {problem}"))
        for position, scalarizer in enumerate(built):
            if agent.scalarizers is not None and entries[position] not in agent.scalarizers:
                continue
            problem = config.scalarizer_problem(scalarizer)
            if problem is not None:
                issues.append(
                    StudyIssue(
                        ("agents", index, "overrides"),
                        f"agent {agent.preset!r} cannot train with scalarizers[{position}]: "
                        f"{problem}",
                    )
                )


def scalarizer_entry_name(spec: ScalarizerSpec) -> str:
    """How ``agents[].scalarizers`` names a scalarizer entry: its label, else its name."""
    return spec.label or spec.name


def _with_objective_names(spec: ScalarizerSpec, envs: list[EnvInfo]) -> dict[str, Any]:
    """``spec.params``, plus the envs' objective names where the params name objectives.

    ``order: [landing, leg_first, shaping, fuel]`` only means something to a scalarizer that
    knows the names; the study knows them from the envs, so the file need not repeat them.
    Params that use no names are left as they are (and so keep their run ids).
    """
    params = dict(spec.params)
    names = {env.objectives for env in envs}
    if "objectives" in params or len(names) != 1:
        return params
    objectives = next(iter(names))
    if not _mentions(params, set(objectives)):
        return params
    from morl import scalarizers

    parameters = scalarizers.available().get(spec.name, {}).get("params", {})
    if "objectives" in parameters:
        params["objectives"] = list(objectives)
    return params


def _mentions(value: Any, names: set[str]) -> bool:
    # Whether an objective name appears anywhere in a params value, as a string or a key.
    if isinstance(value, str):
        return value in names
    if isinstance(value, dict):
        return any(_mentions(key, names) or _mentions(item, names) for key, item in value.items())
    if isinstance(value, list):
        return any(_mentions(item, names) for item in value)
    return False


def _check_env(
    index: int, env_id: str, kwargs: dict[str, Any], issues: list[StudyIssue]
) -> EnvInfo | None:
    if not registry.env_known(env_id):
        ids = registry.env_ids()
        morl_ids = [name for name in ids if name.startswith("morl/")]
        issues.append(
            StudyIssue(
                ("envs", index, "id"),
                f"unknown env {env_id!r}{suggest(env_id, ids)} (allowed: any registered gymnasium "
                f"id, e.g. {', '.join(morl_ids + ['CartPole-v1'])})",
            )
        )
        return None
    rendering = [(key, rendering_kwarg_problem(key)) for key in kwargs]
    for key, problem in rendering:
        if problem is not None:
            issues.append(StudyIssue(("envs", index, "kwargs", key), problem))
    if any(problem is not None for _, problem in rendering):
        return None
    from morl.envs.adapters import EnvCreationError, env_kwarg_names  # with the envs, as registry

    allowed = env_kwarg_names(env_id)
    unknown = [key for key in kwargs if allowed is not None and key not in allowed]
    for key in unknown:
        issues.append(
            StudyIssue(
                ("envs", index, "kwargs", key),
                unknown_name("env keyword argument", key, allowed or ()),
            )
        )
    if unknown:
        return None
    try:
        objectives, threshold, action_space, observations = registry.env_facts(env_id, kwargs)
        bounds = registry.env_return_bounds(env_id, kwargs)
    except EnvCreationError as error:  # gymnasium's refusal, already naming the env
        issues.append(StudyIssue(("envs", index, "kwargs" if kwargs else "id"), str(error)))
        return None
    except Exception as error:  # any failure to build the env is the user's to see
        text = f"cannot make {env_id}{' with these kwargs' if kwargs else ''}: {error}"
        issues.append(StudyIssue(("envs", index, "kwargs" if kwargs else "id"), text))
        return None
    return EnvInfo(env_id, dict(kwargs), objectives, threshold, action_space, bounds, observations)


def _check_scalarizer(
    index: int,
    spec: ScalarizerSpec,
    spec_params: dict[str, Any],
    envs: list[EnvInfo],
    issues: list[StudyIssue],
    runs: int,
) -> tuple[tuple[float, ...], ...] | None:
    where: Location = ("scalarizers", index)
    names = registry.scalarizer_names()
    if spec.name not in names:
        issues.append(StudyIssue((*where, "name"), unknown_name("scalarizer", spec.name, names)))
        return None
    if not envs:
        return None  # the envs have errors of their own; weights cannot be checked against them
    sweep_points = None
    dims = sorted({len(env.objectives) for env in envs})
    if spec.sweep is not None:
        if len(dims) != 1:
            issues.append(
                StudyIssue(
                    (*where, "sweep"),
                    "a weight sweep needs envs with the same "
                    f"number of objectives; these have {dims}",
                )
            )
            return None
        sweep_points = _sweep_points(spec, envs[0].objectives, (*where, "sweep"), issues, runs)
        if sweep_points is None:
            return None
        candidates = [
            ((*where, "sweep"), {**spec_params, "weights": list(w)}) for w in sweep_points
        ]
    else:
        candidates = [((*where, "params"), dict(spec_params))]
    for location, params in candidates:
        if "weights" in params and not _check_weights(
            params["weights"],
            (*location, "weights") if location[-1] == "params" else location,
            envs,
            issues,
        ):
            return None
        for env in envs:
            problem = registry.scalarizer_problem(spec.name, params, env.objectives)
            if problem is not None:
                issues.append(StudyIssue(location, problem))
                return None
    return sweep_points


def _check_weights(
    weights: Any, location: Location, envs: list[EnvInfo], issues: list[StudyIssue]
) -> bool:
    if not isinstance(weights, list) or not all(
        isinstance(w, (int, float)) and not isinstance(w, bool) for w in weights
    ):
        issues.append(
            StudyIssue(location, f"weights must be a list of numbers, got {describe(weights)}")
        )
        return False
    for position, weight in enumerate(weights):
        if not math.isfinite(weight) or weight < 0:
            issues.append(
                StudyIssue(
                    location,
                    f"weight {position} is {weight}; weights must be finite and non-negative",
                )
            )
            return False
    if sum(weights) <= 0:
        issues.append(StudyIssue(location, "the weights sum to 0; at least one must be positive"))
        return False
    for env in envs:
        if len(weights) != len(env.objectives):
            issues.append(
                StudyIssue(
                    location,
                    f"{len(weights)} weight{'s' if len(weights) != 1 else ''} given, but "
                    f"{env.env_id} has {len(env.objectives)} objective"
                    f"{'s' if len(env.objectives) != 1 else ''} ({', '.join(env.objectives)})",
                )
            )
            return False
    return True


def sweep_size(sweep: schema.WeightSweep, dim: int) -> int:
    """How many weight vectors ``sweep`` makes over ``dim`` objectives, without making them:
    a simplex grid has comb(partitions + dim - 1, dim - 1)."""
    if sweep.simplex is not None:
        return math.comb(sweep.simplex.partitions + dim - 1, dim - 1)
    if sweep.dirichlet is not None:
        return sweep.dirichlet.n
    if sweep.axis is not None:
        return len(sweep.axis.values)
    return len(sweep.explicit or ())


def _sweep_points(
    spec: ScalarizerSpec,
    objectives: tuple[str, ...],
    where: Location,
    issues: list[StudyIssue],
    runs: int,
) -> tuple[tuple[float, ...], ...] | None:
    from morl import scalarizers

    sweep = spec.sweep
    assert sweep is not None
    dim = len(objectives)
    # Counted before made: 1000 partitions of 4 objectives are 167,668,501 vectors.
    count = sweep_size(sweep, dim)
    if count > runs:
        if sweep.simplex is not None:
            field: Location = ("simplex", "partitions")
            made = f"{sweep.simplex.partitions:,} partitions of {dim} objectives make"
        elif sweep.dirichlet is not None:
            field, made = ("dirichlet", "n"), "n asks for"
        else:
            field, made = (sweep.kind,), "the sweep lists"
        issues.append(
            StudyIssue(
                (*where, *field),
                f"{made} {count:,} weight vectors, above the limit of {runs:,} "
                f"{limits.RUNS.what} (each vector is at least one run; "
                f"{limits.RUNS.how_to_raise()})",
            )
        )
        return None
    if sweep.simplex is not None:
        points = scalarizers.simplex_grid(dim, sweep.simplex.partitions)
    elif sweep.dirichlet is not None:
        d = sweep.dirichlet
        points = scalarizers.dirichlet_weights(dim, d.n, seed=d.seed, alpha=d.alpha)
    elif sweep.axis is not None:
        axis = sweep.axis.axis
        if isinstance(axis, str):
            if axis not in objectives:
                issues.append(
                    StudyIssue(
                        (*where, "axis", "axis"), unknown_name("objective", axis, objectives)
                    )
                )
                return None
            axis = objectives.index(axis)
        elif not 0 <= axis < dim:
            issues.append(
                StudyIssue(
                    (*where, "axis", "axis"),
                    f"axis {axis} is out of range; "
                    f"allowed: 0..{dim - 1} or one of {', '.join(objectives)}",
                )
            )
            return None
        if len(sweep.axis.base) != dim:
            issues.append(
                StudyIssue(
                    (*where, "axis", "base"),
                    f"{len(sweep.axis.base)} weights "
                    f"given, but the envs have {dim} objectives "
                    f"({', '.join(objectives)})",
                )
            )
            return None
        points = scalarizers.axis_sweep(sweep.axis.base, axis, sweep.axis.values)
    else:
        points = sweep.explicit
        for row, weights in enumerate(points or []):
            if not _check_weights(list(weights), (*where, "list", row), [], issues):
                return None
            if len(weights) != dim:
                issues.append(
                    StudyIssue(
                        (*where, "list", row),
                        f"{len(weights)} weights given, "
                        f"but the envs have {dim} objectives "
                        f"({', '.join(objectives)})",
                    )
                )
                return None
    return tuple(tuple(float(w) for w in row) for row in points)


def _check_search(
    study: Study, envs: list[EnvInfo], weights: tuple[Any, ...], issues: list[StudyIssue]
) -> None:
    """A search tunes one agent on one env under one scalarizer; its parameters must be the
    agent's hyperparameters with values its config accepts, and its metric must exist."""
    search = study.search
    assert search is not None
    for index, agent in enumerate(study.agents):
        if agent.steps is not None or agent.scalarizers is not None:
            field = "steps" if agent.steps is not None else "scalarizers"
            issues.append(
                StudyIssue(
                    ("agents", index, field),
                    f"a study with a search trains its one agent with the study's steps and "
                    f"scalarizer; remove agents[{index}].{field}",
                )
            )
    counts = {
        "envs": len(study.envs),
        "agents": len(study.agents),
        "scalarizers": sum(1 if points is None else len(points) for points in weights),
    }
    for key, count in counts.items():
        if count != 1:
            issues.append(
                StudyIssue(
                    (key,),
                    f"a study with a search tunes one agent on one env with one scalarizer; "
                    f"{key} gives {count} (run the other combinations as studies of their own)",
                )
            )
    if issues:
        return
    agent = study.agents[0]
    allowed = (*registry.agent_hyperparameters(agent.preset), *NETWORK_PARAMETERS)
    for name in search.parameters:
        if name not in allowed:
            issues.append(
                StudyIssue(
                    ("search", "parameters", name),
                    unknown_name(f"hyperparameter of {agent.preset!r}", name, allowed),
                )
            )
        elif name in agent.overrides:
            issues.append(
                StudyIssue(
                    ("search", "parameters", name),
                    f"{name!r} is both searched and set in agents[0].overrides; give it once",
                )
            )
    problem = network_parameters_problem(search.parameters, agent.overrides)
    if problem:
        issues.append(StudyIssue(("search", "parameters"), problem))
    if issues:
        return
    for name, overrides in extreme_overrides(search.parameters):
        problem = registry.agent_problem(agent.preset, {**agent.overrides, **overrides})
        if problem is not None:
            issues.append(
                StudyIssue(
                    ("search", "parameters", name),
                    f"{agent.preset!r} refuses {overrides}: {problem}",
                )
            )
    env = envs[0]
    objective = search.objective
    metrics = (*schema.NAMED_METRICS, *env.objectives)
    if objective.metric not in metrics:
        issues.append(
            StudyIssue(
                ("search", "objective", "metric"),
                unknown_name(f"metric of {env.env_id}", objective.metric, metrics),
            )
        )
    if objective.metric == "episodes_to_solve" and objective.threshold is None:
        if env.reward_threshold is None:
            issues.append(
                StudyIssue(
                    ("search", "objective", "threshold"),
                    f"{env.env_id} has no reward_threshold; give the score to reach as threshold",
                )
            )
    if search.pruner is not None and study.evaluation.every == 0:
        issues.append(
            StudyIssue(
                ("search", "pruner"),
                "pruning needs intermediate evaluations; set evaluation.every above 0",
            )
        )


def _check_bounds(
    pareto: Any, objectives: tuple[str, ...], envs: list[EnvInfo], issues: list[StudyIssue]
) -> None:
    """Normalisation needs bounds for every Pareto objective: given, or documented by each
    env; given bounds must each be [low, high] with low < high."""
    if pareto.bounds is not None:
        if not pareto.normalise:
            issues.append(
                StudyIssue(
                    ("pareto", "bounds"), "bounds are for normalise: true; set it or drop them"
                )
            )
        if len(pareto.bounds) != len(objectives):
            issues.append(
                StudyIssue(
                    ("pareto", "bounds"),
                    f"{len(pareto.bounds)} [low, high] pairs given, but there are "
                    f"{len(objectives)} Pareto objectives ({', '.join(objectives)})",
                )
            )
        for index, (low, high) in enumerate(pareto.bounds):
            if not low < high:
                issues.append(
                    StudyIssue(
                        ("pareto", "bounds", index),
                        f"low ({low:g}) must be below high ({high:g})",
                    )
                )
        return
    if pareto.normalise:
        for env in envs:
            if env.return_bounds is None:
                issues.append(
                    StudyIssue(
                        ("pareto", "normalise"),
                        f"{env.env_id} documents no bounds of its returns; give them as "
                        "pareto.bounds: [[low, high], ...], one pair per Pareto objective",
                    )
                )


def _check_pareto(study: Study, envs: list[EnvInfo], issues: list[StudyIssue]) -> tuple[str, ...]:
    pareto = study.pareto
    if not envs or pareto is None:
        return ()
    if pareto.objectives is None:
        sets = {env.objectives for env in envs}
        if len(sets) != 1:
            issues.append(
                StudyIssue(
                    ("pareto",),
                    "the envs have different objectives; list the "
                    "ones to compare in pareto.objectives",
                )
            )
            return ()
        objectives = envs[0].objectives
    else:
        objectives = tuple(pareto.objectives)
        for position, name in enumerate(objectives):
            if name in objectives[:position]:
                issues.append(
                    StudyIssue(
                        ("pareto", "objectives", position),
                        f"{name!r} is listed twice; each Pareto objective may appear once",
                    )
                )
                continue
            for env in envs:
                if name not in env.objectives:
                    issues.append(
                        StudyIssue(
                            ("pareto", "objectives", position),
                            unknown_name(f"objective of {env.env_id}", name, env.objectives),
                        )
                    )
                    break
    _check_bounds(pareto, objectives, envs, issues)
    if pareto.known_front:
        for env in envs:
            if env.env_id not in KNOWN_FRONT_ENVS:
                issues.append(
                    StudyIssue(
                        ("pareto", "known_front"),
                        f"{env.env_id} has no known optimal front, so IGD and maximum utility "
                        "loss cannot be computed for it (envs with one: "
                        f"{', '.join(KNOWN_FRONT_ENVS)}; or set known_front: false)",
                    )
                )
    # The analysis makes this grid of weights for expected utility: counted before it exists.
    grid = math.comb(pareto.utility_partitions + len(objectives) - 1, len(objectives) - 1)
    subject = (
        f"{pareto.utility_partitions:,} partitions of {len(objectives)} objectives "
        f"({grid:,} weight vectors)"
    )
    if problem := limits.UTILITY_WEIGHTS.problem(grid, subject):
        issues.append(StudyIssue(("pareto", "utility_partitions"), problem))
    if len(pareto.reference) != len(objectives):
        issues.append(
            StudyIssue(
                ("pareto", "reference"),
                f"{len(pareto.reference)} value{'s' if len(pareto.reference) != 1 else ''} "
                "given, but "
                f"there {'are' if len(objectives) != 1 else 'is'} {len(objectives)} Pareto "
                f"objective{'s' if len(objectives) != 1 else ''} ({', '.join(objectives)})",
            )
        )
    return objectives
