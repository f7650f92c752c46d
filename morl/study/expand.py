"""Expand a validated study into its runs: envs x agents x scalarizers (sweeps spread) x seeds.

Each run's id is a hash of what its results depend on, resolved: the agent's hyperparameters as
its preset and overrides give them today, the scalarizer's weights, the env, seed and budget, and
the results format. So the id is the same on every machine and in every session, and a run whose
resolved settings change (a preset's default, say) gets a new id instead of being mixed with
results of the old settings. Settings that only say how a run executes (device, backend, torch
threads) are left out: a run moved to a GPU is still the same run.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass, field
from typing import Any

from morl.study.schema import Study
from morl.study.validate import LoadedStudy, scalarizer_entry_name

RESULTS_FORMAT = 2
"""Version of what a run folder holds and how its id is made; bump it when either changes.

Format 1 hashed the unresolved preset name and overrides."""

EXECUTION_ONLY = ("backend", "device", "torch_threads")
"""Agent hyperparameters (and run settings) that change how a run executes, not its results."""

LATER_OPTIONS: dict[str, Any] = {
    "envelope": False,
    "envelope_weights": 4,
    "homotopy_start": 0.0,
    "homotopy_end": 1.0,
    "homotopy_steps": None,
    "epsilon_decay": 0.995,
    "random_steps": 0,
}
"""Hyperparameters added after results format 2, at the default that trains exactly as before
they existed: left out of the identity at that value, so that earlier runs keep their ids."""

LATER_OPTIONS_OF: dict[str, dict[str, Any]] = {
    "dqn_family": {
        "init": "glorot",
        "anneal_learning_rate": False,
        "action_gap": 0.0,
        "objective_gammas": None,
        "priority_source": "td_error",
        "priority_initial": None,
        "priority_beta_end": 1.0,
        "priority_stratified": True,
        "bootstrap_gradient": False,
        "bootstrap_truncated": True,
        "gpi_ls": False,
        "steps_per_weight": 10000,
        "weight_budget": None,
        "gpi_eval_episodes": 5,
        "gpi_corner_weights": 4,
    },
    "actor_critic": {"bootstrap_truncated": True, "init": "orthogonal"},
    "ddpg_family": {"n_step": 1, "anneal_learning_rate": False, "greedy_actor": "online"},
}
"""As ``LATER_OPTIONS``, for one algorithm's options only (another algorithm may have had a
hyperparameter of the same name from the start, which its ids hash)."""

EARLIER_TRAINING: dict[str, Any] = {"bootstrap_truncated": True, "bootstrap_gradient": False}
"""The two options by which the thesis presets left the DQN family's earlier training (time
limits bootstrapped, the semi-gradient). Settings that spell one out at its earlier value (the
tuned ones, CleanRL's) train as they did before it existed, so the override is not counted
among the names overridden, and their runs keep their ids."""

LATER_RUN_FIELDS: dict[str, Any] = {"max_episodes": None}
"""TrainConfig fields added after results format 2, at the default that trains as before they
existed: left out of the identity at that value, so that earlier runs keep their ids."""

LATER_ENV_OPTIONS: dict[str, Any] = {"observe_rest": False, "reward_layout": "morl"}
"""Env keyword arguments added after results format 2, at the default that gives the env as it
was before they existed: left out of a run's env settings at that value, so that earlier runs
keep their ids."""


@dataclass(frozen=True)
class RunSpec:
    """One run of a study: its id, its training config (TrainConfig.to_dict form), its labels."""

    run_id: str
    config: dict[str, Any]
    agent: str  # the agent's label: its preset, unless the study names or tells apart entries
    scalarizer_label: str
    seed: int
    env_label: str  # the env's label: its id, unless the study names or tells apart entries
    # Every agent hyperparameter as the driver resolves it; workers train exactly these.
    hyperparameters: dict[str, Any] = field(default_factory=dict)
    # A search's pruning callback for the worker (morl.study.search.PruningCheck), or None.
    pruning: Any = field(default=None, compare=False)
    # Mid-run checkpoints: (the run's partial folder, steps between checkpoints or None for the
    # run's default), or None to train in memory only (see ResultsLayout.partial_dir).
    checkpoint: tuple[str, int | None] | None = field(default=None, compare=False)

    @property
    def env_id(self) -> str:
        """The run's env id."""
        return self.config["env_id"]

    @property
    def identity(self) -> dict[str, Any]:
        """What the run id hashes (see ``run_identity``)."""
        return run_identity(self.config, self.hyperparameters or None)


def resolved_hyperparameters(config: dict[str, Any]) -> dict[str, Any]:
    """Every agent hyperparameter of a run config: its preset's values with its overrides."""
    from morl.agents import make_config

    return make_config(config["agent"], config.get("overrides") or {}).to_dict()


def run_identity(
    config: dict[str, Any], hyperparameters: dict[str, Any] | None = None
) -> dict[str, Any]:
    """What a run's results depend on, resolved, as canonical JSON values; its id hashes this.

    ``config`` is a TrainConfig dict; ``hyperparameters`` its resolved agent hyperparameters
    (resolved here when not given).
    """
    from morl import scalarizers

    resolved = resolved_hyperparameters(config) if hyperparameters is None else hyperparameters
    scalarizer = config.get("scalarizer")
    weights = None
    if scalarizer is not None:
        built = scalarizers.from_config(scalarizer)
        # A preset such as "thesis" has no params; its weights are what the run optimises.
        weights = None if built.weights is None else [float(w) for w in built.weights]
    identity = {
        key: value
        for key, value in config.items()
        if key not in ("overrides", *EXECUTION_ONLY)
        # A run field added later, at the default that trains exactly as before it existed.
        and not (key in LATER_RUN_FIELDS and value == LATER_RUN_FIELDS[key])
    }
    # The env's defaults too: a changed default (a reward convention, say) changes the results.
    from morl.study.registry import env_settings

    settings = env_settings(config["env_id"], config.get("env_kwargs") or {})
    identity["env_settings"] = _without_later_defaults(settings, LATER_ENV_OPTIONS)
    if identity.get("num_envs") is None:  # the preset's choice, which may change
        from morl.agents import recommended_num_envs

        identity["num_envs"] = recommended_num_envs(config["agent"])
    from morl.agents import algorithm_of

    later = {**LATER_OPTIONS, **LATER_OPTIONS_OF.get(algorithm_of(config["agent"]).name, {})}
    identity.update(
        {
            "results_format": RESULTS_FORMAT,
            # The names overridden keep two entries apart that resolve alike (``dqn`` and
            # ``dqn`` with a default repeated as an override): each has its own label and runs.
            "overridden": sorted(
                key
                for key, value in (config.get("overrides") or {}).items()
                if key not in EXECUTION_ONLY
                and not (key in EARLIER_TRAINING and value == EARLIER_TRAINING[key])
            ),
            "hyperparameters": _without_later_defaults(
                {key: value for key, value in resolved.items() if key not in EXECUTION_ONLY},
                later,
            ),
            "scalarizer_weights": weights,
        }
    )
    return identity


def _without_later_defaults(values: dict[str, Any], later: dict[str, Any]) -> dict[str, Any]:
    """``values`` less the options added later (``later``) that sit at their old default."""
    return {
        key: value for key, value in values.items() if not (key in later and value == later[key])
    }


def run_id(config: dict[str, Any], hyperparameters: dict[str, Any] | None = None) -> str:
    """A stable id: the first 12 hex digits of the SHA-256 of the run identity's canonical JSON.

    Canonical JSON (sorted keys, no spaces, no NaN) hashes alike in every process and session.
    """
    identity = run_identity(config, hyperparameters)
    canonical = json.dumps(identity, sort_keys=True, separators=(",", ":"), allow_nan=False)
    return hashlib.sha256(canonical.encode("utf-8")).hexdigest()[:12]


def format_weights(weights: list[float] | tuple[float, ...]) -> str:
    """Weights written compactly for labels: ``[5,50,1,1]``."""
    return "[" + ",".join(f"{float(w):g}" for w in weights) + "]"


def _distinct_labels(items: list[tuple[str, dict[str, Any], dict[str, Any]]]) -> list[str]:
    """Labels for ``(label, identity, shown)`` items, in order, that differ where items differ.

    Tables and plots group runs by label, so two different entries (two lexicographic orders,
    or one agent preset with two learning rates) must not share one: such a label gets the
    ``shown`` parameters that tell the entries apart, as ``label{key=value;...}``.
    """
    identities: dict[str, set[str]] = {}
    for label, identity, _ in items:
        identities.setdefault(label, set()).add(json.dumps(identity, sort_keys=True))
    labels = []
    for label, _, shown in items:
        if len(identities[label]) > 1 and shown:  # the entry with nothing to show keeps it
            parts = ";".join(f"{key}={_compact(value)}" for key, value in sorted(shown.items()))
            label = f"{label}{{{parts}}}"
        labels.append(label)
    return labels


def env_labels(study: Study) -> list[str]:
    """The label of each env of ``study``: its ``label``, else its id (with kwargs if needed)."""
    return _distinct_labels(
        [(env.label or env.id, {"id": env.id, **env.kwargs}, env.kwargs) for env in study.envs]
    )


def agent_labels(study: Study) -> list[str]:
    """The label of each agent of ``study``: its ``label``, else its preset (with overrides if
    two entries share the preset)."""
    return _distinct_labels(
        [
            (
                agent.label or _agent_name(agent),
                {
                    "preset": agent.preset,
                    "hyperparams": agent.hyperparams,
                    **agent.overrides,
                    **_budget(agent),
                },
                {**agent.overrides, **_budget(agent)},
            )
            for agent in study.agents
        ]
    )


def _budget(agent: Any) -> dict[str, Any]:
    # An entry's own steps or episodes tell it apart from one on the study's budget.
    budget = {} if agent.steps is None else {"steps": agent.steps}
    return budget if agent.episodes is None else {**budget, "episodes": agent.episodes}


def _agent_name(agent: Any) -> str:
    # A tuned agent is told apart from its preset's defaults by name.
    return agent.preset if agent.hyperparams == "preset" else f"{agent.preset}-tuned"


def _compact(value: Any) -> str:
    # A parameter value for a label: [landing,fuel], {landing:50}, 0.5 (no JSON quotes).
    if isinstance(value, dict):
        return "{" + ",".join(f"{k}:{_compact(v)}" for k, v in value.items()) + "}"
    if isinstance(value, (list, tuple)):
        return "[" + ",".join(_compact(v) for v in value) + "]"
    if isinstance(value, float):
        return f"{value:g}"
    return str(value)


# Scalarizer labels show the weights already, and objective names add nothing.
_IN_LABEL = ("objectives", "weights")


def expand(loaded: LoadedStudy) -> list[RunSpec]:
    """Every run of the study, in grid order (env, agent, scalarizer, weights, seed)."""
    study = loaded.study
    scalarizers: list[tuple[str, dict[str, Any]]] = []
    entries: list[str] = []  # the entry each expanded scalarizer came from
    for spec, spec_params, points in zip(
        study.scalarizers, loaded.params, loaded.weights, strict=True
    ):
        base_label = spec.label or spec.name
        entries += [scalarizer_entry_name(spec)] * (1 if points is None else len(points))
        if points is None:
            label = base_label
            if spec.label is None and "weights" in spec_params:
                label = f"{spec.name}{format_weights(spec_params['weights'])}"
            scalarizers.append((label, {"name": spec.name, "params": dict(spec_params)}))
        else:
            for weights in points:
                params = {**spec_params, "weights": [float(w) for w in weights]}
                scalarizers.append(
                    (
                        f"{base_label}{format_weights(weights)}",
                        {"name": spec.name, "params": params},
                    )
                )
    scalarizer_labels = _distinct_labels(
        [
            (label, config, {k: v for k, v in config["params"].items() if k not in _IN_LABEL})
            for label, config in scalarizers
        ]
    )
    from morl.agents import make_config
    from morl.hyperparams import overrides_for

    runs: dict[str, RunSpec] = {}
    for env, env_label in zip(study.envs, env_labels(study), strict=True):
        for agent, agent_label in zip(study.agents, agent_labels(study), strict=True):
            # Tuned settings are the env's, under the entry's own overrides; the run's config
            # records them as overrides, so that it reads as what it trained.
            overrides = overrides_for(agent.hyperparams, agent.preset, env.id, agent.overrides)
            hyperparameters = make_config(agent.preset, overrides).to_dict()
            for label, (_, scalarizer), entry in zip(
                scalarizer_labels, scalarizers, entries, strict=True
            ):
                if agent.scalarizers is not None and entry not in agent.scalarizers:
                    continue
                for seed in study.seeds:
                    config = {
                        "env_id": env.id,
                        "env_kwargs": dict(env.kwargs),
                        "agent": agent.preset,
                        "overrides": dict(overrides),
                        "scalarizer": scalarizer,
                        "seed": seed,
                        "steps": agent.steps or study.steps,
                        "eval_every": study.evaluation.every,
                        "eval_episodes": study.evaluation.episodes,
                        "num_envs": study.num_envs,
                        "device": study.device,
                    }
                    if agent.episodes is not None:
                        config["max_episodes"] = agent.episodes
                    spec = RunSpec(
                        run_id(config, hyperparameters),
                        config,
                        agent_label,
                        label,
                        seed,
                        env_label,
                        hyperparameters,
                    )
                    # Overlapping sweeps can name one config twice; it runs once.
                    runs.setdefault(spec.run_id, spec)
    return list(runs.values())
