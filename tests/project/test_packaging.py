"""The package as a user installs it: the wheel and sdist that `python -m build` makes, their
metadata (torch as a range, the optional features as extras), the installed wheel at work
outside the working tree, and the one-line error of a feature whose extra is missing."""

from __future__ import annotations

import os
import subprocess
import sys
import sysconfig
import tarfile
import venv
import zipfile
from email.parser import Parser
from pathlib import Path

import pytest
from repo_paths import REPO


@pytest.fixture(scope="module")
def dist(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path]:
    """The sdist and the wheel, the wheel built from the sdist (build's default), so that a
    file the sdist leaves out is missing from the wheel too."""
    out = tmp_path_factory.mktemp("dist")
    # No isolation: the build backend comes from the development venv, not from an index.
    subprocess.run(
        [sys.executable, "-m", "build", "--no-isolation", "--outdir", str(out), str(REPO)],
        check=True,
        capture_output=True,
        timeout=300,
    )
    (sdist,) = out.glob("morl_lab-*.tar.gz")
    (wheel,) = out.glob("morl_lab-*.whl")
    return sdist, wheel


@pytest.fixture(scope="module")
def wheel(dist: tuple[Path, Path]) -> Path:
    return dist[1]


def _metadata(wheel: Path) -> list[tuple[str, str]]:
    archive = zipfile.ZipFile(wheel)
    name = next(n for n in archive.namelist() if n.endswith(".dist-info/METADATA"))
    return Parser().parsestr(archive.read(name).decode()).items()


def test_distribution_is_named_morl_lab(wheel: Path) -> None:
    # `morl` on the package index is an unrelated project; the import name stays `morl`.
    assert ("Name", "morl-lab") in _metadata(wheel)


def test_torch_is_a_range_and_search_and_video_are_extras(wheel: Path) -> None:
    requires = [value for key, value in _metadata(wheel) if key == "Requires-Dist"]
    core = {r.split(";")[0].strip() for r in requires if ";" not in r}
    (torch,) = [r for r in core if r.startswith("torch")]
    # A user with another torch, or a CUDA build, can install morl beside it.
    assert "==" not in torch and ">=" in torch, torch
    names = {r.split("<")[0].split(">")[0].split("=")[0].split("[")[0] for r in core}
    assert not names & {"optuna", "scikit-learn", "imageio-ffmpeg", "ray", "tensorboard"}
    extras = {value for key, value in _metadata(wheel) if key == "Provides-Extra"}
    assert {"search", "video", "ray", "tensorboard", "dev"} <= extras

    def extra_of(package: str) -> set[str]:
        return {
            r.split("extra ==")[1].strip(" \"'")
            for r in requires
            if r.startswith(package) and "extra ==" in r
        }

    assert "search" in extra_of("optuna") and "search" in extra_of("scikit-learn")
    assert "video" in extra_of("imageio-ffmpeg")
    # dev takes every extra, so that the tests of the optional features run.
    assert any(
        r.startswith("morl-lab[") and "search" in r and "video" in r and 'extra == "dev"' in r
        for r in requires
    )


def test_wheel_holds_subpackages_under_morl(wheel: Path) -> None:
    names = zipfile.ZipFile(wheel).namelist()
    assert "morl/envs/__init__.py" in names
    assert "morl/scalarizers/__init__.py" in names
    # Every package of the working tree ships: a subpackage missing from pyproject's list would
    # leave the installed `morl` command without it.
    for init in (REPO / "morl").rglob("__init__.py"):
        assert init.relative_to(REPO).as_posix() in names
    for preset in (REPO / "hyperparams").glob("*.yaml"):
        assert f"morl/hyperparams/{preset.name}" in names
    top_level = {name.split("/")[0] for name in names}
    assert "envs" not in top_level
    assert "scalarizers" not in top_level
    entry_points = next(n for n in names if n.endswith(".dist-info/entry_points.txt"))
    assert "morl = morl.cli:main" in zipfile.ZipFile(wheel).read(entry_points).decode()


