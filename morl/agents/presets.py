"""Named agent presets: each is a set of options of the one learner core."""

from __future__ import annotations

from types import MappingProxyType
from typing import Any

from morl.agents.config import AgentConfig

# The thesis's settings are AgentConfig's defaults; a preset names only what it changes.
PRESETS: MappingProxyType[str, MappingProxyType[str, Any]] = MappingProxyType(
    {
        "basic_dqn": MappingProxyType({"use_target_network": False}),
        "dqn": MappingProxyType({}),
        "double_dqn": MappingProxyType({"double_q": True}),
        "dueling_dqn": MappingProxyType({"dueling": True}),
        "pdqn": MappingProxyType({"prioritized": True}),
        "n_step_dqn": MappingProxyType({"n_step": 3}),
    }
)

PRESET_DESCRIPTIONS: MappingProxyType[str, str] = MappingProxyType(
    {
        "basic_dqn": "replay, no target network (bootstraps from the online network)",
        "dqn": "replay and a target network updated every target_update_every steps",
        "double_dqn": "dqn with double Q-learning targets",
        "dueling_dqn": "dqn with a dueling value/advantage head",
        "pdqn": "dqn with proportional prioritized replay (sum tree, alpha, annealed beta)",
        "n_step_dqn": "dqn with 3-step returns",
    }
)


class UnknownPresetError(KeyError):
    """A preset name that does not exist; the message lists the presets."""

    def __str__(self) -> str:
        return str(self.args[0]) if self.args else ""


def available_presets() -> dict[str, str]:
    """Preset names and what each one is."""
    return dict(PRESET_DESCRIPTIONS)


def make_config(preset: str = "dqn", overrides: dict[str, Any] | None = None) -> AgentConfig:
    """The AgentConfig of ``preset`` with ``overrides`` (hyperparameters by name) applied."""
    if preset not in PRESETS:
        raise UnknownPresetError(
            f"unknown agent preset {preset!r}; available: {', '.join(PRESETS)}"
        )
    merged = dict(PRESETS[preset])
    merged.update(overrides or {})
    return AgentConfig().with_overrides(merged)
