"""Feeding an off-policy learner random one-env transitions: what several tests train on when
the data need not come from an environment."""

from __future__ import annotations

import numpy as np

from morl.agents.protocol import VectorStep


def feed(agent, steps: int, seed: int = 0, done_rate: float = 0.05) -> None:
    """``steps`` transitions of standard-normal observations and rewards, the agent's own
    actions, and episodes that terminate with probability ``done_rate`` at each step."""
    rng = np.random.default_rng(seed)
    obs_dim, reward_dim = agent.obs_shape[0], agent.reward_dim
    for _ in range(steps):
        obs = rng.standard_normal((1, obs_dim)).astype(np.float32)
        agent.observe(
            VectorStep(
                obs,
                agent.act(obs),
                rng.standard_normal((1, reward_dim)).astype(np.float32),
                rng.standard_normal((1, obs_dim)).astype(np.float32),
                np.array([rng.random() < done_rate]),
                np.zeros(1, bool),
            )
        )
