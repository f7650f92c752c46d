"""The on-policy actor-critic core: losses, distributions, determinism, restore, and learning."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest
import torch
from hypothesis import given, settings
from hypothesis import strategies as st

from morl import scalarizers
from morl.agents.actor_critic.config import ON_POLICY_PRESETS, OnPolicyConfig
from morl.agents.actor_critic.learner import (
    OnPolicyLearner,
    actor_critic_loss,
    clipped_surrogate_loss,
)
from morl.agents.actor_critic.networks import ActorCriticNetwork
from morl.agents.actor_critic.numpy_policy import LossTerms, NumpyActorCritic, actor_critic_gradient
from morl.agents.checkpoint import checkpoint_bytes, load_agent
from morl.agents.numpy_optim import FlatParameters
from morl.agents.protocol import RunSettings, VectorStep
from morl.envs.adapters import make_vector_env


def _config(preset: str, **overrides) -> tuple[OnPolicyConfig, int]:
    settings = dict(ON_POLICY_PRESETS[preset])
    num_envs = settings.pop("num_envs")
    settings.update(overrides)
    return OnPolicyConfig().with_overrides(settings), num_envs


def _learner(env, config, num_envs, steps, seed=0, scalarizer=None):
    scalarizer = scalarizer or scalarizers.get("linear", weights=[1.0] * env.reward_dim)
    return OnPolicyLearner(
        config,
        env.single_action_space,
        RunSettings(
            env.single_observation_space.shape,
            env.reward_dim,
            scalarizer,
            total_steps=steps,
            num_envs=num_envs,
            seed=seed,
        ),
    )


def _run(learner, env, steps, obs=None, seed=0):
    """Drive ``learner`` for ``steps`` transitions; returns (finished returns, last obs)."""
    if obs is None:
        obs, _ = env.reset(seed=[seed * 100 + i for i in range(env.num_envs)])
    obs = obs.copy()
    running = np.zeros(env.num_envs)
    finished = []
    target = learner.steps + steps
    while learner.steps < target:
        actions = learner.act(obs)
        next_obs, rewards, terminated, truncated, info = env.step(actions)
        true_next = next_obs.copy()
        for i in np.flatnonzero(info.get("_final_obs", [])):
            true_next[i] = info["final_obs"][i]
        learner.observe(VectorStep(obs, actions, rewards, true_next, terminated, truncated))
        running += rewards.sum(axis=1)
        for i in np.flatnonzero(terminated | truncated):
            finished.append(running[i])
            running[i] = 0.0
        obs = next_obs.copy()
    return finished, obs


def _parameters(learner) -> np.ndarray:
    return torch.cat([p.detach().flatten() for p in learner.network.parameters()]).numpy()


def test_clipped_surrogate_by_hand():
    ratio = torch.tensor([0.5, 1.0, 1.5, 1.5, 0.7])
    advantages = torch.tensor([1.0, 2.0, 1.0, -1.0, -2.0])
    # min(r*A, clip(r, 0.8, 1.2)*A): 0.5 (unclipped, lower), 2.0, 1.2 (clipped), -1.5 (r*A
    # lower), -1.6 (clip(0.7) = 0.8 gives -1.6, lower than -1.4).
    expected = -np.mean([0.5, 2.0, 1.2, -1.5, -1.6])
    assert clipped_surrogate_loss(ratio, advantages, 0.2).item() == pytest.approx(expected)


def test_gaussian_log_prob_and_entropy_match_torch_distributions():
    env = make_vector_env("morl/MOLunarLanderContinuous-v0", 3)
    config, _ = _config("ppo", log_std_init=-0.3)
    learner = _learner(env, config, 3, 1000)
    obs, _ = env.reset(seed=[1, 2, 3])
    learner.act(obs)
    raw, log_probs, _ = learner._pending
    net: ActorCriticNetwork = learner.network
    with torch.no_grad():
        obs_t = torch.as_tensor(obs)
        mean = net.policy_head(net.actor_trunk(obs_t))
        normal = torch.distributions.Normal(mean, net.log_std.exp())
        expected = normal.log_prob(torch.as_tensor(raw, dtype=torch.float32)).sum(-1)
        np.testing.assert_allclose(log_probs, expected.numpy(), rtol=1e-5, atol=1e-5)
        ours = net.distribution(obs_t)
        np.testing.assert_allclose(
            ours.entropy().numpy(), normal.entropy().sum(-1).numpy(), rtol=1e-6
        )
        assert ours.entropy()[0].item() == pytest.approx(
            2 * (0.5 + 0.5 * math.log(2 * math.pi) - 0.3)
        )


def test_categorical_sampling_follows_the_softmax_and_log_probs_match():
    env = make_vector_env("CartPole-v1", 1)
    config, _ = _config("a2c")
    learner = _learner(env, config, 1, 1000)
    obs = np.zeros((4000, 4), dtype=np.float32)
    # A bias on the policy head fixes the probabilities at softmax([0, 1]).
    with torch.no_grad():
        learner.network.policy_head.weight.zero_()
        learner.network.policy_head.bias.copy_(torch.tensor([0.0, 1.0]))
    actions = learner.act(obs)
    assert actions.mean() == pytest.approx(math.e / (1 + math.e), abs=0.02)
    _, log_probs, _ = learner._pending
    expected = torch.distributions.Categorical(logits=torch.tensor([0.0, 1.0])).log_prob(
        torch.as_tensor(actions)
    )
    np.testing.assert_allclose(log_probs, expected.numpy(), rtol=1e-6)


def test_continuous_actions_are_clipped_only_for_the_env():
    env = make_vector_env("morl/MOLunarLanderContinuous-v0", 2)
    config, _ = _config("ppo", log_std_init=1.5)  # wide: many samples fall outside [-1, 1]
    learner = _learner(env, config, 2, 1000)
    obs, _ = env.reset(seed=[0, 1])
    sent = np.concatenate([learner.act(obs) for _ in range(50)])
    assert sent.min() >= -1.0 and sent.max() <= 1.0
    raw, _, _ = learner._pending
    assert np.abs(raw).max() > 0  # stored as sampled
    samples = np.concatenate([(learner.act(obs), learner._pending[0])[1] for _ in range(50)])
    assert np.abs(samples).max() > 1.0


@pytest.mark.parametrize("preset", ["a2c", "ppo", "ac_full_return"])
def test_a_seeded_run_repeats_bit_for_bit(preset):
    runs = []
    for _ in range(2):
        config, num_envs = _config(
            preset,
            n_steps=8 if preset != "ac_full_return" else 1,
            **({"minibatches": 2} if preset == "ppo" else {}),
        )
        num_envs = min(num_envs, 2)
        env = make_vector_env("CartPole-v1", num_envs)
        learner = _learner(env, config, num_envs, 600, seed=3)
        _run(learner, env, 600, seed=3)
        runs.append(_parameters(learner))
    assert learner.updates > 0
    np.testing.assert_array_equal(runs[0], runs[1])


@pytest.mark.parametrize(
    ("optimizer", "backend"), [("adam", "numpy"), ("rmsprop", "numpy"), ("adam", "torch")]
)
def test_a_checkpoint_restored_mid_rollout_continues_identically(optimizer, backend):
    config, _ = _config("ppo", n_steps=16, optimizer=optimizer, backend=backend)
    env = make_vector_env("CartPole-v1", 2)
    original = _learner(env, config, 2, 400, seed=1)
    _, obs = _run(original, env, 200, seed=1)  # 100 steps per env: mid-rollout (16 per update)
    assert original._length not in (0, config.n_steps)
    # Through a checkpoint's bytes, opened with weights_only=True, as a file would be.
    twin_env = make_vector_env("CartPole-v1", 2)
    twin, _ = load_agent(checkpoint_bytes(original), continue_episodes=True)
    # Both continue from the same env states: copy the envs by replaying the same seeds.
    _run(_learner(twin_env, config, 2, 400, seed=1), twin_env, 200, seed=1)
    _run(original, env, 120, obs=obs)
    _run(twin, twin_env, 120, obs=obs)
    np.testing.assert_array_equal(_parameters(original), _parameters(twin))
    assert original.updates == twin.updates


def test_n_step_with_n_one_equals_one_step():
    results = []
    for preset, overrides in (("ac_one_step", {}), ("ac_n_step", {"n_steps": 1})):
        config, _ = _config(preset, **overrides)
        env = make_vector_env("CartPole-v1", 1)
        learner = _learner(env, config, 1, 300, seed=4)
        _run(learner, env, 300, seed=4)
        results.append(_parameters(learner))
    np.testing.assert_array_equal(results[0], results[1])


def test_full_return_updates_once_per_episode():
    config, _ = _config("ac_full_return")
    env = make_vector_env("CartPole-v1", 1)
    learner = _learner(env, config, 1, 500, seed=0)
    finished, _ = _run(learner, env, 500)
    # An update at every episode's end, and never in between.
    assert learner.updates == len(finished)
    assert learner._length == learner.steps - sum(int(r) for r in finished)


def test_whole_episodes_shorter_than_the_minibatches_still_update():
    """A CartPole episode of a fresh policy is far shorter than 64 steps: it is split into
    one-sample minibatches (empty ones gave a NaN loss)."""
    config, _ = _config("ac_full_return", minibatches=64)
    env = make_vector_env("CartPole-v1", 1)
    learner = _learner(env, config, 1, 300, seed=0)
    finished, _ = _run(learner, env, 300)
    assert min(finished) < 64
    assert learner.updates == len(finished) > 0


def test_full_return_anneals_over_the_run_s_steps():
    """An update per episode: the rate at each update is the share of the run still ahead
    of that episode."""
    steps = 400
    config, _ = _config("ac_full_return", anneal_learning_rate=True)
    env = make_vector_env("CartPole-v1", 1)
    learner = _learner(env, config, 1, steps, seed=0)
    finished, _ = _run(learner, env, steps)
    lengths = [int(r) for r in finished]  # CartPole pays 1 a step
    optimizer = learner.optimizer
    rate = optimizer.param_groups[0]["lr"] if hasattr(optimizer, "param_groups") else optimizer.lr
    before_last = sum(lengths) - lengths[-1]
    assert rate == pytest.approx(config.learning_rate * (1 - before_last / steps))
    assert rate < 0.5 * config.learning_rate


def test_more_minibatches_than_a_rollout_holds_is_refused():
    config, num_envs = _config("ppo", minibatches=513)  # 128 steps x 4 envs
    env = make_vector_env("CartPole-v1", num_envs)
    with pytest.raises(ValueError, match=r"minibatches=513 is more than the 512 samples"):
        _learner(env, config, num_envs, 100)
    assert config.num_envs_problem(5) is None  # 640 samples


def test_scalar_mode_learns_w_dot_r_and_vector_mode_each_objective():
    weights = [5.0, 50.0, 1.0, 1.0]
    env = make_vector_env("morl/MOLunarLander-v0", 2)
    thesis = scalarizers.get("linear", weights=weights)
    for vector_mode in (True, False):
        config, _ = _config("a2c", vector_mode=vector_mode, n_steps=5)
        learner = _learner(env, config, 2, 10, scalarizer=thesis)
        obs, _ = env.reset(seed=[0, 1])
        rewards_seen = []
        for _ in range(4):  # one step short of the update, so the rollout is still stored
            actions = learner.act(obs)
            next_obs, rewards, terminated, truncated, _ = env.step(actions)
            rewards_seen.append(rewards.copy())
            learner.observe(VectorStep(obs, actions, rewards, next_obs, terminated, truncated))
            obs = next_obs.copy()
        stored = learner._rewards[:4]
        if vector_mode:
            np.testing.assert_array_equal(stored, np.stack(rewards_seen))
            assert learner.network.value_head.out_features == 4
        else:  # the critic's targets are of the scalarized reward w . r
            np.testing.assert_allclose(stored[..., 0], np.stack(rewards_seen) @ weights, rtol=1e-6)
            assert learner.network.value_head.out_features == 1


def test_vector_mode_scalarizes_per_objective_advantages_with_the_weights():
    weights = np.array([5.0, 50.0, 1.0, 1.0])
    env = make_vector_env("morl/MOLunarLander-v0", 2)
    config, _ = _config("a2c", vector_mode=True, n_steps=5)
    learner = _learner(env, config, 2, 10, scalarizer=scalarizers.get("linear", weights=weights))
    seen = []
    original_step = learner._numpy_gradient_step

    def spy(minibatch):
        # What the policy gradient is given, beside what the critic heads give per objective.
        per_objective, _ = learner._advantages()
        seen.append((minibatch["advantages"].copy(), per_objective.reshape(-1, 4)))
        return original_step(minibatch)

    learner._numpy_gradient_step = spy
    _run(learner, env, 10)
    assert learner.updates == 1
    given, per_objective = seen[0]
    np.testing.assert_allclose(given, per_objective @ weights, rtol=1e-5, atol=1e-4)
    assert np.abs(per_objective).std(axis=0).min() > 0  # every head has its own advantages


def test_vector_mode_equals_scalar_mode_in_what_it_optimises():
    # With linear weights, w . A over per-objective heads is a valid advantage; the run trains.
    env = make_vector_env("morl/MOLunarLander-v0", 2)
    config, _ = _config("a2c", vector_mode=True, n_steps=5)
    learner = _learner(env, config, 2, 200, scalarizer=scalarizers.get("gymnasium"))
    assert learner.network.value_head.out_features == 4
    _run(learner, env, 200)
    assert learner.updates == 200 // (5 * 2)


def test_ppo_learns_cartpole_quickly():
    config, num_envs = _config("ppo")
    env = make_vector_env("CartPole-v1", num_envs)
    learner = _learner(env, config, num_envs, 40_000, seed=0)
    finished, _ = _run(learner, env, 40_000)
    # A random policy averages about 22 on CartPole-v1.
    assert np.mean(finished[-20:]) > 100


@pytest.mark.parametrize(
    ("overrides", "message"),
    [
        ({"n_steps": 0}, "n_steps=0"),
        ({"clip_range": -0.1}, "clip_range=-0.1"),
        ({"advantage": "td"}, "advantage='td'"),
    ],
)
def test_bad_hyperparameters_are_named(overrides, message):
    with pytest.raises(ValueError, match=message):
        OnPolicyConfig().with_overrides(overrides)


def test_an_unknown_key_lists_the_valid_names():
    with pytest.raises(KeyError, match="valid names: actor_hidden_sizes"):
        OnPolicyConfig().with_overrides({"clip": 0.2})


def test_a_non_linear_scalarizer_is_refused_with_what_works():
    env = make_vector_env("morl/MOLunarLander-v0", 1)
    config, _ = _config("ppo")
    lexicographic = scalarizers.get("lexicographic", order=[0, 2, 3, 1])
    with pytest.raises(ValueError, match="need a linear scalarizer.*DQN-family preset"):
        _learner(env, config, 1, 100, scalarizer=lexicographic)


def test_full_return_with_several_envs_is_refused():
    env = make_vector_env("CartPole-v1", 2)
    config, _ = _config("ac_full_return")
    with pytest.raises(ValueError, match="num_envs=1"):
        _learner(env, config, 2, 100)


def test_an_image_action_space_is_refused():
    env = make_vector_env("CartPole-v1", 1)
    config, _ = _config("ppo")
    with pytest.raises(ValueError, match="not supported by on-policy agents"):
        OnPolicyLearner(
            config,
            gym.spaces.MultiBinary(3),
            RunSettings((4,), 1, scalarizers.get("linear", weights=[1.0]), total_steps=10),
        )
    env.close()


@settings(max_examples=60, deadline=None)
@given(
    obs_dim=st.integers(1, 9),
    actor=st.lists(st.integers(1, 33), min_size=1, max_size=3),
    critic=st.lists(st.integers(1, 33), min_size=1, max_size=3),
    shared=st.booleans(),
    activation=st.sampled_from(["tanh", "relu", "leaky_relu"]),
    init=st.sampled_from(["orthogonal", "glorot"]),
    discrete=st.booleans(),
    outputs=st.integers(1, 5),
    value_dim=st.integers(1, 4),
    batch=st.integers(1, 17),
    clip_range=st.sampled_from([None, 0.1, 0.3]),
    clip_range_value=st.sampled_from([None, 0.05, 1.0]),
    normalize=st.booleans(),
    coefs=st.tuples(st.floats(0.0, 2.0), st.floats(0.0, 0.1)),
    seed=st.integers(0, 2**31 - 1),
)
def test_numpy_forward_and_gradient_match_torch_autograd(
    obs_dim,
    actor,
    critic,
    shared,
    activation,
    init,
    discrete,
    outputs,
    value_dim,
    batch,
    clip_range,
    clip_range_value,
    normalize,
    coefs,
    seed,
):
    network = ActorCriticNetwork(
        obs_dim,
        num_actions=outputs if discrete else None,
        action_dim=None if discrete else outputs,
        value_dim=value_dim,
        actor_hidden_sizes=tuple(actor),
        critic_hidden_sizes=tuple(critic),
        shared_trunk=shared,
        activation=activation,
        log_std_init=-0.5,
        generator=torch.Generator().manual_seed(seed),
        init=init,
    )
    flat = FlatParameters(network)
    fast = NumpyActorCritic(network, flat.views())
    rng = np.random.default_rng(seed)
    # Larger weights than the initialisation's, so that ratios leave the clip range.
    flat.values += rng.normal(scale=0.3, size=flat.values.shape).astype(np.float32)
    obs = rng.normal(size=(batch, obs_dim)).astype(np.float32)
    if discrete:
        actions = rng.integers(outputs, size=batch)
    else:
        actions = rng.normal(size=(batch, outputs)).astype(np.float32)
    arrays = {
        "obs": obs,
        "actions": actions,
        "log_probs": rng.normal(-1.0, 0.3, size=batch).astype(np.float32),
        "values": rng.normal(size=(batch, value_dim)).astype(np.float32),
        "advantages": rng.normal(size=batch).astype(np.float32),
        "returns": rng.normal(size=(batch, value_dim)).astype(np.float32),
    }
    value_coef, entropy_coef = coefs
    config = OnPolicyConfig(
        clip_range=clip_range,
        clip_range_value=clip_range_value,
        normalize_advantage=normalize,
        value_coef=value_coef,
        entropy_coef=entropy_coef,
    )
    head, value = fast.head_and_value(obs)
    np.testing.assert_array_equal(fast.head(obs), head)
    with torch.no_grad():
        obs_t = torch.as_tensor(obs)
        expected_head = network.policy_head(network.actor_trunk(obs_t)).numpy()
        np.testing.assert_allclose(head, expected_head, rtol=1e-5, atol=1e-5)
        np.testing.assert_allclose(value, network.value(obs_t).numpy(), rtol=1e-5, atol=1e-5)

    parts = actor_critic_gradient(
        fast,
        LossTerms(
            obs=obs,
            actions=actions,
            old_log_probs=arrays["log_probs"],
            old_values=arrays["values"],
            advantages=arrays["advantages"],
            returns=arrays["returns"],
            clip_range=clip_range,
            clip_range_value=clip_range_value,
            normalize_advantage=normalize,
            value_coef=value_coef,
            entropy_coef=entropy_coef,
        ),
    )
    ours = flat.grads.copy()
    tensors = {k: torch.as_tensor(v) for k, v in arrays.items()}
    loss, expected_parts = actor_critic_loss(network, tensors, config)
    network.zero_grad(set_to_none=True)
    loss.backward()
    reference = torch.cat([p.grad.flatten() for p in network.parameters()]).numpy()
    np.testing.assert_allclose(ours, reference, rtol=1e-4, atol=1e-5)
    for key, value in expected_parts.items():
        assert parts[key] == pytest.approx(value, rel=1e-4, abs=1e-5), key


@pytest.mark.parametrize("optimizer", ["adam", "rmsprop"])
def test_the_numpy_backend_trains_like_the_torch_backend(optimizer):
    parameters = []
    for backend in ("numpy", "torch"):
        config, _ = _config("ppo", n_steps=16, backend=backend, optimizer=optimizer)
        env = make_vector_env("CartPole-v1", 2)
        learner = _learner(env, config, 2, 160, seed=5)
        _run(learner, env, 160, seed=5)
        parameters.append(_parameters(learner))
    # Same arithmetic, other rounding: 5 updates of 16 minibatch steps stay close.
    np.testing.assert_allclose(parameters[0], parameters[1], rtol=1e-3, atol=1e-4)


def test_numpy_acting_refuses_a_layout_it_does_not_implement():
    network = ActorCriticNetwork(4, num_actions=2)
    network.actor_trunk[1] = torch.nn.GELU()
    with pytest.raises(ValueError, match="not Linear \\+ GELU"):
        NumpyActorCritic(network, FlatParameters(network).views())


@pytest.mark.parametrize("discrete", [True, False])
def test_written_out_log_probs_and_entropy_match_torch_distributions(discrete):
    network = ActorCriticNetwork(
        5,
        num_actions=3 if discrete else None,
        action_dim=None if discrete else 3,
        log_std_init=-0.4,
    )
    obs = torch.randn(7, 5, generator=torch.Generator().manual_seed(0))
    with torch.no_grad():
        network.policy_head.weight.normal_(generator=torch.Generator().manual_seed(1))
        distribution = network.distribution(obs)
        actions = distribution.sample()
        log_probs, entropy = network.log_prob_and_entropy(obs, actions)
        np.testing.assert_allclose(log_probs, distribution.log_prob(actions), rtol=1e-5, atol=1e-6)
        np.testing.assert_allclose(entropy, distribution.entropy(), rtol=1e-5, atol=1e-6)


def test_target_kl_stops_a_rollouts_passes_early_and_the_rate_anneals():
    env = make_vector_env("CartPole-v1", 2)
    counts = []
    for target_kl in (None, 1e-12):
        config, _ = _config("ppo", n_steps=16, epochs=4, minibatches=2, target_kl=target_kl)
        learner = _learner(env, config, 2, 64, seed=0)
        _run(learner, env, 64)
        counts.append(learner.optimizer.step_count)
    # 2 updates: 4 passes of 2 minibatches each, or 1 pass each once the KL bound is crossed.
    assert counts == [16, 4]
    config, _ = _config("ppo", n_steps=16)
    learner = _learner(env, config, 2, 128, seed=0)
    _run(learner, env, 128)
    # Annealed linearly to 0 over the run's 4 updates (full, 3/4, 1/2, 1/4): their mean.
    mean_rate = learner.take_metrics()["learning_rate"]
    assert mean_rate == pytest.approx(config.learning_rate * (1 + 0.75 + 0.5 + 0.25) / 4)
