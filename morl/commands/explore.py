"""``morl explore RESULTS``: a study's explorer.html in the web browser."""

from __future__ import annotations

import argparse
import sys
import webbrowser
from pathlib import Path
from typing import Any

from morl.explorer import EXPLORER_FILE


def register(subparsers: Any) -> None:
    """Add the ``explore`` subcommand."""
    parser = subparsers.add_parser(
        "explore",
        help="open a study's explorer.html in the web browser",
        description="Open RESULTS/explorer.html (written by morl study or morl plot) in the "
        "default web browser; where there is none, print its path.",
    )
    parser.add_argument("results", help="the study's results folder, e.g. results/quickstart")
    parser.set_defaults(func=_explore_command)


def _explore_command(args: argparse.Namespace) -> int:
    path = Path(args.results) / EXPLORER_FILE
    if not path.is_file():
        print(
            f"morl explore: {path}: no explorer page there (allowed: a study's results folder; "
            f"write its page with morl study FILE, or morl plot {args.results} for a study "
            "that has run)",
            file=sys.stderr,
        )
        return 2
    if webbrowser.open(path.resolve().as_uri()):
        print(f"opened {path} in the web browser")
    else:
        print(path)
    return 0
