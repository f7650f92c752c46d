"""Every tutorial's code, run as written but at a reduced budget, in a fresh folder per page.

How a page is read (docs/tutorials/*.md): its fenced code blocks, in order.

- A ``yaml``, ``python`` or ``toml`` block whose preceding paragraph ends in "Save this as `PATH`:"
  (or "... save this as `PATH`:") is written to PATH, relative to the page's folder.
- A ``bash`` block is run as one script (``bash -e``) in that folder, with the venv's bin
  first on PATH, so ``morl``, ``python`` and ``pip`` are the dev venv's.
- A ``text`` block is shown output and is not run. Any other block fails the test: a page must
  not hold code that nothing checks.

The reduced budget: before a page's blocks are written or run, each of its entries in
``REDUCED`` replaces an exact string of the page's code (a study's ``steps:``, ``every:``,
``episodes:``, ``seeds:``, ``trials:``, ``policy_episodes:``, a ``--episodes`` flag, SB3's
``total_timesteps=`` and its evaluation episodes). Each string must occur in the page, so a page
whose budget changes fails here until the table follows it. Nothing else is changed, with one
exception: the plugin tutorial's ``pip install ./weighted-worst`` installs with ``--target``
into the test's own folder (no build isolation, no dependencies), put on PYTHONPATH, so the dev
venv is left as it was.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest
from repo_paths import REPO

ROOT = REPO
TUTORIALS = ROOT / "docs" / "tutorials"
VENV_BIN = Path(sys.executable).parent

FENCE = re.compile(r"^```([A-Za-z]*)[^\n]*\n(.*?)^```[ \t]*$", re.DOTALL | re.MULTILINE)
SAVE_AS = re.compile(r"[Ss]ave this as `([^`]+)`:\s*$")
SAVED_LANGUAGES = {"yaml", "python", "toml"}

SITE = "__TUTORIAL_SITE__"  # replaced by the page's own install folder

REDUCED: dict[str, list[tuple[str, str]]] = {
    "weight-sweep.md": [
        ("seeds: [0, 1, 2]", "seeds: [0]"),
        ("steps: 100000", "steps: 600"),
        ("every: 25000", "every: 300"),
        ("episodes: 10", "episodes: 1"),
        ("--episodes 3", "--episodes 1"),
    ],
    "envelope.md": [
        ("steps: 30000", "steps: 300"),
        ("every: 10000", "every: 300"),
        ("episodes: 5\n", "episodes: 1\n"),
        ("policy_episodes: 3", "policy_episodes: 1"),
        ("--episodes 5", "--episodes 1"),
    ],
    "stable-baselines3.md": [
        ("total_timesteps=60_000", "total_timesteps=300"),
        ("for episode in range(10):", "for episode in range(1):"),
    ],
    "scalarizer-plugin.md": [
        ("seeds: [0, 1, 2]", "seeds: [0]"),
        ("steps: 100000", "steps: 600"),
        ("every: 25000", "every: 300"),
        ("episodes: 10", "episodes: 1"),
        (
            "pip install ./weighted-worst",
            f'pip install --quiet --no-deps --no-build-isolation --target "{SITE}" ./weighted-worst',
        ),
    ],
    "hyperparameter-search.md": [
        ("seeds: [0, 1]", "seeds: [0]"),
        ("steps: 20000", "steps: 600"),
        ("every: 5000", "every: 300"),
        ("trials: 30", "trials: 3"),
    ],
}
PAGES = sorted(REDUCED)


def blocks(text: str) -> list[tuple[str, str, str | None]]:
    """The page's fenced blocks as (language, code, file to save it as or None)."""
    found = []
    for match in FENCE.finditer(text):
        # The paragraph just before the fence, its lines joined.
        before = text[: match.start()].rstrip().rsplit("\n\n", 1)[-1].replace("\n", " ")
        saved = SAVE_AS.search(before)
        found.append((match.group(1), match.group(2), saved.group(1) if saved else None))
    return found


def reduced(page: str) -> str:
    text = (TUTORIALS / page).read_text()
    for old, new in REDUCED[page]:
        assert old in text, (
            f"{page} no longer holds {old!r}; update REDUCED in tests/project/test_tutorials.py to its "
            "new budget"
        )
        text = text.replace(old, new)
    return text


def test_every_tutorial_page_is_run():
    assert sorted(path.name for path in TUTORIALS.glob("*.md")) == PAGES


@pytest.mark.parametrize("page", PAGES)
def test_tutorial_runs_as_written(page, tmp_path):
    site = tmp_path / "site"
    text = reduced(page).replace(SITE, str(site))
    work = tmp_path / "work"
    work.mkdir()
    env = {
        **os.environ,
        "PATH": f"{VENV_BIN}{os.pathsep}{os.environ.get('PATH', '')}",
        "OMP_NUM_THREADS": "1",
        "PYTHONPATH": str(site),
        "MPLBACKEND": "Agg",
    }
    env.pop("VIRTUAL_ENV", None)
    ran = 0
    for language, code, save_as in blocks(text):
        if save_as is not None:
            assert language in SAVED_LANGUAGES, (
                f"{page}: {save_as} is saved from a {language} block"
            )
            target = work / save_as
            target.parent.mkdir(parents=True, exist_ok=True)
            target.write_text(code)
        elif language == "bash":
            result = subprocess.run(
                ["bash", "-e", "-c", code],
                cwd=work,
                env=env,
                capture_output=True,
                text=True,
                timeout=240,
            )
            assert result.returncode == 0, (
                f"{page}: this block failed (exit {result.returncode}):\n{code}\n"
                f"stdout:\n{result.stdout[-3000:]}\nstderr:\n{result.stderr[-3000:]}"
            )
            ran += 1
        else:
            assert language == "text", (
                f"{page}: a {language or 'plain'} block that is neither saved ('Save this as "
                f"`FILE`:' on the line before) nor run (bash) nor shown output (text):\n{code}"
            )
    assert ran, f"{page} has no bash block to run"
