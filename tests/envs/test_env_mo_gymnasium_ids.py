"""MO-Gymnasium's ids work wherever morl takes an env id, with named objectives.

Each check runs in a fresh interpreter: once anything has imported mo_gymnasium, its ids are
registered, and whether morl registers them itself could not be seen.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

pytest.importorskip("mo_gymnasium")

EXPECTED = {
    "mo-lunar-lander-v3": ["landed", "shaping", "main_fuel", "side_fuel"],
    "mo-lunar-lander-continuous-v3": ["landed", "shaping", "main_fuel", "side_fuel"],
    "mo-mountaincar-v0": ["time_penalty", "reverse_penalty", "forward_penalty"],
    "mo-mountaincar-3d-v0": ["time_penalty", "move_penalty", "speed"],
    "mo-mountaincar-timespeed-v0": ["time_penalty", "speed"],
}


def _python(code: str) -> str:
    result = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, timeout=120
    )
    assert result.returncode == 0, result.stderr
    return result.stdout


def test_make_env_takes_mo_gymnasium_ids_and_names_their_objectives():
    code = f"""
import json, sys
import gymnasium as gym
from morl.envs.adapters import make_env

assert "mo_gymnasium" not in sys.modules and "mo-lunar-lander-v3" not in gym.registry
facts = {{}}
for env_id in {list(EXPECTED)!r}:
    env = make_env(env_id)
    env.reset(seed=0)
    _, reward, *_ = env.step(env.action_space.sample())
    facts[env_id] = {{
        "objectives": list(env.objectives),
        "reward_dim": env.reward_dim,
        "reward_shape": list(reward.shape),
    }}
print(json.dumps(facts))
"""
    facts = json.loads(_python(code).splitlines()[-1])
    for env_id, names in EXPECTED.items():
        assert facts[env_id]["objectives"] == names, env_id
        assert facts[env_id]["reward_dim"] == len(names)
        assert facts[env_id]["reward_shape"] == [len(names)]


def test_unknown_id_is_still_a_clear_error():
    code = """
from morl.envs.adapters import make_env
try:
    make_env("mo-lunar-landr-v3")
except ValueError as error:
    print(error)
"""
    message = _python(code)
    assert "cannot make environment 'mo-lunar-landr-v3'" in message
    assert "Did you mean: `mo-lunar-lander`" in message  # MO-Gymnasium registered first


def test_env_ids_lists_mo_gymnasium_ids():
    code = """
from morl.envs.adapters import env_ids
ids = env_ids()
print("mo-lunar-lander-v3" in ids, "mo-mountaincar-v0" in ids, "morl/MOLunarLander-v0" in ids)
"""
    assert _python(code).split() == ["True", "True", "True"]


def test_morl_train_takes_an_mo_gymnasium_id(tmp_path: Path):
    out = tmp_path / "run"
    result = subprocess.run(
        [
            str(Path(sys.executable).with_name("morl")),
            "train",
            "--env",
            "mo-lunar-lander-v3",
            "--steps",
            "200",
            "--eval-every",
            "0",
            "--eval-episodes",
            "1",
            "--out",
            str(out),
            "--no-progress",
        ],
        capture_output=True,
        text=True,
        timeout=300,
        env={**os.environ, "OMP_NUM_THREADS": "1"},
    )
    assert result.returncode == 0, result.stderr
    assert "landed" in result.stdout and "main_fuel" in result.stdout
    assert (out / "final_evaluation.json").exists()
