"""The peer harness of benchmarks/learning.py: SB3 trains in one learn call, its schedules
intact, and is scored at every evaluation step."""

import sys

import pytest
from repo_paths import BENCHMARKS

pytest.importorskip("stable_baselines3")  # the bench extra

sys.path.insert(0, str(BENCHMARKS))

from learning import sb3_exploration, sb3_learn_with_evaluations  # noqa: E402


def test_sb3_exploration_follows_one_schedule_across_evaluations():
    import gymnasium as gym
    from stable_baselines3 import DQN

    steps, every, decay = 1000, 250, 800
    model = DQN(
        "MlpPolicy",
        gym.make("CartPole-v1"),
        learning_starts=100,
        exploration_fraction=decay / steps,
        exploration_initial_eps=1.0,
        exploration_final_eps=0.05,
        policy_kwargs={"net_arch": [8]},
        seed=0,
        device="cpu",
    )
    rates = {}

    def evaluate() -> float:
        rates[model.num_timesteps] = model.exploration_rate
        return float(model.num_timesteps)

    curve = sb3_learn_with_evaluations(model, steps, every, evaluate)
    assert list(curve) == [250, 500, 750, 1000]
    assert curve == {step: float(step) for step in curve}  # scored at that step
    for step, rate in rates.items():
        # One linear decay over the whole run, as a single learn(steps) call has it (the
        # rate is set from the step count before that step, hence the tolerance of a step).
        expected = max(0.05, 1.0 - 0.95 * step / decay)
        assert rate == pytest.approx(expected, abs=0.95 / decay + 1e-9)


def test_sb3_follows_the_thesis_exploration_schedule_of_the_config():
    import gymnasium as gym
    from stable_baselines3 import DQN

    from morl.agents import make_config
    from morl.agents.dqn.learner import epsilon_at

    config = make_config("dqn", {})  # the thesis's 0.01 + 0.99 exp(-t / 3000)
    steps, every = 1200, 300
    model = DQN("MlpPolicy", gym.make("CartPole-v1"), learning_starts=100, seed=0, device="cpu")
    model.exploration_schedule = sb3_exploration(config, steps)
    rates = {}

    def evaluate() -> float:
        rates[model.num_timesteps] = model.exploration_rate
        return 0.0

    sb3_learn_with_evaluations(model, steps, every, evaluate)
    for step, rate in rates.items():  # SB3 set it at the step before the evaluation's
        assert rate == pytest.approx(epsilon_at(config, step - 1), rel=1e-6)
    assert rates[300] == pytest.approx(0.01 + 0.99 * 2.718281828 ** (-299 / 3000), rel=1e-6)
