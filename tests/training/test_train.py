import dataclasses
import json
from pathlib import Path

import mo_gymnasium  # noqa: F401  (registers the mo-* environments)
import numpy as np
import pytest

from morl.agents import NonFiniteLossError
from morl.agents.protocol import RunSettings, VectorStep
from morl.cli import main
from morl.evaluate import evaluate_policy
from morl.train import RunResult, TrainConfig, train

SHORT = {"learning_starts": 64, "epsilon_decay_steps": 500}


def short_run(**kwargs):
    defaults = dict(
        env_id="CartPole-v1", steps=1500, seed=7, overrides=SHORT, eval_every=0, eval_episodes=2
    )
    defaults.update(kwargs)
    return train(TrainConfig(**defaults), progress=False)


@pytest.mark.parametrize("num_envs", [1, 3])
def test_same_seed_gives_identical_logs(num_envs):
    first = short_run(num_envs=num_envs, agent="pdqn")
    second = short_run(num_envs=num_envs, agent="pdqn")
    assert len(first.episodes) > 10
    assert first.episodes == second.episodes
    assert first.final_evaluation == second.final_evaluation
    other = short_run(num_envs=num_envs, agent="pdqn", seed=8)
    assert other.episodes != first.episodes


def test_episode_log_matches_the_steps():
    result = short_run(steps=1200)
    steps = [e["step"] for e in result.episodes]
    assert steps == sorted(steps) and steps[-1] <= 1200
    assert sum(e["length"] for e in result.episodes) == steps[-1]
    # CartPole pays 1 per step: the return equals the length, and the utility the return.
    assert all(e["return_reward"] == e["length"] == e["utility"] for e in result.episodes)


