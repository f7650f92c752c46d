"""DDPG/TD3: targets, Polyak steps, action scaling, the numpy step against autograd, checkpoints,
bad input, and a short learning run on Pendulum."""

from __future__ import annotations

import copy

import gymnasium as gym
import numpy as np
import pytest
import torch
from gymnasium import spaces
from hypothesis import given, settings
from hypothesis import strategies as st

from morl import scalarizers
from morl.agents.checkpoint import checkpoint_bytes, load_agent
from morl.agents.ddpg.config import DDPG_PRESETS, DDPGConfig
from morl.agents.ddpg.learner import (
    DDPGLearner,
    critic_targets,
    polyak_update,
    smoothed_target_actions,
)
from morl.agents.ddpg.networks import CriticEnsemble, DeterministicActor
from morl.agents.ddpg.numpy_ddpg import NumpyActorMath, NumpyCriticMath, numpy_critic_targets
from morl.agents.numpy_optim import FlatParameters
from morl.agents.protocol import RunSettings, VectorStep
from morl.agents.registry import make_agent

BOX = spaces.Box(np.array([-2.0, 0.0], np.float32), np.array([1.0, 5.0], np.float32))
THREE = scalarizers.Linear([1.0, 0.5, 2.0])


def _learner(backend="numpy", space=BOX, scalarizer=THREE, reward_dim=3, seed=3, **settings_):
    defaults = {
        "actor_hidden_sizes": (16, 8),
        "critic_hidden_sizes": (16, 8),
        "batch_size": 8,
        "learning_starts": 8,
    }
    config = DDPGConfig(**{**defaults, "backend": backend, **settings_})
    return DDPGLearner(
        config, space, RunSettings((5,), reward_dim, scalarizer, total_steps=1000, seed=seed)
    )


def _feed(agent, steps, seed=0, reward_dim=3):
    """Random observations through act/observe; episodes end every 7 (terminated) and 11
    (truncated) steps."""
    rng = np.random.default_rng(seed)
    for t in range(steps):
        obs = rng.standard_normal((1, 5)).astype(np.float32)
        actions = agent.act(obs)
        agent.observe(
            VectorStep(
                obs,
                actions,
                rng.standard_normal((1, reward_dim)).astype(np.float32),
                rng.standard_normal((1, 5)).astype(np.float32),
                np.array([t % 7 == 6]),
                np.array([t % 11 == 10]),
            )
        )


def _parameters(agent):
    modules = (agent.actor, agent.critic, agent.actor_target, agent.critic_target)
    return [p.detach().clone() for m in modules for p in m.parameters()]


# ------------------------------------------------------------------------------ the targets
def test_one_critic_target_is_reward_plus_discounted_next_value():
    rewards = torch.tensor([[1.0], [2.0]])
    discounts = torch.tensor([0.99, 0.0])  # the second transition ends in a terminal state
    next_q = torch.tensor([[[10.0], [20.0]]])
    np.testing.assert_allclose(
        critic_targets(rewards, discounts, next_q), [[1.0 + 0.99 * 10.0], [2.0]], rtol=1e-6
    )


def test_twin_critic_target_takes_the_smaller_value_per_transition():
    rewards = torch.tensor([[1.0], [2.0]])
    discounts = torch.tensor([0.5, 0.5])
    next_q = torch.tensor([[[10.0], [5.0]], [[8.0], [7.0]]])  # critic 1 lower, then critic 0
    np.testing.assert_allclose(
        critic_targets(rewards, discounts, next_q), [[1.0 + 0.5 * 8.0], [2.0 + 0.5 * 5.0]]
    )


def test_vector_twin_target_takes_the_whole_vector_of_the_lower_scalarized_critic():
    rewards = torch.tensor([[0.0, 1.0]])
    discounts = torch.tensor([1.0])
    weights = torch.tensor([1.0, 1.0])
    # critic 0: (3, 0), w . Q = 3; critic 1: (1, 1), w . Q = 2 -> critic 1's vector, though
    # critic 0 is lower on the second objective.
    next_q = torch.tensor([[[3.0, 0.0]], [[1.0, 1.0]]])
    assert critic_targets(rewards, discounts, next_q, weights).tolist() == [[1.0, 2.0]]
    numpy_targets = numpy_critic_targets(
        rewards.numpy(), discounts.numpy(), next_q.numpy(), weights.numpy()
    )
    assert numpy_targets.tolist() == [[1.0, 2.0]]


