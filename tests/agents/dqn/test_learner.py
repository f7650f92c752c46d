import numpy as np
import pytest
import torch
from hypothesis import given, settings
from hypothesis import strategies as st

from morl import scalarizers
from morl.agents import (
    DQNConfig,
    DQNLearner,
    NonFiniteLossError,
    UnknownHyperparameterError,
    UnknownPresetError,
    epsilon_at,
    make_config,
)
from morl.agents.checkpoint import checkpoint_bytes, load_agent
from morl.agents.protocol import RunSettings, VectorStep
from morl.agents.replay import Batch

OBS, ACTIONS, D = 5, 3, 3
WEIGHTS = [0.5, 2.0, 1.0]


def learner(scalarizer=None, total_steps=1000, **overrides):
    scalarizer = scalarizer or scalarizers.get("linear", weights=WEIGHTS)
    overrides.setdefault("learning_starts", 10)
    overrides.setdefault("batch_size", 16)
    config = DQNConfig().with_overrides(overrides)
    return DQNLearner(
        config, ACTIONS, RunSettings((OBS,), D, scalarizer, total_steps=total_steps, seed=3)
    )


def random_batch(size=16, seed=0):
    rng = np.random.default_rng(seed)
    return Batch(
        indices=np.arange(size),
        obs=rng.standard_normal((size, OBS)).astype(np.float32),
        actions=rng.integers(0, ACTIONS, size),
        rewards=rng.standard_normal((size, D)).astype(np.float32),
        next_obs=rng.standard_normal((size, OBS)).astype(np.float32),
        discounts=rng.choice([0.0, 0.99, 0.99**3], size).astype(np.float32),
        weights=np.ones(size, np.float32),
    )


@torch.no_grad()
def project(vector_net, scalar_net, weights):
    """Set scalar_net to w . vector_net (the last layer is linear, so Q_s = w . Q_v exactly)."""
    w = torch.tensor(weights, dtype=torch.float32)
    scalar_net.trunk.load_state_dict(vector_net.trunk.state_dict())
    head_w = vector_net.head.weight.view(ACTIONS, D, -1)
    scalar_net.head.weight.copy_(torch.einsum("adh,d->ah", head_w, w))
    scalar_net.head.bias.copy_(vector_net.head.bias.view(ACTIONS, D) @ w)
    if vector_net.value_head is not None:
        scalar_net.value_head.weight.copy_(w @ vector_net.value_head.weight)
        scalar_net.value_head.bias.copy_(vector_net.value_head.bias @ w)


@pytest.mark.parametrize("double_q", [False, True])
@pytest.mark.parametrize("dueling", [False, True])
def test_vector_targets_dotted_with_weights_equal_scalar_targets(double_q, dueling):
    vector = learner(vector_mode=True, double_q=double_q, dueling=dueling)
    scalar = learner(vector_mode=False, double_q=double_q, dueling=dueling)
    # A target network unlike the online one, so that double Q's action choice matters.
    torch.manual_seed(0)
    with torch.no_grad():
        for p in vector.target.parameters():
            p.add_(torch.randn_like(p) * 0.5)
    project(vector.online, scalar.online, WEIGHTS)
    project(vector.target, scalar.target, WEIGHTS)
    batch = random_batch()
    vector_targets = vector.td_targets(batch)
    scalar_targets = scalar.td_targets(batch)
    assert vector_targets.shape == (16, D) and scalar_targets.shape == (16,)
    # float32 arithmetic in both: agreement to a few ulps of the largest targets (~100).
    np.testing.assert_allclose(
        vector_targets @ np.array(WEIGHTS), scalar_targets, rtol=1e-6, atol=1e-4
    )
    # Terminal transitions (discount 0) are just the reward.
    terminal = batch.discounts == 0
    np.testing.assert_allclose(vector_targets[terminal], batch.rewards[terminal], atol=1e-6)


def test_targets_by_hand_for_a_basic_dqn():
    agent = learner(vector_mode=False, use_target_network=False)
    assert agent.target is None
    batch = random_batch()
    q_next = agent.q_values(batch.next_obs)
    expected = batch.rewards @ np.array(WEIGHTS) + batch.discounts * q_next.max(axis=1)
    np.testing.assert_allclose(agent.td_targets(batch), expected, rtol=1e-5, atol=1e-5)


