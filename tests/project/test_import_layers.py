"""The import layers (ARCHITECTURE.md) hold, and a new upward import breaks them.

Both run ``.ci/lint_imports.py``, the check that ``make test`` runs: import-linter on a mirror of
the package laid out as installed (``morl.envs`` and the others live in top-level folders).
"""

from __future__ import annotations

import importlib.util
import shutil
import subprocess
import sys

import pytest
from repo_paths import REPO

SCRIPT = REPO / ".ci" / "lint_imports.py"

pytestmark = pytest.mark.skipif(
    importlib.util.find_spec("importlinter") is None,
    reason="import-linter is not installed (it is in the dev extra: pip install -e '.[dev]')",
)


def _lint(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, str(SCRIPT), *args], capture_output=True, text=True, timeout=300
    )


def test_every_import_contract_is_kept():
    result = _lint()
    assert result.returncode == 0, result.stdout + result.stderr
    assert "6 kept, 0 broken" in result.stdout, result.stdout


def test_an_upward_import_breaks_the_layers(tmp_path):
    lint_imports = importlib.util.spec_from_file_location("lint_imports", SCRIPT)
    assert lint_imports is not None and lint_imports.loader is not None
    module = importlib.util.module_from_spec(lint_imports)
    lint_imports.loader.exec_module(module)
    # A copy of the package, laid out as installed; the real tree is left as it is.
    mirror = module.build_mirror(REPO, tmp_path / "links")
    copy = tmp_path / "copy"
    shutil.copytree(mirror, copy, symlinks=False, ignore=shutil.ignore_patterns("__pycache__"))
    leaf = copy / "morl" / "io.py"
    leaf.write_text(leaf.read_text() + "\nimport morl.cli  # noqa: E402, F401\n")
    before = (REPO / "morl" / "io.py").read_text()

    result = _lint("--root", str(copy))

    assert result.returncode != 0, result.stdout
    assert "BROKEN" in result.stdout, result.stdout
    assert "morl.io -> morl.cli" in result.stdout, result.stdout
    assert (REPO / "morl" / "io.py").read_text() == before
