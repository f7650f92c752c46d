"""Envelope Q-learning, the ``envelope`` option of the DQN core: its target, its policy for
any weights, its training step, checkpoints, and what it refuses."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from random_transitions import random_steps as shared_random_steps

from morl import scalarizers
from morl.agents import make_config
from morl.agents.checkpoint import checkpoint_bytes, load_agent
from morl.agents.dqn.envelope import EnvelopeLearner, envelope_targets, simplex_weights
from morl.agents.protocol import RunSettings, VectorStep
from morl.agents.registry import make_agent

OBS, ACTIONS, D = 4, 3, 2


def envelope(total_steps=400, num_envs=1, **overrides):
    overrides = {"learning_starts": 8, "batch_size": 8, "hidden_sizes": [16, 16], **overrides}
    config = make_config("envelope", overrides)
    scalarizer = scalarizers.get("linear", weights=[3.0, 1.0])
    return EnvelopeLearner(
        config,
        ACTIONS,
        RunSettings((OBS,), D, scalarizer, total_steps=total_steps, num_envs=num_envs, seed=5),
    )


def random_steps(count, num_envs=1, seed=0):
    return shared_random_steps(count, OBS, ACTIONS, D, num_envs, seed)


def test_envelope_target_by_hand():
    # One transition, two drawn weights w1 = (1, 0) and w2 = (0, 1), two actions.
    # Q(s', a, w1) = [(1, 0), (0, 2)], Q(s', a, w2) = [(3, 1), (0, 0.5)].
    q = torch.tensor([[[[1.0, 0.0], [0.0, 2.0]], [[3.0, 1.0], [0.0, 0.5]]]])
    weights = torch.tensor([[1.0, 0.0], [0.0, 1.0]])
    rewards, discounts = torch.tensor([[1.0, -1.0]]), torch.tensor([0.5])
    # Under w1 the best of the four w1 . Q values (1, 0, 3, 0) is Q(s', a0, w2) = (3, 1);
    # under w2 the best of (0, 2, 1, 0.5) is Q(s', a1, w1) = (0, 2). y = r + 0.5 * Q.
    got = envelope_targets(q, q, rewards, discounts, weights)
    torch.testing.assert_close(got, torch.tensor([[[2.5, -0.5], [1.0, 0.0]]]))
    # Terminated: no bootstrap.
    got = envelope_targets(q, q, rewards, torch.tensor([0.0]), weights)
    torch.testing.assert_close(got, torch.tensor([[[1.0, -1.0], [1.0, -1.0]]]))
    # The selecting network picks (a*, w*), the valuing one gives the vector there.
    value = 10.0 * q + 1.0
    got = envelope_targets(q, value, rewards, torch.tensor([1.0]), weights)
    torch.testing.assert_close(got, torch.tensor([[[32.0, 10.0], [2.0, 20.0]]]))


def test_envelope_target_ties_go_to_the_lowest_weight_then_action():
    q = torch.ones(1, 2, 2, 2)
    value = torch.arange(8.0).view(1, 2, 2, 2)
    got = envelope_targets(q, value, torch.zeros(1, 2), torch.ones(1), torch.eye(2))
    torch.testing.assert_close(got, torch.tensor([[[0.0, 1.0], [0.0, 1.0]]]))


def test_envelope_target_is_never_below_the_single_weight_target():
    # The envelope maximises over the drawn weights too, so under every w its scalarized
    # target is at least the target of w's own Q (the max over actions alone).
    rng = np.random.default_rng(0)
    for _ in range(20):
        q = torch.as_tensor(rng.standard_normal((5, 3, 4, D)), dtype=torch.float32)
        weights = torch.as_tensor(simplex_weights(rng, 3, D))
        rewards = torch.as_tensor(rng.standard_normal((5, D)), dtype=torch.float32)
        got = envelope_targets(q, q, rewards, torch.ones(5), weights)
        scalarized = (got * weights).sum(-1)  # [B, N]
        own = torch.einsum("bkad,kd->bka", q, weights).amax(-1) + rewards @ weights.T
        assert (scalarized >= own - 1e-5).all()


def test_simplex_weights_lie_on_the_simplex():
    weights = simplex_weights(np.random.default_rng(1), 500, 4)
    assert weights.shape == (500, 4) and weights.dtype == np.float32
    assert (weights >= 0).all()
    np.testing.assert_allclose(weights.sum(axis=1), 1.0, rtol=1e-5)
    np.testing.assert_allclose(weights.mean(axis=0), 0.25, atol=0.03)  # uniform: mean 1/d


def test_policy_under_w_is_the_greedy_action_of_q_conditioned_on_w():
    agent = envelope()
    for step in random_steps(200):
        agent.observe(step)
    rng = np.random.default_rng(3)
    obs = rng.standard_normal((50, OBS)).astype(np.float32)
    chosen = set()
    for w in ([1.0, 0.0], [0.0, 1.0], [0.3, 0.7], [2.0, 2.0]):
        policy = agent.policy(w)
        simplex = np.asarray(w) / np.sum(w)
        q = agent.q_values(obs, simplex)  # [n, A, d]
        expected = (q @ simplex).argmax(axis=1)
        got = np.array([policy(o) for o in obs])
        np.testing.assert_array_equal(got, expected)
        # The network sees w itself: Q under w differs from Q under other weights.
        if w != [1.0, 0.0]:
            assert not np.allclose(q, agent.q_values(obs, [1.0, 0.0]))
        chosen.add(tuple(got))
    # Weights on the same ray are one preference.
    np.testing.assert_array_equal(agent.q_values(obs, [2.0, 2.0]), agent.q_values(obs, [1, 1]))
    # The default policy is the run's scalarizer's: weights (3, 1), i.e. (0.75, 0.25).
    default = np.array([agent.policy()(o) for o in obs])
    np.testing.assert_array_equal(default, [agent.policy([0.75, 0.25])(o) for o in obs])
    assert len(chosen) > 1  # different weights, different policies


def test_training_steps_learn_with_the_homotopy_schedule():
    agent = envelope(total_steps=300, homotopy_start=0.0, homotopy_end=1.0, prioritized=True)
    assert agent.homotopy == 0.0
    losses = []
    for step in random_steps(300):
        metrics = agent.observe(step)
        if "loss" in metrics:
            losses.append(metrics["loss"])
    assert agent.updates > 200 and all(np.isfinite(losses))
    assert agent.homotopy == pytest.approx(1.0)
    agent.steps = 150
    assert agent.homotopy == pytest.approx(0.5)
    fixed = envelope(homotopy_start=0.25, homotopy_end=0.25)
    assert fixed.homotopy == 0.25


def test_the_preset_replays_three_step_vector_returns():
    agent = envelope(learning_starts=10_000)  # the preset's n_step; no gradient steps
    assert agent.config.n_step == 3
    gamma = agent.config.gamma
    obs = np.zeros((1, OBS), np.float32)
    rewards = [np.array([[1.0, -2.0]]), np.array([[0.0, 4.0]]), np.array([[3.0, 0.5]])]
    for t, reward in enumerate(rewards):
        agent.observe(
            VectorStep(
                obs=obs + t,
                actions=np.array([2]),
                rewards=reward.astype(np.float32),
                next_obs=obs + t + 1,
                terminated=np.array([False]),
                truncated=np.array([False]),
            )
        )
    # The first full window: s_0, a_0, r_0 + g r_1 + g^2 r_2 per objective, bootstrapped
    # from s_3 with g^3.
    replay = agent.replay
    assert len(replay) == 1
    expected = rewards[0] + gamma * rewards[1] + gamma**2 * rewards[2]
    np.testing.assert_allclose(replay.rewards[0], expected[0], rtol=1e-6)
    assert replay.discounts[0] == pytest.approx(gamma**3)
    np.testing.assert_array_equal(replay.next_obs[0], obs[0] + 3)
    assert replay.actions[0] == 2


def test_each_env_draws_new_acting_weights_when_its_episode_ends():
    agent = envelope(num_envs=3)
    before = agent.acting_weights.copy()
    obs = np.zeros((3, OBS), np.float32)
    step = VectorStep(
        obs=obs,
        actions=np.zeros(3, np.int64),
        rewards=np.zeros((3, D), np.float32),
        next_obs=obs,
        terminated=np.array([True, False, False]),
        truncated=np.array([False, False, True]),
    )
    agent.observe(step)
    changed = ~np.isclose(agent.acting_weights, before).all(axis=1)
    np.testing.assert_array_equal(changed, [True, False, True])
    np.testing.assert_allclose(agent.acting_weights.sum(axis=1), 1.0, rtol=1e-5)


def test_checkpoint_restored_mid_run_continues_identically():
    agent = envelope()
    steps = list(random_steps(160, seed=4))
    for step in steps[:80]:
        agent.act(step.obs)
        agent.observe(step)
    state = load_agent(checkpoint_bytes(agent, include_replay=True), continue_episodes=True)[0]
    assert isinstance(state, EnvelopeLearner)
    for step in steps[80:]:
        np.testing.assert_array_equal(agent.act(step.obs), state.act(step.obs))
        assert agent.observe(step) == state.observe(step)
    for a, b in zip(agent.online.parameters(), state.online.parameters(), strict=True):
        torch.testing.assert_close(a, b, rtol=0, atol=0)


def test_refusals_say_what_works():
    with pytest.raises(ValueError, match="backend='numpy' does not implement envelope"):
        make_config("envelope", {"backend": "numpy"})
    with pytest.raises(ValueError, match="envelope=True learns vector Q-values"):
        make_config("envelope", {"vector_mode": False})
    config = make_config("envelope")
    chebyshev = scalarizers.get("chebyshev", weights=[1, 1], reference=[0, 0])
    problem = config.scalarizer_problem(chebyshev)
    assert "linear" in problem and "vector-mode DQN preset" in problem
    with pytest.raises(ValueError, match="weights of shape"):
        envelope().policy([1.0, 0.0, 0.0])
    with pytest.raises(ValueError, match="positive sum"):
        envelope().policy([0.0, 0.0])


def test_the_registry_builds_it_for_the_lander_and_populations_refuse_it():
    import gymnasium as gym

    import morl.envs  # noqa: F401
    from morl.runs import TrainConfig
    from morl.train_population import population_problem

    env = gym.make("morl/MOLunarLander-v0")
    agent = make_agent(
        "envelope",
        None,
        env.observation_space,
        env.action_space,
        4,
        scalarizers.get("gymnasium"),
        total_steps=1000,
    )
    assert isinstance(agent, EnvelopeLearner) and agent.backend == "torch"
    assert agent.online.trunk[0].in_features == 8 + 4
    config = TrainConfig(env_id="morl/MOLunarLander-v0", agent="envelope", steps=1000)
    assert "envelope" in population_problem([config, config])


def test_morl_eval_plays_an_envelope_run_under_given_weights(tmp_path, capsys):
    from morl.cli import main
    from morl.train import TrainConfig, train

    envelope_run, dqn_run = tmp_path / "envelope", tmp_path / "dqn"
    for agent, folder in (("envelope", envelope_run), ("dqn", dqn_run)):
        config = TrainConfig(
            env_id="deep-sea-treasure-v0",
            agent=agent,
            steps=200,
            eval_every=0,
            eval_episodes=1,
            overrides={"learning_starts": 50, "batch_size": 8, "hidden_sizes": [8]},
        )
        train(config, out_dir=folder, progress=False)
    assert main(["eval", str(envelope_run), "--episodes", "1", "--weights", "0.2,0.8"]) == 0
    assert "treasure" in capsys.readouterr().out
    assert main(["eval", str(envelope_run), "--weights", "1"]) == 2
    assert "expected [2]" in capsys.readouterr().err
    assert main(["eval", str(dqn_run), "--weights", "0.2,0.8"]) == 2
    assert "only a multi-policy run (envelope, gpi_ls)" in capsys.readouterr().err
