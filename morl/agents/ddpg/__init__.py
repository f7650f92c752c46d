"""The deterministic actor-critic core: DDPG and TD3."""
