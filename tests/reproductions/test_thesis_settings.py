"""The thesis's presets are its ReinforcementLearning.jl agents (seed 001, ``conf.jl`` and the
agent definitions): the exploration schedule, BasicDQN's update every step, PDQN's priorities,
and A2C's budget of 16-env steps."""

from __future__ import annotations

import copy
import math
import sys

import numpy as np
import pytest
import torch
import torch.nn.functional as F
from random_transitions import feed
from repo_paths import REPO

from morl import scalarizers
from morl.agents import make_config
from morl.agents.dqn.learner import DQNLearner, epsilon_at
from morl.agents.dqn.prioritized import PrioritizedReplayBuffer
from morl.agents.protocol import RunSettings, VectorStep
from morl.agents.registry import recommended_num_envs
from morl.study.expand import expand
from morl.study.validate import load_study_text

ROOT = REPO
sys.path.insert(0, str(ROOT / "paper_figs"))
import thesis  # noqa: E402  (paper_figs is a folder of scripts, not a package)

OBS, ACTIONS = 4, 3


def thesis_learner(preset: str, total_steps: int = 2000, **overrides) -> DQNLearner:
    config = make_config(preset, overrides)
    return DQNLearner(
        config,
        ACTIONS,
        RunSettings(
            (OBS,), 1, scalarizers.get("linear", weights=[1.0]), total_steps=total_steps, seed=0
        ),
    )


@pytest.mark.parametrize("preset", ["basic_dqn", "dqn", "pdqn"])
def test_the_thesis_presets_explore_as_its_exponential_explorer(preset):
    # EpsilonGreedyExplorer(kind = :exp, stable = 0.01, decaysteps = 3000): 0.01 + 0.99 e^(-t/3000).
    config = make_config(preset, {})
    assert epsilon_at(config, 0) == 1.0
    assert epsilon_at(config, 3000) == pytest.approx(0.374, abs=5e-4)
    assert epsilon_at(config, 9000) == pytest.approx(0.059, abs=5e-4)
    assert epsilon_at(config, 15000) == pytest.approx(0.017, abs=5e-4)
    assert epsilon_at(config, 10**7) == pytest.approx(0.01)
    # The schedule is the one core's option: the geometric decay is still reachable by name.
    geometric = make_config(preset, {"epsilon_schedule": "exponential"})
    assert epsilon_at(geometric, 3000) == pytest.approx(0.01)


def test_basic_dqn_takes_a_gradient_step_every_transition_and_dqn_every_fourth():
    steps, starts = 300, 100  # the thesis's min_replay_history is 100
    basic, dqn = thesis_learner("basic_dqn"), thesis_learner("dqn")
    for agent in (basic, dqn):
        assert agent.config.learning_starts == starts
        feed(agent, steps)
    assert basic.target is None
    assert basic.updates == steps - starts + 1  # one at every transition from the 100th on
    assert dqn.updates == steps // 4 - starts // 4 + 1


def test_rl_jl_priorities_are_the_square_root_of_each_transitions_huber_loss():
    config = make_config("pdqn", {})
    buffer = PrioritizedReplayBuffer(
        8,
        (OBS,),
        1,
        4,
        alpha=config.priority_alpha,
        eps=config.priority_eps,
        source=config.priority_source,
        initial=config.priority_initial,
    )
    for _ in range(6):
        buffer.add(np.zeros(OBS, np.float32), 0, np.zeros(1, np.float32), np.zeros(OBS), 0.99)
    rng = np.random.default_rng(0)
    buffer.sample(rng)
    # default_priority = 100: every new transition enters the sum tree at 100.
    np.testing.assert_array_equal(buffer.tree.get(np.arange(6)), np.full(6, 100.0))
    errors = np.array([0.2, -0.5, 3.0, -1.0])
    buffer.update_priorities(np.array([0, 1, 2, 3]), errors)
    huber = np.array([0.5 * 0.2**2, 0.5 * 0.5**2, 3.0 - 0.5, 0.5])
    stored = (huber + 1e-10) ** 0.5  # (huber_loss_unreduced + 1f-10) .^ beta_priority
    np.testing.assert_allclose(buffer.tree.get(np.arange(4)), stored, rtol=1e-12)
    # Still 100 for a new transition, not the largest priority seen.
    buffer.add(np.zeros(OBS, np.float32), 0, np.zeros(1, np.float32), np.zeros(OBS), 0.99)
    batch = buffer.sample(rng, beta=0.5)
    assert buffer.tree.get(np.array([6]))[0] == 100.0
    # weights = 1 ./ (priorities .^ beta), divided by the batch's largest.
    weights = buffer.tree.get(batch.indices) ** -0.5
    np.testing.assert_allclose(batch.weights, weights / weights.max(), rtol=1e-6)