@pytest.mark.parametrize("vector_mode", [False, True])
@pytest.mark.parametrize("target_network", [False, True])
def test_advantage_learning_targets_by_hand(vector_mode, target_network):
    """action_gap alpha: the target of (s, a) loses alpha * (Q(s, a*) - Q(s, a)), a* greedy,
    both values from the bootstrap network (the target network where there is one)."""
    alpha = 0.6
    options = {"vector_mode": vector_mode, "use_target_network": target_network}
    agent = learner(action_gap=alpha, **options)
    if target_network:  # a target unlike the online network, so that the choice shows
        torch.manual_seed(0)
        with torch.no_grad():
            for p in agent.target.parameters():
                p.add_(torch.randn_like(p) * 0.5)
    plain = learner(**options)
    plain.load_state_dict(agent.state_dict())
    batch = random_batch()
    bootstrap = agent.target if target_network else agent.online
    with torch.no_grad():
        q_here = bootstrap(torch.as_tensor(batch.obs)).numpy()  # [B, A] or [B, A, D]
    rows = np.arange(len(batch.actions))
    greedy = agent.greedy_choice(q_here)
    gap = q_here[rows, greedy] - q_here[rows, batch.actions]
    assert (gap != 0).any()  # the batch's actions are not all greedy
    if not vector_mode:
        assert (gap >= 0).all()  # a* is the argmax
    expected = plain.td_targets(batch) - alpha * gap
    np.testing.assert_allclose(agent.td_targets(batch), expected, rtol=1e-5, atol=1e-5)


@pytest.mark.parametrize("backend", ["torch", "numpy"])
@pytest.mark.parametrize("double_q", [False, True])
def test_a_discount_per_objective_in_the_replay_and_the_targets(backend, double_q):
    """objective_gammas: each objective bootstraps with its own discount, 0 at a termination."""
    gammas = [1.0, 0.5, 0.9]
    agent = learner(vector_mode=True, objective_gammas=gammas, double_q=double_q, backend=backend)
    rng = np.random.default_rng(0)
    obs = rng.standard_normal((2, 1, OBS)).astype(np.float32)
    for terminated in (False, True):
        agent.observe(
            VectorStep(
                obs[0],
                np.array([1]),
                np.ones((1, D), np.float32),
                obs[1],
                np.array([terminated]),
                np.array([False]),
            )
        )
    stored = np.asarray(agent.replay.state_dict()["discounts"])
    np.testing.assert_allclose(stored, [gammas, [0, 0, 0]], rtol=1e-6)
    # By hand, on a batch with a discount vector per transition.
    torch.manual_seed(0)
    with torch.no_grad():
        for p in agent.target.parameters():
            p.add_(torch.randn_like(p) * 0.5)
    batch = random_batch()
    batch.discounts = np.where(
        (batch.discounts > 0)[:, None], np.float32(gammas), np.float32(0)
    ).astype(np.float32)
    with torch.no_grad():
        next_obs = torch.as_tensor(batch.next_obs)
        next_q = agent.target(next_obs).numpy()
        selector = agent.online(next_obs).numpy() if double_q else next_q
    rows = np.arange(len(batch.actions))
    expected = batch.rewards + batch.discounts * next_q[rows, agent.greedy_choice(selector)]
    np.testing.assert_allclose(agent.td_targets(batch), expected, rtol=1e-5, atol=1e-5)
    # With every discount at gamma it is the plain learner.
    same = learner(vector_mode=True, objective_gammas=[0.99] * D, backend=backend)
    plain = learner(vector_mode=True, backend=backend)
    same.load_state_dict(plain.state_dict())
    feed(same, 60, seed=2)
    feed(plain, 60, seed=2)
    probe = rng.standard_normal((4, OBS)).astype(np.float32)
    np.testing.assert_array_equal(same.q_values(probe), plain.q_values(probe))


