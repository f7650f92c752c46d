"""Limits: no study file or flag hangs, exhausts memory or reaches a traceback.

Each input that once hung or ended in a MemoryError runs in a subprocess with a timeout, so
that a regression fails here instead of stalling the suite; each must end at once with exit
status 2, a one-line message that names the limit and how to raise it, and nothing written.
"""

from __future__ import annotations

import os
import subprocess
import sys
import time
from pathlib import Path

import pytest

from morl import limits
from morl.agents.dqn.prioritized import PrioritizedReplayBuffer
from morl.agents.replay import ReplayBuffer, transition_bytes
from morl.cli import main
from morl.study.errors import StudyValidationError
from morl.study.validate import load_study_text

HEAD = """\
name: limited
output: {output}
envs: [{{id: morl/MOLunarLander-v0}}]
agents: [{{preset: dqn}}]
"""
TAIL = """\
steps: 2000
evaluation: {every: 1000, episodes: 2}
pareto: {objectives: [landing, leg_first], reference: [-200, -2]}
"""
GYMNASIUM = "scalarizers: [{name: gymnasium}]\n"
RAISE = "raise it with morl study --max-runs N or MORL_MAX_RUNS=N"


def _study_text(tmp_path: Path, middle: str) -> str:
    return HEAD.format(output=tmp_path / "results") + middle + TAIL


def _sweep(tmp_path: Path, sweep: str, seeds: str = "[0]") -> str:
    return _study_text(
        tmp_path, f"scalarizers: [{{name: linear, sweep: {sweep}}}]\nseeds: {seeds}\n"
    )


def _run(args: list[str], tmp_path: Path, timeout: float = 60) -> subprocess.CompletedProcess:
    """``morl ARGS`` in a fresh interpreter: a hang or a crash fails the test, not the suite."""
    env = {key: value for key, value in os.environ.items() if not key.startswith("MORL_MAX_")}
    return subprocess.run(
        [sys.executable, "-m", "morl.cli", *args],
        capture_output=True,
        text=True,
        timeout=timeout,
        cwd=tmp_path,
        env={**env, "OMP_NUM_THREADS": "1"},
    )


def _refused_study(tmp_path: Path, text: str, *flags: str, timeout: float = 30) -> str:
    """The one issue line `morl study --dry-run` prints for ``text``; checks exit 2, no output
    folder, and that it took well under ``timeout`` seconds."""
    study = tmp_path / "study.yaml"
    study.write_text(text)
    done = _run(["study", str(study), "--dry-run", *flags], tmp_path, timeout)
    assert done.returncode == 2, done.stderr[-2000:]
    assert "Traceback" not in done.stderr
    assert not (tmp_path / "results").exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["study.yaml"]
    head, *issues = done.stderr.strip().splitlines()
    assert head == f"{study}: 1 error in the study file"
    assert len(issues) == 1
    return issues[0].replace(str(study), "study.yaml")


BOMB = "".join(
    f"  {name}: &{name} [{', '.join(['*' + previous] * 9)}]\n"
    for previous, name in zip("abcdefgh", "bcdefghi", strict=True)
)


def test_yaml_bomb_is_refused_at_once(tmp_path):
    # Nine copies of nine copies ... nine levels deep: 387,420,489 seeds once expanded.
    text = _study_text(
        tmp_path,
        GYMNASIUM + "anchors:\n  a: &a [0, 0, 0, 0, 0, 0, 0, 0, 0]\n" + BOMB + "seeds: *i\n",
    )
    start = time.perf_counter()
    line = _refused_study(tmp_path, text)
    assert time.perf_counter() - start < 30
    assert line.startswith("study.yaml:13: this list holds ")
    assert line.endswith(
        "YAML values once its aliases are expanded, above the limit of 1,000,000 values per "
        f"study file (100 for each of the 10,000 runs per study allowed; {RAISE})"
    )


def test_merge_key_bomb_is_refused(tmp_path):
    lines = ["anchors:", "  a: &a {x: 1, y: 2}"]
    for previous, name in zip("abcdefgh", "bcdefghi", strict=True):
        lines.append(f"  {name}: &{name} {{<<: [{', '.join(['*' + previous] * 9)}]}}")
    text = _study_text(tmp_path, GYMNASIUM + "\n".join(lines) + "\nseeds: [0]\n")
    assert "once its aliases are expanded" in _refused_study(tmp_path, text)


