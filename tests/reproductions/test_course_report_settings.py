"""The course report's settings in paper_figs/course_report.py are the report's
(``../shared/seeds/003_*.txt``): each cited line holds the value, each option resolves to it,
the study files validate and cover the report's episode counts, and every verdict is computed
from the numbers."""

from __future__ import annotations

import math
import re
import sys

import pytest
from repo_paths import REPO

from morl.study.validate import load_study_text

ROOT = REPO
sys.path.insert(0, str(ROOT / "paper_figs"))
import course_report  # noqa: E402  (paper_figs is a folder of scripts, not a package)
import report  # noqa: E402

SEED = ROOT.parent / "shared" / "seeds" / "003_8e90f2bd4822ecd8.txt"
needs_seed = pytest.mark.skipif(not SEED.is_file(), reason="the seed text is not beside the repo")


def seed_lines(cited: str) -> list[str]:
    """The seed text's lines that ``003:249, 268`` or ``003:104-108`` cite."""
    text = SEED.read_text().splitlines()
    numbers: list[int] = []
    for part in cited.removeprefix("003:").split(","):
        first, _, last = part.strip().partition("-")
        numbers += range(int(first), int(last or first) + 1)
    return [text[n - 1] for n in numbers]


def forms(value) -> list[str]:
    """How the seed may write ``value``: 5e-4, 9.774e-05, 0.90, 8 layers of 90, 1024,512."""
    if isinstance(value, bool):
        return ["Yes"] if value else ["No", "NO", "None"]
    if isinstance(value, tuple):
        if len(set(value)) == 1:
            return [f"{len(value):02d}\t{value[0]}", f"{len(value)}\t{value[0]}"]
        return [",".join(map(str, value))]
    if isinstance(value, float):
        mantissa, exponent = f"{value:e}".split("e")
        short = f"{mantissa.rstrip('0').rstrip('.')}e{int(exponent)}"  # 4.8e-4
        return [f"{value:g}", f"{value:.2f}", short]
    return [str(value), f"{value:.0e}".replace("e+0", "e")]  # 100000 as int(1e5)


def normalised(text: str) -> str:
    return re.sub(r"e-0(\d)", r"e-\1", text)


@needs_seed
@pytest.mark.parametrize("row", course_report.SETTINGS, ids=lambda row: row[0])
def test_each_setting_is_on_the_line_it_cites(row):
    name, value, cited, _ = row
    lines = " | ".join(normalised(line) for line in seed_lines(cited))
    if name.startswith(("Actor-critic network", "Actor-critic loss")):
        # Code, not a table: the network's ReLU and two heads, the loss's two terms.
        assert "relu" in lines or "loss_total = loss_a + loss_c" in lines, lines
        return
    assert any(normalised(form) in lines for form in forms(value)), (name, value, lines)


@pytest.mark.parametrize("row", course_report.SETTINGS, ids=lambda row: row[0])
def test_our_setting_resolves_to_the_reports(row):
    name, value, _, where = row
    ours = course_report.ours(where)
    if isinstance(value, float):
        assert math.isclose(ours, value, rel_tol=1e-12), (name, ours)
    elif isinstance(value, tuple):
        assert tuple(ours) == value, (name, ours)
    else:
        assert ours == value, (name, ours)


@needs_seed
def test_each_published_number_is_on_its_line():
    for item in course_report.ENTRIES:
        published = item.published
        for key in ("episodes_to_solve", "average_reward"):
            if key in published:
                line = " ".join(seed_lines(published["line"]))
                assert re.search(rf"(?<![\d.]){published[key]}(?![\d.])", line), (item, line)
        if "text_says" in published:
            assert str(published["text_says"]) in " ".join(seed_lines("003:284"))


@needs_seed
def test_the_acrobot_tutorial_row_is_a_copy_of_cartpoles():
    cartpole, acrobot = seed_lines("003:249, 268")
    assert cartpole.split("\t")[1:] == acrobot.split("\t")[1:]
    assert cartpole.split("\t")[-1] == "685"
    tuned, text = seed_lines("003:269, 284")
    assert tuned.split("\t")[-1] == "150" and "154 episodes" in text


