"""Making and stepping the lander prints nothing: no passive-checker warnings, no pygame."""

from __future__ import annotations

import os
import re
import subprocess
import sys

from repo_paths import README


def _readme_python_example() -> str:
    text = README.read_text(encoding="utf-8")
    match = re.search(r"In Python:\s*```python\n(.*?)```", text, re.DOTALL)
    assert match, "README.md has no ```python block after 'In Python:'"
    return match.group(1)


def _run_quietly(code: str) -> subprocess.CompletedProcess:
    # An invalid XDG_RUNTIME_DIR makes SDL complain if anything starts pygame's display.
    env = {**os.environ, "XDG_RUNTIME_DIR": "/nonexistent-runtime-dir", "PYTHONWARNINGS": "default"}
    env.pop("PYGAME_HIDE_SUPPORT_PROMPT", None)
    return subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=120
    )


def test_readme_python_example_prints_nothing():
    result = _run_quietly(_readme_python_example())
    assert result.returncode == 0, result.stderr
    assert result.stdout == ""
    assert result.stderr == ""


def test_episodes_and_rgb_frames_import_no_pygame_and_print_nothing():
    code = """
import sys
import gymnasium as gym
import morl.envs

for env_id in (morl.envs.DISCRETE_ID, morl.envs.CONTINUOUS_ID):
    env = gym.make(env_id, render_mode="rgb_array")
    env.reset(seed=0)
    for _ in range(300):
        _, _, terminated, truncated, _ = env.step(env.action_space.sample())
        if terminated or truncated:
            env.reset()
    env.render()
    env.close()
vector = gym.make_vec(morl.envs.DISCRETE_ID, num_envs=2)
vector.reset(seed=0)
vector.step(vector.action_space.sample())
assert "pygame" not in sys.modules, "pygame was imported without human rendering"
"""
    result = _run_quietly(code)
    assert result.returncode == 0, result.stderr
    assert (result.stdout, result.stderr) == ("", "")
