"""Population training's learner: members step as their solo runs do, and fail alone."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from morl import scalarizers
from morl.agents.dqn.config import DQNConfig
from morl.agents.dqn.learner import DQNLearner
from morl.agents.dqn.population import PopulationLearner
from morl.agents.dqn.presets import THESIS_PRIORITIES
from morl.agents.protocol import RunSettings, VectorStep

CONFIGS = {
    "dqn": {},
    "double_per": {"double_q": True, "prioritized": True, "loss": "mse"},
    # The thesis's pdqn: Huber-loss priorities ** 0.5, entry at 100, independent draws, beta 0.5.
    "thesis_priorities": dict(THESIS_PRIORITIES),
    "vector_clipped": {"vector_mode": True, "max_grad_norm": 1.0, "n_step": 3},
    "annealed": {"anneal_learning_rate": True},
    "own_discounts": {"vector_mode": True, "n_step": 3, "objective_gammas": (1.0, 0.5, 0.9)},
}


def _learner(seed, weights, **settings):
    config = DQNConfig(
        **{
            "hidden_sizes": (16, 8),
            "batch_size": 8,
            "learning_starts": 16,
            "target_update_every": 20,
            "backend": "numpy",
            **settings,
        }
    )
    scalarizer = scalarizers.Linear(weights)
    return DQNLearner(config, 3, RunSettings((5,), 3, scalarizer, total_steps=400, seed=seed))


def _stream(seed, steps):
    """A member's environment: observations, rewards and episode ends from its own seed."""
    rng = np.random.default_rng(1000 + seed)
    obs = rng.standard_normal((steps + 1, 1, 5)).astype(np.float32)
    rewards = rng.standard_normal((steps, 1, 3)).astype(np.float32)
    ends = rng.random((steps, 2)) < 0.05
    return obs, rewards, ends


def _step(obs, rewards, ends, t, actions):
    return VectorStep(obs[t], actions, rewards[t], obs[t + 1], ends[t, :1], ends[t, 1:])


def _run_solo(learner, seed, steps):
    obs, rewards, ends = _stream(seed, steps)
    for t in range(steps):
        learner.observe(_step(obs, rewards, ends, t, learner.act(obs[t])))
    return learner


def _run_population(population, seeds, steps):
    streams = [_stream(seed, steps) for seed in seeds]
    for t in range(steps):
        actions = population.act(np.stack([s[0][t] for s in streams]))
        population.observe([_step(*stream, t, actions[k]) for k, stream in enumerate(streams)])
    return population


def _same(a, b):
    sa, sb = a.state_dict(include_replay=True), b.state_dict(include_replay=True)
    for key in ("online", "target"):
        for name in sa[key]:
            assert torch.equal(sa[key][name], sb[key][name]), (key, name)
    for index, entry in sa["optimizer"]["state"].items():
        for name in ("exp_avg", "exp_avg_sq"):
            assert torch.equal(entry[name], sb["optimizer"]["state"][index][name])
    assert np.array_equal(sa["replay"]["rewards"], sb["replay"]["rewards"])
    if "priorities" in sa["replay"]:  # prioritized replay: every priority, bit for bit
        assert np.array_equal(sa["replay"]["priorities"], sb["replay"]["priorities"])
        assert sa["replay"]["max_priority"] == sb["replay"]["max_priority"]
        assert a.replay.tree.total == b.replay.tree.total
        assert np.array_equal(a.replay.batch.weights, b.replay.batch.weights)
    assert (a.steps, a.updates) == (b.steps, b.updates)
    assert a.take_metrics() == pytest.approx(b.take_metrics(), nan_ok=True)


WEIGHTS = [[1.0, 0.0, 1.0], [1.0, 2.0, 0.5], [0.0, 1.0, 3.0]]


@pytest.mark.parametrize("settings", CONFIGS.values(), ids=CONFIGS)
@pytest.mark.parametrize("count", [1, 3])
def test_members_equal_their_solo_runs_bit_for_bit(count, settings):
    seeds = list(range(count))
    population = PopulationLearner([_learner(seed, WEIGHTS[seed], **settings) for seed in seeds])
    _run_population(population, seeds, 120)
    assert population.members[0].updates > 20
    for seed in seeds:
        solo = _run_solo(_learner(seed, WEIGHTS[seed], **settings), seed, 120)
        _same(population.members[seed], solo)


