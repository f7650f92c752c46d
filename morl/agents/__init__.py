"""Agents: the DQN family (one off-policy learner core) and the on-policy actor-critic core
(A2C, PPO and the course report's variants), behind one protocol and one registry of presets."""

from morl.agents.config import AgentConfig, UnknownHyperparameterError
from morl.agents.learner import NonFiniteLossError, OffPolicyLearner, epsilon_at
from morl.agents.on_policy import OnPolicyLearner
from morl.agents.on_policy_config import OnPolicyConfig
from morl.agents.presets import PRESETS
from morl.agents.protocol import Agent, VectorStep
from morl.agents.registry import (
    ALGORITHMS,
    UnknownPresetError,
    algorithm_of,
    available_presets,
    make_agent,
    make_config,
    preset_names,
    recommended_num_envs,
)

__all__ = [
    "ALGORITHMS",
    "PRESETS",
    "Agent",
    "AgentConfig",
    "NonFiniteLossError",
    "OffPolicyLearner",
    "OnPolicyConfig",
    "OnPolicyLearner",
    "UnknownHyperparameterError",
    "UnknownPresetError",
    "VectorStep",
    "algorithm_of",
    "available_presets",
    "epsilon_at",
    "make_agent",
    "make_config",
    "preset_names",
    "recommended_num_envs",
]
