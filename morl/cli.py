"""The ``morl`` command line.

Each subcommand lives beside the code it drives: a module listed in ``COMMAND_MODULES`` exposes
``register(subparsers)``, which adds its subparsers and sets ``func`` (a callable taking the parsed
arguments and returning an exit status).
"""

from __future__ import annotations

import argparse
import importlib
import sys
from collections.abc import Callable, Sequence

COMMAND_MODULES: tuple[str, ...] = (
    "morl.train",  # train
    "morl.evaluate",  # eval, render
    "morl.envs.rollout",  # rollout
    "morl.study",  # study
    "morl.pareto",  # pareto
    "morl.plots",  # plot
)


def add_results_command(
    subparsers: argparse._SubParsersAction,
    name: str,
    help_text: str,
    description: str,
    action: Callable[[str], int],
) -> None:
    """Add a subcommand that reads a study's results folder, e.g. ``morl pareto RESULTS``.

    ``action(results)`` does the work; a missing folder or a broken study is reported as
    ``morl NAME: <what is wrong>`` with exit status 2.
    """
    parser = subparsers.add_parser(name, help=help_text, description=description)
    parser.add_argument("results", help="the study's results folder, e.g. results/quickstart")

    def run(args: argparse.Namespace) -> int:
        from morl.study.errors import StudyValidationError

        try:
            return action(args.results)
        except (FileNotFoundError, StudyValidationError) as error:
            print(f"morl {name}: {error}", file=sys.stderr)
            return 2

    parser.set_defaults(func=run)


def build_parser() -> argparse.ArgumentParser:
    """Build the top-level parser from every module that provides commands."""
    parser = argparse.ArgumentParser(prog="morl", description=__doc__.splitlines()[0])
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND")
    for module_name in COMMAND_MODULES:
        importlib.import_module(module_name).register(subparsers)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``morl`` console script."""
    parser = build_parser()
    args = parser.parse_args(argv)
    if getattr(args, "func", None) is None:
        parser.print_help()
        return 2
    return int(args.func(args) or 0)


if __name__ == "__main__":
    sys.exit(main())