def test_target_smoothing_clips_the_noise_then_the_action():
    actions = np.array([[0.9, -0.2]], dtype=np.float32)
    draws = np.array([[3.0, -0.1]], dtype=np.float32)  # standard normal draws
    # noise = clip(0.2 * draws, -0.5, 0.5) = (0.5, -0.02); action = clip(a + noise, -1, 1)
    smoothed = smoothed_target_actions(actions, draws, std=0.2, clip=0.5)
    np.testing.assert_allclose(smoothed, [[1.0, -0.22]], rtol=1e-6)
    as_tensor = smoothed_target_actions(
        torch.from_numpy(actions), torch.from_numpy(draws), 0.2, 0.5
    )
    np.testing.assert_allclose(as_tensor, [[1.0, -0.22]], rtol=1e-6)


def test_terminated_transitions_are_not_bootstrapped_and_truncated_ones_are():
    agent = _learner(gamma=0.9)
    _feed(agent, 12)
    discounts = agent.replay.discounts[:12]
    assert discounts[6] == 0.0  # terminated at t = 6
    assert discounts[10] == pytest.approx(0.9)  # truncated at t = 10: bootstrapped
    assert np.count_nonzero(discounts == 0.0) == 1


def test_n_step_transitions_sum_the_discounted_rewards_and_bootstrap_gamma_to_the_n():
    # Scalar rewards 1, 2, 3, ... (weights [1]); obs t is [t, 0, 0, 0, 0]; the episode
    # terminates at t = 4 and the next one is truncated at t = 7.
    agent = _learner(
        gamma=0.5, n_step=3, scalarizer=scalarizers.Linear([1.0]), reward_dim=1, learning_starts=100
    )
    ends = {4: "terminated", 7: "truncated"}
    for t in range(8):
        obs = np.array([[t, 0, 0, 0, 0]], np.float32)
        action = np.array([[0.25 * t - 1.0, 0.5]], np.float32)  # inside the Box
        agent.act(obs)
        agent._pending = agent.from_env_actions(action)
        agent.observe(
            VectorStep(
                obs,
                action,
                np.array([[t + 1.0]], np.float32),
                obs + np.array([[0.5, 0, 0, 0, 0]], np.float32),  # next obs t + 0.5, to tell
                np.array([ends.get(t) == "terminated"]),
                np.array([ends.get(t) == "truncated"]),
            )
        )
    stored = len(agent.replay)
    assert stored == 8
    first_obs = agent.replay.obs[:stored, 0].tolist()
    assert first_obs == [0, 1, 2, 3, 4, 5, 6, 7]
    # t=0: 1 + .5*2 + .25*3, bootstrapped from obs 2.5 with .125; t=1: 2 + 1.5 + 1, from 3.5;
    # t=2: 3 + 2 + (terminal at 4) 1.25, not bootstrapped; t=3: 4 + 2.5; t=4: 5 (terminal);
    # t=5: 6 + 3.5 + 2, from 7.5 (truncated: bootstrapped) with .125; t=6: 7 + 4, .25; t=7: 8, .5.
    np.testing.assert_allclose(
        agent.replay.rewards[:stored, 0], [2.75, 4.5, 6.25, 6.5, 5.0, 11.5, 11.0, 8.0]
    )
    np.testing.assert_allclose(
        agent.replay.discounts[:stored], [0.125, 0.125, 0.0, 0.0, 0.0, 0.125, 0.25, 0.5]
    )
    np.testing.assert_allclose(
        agent.replay.next_obs[:stored, 0], [2.5, 3.5, 4.5, 4.5, 4.5, 7.5, 7.5, 7.5]
    )
    # Each transition keeps the action taken at its first step.
    np.testing.assert_allclose(
        agent.replay.actions[:stored, 0],
        agent.from_env_actions(
            np.stack([[0.25 * t - 1.0, 0.5] for t in range(8)]).astype(np.float32)
        )[:, 0],
    )


@pytest.mark.parametrize("backend", ["numpy", "torch"])
def test_annealed_learning_rates_fall_linearly_with_the_steps_and_others_stay(backend):
    def rates(agent):
        return [
            optimizer.lr if hasattr(optimizer, "lr") else optimizer.param_groups[0]["lr"]
            for optimizer in (agent.actor_optimizer, agent.critic_optimizer)
        ]

    annealed = _learner(backend, anneal_learning_rate=True, critic_learning_rate=2e-3)
    constant = _learner(backend, critic_learning_rate=2e-3)
    for agent in (annealed, constant):
        _feed(agent, 250)  # of total_steps=1000
    assert rates(annealed) == pytest.approx([3e-4 * 0.75, 2e-3 * 0.75])
    assert rates(constant) == pytest.approx([3e-4, 2e-3])
    _feed(annealed, 750)
    assert rates(annealed) == pytest.approx([0.0, 0.0])