def test_sdist_holds_the_source_folders_and_the_readme(dist: tuple[Path, Path]) -> None:
    sdist, _ = dist
    names = {name.split("/", 1)[1] for name in tarfile.open(sdist).getnames() if "/" in name}
    assert {"pyproject.toml", "README.md", "envs/__init__.py", "scalarizers/__init__.py"} <= names
    assert "morl/extras.py" in names


def test_twine_check_passes_on_the_wheel_and_sdist(dist: tuple[Path, Path]) -> None:
    done = subprocess.run(
        [sys.executable, "-m", "twine", "check", "--strict", *map(str, dist)],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert done.returncode == 0, done.stdout + done.stderr
    assert done.stdout.count("PASSED") == 2, done.stdout


def _fresh_venv(wheel: Path, where: Path) -> tuple[Path, Path]:
    """A venv holding the wheel alone, its dependencies borrowed from the development venv;
    returns its python and its site-packages."""
    env_dir = where / "venv"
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
    # Installed while the venv is still empty, so that pip sees no morl-lab to replace (the
    # development venv's editable one must stay as it is) and downloads nothing: --no-deps.
    subprocess.run(
        [sys.executable, "-m", "pip", "--python", str(python), "install", "--no-deps", "-q"]
        + [str(wheel)],
        check=True,
        timeout=120,
    )
    # The dependencies come from the development environment; a path listed in a .pth file is
    # not scanned for further .pth files, so its editable-install hook for morl stays inactive.
    (site / "dependencies.pth").write_text(sysconfig.get_paths()["purelib"] + "\n")
    return python, site


def test_installed_wheel_works_outside_the_working_tree(wheel: Path, tmp_path: Path) -> None:
    python, site = _fresh_venv(wheel, tmp_path)
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}

    def run(*args: str) -> str:
        done = subprocess.run(
            list(args), cwd=tmp_path, capture_output=True, text=True, env=env, timeout=120
        )
        assert done.returncode == 0, done.stderr
        return done.stdout

    # Other projects import the scalarizers alone: they must not pull in torch or the envs.
    light = run(
        str(python),
        "-c",
        "import sys, morl.scalarizers as s\n"
        "print(s.__file__)\n"
        "print(sorted({'torch', 'gymnasium', 'pymunk'} & set(sys.modules)))\n"
        "print(s.get('linear', weights=[1, 0, 1, 1]).utility([1.0, 2.0, 3.0, 4.0]))\n",
    ).splitlines()
    assert light[1] == "[]", light
    assert float(light[2]) == 8.0
    probe = (
        "import morl, morl.envs, gymnasium, numpy as np\n"
        "print(morl.__file__); print(morl.envs.__file__)\n"
        "env = gymnasium.make('morl/MOLunarLander-v0')\n"
        "env.reset(seed=0)\n"
        "for _ in range(20):\n"
        "    _, reward, terminated, truncated, _ = env.step(2)\n"
        "    assert reward.shape == (4,) and reward.dtype == np.float32, reward\n"
        "print(env.unwrapped.objectives)\n"
    )
    lines = run(str(python), "-c", probe).splitlines()
    assert lines[-1] == "('landing', 'leg_first', 'shaping', 'fuel')"
    for location in [light[0], *lines[:2]]:
        path = Path(location).resolve()
        assert path.is_relative_to(site.resolve()), path
        assert not path.is_relative_to(REPO)
    # The console script that the wheel installs.
    agents = run(str(python.parent / "morl"), "list", "agents")
    assert {line.split()[0] for line in agents.splitlines() if line.strip()} >= {"dqn", "ppo"}


SEARCH_STUDY = """\
name: tiny_search
envs: [{id: CartPole-v1}]
agents: [{preset: dqn}]
scalarizers: [{name: linear, params: {weights: [1]}}]
seeds: [0]
steps: 300
evaluation: {every: 300, episodes: 1}
search:
  trials: 1
  parameters:
    learning_rate: {type: float, low: 1.0e-4, high: 1.0e-2, log: true}
  objective: {metric: utility}
"""


