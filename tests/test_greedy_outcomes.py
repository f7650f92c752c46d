"""The greedy-outcomes benchmark script: counts that add up, values read where it says."""

import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))

from greedy_outcomes import main, play  # noqa: E402

from morl.agents.checkpoint import load_agent  # noqa: E402
from morl.cli import main as morl_main  # noqa: E402
from morl.envs.adapters import make_env  # noqa: E402


@pytest.fixture(scope="module")
def lexicographic_run(tmp_path_factory) -> Path:
    """A short vector-mode lander run (untrained enough to crash or drift)."""
    out = tmp_path_factory.mktemp("greedy") / "run"
    status = morl_main(
        [
            "train",
            "--env",
            "morl/MOLunarLander-v0",
            "--agent",
            "dqn",
            "--set",
            "vector_mode=true",
            "--scalarizer",
            'lexicographic:order=[0,2,3,1];thresholds={"0":50};slack={"0":10,"2":1}',
            "--steps",
            "400",
            "--eval-every",
            "0",
            "--eval-episodes",
            "1",
            "--out",
            str(out),
            "--no-progress",
        ]
    )
    assert status == 0
    return out


def test_outcomes_add_up_and_match_a_replay_of_the_same_episodes(lexicographic_run):
    config, out = play(lexicographic_run, episodes=3, first_seed=70, before=4)
    assert out.landed + out.crashed + out.time_limit == 3
    assert 0 <= out.time_limit_on_legs <= out.time_limit
    assert 0 <= out.firing_on_legs <= out.steps_on_legs
    assert len(out.landing_values_on_legs) == out.steps_on_legs  # vector mode: one per step
    # The untrained lander crashes, each episode long after its first 4 steps: `before` values
    # per crash, and a spread is never negative.
    assert out.crashed >= 1
    assert len(out.landing_value_before_crash) == 4 * out.crashed
    assert len(out.landing_spread_before_crash) == len(out.landing_value_before_crash)
    assert all(spread >= 0 for spread in out.landing_spread_before_crash)
    assert len(out.landing_value_before_landing) <= 4 * out.landed

    # The same episodes replayed here end the same way.
    learner, _ = load_agent(lexicographic_run / "checkpoint.pt")
    env = make_env(config.env_id)
    ends = []
    for k in range(3):
        obs, _ = env.reset(seed=70 + k)
        done, landing = False, 0.0
        while not done:
            action = int(learner.greedy_choice(learner.q_values(obs[None].astype(np.float32)))[0])
            obs, reward, terminated, truncated, _ = env.step(action)
            landing += float(reward[0])
            done = terminated or truncated
        ends.append(landing)
    env.close()
    assert out.landed == sum(e > 0 for e in ends) and out.crashed == sum(e < 0 for e in ends)


def test_the_table_has_a_row_per_run_and_refuses_a_folder_without_a_checkpoint(
    lexicographic_run, tmp_path, capsys
):
    assert main([str(lexicographic_run), "--episodes", "1"]) == 0
    lines = capsys.readouterr().out.strip().splitlines()
    assert len(lines) == 3 and "| lexicographic | 0 |" in lines[2]
    with pytest.raises(SystemExit):
        main([str(tmp_path), "--episodes", "1"])
    assert "no checkpoint.pt" in capsys.readouterr().err