def test_pdqn_keeps_beta_at_one_half_for_the_whole_run():
    agent = thesis_learner("pdqn", total_steps=1000)
    assert agent.beta == 0.5
    feed(agent, 200)
    agent.steps = 1000
    assert agent.beta == 0.5
    assert thesis_learner("per_dqn", total_steps=1000).beta == 0.4  # annealed to 1 there


@pytest.mark.parametrize("backend", ["numpy", "torch"])
def test_pdqn_learns_the_importance_weighted_mean_and_stores_its_priorities(backend):
    agent = thesis_learner("pdqn", backend=backend, learning_starts=40, batch_size=16)
    feed(agent, 40)
    replay = agent.replay
    state = agent.rng.bit_generator.state
    batch = replay.sample(agent.rng, agent.beta)
    indices, weights = batch.indices.copy(), torch.as_tensor(batch.weights.copy())
    targets = torch.as_tensor(agent.td_targets(batch))
    obs = torch.as_tensor(batch.obs)
    q_taken = agent.online(obs).gather(1, torch.as_tensor(batch.actions).view(-1, 1)).squeeze(1)
    losses = F.smooth_l1_loss(q_taken, targets, reduction="none").detach()
    agent.rng.bit_generator.state = state  # the same batch again
    loss = agent.train_step()
    # dot(weights, batch_losses) / batch_size
    assert loss == pytest.approx(float((weights * losses).sum() / 16), rel=1e-5)
    distinct, first = np.unique(indices, return_index=True)
    np.testing.assert_allclose(
        replay.tree.get(distinct), ((losses + 1e-10) ** 0.5).numpy()[first], rtol=1e-4
    )


@pytest.mark.parametrize("backend", ["torch", "numpy"])
def test_basic_dqn_differentiates_through_its_bootstrap(backend):
    agent = thesis_learner("basic_dqn", learning_starts=40, batch_size=16, backend=backend)
    assert agent.config.max_grad_norm is None  # the gradient below is the one Adam takes
    feed(agent, 40)
    batch = agent.replay.sample(agent.rng)
    obs, next_obs = torch.as_tensor(batch.obs.copy()), torch.as_tensor(batch.next_obs.copy())
    actions = torch.as_tensor(batch.actions.copy()).view(-1, 1)
    rewards = torch.as_tensor(batch.rewards.copy())[:, 0]
    discounts = torch.as_tensor(batch.discounts.copy())
    network = copy.deepcopy(agent.online)  # the parameters the step starts from
    if backend == "torch":
        agent._load_batch(batch)
        loss, _, _ = agent._torch_loss()
        agent.optimizer.zero_grad()
        loss.backward()
        got = [p.grad.clone() for p in agent.online.parameters()]
    else:  # the hand-written step leaves its gradient in the flat gradient array
        agent._numpy_train_step(batch)
        got = [torch.as_tensor(g.copy()) for g in agent.online_flat.grad_views]
    # By hand: G = r + gamma (1 - t) max_a Q(s', a) inside the gradient, as BasicDQNLearner.
    q = network(obs).gather(1, actions).squeeze(1)
    bootstrap = rewards + discounts * network(next_obs).max(dim=1).values
    F.smooth_l1_loss(q, bootstrap).backward()
    expected = [p.grad.clone() for p in network.parameters()]
    for g, e in zip(got, expected, strict=True):
        torch.testing.assert_close(g, e, rtol=1e-4, atol=1e-6)
    network.zero_grad()
    q = network(obs).gather(1, actions).squeeze(1)
    F.smooth_l1_loss(q, bootstrap.detach()).backward()  # the semi-gradient
    semi = [p.grad.clone() for p in network.parameters()]
    assert not all(torch.allclose(g, s) for g, s in zip(got, semi, strict=True))


