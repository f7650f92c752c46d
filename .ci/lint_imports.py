#!/usr/bin/env python3
"""Check the import layers (import-linter's contracts in pyproject.toml).

``morl.envs``, ``morl.scalarizers`` and ``morl.hyperparams`` live in the top-level folders
``envs/``, ``scalarizers/`` and ``hyperparams/`` (pyproject's ``package-dir``), which grimp does
not follow: from the source tree it would see no import of them at all. So this builds a
mirror laid out like the installed package, ``build/import-layers/morl/``, made of symlinks
into the tree, and runs ``lint-imports`` there. Nothing in the tree is written but that folder.

    python .ci/lint_imports.py              # the repository's own tree
    python .ci/lint_imports.py --root DIR   # a mirror already laid out under DIR (used by tests)

Exit status: lint-imports's (0 when every contract is kept).
"""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
SUBPACKAGES = {"envs": "envs", "scalarizers": "scalarizers", "hyperparams": "hyperparams"}
"""Folders at the repository's top that install as ``morl.<name>`` (pyproject's package-dir)."""


def build_mirror(repo: Path, root: Path) -> Path:
    """Lay out ``root/morl/`` as the installed package: a symlink to each entry of ``morl/``,
    and one to each mapped top-level folder. Returns ``root``."""
    package = root / "morl"
    if root.exists():
        shutil.rmtree(root)
    package.mkdir(parents=True)
    for entry in sorted((repo / "morl").iterdir()):
        if entry.name != "__pycache__":
            (package / entry.name).symlink_to(entry)
    for name, folder in SUBPACKAGES.items():
        (package / name).symlink_to(repo / folder)
    return root


def lint(root: Path, config: Path) -> int:
    """Run lint-imports on the package under ``root`` with the contracts of ``config``."""
    lint_imports = shutil.which("lint-imports", path=str(Path(sys.executable).parent))
    lint_imports = lint_imports or shutil.which("lint-imports")
    if lint_imports is None:
        print("lint-imports not found (allowed: install the dev extra, pip install -e '.[dev]')")
        return 2
    # lint-imports puts its working directory first on sys.path: run it in the mirror, so that
    # `morl` is the mirror's package and not the tree's (which lacks envs/ and the others).
    env = {**os.environ, "PYTHONPATH": str(root)}
    command = [lint_imports, str(config), "--no-cache", "--no-logo"]
    return subprocess.run(command, cwd=root, env=env, check=False).returncode


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--root", type=Path, help="a mirror already laid out (default: build one)")
    parser.add_argument("--config", type=Path, default=REPO / "pyproject.toml")
    args = parser.parse_args(argv)
    root = args.root or build_mirror(REPO, REPO / "build" / "import-layers")
    return lint(root.resolve(), args.config.resolve())


if __name__ == "__main__":
    sys.exit(main())
