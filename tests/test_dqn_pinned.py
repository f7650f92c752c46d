"""DQN results are pinned: a short seeded run ends on exactly these parameters.

The checksums were taken before the training loop became a collector with callbacks around an
agent protocol; any refactor of the loop, the env batch or the learner must leave them equal.
A change that alters results on purpose (a new default, a fixed bug) updates them and says so
in its commit.
"""

from __future__ import annotations

import hashlib

import pytest
import torch

from morl.agents.checkpoint import load_agent
from morl.train import TrainConfig, train


@pytest.mark.parametrize(
    ("agent", "num_envs", "checksum", "utility"),
    [
        ("dqn", 1, "5b7c8d20c1938f30", 111.5),
        ("pdqn", 4, "1fe8ae419ca43d27", 12.5),
        ("n_step_dqn", 2, "b16dd668ef8894b8", 40.0),
    ],
)
def test_a_short_seeded_dqn_run_ends_on_pinned_parameters(agent, num_envs, checksum, utility):
    config = TrainConfig(
        env_id="CartPole-v1",
        agent=agent,
        steps=3000,
        seed=0,
        eval_every=0,
        eval_episodes=2,
        num_envs=num_envs,
    )
    result = train(config, progress=False)
    learner, _ = load_agent(result.checkpoint)
    parameters = torch.cat([p.detach().flatten() for p in learner.online.parameters()]).numpy()
    assert hashlib.sha256(parameters.tobytes()).hexdigest()[:16] == checksum
    assert result.final_evaluation["utility_mean"] == utility
