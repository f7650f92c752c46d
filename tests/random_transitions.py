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


def random_steps(count: int, obs_dim: int, num_actions: int, reward_dim: int, num_envs=1, seed=0):
    """``count`` vector steps of ``num_envs`` envs with standard-normal observations and
    rewards and random actions; every env's episode terminates at each 7th step and is
    truncated at each 11th."""
    rng = np.random.default_rng(seed)
    for t in range(count):
        obs = rng.standard_normal((num_envs, obs_dim)).astype(np.float32)
        yield VectorStep(
            obs=obs,
            actions=rng.integers(0, num_actions, num_envs),
            rewards=rng.standard_normal((num_envs, reward_dim)).astype(np.float32),
            next_obs=rng.standard_normal((num_envs, obs_dim)).astype(np.float32),
            terminated=np.array([t % 7 == 6] * num_envs),
            truncated=np.array([t % 11 == 10] * num_envs),
        )
