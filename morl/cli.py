"""The ``morl`` command line.

Each subcommand lives beside the code it drives: a module listed in ``COMMAND_MODULES`` exposes
``register(subparsers)``, which adds its subparsers and sets ``func`` (a callable taking the parsed
arguments and returning an exit status).

Every parser is a :class:`Parser`: its ``--help`` shows each option's default, and a wrong
argument is one line on stderr (what was wrong, with which argument, what is allowed) and exit
status 2, never a traceback.
"""

from __future__ import annotations

import argparse
import copy
import importlib
import os
import re
import shlex
import sys
from collections.abc import Callable, Sequence
from typing import Any

COMMAND_MODULES: tuple[str, ...] = (
    "morl.train_cli",  # train
    "morl.evaluate",  # eval, render
    "morl.envs.rollout",  # rollout
    "morl.study",  # study
    "morl.pareto",  # pareto
    "morl.plots",  # plot
)

DESCRIPTION = (
    "morl: multi-objective reinforcement learning. Train DQN-family and actor-critic agents on "
    "the vector-reward lunar lander (or any Gymnasium env), run studies over scalarizer weights and seeds, and "
    "analyse their Pareto fronts."
)

LISTINGS = ("agents", "scalarizers", "envs")

# Docstrings double as help texts; their ``literal`` markup reads as noise in a terminal.
_RST_LITERAL = re.compile(r"``([^`]+)``")


class CommandError(Exception):
    """A user's mistake that a command reports as one line (``morl NAME: message``), exit 2."""


class HelpFormatter(argparse.ArgumentDefaultsHelpFormatter):
    """Shows each option's default and prints docstring markup (````x````) as plain ``x``.

    An option whose default is None or False (a flag, or a value worked out at run time) gets
    no "(default: None)"; its help says what happens instead. Neither does a help text that
    already names its default.
    """

    def _get_help_string(self, action: argparse.Action) -> str:
        text = action.help or ""
        if not self._shows_default(action) or "default" in text.lower():
            return text
        return super()._get_help_string(action) or ""

    def _format_action(self, action: argparse.Action) -> str:
        # argparse prints nothing after an option without help, not even its default.
        if action.help is None and action.option_strings and self._shows_default(action):
            action = copy.copy(action)
            action.help = "default: %(default)s"
        return super()._format_action(action)

    @staticmethod
    def _shows_default(action: argparse.Action) -> bool:
        # By identity: a default of 0 is a value to show, though 0 == False.
        return not any(action.default is hidden for hidden in (None, False, argparse.SUPPRESS))

    def _format_text(self, text: str) -> str:
        return super()._format_text(_RST_LITERAL.sub(r"\1", text))

    def _expand_help(self, action: argparse.Action) -> str:
        return _RST_LITERAL.sub(r"\1", super()._expand_help(action))


