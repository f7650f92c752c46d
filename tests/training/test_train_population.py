"""Population training end to end: each member is the run it stands for, and fails alone."""

from __future__ import annotations

import dataclasses
import json

import pytest
import torch

from morl import scalarizers
from morl.agents import NonFiniteLossError, make_agent, make_population
from morl.agents.checkpoint import load_agent
from morl.envs.adapters import make_env
from morl.envs.lander_batch import BATCH_PAYS_FROM, LanderBatch
from morl.train import TrainConfig, train
from morl.train_population import population_problem, train_population

LANDER = "morl/MOLunarLander-v0"
SHORT = {"learning_starts": 200, "epsilon_decay_steps": 1000, "target_update_every": 250}


def _config(seed: int, scalarizer: dict, agent: str = "dqn", **overrides) -> TrainConfig:
    return TrainConfig(
        env_id=LANDER,
        agent=agent,
        scalarizer=scalarizer,
        seed=seed,
        steps=1600,
        overrides={**SHORT, **overrides},
        eval_every=800,
        eval_episodes=2,
    )


def _linear(*weights: float) -> dict:
    return {"name": "linear", "params": {"weights": list(weights)}}


def _same(a, b) -> bool:
    # As JSON, so that a scalarizer without a utility (NaN in the logs) compares equal too.
    return json.dumps(a, sort_keys=True) == json.dumps(b, sort_keys=True)


def _assert_members_are_solo_runs(configs: list[TrainConfig]) -> None:
    """A population of ``configs`` and one of its first alone: every member is its solo run."""
    members = train_population(configs)
    assert all(len(m.episodes) > 3 for m in members)
    for config, member in zip(configs, members, strict=True):
        _assert_same_run(train(config, progress=False), member)
    (alone,) = train_population(configs[:1])
    _assert_same_run(train(configs[0], progress=False), alone)


def _assert_same_run(solo, member) -> None:
    assert _same(member.episodes, solo.episodes)
    assert _same(member.evaluations, solo.evaluations)
    assert _same(member.final_evaluation, solo.final_evaluation)
    assert _same(member.metrics_without_speed(), solo.metrics_without_speed())
    # The checkpoint holds the weights, Adam's moments, the replay and the counters.
    assert member.checkpoint == solo.checkpoint


@pytest.fixture(autouse=True)
def _metrics_without_speed(monkeypatch):
    # steps_per_second is a wall-clock measurement, the one column a rerun cannot repeat.
    from morl.runs import RunResult

    def metrics_without_speed(self):
        return [{k: v for k, v in row.items() if k != "steps_per_second"} for row in self.metrics]

    monkeypatch.setattr(RunResult, "metrics_without_speed", metrics_without_speed, raising=False)


def test_a_population_of_one_is_the_solo_run():
    config = _config(3, _linear(5, 50, 1, 1), agent="pdqn")
    (member,) = train_population([config])
    _assert_same_run(train(config, progress=False), member)


CASES = {
    "scalar": ("dqn", [_linear(1, 0, 1, 1), _linear(5, 50, 1, 1), _linear(0, 100, 1, 1)], {}),
    "vector_nonlinear": (
        "basic_dqn",
        [
            {"name": "chebyshev", "params": {"weights": [1, 1, 1, 1], "reference": [0, 0, 0, 0]}},
            {"name": "lexicographic", "params": {"order": [2, 0, 1, 3]}},
            _linear(1, 0, 1, 1),
        ],
        # No target network, with the semi-gradient.
        {"vector_mode": True, "bootstrap_gradient": False},
    ),
    # The thesis's BasicDQN: the residual gradient through the bootstrap, in scalar and vector
    # mode.
    "basic_dqn": ("basic_dqn", [_linear(1, 0, 1, 1), _linear(5, 50, 1, 1)], {}),
    "basic_dqn_vector": (
        "basic_dqn",
        [
            {"name": "chebyshev", "params": {"weights": [1, 1, 1, 1], "reference": [0, 0, 0, 0]}},
            _linear(0, 100, 1, 1),
        ],
        {"vector_mode": True},
    ),
}


