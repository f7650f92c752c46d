"""Nothing damaged is used silently: every kind of damage to a run's files is found when they
are read back, through the real command line on real tiny studies.

A study's ``morl study`` rerun moves a damaged run aside (into ``damaged/``, never deleted) and
trains it again; ``morl pareto`` and ``morl plot``, which do not train, refuse with one line
and write nothing; ``morl eval`` and ``morl render`` refuse a damaged checkpoint; a damaged
mid-run checkpoint is moved aside and its run starts from step 0. Old folders, whose records
hold fewer digests, still load.

One study is trained once for the module, and each test damages a copy of it.
"""

from __future__ import annotations

import json
import re
import shutil
import struct
import zipfile
from pathlib import Path

import pandas as pd
import pytest

from morl.cli import main
from morl.study.layout import ResultsLayout

SEEDS = range(6)
# One worker trains the runs together; the figures (slow to draw) are left to the tests of plot.
QUICK = ("--no-progress", "--workers", "1", "--no-analysis")
STUDY = """\
name: tiny
output: {output}
envs:
  - id: morl/MOLunarLander-v0
agents:
  - preset: dqn
scalarizers:
  - name: gymnasium
seeds: {seeds}
steps: 100
evaluation:
  every: 50
  episodes: 1
pareto:
  objectives: [landing, leg_first]
  reference: [-150, -1.5]
"""


def _write_study(folder: Path) -> Path:
    study = folder / "tiny.yaml"
    study.write_text(STUDY.format(output=folder / "results", seeds=list(SEEDS)))
    return study


@pytest.fixture(scope="module")
def trained(tmp_path_factory) -> Path:
    """A finished tiny study (six runs, one per seed); tests copy it, never change it."""
    folder = tmp_path_factory.mktemp("trained")
    assert main(["study", str(_write_study(folder)), *QUICK]) == 0
    return folder / "results" / "tiny"


class Copy:
    """A test's own copy of the trained study: its study file, results and run ids by seed."""

    def __init__(self, trained: Path, folder: Path) -> None:
        self.study = _write_study(folder)
        self.root = folder / "results" / "tiny"
        shutil.copytree(trained, self.root)
        self.layout = ResultsLayout(self.root)
        self.ids = {
            json.loads((run / "config.json").read_text())["seed"]: run.name
            for run in sorted(self.layout.runs.iterdir())
        }

    def run(self, seed: int) -> Path:
        return self.layout.run_dir(self.ids[seed])

    def files(self) -> dict[str, bytes]:
        """Every file of the results folder, to show that a refused command wrote nothing."""
        return {
            str(path.relative_to(self.root)): path.read_bytes()
            for path in sorted(self.root.rglob("*"))
            if path.is_file()
        }


@pytest.fixture
def study(trained, tmp_path) -> Copy:
    return Copy(trained, tmp_path)


def _edit_final_evaluation(run: Path) -> None:
    path = run / "final_evaluation.json"
    final = json.loads(path.read_text())
    final["mean"][0] = 999.0
    path.write_text(json.dumps(final))