def test_changing_one_members_weights_leaves_the_others_unchanged():
    runs = []
    for middle in ([1.0, 2.0, 0.5], [5.0, 0.1, 0.0]):
        weights = [WEIGHTS[0], middle, WEIGHTS[2]]
        population = PopulationLearner([_learner(k, weights[k]) for k in range(3)])
        runs.append(_run_population(population, [0, 1, 2], 120))
    for k in (0, 2):
        _same(runs[0].members[k], runs[1].members[k])
    first, second = (run.members[1].state_dict()["online"] for run in runs)
    assert any(not torch.equal(first[name], second[name]) for name in first)


@pytest.mark.parametrize("prioritized", [False, True], ids=["uniform", "prioritized"])
@pytest.mark.parametrize("backend", ["numpy", "torch"])
def test_a_nan_loss_fails_that_member_alone(backend, prioritized):
    members = [_learner(k, WEIGHTS[k], backend=backend, prioritized=prioritized) for k in range(3)]
    population = PopulationLearner(members)
    _run_population(population, [0, 1, 2], 40)
    sick = population.members[1]
    frozen = {k: v.clone() for k, v in sick.state_dict()["online"].items()}
    sick.replay.rewards[:] = np.nan
    _run_population(population, [0, 1, 2], 40)
    assert list(population.failed) == [1]
    assert "non-finite TD loss" in str(population.failed[1])
    after = sick.state_dict()["online"]
    assert all(torch.equal(frozen[name], after[name]) for name in frozen)
    healthy = [population.members[k] for k in (0, 2)]
    assert all(np.isfinite(m.last_loss) for m in healthy)
    if backend == "numpy":  # the others go on as their solo runs, bit for bit
        for k in (0, 2):
            solo = _learner(k, WEIGHTS[k], backend=backend, prioritized=prioritized)
            _run_solo(_run_solo(solo, k, 40), k, 40)
            _same(population.members[k], solo)


def test_members_must_share_the_config():
    with pytest.raises(ValueError, match="another config"):
        PopulationLearner([_learner(0, WEIGHTS[0]), _learner(1, WEIGHTS[1], gamma=0.9)])


def test_a_dueling_population_is_refused_with_what_is_allowed():
    with pytest.raises(ValueError, match=r"dueling head \(allowed: dueling=false\)"):
        PopulationLearner([_learner(k, WEIGHTS[k], dueling=True) for k in (0, 1)])


def _drive_with_fixed_actions(learners, seeds, steps, population=None) -> None:
    """Feed every learner its own stream with actions from one fixed stream, so that the
    comparison sees the kernels' rounding alone (a greedy action flipped by one rounding
    would send a member down another trajectory)."""
    streams = [_stream(seed, steps) for seed in seeds]
    actions = np.random.default_rng(5).integers(3, size=(steps, len(seeds), 1))
    for t in range(steps):
        batch = [_step(*streams[k], t, actions[t, k]) for k in range(len(seeds))]
        if population is not None:
            population.observe(batch)
        else:
            for learner, step in zip(learners, batch, strict=True):
                learner.observe(step)


@pytest.mark.parametrize("name", ["dqn", "vector_clipped", "annealed", "own_discounts"])
def test_torch_path_members_equal_their_solo_runs_within_float32_rounding(name):
    # Measured: after 1,000 updates no weight of a member differs from its solo run's by more
    # than 1.2e-7 (one or two float32 ulps at the weights' scale, about 0.7); the batched
    # matmuls round differently from the solo ones, so equality is not bit for bit.
    settings = {**CONFIGS[name], "backend": "torch"}
    seeds = [0, 1, 2]
    steps = 16 + 4 * 1000  # learning starts at 16, then an update every 4 steps
    population = PopulationLearner([_learner(s, WEIGHTS[s], **settings) for s in seeds])
    solos = [_learner(s, WEIGHTS[s], **settings) for s in seeds]
    _drive_with_fixed_actions(None, seeds, steps, population)
    _drive_with_fixed_actions(solos, seeds, steps)
    for member, solo in zip(population.members, solos, strict=True):
        assert member.updates == solo.updates >= 1000
        ours, theirs = member.state_dict(), solo.state_dict()
        for key in ("online", "target"):
            for param, value in theirs[key].items():
                torch.testing.assert_close(ours[key][param], value, rtol=0, atol=1e-6)
        for index, entry in theirs["optimizer"]["state"].items():
            mine = ours["optimizer"]["state"][index]
            assert float(mine["step"]) == float(entry["step"]) == member.updates
            torch.testing.assert_close(mine["exp_avg"], entry["exp_avg"], rtol=0, atol=1e-6)
        assert member.last_loss == pytest.approx(solo.last_loss, rel=1e-5)
