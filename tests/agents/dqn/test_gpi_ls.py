"""GPI-LS, the ``gpi_ls`` option of the DQN core: generalized policy improvement over fixed Q
tables, linear support's corner weights and CCS, the learner's rounds, checkpoints, a short run
on deep-sea-treasure, and what it refuses."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from gymnasium import spaces
from random_transitions import random_steps as shared_random_steps

from morl import scalarizers
from morl.agents import make_config
from morl.agents.checkpoint import checkpoint_bytes, load_agent
from morl.agents.dqn.gpi_ls import GPILSLearner, gpi_actions
from morl.agents.dqn.linear_support import LinearSupport, corner_weights
from morl.agents.protocol import RunSettings
from morl.agents.registry import make_agent
from morl.runs import TrainConfig
from morl.train import collect, open_run

OBS, ACTIONS, D = 4, 3, 2


def gpi_learner(total_steps=400, num_envs=1, **overrides):
    overrides = {
        "learning_starts": 8,
        "batch_size": 8,
        "hidden_sizes": [16, 16],
        "steps_per_weight": 50,
        **overrides,
    }
    config = make_config("gpi_ls", overrides)
    scalarizer = scalarizers.get("linear", weights=[3.0, 1.0])
    return GPILSLearner(
        config,
        ACTIONS,
        RunSettings((OBS,), D, scalarizer, total_steps=total_steps, num_envs=num_envs, seed=5),
    )


def random_steps(count, num_envs=1, seed=0):
    return shared_random_steps(count, OBS, ACTIONS, D, num_envs, seed)


def fixed_values(table):
    """A ``PolicyValues`` that gives every weight the value vector of the row of ``table``
    (value vectors) that serves it best: the values of an agent that already knows them."""

    def values(greedy, weights):
        weights = np.asarray(weights, dtype=np.float64)
        return table[(weights @ table.T).argmax(axis=1)]

    return values


# ---------------------------------------------------------------------------- GPI by hand
def test_gpi_picks_the_best_policy_for_each_weight_over_fixed_q_tables():
    # Two policies, two actions, one state. Policy 0 values (a0, a1) as (4, 0) and (0, 1);
    # policy 1 as (1, 1) and (0, 3).
    q = np.array([[[4.0, 0.0], [0.0, 1.0]], [[1.0, 1.0], [0.0, 3.0]]])
    cases = {
        (1.0, 0.0): 0,  # w . q: policy 0 (4, 0), policy 1 (1, 0): a0 of policy 0
        (0.0, 1.0): 1,  # policy 0 (0, 1), policy 1 (1, 3): a1 of policy 1
        (0.5, 0.5): 0,  # policy 0 (2, 0.5), policy 1 (1, 1.5): a0 of policy 0
        (0.2, 0.8): 1,  # policy 0 (0.8, 0.8), policy 1 (1, 2.4): a1 of policy 1
    }
    weights = np.array(list(cases))
    got = gpi_actions(np.broadcast_to(q, (len(weights), *q.shape)), weights)
    assert got.tolist() == list(cases.values())


def test_gpi_is_never_worse_than_any_of_its_policies():
    rng = np.random.default_rng(0)
    for _ in range(50):
        q = rng.standard_normal((6, 4, 5, 3))  # 6 states, 4 policies, 5 actions, 3 objectives
        weights = rng.dirichlet(np.ones(3), size=6)
        actions = gpi_actions(q, weights)
        scores = np.einsum("nkad,nd->nka", q, weights)
        chosen = scores.max(axis=1)[np.arange(6), actions]
        assert np.all(chosen >= scores.max(axis=2).max(axis=1) - 1e-12)


def test_gpi_ties_go_to_the_lowest_policy_then_action():
    q = np.ones((1, 3, 4, 2))
    assert gpi_actions(q, np.array([[0.5, 0.5]])).tolist() == [0]


# -------------------------------------------------------------------- linear support by hand
def test_corner_weights_of_a_hand_made_2d_front():
    # u(w) = max(3 w1, w2, 2 w1 + 0.9 w2) on w = (w1, 1 - w1): (0, 1) meets (2, 0.9) at
    # w1 = 0.1 / 2.1 and (2, 0.9) meets (3, 0) at w1 = 0.9 / 1.9, besides the two extremes.
    values = np.array([[3.0, 0.0], [0.0, 1.0], [2.0, 0.9]])
    got = corner_weights(values)
    expected = [0.0, 0.1 / 2.1, 0.9 / 1.9, 1.0]
    np.testing.assert_allclose(got[:, 0], expected, atol=1e-9)
    np.testing.assert_allclose(got.sum(axis=1), 1.0)


def test_a_value_beaten_everywhere_adds_no_corner():
    # (1, 1) lies under the segment from (3, 0) to (0, 3): only the extremes and the meeting
    # point of the two others are corners.
    got = corner_weights(np.array([[3.0, 0.0], [0.0, 3.0], [1.0, 1.0]]))
    np.testing.assert_allclose(got[:, 0], [0.0, 0.5, 1.0], atol=1e-9)


def brute_force_corners(values):
    # Every d-subset of the facets (the values' planes and the simplex's sides w_i = 0) meets
    # at one point of the plane sum(w) = 1; the feasible ones on the upper surface are corners.
    m, d = values.shape
    facets = [np.append(v, -1.0) for v in values]  # v . w - c = 0
    facets += [np.append(np.eye(d)[i], 0.0) for i in range(d)]  # w_i = 0
    corners = []
    for chosen in itertools.combinations(facets, d):
        system = np.vstack([*chosen, np.append(np.ones(d), 0.0)])
        if abs(np.linalg.det(system)) < 1e-9:
            continue
        solution = np.linalg.solve(system, np.append(np.zeros(d), 1.0))
        w, c = solution[:d], solution[d]
        if (w >= -1e-9).all() and c >= (values @ w).max() - 1e-9:
            corners.append(np.clip(w, 0, None) / np.clip(w, 0, None).sum())
    return np.unique(np.round(corners, 6), axis=0)


@pytest.mark.parametrize("dim", [2, 3, 4])
def test_corner_weights_match_an_enumeration_of_every_facet_meeting(dim):
    rng = np.random.default_rng(dim)
    for _ in range(10):
        values = np.round(rng.uniform(0, 10, size=(rng.integers(1, 7), dim)), 2)
        got = np.unique(np.round(corner_weights(values), 6), axis=0)
        np.testing.assert_allclose(got, brute_force_corners(values), atol=1e-5)


def test_linear_support_keeps_the_convex_coverage_set():
    support = LinearSupport(2)
    assert support.add_solution([3.0, 0.0], [1.0, 0.0])
    assert support.add_solution([0.0, 3.0], [0.0, 1.0])
    # Beaten at both visited weights and at the one it was found at: left out.
    assert not support.add_solution([1.0, 1.0], [0.5, 0.5])
    # Better than both at (0.5, 0.5): joins, and neither extreme is removed (each is still the
    # best at its own weight).
    assert support.add_solution([2.0, 2.0], [0.5, 0.5])
    assert support.values.tolist() == [[3.0, 0.0], [0.0, 3.0], [2.0, 2.0]]
    # Better than (3, 0) at every visited weight: (3, 0) goes.
    assert support.add_solution([3.5, 0.5], [1.0, 0.0])
    assert [3.0, 0.0] not in support.values.tolist()
    assert support.support.tolist()[-1] == [1.0, 0.0]


def test_linear_support_proposes_the_corner_where_gpi_gains_most():
    rng = np.random.default_rng(0)
    support = LinearSupport(2)
    # First the simplex's corners, in order, whatever the GPI policy does.
    assert support.next_weight(None, rng).tolist() == [1.0, 0.0]
    assert support.next_weight(None, rng).tolist() == [0.0, 1.0]
    support.add_solution([4.0, 0.0], [1.0, 0.0])
    support.add_solution([0.0, 4.0], [0.0, 1.0])
    # The corners are (0, 1), (0.5, 0.5), (1, 0); GPI's values there gain only in the middle,
    # where (3, 3) scores 3 against the CCS's 2.
    table = np.array([[4.0, 0.0], [0.0, 4.0], [3.0, 3.0]])
    np.testing.assert_allclose(
        support.next_weight(lambda corners: fixed_values(table)(None, corners), rng), [0.5, 0.5]
    )
    np.testing.assert_allclose(support.queue_priorities, [0.0, 0.0])
    # Once GPI gains nowhere, every corner has priority 0 and the queue is shuffled.
    support.add_solution([3.0, 3.0], [0.5, 0.5])
    table = np.array([[4.0, 0.0], [0.0, 4.0], [3.0, 3.0]])
    assert support.next_weight(lambda corners: fixed_values(table)(None, corners), rng) is not None
    assert (support.queue_priorities == 0).all()


def test_linear_support_state_round_trips():
    rng = np.random.default_rng(0)
    support = LinearSupport(3)
    support.next_weight(None, rng)
    support.add_solution([1.0, 2.0, 3.0], [1.0, 0.0, 0.0])
    copy = LinearSupport(3)
    copy.load_state_dict(support.state_dict())
    assert copy.state_dict() == support.state_dict()


# ----------------------------------------------------------------------------- the learner
def test_rounds_train_the_proposed_weight_beside_the_ccs_and_the_next_corners():
    learner = gpi_learner(total_steps=200)
    assert learner.weight_budget == 4  # 200 steps // 50 per weight
    assert learner.round_due()
    table = np.array([[5.0, 0.0], [0.0, 5.0], [4.0, 4.0]])
    values = fixed_values(table)
    assert learner.begin_round(values).tolist() == [1.0, 0.0]
    # The first round: the proposed corner of the simplex and the queue's other one.
    assert learner.support.tolist() == [[0.0, 1.0], [1.0, 0.0]]
    assert (learner.acting_weights == [1.0, 0.0]).all()
    assert not learner.round_due()
    for step in random_steps(50):
        learner.observe(step)
    assert learner.round_due()
    learner.begin_round(values)
    # Both extremes are in the CCS now; (0.5, 0.5) is where (4, 4) gains.
    np.testing.assert_allclose(learner.linear_support.values, [[0.0, 5.0], [5.0, 0.0]])
    np.testing.assert_allclose(learner.support[-1], [0.5, 0.5])
    assert learner.rounds == 2
    # An episode that ends acts next under a weight of the set.
    for step in random_steps(30, seed=1):
        learner.observe(step)
    assert any(np.allclose(learner.acting_weights[0], w) for w in learner.support)


def test_gpi_acts_by_the_best_policy_of_the_set():
    learner = gpi_learner()
    learner.begin_round(fixed_values(np.eye(2)))
    obs = np.random.default_rng(0).standard_normal((5, OBS)).astype(np.float32)
    weights = np.random.default_rng(1).dirichlet(np.ones(2), size=5).astype(np.float32)
    q = learner.support_q(obs, learner.support)  # [5, k, A, d]
    expected = gpi_actions(q, weights)
    assert learner.greedy_actions(obs, weights).tolist() == expected.tolist()
    # Its policy for one observation agrees with the batch.
    assert learner.policy(weights[0])(obs[0]) == expected[0]


def test_gpi_ls_learns_and_its_checkpoint_keeps_the_rounds():
    learner = gpi_learner(total_steps=200)
    values = fixed_values(np.array([[5.0, 0.0], [0.0, 5.0], [4.0, 4.0]]))
    learner.begin_round(values)
    losses = []
    for index, step in enumerate(random_steps(120)):
        if learner.round_due():
            learner.begin_round(values)
        losses.append(learner.observe(step).get("loss"))
        if index == 60:
            before = [p.detach().clone() for p in learner.online.parameters()]
    assert learner.updates > 100 and all(np.isfinite([x for x in losses if x is not None]))
    assert any(not (p == b).all() for p, b in zip(learner.online.parameters(), before, strict=True))
    restored, _ = load_agent(checkpoint_bytes(learner, {}, include_replay=True))
    assert isinstance(restored, GPILSLearner)
    assert restored.rounds == learner.rounds == 3
    np.testing.assert_array_equal(restored.support, learner.support)
    assert restored.linear_support.state_dict() == learner.linear_support.state_dict()
    obs = np.random.default_rng(2).standard_normal((4, OBS)).astype(np.float32)
    assert restored.greedy_actions(obs).tolist() == learner.greedy_actions(obs).tolist()


@pytest.mark.parametrize("budget, begins", [(None, [0, 100]), (3, [0, 100, 200])])
def test_a_training_run_begins_a_round_every_steps_per_weight(budget, begins):
    config = TrainConfig(
        env_id="deep-sea-treasure-v0",
        agent="gpi_ls",
        steps=250,
        seed=0,
        overrides={
            "steps_per_weight": 100,
            "weight_budget": budget,
            "hidden_sizes": [16],
            "batch_size": 16,
        },
        eval_every=0,
        eval_episodes=1,
    )
    session = open_run(config, progress=False)
    begun = []
    agent = session.run.agent
    original = agent.begin_round

    def recording(values):
        begun.append(agent.steps)
        return original(values)

    agent.begin_round = recording
    try:
        session.start()
        collect(session.run)
    finally:
        session.close()
    # 250 steps hold two whole rounds (the default budget), and the last 50 train on the
    # second round's weights; a budget of 3 begins a third round at step 200.
    assert begun == begins
    assert agent.rounds == len(begins)


# Setting W of benchmarks/gpi_ls_dst_settings.jsonl, chosen on held-out seeds 100 to 105 (both
# extremes on all six) before this test's seed 0 ran: one-hot cells, 64 x 64, lr 1e-3, 3-step
# returns, a target every 200 steps, epsilon from 1 to 0.05 over 80% of the run, four rounds.
SHORT_DST_RUN = {
    "hidden_sizes": [64, 64],
    "n_step": 3,
    "learning_rate": 0.001,
    "target_update_every": 200,
    "epsilon_start": 1.0,
    "epsilon_end": 0.05,
    "epsilon_schedule": "linear",
    "epsilon_decay_steps": 16000,
    "steps_per_weight": 5000,
    "train_every": 1,
}


@pytest.mark.slow
def test_a_short_gpi_ls_run_on_deep_sea_treasure_finds_both_extreme_treasures():
    from morl.envs.adapters import make_env
    from morl.policy_front import evaluate_front
    from morl.weight_layout import equally_spaced_weights

    env_kwargs = {"one_hot_observation": True}
    config = TrainConfig(
        env_id="deep-sea-treasure-v0",
        env_kwargs=env_kwargs,
        agent="gpi_ls",
        steps=20000,
        seed=0,
        overrides=SHORT_DST_RUN,
        eval_every=0,
        eval_episodes=1,
    )
    session = open_run(config, progress=False)
    try:
        session.start()
        collect(session.run)
    finally:
        session.close()
    weights = equally_spaced_weights(2, 100)
    front = evaluate_front(
        session.run.agent, config.env_id, env_kwargs, ("treasure", "time"), weights, 1, 0
    )
    found = {tuple(p) for p in front[["mean_treasure", "mean_time"]].round(1).to_numpy()}
    true = {
        tuple(p) for p in np.round(make_env(config.env_id).unwrapped.pareto_front(gamma=1.0), 1)
    }
    # The nearest treasure (under weights that value time) and the farthest (under weights
    # that value treasure alone), both points of the true front.
    assert {(0.7, -1.0), (23.7, -19.0)} <= found & true


# ------------------------------------------------------------------------------ refusals
def test_a_weight_budget_of_zero_is_refused_with_what_is_allowed():
    with pytest.raises(ValueError, match=r"weight_budget.*None.*>= 1"):
        make_config("gpi_ls", {"weight_budget": 0})


def test_gpi_ls_refuses_a_continuous_action_space():
    box = spaces.Box(-1.0, 1.0, shape=(2,))
    with pytest.raises(ValueError, match="gpi_ls.*Discrete"):
        make_agent(
            "gpi_ls",
            {},
            spaces.Box(-1.0, 1.0, shape=(OBS,)),
            box,
            D,
            scalarizers.get("linear", weights=[1.0, 1.0]),
            total_steps=100,
        )


def test_gpi_ls_with_envelope_or_a_non_linear_scalarizer_is_refused():
    with pytest.raises(ValueError, match="envelope and gpi_ls"):
        make_config("gpi_ls", {"envelope": True})
    config = make_config("gpi_ls")
    problem = config.scalarizer_problem(
        scalarizers.get("chebyshev", weights=[1.0, 1.0], reference=[0.0, 0.0])
    )
    assert problem is not None and problem.startswith("gpi_ls learns the policies of linear")