@pytest.mark.parametrize("agent,scalarizers,overrides", CASES.values(), ids=CASES)
def test_members_equal_their_solo_runs_bit_for_bit(agent, scalarizers, overrides):
    configs = [
        _config(seed, scalarizer, agent, **overrides) for seed, scalarizer in enumerate(scalarizers)
    ]
    members = train_population(configs)
    assert all(len(m.episodes) > 3 for m in members)
    for config, member in zip(configs, members, strict=True):
        _assert_same_run(train(config, progress=False), member)


def test_one_members_nan_loss_fails_that_member_alone():
    # A weight this large overflows the scalarized reward to inf: that member's TD loss is
    # not finite from its first update on.
    configs = [_config(0, _linear(1, 0, 1, 1)), _config(1, _linear(1, 0, 3e38, 1))]
    healthy, sick = train_population(configs)
    assert isinstance(sick, NonFiniteLossError)
    assert "non-finite TD loss" in str(sick)
    _assert_same_run(train(configs[0], progress=False), healthy)


def test_which_runs_can_share_a_population():
    base = _config(0, _linear(1, 0, 1, 1))
    other_seed_and_weights = dataclasses.replace(base, seed=4, scalarizer=_linear(0, 1, 1, 1))
    assert population_problem([base, other_seed_and_weights]) is None
    other_steps = dataclasses.replace(base, steps=3200)
    assert "differs from run 0" in population_problem([base, other_steps])
    other_gamma = dataclasses.replace(base, overrides={**base.overrides, "gamma": 0.9})
    assert "differs from run 0" in population_problem([base, other_gamma])
    dueling = dataclasses.replace(base, agent="dueling_dqn")
    assert "dueling" in population_problem([dueling])
    gap = dataclasses.replace(base, overrides={**base.overrides, "action_gap": 0.5})
    assert "advantage learning" in population_problem([gap])
    a2c = dataclasses.replace(base, agent="a2c", overrides={})
    assert population_problem([a2c]) is None  # the actor-critic family trains in populations
    full_return = dataclasses.replace(base, agent="ac_full_return", overrides={})
    assert "full-return updates" in population_problem([full_return])
    # 3-step returns: the replays of 1 env differ by up to 2 transitions until the warm-up ends.
    nstep = dataclasses.replace(
        base, overrides={**base.overrides, "n_step": 3, "learning_starts": 60, "batch_size": 64}
    )
    assert "learning_starts >= batch_size + num_envs * (n_step - 1) = 66" in population_problem(
        [nstep]
    )
    enough = dataclasses.replace(nstep, overrides={**nstep.overrides, "learning_starts": 66})
    assert population_problem([enough]) is None
    kl = dataclasses.replace(base, agent="ppo", overrides={"target_kl": 0.02})
    assert "target_kl" in population_problem([kl])
    td3 = dataclasses.replace(
        base, env_id="morl/MOLunarLanderContinuous-v0", agent="td3", overrides={}
    )
    assert "numpy kernels" in population_problem([td3])  # 256 wide: auto takes torch
    assert population_problem([dataclasses.replace(td3, agent="td3_lander")]) is None
    torch_backend = dataclasses.replace(base, overrides={**base.overrides, "backend": "torch"})
    assert population_problem([torch_backend, torch_backend]) is None
    assert "differs from run 0" in population_problem([base, torch_backend])
    with pytest.raises(ValueError, match="cannot train as one population"):
        train_population([base, other_steps])


def test_the_torch_path_trains_a_population_and_a_population_of_one_is_the_solo_run():
    torch_only = {"backend": "torch"}
    configs = [
        _config(0, _linear(1, 0, 1, 1), **torch_only),
        _config(1, _linear(0, 100, 1, 1), **torch_only),
    ]
    members = train_population(configs)
    for config, member in zip(configs, members, strict=True):
        assert member.final_evaluation["step"] == config.steps
        assert len(member.episodes) > 3
        assert member.metrics and all(row["loss"] >= 0 for row in member.metrics)
    (alone,) = train_population(configs[:1])
    _assert_same_run(train(configs[0], progress=False), alone)


