"""Expand a validated study into its runs: envs x agents x scalarizers (sweeps spread) x seeds.

Each run's id is a hash of its resolved training config, so the id is the same on every machine
and in every session, and a run whose config changes gets a new id instead of overwriting one.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass
from typing import Any

from morl.study.validate import LoadedStudy


@dataclass(frozen=True)
class RunSpec:
    """One run of a study: its id, its training config (TrainConfig.to_dict form), its labels."""

    run_id: str
    config: dict[str, Any]
    agent: str
    scalarizer_label: str
    seed: int

    @property
    def env_id(self) -> str:
        """The run's env id."""
        return self.config["env_id"]


def run_id(config: dict[str, Any]) -> str:
    """A stable id: the first 12 hex digits of the SHA-256 of the config's canonical JSON."""
    canonical = json.dumps(config, sort_keys=True, separators=(",", ":"), allow_nan=False)
    return hashlib.sha256(canonical.encode("utf-8")).hexdigest()[:12]


def format_weights(weights: list[float] | tuple[float, ...]) -> str:
    """Weights written compactly for labels: ``[5,50,1,1]``."""
    return "[" + ",".join(f"{float(w):g}" for w in weights) + "]"


def expand(loaded: LoadedStudy) -> list[RunSpec]:
    """Every run of the study, in grid order (env, agent, scalarizer, weights, seed)."""
    study = loaded.study
    scalarizers: list[tuple[str, dict[str, Any]]] = []
    for spec, points in zip(study.scalarizers, loaded.weights, strict=True):
        base_label = spec.label or spec.name
        if points is None:
            label = base_label
            if spec.label is None and "weights" in spec.params:
                label = f"{spec.name}{format_weights(spec.params['weights'])}"
            scalarizers.append((label, {"name": spec.name, "params": dict(spec.params)}))
        else:
            for weights in points:
                params = {**spec.params, "weights": [float(w) for w in weights]}
                scalarizers.append(
                    (
                        f"{base_label}{format_weights(weights)}",
                        {"name": spec.name, "params": params},
                    )
                )
    runs: dict[str, RunSpec] = {}
    for env in study.envs:
        for agent in study.agents:
            for label, scalarizer in scalarizers:
                for seed in study.seeds:
                    config = {
                        "env_id": env.id,
                        "env_kwargs": dict(env.kwargs),
                        "agent": agent.preset,
                        "overrides": dict(agent.overrides),
                        "scalarizer": scalarizer,
                        "seed": seed,
                        "steps": study.steps,
                        "eval_every": study.evaluation.every,
                        "eval_episodes": study.evaluation.episodes,
                        "num_envs": study.num_envs,
                        "device": study.device,
                    }
                    spec = RunSpec(run_id(config), config, agent.preset, label, seed)
                    # Overlapping sweeps can name one config twice; it runs once.
                    runs.setdefault(spec.run_id, spec)
    return list(runs.values())