class Parser(argparse.ArgumentParser):
    """An ArgumentParser with :class:`HelpFormatter` whose errors are one line."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        kwargs.setdefault("formatter_class", HelpFormatter)
        super().__init__(*args, **kwargs)

    def error(self, message: str) -> None:  # type: ignore[override]
        # argparse prints the whole usage first; one line keeps the message findable in logs.
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def int_at_least(minimum: int) -> Callable[[str], int]:
    """An argparse ``type`` for integers >= ``minimum``, whose error says what is allowed."""

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(
                f"{text!r} is not an integer (allowed: an integer >= {minimum})"
            ) from None
        if value < minimum:
            raise argparse.ArgumentTypeError(
                f"{value} is not allowed (allowed: an integer >= {minimum})"
            )
        return value

    parse.__name__ = f"integer >= {minimum}"
    return parse


def add_results_command(
    subparsers: argparse._SubParsersAction,
    name: str,
    help_text: str,
    description: str,
    action: Callable[[str], int],
) -> None:
    """Add a subcommand that reads a study's results folder, e.g. ``morl pareto RESULTS``.

    ``action(results)`` does the work; a missing folder, a broken study or a
    :class:`CommandError` is reported as ``morl NAME: <what is wrong>`` with exit status 2.
    """
    parser = subparsers.add_parser(name, help=help_text, description=description)
    parser.add_argument("results", help="the study's results folder, e.g. results/quickstart")

    def run(args: argparse.Namespace) -> int:
        from morl.study.errors import StudyValidationError

        try:
            return action(args.results)
        except (FileNotFoundError, StudyValidationError, CommandError) as error:
            print(f"morl {name}: {error}", file=sys.stderr)
            return 2

    parser.set_defaults(func=run)


def _version() -> str:
    from morl import __version__

    return f"morl {__version__}"


def listing(kind: str) -> list[str]:
    """The lines of ``morl list KIND``: one per agent, scalarizer or environment."""
    if kind == "agents":
        from morl.agents import algorithm_of, available_presets

        presets = available_presets()
        width = max(map(len, presets))
        lines = []
        for name, text in presets.items():
            algorithm = algorithm_of(name)
            lines.append(
                f"{name:<{width}}  {text} [{algorithm.name}: {algorithm.spaces_in_words()} "
                f"actions; {algorithm.scalarizers}]"
            )
        return lines
    if kind == "scalarizers":
        from morl import scalarizers

        entries = scalarizers.available()
        width = max(map(len, entries))
        lines = []
        for name, entry in entries.items():
            params = ", ".join(
                key if spec["required"] else f"{key}={spec['default']!r}"
                for key, spec in entry["params"].items()
            )
            where = "" if entry["source"] == "built-in" else f"; {entry['source']}"
            summary = _RST_LITERAL.sub(r"\1", entry["summary"])
            lines.append(f"{name:<{width}}  {summary} [parameters: {params or 'none'}{where}]")
        return lines
    if kind == "envs":
        return _env_lines()
    raise ValueError(f"unknown listing {kind!r} (allowed: {', '.join(LISTINGS)})")


def _env_lines() -> list[str]:
    import gymnasium

    from morl.envs.adapters import make_env

    ids = sorted(env_id for env_id in gymnasium.registry if env_id.startswith("morl/"))
    width = max(map(len, ids))
    lines = []
    for env_id in ids:
        env = make_env(env_id)
        try:
            base = env.unwrapped
            summary = (type(base).__doc__ or "").strip().splitlines()[0].rstrip(".")
            lines.append(
                f"{env_id:<{width}}  {summary}; actions {env.action_space}; reward "
                f"({', '.join(env.objectives)}); at most {env.spec.max_episode_steps} steps"
            )
        finally:
            env.close()
    lines.append(
        "any other registered Gymnasium id trains too (Discrete actions: every preset; Box: "
        "the actor-critic ones), e.g. CartPole-v1 (one objective, 'reward'); MO-Gymnasium's "
        "ids where mo-gymnasium is installed"
    )
    return lines


def _list_command(args: argparse.Namespace) -> int:
    for line in listing(args.kind):
        print(line)
    return 0


def build_parser() -> argparse.ArgumentParser:
    """Build the top-level parser from every module that provides commands."""
    parser = Parser(prog="morl", description=DESCRIPTION)
    parser.add_argument("--version", action="version", version=_version())
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND")
    for module_name in COMMAND_MODULES:
        importlib.import_module(module_name).register(subparsers)
    list_parser = subparsers.add_parser(
        "list",
        help="list the agents, scalarizers or environments, a line each",
        description="List what morl offers: agent presets, scalarizers or environments.",
    )
    list_parser.add_argument("kind", choices=LISTINGS, help="what to list")
    list_parser.set_defaults(func=_list_command)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``morl`` console script."""
    # The command line only writes figure files; a library caller keeps its own backend, so
    # the choice is made here (an explicit MPLBACKEND still wins), not in morl.plots.
    os.environ.setdefault("MPLBACKEND", "Agg")
    arguments = list(sys.argv[1:] if argv is None else argv)
    parser = build_parser()
    args = parser.parse_args(arguments)
    if getattr(args, "func", None) is None:
        parser.print_help()
        return 2
    # What run.json records as the command that made a run.
    args.command_line = shlex.join(["morl", *arguments])
    return int(args.func(args) or 0)


if __name__ == "__main__":
    sys.exit(main())