def test_members_whose_landers_step_as_one_batch_equal_their_solo_runs(monkeypatch):

    # 2 members of BATCH_PAYS_FROM / 2 envs: their landers step as one LanderBatch, while
    # each solo run, with half as many, steps its landers one by one.
    num_envs = BATCH_PAYS_FROM // 2
    configs = [
        dataclasses.replace(
            _config(seed, scalarizer), num_envs=num_envs, steps=BATCH_PAYS_FROM * 100
        )
        for seed, scalarizer in enumerate([_linear(1, 0, 1, 1), _linear(5, 50, 1, 1)])
    ]
    batched_steps = []
    real_step_into = LanderBatch.step_into

    def counted_step_into(self, *args):
        batched_steps.append(self.num_landers)
        return real_step_into(self, *args)

    monkeypatch.setattr(LanderBatch, "step_into", counted_step_into)
    members = train_population(configs)
    assert batched_steps == [2 * num_envs] * 200
    assert all(len(m.episodes) > 3 for m in members)
    for config, member in zip(configs, members, strict=True):
        _assert_same_run(train(config, progress=False), member)


def test_a_nan_member_of_a_batched_population_fails_alone():

    num_envs = BATCH_PAYS_FROM // 2
    configs = [
        dataclasses.replace(
            _config(0, _linear(1, 0, 1, 1)), num_envs=num_envs, steps=BATCH_PAYS_FROM * 100
        ),
        dataclasses.replace(
            _config(1, _linear(1, 0, 3e38, 1)), num_envs=num_envs, steps=BATCH_PAYS_FROM * 100
        ),
    ]
    healthy, sick = train_population(configs)
    assert isinstance(sick, NonFiniteLossError)
    _assert_same_run(train(configs[0], progress=False), healthy)


def _on_policy_config(seed: int, scalarizer: dict, agent: str, env_id: str = LANDER, **overrides):
    return TrainConfig(
        env_id=env_id,
        agent=agent,
        scalarizer=scalarizer,
        seed=seed,
        steps=2400,
        num_envs=4,
        overrides=overrides,
        eval_every=1200,
        eval_episodes=2,
    )


ON_POLICY_CASES = {
    # PPO: 4 epochs of 4 shuffled minibatches, clipping, annealed Adam.
    "ppo": ("ppo", LANDER, {"n_steps": 64, "anneal_learning_rate": True}),
    # A2C: one full-batch step per rollout, RMSprop, gradient clipping.
    "a2c": ("a2c", LANDER, {}),
    # The course report's n-step returns, and vector mode (a value head per objective).
    "n_step_vector": ("ac_n_step", LANDER, {"vector_mode": True}),
    # Gaussian actions on the continuous lander, with value clipping.
    "ppo_continuous": (
        "ppo",
        "morl/MOLunarLanderContinuous-v0",
        {"n_steps": 64, "clip_range_value": 0.2},
    ),
}


@pytest.mark.parametrize("agent,env_id,overrides", ON_POLICY_CASES.values(), ids=ON_POLICY_CASES)
def test_on_policy_members_equal_their_solo_runs_bit_for_bit(agent, env_id, overrides):
    scalarizers = [_linear(1, 0, 1, 1), _linear(5, 50, 1, 1), _linear(0, 100, 1, 1)]
    configs = [
        _on_policy_config(seed, scalarizer, agent, env_id, **overrides)
        for seed, scalarizer in enumerate(scalarizers)
    ]
    _assert_members_are_solo_runs(configs)


def test_one_on_policy_members_nan_loss_fails_that_member_alone():
    configs = [
        _on_policy_config(0, _linear(1, 0, 1, 1), "ppo", n_steps=64),
        _on_policy_config(1, _linear(1, 0, 3e38, 1), "ppo", n_steps=64),
    ]
    healthy, sick = train_population(configs)
    assert isinstance(sick, NonFiniteLossError)
    _assert_same_run(train(configs[0], progress=False), healthy)


