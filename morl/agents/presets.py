"""Named presets of the DQN family: each is a set of options of the one off-policy learner.

The flat namespace of every algorithm's presets is ``morl.agents.registry``."""

from __future__ import annotations

from types import MappingProxyType
from typing import Any

# The thesis's settings are AgentConfig's defaults; a preset names only what it changes.
PRESETS: MappingProxyType[str, MappingProxyType[str, Any]] = MappingProxyType(
    {
        "basic_dqn": MappingProxyType({"use_target_network": False}),
        "dqn": MappingProxyType({}),
        "double_dqn": MappingProxyType({"double_q": True}),
        "dueling_dqn": MappingProxyType({"dueling": True}),
        "pdqn": MappingProxyType({"prioritized": True}),
        "n_step_dqn": MappingProxyType({"n_step": 3}),
        "envelope": MappingProxyType(
            {
                "envelope": True,
                "hidden_sizes": (256, 256),
                "learning_rate": 3e-4,
                "batch_size": 64,
                "train_every": 1,
                "target_update_every": 200,
                "max_grad_norm": 1.0,
                "prioritized": True,
                "learning_starts": 100,
                # 3-step returns carry the lander's sparse landing reward back faster. They
                # are off-policy for every weight but the episode's own, as n-step DQN's are
                # for its greedy policy; chosen on held-out seeds (benchmarks/RESULTS.md,
                # "3-step returns").
                "n_step": 3,
            }
        ),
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
        "envelope": "Envelope Q-learning: one weight-conditioned Q(s, w) for every linear "
        "preference (multi-policy), with prioritized replay and 3-step returns",
    }
)