@pytest.mark.parametrize(("preset", "bootstrapped"), [("dqn", False), ("double_dqn", True)])
def test_the_thesis_presets_learn_a_time_limit_as_terminal(preset, bootstrapped):
    agent = thesis_learner(preset)
    obs = np.zeros((1, OBS), np.float32)
    agent.observe(
        VectorStep(
            obs, np.zeros(1, np.int64), np.zeros((1, 1), np.float32), obs,
            np.zeros(1, bool), np.ones(1, bool),
        )
    )  # fmt: skip
    assert agent.replay.discounts[0] == (pytest.approx(0.99) if bootstrapped else 0.0)


def test_the_earlier_pdqn_stays_reachable_as_per_dqn():
    per = make_config("per_dqn", {})
    assert per.prioritized and per.priority_source == "td_error"
    assert per.priority_initial is None and per.priority_alpha == 0.6
    assert (per.priority_beta_start, per.priority_beta_end) == (0.4, 1.0)
    assert per.epsilon_schedule == "exponential" and per.bootstrap_truncated


def test_the_a2c_row_trains_16_times_the_thesis_steps_as_16_env_steps():
    budget = thesis.FULL
    a2c_budget = thesis.Budget(budget.seeds, budget.steps * thesis.A2C_ENVS, budget.quick)
    text = thesis.study_text("thesis-a2c", ("a2c",), thesis.WEIGHTINGS, a2c_budget)
    runs = expand(load_study_text(text))
    assert len(runs) == len(budget.seeds) * len(thesis.WEIGHTINGS)
    for run in runs:
        assert run.config["agent"] == "a2c"
        num_envs = run.config.get("num_envs") or recommended_num_envs("a2c")
        assert num_envs == 16
        # StopAfterStep(150_000) of the 16-env MultiThreadEnv: 150,000 steps of 16 transitions.
        assert run.config["steps"] == 150_000 * num_envs


# The thesis's captions (001:281-318), as figure number -> (algorithm, environment).
CAPTIONS = {
    "4.1": ("BasicDQN", "original"),
    "4.2": ("BasicDQN", "custom"),
    "4.3": ("DQN", "original"),
    "4.4": ("DQN", "custom"),
    "4.5": ("PDQN", "original"),
    "4.6": ("PDQN", "custom"),
}
PRESET_OF = {"BasicDQN": "basic_dqn", "DQN": "dqn", "PDQN": "pdqn"}
WEIGHTING_OF = {"original": "gymnasium", "custom": "thesis"}


def test_the_figures_are_numbered_as_the_thesis_numbers_them():
    drawn = {
        number.replace("_", "."): key
        for key, number in thesis.FIGURES.items()
        if number.startswith("4_")
    }
    expected = {n: (PRESET_OF[a], WEIGHTING_OF[e]) for n, (a, e) in CAPTIONS.items()}
    assert drawn == expected
    seed = ROOT.parent / "shared" / "seeds" / "001_4ecf66ab6c888314.txt"
    if seed.is_file():  # the captions above, checked against the seed where it is at hand
        text = seed.read_text()
        for number, (algorithm, environment) in CAPTIONS.items():
            assert f"Figure {number}: Training with {algorithm} and {environment}" in text


def test_exp_schedule_is_what_its_formula_says_at_every_step():
    config = make_config("dqn", {})
    for t in range(0, 40_000, 997):
        assert epsilon_at(config, t) == 0.01 + 0.99 * math.exp(-t / 3000)


