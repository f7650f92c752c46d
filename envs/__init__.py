"""Environments of morl: the pymunk multi-objective lunar lander, registered with Gymnasium.

Importing this package registers ``morl/MOLunarLander-v0`` (``Discrete(4)`` actions) and
``morl/MOLunarLanderContinuous-v0`` (``Box(-1, 1, (2,))`` actions), each limited to 1000 steps.
``gymnasium.make`` makes them without the passive env checker (as MO-Gymnasium's ``make``
does): it expects scalar rewards and would warn at every step. ``gymnasium.make_vec(id,
num_envs=n)`` returns a :class:`VectorRewardSyncVectorEnv`, whose rewards have shape (n, 4).
"""

from __future__ import annotations

import gymnasium

from morl.envs.adapters import VectorRewardSyncVectorEnv
from morl.envs.lunar_lander import (
    MO_GYMNASIUM_OBJECTIVES,
    OBJECTIVES,
    InvalidActionError,
    MOLunarLander,
)

__all__ = [
    "DISCRETE_ID",
    "CONTINUOUS_ID",
    "MO_GYMNASIUM_OBJECTIVES",
    "OBJECTIVES",
    "InvalidActionError",
    "MOLunarLander",
    "VectorRewardSyncVectorEnv",
]

DISCRETE_ID = "morl/MOLunarLander-v0"
CONTINUOUS_ID = "morl/MOLunarLanderContinuous-v0"
# MountainCar-v0 with the course report's state discretisation and 500-step limit.
DISCRETISED_MOUNTAINCAR_ID = "morl/MountainCarDiscretised-v0"
MAX_EPISODE_STEPS = 1000
# Gymnasium's "solved" score, on the return scalarized with Gymnasium's weights (1, 0, 1, 1).
REWARD_THRESHOLD = 200.0


def _register() -> None:
    for env_id, continuous in ((DISCRETE_ID, False), (CONTINUOUS_ID, True)):
        if env_id in gymnasium.registry:
            continue
        gymnasium.register(
            id=env_id,
            entry_point="morl.envs.lunar_lander:MOLunarLander",
            vector_entry_point="morl.envs.adapters:lander_vector_env",
            max_episode_steps=MAX_EPISODE_STEPS,
            disable_env_checker=True,
            reward_threshold=REWARD_THRESHOLD,
            kwargs={"continuous": continuous},
        )


_register()
if DISCRETISED_MOUNTAINCAR_ID not in gymnasium.registry:
    # The time limit is the wrapped env's own (500), applied inside the entry point.
    gymnasium.register(
        id=DISCRETISED_MOUNTAINCAR_ID,
        entry_point="morl.envs.wrappers:make_discretised_mountaincar",
        disable_env_checker=True,
        reward_threshold=-110.0,
    )