def test_an_alias_inside_its_own_anchor_is_refused(tmp_path):
    text = _study_text(tmp_path, GYMNASIUM + "seeds: &s [0, *s]\n")
    with pytest.raises(StudyValidationError) as caught:
        load_study_text(text, source="study.yaml")
    assert caught.value.report().splitlines()[1] == (
        "study.yaml:6: an alias here refers to the list that contains it (line 6), which would "
        "repeat without end; allowed: an alias of a value whose anchor closes before the alias"
    )


@pytest.mark.parametrize("depth", [100, 3000])
def test_deep_nesting_is_refused(tmp_path, depth):
    text = _study_text(tmp_path, GYMNASIUM + "seeds: " + "[" * depth + "0" + "]" * depth + "\n")
    with pytest.raises(StudyValidationError, match="at most 64 levels of lists and mappings"):
        load_study_text(text)


def test_simplex_sweep_is_counted_before_it_is_made(tmp_path):
    line = _refused_study(tmp_path, _sweep(tmp_path, "{simplex: {partitions: 1000}}"))
    assert line == (
        "study.yaml:5: scalarizers[0].sweep.simplex.partitions: 1,000 partitions of 4 "
        "objectives make 167,668,501 weight vectors, above the limit of 10,000 runs per study "
        f"(each vector is at least one run; {RAISE})"
    )


def test_dirichlet_sweep_is_counted_before_it_is_made(tmp_path):
    line = _refused_study(tmp_path, _sweep(tmp_path, "{dirichlet: {n: 5000000}}"))
    assert line == (
        "study.yaml:5: scalarizers[0].sweep.dirichlet.n: n asks for 5,000,000 weight vectors, "
        f"above the limit of 10,000 runs per study (each vector is at least one run; {RAISE})"
    )


def test_two_million_seeds_are_refused_by_the_file_size(tmp_path):
    seeds = "seeds: [" + ",".join(map(str, range(2_000_000))) + "]\n"
    line = _refused_study(tmp_path, _study_text(tmp_path, GYMNASIUM + seeds))
    assert line.startswith("study.yaml: the file has 14,")
    assert line.endswith(
        f"bytes, above the limit of 1,000,000 bytes per study file (100 for each of the 10,000 "
        f"runs per study allowed; {RAISE})"
    )


def test_seed_uniqueness_is_checked_in_linear_time(tmp_path):
    def seconds(count: int) -> float:
        seeds = "seeds: [" + ", ".join(map(str, range(count))) + "]\n"
        text = _study_text(tmp_path, GYMNASIUM + seeds)
        best = float("inf")
        for _ in range(3):
            start = time.perf_counter()
            load_study_text(text, max_runs=100_000)
            best = min(best, time.perf_counter() - start)
        return best

    seconds(10)  # the env's first construction, imports
    small, large = seconds(3_000), seconds(30_000)
    # Ten times the seeds: linear takes at most ten times as long, quadratic about a hundred.
    assert large < 20 * small + 0.5, (small, large)
    assert large < 10


def test_too_many_seeds_name_the_limit(tmp_path):
    seeds = "seeds: [" + ", ".join(map(str, range(30))) + "]\n"
    with pytest.raises(StudyValidationError) as caught:
        load_study_text(_study_text(tmp_path, GYMNASIUM + seeds), source="s.yaml", max_runs=20)
    assert caught.value.report().splitlines()[1] == (
        "s.yaml:6: seeds: 30 seeds (each one run or more) is above the limit of 20 runs per "
        f"study ({RAISE})"
    )


def test_a_hundred_partitions_need_a_larger_max_runs(tmp_path, capsys):
    study = tmp_path / "study.yaml"
    study.write_text(_sweep(tmp_path, "{simplex: {partitions: 100}}"))
    assert main(["study", str(study), "--dry-run"]) == 2
    assert "make 176,851 weight vectors, above the limit of 10,000 runs" in capsys.readouterr().err
    # The flag raises the limit (a smaller grid, so that its dry run stays quick).
    study.write_text(_sweep(tmp_path, "{simplex: {partitions: 20}}"))
    assert main(["study", str(study), "--dry-run", "--max-runs", "1000"]) == 2
    assert "make 1,771 weight vectors, above the limit of 1,000 runs" in capsys.readouterr().err
    assert main(["study", str(study), "--dry-run", "--max-runs", "2000"]) == 0
    assert capsys.readouterr().out.endswith("1771 runs; nothing was run (--dry-run)\n")
    assert not (tmp_path / "results").exists()