@pytest.mark.parametrize(
    "options,message",
    [
        ({"objective_gammas": [1.0, 1.5, 0.9]}, "objective_gammas"),
        ({"objective_gammas": []}, "objective_gammas"),
        ({"objective_gammas": 0.99}, "objective_gammas"),  # one number, not one per objective
        ({"objective_gammas": [True, 0.9, 0.9]}, "objective_gammas"),
        ({"objective_gammas": [1.0, 0.9, 0.9], "vector_mode": False}, "needs vector Q-values"),
        ({"objective_gammas": [1.0, 0.9], "vector_mode": True}, "has 2 discounts"),
        ({"objective_gammas": [1.0, 0.9, 0.9], "envelope": True}, "envelope's target"),
    ],
)
def test_objective_gammas_that_cannot_apply_are_refused(options, message):
    with pytest.raises(ValueError, match=message):
        learner(**options)


def test_objective_gammas_without_a_scalarizer_count_is_checked_against_the_reward():
    class SumOfObjectives:  # a plugin that does not say how many objectives it ranks
        name, is_linear = "sum", False

        def best(self, q):
            return q.sum(axis=-1).argmax(axis=-1)

    config = DQNConfig().with_overrides({"vector_mode": True, "objective_gammas": [1.0, 0.9]})
    with pytest.raises(ValueError, match="reward has 3 objectives"):
        DQNLearner(config, ACTIONS, RunSettings((OBS,), D, SumOfObjectives(), total_steps=100))


@pytest.mark.parametrize("bad", [-0.1, 1.0, "half"])
def test_action_gap_outside_zero_to_one_is_refused(bad):
    with pytest.raises(ValueError, match="action_gap"):
        DQNConfig().with_overrides({"action_gap": bad})


def test_epsilon_schedules():
    config = DQNConfig()
    assert epsilon_at(config, 0) == 1.0
    assert epsilon_at(config, 1500) == pytest.approx(0.1)  # geometric: sqrt(1 * 0.01)
    assert epsilon_at(config, 3000) == pytest.approx(0.01)
    assert epsilon_at(config, 10_000) == pytest.approx(0.01)
    linear = config.with_overrides({"epsilon_schedule": "linear"})
    assert epsilon_at(linear, 1500) == pytest.approx(0.505)
    assert epsilon_at(linear, 3000) == pytest.approx(0.01)


def test_target_updates_hard_and_soft():
    hard = learner(target_update_every=5)
    soft = learner(target_update_every=1, tau=0.1)
    for agent in (hard, soft):
        with torch.no_grad():
            for p in agent.online.parameters():
                p.add_(1.0)
    before = [p.clone() for p in soft.target.parameters()]
    soft.update_target()
    for b, t, o in zip(before, soft.target.parameters(), soft.online.parameters(), strict=True):
        torch.testing.assert_close(t, 0.9 * b + 0.1 * o)
    obs = np.zeros((1, OBS), np.float32)
    reward = np.zeros((1, D), np.float32)
    no = np.zeros(1, bool)
    for _ in range(4):
        hard.observe(VectorStep(obs, np.zeros(1, np.int64), reward, obs, no, no))
    assert not torch.equal(hard.target.head.bias, hard.online.head.bias)
    hard.observe(VectorStep(obs, np.zeros(1, np.int64), reward, obs, no, no))  # the 5th transition
    assert torch.equal(hard.target.head.bias, hard.online.head.bias)


def feed(agent, steps, seed=0):
    rng = np.random.default_rng(seed)
    for _ in range(steps):
        obs = rng.standard_normal((1, OBS)).astype(np.float32)
        action = agent.act(obs)
        reward = rng.standard_normal((1, D)).astype(np.float32)
        done = np.array([rng.random() < 0.05])
        agent.observe(
            VectorStep(
                obs,
                action,
                reward,
                rng.standard_normal((1, OBS)).astype(np.float32),
                done,
                np.zeros(1, bool),
            )
        )


