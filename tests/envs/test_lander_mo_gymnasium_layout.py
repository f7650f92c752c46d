"""``reward_layout="mo-gymnasium"``: MO-Gymnasium's lander reward (landing, shaping, main fuel,
side fuel) on morl's lander, held step by step to the relations its ``step`` gives, on
``mo-lunar-lander-v3`` itself and on ours, for the fidelity benchmark's controllers."""

from __future__ import annotations

import importlib.util
import sys

import gymnasium as gym
import numpy as np
import pytest
from repo_paths import BENCHMARKS

import morl.envs  # noqa: F401  (registers the ids)
from morl.envs import MO_GYMNASIUM_OBJECTIVES, OBJECTIVES

pytest.importorskip("mo_gymnasium")
pytest.importorskip("Box2D")

MOLANDER = "morl/MOLunarLander-v0"
# MO-Gymnasium's scalar reward is its vector under these weights, but on the terminal step,
# where it is the landing term alone (mo_gymnasium/envs/lunar_lander/lunar_lander.py, step).
SCALAR_WEIGHTS = np.array([1.0, 1.0, 0.30, 0.03])


def _fidelity():
    spec = importlib.util.spec_from_file_location(
        "lander_fidelity", BENCHMARKS / "lander_fidelity.py"
    )
    module = importlib.util.module_from_spec(spec)
    sys.modules.setdefault(spec.name, module)
    spec.loader.exec_module(module)
    return module


def _episode(env, controller, seed):
    rng = np.random.default_rng(seed + 1_000_003)
    observation, _ = env.reset(seed=seed)
    steps = []
    while True:
        action = controller(env, observation, rng)
        observation, reward, terminated, truncated, info = env.step(action)
        steps.append((action, np.asarray(reward, dtype=np.float64), terminated, info))
        if terminated or truncated:
            return steps


def _check_mo_gymnasium_relations(steps, scalar_key):
    for action, reward, terminated, info in steps:
        scalar = float(info[scalar_key])
        if terminated:
            assert reward[0] in (-100.0, 100.0) and scalar == reward[0]
        else:
            assert reward[0] == 0.0
            assert scalar == pytest.approx(float(reward @ SCALAR_WEIGHTS), abs=1e-4)
        # A discrete action burns one engine at full throttle for the step.
        assert reward[2] == (-1.0 if action == 2 else 0.0)
        assert reward[3] == (-1.0 if action in (1, 3) else 0.0)


@pytest.mark.parametrize("controller", ["heuristic", "random", "noop"])
def test_the_layout_obeys_mo_gymnasiums_step_as_mo_lunar_lander_does(controller):
    import mo_gymnasium  # noqa: F401  (registers its ids)

    control = _fidelity().CONTROLLERS[controller]
    theirs = gym.make("mo-lunar-lander-v3", disable_env_checker=True)
    ours = gym.make(MOLANDER, reward_layout="mo-gymnasium", disable_env_checker=True)
    assert ours.unwrapped.objectives == MO_GYMNASIUM_OBJECTIVES
    assert ours.unwrapped.reward_space.shape == theirs.unwrapped.reward_space.shape == (4,)
    for seed in range(3):
        _check_mo_gymnasium_relations(_episode(theirs, control, seed), "original_reward")
        _check_mo_gymnasium_relations(_episode(ours, control, seed), "gymnasium_reward")


@pytest.mark.parametrize("controller", ["heuristic", "random"])
def test_the_layout_is_the_same_episode_as_the_default_one(controller):
    # The layout changes the reward only: same seed, same trajectory, and its terms are the
    # default layout's with the terminal step's shaping and fuel kept.
    control = _fidelity().CONTROLLERS[controller]
    mo = gym.make(MOLANDER, reward_layout="mo-gymnasium", disable_env_checker=True)
    kept = gym.make(MOLANDER, terminal_shaping_and_fuel=True, disable_env_checker=True)
    assert kept.unwrapped.objectives == OBJECTIVES
    for seed in range(3):
        for (_, mine, _, info), (_, base, _, base_info) in zip(
            _episode(mo, control, seed), _episode(kept, control, seed), strict=True
        ):
            assert info == base_info
            landing, _, shaping, fuel = base
            assert mine[0] == landing and mine[1] == shaping
            main, side = info["main_throttle"], info["side_throttle"]
            assert mine[2] == np.float32(-main) and mine[3] == np.float32(-side)
            assert fuel == pytest.approx(0.30 * mine[2] + 0.03 * mine[3], abs=1e-6)


def test_episode_bounds_and_a_wrong_layout():
    env = gym.make(MOLANDER, reward_layout="mo-gymnasium")
    low, high = env.unwrapped.episode_return_bounds(1000)
    assert low.tolist()[::2] == [-100.0, -1000.0] and high.tolist() == [100.0, high[1], 0.0, 0.0]
    with pytest.raises(ValueError, match="allowed: 'morl', 'mo-gymnasium'"):
        gym.make(MOLANDER, reward_layout="mo")