def test_runs_are_counted_over_the_whole_grid(tmp_path):
    values = ", ".join(str(v) for v in range(40))
    text = _sweep(
        tmp_path, f"{{axis: {{base: [1, 0, 1, 1], axis: 1, values: [{values}]}}}}", "[0, 1, 2]"
    )
    with pytest.raises(StudyValidationError) as caught:
        load_study_text(text, source="s.yaml", max_runs=100)
    assert caught.value.report().splitlines()[1] == (
        "s.yaml:1: the study makes 120 runs (1 env x 40 agent-scalarizer pairs x 3 seeds), "
        f"above the limit of 100 runs per study ({RAISE})"
    )
    assert len(load_study_text(text, max_runs=120).weights[0]) == 40


@pytest.mark.parametrize(
    ("change", "expected"),
    [
        (
            ("steps: 2000", "steps: 100000000000"),
            "steps: 100,000,000,000 steps is above the limit of 10,000,000,000 steps per run "
            "(set MORL_MAX_STEPS=N to raise it)",
        ),
        (
            ("episodes: 2", "episodes: 1000000"),
            "evaluation.episodes: 1,000,000 episodes is above the limit of 10,000 episodes per "
            "evaluation (set MORL_MAX_EVAL_EPISODES=N to raise it)",
        ),
        (
            ("steps: 2000", "steps: 2000\nnum_envs: 100000"),
            "num_envs: 100,000 envs is above the limit of 1,024 environments per run (set "
            "MORL_MAX_NUM_ENVS=N to raise it)",
        ),
        (
            ("reference: [-200, -2]", "reference: [-200, -2], utility_partitions: 100000"),
            "pareto.utility_partitions: 100,000 partitions of 2 objectives (100,001 weight "
            "vectors) is above the limit of 100,000 weight vectors in the expected-utility "
            "grid (set MORL_MAX_UTILITY_WEIGHTS=N to raise it)",
        ),
        (
            ("seeds: [0]", "seeds: [0, 4294967296]"),
            "seeds[1]: must be at most 4294967295, got 4294967296 (an integer)",
        ),
    ],
)
def test_run_sizes_in_a_study_file(tmp_path, change, expected):
    text = _study_text(tmp_path, GYMNASIUM + "seeds: [0]\n").replace(*change)
    with pytest.raises(StudyValidationError) as caught:
        load_study_text(text, source="s.yaml")
    _, line = caught.value.report().splitlines()
    assert line.split(": ", 1)[1] == expected


def test_limits_are_raised_by_their_variables(tmp_path, monkeypatch):
    text = _study_text(tmp_path, GYMNASIUM + "seeds: [0]\n").replace("episodes: 2", "episodes: 20")
    monkeypatch.setenv("MORL_MAX_EVAL_EPISODES", "10")
    with pytest.raises(StudyValidationError, match="above the limit of 10 episodes"):
        load_study_text(text)
    monkeypatch.setenv("MORL_MAX_EVAL_EPISODES", "20")
    assert load_study_text(text).study.evaluation.episodes == 20
    monkeypatch.setenv("MORL_MAX_EVAL_EPISODES", "lots")
    with pytest.raises(limits.LimitError, match="MORL_MAX_EVAL_EPISODES='lots' is not allowed"):
        limits.EVAL_EPISODES.value()


def test_train_refuses_a_replay_sized_to_a_huge_run_before_allocating(tmp_path):
    done = _run(
        ["train", "--env", "morl/MOLunarLander-v0", "--steps", "10000000000", "--out", "run"],
        tmp_path,
    )
    assert done.returncode == 2, done.stderr[-2000:]
    assert done.stderr.splitlines()[-1] == (
        "morl train: the replay buffer would hold 10,000,000,000 transitions of 92 bytes, "
        "856.8 GiB, above the limit of 8 GiB of replay memory per run; set the agent's "
        "buffer_size to at most 93,000,000 (e.g. morl train --set buffer_size=N, or a study "
        "agent's overrides; without it the replay keeps the whole run) or set "
        "MORL_MAX_REPLAY_GIB=N to raise the limit"
    )
    assert not (tmp_path / "run").exists()


