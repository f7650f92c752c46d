"""What a newcomer finds from the command line: listings, the version, and help that shows
every default in plain text."""

from __future__ import annotations

import argparse
import re

import pytest

import morl
from morl import scalarizers
from morl.agents import available_presets
from morl.cli import build_parser, main


def _subcommands() -> dict[str, argparse.ArgumentParser]:
    parser = build_parser()
    action = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return dict(action.choices)


def _lines(capsys, *argv: str) -> list[str]:
    assert main(list(argv)) == 0
    return capsys.readouterr().out.splitlines()


def test_version(capsys):
    with pytest.raises(SystemExit) as stop:
        main(["--version"])
    assert stop.value.code == 0
    assert capsys.readouterr().out.strip() == f"morl {morl.__version__}"


def test_list_agents_scalarizers_and_envs_a_line_each(capsys):
    agents = _lines(capsys, "list", "agents")
    assert [line.split()[0] for line in agents] == list(available_presets())
    assert any("prioritized replay" in line for line in agents)

    listed = _lines(capsys, "list", "scalarizers")
    assert [line.split()[0] for line in listed] == list(scalarizers.available())
    chebyshev = next(line for line in listed if line.startswith("chebyshev"))
    assert "Chebyshev" in chebyshev and "weights, reference" in chebyshev

    envs = _lines(capsys, "list", "envs")
    lander = next(line for line in envs if line.startswith("morl/MOLunarLander-v0 "))
    assert "Discrete(4)" in lander and "landing, leg_first, shaping, fuel" in lander
    assert any(line.startswith("morl/MOLunarLanderContinuous-v0") for line in envs)
    assert "CartPole-v1" in envs[-1]
    for line in agents + listed + envs:
        assert "``" not in line, line


def test_listings_say_what_each_preset_and_env_takes(capsys):
    agents = {line.split()[0]: line for line in _lines(capsys, "list", "agents")}
    # Envelope refuses non-linear scalarizers, unlike the rest of its DQN core.
    assert "any scalarizer" in agents["dqn"]
    assert "any scalarizer" not in agents["envelope"] and "linear" in agents["envelope"]

    envs = _lines(capsys, "list", "envs")
    mountain = next(line for line in envs if line.startswith("morl/MountainCarDiscretised-v0"))
    assert "#" not in mountain and "discretised" in mountain
    footer = envs[-1]
    discrete, box = footer.split("Discrete actions: ")[1].split("; Box (1-D) actions: ")
    assert "dqn" in discrete and "ddpg" not in discrete and "td3" not in discrete
    assert "ddpg" in box and "td3" in box and "pdqn" not in box


def test_train_prints_each_periodic_evaluation(tmp_path, capsys):
    argv = ["train", "--env", "CartPole-v1", "--steps", "600", "--eval-every", "200"]
    argv += ["--eval-episodes", "1", "--out", str(tmp_path / "run")]
    assert main(argv) == 0
    err = capsys.readouterr().err
    for step in (200, 400, 600):
        assert f"step {step}: evaluation (1 episodes): reward " in err, err


def _option_entries(help_text: str) -> dict[str, str]:
    # argparse starts each option's entry on a line "  -x, --long ..."; wrapped text is deeper.
    entries = {}
    for entry in re.split(r"\n(?=  -)", help_text):
        stripped = entry.strip()
        if stripped.startswith("-"):
            for option in re.findall(r"(?:^|, )(--?[\w-]+)", stripped.split("  ")[0]):
                entries[option] = " ".join(stripped.split())
    return entries


@pytest.mark.parametrize("name", sorted(_subcommands()))
def test_every_help_shows_its_defaults_in_plain_text(name):
    parser = _subcommands()[name]
    text = parser.format_help()
    assert "``" not in text
    entries = _option_entries(text)
    for action in parser._actions:
        hidden = any(action.default is value for value in (None, False, argparse.SUPPRESS))
        if not action.option_strings or hidden:  # nothing to show, or said in words
            continue
        entry = entries[action.option_strings[-1]]
        assert "default" in entry.lower(), f"morl {name} {action.option_strings[-1]}: {entry}"


def test_top_level_help_is_plain_text():
    text = build_parser().format_help()
    assert "``" not in text
    for name in _subcommands():
        assert name in text
