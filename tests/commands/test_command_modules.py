"""The command line is the top floor: every subcommand is a module of ``morl.commands``, and no
library module defines one or imports the command line (ARCHITECTURE.md)."""

from __future__ import annotations

import ast
from pathlib import Path

from repo_paths import REPO

from morl import cli

LIBRARY = [REPO / "morl", REPO / "envs", REPO / "scalarizers", REPO / "hyperparams"]
COMMAND_LINE = {REPO / "morl" / "cli.py", *(REPO / "morl" / "commands").glob("*.py")}


def _library_modules() -> list[Path]:
    return [
        path
        for folder in LIBRARY
        for path in sorted(folder.rglob("*.py"))
        if path not in COMMAND_LINE
    ]


def _imported(tree: ast.AST) -> set[str]:
    names = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names.add(node.module)
            names.update(f"{node.module}.{alias.name}" for alias in node.names)
    return names


def test_every_command_module_is_in_the_commands_package():
    assert cli.COMMAND_MODULES
    for name in cli.COMMAND_MODULES:
        assert name.startswith("morl.commands."), name
        assert (REPO / "morl" / "commands" / f"{name.rsplit('.', 1)[1]}.py").is_file(), name


def test_no_library_module_defines_a_subcommand_or_imports_the_command_line():
    modules = _library_modules()
    assert len(modules) > 50  # the scan found the package
    for path in modules:
        tree = ast.parse(path.read_text(), str(path))
        for node in ast.walk(tree):
            if isinstance(node, ast.FunctionDef) and node.args.args:
                # register(subparsers): what a command module offers the parser.
                assert node.args.args[0].arg != "subparsers", f"{path}: {node.name}"
        for name in _imported(tree):
            assert not name.startswith(("morl.commands", "morl.cli")), f"{path} imports {name}"