@pytest.mark.parametrize(
    "name,params,metric",
    [
        ("chebyshev", {"weights": [0.2, 0.5, 0.3], "reference": [2.0, 2.0, 2.0]}, "auto"),
        ("chebyshev", {"weights": [0.2, 0.5, 0.3], "reference": [2.0, 2.0, 2.0]}, "utility"),
        ("lexicographic", {"order": [1, 0, 2], "thresholds": [0.0, None, None]}, "norm"),
        ("linear", {"weights": WEIGHTS}, "scalarized"),
    ],
)
def test_vector_mode_trains_with_prioritized_replay(name, params, metric):
    scalarizer = scalarizers.get(name, **params)
    agent = learner(
        scalarizer,
        prioritized=True,
        priority_metric=metric,
        n_step=2,
        vector_mode=True,
        learning_starts=20,
    )
    assert agent.vector_mode
    feed(agent, 120)
    assert agent.updates == (120 - 20) // 4 + 1  # at transitions 20, 24, ..., 120
    assert np.isfinite(agent.last_loss)
    priorities = agent.replay.tree.get(np.arange(len(agent.replay)))
    assert (priorities > 0).all() and len(set(np.round(priorities, 8))) > 1


def test_non_linear_scalarizer_refuses_scalar_mode():
    cheb = scalarizers.get("chebyshev", weights=[0.2, 0.5, 0.3], reference=[1.0, 1.0, 1.0])
    with pytest.raises(ValueError, match="linear scalarizer"):
        learner(cheb, vector_mode=False)


def test_checkpoint_round_trip_continues_identically():
    agent = learner(prioritized=True, dueling=True, double_q=True)
    feed(agent, 200)
    clone, metadata = load_agent(
        {"agent": agent.state_dict(include_replay=True), "metadata": {"note": 1}}
    )
    assert metadata == {"note": 1}
    assert clone.steps == agent.steps and clone.updates == agent.updates
    assert clone.epsilon == agent.epsilon
    obs = np.random.default_rng(5).standard_normal((4, OBS)).astype(np.float32)
    np.testing.assert_array_equal(clone.q_values(obs), agent.q_values(obs))
    assert clone.train_step() == agent.train_step()
    np.testing.assert_array_equal(clone.q_values(obs), agent.q_values(obs))
    # The bytes form loads too (weights only by default).
    again, _ = load_agent(checkpoint_bytes(agent))
    np.testing.assert_array_equal(again.q_values(obs), agent.q_values(obs))
    assert len(again.replay) == 0


def test_non_finite_loss_names_the_step_and_keeps_the_weights():
    agent = learner(learning_rate=1e30, learning_starts=16)
    with pytest.raises(NonFiniteLossError, match=r"environment step \d+") as info:
        feed(agent, 400)
    assert info.value.step >= 16
    assert all(torch.isfinite(p).all() for p in agent.online.parameters())


def test_config_errors_name_what_is_allowed():
    with pytest.raises(UnknownHyperparameterError, match="valid names: .*learning_rate"):
        make_config("dqn", {"lr": 0.1})
    with pytest.raises(UnknownPresetError, match="available: basic_dqn, dqn"):
        make_config("rainbow")
    with pytest.raises(ValueError, match="learning_rate=nan"):
        make_config("dqn", {"learning_rate": "nan"})
    with pytest.raises(ValueError, match="gamma"):
        make_config("dqn", {"gamma": "1.5"})
    config = make_config("pdqn", {"n_step": "3", "max_grad_norm": "10", "buffer_size": "none"})
    assert config.prioritized and config.n_step == 3 and config.max_grad_norm == 10.0
    assert set(DQNConfig.describe()) == set(DQNConfig.names())
    assert make_config("basic_dqn").use_target_network is False
    with pytest.raises(ValueError, match=r"cannot parse learning_rate='fast': expected a number"):
        make_config("dqn", {"learning_rate": "fast"})
    with pytest.raises(ValueError, match=r"cannot parse hidden_sizes='64x64': expected a list"):
        make_config("dqn", {"hidden_sizes": "64x64"})


@pytest.mark.parametrize(
    "overrides,complaint",
    [
        ({"double_q": True}, "double_q=True needs a target network"),
        ({"tau": 0.005}, "tau=0.005 sets the target-network update"),
    ],
)
def test_options_that_would_do_nothing_are_rejected(overrides, complaint):
    with pytest.raises(ValueError, match=complaint):
        make_config("basic_dqn", overrides)
    make_config("dqn", overrides)  # with a target network they mean something


def test_utility_priorities_need_a_scalarizer_with_a_utility():
    lexicographic = scalarizers.get("lexicographic", order=[0, 1, 2])
    with pytest.raises(ValueError, match="priority_metric='utility' needs a scalarizer with a"):
        learner(lexicographic, prioritized=True, priority_metric="utility")
    agent = learner(lexicographic, prioritized=True, priority_metric="norm")
    feed(agent, 40)
    assert agent.updates > 0


