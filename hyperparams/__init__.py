"""Tuned hyperparameters per algorithm and env: ``morl train --hyperparams tuned`` and
``hyperparams: tuned`` on a study's agent.

One YAML file per algorithm (``dqn_family.yaml``, ...), keyed by env id. Each entry names its
source (a published setting or a morl search, with the figure it reached there), the budget it
was made for, and its settings: agent hyperparameters that replace the preset's defaults; an
entry's ``presets`` refine them for single presets, each with its own source. A preset's own
options stay (``pdqn`` keeps prioritized replay), and explicit overrides win over tuned ones. The presets' defaults remain the thesis's settings, for reproduction.
"""

from __future__ import annotations

from functools import cache
from pathlib import Path
from typing import Any

import yaml

CHOICES = ("preset", "tuned")
"""What ``--hyperparams`` takes: the preset's own defaults, or the tuned settings."""


class NoTunedSettingsError(ValueError):
    """No tuned settings exist for this algorithm and env."""


@cache
def _table(algorithm: str) -> dict[str, Any]:
    path = Path(__file__).with_name(f"{algorithm}.yaml")
    if not path.is_file():
        return {}
    return yaml.safe_load(path.read_text(encoding="utf-8")) or {}


def _algorithm(preset: str) -> str:
    from morl.agents import algorithm_of  # lazy: torch; the tables themselves are plain YAML

    return algorithm_of(preset).name


def tuned_envs(preset: str) -> tuple[str, ...]:
    """The env ids with tuned settings for ``preset``'s algorithm."""
    return tuple(sorted(_table(_algorithm(preset))))


def tuned_entry(preset: str, env_id: str) -> dict[str, Any]:
    """The tuned entry (source, steps, settings) for ``preset``'s algorithm on ``env_id``."""
    algorithm = _algorithm(preset)
    table = _table(algorithm)
    if env_id not in table:
        known = ", ".join(sorted(table)) or "none"
        raise NoTunedSettingsError(
            f"no tuned settings of {algorithm} ({preset!r}) for {env_id!r} (tuned envs: "
            f"{known}); use the preset's defaults, or tune them with a study's search block"
        )
    return table[env_id]


def tuned_settings(preset: str, env_id: str) -> dict[str, Any]:
    """The tuned hyperparameters for ``preset`` on ``env_id`` (NoTunedSettingsError if none):
    the entry's settings, with its refinements for this preset on top."""
    entry = tuned_entry(preset, env_id)
    refined = (entry.get("presets") or {}).get(preset, {}).get("settings", {})
    return {**entry["settings"], **refined}


def overrides_for(
    choice: str, preset: str, env_id: str, overrides: dict[str, Any] | None = None
) -> dict[str, Any]:
    """The overrides a run trains: the tuned settings under ``choice == "tuned"``, with the
    explicit ``overrides`` on top."""
    if choice not in CHOICES:
        raise ValueError(f"hyperparams {choice!r} is unknown (allowed: {', '.join(CHOICES)})")
    base = tuned_settings(preset, env_id) if choice == "tuned" else {}
    return {**base, **(overrides or {})}