def test_train_refuses_too_many_envs_before_making_them(tmp_path):
    done = _run(["train", "--env", "CartPole-v1", "--num-envs", "100000"], tmp_path, timeout=30)
    assert done.returncode == 2
    assert done.stderr.strip() == (
        "morl train: error: argument --num-envs: 100000 is above the limit of 1,024 "
        "environments per run (set MORL_MAX_NUM_ENVS=N to raise it) (see morl train --help)"
    )
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize(
    ("flags", "expected"),
    [
        (
            ["--steps", "1e20"],
            "argument --steps: 1e20 is above the limit of 10,000,000,000 steps per run (set "
            "MORL_MAX_STEPS=N to raise it)",
        ),
        (
            ["--steps", "100000000000000000000"],
            "argument --steps: 100000000000000000000 is above the limit of 10,000,000,000 steps "
            "per run (set MORL_MAX_STEPS=N to raise it)",
        ),
        (
            ["--seed", str(2**70)],
            f"argument --seed: {2**70} is not allowed (allowed: an integer >= 0, at most "
            "4,294,967,295)",
        ),
        (
            ["--eval-episodes", "1e9"],
            "argument --eval-episodes: 1e9 is above the limit of 10,000 episodes per evaluation "
            "(set MORL_MAX_EVAL_EPISODES=N to raise it)",
        ),
        (
            ["--steps", "1.5"],
            "argument --steps: '1.5' is not an integer (allowed: an integer >= 1, at most "
            "10,000,000,000)",
        ),
    ],
)
def test_train_flags_name_their_limits(tmp_path, capsys, flags, expected):
    with pytest.raises(SystemExit) as stopped:
        main(["train", "--env", "CartPole-v1", "--out", str(tmp_path / "run"), *flags])
    assert stopped.value.code == 2
    assert capsys.readouterr().err == f"morl train: error: {expected} (see morl train --help)\n"
    assert not (tmp_path / "run").exists()


def test_scientific_notation_reads_as_a_whole_number():
    assert limits.parse_count("1e6") == 1_000_000
    assert limits.parse_count("2.5e3") == 2_500
    assert limits.parse_count("1_000") == 1_000
    assert limits.parse_count("9" * 5000) == 10**30  # above every limit, read at once
    for text in ("1.5", "1e-3", "2.55e1", "-1", "ten"):
        with pytest.raises(ValueError):
            limits.parse_count(text)


def test_replay_memory_is_checked_before_the_arrays_exist():
    assert transition_bytes((8,), 4) == 92  # the lander: 2 x 8 float32, int64, 4 + 1 float32
    with pytest.raises(limits.LimitError, match=r"10,000,000,000 transitions of 92 bytes, 856.8"):
        ReplayBuffer(10**10, (8,), 4, 64)
    with pytest.raises(limits.LimitError, match="transitions of 132 bytes"):
        PrioritizedReplayBuffer(10**9, (8,), 4, 64)
    assert ReplayBuffer(1000, (8,), 4, 64).capacity == 1000


def test_a_study_refuses_a_replay_sized_to_a_long_run_before_it_starts(tmp_path):
    text = _study_text(tmp_path, GYMNASIUM + "seeds: [0]\n").replace(
        "steps: 2000", "steps: 2000000000"
    )
    with pytest.raises(StudyValidationError) as caught:
        load_study_text(text, source="s.yaml")
    assert caught.value.report().splitlines()[1] == (
        "s.yaml:7: steps: agent 'dqn' on morl/MOLunarLander-v0: the replay buffer would hold "
        "2,000,000,000 transitions of 92 bytes, 171.4 GiB, above the limit of 8 GiB of replay "
        "memory per run; set the agent's buffer_size to at most 93,000,000 (e.g. morl train "
        "--set buffer_size=N, or a study agent's overrides; without it the replay keeps the "
        "whole run) or set MORL_MAX_REPLAY_GIB=N to raise the limit"
    )
    bounded = text.replace("{preset: dqn}", "{preset: dqn, overrides: {buffer_size: 100000}}")
    assert load_study_text(bounded).study.steps == 2_000_000_000