def test_checkpoint_keeps_partial_n_step_windows():
    """Continuing from a checkpoint stores exactly the transitions the original run stores."""
    agent = learner(n_step=3, learning_starts=10_000)  # no learning: replay contents only
    feed(agent, 48, seed=1)
    windows = [len(window) for window in agent.nstep.windows]
    assert windows[0] > 0  # the checkpoint is taken mid-window
    saved = {"agent": agent.state_dict(include_replay=True), "metadata": {}}
    # By default a restored learner goes on from fresh resets: open windows end as truncations.
    fresh, _ = load_agent(saved)
    assert len(fresh.replay) == len(agent.replay) + windows[0]
    assert all(len(window) == 0 for window in fresh.nstep.windows)
    clone, _ = load_agent(saved, continue_episodes=True)
    for copy in (agent, clone):
        feed(copy, 30, seed=2)
    assert len(clone.replay) == len(agent.replay) == 78 - len(agent.nstep.windows[0])
    state, restored = agent.replay.state_dict(), clone.replay.state_dict()
    for key, value in state.items():
        np.testing.assert_array_equal(np.asarray(restored[key]), np.asarray(value), err_msg=key)


def test_end_episodes_flushes_windows_as_truncations():
    agent = learner(n_step=3, learning_starts=10_000)
    rng = np.random.default_rng(0)
    for _ in range(2):  # two steps of one episode that has not ended
        agent.observe(
            VectorStep(
                rng.standard_normal((1, OBS)).astype(np.float32),
                np.array([1]),
                np.ones((1, D), np.float32),
                rng.standard_normal((1, OBS)).astype(np.float32),
                np.array([False]),
                np.array([False]),
            )
        )
    assert len(agent.replay) == 0
    agent.end_episodes()
    assert len(agent.replay) == 2
    discounts = np.asarray(agent.replay.state_dict()["discounts"])[:2]
    gamma = agent.config.gamma
    np.testing.assert_allclose(discounts, [gamma**2, gamma], rtol=1e-6)  # bootstrapped


@pytest.mark.parametrize(
    "options",
    [
        {},
        {"vector_mode": True, "dueling": True, "double_q": True},
        {"loss": "mse", "max_grad_norm": 0.5, "use_target_network": False},
        {"prioritized": True, "vector_mode": True, "priority_metric": "norm"},
        {"prioritized": True, "dueling": True, "tau": 0.3, "target_update_every": 1},
        {"action_gap": 0.5},
        {"action_gap": 0.5, "prioritized": True, "double_q": True},
        # BasicDQN's residual gradient through the bootstrap.
        {"use_target_network": False, "bootstrap_gradient": True},
        {"use_target_network": False, "bootstrap_gradient": True, "vector_mode": True},
        {"use_target_network": False, "bootstrap_gradient": True, "prioritized": True},
        {
            "action_gap": 0.9,
            "vector_mode": True,
            "use_target_network": False,
            "scalarizer": scalarizers.get("lexicographic", order=[0, 2, 1], slack={0: 0.5}),
        },
    ],
)
def test_numpy_backend_matches_torch_autograd_and_adam(options):
    """The hand-written gradient step takes the same steps as torch's autograd and Adam."""
    assert_backends_agree(options)