@pytest.mark.parametrize("budget", [course_report.FULL, course_report.QUICK], ids=["full", "quick"])
def test_every_study_validates_and_covers_the_reports_episodes(budget):
    for name, (entries, own) in course_report.studies(budget).items():
        load_study_text(course_report.study_text(name, entries, own))
        for item in entries:
            steps = course_report.entry_steps(item, own)
            if item.episodes is not None and not budget.quick:
                # Every episode can last the env's whole time limit, and still be read.
                limit = item.limit or course_report.registered_limit(item.env)
                assert steps >= item.episodes * limit, (name, item.label)


def test_the_existing_rows_keep_their_settings_and_study_names():
    # Study runs are cached by id: the rows that were there before keep their study.
    names = course_report.studies(course_report.FULL)
    assert {"course-cartpolev1", "course-acrobotv1", "course-mountaincarv0"} <= set(names)
    tuned = course_report.entry("tuned", "CartPole-v1")
    assert course_report.study_name(tuned, "") == "course-cartpolev1"


def _row(setting: str, env: str, study: str, **values) -> dict:
    row = {
        "setting": setting,
        "env": env,
        "study": study,
        "return_spread": {"median": values.get("spread", 0.0)},
        "mean_curve_solved": values.get("solved", False),
        "episodes_to_solve_mean_curve": 300.0,
        "report_episodes": 1800,
        "last_window_mean": {"median": values.get("last", -200.0)},
        "episodes_covered": [values.get("episodes", 1800)],
    }
    return row


@pytest.mark.parametrize("flip", [False, True])
def test_the_claims_are_computed_from_the_numbers(flip):
    spreads = {"one-step": 30.0, "n-step": 20.0, "full-return": 10.0}
    if flip:
        spreads["one-step"], spreads["full-return"] = 10.0, 30.0
    rows = [
        _row(f"report-{name}", env, "ac", spread=spread, last=-200.0 if not flip else -150.0)
        for env in ("CartPole-v1", "Acrobot-v1", "MountainCar-v0")
        for name, spread in spreads.items()
    ]
    rows += [
        _row("report-setting-1", "Acrobot-v1", "ac", solved=not flip),
        _row("report-setting-2", "Acrobot-v1", "ac"),
        _row("tutorial", "MountainCar-v0 (500 steps)", "table", last=-300.0),
        _row(
            "tutorial", "morl/MountainCarDiscretised-v0", "table", last=-400.0 if flip else -150.0
        ),
    ]
    claims = course_report.claims(rows, {})
    holds = {claim: result["holds"] for claim, result in claims.items()}
    for env in ("CartPole-v1", "Acrobot-v1", "MountainCar-v0"):
        assert holds[f"one-step > n-step > full return in variance, {env}"] is (not flip)
    assert holds["only 1 of the 3 Acrobot settings converges"] is (not flip)
    assert holds["MountainCar stays at -200 with all three actor-critic variants"] is (not flip)
    assert holds["discretising the state helps MountainCar (the tutorial setting)"] is (not flip)
    # The PER rows have not run: no verdict, and the report says so.
    assert holds["PER does better than plain DQN on MountainCar (continuous state)"] is None
    numbers = {
        "budget": "published budget: 3 seeds x 300,000 steps",
        "long_seeds": 1,
        "wall_seconds": None,
        "runs": {"finished": 1, "planned": 2},
        "pending": ["tutorial-per on MountainCar-v0 (500 steps)"],
        "rows": [],
        "claims": claims,
        "differences": ["a difference"],
        "settings": [],
    }
    text = "\n".join(report.course_section(numbers, "course_report"))
    assert "not measured yet" in text and "**Partial: 1 of 2 runs finished**" in text
    assert ("| **no** |" in text) is flip
