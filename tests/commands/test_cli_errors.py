"""Every command on bad input: a non-zero exit and one line that says what is wrong, where and
what is allowed; no traceback, and no file left behind.

The cases run the real command line (``morl.cli.main``) in one child interpreter, each in a
folder of its own: a child per case would spend ten times as long importing torch and
gymnasium again. The child catches nothing but ``SystemExit``; anything else is printed as the
traceback that a user would see.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import pytest
from cli_harness import run_in_one_child

TINY_STUDY = """\
name: tiny
envs:
  - id: morl/MOLunarLander-v0
agents:
  - preset: dqn
scalarizers:
  - name: gymnasium
seeds: [0]
steps: 100
evaluation:
  every: 0
  episodes: 1
pareto:
  objectives: [landing, leg_first]
  reference: [-150, -1.5]
"""


@dataclass(frozen=True)
class Case:
    name: str
    argv: list[str]
    says: list[str]  # fragments of the message: what, where, what is allowed
    files: dict[str, bytes] = field(default_factory=dict)  # the folder's contents beforehand


CORRUPT = bytes(range(256)) * 2  # not a zip, not a pickle: any byte soup

CASES = [
    Case(
        "train: env keyword typo",
        ["train", "--env", "morl/MOLunarLander-v0", "--env-set", "gravty=-5", "--steps", "10"],
        ["--env-set gravty=-5", "morl/MOLunarLander-v0", "did you mean 'gravity'", "allowed:"],
    ),
    Case(
        "train: zero steps",
        ["train", "--env", "CartPole-v1", "--steps", "0"],
        ["argument --steps", "0 is not allowed", "integer >= 1"],
    ),
    Case(
        "train: unknown preset",
        ["train", "--env", "CartPole-v1", "--agent", "dqm", "--steps", "10"],
        ["'dqm'", "available:", "pdqn"],
    ),
    Case(
        "train: ppo with a lexicographic scalarizer",
        [
            "train",
            "--env",
            "morl/MOLunarLander-v0",
            "--agent",
            "ppo",
            "--steps",
            "10",
            "--scalarizer",
            "lexicographic:order=[0,2,3,1]",
        ],
        ["'lexicographic' is not linear", "need a linear scalarizer", "DQN-family preset"],
    ),
    Case(
        "train: a dqn preset on a Box action space",
        ["train", "--env", "morl/MOLunarLanderContinuous-v0", "--agent", "dqn", "--steps", "10"],
        ["agent 'dqn'", "needs a Discrete action space", "Box(", "presets that can: a2c"],
    ),
    Case(
        "train: a td3 preset on a Discrete action space",
        ["train", "--env", "morl/MOLunarLander-v0", "--agent", "td3", "--steps", "10"],
        [
            "agent 'td3'",
            "needs a Box (1-D) action space",
            "Discrete(4)",
            "presets that can: basic_dqn",
        ],
    ),
    Case(
        "train: ddpg with tau=0",
        ["train", "--env", "Pendulum-v1", "--agent", "ddpg", "--steps", "10", "--set", "tau=0"],
        ["tau=0", "allowed: 0 < tau <= 1"],
    ),
    Case(
        "train: td3 with a negative noise scale",
        [
            "train",
            "--env",
            "Pendulum-v1",
            "--agent",
            "td3",
            "--steps",
            "10",
            "--set",
            "exploration_noise=-0.1",
        ],
        ["exploration_noise=-0.1", "allowed: a finite number >= 0"],
    ),
    Case(
        "train: td3 with a Chebyshev scalarizer",
        [
            "train",
            "--env",
            "morl/MOLunarLanderContinuous-v0",
            "--agent",
            "td3",
            "--steps",
            "10",
            "--scalarizer",
            "chebyshev:weights=[1,1,1,1];reference=[100,1,300,0]",
        ],
        ["'chebyshev' is not linear", "DDPG/TD3 agents need a linear scalarizer"],
    ),
    Case(
        "train: a2c with n_steps=0",
        ["train", "--env", "CartPole-v1", "--agent", "a2c", "--steps", "10", "--set", "n_steps=0"],
        ["n_steps=0", "allowed: >= 1"],
    ),
    Case(
        "train: ppo with a negative clip range",
        [
            "train",
            "--env",
            "CartPole-v1",
            "--agent",
            "ppo",
            "--steps",
            "10",
            "--set",
            "clip_range=-0.2",
        ],
        ["clip_range=-0.2", "allowed: None or > 0"],
    ),
    Case(
        "train: an unknown key in ppo's overrides",
        [
            "train",
            "--env",
            "CartPole-v1",
            "--agent",
            "ppo",
            "--steps",
            "10",
            "--set",
            "epsilon_end=0.1",
        ],
        ["'epsilon_end'", "valid names:", "clip_range"],
    ),
    Case(
        "train: an earlier run in --out",
        ["train", "--env", "CartPole-v1", "--steps", "10", "--out", "run"],
        ["--out run already holds a run", "config.json", "--resume", "--overwrite"],
        {"run/config.json": b"{}", "run/checkpoint.pt": CORRUPT},
    ),
    Case(
        "train: resume without a checkpoint",
        ["train", "--env", "CartPole-v1", "--steps", "10", "--out", "run", "--resume"],
        ["cannot resume run", "no checkpoint.pt", "allowed:"],
        {"run/notes.txt": b"mine"},
    ),
    Case(
        "eval: corrupt checkpoint",
        ["eval", "bad.pt"],
        ["bad.pt", "corrupt"],
        {"bad.pt": CORRUPT},
    ),
    Case(
        "eval: zero episodes",
        ["eval", "bad.pt", "--episodes", "0"],
        ["argument --episodes", "integer >= 1"],
        {"bad.pt": CORRUPT},
    ),
    Case(
        "render: corrupt checkpoint",
        ["render", "bad.pt", "--out", "policy.gif"],
        ["bad.pt", "corrupt"],
        {"bad.pt": CORRUPT},
    ),
    Case(
        "rollout: negative episodes",
        ["rollout", "--episodes", "-1"],
        ["argument --episodes", "-1 is not allowed", "integer >= 1"],
    ),
    Case(
        "study: no workers",
        ["study", "tiny.yaml", "--workers", "0"],
        ["--workers", "at least 1", "got 0"],
        {"tiny.yaml": TINY_STUDY.encode()},
    ),
    Case(
        "pareto: no finished runs",
        ["pareto", "results/tiny"],
        ["results/tiny", "no finished run", "1 not run", "allowed:"],
        {"results/tiny/study.yaml": TINY_STUDY.encode()},
    ),
    Case(
        "plot: not a results folder",
        ["plot", "results/none"],
        ["results/none", "not a study's results folder", "no study.yaml"],
    ),
    Case(
        "list: unknown kind",
        ["list", "algorithms"],
        ["argument kind", "'algorithms'", "agents", "scalarizers", "envs"],
    ),
    Case(
        "train: --out on a path that cannot be made",
        ["train", "--env", "CartPole-v1", "--steps", "10", "--out", "/proc/foo"],
        ["--out /proc/foo", "cannot write in /proc", "allowed: a folder this user can write"],
    ),
    Case(
        "train: --out on a device file",
        ["train", "--env", "CartPole-v1", "--steps", "10", "--out", "/dev/null"],
        ["--out /dev/null", "exists and is not a folder", "allowed:"],
    ),
    Case(
        "train: --out on a regular file",
        ["train", "--env", "CartPole-v1", "--steps", "10", "--out", "notes.txt"],
        ["--out notes.txt", "exists and is not a folder", "allowed:"],
        {"notes.txt": b"mine"},
    ),
    Case(
        "train: a lander keyword that is not a number",
        ["train", "--env", "morl/MOLunarLander-v0", "--steps", "10", "--env-set", "gravity=abc"],
        ["morl/MOLunarLander-v0", "gravity='abc' is not a number", "allowed:", "-12"],
    ),
    Case(
        "train: a window for a training run",
        [
            "train",
            "--env",
            "morl/MOLunarLander-v0",
            "--steps",
            "10",
            "--env-set",
            "render_mode=human",
        ],
        ["--env-set render_mode='human'", "not a training setting", "morl render"],
    ),
    Case(
        "train: an env id that would import a module",
        ["train", "--env", "this:Foo-v0", "--steps", "10"],
        ["'this:Foo-v0'", "names a module to import", "--env-module this"],
    ),
    Case(
        "train: a lexicographic order index beyond its objectives",
        [
            "train",
            "--env",
            "morl/MOLunarLander-v0",
            "--steps",
            "10",
            "--scalarizer",
            "lexicographic:order=[9]",
        ],
        ["order=[9]", "index 9 is out of range", "every objective of the env", "[0, 2, 3, 1]"],
    ),
    Case(
        "train: linear weights that overflow float32",
        [
            "train",
            "--env",
            "morl/MOLunarLander-v0",
            "--steps",
            "10",
            "--scalarizer",
            "linear:[1e308,1e308,1e308,1e308]",
        ],
        ["linear weights", "up to inf", "overflow float32", "allowed:"],
    ),
    Case(
        "rollout: an animation that is no animation format",
        ["rollout", "--episodes", "1", "--animation", "x.txt"],
        ["--animation x.txt", "'.txt'", "allowed: .gif, .mp4"],
    ),
    Case(
        "eval: negative weights without '='",
        ["eval", "bad.pt", "--weights", "-1,0,0,0"],
        ["bad.pt", "corrupt"],
        {"bad.pt": CORRUPT},
    ),
    Case(
        "study: an output folder that cannot be made",
        ["study", "proc.yaml"],
        ["proc.yaml", "output: /proc/nope/tiny", "cannot write in /proc", "allowed:"],
        {
            "proc.yaml": TINY_STUDY.replace(
                "name: tiny\n", "name: tiny\noutput: /proc/nope\n"
            ).encode()
        },
    ),
]


def _tree(folder: Path) -> dict[str, bytes]:
    return {
        str(path.relative_to(folder)): path.read_bytes()
        for path in sorted(folder.rglob("*"))
        if path.is_file()
    }


@pytest.fixture(scope="module")
def outcomes(tmp_path_factory) -> dict[str, tuple[Path, dict, dict]]:
    prepared = []
    for index, case in enumerate(CASES):
        folder = tmp_path_factory.mktemp(f"case{index}")
        for name, data in case.files.items():
            (folder / name).parent.mkdir(parents=True, exist_ok=True)
            (folder / name).write_bytes(data)
        prepared.append((folder, _tree(folder)))
    results = run_in_one_child(
        [(folder, case.argv) for case, (folder, _) in zip(CASES, prepared, strict=True)],
        timeout=600,
    )
    return {
        case.name: (folder, result, before)
        for case, (folder, before), result in zip(CASES, prepared, results, strict=True)
    }


@pytest.mark.parametrize("case", CASES, ids=[case.name for case in CASES])
def test_bad_input_gives_one_line_and_leaves_nothing(case, outcomes):
    folder, done, before = outcomes[case.name]
    err = done["stderr"]
    assert done["code"] != 0, (done["stdout"], err)
    assert "Traceback" not in err, err
    assert "internal error" not in err, err  # morl.cli.main's net for bugs
    # The module named in "this:Foo-v0" must not have been imported (it prints the Zen).
    assert "Beautiful is better than ugly" not in done["stdout"], done["stdout"]
    lines = [line for line in err.splitlines() if line.strip()]
    assert len(lines) == 1, err
    command = case.argv[0]
    assert lines[0].startswith(f"morl {command}"), err
    for fragment in case.says:
        assert fragment in lines[0], (fragment, err)
    assert _tree(folder) == before, "files were written or changed"
