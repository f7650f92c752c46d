"""The study's explorer page (morl.explorer) in a real browser, and ``morl explore``.

The browser test opens explorer.html of a reduced-budget quickstart study (its grid, a few
hundred steps) in Debian's headless Chromium, driven by Playwright's Python API; Playwright
downloads no browser of its own here. Where no Chromium is installed the browser tests skip and
say so (``make test`` installs it where it can).
"""

from __future__ import annotations

import base64
import re
import shutil
import webbrowser
from pathlib import Path

import pandas as pd
import pytest
import yaml
from repo_paths import REPO

from morl.cli import main
from morl.explorer import ANIMATIONS_FOLDER, EXPLORER_FILE

CHROMIUM = shutil.which("chromium") or "/usr/bin/chromium"
CHROMIUM_ARGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--no-first-run",
]
GIF_URI = "data:image/gif;base64,"


def _reduced_quickstart(output: Path) -> dict:
    study = yaml.safe_load((REPO / "studies" / "quickstart.yaml").read_text())
    # The same grid (4 scalarizer settings x 3 seeds); a few hundred steps, so seconds.
    study.update(output=str(output), steps=300, evaluation={"every": 150, "episodes": 2})
    return study


@pytest.fixture(scope="module")
def quickstart(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The results folder of the reduced quickstart study, analysis and explorer included."""
    folder = tmp_path_factory.mktemp("explorer")
    study = _reduced_quickstart(folder / "results")
    path = folder / "quickstart.yaml"
    path.write_text(yaml.safe_dump(study))
    assert main(["study", str(path), "--no-progress"]) == 0
    return folder / "results" / study["name"]


@pytest.fixture(scope="module")
def chromium() -> str:
    """Debian's Chromium, or a skip that says why. Module-scoped, as the study is, so that a
    test asking for it first skips before the study runs."""
    pytest.importorskip("playwright.sync_api", reason="Playwright is not installed (dev extra)")
    if not Path(CHROMIUM).is_file():
        pytest.skip(f"no Chromium at {CHROMIUM} (make browser installs Debian's chromium)")
    return CHROMIUM


# Pixel positions (page coordinates) of every run's point on the front, with its run id.
_RUN_POINTS = """() => {
  const gd = document.getElementById("front"), layout = gd._fullLayout;
  const box = gd.getBoundingClientRect(), points = [];
  gd.data.forEach(trace => {
    if (trace.meta !== "runs") return;
    trace.x.forEach((x, k) => points.push({
      id: trace.customdata[k][0],
      px: box.left + layout.xaxis._offset + layout.xaxis.l2p(x),
      py: box.top + layout.yaxis._offset + layout.yaxis.l2p(trace.y[k]),
    }));
  });
  return points;
}"""


def test_the_explorer_draws_the_front_and_a_click_shows_the_run(
    chromium: str, quickstart: Path
) -> None:
    from playwright.sync_api import sync_playwright

    page_file = quickstart / EXPLORER_FILE
    text = page_file.read_text()
    # Self-contained: no element loads a script, style or image from elsewhere.
    external = re.findall(r"<(?:script|link|img|iframe)\b[^>]*\b(?:src|href)\s*=", text)
    assert external == []
    configurations = len(pd.read_csv(quickstart / "pareto_means.csv"))
    assert configurations == 4  # the quickstart's grid: 4 scalarizer settings
    run_ids = {p.name for p in (quickstart / "runs").iterdir()}
    with sync_playwright() as playwright:
        browser = playwright.chromium.launch(executable_path=chromium, args=CHROMIUM_ARGS)
        try:
            page = browser.new_page(viewport={"width": 1400, "height": 1000})
            requests: list[str] = []
            page.on("request", lambda request: requests.append(request.url))
            errors: list[str] = []
            page.on("pageerror", lambda error: errors.append(str(error)))
            page.goto(page_file.resolve().as_uri())
            page.wait_for_selector("body[data-ready=yes]", timeout=30_000)

            # One point per configuration in the means trace: in its data, and drawn in SVG.
            means = page.evaluate(
                "() => document.getElementById('front').data.findIndex(t => t.meta === 'means')"
            )
            assert (
                page.evaluate(f"() => document.getElementById('front').data[{means}].x.length")
                == configurations
            )
            drawn = page.locator("#front .scatterlayer .trace").nth(means).locator("path.point")
            assert drawn.count() == configurations

            # Shaping against fuel tells the untrained runs apart better than the Pareto pair.
            page.select_option("#x-objective", "shaping")
            page.select_option("#y-objective", "fuel")
            points = page.evaluate(_RUN_POINTS)
            assert {p["id"] for p in points} == run_ids
            target = points[0]
            page.mouse.move(target["px"], target["py"])
            hover = page.locator("#front .hoverlayer .hovertext")
            hover.first.wait_for(timeout=5_000)
            label = hover.first.text_content() or ""
            shown = re.search(r"run ([0-9a-f]{12})", label)
            assert shown, label
            # Runs with the same seed can share a point at this budget: the label names one
            # of the runs drawn there.
            here = {
                p["id"]
                for p in points
                if abs(p["px"] - target["px"]) < 3 and abs(p["py"] - target["py"]) < 3
            }
            assert shown.group(1) in here

            page.mouse.click(target["px"], target["py"])
            page.wait_for_function(
                f"() => (document.getElementById('animation').src || '').startsWith('{GIF_URI}')",
                timeout=5_000,
            )
            assert page.inner_text("#run-title") == f"Run {shown.group(1)}"
            source = page.get_attribute("#animation", "src") or ""
            gif = (quickstart / ANIMATIONS_FOLDER / f"{shown.group(1)}.gif").read_bytes()
            assert base64.b64decode(source.removeprefix(GIF_URI)) == gif
            assert page.locator("#curve .scatterlayer .trace").count() >= 1  # learning curve
            assert errors == []
            assert [url for url in requests if not url.startswith(("file:", "data:"))] == []
        finally:
            browser.close()


def test_no_videos_leaves_the_animations_out(quickstart: Path, tmp_path: Path) -> None:
    # The same finished runs in a second folder: the study redoes only the analysis there.
    shutil.copytree(quickstart, tmp_path / "results" / quickstart.name)
    study = _reduced_quickstart(tmp_path / "results")
    path = tmp_path / "quickstart.yaml"
    path.write_text(yaml.safe_dump(study))
    assert main(["study", str(path), "--no-progress", "--no-videos"]) == 0
    with_videos = (quickstart / EXPLORER_FILE).read_text()
    without = (tmp_path / "results" / quickstart.name / EXPLORER_FILE).read_text()
    assert with_videos.count(GIF_URI.removesuffix(",")) == 1  # the page's own script
    assert '"gif":"R0lGOD' in with_videos  # base64 of "GIF8"
    assert '"gif":"R0lGOD' not in without
    assert '"gif":null' in without
    assert len(without) < len(with_videos)


def test_morl_explore_prints_the_path_where_there_is_no_browser(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    (tmp_path / EXPLORER_FILE).write_text("<html></html>")
    opened: list[str] = []

    def no_browser(url: str) -> bool:
        opened.append(url)
        return False

    monkeypatch.setattr(webbrowser, "open", no_browser)
    assert main(["explore", str(tmp_path)]) == 0
    assert opened == [(tmp_path / EXPLORER_FILE).resolve().as_uri()]
    assert capsys.readouterr().out == f"{tmp_path / EXPLORER_FILE}\n"

    monkeypatch.setattr(webbrowser, "open", lambda url: True)
    assert main(["explore", str(tmp_path)]) == 0
    assert capsys.readouterr().out == f"opened {tmp_path / EXPLORER_FILE} in the web browser\n"


def test_morl_explore_without_a_page_is_one_line(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    monkeypatch.setattr(webbrowser, "open", lambda url: pytest.fail("opened a browser"))
    assert main(["explore", str(tmp_path)]) == 2
    captured = capsys.readouterr()
    assert captured.out == ""
    lines = captured.err.splitlines()
    assert len(lines) == 1, lines
    assert lines[0].startswith(f"morl explore: {tmp_path / EXPLORER_FILE}: ")
    assert "morl study FILE" in lines[0] and f"morl plot {tmp_path}" in lines[0]


def test_a_mujoco_env_without_a_display_is_not_drawn_and_says_why(monkeypatch):
    # Gymnasium registers its MuJoCo ids whether or not mujoco is installed.
    from morl.explorer import headless_render_problem

    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("MUJOCO_GL", raising=False)
    assert "MUJOCO_GL=egl" in headless_render_problem("HalfCheetah-v4")
    monkeypatch.setenv("MUJOCO_GL", "egl")
    assert headless_render_problem("HalfCheetah-v4") is None
    assert headless_render_problem("CartPole-v1") is None
    assert headless_render_problem("not-an-env") is None