# ------------------------------------------------------------------------------ Polyak
def test_polyak_update_by_hand():
    target = [torch.tensor([1.0, 2.0]), torch.tensor([[0.0]])]
    online = [torch.tensor([3.0, -2.0]), torch.tensor([[4.0]])]
    polyak_update(target, online, 0.25)
    assert target[0].tolist() == [1.5, 1.0]  # 0.75 * 1 + 0.25 * 3, 0.75 * 2 + 0.25 * -2
    assert target[1].tolist() == [[1.0]]


@pytest.mark.parametrize("backend", ["numpy", "torch"])
def test_targets_move_by_tau_after_each_actor_step_and_only_then(backend):
    agent = _learner(backend, tau=0.25, policy_delay=2)
    _feed(agent, 21)
    assert agent.updates % 2 == 0
    target_before = [p.detach().clone() for p in agent.critic_target.parameters()]
    agent.train_step()  # a critic step alone: the targets stay
    assert all(
        torch.equal(a, b)
        for a, b in zip(target_before, agent.critic_target.parameters(), strict=True)
    )
    agent.train_step()  # critic, actor, then the targets
    for before, online, after in zip(
        target_before, agent.critic.parameters(), agent.critic_target.parameters(), strict=True
    ):
        expected = before + 0.25 * (online.detach() - before)
        assert torch.allclose(after, expected, atol=1e-6)


# ------------------------------------------------------------------------------ actions
def test_actions_are_scaled_to_the_bounds_and_never_leave_the_box():
    agent = _learner()
    scaled = agent.to_env_actions(np.array([[-1.0, -1.0], [1.0, 1.0], [0.0, 0.0]]))
    assert scaled.tolist() == [[-2.0, 0.0], [1.0, 5.0], [-0.5, 2.5]]
    assert np.allclose(agent.from_env_actions(scaled), [[-1, -1], [1, 1], [0, 0]])
    noisy = _learner(exploration_noise=50.0, learning_starts=0)
    obs = np.random.default_rng(0).standard_normal((200, 5)).astype(np.float32)
    actions = noisy.act(obs)
    assert all(BOX.contains(a) for a in actions)
    assert (actions == BOX.low).any() and (actions == BOX.high).any()  # the noise hit both ends


def test_warm_up_actions_are_uniform_and_then_the_actor_acts_with_noise():
    agent = _learner(learning_starts=50, exploration_noise=0.0)
    obs = np.zeros((1, 5), np.float32)
    warm = np.array([agent.act(obs)[0] for _ in range(200)])
    assert warm.min(axis=0) == pytest.approx(BOX.low, abs=0.1)
    assert warm.max(axis=0) == pytest.approx(BOX.high, abs=0.1)
    agent.steps = 50
    greedy = agent.act(obs, explore=False)
    assert np.array_equal(agent.act(obs), greedy)  # no noise at scale 0: the actor's action


def test_ornstein_uhlenbeck_noise_is_correlated_and_restarts_with_the_episode():
    agent = _learner(exploration="ornstein_uhlenbeck", exploration_noise=0.3, learning_starts=0)
    obs = np.zeros((1, 5), np.float32)
    base = agent.act(obs, explore=False)
    noise = np.array([agent.act(obs)[0] - base[0] for _ in range(300)])
    lag_one = np.corrcoef(noise[:-1, 0], noise[1:, 0])[0, 1]
    assert lag_one > 0.9
    agent.noise.reset(np.array([True]))
    assert not agent.noise.state.any()


