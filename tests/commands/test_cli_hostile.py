"""No input reaches a user as a traceback.

Two kinds of checks on the real command line:
- the cases that need a process of their own (a held study lock, a closed pipe, a missing Ray,
  a read-only results folder, a binary study file), each with the one line it must print;
- a battery: every option of every subcommand, one at a time, given hostile values (empty,
  negative, huge, not a number, a device, /proc, brackets...) on top of an argument list that
  is otherwise valid and tiny. Whatever each does, it must end in an exit status and words,
  never in a traceback or in ``morl.cli.main``'s "internal error" net for bugs.
"""

from __future__ import annotations

import argparse
import fcntl
import os
import subprocess
import sys
from pathlib import Path

import pytest
from cli_harness import run_in_one_child
from study_files import cartpole_study

from morl.cli import build_parser

MORL = [sys.executable, "-m", "morl.cli"]
QUIET_EVALUATION = {"evaluation_every": 0, "evaluation_episodes": 1}  # only the final one
TINY_STUDY = cartpole_study("tiny", 50, **QUIET_EVALUATION)


def _morl(args: list[str], cwd: Path, **kwargs) -> subprocess.CompletedProcess:
    env = {**os.environ, "OMP_NUM_THREADS": "1"}
    env.pop("MORL_TRACEBACK", None)
    return subprocess.run(
        [*MORL, *args], cwd=cwd, capture_output=True, text=True, timeout=300, env=env, **kwargs
    )


def _one_line(stderr: str) -> str:
    lines = [line for line in stderr.splitlines() if line.strip()]
    assert len(lines) == 1, stderr
    assert "Traceback" not in stderr and "internal error" not in stderr, stderr
    return lines[0]


def test_binary_study_file_is_refused_in_words(tmp_path):
    (tmp_path / "bin.yaml").write_bytes(b"\x00\xff\xfe\x80 name: x")
    done = _morl(["study", "bin.yaml"], tmp_path)
    assert done.returncode == 2
    assert "Traceback" not in done.stderr
    assert "bin.yaml: not a text file: byte 0xff at offset 1 is not UTF-8" in done.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bin.yaml"]