@settings(max_examples=50, deadline=None)
@given(
    vector_mode=st.booleans(),
    dueling=st.booleans(),
    target=st.sampled_from(["none", "hard", "double", "soft"]),
    loss=st.sampled_from(["huber", "mse"]),
    action_gap=st.sampled_from([0.0, 0.3, 0.9]),
    n_step=st.sampled_from([1, 3]),
    objective_gammas=st.sampled_from([None, (1.0, 0.5, 0.9)]),
    residual=st.booleans(),
)
def test_numpy_backend_matches_torch_over_many_layouts(
    vector_mode, dueling, target, loss, action_gap, n_step, objective_gammas, residual
):
    """The same agreement over combinations of the options the numpy path implements."""
    options = {"vector_mode": vector_mode, "dueling": dueling, "loss": loss, "n_step": n_step}
    options["action_gap"] = action_gap
    if vector_mode:  # a discount per objective needs vector Q-values
        options["objective_gammas"] = objective_gammas
    options["use_target_network"] = target != "none"
    options["double_q"] = target == "double"
    # Without a target network and advantage learning, the residual gradient (BasicDQN's).
    options["bootstrap_gradient"] = residual and target == "none" and not action_gap
    if target == "soft":
        options.update(tau=0.3, target_update_every=1)
    # Adam divides by sqrt(v) + eps: where a gradient element is near eps (1e-8 by default),
    # float rounding of that element moves its first step by a sizeable part of the learning
    # rate (seen here: a gradient of 6e-9 gave 1.7e-5). A larger eps keeps each step a smooth
    # function of its gradient, so the comparison checks the math; the cases above check the
    # default eps.
    options["adam_eps"] = 1e-4
    assert_backends_agree(options)


def assert_backends_agree(options):
    """Train a torch and a numpy learner on the same data; assert they took the same steps."""
    agents = [learner(backend=b, **options) for b in ("torch", "numpy")]
    for agent in agents:
        feed(agent, 60, seed=4)  # same data and same seed: the same batches are drawn
    reference, fast = agents
    assert reference.updates == fast.updates > 5
    for p_ref, p_fast in zip(reference.online.parameters(), fast.online.parameters(), strict=True):
        torch.testing.assert_close(p_fast, p_ref, rtol=2e-4, atol=2e-6)
    assert fast.last_loss == pytest.approx(reference.last_loss, rel=1e-4)
    if reference.target is not None:
        for p_ref, p_fast in zip(
            reference.target.parameters(), fast.target.parameters(), strict=True
        ):
            torch.testing.assert_close(p_fast, p_ref, rtol=2e-4, atol=2e-6)
    if options.get("prioritized"):
        n = len(reference.replay)
        np.testing.assert_allclose(
            fast.replay.tree.get(np.arange(n)), reference.replay.tree.get(np.arange(n)), rtol=1e-3
        )
    # Checkpoints cross between the backends.
    crossed = learner(backend="torch", **options)
    # continue_episodes: the same episodes go on, so partial n-step windows stay open.
    crossed.load_state_dict(fast.state_dict(include_replay=True), continue_episodes=True)
    obs = np.random.default_rng(1).standard_normal((3, OBS)).astype(np.float32)
    np.testing.assert_array_equal(crossed.q_values(obs), fast.q_values(obs))
    assert crossed.train_step() == pytest.approx(fast.train_step(), rel=1e-4)


@pytest.mark.skipif(not torch.cuda.is_available(), reason="needs a CUDA device")
def test_cuda_device_trains_and_its_checkpoint_loads_on_the_cpu():
    scalarizer = scalarizers.get("linear", weights=WEIGHTS)
    config = DQNConfig().with_overrides(
        {"learning_starts": 10, "batch_size": 16, "prioritized": True, "vector_mode": True}
    )
    agent = DQNLearner(
        config, ACTIONS, RunSettings((OBS,), D, scalarizer, total_steps=1000, seed=3, device="cuda")
    )
    assert agent.backend == "torch"
    feed(agent, 60)
    assert agent.updates > 5 and np.isfinite(agent.last_loss)
    clone, _ = load_agent(checkpoint_bytes(agent), device="cpu")
    obs = np.random.default_rng(2).standard_normal((4, OBS)).astype(np.float32)
    np.testing.assert_allclose(clone.q_values(obs), agent.q_values(obs), rtol=1e-5, atol=1e-6)


def test_per_episode_epsilon_decays_at_each_episode_end_and_survives_a_checkpoint():
    agent = learner(
        epsilon_schedule="per_episode", epsilon_start=1.0, epsilon_decay=0.5, epsilon_end=0.1
    )
    rng = np.random.default_rng(0)
    seen = []
    for t in range(8):
        obs = rng.standard_normal((1, OBS)).astype(np.float32)
        agent.observe(
            VectorStep(
                obs=obs,
                actions=np.zeros(1, np.int64),
                rewards=np.zeros((1, D), np.float32),
                next_obs=obs,
                terminated=np.array([t in (1, 4)]),
                truncated=np.array([t == 6]),
            )
        )
        seen.append(agent.epsilon)
    # Episodes end at steps 1, 4 and 6: 1 -> 0.5 -> 0.25 -> 0.125; never below the end value.
    assert seen == [1.0, 0.5, 0.5, 0.5, 0.25, 0.25, 0.125, 0.125]
    assert epsilon_at(agent.config, 0, episodes=10) == 0.1
    restored = load_agent(checkpoint_bytes(agent))[0]
    assert restored.episodes == 3 and restored.epsilon == 0.125
    with pytest.raises(ValueError, match="epsilon_decay"):
        DQNConfig(epsilon_decay=0.0)