def _without(module: str, code: str, cwd: Path) -> subprocess.CompletedProcess[str]:
    # None in sys.modules is how Python marks a module as absent: `import module` then raises
    # ModuleNotFoundError, as on a machine without it.
    shim = f"import sys; sys.modules[{module!r}] = None\n"
    return subprocess.run(
        [sys.executable, "-c", shim + code],
        cwd=cwd,
        capture_output=True,
        text=True,
        timeout=120,
    )


@pytest.mark.parametrize(("module", "package"), [("optuna", "optuna"), ("sklearn", "scikit-learn")])
def test_a_search_without_its_extra_is_one_line_naming_it_and_leaves_nothing(
    tmp_path: Path, module: str, package: str
) -> None:
    (tmp_path / "search.yaml").write_text(SEARCH_STUDY)
    command = "from morl.cli import main; sys.exit(main(['study', 'search.yaml', '--no-progress']))"
    done = _without(module, command, tmp_path)
    assert done.returncode == 2, done.stdout + done.stderr
    assert "Traceback" not in done.stderr and len(done.stderr.splitlines()) == 1, done.stderr
    assert done.stderr.startswith("morl study: the hyperparameter search")
    assert f"needs the {package} package" in done.stderr
    assert "pip install 'morl-lab[search]'" in done.stderr
    assert not (tmp_path / "results").exists()
    # A dry run still describes the search, and says where a run would stop.
    command = "from morl.cli import main; sys.exit(main(['study', 'search.yaml', '--dry-run']))"
    done = _without(module, command, tmp_path)
    assert done.returncode == 0, done.stderr
    assert "a run would stop here:" in done.stdout and "morl-lab[search]" in done.stdout
    assert not (tmp_path / "results").exists()


def test_an_mp4_without_the_video_extra_is_refused_before_the_episode(tmp_path: Path) -> None:
    code = (
        "import gymnasium, morl.envs\n"
        "from morl.envs.video import record_episode\n"
        "from morl.extras import MissingExtraError\n"
        "env = gymnasium.make('morl/MOLunarLander-v0', render_mode='rgb_array')\n"
        "steps = []\n"
        "try:\n"
        "    record_episode(env, lambda o: steps.append(o) or 0, 'out/episode.mp4', seed=0)\n"
        "except MissingExtraError as error:\n"
        "    print(len(steps)); print(error)\n"
    )
    done = _without("imageio_ffmpeg", code, tmp_path)
    assert done.returncode == 0, done.stderr
    played, message = done.stdout.splitlines()
    assert played == "0"
    assert message == (
        "writing 'out/episode.mp4' as MP4 needs the imageio-ffmpeg package, which is not "
        "installed; install the extra: pip install 'morl-lab[video]' (or write a .gif)"
    )
    assert not (tmp_path / "out").exists()
    # A GIF needs no extra.
    gif = code.replace("episode.mp4", "episode.gif")
    done = _without("imageio_ffmpeg", gif, tmp_path)
    assert done.returncode == 0 and done.stdout == "", done.stdout + done.stderr
    assert (tmp_path / "out" / "episode.gif").stat().st_size > 0


def test_a_package_that_fails_to_import_is_not_called_missing(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    from morl.extras import MissingExtraError, require

    # Installed, but a dependency of its own is gone: reinstalling the extra is not the fix
    # the message should promise without saying what failed.
    (tmp_path / "halfinstalled").mkdir()
    (tmp_path / "halfinstalled" / "__init__.py").write_text("import gone_dependency\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    with pytest.raises(MissingExtraError) as caught:
        require("halfinstalled", extra="search", purpose="the feature")
    assert str(caught.value) == (
        "the feature needs the halfinstalled package, which failed to import (No module named "
        "'gone_dependency'); install the extra: pip install 'morl-lab[search]'"
    )