def test_a_held_study_lock_is_one_line(tmp_path):
    (tmp_path / "tiny.yaml").write_text(TINY_STUDY)
    (tmp_path / "results").mkdir()
    with open(tmp_path / "results" / ".tiny.lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)  # as a running driver holds it
        done = _morl(["study", "tiny.yaml", "--no-progress"], tmp_path)
    assert done.returncode == 2
    line = _one_line(done.stderr)
    assert line.startswith("morl study: another `morl study` is writing results/tiny")
    assert "wait for it to finish" in line
    assert not (tmp_path / "results" / "tiny").exists()


def test_a_closed_pipe_ends_quietly(tmp_path):
    # 2,000 runs make a table larger than a pipe's buffer (64 kB), so the dry run is still
    # writing when `head` has gone, whatever the timing.
    (tmp_path / "tiny.yaml").write_text(
        cartpole_study("tiny", 50, seeds=range(2000), **QUIET_EVALUATION)
    )
    command = " ".join([*MORL, "study", "tiny.yaml", "--dry-run"]) + " | head -c 10"
    done = subprocess.run(
        ["bash", "-c", f"set -o pipefail; {command}"],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert done.stderr == ""
    assert done.returncode == 141  # 128 + SIGPIPE, as a shell tool reports a closed pipe
    assert len(done.stdout) == 10


def test_ray_backend_without_ray_names_the_extra_and_writes_nothing(tmp_path):
    (tmp_path / "tiny.yaml").write_text(TINY_STUDY)
    # sys.modules[name] = None is how Python marks a module as absent: `import ray` fails.
    program = (
        "import sys; sys.modules['ray'] = None; from morl.cli import main; "
        "sys.exit(main(['study', 'tiny.yaml', '--backend', 'ray', '--no-progress']))"
    )
    done = subprocess.run(
        [sys.executable, "-c", program], cwd=tmp_path, capture_output=True, text=True, timeout=300
    )
    assert done.returncode == 2
    line = _one_line(done.stderr)
    assert line.startswith("morl study: --backend ray needs the ray package")
    assert "pip install 'morl-lab[ray]'" in line
    assert not (tmp_path / "results").exists()


def _read_only(folder: Path):
    """Make ``folder`` unwritable for this process, or skip where it cannot be."""
    if os.geteuid() != 0:
        for path in [folder, *folder.rglob("*")]:
            path.chmod(path.stat().st_mode & ~0o222)
        return lambda: [p.chmod(p.stat().st_mode | 0o200) for p in [folder, *folder.rglob("*")]]
    # root writes through permissions; a read-only bind mount stops it.
    done = subprocess.run(
        ["mount", "--bind", "-o", "ro", str(folder), str(folder)], capture_output=True
    )
    if done.returncode != 0:
        pytest.skip(f"cannot make a read-only folder as root here: {done.stderr!r}")
    return lambda: subprocess.run(["umount", str(folder)], check=True)


def test_read_only_results_are_one_line_for_study_pareto_and_plot(tmp_path):
    (tmp_path / "tiny.yaml").write_text(TINY_STUDY)
    first = _morl(["study", "tiny.yaml", "--no-progress"], tmp_path)
    assert first.returncode == 0, first.stderr
    results = tmp_path / "results"
    before = {p: p.read_bytes() for p in results.rglob("*") if p.is_file()}
    (results / "tiny" / "report.md").unlink()  # so that the study has analysis to redo
    del before[results / "tiny" / "report.md"]
    restore = _read_only(results)
    try:
        for command in (["study", "tiny.yaml", "--no-progress"], ["pareto", "results/tiny"]):
            done = _morl(command, tmp_path)
            assert done.returncode == 2, (command, done.stdout, done.stderr)
            line = _one_line(done.stderr)
            assert line.startswith(f"morl {command[0]}: "), line
            assert "Read-only file system" in line or "Permission denied" in line, line
            assert "allowed:" in line, line
        done = _morl(["plot", "results/tiny"], tmp_path)
        assert done.returncode == 2
        assert "results/tiny" in _one_line(done.stderr)
    finally:
        restore()
    assert {p: p.read_bytes() for p in results.rglob("*") if p.is_file()} == before


# --- the battery -------------------------------------------------------------------------

HOSTILE_VALUES = [
    "",
    "-1",
    "0",
    "1e400",
    "nan",
    "9" * 30,
    "abc",
    "/dev/null",
    "/proc/nope/x",
    "a:b",
    "[",
    "{x: 1",
    "ü",
]

# A valid, tiny argument list per subcommand; each option in turn gets the hostile values.
BASES: dict[str, list[str]] = {
    "train": [
        "train",
        "--env",
        "CartPole-v1",
        "--steps",
        "20",
        "--eval-every",
        "0",
        "--eval-episodes",
        "1",
        "--no-progress",
    ],
    "eval": ["eval", "run", "--episodes", "1"],
    "render": ["render", "run", "--out", "a.gif", "--max-steps", "5", "--no-progress"],
    "rollout": ["rollout", "--episodes", "1", "--no-animation"],
    "study": ["study", "tiny.yaml", "--dry-run"],
    "pareto": ["pareto", "results/none"],
    "plot": ["plot", "results/none"],
    "explore": ["explore", "results/none"],
    "list": ["list", "agents"],
}

HOSTILE_STUDIES = {
    "empty.yaml": b"",
    "list.yaml": b"- 1\n- 2\n",
    "deep.yaml": b"[" * 5000 + b"]" * 5000,
    "bomb.yaml": b'a: &a ["x","x","x","x","x","x","x","x","x"]\n'
    + b"".join(
        f"{chr(98 + i)}: &{chr(98 + i)} [{', '.join(['*' + chr(97 + i)] * 9)}]\n".encode()
        for i in range(8)
    )
    + b"seeds: *i\n",
    "tabs.yaml": b"name:\tx\n\tenvs: [",
}


def _value_options(parser: argparse.ArgumentParser) -> list[str]:
    return [
        action.option_strings[-1]
        for action in parser._actions
        if action.option_strings and action.nargs != 0 and action.dest != "help"
    ]


def _battery() -> list[list[str]]:
    subparsers = next(
        a for a in build_parser()._actions if isinstance(a, argparse._SubParsersAction)
    )
    cases = []
    for name, base in BASES.items():
        parser = subparsers.choices[name]
        for option in _value_options(parser):
            for value in HOSTILE_VALUES:
                argv = list(base)
                if option in argv:
                    argv[argv.index(option) + 1] = value
                else:
                    argv += [option, value]
                cases.append(argv)
        if len(base) > 1 and not base[1].startswith("-"):
            for value in [*HOSTILE_VALUES, *HOSTILE_STUDIES, "."]:
                cases.append([base[0], value, *base[2:]])
    return cases


def test_every_option_under_hostile_values_gives_words_not_tracebacks(tmp_path):
    # A real (tiny) run folder for eval and render to open.
    trained = _morl([*BASES["train"], "--out", "run"], tmp_path)
    assert trained.returncode == 0, trained.stderr
    (tmp_path / "tiny.yaml").write_text(TINY_STUDY)
    for name, data in HOSTILE_STUDIES.items():
        (tmp_path / name).write_bytes(data)
    cases = _battery()
    assert len(cases) > 300  # the battery covers every option of every subcommand
    folders = []
    for index, argv in enumerate(cases):
        folder = tmp_path / f"case{index}"
        folder.mkdir()
        for name in ("run", "tiny.yaml", *HOSTILE_STUDIES):
            (folder / name).symlink_to(tmp_path / name)
        folders.append((folder, argv))
    results = run_in_one_child(folders)
    broken = [
        (argv, result["stderr"][-600:])
        for (_, argv), result in zip(folders, results, strict=True)
        if "Traceback" in result["stderr"]
        or "internal error" in result["stderr"]
        or (result["code"] != 0 and not result["stderr"].strip())
    ]
    assert not broken, "\n\n".join(f"{argv}\n{err}" for argv, err in broken[:10])
