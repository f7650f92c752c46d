"""DQN-family agents: one off-policy learner core whose options give every variant."""

from morl.agents.config import AgentConfig, UnknownHyperparameterError
from morl.agents.learner import NonFiniteLossError, OffPolicyLearner, epsilon_at
from morl.agents.presets import PRESETS, UnknownPresetError, available_presets, make_config

__all__ = [
    "PRESETS",
    "AgentConfig",
    "NonFiniteLossError",
    "OffPolicyLearner",
    "UnknownHyperparameterError",
    "UnknownPresetError",
    "available_presets",
    "epsilon_at",
    "make_config",
]
