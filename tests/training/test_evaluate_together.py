"""K policies evaluated together get the episodes and results each would get alone, whether
their landers step one by one or, from BATCH_PAYS_FROM of them on, as one batch."""

from __future__ import annotations

import numpy as np
import pytest

from morl.envs import CONTINUOUS_ID, DISCRETE_ID
from morl.envs.lander_batch import BATCH_PAYS_FROM, LanderBatch
from morl.evaluate import evaluate_episodes, evaluate_episodes_together


def _policies(count: int, continuous: bool) -> np.ndarray:
    # A different fixed linear policy per member, so that episodes differ in length.
    outputs = 2 if continuous else 4
    return np.random.default_rng(7).normal(size=(count, 8, outputs)).astype(np.float32)


def _act(weights: np.ndarray, obs: np.ndarray, continuous: bool) -> np.ndarray:
    scores = obs @ weights
    return np.tanh(scores) if continuous else scores.argmax(axis=-1)


@pytest.mark.parametrize("env_id", [DISCRETE_ID, CONTINUOUS_ID])
def test_many_landers_evaluated_as_one_batch_play_each_policys_own_episodes(env_id, monkeypatch):
    continuous = env_id == CONTINUOUS_ID
    count, episodes = BATCH_PAYS_FROM, 2
    weights = _policies(count, continuous)
    batched_steps = []
    real_step = LanderBatch.step

    def counted_step(self, actions):
        batched_steps.append(self.num_landers)
        return real_step(self, actions)

    monkeypatch.setattr(LanderBatch, "step", counted_step)
    together = evaluate_episodes_together(
        env_id,
        {"max_episode_steps": 300},
        lambda obs: np.stack([_act(weights[k], obs[k], continuous) for k in range(count)]),
        episodes,
        list(range(count)),
        discount=0.99,
    )
    assert batched_steps and set(batched_steps) == {count}  # the batch stepped them
    for k, result in enumerate(together):
        alone = evaluate_episodes(
            env_id,
            {"max_episode_steps": 300},
            lambda obs, w=weights[k]: _act(w, obs[None], continuous)[0],
            episodes,
            seed=k,
            discount=0.99,
        )
        assert np.array_equal(result.returns, alone.returns)
        assert np.array_equal(result.gymnasium_scores, alone.gymnasium_scores)
        assert np.array_equal(result.discounted_returns, alone.discounted_returns)
        assert np.array_equal(result.lengths, alone.lengths)
