"""paper_figs/REPORT.md recomputed from the run files kept in git (paper_figs/out/kept/): every
number each script wrote for the published budgets, and the report's whole text, come out the
same from those files alone. Only each script's own wall clock (its last call's) is taken from
its numbers file, since no run file records it."""

from __future__ import annotations

import json
import sys

import pytest
from repo_paths import PAPER_FIGS

sys.path.insert(0, str(PAPER_FIGS))

import cleanrl  # noqa: E402  (paper_figs is a folder of scripts, not a package)
import cleanrl_ddpg  # noqa: E402
import common  # noqa: E402
import course_report  # noqa: E402
import report  # noqa: E402
import settings  # noqa: E402
import thesis  # noqa: E402
import thesis_ablation  # noqa: E402
import tutorial  # noqa: E402

SCRIPTS = {
    "thesis": thesis,
    "thesis_ablation": thesis_ablation,
    "tutorial": tutorial,
    "course_report": course_report,
    "cleanrl": cleanrl,
    "cleanrl_ddpg": cleanrl_ddpg,
}


def plain(value):
    """``value`` as the numbers files hold it (JSON, floats for numpy scalars)."""
    return json.loads(json.dumps(value, default=float))


@pytest.fixture(scope="module")
def recomputed() -> dict[str, dict]:
    written = report.load_numbers()
    numbers = {}
    for name, script in SCRIPTS.items():
        values = plain(script.report_numbers(common.kept))
        values["wall_seconds"] = written[name]["wall_seconds"]  # the script call's own clock
        numbers[name] = values
    return numbers


@pytest.mark.parametrize("name", SCRIPTS)
def test_each_scripts_numbers_come_from_the_kept_run_files(name, recomputed):
    written = report.load_numbers()[name]
    assert recomputed[name] == written


def test_the_whole_report_is_recomputed_from_the_kept_run_files(recomputed):
    text = report.render(recomputed, report.load_context())
    assert text == (PAPER_FIGS / "REPORT.md").read_text()


def test_kept_runs_are_the_published_budgets_and_hold_no_checkpoints():
    for study in common.KEPT.iterdir():
        assert not study.name.endswith("-quick"), study
        for run in (study / "runs").iterdir():
            names = {path.name for path in run.iterdir()}
            assert names <= set(common.KEPT_FILES), (run, names - set(common.KEPT_FILES))
            assert {"run.json", "episodes.csv", "final_evaluation.json"} <= names


# The course report's rows are course_report.SETTINGS, held to the seed by
# tests/reproductions/test_course_report_settings.py.
ROWS = [*settings.THESIS, *settings.TUTORIAL, *settings.CLEANRL]


@pytest.mark.parametrize("row", ROWS, ids=lambda row: row.name)
def test_a_setting_without_a_noted_difference_is_the_seed_documents(row):
    if not row.differs:
        assert row.matches(), f"{row.name}: ours {row.ours()!r}, published {row.published!r}"
    else:
        assert row.differs.strip()  # a difference says how and why


def test_the_ablation_reverts_every_setting_in_which_the_thesis_presets_differ():
    # All reversals that apply to a thesis preset, put back together, give the earlier preset:
    # BasicDQN was DQN without a target network, DQN the family's defaults, PDQN Schaul et
    # al.'s PER (now per_dqn). So each reversal alone covers one difference, and none is left.
    from morl.agents.dqn.config import DQNConfig
    from morl.agents.registry import make_config

    earlier = {
        "basic_dqn": DQNConfig().with_overrides({"use_target_network": False}),
        "dqn": DQNConfig(),
        "pdqn": make_config("per_dqn"),
    }
    for agent, config in earlier.items():
        reverts = [r for r in thesis_ablation.REVERTS.values() if r.applies_to(agent)]
        assert reverts, agent
        overrides = {key: value for r in reverts for key, value in r.overrides.items()}
        assert make_config(agent, overrides).to_dict() == config.to_dict(), agent
        for revert in reverts:  # and each one changes something on its own
            assert make_config(agent, revert.overrides).to_dict() != make_config(agent).to_dict()