@pytest.mark.parametrize("num_envs", [1, 4])
def test_collection_stores_true_final_states_and_bootstraps_truncation(num_envs):
    from morl.agents import DQNLearner, make_config
    from morl.env_batch import EnvBatch
    from morl.runs import resolve_scalarizer

    # A 12-step time limit makes truncations common beside CartPole's terminations.
    envs = EnvBatch("CartPole-v1", {"max_episode_steps": 12}, num_envs, list(range(num_envs)))
    scalarizer = resolve_scalarizer(None, 1, ("reward",))
    # bootstrap_truncated: gymnasium's meaning (the thesis presets learn a time limit as terminal).
    config = make_config("dqn", {"learning_starts": 10**9, "bootstrap_truncated": True})
    agent = DQNLearner(
        config, 2, RunSettings((4,), 1, scalarizer, total_steps=2000, num_envs=num_envs)
    )
    truncations = 0
    episode_ends: list[bool] = []
    for _ in range(1600 // num_envs):
        actions = agent.act(envs.obs)
        envs.step(actions)
        agent.observe(
            VectorStep(
                envs.obs, actions, envs.rewards, envs.next_obs, envs.terminated, envs.truncated
            )
        )
        truncations += int((envs.truncated & ~envs.terminated).sum())
        episode_ends.append(bool(envs.terminated[0] or envs.truncated[0]))
        envs.advance()
    replay = agent.replay
    n = len(replay)
    assert n == 1600
    terminal = replay.discounts[:n] == 0
    assert terminal.sum() > 20 and truncations > 20
    x, theta = replay.next_obs[:n, 0], replay.next_obs[:n, 2]
    failed = (np.abs(x) > 2.4) | (np.abs(theta) > 12 * 2 * np.pi / 360)
    # A terminated transition ends in a failed state (never the next episode's reset state),
    # and no other transition does: truncated ones keep their bootstrap discount.
    np.testing.assert_array_equal(terminal, failed)
    np.testing.assert_allclose(replay.discounts[:n][~terminal], 0.99)
    if num_envs == 1:
        # Consecutive transitions chain (next state == following state) exactly where no
        # episode ended between them.
        chained = np.all(replay.next_obs[: n - 1] == replay.obs[1:n], axis=1)
        ended = np.array(episode_ends[: n - 1])
        np.testing.assert_array_equal(chained, ~ended)
    envs.close()


def test_short_cartpole_run_learns():
    overrides = {
        "target_update_every": 1000,
        "learning_starts": 1000,
        "epsilon_decay_steps": 5000,
        "hidden_sizes": [128, 128],
        "train_every": 2,
    }
    result = train(
        TrainConfig(
            env_id="CartPole-v1",
            steps=20_000,
            seed=1,
            overrides=overrides,
            eval_every=4000,
            eval_episodes=5,
        ),
        progress=False,
    )
    random_returns = evaluate_policy("CartPole-v1", {}, None, 20, seed=0)
    random_mean = random_returns.mean()
    assert 15 < random_mean < 30
    # DQN on CartPole oscillates between evaluations (seeds 0-5 of this setting: best 174-407,
    # last 87-407), so the best evaluation is held to 5x random and the last one to 3x.
    by_step: dict[int, list[float]] = {}
    for row in result.evaluations:
        by_step.setdefault(row["step"], []).append(row["utility"])
    assert sorted(by_step) == [4000, 8000, 12000, 16000, 20000]
    assert max(np.mean(v) for v in by_step.values()) > 5 * random_mean
    assert result.final_evaluation["utility_mean"] > 3 * random_mean


def test_cli_train_eval_and_outputs(tmp_path, capsys):
    out = tmp_path / "run"
    status = main(
        [
            "train",
            "--env",
            "CartPole-v1",
            "--agent",
            "double_dqn",
            "--scalarizer",
            "linear:[1]",
            "--steps",
            "600",
            "--seed",
            "3",
            "--out",
            str(out),
            "--set",
            "learning_starts=50",
            "--set",
            "n_step=3",
            "--eval-every",
            "300",
            "--eval-episodes",
            "2",
            "--no-progress",
        ]
    )
    assert status == 0
    for name in (
        "config.json",
        "episodes.csv",
        "evaluations.csv",
        "final_evaluation.json",
        "checkpoint.pt",
    ):
        assert (out / name).is_file(), name
    config = json.loads((out / "config.json").read_text())
    assert config["overrides"] == {"learning_starts": "50", "n_step": "3"}
    header = (out / "episodes.csv").read_text().splitlines()[0]
    assert header == "step,episode,length,utility,return_reward"
    evaluations = (out / "evaluations.csv").read_text().splitlines()
    assert len(evaluations) == 1 + 2 * 2  # evaluations at 300 and 600, two episodes each
    final = json.loads((out / "final_evaluation.json").read_text())
    assert final["objectives"] == ["reward"] and len(final["returns"]) == 2
    loaded = RunResult.load(out)
    assert loaded.config == TrainConfig.from_dict(config) and loaded.objectives == ("reward",)
    assert loaded.final_evaluation == final and len(loaded.evaluations) == 4
    assert loaded.episodes[-1]["step"] <= 600 and loaded.checkpoint[:2] == b"PK"
    # run.json records every hyperparameter as resolved (preset, defaults and overrides).
    resolved = json.loads((out / "run.json").read_text())["agent_hyperparameters"]
    assert resolved["double_q"] is True and resolved["n_step"] == 3
    assert resolved["learning_starts"] == 50 and resolved["hidden_sizes"] == [64, 64, 32]
    assert loaded.agent_hyperparameters == resolved

    capsys.readouterr()
    assert main(["eval", str(out / "checkpoint.pt")]) == 0  # the run's 2 evaluation episodes
    printed = capsys.readouterr().out
    assert "reward" in printed and "mean" in printed and "std" in printed
    # By default it replays the run's own evaluation episodes, so it prints the final figure.
    assert f"mean {final['mean'][0]:10.3f}" in printed

    gif = tmp_path / "policy.gif"
    assert main(["render", str(out), "--out", str(gif), "--max-steps", "5"]) == 0
    assert gif.read_bytes()[:6] in (b"GIF87a", b"GIF89a")

    assert (
        main(["train", "--env", "CartPole-v1", "--steps", "10", "--set", "lr=1", "--no-progress"])
        == 2
    )
    assert "valid names" in capsys.readouterr().err
    fast = ["--set", "learning_rate=fast", "--no-progress"]
    assert main(["train", "--env", "CartPole-v1", "--steps", "10", *fast]) == 2
    assert "cannot parse learning_rate='fast': expected a number" in capsys.readouterr().err


def test_nan_loss_stops_with_the_step_and_keeps_the_last_checkpoint(tmp_path, capsys):
    with pytest.raises(NonFiniteLossError, match=r"at environment step \d+"):
        short_run(overrides={"learning_rate": 1e25, "learning_starts": 64})
    out = tmp_path / "nan"
    status = main(
        [
            "train",
            "--env",
            "CartPole-v1",
            "--steps",
            "3000",
            "--out",
            str(out),
            "--set",
            "learning_rate=1e25",
            "--set",
            "learning_starts=64",
            "--checkpoint-every",
            "64",
            "--no-progress",
        ]
    )
    assert status == 1
    err = capsys.readouterr().err
    assert "non-finite TD loss" in err and "environment step" in err
    assert (out / "checkpoint.pt").is_file() and "last good checkpoint" in err
    assert main(["eval", str(out), "--episodes", "1"]) == 0


def test_vector_mode_on_a_multi_objective_env():
    cheb = {
        "name": "chebyshev",
        "params": {"weights": [0.5, 0.25, 0.25], "reference": [0.0, 0.0, 0.0]},
    }
    result = short_run(
        env_id="mo-mountaincar-v0",
        scalarizer=cheb,
        steps=800,
        env_kwargs={"max_episode_steps": 200},
    )
    # Three objectives (their names are the adapter's business: MO-Gymnasium's or generic).
    assert len(result.objectives) == 3 and len(set(result.objectives)) == 3
    assert len(result.episodes) == 4
    assert np.isfinite(result.final_evaluation["utility_mean"])


def test_ctrl_c_saves_a_checkpoint_and_the_logs(tmp_path):
    import signal
    import subprocess
    import sys
    import time

    out = tmp_path / "interrupted"
    command = [
        sys.executable,
        "-m",
        "morl.cli",
        "train",
        "--env",
        "CartPole-v1",
        "--steps",
        "100000000",
        "--out",
        str(out),
        "--eval-every",
        "0",
        "--checkpoint-every",
        "500",
        "--no-progress",
    ]
    # A child of a non-interactive shell may inherit an ignored SIGINT; restore the default.
    process = subprocess.Popen(
        command,
        stderr=subprocess.PIPE,
        text=True,
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )
    try:
        deadline = time.monotonic() + 120
        while not (out / "checkpoint.pt").exists():  # training is under way
            assert process.poll() is None and time.monotonic() < deadline
            time.sleep(0.2)
        process.send_signal(signal.SIGINT)
        _, err = process.communicate(timeout=60)
    finally:
        if process.poll() is None:
            process.kill()
    assert process.returncode == 130, err
    assert "interrupted (checkpoint and logs saved in" in err
    # episodes.csv is written only at the end of a run or by the interrupt handler.
    assert (out / "episodes.csv").read_text().startswith("step,episode,length")
    assert main(["eval", str(out), "--episodes", "1"]) == 0


def _cli_train(out, *extra, steps=600, seed=3):
    argv = ["train", "--env", "CartPole-v1", "--steps", str(steps), "--seed", str(seed)]
    argv += ["--set", "learning_starts=64", "--eval-every", "300", "--eval-episodes", "2"]
    return main([*argv, "--out", str(out), "--no-progress", *extra])


def _files(folder):
    return {path.name: path.read_bytes() for path in folder.iterdir() if path.is_file()}


def test_an_earlier_run_is_refused_and_replaced_only_on_request(tmp_path, capsys):
    out = tmp_path / "run"
    (tmp_path / "run").mkdir()
    (out / "notes.txt").write_text("mine")  # not a run's file: the folder is still free
    assert _cli_train(out) == 0
    before = _files(out)
    capsys.readouterr()
    assert _cli_train(out, seed=4) == 2
    err = capsys.readouterr().err
    assert f"--out {out} already holds a run (config.json" in err
    assert "--resume" in err and "--overwrite" in err and len(err.splitlines()) == 1
    assert _files(out) == before  # nothing touched

    assert _cli_train(out, "--overwrite", seed=4, steps=300) == 0
    assert json.loads((out / "config.json").read_text())["seed"] == 4
    assert RunResult.load(out).final_evaluation["step"] == 300
    assert (out / "notes.txt").read_text() == "mine"
    assert main(["train", "--env", "CartPole-v1", "--overwrite"]) == 2
    assert "--overwrite needs --out DIR" in capsys.readouterr().err


def test_resume_continues_to_steps_with_the_logs_appended(tmp_path, capsys):
    import shutil

    from morl.agents.checkpoint import read_checkpoint

    out = tmp_path / "run"
    assert _cli_train(out, "--metrics-every", "40") == 0
    first = RunResult.load(out)
    # The checkpoint keeps the replay, so that the resumed run learns from the same memory.
    replay = read_checkpoint(out / "checkpoint.pt")["agent"]["replay"]
    assert replay is not None and replay["size"] == 600
    twin = tmp_path / "twin"
    shutil.copytree(out, twin)
    capsys.readouterr()
    assert _cli_train(out, "--resume", "--metrics-every", "40", steps=1200) == 0
    assert "resuming at step 600 of 1200" in capsys.readouterr().err
    resumed = RunResult.load(out)

    assert resumed.episodes[: len(first.episodes)] == first.episodes
    assert len(resumed.episodes) > len(first.episodes)
    assert [e["episode"] for e in resumed.episodes] == list(range(len(resumed.episodes)))
    assert sorted({e["step"] for e in resumed.evaluations}) == [300, 600, 900, 1200]
    assert resumed.metrics[: len(first.metrics)] == first.metrics
    updates = [row["update"] for row in resumed.metrics]
    assert updates == sorted(set(updates)) and updates[-1] > first.metrics[-1]["update"]
    assert resumed.final_evaluation["step"] == 1200
    assert resumed.config == dataclasses.replace(first.config, steps=1200)
    assert read_checkpoint(out / "checkpoint.pt")["agent"]["steps"] == 1200
    assert resumed.wall_seconds > first.wall_seconds
    (earlier,) = resumed.records["earlier_sessions"]
    assert earlier["command"] == first.records["command"]
    assert "--resume" in resumed.records["command"] and resumed.records["resumed_at_step"] == 600

    # Resuming is deterministic: the same checkpoint continues the same way.
    assert _cli_train(twin, "--resume", "--metrics-every", "40", steps=1200) == 0
    again = RunResult.load(twin)
    assert again.episodes == resumed.episodes
    assert again.final_evaluation == resumed.final_evaluation


def test_resume_refuses_another_configuration_naming_the_fields(tmp_path, capsys):
    out = tmp_path / "run"
    assert _cli_train(out, steps=300) == 0
    before = _files(out)
    capsys.readouterr()
    assert _cli_train(out, "--resume", "--set", "learning_rate=0.01", seed=5) == 2
    err = capsys.readouterr().err
    assert "seed (saved 3, given 5)" in err and "learning_rate (saved 0.001, given 0.01)" in err
    assert "only the steps may change" in err and len(err.splitlines()) == 1
    # The same setting spelt differently is the same configuration.
    assert _cli_train(out, "--resume", "--set", "learning_starts=6.4e1", steps=300) == 2
    assert "already at step 300" in capsys.readouterr().err
    assert _files(out) == before


def test_train_without_out_writes_a_new_folder_under_runs(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    argv = ["train", "--env", "CartPole-v1", "--steps", "200", "--eval-episodes", "1"]
    assert main([*argv, "--no-progress"]) == 0
    (folder,) = (tmp_path / "runs").iterdir()
    assert folder.name.startswith("CartPole-v1-dqn-seed0-")
    assert f"wrote {Path('runs') / folder.name}" in capsys.readouterr().out
    assert RunResult.load(folder).final_evaluation["step"] == 200
    assert main([*argv, "--no-progress"]) == 0  # a second run gets a folder of its own
    assert len(list((tmp_path / "runs").iterdir())) == 2


def test_run_result_repr_is_a_one_line_summary():
    result = short_run(steps=300)
    text = repr(result)
    assert "\n" not in text and len(text) < 300
    assert text.startswith("RunResult(env_id='CartPole-v1', agent='dqn', seed=7, steps=300")
    assert f"checkpoint=<{len(result.checkpoint)} bytes>" in text


def test_lander_evaluations_report_gymnasium_score(tmp_path, capsys):
    out = tmp_path / "lander"
    argv = ["train", "--env", "morl/MOLunarLander-v0", "--scalarizer", "gymnasium"]
    argv += ["--steps", "200", "--eval-episodes", "2", "--set", "learning_starts=64"]
    assert main([*argv, "--out", str(out), "--no-progress"]) == 0
    assert "Gymnasium score" in capsys.readouterr().out
    final = json.loads((out / "final_evaluation.json").read_text())
    # Weights (1, 0, 1, 1) are Gymnasium's reward: its score is the utility (float32 sums).
    assert final["gymnasium_score_mean"] == pytest.approx(final["utility_mean"], rel=1e-5)
    assert len(final["gymnasium_scores"]) == 2
    rows = RunResult.load(out).evaluations
    assert [r["gymnasium_score"] for r in rows] == pytest.approx(final["gymnasium_scores"])
    assert main(["eval", str(out)]) == 0
    printed = capsys.readouterr().out
    assert f"gymnasium score  mean {final['gymnasium_score_mean']:10.3f}" in printed
    # An env without it (CartPole) has no such column.
    assert "gymnasium_score" not in short_run(steps=200).final_evaluation


def test_evaluations_record_discounted_returns_beside_undiscounted_ones(tmp_path):
    from morl.runs import DISCOUNTED
    from morl.train import TrainConfig, train

    config = TrainConfig(
        env_id="CartPole-v1",
        agent="dqn",
        steps=400,
        eval_every=200,
        eval_episodes=3,
        seed=0,
        overrides={"gamma": 0.9},
    )
    result = train(config, progress=False, out_dir=tmp_path / "run")
    # CartPole pays 1 a step, so an episode of length L is worth (1 - 0.9**L) / (1 - 0.9).
    for row in result.evaluations:
        length = row["return_reward"]
        assert row[f"{DISCOUNTED}reward"] == pytest.approx((1 - 0.9**length) / 0.1, rel=1e-12)
    final = result.final_evaluation
    assert final["discount"] == 0.9
    lengths = np.array(final["returns"])[:, 0]
    assert final["discounted_mean"][0] == pytest.approx(np.mean((1 - 0.9**lengths) / 0.1))
    header = (tmp_path / "run" / "evaluations.csv").read_text().splitlines()[0]
    assert header.endswith("return_reward,discounted_return_reward")
