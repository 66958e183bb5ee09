"""The replay page in a real browser: headless Chromium from the system's package manager.

Skipped, saying why, only where no Chromium and driver are installed (CI installs them).
"""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np
import pytest

from ballooncomp.competition import fly_competition, load_competition
from ballooncomp.competition.report import write_outputs
from ballooncomp.viewer.browser import find_browser, headless, open_page
from ballooncomp.viewer.page import write_replay
from ballooncomp.viewer.sources import from_competition

pytestmark = pytest.mark.skipif(
    find_browser() is None,
    reason="no headless Chromium here: apt-get install chromium chromium-driver, pip install selenium",
)
EXAMPLES = Path(__file__).parents[2] / "examples" / "scenarios"


@pytest.fixture(scope="module")
def competition(tmp_path_factory):
    folder = tmp_path_factory.mktemp("cup")
    cup = {
        "name": "Browser Cup",
        "field": [
            {"name": "Planner", "pilot": "planner"},
            {"name": "Climber", "pilot": "climb-then-descend"},
            {"name": "Random", "pilot": "random"},
        ],
        "flights": [
            {"name": "JDG", "scenario": "task:jdg"},
            {"name": "Morning", "scenario": str(EXAMPLES / "sounding.yaml")},
            {"name": "Fly In", "scenario": "task:fin"},
        ],
    }
    competition, _ = load_competition(cup)
    write_outputs(fly_competition(competition), folder / "out")
    page = write_replay(from_competition(folder / "out"), folder / "replay.html")
    return folder / "out", page


@pytest.fixture(scope="module")
def browser(competition):
    with headless() as driver:
        open_page(driver, competition[1])
        yield driver


def move_slider(driver, step: int) -> None:
    driver.execute_script(
        "const s = document.getElementById('step'); s.value = arguments[0];"
        "s.dispatchEvent(new Event('input'));",
        step,
    )


def displayed(point, site):
    """A cube point as the page shows it: km and m above sea level with a site."""
    x, y, z = point
    if site is None:
        return [x, y, z]
    return [x * site["size_m"] / 1000, y * site["size_m"] / 1000,
            site["floor_m"] + z * (site["ceiling_m"] - site["floor_m"])]  # fmt: skip


def test_the_page_renders_without_console_errors(browser):
    severe = [entry for entry in browser.get_log("browser") if entry["level"] == "SEVERE"]
    assert severe == []
    assert browser.execute_script("return document.querySelectorAll('#view3d canvas').length") > 0
    # nothing was fetched: every resource the page used is the file itself or inline data
    resources = browser.execute_script(
        "return performance.getEntriesByType('resource').map(e => e.name)"
    )
    assert all(name.startswith(("file:", "data:", "blob:")) for name in resources), resources


def test_the_slider_moves_every_balloon_to_its_recorded_position(browser, competition):
    marks = json.loads((competition[0] / "marks.json").read_text())
    for number, flight in enumerate(marks["flights"]):
        browser.execute_script("window.replay.setScene(arguments[0])", number)
        scene = browser.execute_script(
            "return JSON.parse(document.getElementById('replay-data').textContent).scenes[arguments[0]]",
            number,
        )
        longest = max(len(b["track"]) for b in flight["balloons"])
        for step in sorted({0, 1, longest // 2, longest - 1, longest + 5}):
            move_slider(browser, step)
            drawn = browser.execute_script("return window.replay.drawn()")
            for balloon, shown in zip(flight["balloons"], drawn, strict=True):
                track = balloon["track"]
                expected = displayed(track[min(step, len(track) - 1)], scene["site"])
                np.testing.assert_allclose(shown, expected, atol=1e-6, err_msg=balloon["balloon"])
            rows = browser.find_elements("css selector", "#balloons tbody tr")
            assert len(rows) == len(flight["balloons"])


def test_the_scoreboard_matches_the_competitions_csv(browser, competition):
    with (competition[0] / "scoreboard.csv").open() as handle:
        rows = list(csv.DictReader(handle))
    header = [cell.text for cell in browser.find_elements("css selector", "#standings thead th")]
    assert header[:3] == ["rank", "balloon", "pilot"] and header[-1] == "total"
    shown = [
        [cell.text for cell in row.find_elements("css selector", "td")]
        for row in browser.find_elements("css selector", "#standings tbody tr")
    ]
    assert [[row[name] for name in header] for row in rows] == shown


def test_flight_scores_appear_as_each_flight_ends(browser, competition):
    marks = json.loads((competition[0] / "marks.json").read_text())
    flight = marks["flights"][0]
    browser.execute_script("window.replay.setScene(0)")
    move_slider(browser, 0)
    cells = browser.find_elements("css selector", "#flight-table tbody tr td:nth-child(3)")
    assert {cell.text for cell in cells} == {"flying"}
    move_slider(browser, max(b["steps"] for b in flight["balloons"]))
    points = {
        row.find_elements("css selector", "td")[1].text: row.find_elements("css selector", "td")[
            3
        ].text
        for row in browser.find_elements("css selector", "#flight-table tbody tr")
    }
    assert points == {b["balloon"]: f"{b['flight_points']:g}" for b in flight["balloons"]}


def test_a_screenshot_of_the_page(browser, tmp_path):
    browser.execute_script("window.replay.setScene(1)")
    move_slider(browser, 20)
    path = tmp_path / "replay.png"
    browser.save_screenshot(str(path))
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and path.stat().st_size > 20_000


def test_names_from_shared_files_are_text_not_markup(tmp_path):
    from ballooncomp.pilots.by_name import make_pilot
    from ballooncomp.report.flights import fly_one
    from ballooncomp.scenario import load_scenario
    from ballooncomp.viewer.model import Entry, replay, scene

    hostile = "<!--<script><img src=x onerror=\"document.title='owned'\"></script><b>x</b>"
    scenario = load_scenario("paper", vertical_speed=0.25)
    flight = fly_one(scenario, make_pilot("planner", scenario), 0)
    page = write_replay(
        replay(hostile, [scene("s", scenario, [Entry(hostile, flight)])]), tmp_path / "p.html"
    )
    with headless() as driver:
        open_page(driver, page)
        assert driver.execute_script("return document.title") != "owned"
        assert driver.execute_script("return document.querySelectorAll('img').length") == 0
        cell = driver.find_element("css selector", "#balloons tbody td")
        assert cell.text == hostile
        assert [e for e in driver.get_log("browser") if e["level"] == "SEVERE"] == []