# ------------------------------------------------------------------------------ numpy = autograd
@settings(max_examples=40, deadline=None)
@given(
    hidden=st.lists(st.integers(1, 9), min_size=1, max_size=3),
    members=st.integers(1, 2),
    value_dim=st.integers(1, 3),
    action_dim=st.integers(1, 3),
    batch=st.integers(1, 6),
    action_layer_choice=st.integers(0, 2),
    seed=st.integers(0, 10_000),
)
def test_numpy_networks_match_autograd(
    hidden, members, value_dim, action_dim, batch, action_layer_choice, seed
):
    action_layer = min(action_layer_choice, len(hidden) - 1)
    generator = torch.Generator().manual_seed(seed)
    actor = DeterministicActor(4, action_dim, tuple(hidden), generator=generator)
    critic = CriticEnsemble(
        members, 4, action_dim, value_dim, tuple(hidden), action_layer, generator=generator
    )
    actor_math = NumpyActorMath(actor, FlatParameters(actor).views())
    critic_flat = FlatParameters(critic)
    critic_math = NumpyCriticMath(critic, critic_flat.views())
    rng = np.random.default_rng(seed)
    obs = rng.standard_normal((batch, 4)).astype(np.float32)
    grad_q = rng.standard_normal((members, batch, value_dim)).astype(np.float32)

    # The critic's loss <grad_q, Q(s, a)>: weight gradients.
    actions_t = torch.from_numpy(rng.uniform(-1, 1, (batch, action_dim)).astype(np.float32))
    q_t = critic(torch.from_numpy(obs), actions_t)
    (q_t * torch.from_numpy(grad_q)).sum().backward()
    cache: list = []
    q = critic_math.forward(obs, actions_t.numpy(), cache=cache)
    np.testing.assert_allclose(q, q_t.detach().numpy(), rtol=1e-5, atol=1e-5)
    critic_math.backward(cache, grad_q)
    for parameter, grad in zip(critic.parameters(), critic_flat.grad_views, strict=True):
        np.testing.assert_allclose(grad, parameter.grad.numpy(), rtol=1e-4, atol=1e-5)

    # The actor's loss <g, Q1(s, mu(s))>: through the first critic into the actor.
    actor.zero_grad()
    obs_t = torch.from_numpy(obs)
    g = grad_q[:1]
    (critic(obs_t, actor(obs_t), first_only=True) * torch.from_numpy(g)).sum().backward()
    actor_cache: list = []
    mu = actor_math.forward(obs, actor_cache)
    np.testing.assert_allclose(mu, actor(obs_t).detach().numpy(), rtol=1e-5, atol=1e-6)
    critic_cache: list = []
    critic_math.forward(obs, mu, first_only=True, cache=critic_cache)
    grad_actions = critic_math.backward(critic_cache, g, weight_grads=False)
    actor_math.flat = None
    actor_math.backward(actor_cache, grad_actions)
    flat_grads = [layer[2:] for layer in actor_math.layers]
    torch_grads = [(m.weight.grad.numpy(), m.bias.grad.numpy()) for m in actor.layers]
    for (gw, gb), (tw, tb) in zip(flat_grads, torch_grads, strict=True):
        np.testing.assert_allclose(gw, tw, rtol=1e-4, atol=1e-5)
        np.testing.assert_allclose(gb, tb, rtol=1e-4, atol=1e-5)


@pytest.mark.parametrize(
    "options",
    [
        {},
        {"twin_critics": True, "target_policy_noise": 0.2, "vector_mode": True},
        {"critic_action_layer": 1, "critic_weight_decay": 0.01, "max_grad_norm": 0.5},
    ],
)
def test_numpy_and_torch_backends_take_the_same_steps(options):
    agents = [_learner(backend, **options) for backend in ("numpy", "torch")]
    for agent in agents:
        _feed(agent, 120)
    assert agents[0].updates == agents[1].updates > 100
    for a, b in zip(*(_parameters(agent) for agent in agents), strict=True):
        assert torch.allclose(a, b, atol=1e-5)


def test_the_numpy_step_refuses_a_network_it_does_not_implement():
    module = torch.nn.Sequential(torch.nn.Linear(3, 2))
    with pytest.raises(ValueError, match="implements DeterministicActor"):
        NumpyActorMath(module, FlatParameters(module).views())
    with pytest.raises(ValueError, match="implements CriticEnsemble"):
        NumpyCriticMath(module, FlatParameters(module).views())


# ------------------------------------------------------------------------------ reproducibility
@pytest.mark.parametrize("backend", ["numpy", "torch"])
def test_seeded_runs_are_bit_identical(backend):
    runs = [_learner(backend, twin_critics=True, target_policy_noise=0.2) for _ in range(2)]
    for agent in runs:
        _feed(agent, 60)
    for a, b in zip(*(_parameters(agent) for agent in runs), strict=True):
        assert torch.equal(a, b)


