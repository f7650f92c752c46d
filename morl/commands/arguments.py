"""The argparse toolkit of the ``morl`` commands: the parser, its help formatter, argument types
and the one-line errors.

A leaf module: every module that registers a subcommand imports it, and it imports none of them,
so that the command modules never import :mod:`morl.cli` (which imports them all).
"""

from __future__ import annotations

import argparse
import copy
import re
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

from morl.io import folder_problem
from morl.limits import MAX_SEED, Limit, LimitError, parse_count
from morl.study.errors import StudyValidationError

_NUMBER = r"-?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?"
NUMBER_LIST = re.compile(rf"^-(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?(,\s*{_NUMBER})*$")
"""A value that starts with a minus sign: a number or comma-separated numbers, e.g. -1,0,0,0."""

# Docstrings double as help texts; their ``literal`` markup reads as noise in a terminal.
RST_LITERAL = re.compile(r"``([^`]+)``")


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
        return super()._format_text(RST_LITERAL.sub(r"\1", text))

    def _expand_help(self, action: argparse.Action) -> str:
        return RST_LITERAL.sub(r"\1", super()._expand_help(action))


class Parser(argparse.ArgumentParser):
    """An ArgumentParser with :class:`HelpFormatter` whose errors are one line."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        kwargs.setdefault("formatter_class", HelpFormatter)
        super().__init__(*args, **kwargs)
        # argparse takes "-1,0,0,0" for an option (only "-1" or "-0.5" pass as values), so
        # `--weights -1,0,0,0` failed; comma-separated numbers read as a value too.
        self._negative_number_matcher = NUMBER_LIST

    def error(self, message: str) -> None:  # type: ignore[override]
        # argparse prints the whole usage first; one line keeps the message findable in logs.
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def int_at_least(
    minimum: int, limit: Limit | None = None, maximum: int | None = None
) -> Callable[[str], int]:
    """An argparse ``type`` for integers >= ``minimum``, whose error says what is allowed.

    ``1e6`` reads as 1000000. ``limit`` (a :class:`morl.limits.Limit`) refuses values above it
    with a message naming the variable that raises it; ``maximum`` is a fixed upper bound.
    """

    def allowed() -> str:
        top = maximum if maximum is not None else limit.value() if limit is not None else None
        return f"an integer >= {minimum}" + ("" if top is None else f", at most {top:,}")

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            try:
                # Scientific notation, and numbers too long for int() to read quickly.
                value = parse_count(text)
            except ValueError:
                raise argparse.ArgumentTypeError(
                    f"{text!r} is not an integer (allowed: {allowed()})"
                ) from None
        shown = text.strip() if len(text.strip()) <= 24 else f"{text.strip()[:12]}..."
        if value < minimum or (maximum is not None and value > maximum):
            raise argparse.ArgumentTypeError(f"{shown} is not allowed (allowed: {allowed()})")
        if limit is not None:
            try:
                limit.check(value, shown)
            except LimitError as error:
                raise argparse.ArgumentTypeError(str(error)) from None
        return value

    parse.__name__ = f"integer >= {minimum}"
    return parse


def add_seed_argument(
    parser: argparse.ArgumentParser, help_text: str, default: int | None = 0
) -> None:
    """Add ``--seed``: a whole number from 0 to the largest seed a run records."""
    parser.add_argument(
        "--seed", type=int_at_least(0, maximum=MAX_SEED), default=default, help=help_text
    )


def add_device_argument(parser: argparse.ArgumentParser) -> None:
    """Add ``--device``: where torch puts the networks."""
    parser.add_argument("--device", default="cpu", help="torch device: cpu, cuda or cuda:N")


def add_env_module_argument(parser: argparse.ArgumentParser) -> None:
    """Add ``--env-module``: the one way to have a command import code that registers envs."""
    parser.add_argument(
        "--env-module",
        default=None,
        metavar="MODULE",
        help="import MODULE first, which runs its code, so that the env ids it registers "
        "exist (an env id of the form module:id is refused: an id never imports code)",
    )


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
        try:
            problem = folder_problem(args.results) if Path(args.results).is_dir() else None
            if problem is not None:
                # Checked first: the analysis would otherwise fail halfway through its files.
                raise CommandError(
                    f"{args.results}: {problem} (allowed: a results folder this user can "
                    "write, since the analysis writes its tables and figures there)"
                )
            return action(args.results)
        except (FileNotFoundError, StudyValidationError, CommandError) as error:
            print(f"morl {name}: {error}", file=sys.stderr)
            return 2

    parser.set_defaults(func=run)


def describe_os_error(error: OSError) -> str:
    """One line for a refused path: which path, what the system said, and what would work."""
    reason = error.strerror or type(error).__name__
    paths = [str(path) for path in (error.filename, error.filename2) if path is not None]
    where = f"{' -> '.join(paths)}: " if paths else ""
    return f"{where}{reason} (allowed: a path this user can create, read and write)"
