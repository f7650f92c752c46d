"""Policy evaluation (vector returns per episode), and the ``morl eval`` / ``morl render`` commands."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np


@dataclass(frozen=True)
class EvaluationResult:
    """What greedy (or random) evaluation episodes gave.

    ``returns``: the vector return of each episode, [episodes, d]. ``gymnasium_scores``: each
    episode's sum of ``info["gymnasium_reward"]`` (Gymnasium's own scalar reward, which the
    morl lander reports at every step), so that figures compare with published LunarLander
    scores; None for an env that does not report it. ``discounted_returns``: the same
    episodes' returns discounted by ``discount`` (the agent's gamma), when one was given.
    ``lengths``: each episode's env steps, [episodes], what the evaluation cost.
    """

    returns: np.ndarray
    gymnasium_scores: np.ndarray | None
    # With a discount gamma: each episode's sum of gamma**t * r_t, [episodes, d] (t from 0).
    discounted_returns: np.ndarray | None = None
    discount: float | None = None
    lengths: np.ndarray | None = None


def evaluate_episodes(
    env_id: str,
    env_kwargs: dict[str, Any] | None,
    policy: Callable[[np.ndarray], Any] | None,
    episodes: int,
    seed: int,
    discount: float | None = None,
) -> EvaluationResult:
    """Play ``episodes`` evaluation episodes of ``policy`` on a fresh env (see ``EvaluationResult``);
    with ``discount``, their discounted returns too.

    Episode k is reset with the k-th evaluation seed derived from ``seed``
    (``morl.seeding.derive_seeds``), so runs with different seeds draw unrelated episodes,
    unrelated to the training env's too. ``policy`` maps one observation to an action; None
    plays uniform random actions (drawn from the action space, seeded from ``seed`` too), the
    usual reference point.
    """
    from morl.envs.adapters import make_env
    from morl.seeding import EVALUATION, EVALUATION_ACTIONS, derive_seeds

    if episodes < 1:
        raise ValueError(f"episodes must be >= 1, got {episodes}")
    episode_seeds = derive_seeds(seed, EVALUATION, episodes)
    (action_seed,) = derive_seeds(seed, EVALUATION_ACTIONS, 1)
    env = make_env(env_id, **(env_kwargs or {}))
    try:
        if policy is None:
            env.action_space.seed(action_seed)
        returns = np.zeros((episodes, env.reward_dim), dtype=np.float64)
        discounted = np.zeros_like(returns)
        scores = np.zeros(episodes, dtype=np.float64)
        lengths = np.zeros(episodes, dtype=np.int64)
        # A score is only meaningful if every step reported its part of it.
        reported = True
        for k, episode_seed in enumerate(episode_seeds):
            obs, _ = env.reset(seed=episode_seed)
            done = False
            factor = 1.0
            while not done:
                action = env.action_space.sample() if policy is None else policy(obs)
                obs, reward, terminated, truncated, info = env.step(action)
                returns[k] += reward
                lengths[k] += 1
                if discount is not None:
                    discounted[k] += factor * np.asarray(reward, dtype=np.float64)
                    factor *= discount
                step_score = info.get("gymnasium_reward")
                if step_score is None:
                    reported = False
                else:
                    scores[k] += step_score
                done = terminated or truncated
        return _evaluation(returns, scores if reported else None, discounted, discount, lengths)
    finally:
        env.close()


def evaluate_episodes_together(
    env_id: str,
    env_kwargs: dict[str, Any] | None,
    greedy: Callable[[np.ndarray], np.ndarray],
    episodes: int,
    seeds: list[int],
    discount: float | None = None,
) -> list[EvaluationResult]:
    """``evaluate_episodes`` for K policies at once, one per seed in ``seeds``, with the
    episodes (and results) each would get alone.

    ``greedy`` maps the K policies' observations [K, *obs_shape] (float32) to their actions
    ([K] discrete or [K, action_dim] continuous), so that K small networks act in one batched
    call. Each policy plays its own episodes one after
    the other on its own env; a policy whose episode ended starts its next at once, and one
    that has played all of its episodes waits (its row of observations is still passed, its
    action ignored; where the landers step as one batch, its lander idles with no-ops).
    """
    from gymnasium import spaces

    from morl.envs.adapters import make_env
    from morl.envs.lander_batch import BATCH_PAYS_FROM, LanderBatch
    from morl.seeding import EVALUATION, derive_seeds

    if episodes < 1:
        raise ValueError(f"episodes must be >= 1, got {episodes}")
    count = len(seeds)
    envs = []
    try:
        for _ in range(count):
            envs.append(make_env(env_id, **(env_kwargs or {})))
        episode_seeds = [derive_seeds(seed, EVALUATION, episodes) for seed in seeds]
        reward_dim = envs[0].reward_dim
        returns = np.zeros((count, episodes, reward_dim), dtype=np.float64)
        discounted = np.zeros_like(returns)
        factors = np.ones(count)
        scores = np.zeros((count, episodes), dtype=np.float64)
        lengths = np.zeros((count, episodes), dtype=np.int64)
        reported = [True] * count
        episode = [0] * count
        firsts = [env.reset(seed=own[0])[0] for env, own in zip(envs, episode_seeds, strict=True)]
        obs = np.stack(firsts).astype(np.float32)
        playing = list(range(count))
        discrete = isinstance(envs[0].action_space, spaces.Discrete)
        # Many landers step as one batch, on the same episodes (a lander that has played all
        # of its episodes steps on, unread).
        landers = LanderBatch.adopt(envs) if count >= BATCH_PAYS_FROM else None
        while playing:
            actions = greedy(obs)
            if landers is not None:
                # A policy that has played all of its episodes acts no more: its lander idles.
                finished = np.ones(count, dtype=bool)
                finished[playing] = False
                actions = np.asarray(actions).copy()
                actions[finished] = 0
                stepped = landers.step(actions)
            still = []
            for k in playing:
                if landers is None:
                    action = int(actions[k]) if discrete else actions[k]
                    new_obs, reward, terminated, truncated, info = envs[k].step(action)
                else:
                    new_obs, reward = stepped[0][k], stepped[1][k]
                    terminated, truncated = bool(stepped[2][k]), bool(stepped[3][k])
                    info = {"gymnasium_reward": float(landers.gymnasium_rewards[k])}
                e = episode[k]
                returns[k, e] += reward
                lengths[k, e] += 1
                if discount is not None:
                    discounted[k, e] += factors[k] * np.asarray(reward, dtype=np.float64)
                    factors[k] *= discount
                step_score = info.get("gymnasium_reward")
                if step_score is None:
                    reported[k] = False
                else:
                    scores[k, e] += step_score
                obs[k] = new_obs
                if terminated or truncated:
                    episode[k] = e + 1
                    factors[k] = 1.0
                    if episode[k] == episodes:
                        continue
                    seed = episode_seeds[k][episode[k]]
                    if landers is None:
                        obs[k], _ = envs[k].reset(seed=seed)
                    else:
                        obs[k] = landers.reset_landers([k], [seed])[0]
                still.append(k)
            playing = still
        return [
            _evaluation(
                returns[k], scores[k] if reported[k] else None, discounted[k], discount, lengths[k]
            )
            for k in range(count)
        ]
    finally:
        for env in envs:
            env.close()


def _evaluation(
    returns: np.ndarray,
    scores: np.ndarray | None,
    discounted: np.ndarray,
    discount: float | None,
    lengths: np.ndarray,
) -> EvaluationResult:
    if discount is None:
        return EvaluationResult(returns, scores, lengths=lengths)
    return EvaluationResult(returns, scores, discounted, float(discount), lengths)


def evaluate_policy(
    env_id: str,
    env_kwargs: dict[str, Any] | None,
    policy: Callable[[np.ndarray], Any] | None,
    episodes: int,
    seed: int,
) -> np.ndarray:
    """Vector returns [episodes, d] of ``policy`` on a fresh env: ``evaluate_episodes``'s
    ``returns`` (same seeding, same episodes)."""
    return evaluate_episodes(env_id, env_kwargs, policy, episodes, seed).returns


def load_run_checkpoint(
    checkpoint: str | Path, device: str = "cpu"
) -> tuple[Any, Any, tuple[str, ...]]:
    """The agent of a checkpoint written by ``morl train``, its run's ``TrainConfig`` and the
    env's objective names.

    Raises:
        ValueError: the checkpoint cannot be read (``CheckpointError``), or holds no training
            config, so its env is unknown.
    """
    from morl.agents.checkpoint import load_agent
    from morl.runs import TrainConfig

    learner, metadata = load_agent(checkpoint, device=device)
    if "train_config" not in metadata:
        raise ValueError(
            f"{checkpoint}: the checkpoint holds no training config, so its env is unknown "
            "(allowed: a checkpoint written by morl train, or its run folder)"
        )
    config = TrainConfig.from_dict(metadata["train_config"])
    return learner, config, tuple(metadata["objectives"])
