"""The ``morl`` command line.

Each subcommand is a module of :mod:`morl.commands`, listed in ``COMMAND_MODULES``: its
``register(subparsers)`` adds its subparsers and sets ``func`` (a callable taking the parsed
arguments and returning an exit status). They are imported by name, on every call, so that a
module's heavy imports stay inside its handlers.

Every parser is a :class:`morl.commands.arguments.Parser`: its ``--help`` shows each option's default, and
a wrong argument is one line on stderr (what was wrong, with which argument, what is allowed)
and exit status 2, never a traceback.
"""

from __future__ import annotations

import argparse
import importlib
import os
import shlex
import sys
from collections.abc import Sequence

from morl.commands.arguments import RST_LITERAL, Parser, describe_os_error

COMMAND_MODULES: tuple[str, ...] = (
    "morl.commands.train",  # train
    "morl.commands.evaluate",  # eval, render
    "morl.commands.rollout",  # rollout
    "morl.commands.study",  # study
    "morl.commands.pareto",  # pareto
    "morl.commands.plot",  # plot
    "morl.commands.explore",  # explore
)

DESCRIPTION = (
    "morl: multi-objective reinforcement learning. Train DQN-family and actor-critic agents on "
    "the vector-reward lunar lander (or any Gymnasium env), run studies over scalarizer weights and seeds, and "
    "analyse their Pareto fronts."
)

LISTINGS = ("agents", "scalarizers", "envs")

TRACEBACK_VARIABLE = "MORL_TRACEBACK"  # set to 1 to see an unexpected error's traceback


def _version() -> str:
    from morl import __version__

    return f"morl {__version__}"


def listing(kind: str) -> list[str]:
    """The lines of ``morl list KIND``: one per agent, scalarizer or environment."""
    if kind == "agents":
        from morl.agents import algorithm_of, available_presets, scalarizers_in_words

        presets = available_presets()
        width = max(map(len, presets))
        lines = []
        for name, text in presets.items():
            algorithm = algorithm_of(name)
            lines.append(
                f"{name:<{width}}  {text} [{algorithm.name}: {algorithm.spaces_in_words()} "
                f"actions; {scalarizers_in_words(name)}]"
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
            summary = RST_LITERAL.sub(r"\1", entry["summary"])
            lines.append(f"{name:<{width}}  {summary} [parameters: {params or 'none'}{where}]")
        return lines
    if kind == "envs":
        return _env_lines()
    raise ValueError(f"unknown listing {kind!r} (allowed: {', '.join(LISTINGS)})")


def _env_lines() -> list[str]:
    import gymnasium
    from gymnasium.envs.registration import load_env_creator

    from morl.agents import algorithm_of, preset_names
    from morl.envs.adapters import make_env

    ids = sorted(env_id for env_id in gymnasium.registry if env_id.startswith("morl/"))
    width = max(map(len, ids))
    lines = []
    for env_id in ids:
        env = make_env(env_id)
        try:
            base = env.unwrapped
            creator = env.spec.entry_point
            if isinstance(creator, str):
                creator = load_env_creator(creator)
            summary = _first_paragraph(creator.__doc__ or "") or type(base).__name__
            lines.append(
                f"{env_id:<{width}}  {summary}; actions {env.action_space}; reward "
                f"({', '.join(env.objectives)}); at most {env.spec.max_episode_steps} steps"
            )
        finally:
            env.close()
    by_space = {
        space: ", ".join(
            name
            for name in preset_names()
            if any(kind.__name__ == space for kind in algorithm_of(name).action_spaces)
        )
        for space in ("Discrete", "Box")
    }
    lines.append(
        f"any other registered Gymnasium id trains too (Discrete actions: {by_space['Discrete']}; "
        f"Box (1-D) actions: {by_space['Box']}), e.g. CartPole-v1 (one objective, 'reward'); "
        "MO-Gymnasium's ids where mo-gymnasium is installed"
    )
    return lines


def _first_paragraph(docstring: str) -> str:
    """The first paragraph of prose of a docstring on one line, skipping Markdown headings
    such as Gymnasium's ``## Description``."""
    words: list[str] = []
    for line in docstring.strip().splitlines():
        text = line.strip()
        if text.startswith("#"):
            continue
        if not text:
            if words:
                break
            continue
        words.append(text)
    return RST_LITERAL.sub(r"\1", " ".join(words)).rstrip(".")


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
    try:
        return int(args.func(args) or 0)
    except BrokenPipeError:
        # A reader such as `head` closed the pipe: the rest of the output is unwanted, and
        # Python would otherwise complain again while flushing stdout at exit.
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 141
    except OSError as error:
        # A path the system refuses (read-only, missing parent, not a folder, /proc, ...).
        print(f"morl {args.command}: {describe_os_error(error)}", file=sys.stderr)
        return 2
    except Exception as error:
        # Every expected mistake has its own message; this is a bug, reported in one line
        # with the way to get its traceback.
        if os.environ.get(TRACEBACK_VARIABLE):
            raise
        print(
            f"morl {args.command}: internal error: {type(error).__name__}: {error} (a bug in "
            f"morl; rerun with {TRACEBACK_VARIABLE}=1 for the traceback and report it)",
            file=sys.stderr,
        )
        return 1


if __name__ == "__main__":
    sys.exit(main())
