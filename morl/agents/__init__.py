"""Agents: the DQN family (one off-policy learner core), the on-policy actor-critic core (A2C,
PPO and the course report's variants) and the deterministic actor-critic core (DDPG, TD3),
behind one protocol and one registry of presets."""

from morl.agents.actor_critic.config import OnPolicyConfig
from morl.agents.actor_critic.learner import OnPolicyLearner
from morl.agents.ddpg.config import DDPG_PRESETS, DDPGConfig
from morl.agents.ddpg.learner import DDPGLearner
from morl.agents.dqn.config import DQNConfig
from morl.agents.dqn.learner import DQNLearner, epsilon_at
from morl.agents.dqn.presets import PRESETS
from morl.agents.hyperparameters import UnknownHyperparameterError
from morl.agents.protocol import Agent, NonFiniteLossError, VectorStep
from morl.agents.registry import (
    ALGORITHMS,
    UnknownPresetError,
    algorithm_of,
    available_presets,
    forms_auto_populations,
    make_agent,
    make_config,
    make_population,
    population_problem,
    preset_names,
    recommended_num_envs,
    scalarizers_in_words,
)

__all__ = [
    "ALGORITHMS",
    "DDPG_PRESETS",
    "PRESETS",
    "Agent",
    "DQNConfig",
    "DDPGConfig",
    "DDPGLearner",
    "NonFiniteLossError",
    "DQNLearner",
    "OnPolicyConfig",
    "OnPolicyLearner",
    "UnknownHyperparameterError",
    "UnknownPresetError",
    "VectorStep",
    "algorithm_of",
    "available_presets",
    "forms_auto_populations",
    "epsilon_at",
    "make_agent",
    "make_config",
    "make_population",
    "population_problem",
    "preset_names",
    "recommended_num_envs",
    "scalarizers_in_words",
]
