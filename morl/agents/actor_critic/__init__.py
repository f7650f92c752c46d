"""The on-policy actor-critic core: A2C, PPO and the course report's variants (one-step, n-step
and full returns)."""
