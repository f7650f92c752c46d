"""The built wheel maps envs/ and scalarizers/ under morl. and imports outside the working tree."""

from __future__ import annotations

import subprocess
import sys
import sysconfig
import venv
import zipfile
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def wheel(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("dist")
    subprocess.run(
        [
            sys.executable,
            "-m",
            "pip",
            "wheel",
            str(REPO),
            "--no-deps",
            "--no-build-isolation",
            "-q",
            "-w",
            str(out),
        ],
        check=True,
    )
    (built,) = out.glob("morl_lab-*.whl")
    return built


def test_distribution_is_named_morl_lab(wheel: Path) -> None:
    # `morl` on the package index is an unrelated project; the import name stays `morl`.
    names = zipfile.ZipFile(wheel).namelist()
    metadata = next(n for n in names if n.endswith(".dist-info/METADATA"))
    headers = zipfile.ZipFile(wheel).read(metadata).decode().splitlines()
    assert "Name: morl-lab" in headers


def test_wheel_holds_subpackages_under_morl(wheel: Path) -> None:
    names = zipfile.ZipFile(wheel).namelist()
    assert "morl/envs/__init__.py" in names
    assert "morl/scalarizers/__init__.py" in names
    # Every package of the working tree ships: a subpackage missing from pyproject's list would
    # leave the installed `morl` command without it.
    for init in (REPO / "morl").rglob("__init__.py"):
        assert init.relative_to(REPO).as_posix() in names
    top_level = {name.split("/")[0] for name in names}
    assert "envs" not in top_level
    assert "scalarizers" not in top_level
    entry_points = next(n for n in names if n.endswith(".dist-info/entry_points.txt"))
    assert "morl = morl.cli:main" in zipfile.ZipFile(wheel).read(entry_points).decode()


def test_installed_wheel_imports_outside_the_working_tree(wheel: Path, tmp_path: Path) -> None:
    env_dir = tmp_path / "venv"
    venv.EnvBuilder(with_pip=False).create(env_dir)
    python = env_dir / "bin" / "python"
    site = Path(
        subprocess.run(
            [str(python), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
            check=True,
            capture_output=True,
            text=True,
        ).stdout.strip()
    )
    # The dependencies come from the development environment; a path listed in a .pth file is
    # not scanned for further .pth files, so its editable-install hook for morl stays inactive.
    (site / "dependencies.pth").write_text(sysconfig.get_paths()["purelib"] + "\n")
    subprocess.run(
        [
            sys.executable,
            "-m",
            "pip",
            "--python",
            str(python),
            "install",
            "--no-deps",
            "-q",
            str(wheel),
        ],
        check=True,
    )
    probe = (
        "import morl, morl.envs, morl.scalarizers, gymnasium\n"
        "print(morl.__file__); print(morl.envs.__file__); print(morl.scalarizers.__file__)\n"
        "gymnasium.make('morl/MOLunarLander-v0').reset(seed=0)\n"
    )
    result = subprocess.run(
        [str(python), "-c", probe], cwd=tmp_path, check=True, capture_output=True, text=True
    )
    for location in result.stdout.split():
        path = Path(location).resolve()
        assert path.is_relative_to(site.resolve()), path
        assert not path.is_relative_to(REPO)
