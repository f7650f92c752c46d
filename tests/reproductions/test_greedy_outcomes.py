"""The greedy-outcomes benchmark script: counts that add up, values read where it says."""

import sys
from pathlib import Path

import numpy as np
import pytest
import torch
from repo_paths import BENCHMARKS

sys.path.insert(0, str(BENCHMARKS))

from greedy_outcomes import KeyReading, main, play, read_keys  # noqa: E402

from morl import scalarizers  # noqa: E402
from morl.agents.checkpoint import load_agent, save_checkpoint  # noqa: E402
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


def own_rule_keys(q: np.ndarray, action: int) -> tuple[int, bool]:
    """The run's own rule (landing clipped at 50 with slack 10, then shaping) read by hand: how
    many actions the landing key keeps, and whether ``action`` is not shaping's best of them."""
    landing = np.minimum(q[:, 0], 50.0)
    kept = landing >= landing.max() - 10.0
    return int(kept.sum()), action != int(np.argmax(np.where(kept, q[:, 2], -np.inf)))


def replay_by_hand(learner, episodes: int, first_seed: int, before: int):
    """Each episode's landing return, and in the last ``before`` steps of the episodes that
    crashed the greedy action's landing values and the own rule's key readings: the script's
    loop, written out here."""
    env = make_env("morl/MOLunarLander-v0")
    ends: list[float] = []
    values_before_crash: list[float] = []
    keys_before_crash: list[tuple[int, bool]] = []
    for k in range(episodes):
        obs, _ = env.reset(seed=first_seed + k)
        done, landing, recent, keys = False, 0.0, [], []
        while not done:
            q = learner.q_values(obs[None].astype(np.float32))
            action = int(learner.greedy_choice(q)[0])
            recent = (recent + [float(q[0, action, 0])])[-before:]
            keys = (keys + [own_rule_keys(q[0], action)])[-before:]
            obs, reward, terminated, truncated, _ = env.step(action)
            landing += float(reward[0])
            done = terminated or truncated
        ends.append(landing)
        values_before_crash += recent if landing < 0 else []
        keys_before_crash += keys if landing < 0 else []
    env.close()
    return ends, values_before_crash, keys_before_crash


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
    assert config.env_id == "morl/MOLunarLander-v0"
    learner, _ = load_agent(lexicographic_run / "checkpoint.pt")
    ends, _, keys_before_crash = replay_by_hand(learner, episodes=3, first_seed=70, before=4)
    assert out.landed == sum(e > 0 for e in ends) and out.crashed == sum(e < 0 for e in ends)
    # The key readings before each crash: the landing key's survivors and shaping's overrides.
    assert out.first_key_kept_before_crash == [kept for kept, _ in keys_before_crash]
    assert out.overridden_before_crash == [overridden for _, overridden in keys_before_crash]
    assert len(out.given_up_before_crash) == sum(out.overridden_before_crash)
    assert all(given_up >= 0 for given_up in out.given_up_before_crash)
    assert len(out.overridden_before_landing) <= 4 * out.landed


def test_a_key_reading_names_the_first_keys_survivors_and_the_override():
    rule = scalarizers.parse(OWN_RULE)  # landing (threshold 50, slack 10), shaping (slack 1), ...
    # Columns: landing, leg_first, shaping, fuel. Landing keeps 0, 2 and 3 (within 10 of 5);
    # action 1 has the best shaping but is out.
    q = np.array([[0.0, 0, 1.0, -3], [-20.0, 0, 9.0, -1], [5.0, 0, 0.5, -1], [3.0, 0, 0.8, -2]])
    assert read_keys(rule, q, action=2) == KeyReading(3, True, 0.5)
    assert read_keys(rule, q, action=0) == KeyReading(3, False, 0.0)
    assert rule.best(q) == 2  # fuel, within shaping's slack of 1, took action 2 over action 0


def test_the_table_has_a_row_per_run_and_refuses_a_folder_without_a_checkpoint(
    lexicographic_run, tmp_path, capsys
):
    assert main([str(lexicographic_run), "--episodes", "1"]) == 0
    lines = capsys.readouterr().out.strip().splitlines()
    assert len(lines) == 3 and "| lexicographic | 0 |" in lines[2]
    with pytest.raises(SystemExit):
        main([str(tmp_path), "--episodes", "1"])
    assert "no checkpoint.pt" in capsys.readouterr().err


OWN_RULE = 'lexicographic:order=[0,2,3,1];thresholds={"0":50};slack={"0":10,"2":1}'
FUEL_FIRST = "lexicographic:order=[3,2,0,1]"


def test_a_rule_given_replaces_the_runs_own_when_the_episodes_are_replayed(lexicographic_run):
    _, own = play(lexicographic_run, episodes=2, first_seed=70, before=4)
    _, same = play(lexicographic_run, episodes=2, first_seed=70, before=4, scalarizer=OWN_RULE)
    assert same == own  # the run's own rule, given as a spec, changes nothing

    _, other = play(lexicographic_run, episodes=2, first_seed=70, before=4, scalarizer=FUEL_FIRST)
    assert other != own  # here the other rule acts otherwise

    # Replayed here under the other rule: the same ends and the same landing values per step.
    learner, _ = load_agent(lexicographic_run / "checkpoint.pt")
    learner.scalarizer = scalarizers.parse(FUEL_FIRST)
    ends, values_before_crash, _ = replay_by_hand(learner, episodes=2, first_seed=70, before=4)
    assert (other.landed, other.crashed) == (sum(e > 0 for e in ends), sum(e < 0 for e in ends))
    assert other.landing_value_before_crash == pytest.approx(values_before_crash)


def test_a_vector_rule_that_is_not_lexicographic_reads_landing_values_but_no_keys(
    lexicographic_run, tmp_path
):
    # The run's network with noop's fuel value raised far above the others': under a fuel-only
    # linear rule the lander never fires. Falling from env seeds 2 to 4, it sits on both legs
    # for one step before the crash.
    learner, metadata = load_agent(lexicographic_run / "checkpoint.pt")
    with torch.no_grad():
        learner.online.head.bias.view(4, 4)[0, 3] += 1000.0
    falling = tmp_path / "falling"
    save_checkpoint(falling / "checkpoint.pt", learner, metadata)
    _, out = play(falling, episodes=3, first_seed=2, before=4, scalarizer="linear:[0,0,0,1]")
    assert out.firing_on_legs == 0 and out.steps_on_legs == 3 and out.crashed == 3
    assert len(out.landing_values_on_legs) == out.steps_on_legs
    assert len(out.landing_value_before_crash) == 4 * out.crashed
    assert out.first_key_kept_before_crash == out.overridden_before_crash == []


def test_a_rule_is_refused_for_scalar_q_and_a_bad_spec_is_named(lexicographic_run, tmp_path):
    scalar_run = tmp_path / "scalar"
    arguments = ["train", "--env", "morl/MOLunarLander-v0", "--agent", "dqn", "--steps", "200"]
    arguments += ["--eval-every", "0", "--eval-episodes", "1", "--out", str(scalar_run)]
    assert morl_main([*arguments, "--no-progress"]) == 0
    with pytest.raises(SystemExit, match="learned scalar Q"):
        main([str(scalar_run), "--episodes", "1", "--scalarizer", FUEL_FIRST])
    with pytest.raises(SystemExit, match="--scalarizer 'nonesuch'"):
        main([str(lexicographic_run), "--episodes", "1", "--scalarizer", "nonesuch"])