DDPG_CASES = {
    # TD3 for the lander: twin critics, target smoothing, delayed actor updates (narrower nets
    # than its 128-128, for the test's time).
    "td3_lander": (
        "td3_lander",
        {
            "learning_starts": 300,
            "batch_size": 64,
            "actor_hidden_sizes": [32, 32],
            "critic_hidden_sizes": [32, 32],
        },
    ),
    # One critic, vector mode (a value per objective), 3-step returns, gradient clipping, an
    # annealed learning rate, the target actor as the greedy policy.
    "ddpg_vector": (
        "ddpg_lander_nstep",
        {
            "learning_starts": 300,
            "batch_size": 64,
            "vector_mode": True,
            "max_grad_norm": 1.0,
            "anneal_learning_rate": True,
            "actor_hidden_sizes": [32, 32],
            "critic_hidden_sizes": [32, 32],
        },
    ),
    # Ornstein-Uhlenbeck noise and critic weight decay (Lillicrap et al.'s DDPG), small nets.
    "ddpg_lillicrap": (
        "ddpg_lillicrap",
        {
            "learning_starts": 300,
            "actor_hidden_sizes": [32, 32],
            "critic_hidden_sizes": [32, 32],
        },
    ),
}


def _ddpg_config(seed: int, scalarizer: dict, agent: str, **overrides) -> TrainConfig:
    return TrainConfig(
        env_id="morl/MOLunarLanderContinuous-v0",
        agent=agent,
        scalarizer=scalarizer,
        seed=seed,
        steps=900,
        num_envs=2,
        overrides=overrides,
        eval_every=450,
        eval_episodes=2,
    )


@pytest.mark.parametrize("agent,overrides", DDPG_CASES.values(), ids=DDPG_CASES)
def test_ddpg_members_equal_their_solo_runs_bit_for_bit(agent, overrides):
    scalarizers = [_linear(1, 0, 1, 1), _linear(5, 50, 1, 1), _linear(0, 100, 1, 1)]
    configs = [
        _ddpg_config(seed, scalarizer, agent, **overrides)
        for seed, scalarizer in enumerate(scalarizers)
    ]
    _assert_members_are_solo_runs(configs)


def test_one_ddpg_members_nan_loss_fails_that_member_alone():
    overrides = {
        "learning_starts": 300,
        "batch_size": 64,
        "actor_hidden_sizes": [32, 32],
        "critic_hidden_sizes": [32, 32],
    }
    configs = [
        _ddpg_config(0, _linear(1, 0, 1, 1), "td3_lander", **overrides),
        _ddpg_config(1, _linear(1, 0, 3e38, 1), "td3_lander", **overrides),
    ]
    healthy, sick = train_population(configs)
    assert isinstance(sick, NonFiniteLossError)
    _assert_same_run(train(configs[0], progress=False), healthy)


@pytest.mark.skipif(not torch.cuda.is_available(), reason="needs a CUDA device")
def test_a_population_trains_on_cuda_and_its_checkpoints_load_on_the_cpu():

    # The torch kernels (population_torch) on the device, 8 members: the GPU path.
    configs = [
        dataclasses.replace(_config(seed, _linear(1, 0, 1, seed)), device="cuda")
        for seed in range(8)
    ]
    members = train_population(configs)
    assert not [m for m in members if isinstance(m, Exception)]
    for member in members:
        assert len(member.episodes) > 3
        agent, _ = load_agent(member.checkpoint, device="cpu")
        assert agent.updates > 0
        parameters = torch.cat([p.detach().flatten() for p in agent.online.parameters()])
        assert torch.isfinite(parameters).all()


@pytest.mark.parametrize(
    "preset,env_id,overrides,reason",
    [
        ("ppo", LANDER, {"backend": "torch"}, "the actor-critic population steps the numpy"),
        ("ppo", LANDER, {"target_kl": 0.01}, "target_kl ends each member's epochs"),
        ("td3", "morl/MOLunarLanderContinuous-v0", {}, "the DDPG population steps the numpy"),
    ],
)
def test_a_population_refuses_learners_its_kernels_cannot_step(preset, env_id, overrides, reason):

    env = make_env(env_id)
    members = [
        make_agent(
            preset,
            overrides,
            env.observation_space,
            env.action_space,
            env.reward_dim,
            scalarizers.get("linear", weights=[1.0, 0.0, 1.0, 1.0]),
            total_steps=1000,
            seed=seed,
        )
        for seed in (0, 1)
    ]
    with pytest.raises(ValueError, match=f"cannot train as one population: {reason}") as error:
        make_population(members)
    assert "\n" not in str(error.value) and "allowed" in str(error.value)