def test_random_steps_act_uniformly_at_random_whatever_the_schedule():
    # epsilon 0 by the schedule, yet the first 50 transitions are random: with the network's
    # greedy action fixed for a fixed observation, random acting shows as every action used.
    agent = learner(random_steps=50, epsilon_start=0.0, epsilon_end=0.0, learning_starts=100)
    obs = np.zeros((1, OBS), np.float32)
    greedy = int(agent.act(obs, explore=False)[0])
    taken = []
    for _ in range(60):
        taken.append(int(agent.act(obs)[0]))
        agent.observe(
            VectorStep(
                obs=obs,
                actions=np.array(taken[-1:], np.int64),
                rewards=np.zeros((1, D), np.float32),
                next_obs=obs,
                terminated=np.array([False]),
                truncated=np.array([False]),
            )
        )
    assert set(taken[:50]) == set(range(ACTIONS))
    assert epsilon_at(agent.config, 49) == 1.0 and epsilon_at(agent.config, 50) == 0.0
    assert taken[50:] == [greedy] * 10  # no update yet (learning_starts 100): still greedy
    with pytest.raises(ValueError, match="random_steps"):
        DQNConfig(random_steps=-1)


@pytest.mark.parametrize("backend", ["numpy", "torch"])
def test_annealing_decays_the_learning_rate_by_steps_and_survives_a_checkpoint(backend):
    def rate(agent):
        optimizer = agent.optimizer
        return optimizer.param_groups[0]["lr"] if backend == "torch" else optimizer.lr

    agent = learner(total_steps=400, anneal_learning_rate=True, backend=backend)
    feed(agent, 200)  # the last update at transition 200: half the run to go
    assert rate(agent) == pytest.approx(agent.config.learning_rate * 0.5)
    clone, _ = load_agent({"agent": agent.state_dict(include_replay=True), "metadata": {}})
    feed(agent, 100, seed=1)
    feed(clone, 100, seed=1)
    assert rate(agent) == rate(clone) == pytest.approx(agent.config.learning_rate * 0.25)
    obs = np.random.default_rng(5).standard_normal((4, OBS)).astype(np.float32)
    np.testing.assert_array_equal(clone.q_values(obs), agent.q_values(obs))
    plain = learner(total_steps=400, backend=backend)
    feed(plain, 300)
    assert rate(plain) == plain.config.learning_rate
    assert not np.array_equal(plain.q_values(obs), agent.q_values(obs))


def test_torch_init_draws_nn_linear_default_ranges_from_the_run_seed():
    def weights(**overrides):
        return [p.detach().clone() for p in learner(**overrides).online.parameters()]

    glorot, torch_init = weights(), weights(init="torch")
    assert all(torch.equal(a, b) for a, b in zip(torch_init, weights(init="torch"), strict=True))
    linears = [m for m in learner(init="torch").online.modules() if isinstance(m, torch.nn.Linear)]
    for layer in linears:
        bound = 1.0 / np.sqrt(layer.in_features)  # nn.Linear's default, weights and biases
        assert layer.weight.abs().max() <= bound and layer.bias.abs().max() <= bound
        assert layer.bias.abs().min() > 0  # drawn, not zeroed
        # Spread over the range: a uniform draw of this many values nears its bound.
        assert layer.weight.abs().max() > 0.8 * bound
    assert all(torch.count_nonzero(p) == 0 for p in glorot[1::2])  # Glorot: zero biases
    assert not torch.equal(glorot[0], torch_init[0])
    with pytest.raises(ValueError, match=r"init='he'.*glorot.*torch"):
        make_config("dqn", {"init": "he"})