@pytest.mark.parametrize(
    ("backend", "noise", "n_step"),
    [("numpy", "ornstein_uhlenbeck", 1), ("torch", "gaussian", 1), ("numpy", "gaussian", 3)],
)
def test_a_checkpoint_restored_mid_run_continues_identically(backend, noise, n_step):
    env = gym.make("Pendulum-v1")
    agent = make_agent(
        "td3",
        {
            "actor_hidden_sizes": [16],
            "critic_hidden_sizes": [16],
            "batch_size": 16,
            "learning_starts": 20,
            "backend": backend,
            "exploration": noise,
            "n_step": n_step,
        },
        env.observation_space,
        env.action_space,
        1,
        scalarizers.Linear([1.0]),
        total_steps=200,
        seed=5,
    )

    def run(agent, env, obs, steps):
        taken = []
        for _ in range(steps):
            action = agent.act(obs[None])
            next_obs, reward, terminated, truncated, _ = env.step(action[0])
            agent.observe(
                VectorStep(
                    obs[None],
                    action,
                    np.array([[reward]], np.float32),
                    next_obs[None],
                    np.array([terminated]),
                    np.array([truncated]),
                )
            )
            taken.append(action)
            obs = next_obs
        return obs, np.concatenate(taken)

    obs, _ = env.reset(seed=1)
    obs, _ = run(agent, env, obs, 60)
    saved = checkpoint_bytes(agent, include_replay=True)
    twin_env = copy.deepcopy(env)
    restored, _ = load_agent(saved, continue_episodes=True)
    assert restored.backend == backend
    _, original_actions = run(agent, env, obs, 60)
    _, restored_actions = run(restored, twin_env, obs.copy(), 60)
    assert np.array_equal(original_actions, restored_actions)
    for a, b in zip(_parameters(agent), _parameters(restored), strict=True):
        assert torch.equal(a, b)


@pytest.mark.parametrize("backend", ["numpy", "torch"])
def test_the_greedy_policy_acts_with_the_actor_greedy_actor_names(backend):
    obs = np.random.default_rng(1).standard_normal((4, 5)).astype(np.float32)

    def actions_of(agent, module):
        with torch.no_grad():
            return agent.to_env_actions(module(torch.from_numpy(obs)).numpy())

    for greedy_actor in ("online", "target"):
        agent = _learner(
            backend, greedy_actor=greedy_actor, tau=0.5, policy_delay=1, exploration_noise=0.0
        )
        _feed(agent, 40)
        online, target = actions_of(agent, agent.actor), actions_of(agent, agent.actor_target)
        assert not np.allclose(online, target, atol=1e-4)  # so the checks tell them apart
        expected = online if greedy_actor == "online" else target
        assert np.allclose(agent.act(obs, explore=False), expected, atol=1e-6)
        assert np.allclose(agent.policy()(obs[0]), expected[0], atol=1e-6)
        # Exploring acts with the online actor either way (its noise is 0 here).
        assert np.allclose(agent.act(obs), online, atol=1e-6)
        # A loaded checkpoint keeps the choice and the weights it acts with.
        restored, _ = load_agent(checkpoint_bytes(agent))
        assert np.array_equal(restored.act(obs, explore=False), agent.act(obs, explore=False))


# ------------------------------------------------------------------------------ bad input
@pytest.mark.parametrize(
    ("overrides", "says"),
    [
        ({"tau": 0.0}, "tau=0.0 (allowed: 0 < tau <= 1)"),
        ({"tau": 1.5}, "tau=1.5 (allowed: 0 < tau <= 1)"),
        ({"exploration_noise": -0.1}, "exploration_noise=-0.1 (allowed: a finite number >= 0)"),
        ({"target_policy_noise": -1.0}, "target_policy_noise=-1.0"),
        ({"exploration": "ou"}, "exploration='ou' (allowed: ('gaussian', 'ornstein_uhlenbeck'))"),
        ({"critic_action_layer": 2}, "critic_action_layer=2 (allowed: 0 to 1"),
        ({"n_step": 0}, "n_step=0 (allowed: an integer >= 1)"),
        ({"greedy_actor": "average"}, "greedy_actor='average' (allowed: ('online', 'target'))"),
    ],
)
def test_bad_hyperparameters_are_one_line_errors(overrides, says):
    with pytest.raises(ValueError) as error:
        DDPGConfig().with_overrides(overrides)
    assert says in str(error.value)
    assert "\n" not in str(error.value)


def test_a_discrete_action_space_is_refused_with_what_works():
    with pytest.raises(ValueError) as error:
        make_agent(
            "td3", None, spaces.Box(-1, 1, (5,)), spaces.Discrete(4), 3, THREE, total_steps=10
        )
    message = str(error.value)
    assert "agent 'td3' (ddpg_family) needs a Box (1-D) action space, not Discrete(4)" in message
    assert "presets that can: basic_dqn" in message and "\n" not in message