def _truncate_evaluations_mid_row(run: Path) -> None:
    path = run / "evaluations.csv"
    text = path.read_text()
    last_row = text.rstrip("\n").rfind("\n") + 1
    path.write_text(text[: last_row + (len(text) - last_row) // 2])


def _flip_checkpoint_bytes(run: Path) -> None:
    # 2000 bytes in the middle of the largest tensor: torch reads tensor bytes unchecked, so
    # this checkpoint still opens and evaluates (bytes flipped in its zip records do not).
    path = run / "checkpoint.pt"
    data = bytearray(path.read_bytes())
    with zipfile.ZipFile(path) as archive:
        entry = max(archive.infolist(), key=lambda info: info.file_size)
    name_length, extra_length = struct.unpack_from("<HH", data, entry.header_offset + 26)
    start = entry.header_offset + 30 + name_length + extra_length + entry.file_size // 2 - 1000
    data[start : start + 2000] = bytes(b ^ 0xFF for b in data[start : start + 2000])
    path.write_bytes(bytes(data))


def _truncate_final_evaluation(run: Path) -> None:
    path = run / "final_evaluation.json"
    text = path.read_text()
    path.write_text(text[: len(text) // 2])


def _garble_done_marker(run: Path) -> None:
    (run / "done.json").write_bytes(b"\x00\xffnot json{")


def _delete_episodes(run: Path) -> None:
    (run / "episodes.csv").unlink()


# Each kind of damage, the seed of the run it is done to, and the file it names.
DAMAGE = {
    "edited final_evaluation.json": (_edit_final_evaluation, 0, "final_evaluation.json"),
    "evaluations.csv cut mid-row": (_truncate_evaluations_mid_row, 1, "evaluations.csv"),
    "2000 checkpoint bytes flipped": (_flip_checkpoint_bytes, 2, "checkpoint.pt"),
    "truncated final_evaluation.json": (_truncate_final_evaluation, 3, "final_evaluation.json"),
    "garbage done.json": (_garble_done_marker, 4, "done.json"),
    "deleted episodes.csv": (_delete_episodes, 5, "episodes.csv"),
}
READ_ONLY = {name: case for name, case in DAMAGE.items() if case[2] != "checkpoint.pt"}


def _one_line(text: str) -> str:
    lines = text.strip().splitlines()
    assert len(lines) == 1, text
    assert "Traceback" not in text
    return lines[0]


@pytest.mark.parametrize("command", ["pareto", "plot"])
@pytest.mark.parametrize("damage", READ_ONLY.values(), ids=READ_ONLY)
def test_analysis_refuses_a_damaged_run_in_one_line_and_writes_nothing(
    study, capsys, command, damage
):
    spoil, seed, name = damage
    spoil(study.run(seed))
    before = study.files()
    capsys.readouterr()

    assert main([command, str(study.root)]) == 2

    line = _one_line(capsys.readouterr().err)
    assert line.startswith(f"morl {command}: run {study.ids[seed]} is damaged: ")
    assert f"{study.run(seed) / name} " in line
    assert "rerun `morl study FILE`" in line
    assert study.files() == before


def test_study_rerun_moves_each_damaged_run_aside_and_trains_it_again(study, capsys):
    kept = {}
    for spoil, seed, _ in DAMAGE.values():
        spoil(study.run(seed))
        kept[seed] = {p.name: p.read_bytes() for p in study.run(seed).iterdir()}
    capsys.readouterr()

    assert main(["study", str(study.study), *QUICK]) == 0

    out = capsys.readouterr().out
    assert f"tiny: {len(SEEDS)} runs, 0 already done, {len(SEEDS)} to run" in out
    for _, seed, name in DAMAGE.values():
        run_id = study.ids[seed]
        (line,) = [line for line in out.splitlines() if line.startswith(f"run {run_id} ")]
        moved = re.search(r"moved to (\S+),", line)
        assert f"is damaged: {name} " in line and moved, line
        # The damaged files are kept as they were, and the run is finished afresh.
        aside = Path(moved.group(1))
        assert aside.parent == study.root / "damaged"
        assert {p.name: p.read_bytes() for p in aside.iterdir()} == kept[seed]
        assert study.layout.is_done(run_id) and study.layout.damage(run_id) is None
    assert main(["pareto", str(study.root)]) == 0
    pareto = pd.read_csv(study.root / "pareto.csv")
    assert (pareto["mean_landing"] < 999).all()


@pytest.mark.parametrize("command", ["eval", "render"])
def test_a_study_runs_flipped_checkpoint_is_refused_by_eval_and_render(
    study, capsys, tmp_path, command
):
    run = study.run(2)
    _flip_checkpoint_bytes(run)
    animation = tmp_path / "lander.gif"
    capsys.readouterr()

    argv = [command, str(run)] + (["--out", str(animation)] if command == "render" else [])
    assert main(argv) == 2

    line = _one_line(capsys.readouterr().err)
    assert line.startswith(f"morl {command}: checkpoint {run / 'checkpoint.pt'} is damaged: ")
    assert "done.json" in line
    assert not animation.exists()


def test_a_train_out_checkpoint_is_checked_against_run_json(tmp_path, capsys):
    out = tmp_path / "run"
    train = ["train", "--env", "morl/MOLunarLander-v0", "--out", str(out), "--no-progress"]
    train += ["--eval-every", "30", "--eval-episodes", "1"]
    assert main([*train, "--steps", "60"]) == 0
    assert main([*train, "--steps", "120", "--resume"]) == 0
    run = json.loads((out / "run.json").read_text())
    digests = run["sha256"]["checkpoint.pt"]
    # run.json names each new checkpoint before it is written, beside the one it replaces:
    # a kill between the two writes leaves that one, which must still be accepted.
    run["sha256"]["checkpoint.pt"] = ["0" * 64, *digests]
    (out / "run.json").write_text(json.dumps(run))
    assert main(["eval", str(out), "--episodes", "1"]) == 0

    _flip_checkpoint_bytes(out)
    capsys.readouterr()
    assert main(["eval", str(out), "--episodes", "1"]) == 2
    line = _one_line(capsys.readouterr().err)
    assert f"checkpoint {out / 'checkpoint.pt'} is damaged" in line and "run.json" in line
    assert main([*train, "--steps", "180", "--resume"]) == 2
    assert "is damaged" in _one_line(capsys.readouterr().err)


def test_a_damaged_partial_checkpoint_is_set_aside_and_its_run_restarts(study, capsys):
    # Two runs killed midway, as their partial folders (morl train --out folders) leave them;
    # the second was written before run.json recorded the checkpoint's digest.
    partial = {}
    for seed in (0, 1):
        run_id = study.ids[seed]
        folder = study.layout.partial_dir(run_id)
        shutil.copytree(study.run(seed), folder, ignore=shutil.ignore_patterns("done.json"))
        shutil.rmtree(study.run(seed))
        (folder / "checkpoint.pt").write_bytes(b"PK\x03\x04 not a checkpoint" * 50)
        partial[run_id] = folder
    old = partial[study.ids[1]] / "run.json"
    record = json.loads(old.read_text())
    record.pop("sha256", None)  # absent before digests were recorded there
    old.write_text(json.dumps(record))
    capsys.readouterr()

    assert main(["study", str(study.study), *QUICK]) == 0

    out = capsys.readouterr().out
    for run_id, folder in partial.items():
        (line,) = [line for line in out.splitlines() if line.startswith(f"warning: run {run_id}")]
        assert f"mid-run checkpoint {folder / 'checkpoint.pt'} " in line
        assert line.endswith("and the run restarts from step 0"), line
        (aside,) = (study.root / "damaged").glob(f"{run_id}-partial-*")
        assert (aside / "checkpoint.pt").read_bytes().startswith(b"PK\x03\x04 not")
        assert study.layout.is_done(run_id) and not folder.exists()
    assert "tiny: 6/6 runs done, 0 failed" in out


def test_results_written_before_digests_were_checked_still_load(study, capsys):
    # An older run's records: run.json without the checkpoint's digest, and a done.json
    # that lists fewer files. What they do list is checked.
    run = study.run(0)
    record = json.loads((run / "run.json").read_text())
    record.pop("sha256", None)  # absent before digests were recorded there
    (run / "run.json").write_text(json.dumps(record))
    marker = json.loads((run / "done.json").read_text())
    marker["sha256"] = {"final_evaluation.json": marker["sha256"]["final_evaluation.json"]}
    (run / "done.json").write_text(json.dumps(marker))

    assert main(["pareto", str(study.root)]) == 0
    assert main(["eval", str(run), "--episodes", "1"]) == 0
    capsys.readouterr()
    assert main(["study", str(study.study), "--no-progress", "--no-analysis"]) == 0
    assert "6 runs, 6 already done, 0 to run" in capsys.readouterr().out