@pytest.mark.parametrize(
    ("overrides", "bootstrapped"), [({}, False), ({"bootstrap_truncated": True}, True)]
)
def test_the_thesis_a2c_ends_its_returns_at_a_time_limit(overrides, bootstrapped):
    from gymnasium import spaces

    from morl.agents.actor_critic.learner import OnPolicyLearner

    # A 2-step rollout, so that one stored step does not update yet.
    config = make_config("a2c", {"n_steps": 2, **overrides})
    agent = OnPolicyLearner(
        config,
        spaces.Discrete(ACTIONS),
        RunSettings(
            (OBS,), 1, scalarizers.get("linear", weights=[1.0]), total_steps=100, num_envs=2, seed=0
        ),
    )
    obs = np.random.default_rng(0).standard_normal((2, OBS)).astype(np.float32)
    actions = agent.act(obs)
    ones, no = np.ones((2, 1), np.float32), np.zeros(2, bool)
    agent.observe(VectorStep(obs, actions, ones, obs, no, np.array([True, False])))
    _, returns = agent._advantages()  # the critic targets of the stored step
    with torch.inference_mode():
        value = agent.network.value(torch.as_tensor(obs)).numpy().reshape(2)
    # env 0 hit its time limit: its return ends there unless truncation bootstraps.
    expected = 1.0 + (0.99 * value[0] if bootstrapped else 0.0)
    assert returns.reshape(2)[0] == pytest.approx(expected, rel=1e-5)
    assert returns.reshape(2)[1] == pytest.approx(1.0 + 0.99 * value[1], rel=1e-5)


def test_pdqn_draws_its_minibatch_index_by_index_in_proportion_to_priority():
    from morl.agents.sum_tree import SumTree

    tree = SumTree(4)
    tree.update(np.arange(4), np.array([1.0, 2.0, 3.0, 4.0]))
    rng = np.random.default_rng(0)
    draws = np.concatenate([tree.sample(64, rng, stratified=False) for _ in range(500)])
    np.testing.assert_allclose(
        np.bincount(draws, minlength=4) / draws.size, [0.1, 0.2, 0.3, 0.4], atol=0.01
    )
    # Independent draws can repeat an index more often than its share allows in one batch;
    # stratified draws cannot (each slice of the total gives one index).
    small = SumTree(2)
    small.update(np.arange(2), np.array([1.0, 1.0]))
    stratified = small.sample(2, rng)
    assert sorted(stratified) == [0, 1]
    assert any(len(set(small.sample(2, rng, stratified=False))) == 1 for _ in range(50))
    assert not make_config("pdqn", {}).priority_stratified
    assert make_config("per_dqn", {}).priority_stratified


def test_the_thesis_a2c_networks_are_its_small_net_model():
    from gymnasium import spaces

    from morl.agents.actor_critic.learner import OnPolicyLearner

    agent = OnPolicyLearner(
        make_config("a2c", {}),
        spaces.Discrete(4),
        RunSettings(
            (8,), 1, scalarizers.get("linear", weights=[1.0]), total_steps=100, num_envs=16, seed=0
        ),
    )
    network = agent.network
    for trunk, head in (
        (network.actor_trunk, network.policy_head),
        (network.critic_trunk, network.value_head),
    ):
        linears = [m for m in trunk if isinstance(m, torch.nn.Linear)] + [head]
        assert [(m.in_features, m.out_features) for m in linears][:3] == [
            (8, 32),
            (32, 32),
            (32, 16),
        ]
        assert all(
            isinstance(m, torch.nn.LeakyReLU) and m.negative_slope == 0.01
            for m in trunk
            if not isinstance(m, torch.nn.Linear)
        )
        for m in linears:  # Glorot uniform: within +-sqrt(6 / (fan_in + fan_out)), zero biases
            bound = math.sqrt(6.0 / (m.in_features + m.out_features))
            assert float(m.weight.abs().max()) <= bound
            assert float(m.weight.abs().max()) > 0.5 * bound
            assert not m.bias.any()
    assert network.policy_head.out_features == 4 and network.value_head.out_features == 1