def test_unbounded_actions_and_non_linear_scalarizers_are_refused():
    with pytest.raises(ValueError, match="must be finite"):
        _learner(space=spaces.Box(-np.inf, np.inf, (2,), np.float32))
    chebyshev = scalarizers.Chebyshev([1.0, 1.0, 1.0], reference=[0.0, 0.0, 0.0])
    with pytest.raises(ValueError, match="'chebyshev' is not linear.*DQN-family preset"):
        _learner(scalarizer=chebyshev, vector_mode=True)


def test_a_nan_loss_is_reported_and_leaves_the_weights():
    from morl.agents.protocol import NonFiniteLossError

    agent = _learner()
    _feed(agent, 10)
    before = _parameters(agent)
    agent.replay.rewards[:] = np.nan
    with pytest.raises(NonFiniteLossError, match="non-finite"):
        agent.train_step()
    for a, b in zip(before, _parameters(agent), strict=True):
        assert torch.equal(a, b)


def test_every_preset_builds_and_acts_in_the_continuous_lander():
    import morl.envs  # noqa: F401

    env = gym.make("morl/MOLunarLanderContinuous-v0")
    gymnasium_weights = scalarizers.get("gymnasium")
    for preset in DDPG_PRESETS:
        agent = make_agent(
            preset,
            None,
            env.observation_space,
            env.action_space,
            4,
            gymnasium_weights,
            total_steps=100,
        )
        actions = agent.act(np.zeros((1, 8), np.float32))
        assert env.action_space.contains(actions[0])


# ------------------------------------------------------------------------------ learning
def test_td3_learns_pendulum_in_seconds(tmp_path):
    """8k steps (about 15 s): the final evaluation beats a random policy by far (seeds 0, 1, 2
    scored -287, -245 and -170 when this was written; random play scores about -1200)."""
    from morl.evaluate import evaluate_policy
    from morl.train import TrainConfig, train

    config = TrainConfig(
        env_id="Pendulum-v1",
        agent="td3",
        steps=8000,
        seed=0,
        eval_every=0,
        eval_episodes=5,
        overrides={
            "actor_hidden_sizes": [64, 64],
            "critic_hidden_sizes": [64, 64],
            "batch_size": 64,
            "learning_starts": 1000,
            "actor_learning_rate": 1e-3,
            "critic_learning_rate": 1e-3,
        },
    )
    result = train(config, progress=False, out_dir=tmp_path / "run")
    learned = float(result.final_evaluation["utility_mean"])
    agent, _ = load_agent(tmp_path / "run")
    random_returns = evaluate_policy("Pendulum-v1", None, None, episodes=5, seed=100)
    assert learned > -700
    assert learned > float(np.mean(random_returns)) + 400
    greedy = evaluate_policy("Pendulum-v1", None, agent.policy(), episodes=2, seed=100)
    assert np.mean(greedy) > -700


def test_a_study_of_td3_on_the_continuous_lander_runs_and_is_analysed(tmp_path):
    from morl.cli import main

    study = tmp_path / "study.yaml"
    study.write_text(
        f"""\
name: continuous
output: {tmp_path / "results"}
envs:
  - id: morl/MOLunarLanderContinuous-v0
agents:
  - preset: td3
    overrides:
      actor_hidden_sizes: [16]
      critic_hidden_sizes: [16]
      batch_size: 16
      learning_starts: 50
      vector_mode: true
scalarizers:
  - name: linear
    sweep:
      axis: {{base: [1, 0, 1, 1], axis: leg_first, values: [0, 10]}}
seeds: [0]
steps: 150
evaluation: {{every: 0, episodes: 1}}
pareto:
  objectives: [landing, leg_first]
  reference: [-150, -1.5]
"""
    )
    assert main(["study", str(study), "--no-progress", "--workers", "1"]) == 0
    results = tmp_path / "results" / "continuous"
    runs = sorted((results / "runs").iterdir())
    assert len(runs) == 2 and all((run / "checkpoint.pt").is_file() for run in runs)
    agent, _ = load_agent(runs[0])
    assert isinstance(agent, DDPGLearner) and agent.vector_mode
    assert agent.critic.value_dim == 4
    assert (results / "pareto.csv").is_file() and (results / "report.md").is_file()
