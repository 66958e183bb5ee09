"""The replay's data and the replay command, without a browser."""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from ballooncomp.cli import app
from ballooncomp.scenario import load_scenario
from ballooncomp.viewer.model import marks_of
from ballooncomp.viewer.sources import from_scenario

EXAMPLES = Path(__file__).parents[2] / "examples" / "scenarios"


def run(*args: str):
    return CliRunner().invoke(app, list(args), env={"COLUMNS": "200"})


def page_data(path: Path) -> dict:
    text = path.read_text()
    found = re.search(
        r'<script type="application/json" id="replay-data">(.*?)</script>', text, re.S
    )
    return json.loads(found.group(1))


def test_marks_and_declarations_are_found_by_their_shape():
    record = {
        "declared": {"step": 3, "candidate": 1, "point": [0.4, 0.5, 0.0]},
        "marks": [[10, 0.1, 0.2, 0.0], [12, 0.3, 0.4, 0.0]],
        "other": {"nothing": 1},
    }
    found = marks_of(record)
    assert found == [
        {"label": "declared", "step": 3, "point": [0.4, 0.5, 0.0]},
        {"label": "marks 1", "step": 10, "point": [0.1, 0.2, 0.0]},
        {"label": "marks 2", "step": 12, "point": [0.3, 0.4, 0.0]},
    ]
    assert marks_of({}) == [] and marks_of([[1, 2]]) == []


def test_a_scene_holds_each_balloons_track_and_the_wind_it_felt():
    scenario = load_scenario("paper", vertical_speed=0.25)
    data = from_scenario(scenario, ["planner", "hover"], None, None, seed=0)
    (scene,) = data["scenes"]
    planner, hover = scene["balloons"]
    assert planner["track"][0] == [0.5, 0.5, 0.0] and planner["success"] and planner["end"] == 6
    # the paper's wind: 0.01 towards +x below z = 0.25, 0.05 towards −x above
    assert planner["felt"][0] == [0.01, 0.0]
    assert planner["felt"][3] == [-0.05, 0.0]  # at z = 0.75
    assert len(planner["felt"]) == len(planner["track"])
    assert scene["wind_steps"] == [0] and len(scene["winds"][0]) == 12  # a constant wind
    assert scene["goals"] == [[0.4, 0.5, 0.0]] and scene["radii"] == [0.03]
    assert scene["site"] is None and hover["outcome"] == "left_cube"  # hovering sinks out


def test_a_changing_wind_is_kept_for_every_step():
    scenario = load_scenario(EXAMPLES / "changing.json")
    (scene,) = from_scenario(scenario, ["hover"], None, None, seed=0)["scenes"]
    assert scene["wind_steps"] == list(range(scene["steps"] + 1))
    assert scene["winds"][0] != scene["winds"][-1]


def test_replay_writes_one_self_contained_page(tmp_path):
    page = tmp_path / "r.html"
    result = run(
        "replay", str(EXAMPLES / "sounding.yaml"), "--pilot", "planner", "--out", str(page)
    )
    assert result.exit_code == 0, result.output
    text = page.read_text()
    assert not re.search(r"<script[^>]+src=", text)  # every script inlined
    from ballooncomp.viewer.page import plotly_js

    ours = text.replace(plotly_js(), "")  # the page but the library (its own strings name URLs)
    assert not re.search(r"""(href|src)=["']?https?://""", ours)  # nothing fetched
    data = page_data(page)
    (scene,) = data["scenes"]
    assert scene["site"]["size_m"] == 10_000 and scene["balloons"][0]["result_text"].endswith("m)")


def test_replay_of_a_damaged_competition_is_one_message(tmp_path):
    folder = tmp_path / "cup"
    folder.mkdir()
    (folder / "marks.json").write_text('{"competition": "x", "flights": [{"name": 1}]}')
    result = run("replay", str(folder), "--out", str(tmp_path / "r.html"))
    assert result.exit_code == 2 and "marks.json" in result.output
    assert "flights[0].scenario" in result.output or "flights.0.scenario" in result.output
    assert not (tmp_path / "r.html").exists()
    (folder / "marks.json").write_text("not json")
    result = run("replay", str(folder), "--out", str(tmp_path / "r.html"))
    assert result.exit_code == 2 and "not valid JSON" in result.output


def test_replay_refuses_what_it_cannot_fly(tmp_path):
    result = run("replay", "paper", "--pilot", "nobody", "--out", str(tmp_path / "r.html"))
    assert result.exit_code == 2 and "unknown pilot 'nobody'" in result.output
    result = run("replay", str(tmp_path / "nothing"), "--out", str(tmp_path / "r.html"))
    assert result.exit_code == 2 and "no scenario file" in result.output
    assert not list(tmp_path.iterdir())


def test_tracks_are_rounded_but_faithful():
    scenario = load_scenario(EXAMPLES / "sounding.yaml")
    (scene,) = from_scenario(scenario, ["planner"], None, None, seed=0)["scenes"]
    from ballooncomp.pilots.by_name import make_pilot
    from ballooncomp.report.flights import fly_one

    flight = fly_one(scenario, make_pilot("planner", scenario), 0)
    np.testing.assert_allclose(scene["balloons"][0]["track"], flight.positions, atol=1e-6)


@pytest.mark.parametrize("bad", ["plotly"])
def test_the_page_needs_plotly_or_says_which_extra(monkeypatch, tmp_path, bad):
    import builtins

    real = builtins.__import__

    def blocked(name, *args, **kwargs):
        if name.startswith(bad):
            raise ImportError(name)
        return real(name, *args, **kwargs)

    monkeypatch.setattr(builtins, "__import__", blocked)
    result = run("replay", "paper", "--out", str(tmp_path / "r.html"))
    assert result.exit_code == 2 and "pip install 'ballooncomp[viewer]'" in result.output


def sounding_cup(tmp_path: Path) -> Path:
    from ballooncomp.competition import fly_competition, load_competition
    from ballooncomp.competition.report import write_outputs

    cup = {
        "name": "Sounding Cup",
        "field": [{"name": "Planner", "pilot": "planner"}, {"name": "Hover", "pilot": "hover"}],
        "flights": [
            {"name": "Morning", "scenario": str(EXAMPLES / "sounding.yaml")},
            {"name": "Three", "scenario": "task:sequence"},
        ],
    }
    competition, _ = load_competition(cup)
    write_outputs(fly_competition(competition), tmp_path / "out", figures=False)
    return tmp_path / "out"


def test_a_competitions_wind_files_travel_with_it(tmp_path):
    import shutil

    folder = sounding_cup(tmp_path)
    marks = json.loads((folder / "marks.json").read_text())
    wind = marks["flights"][0]["scenario"]["wind"]
    assert wind["file"].startswith("winds/example-sounding-") and (folder / wind["file"]).is_file()
    moved = shutil.copytree(folder, tmp_path / "elsewhere" / "cup")  # shared: another place
    shutil.rmtree(folder)
    result = run("replay", str(moved), "--out", str(tmp_path / "r.html"))
    assert result.exit_code == 0, result.output
    scenes = page_data(tmp_path / "r.html")["scenes"]
    assert scenes[0]["site"]["size_m"] == 10_000
    # a multi-task flight's results in each part's own unit (XDT's distance in cube units)
    assert scenes[1]["table"]["rows"][0][2].count(",") == 2


def test_a_shared_scenario_may_not_read_outside_its_folder(tmp_path):
    folder = sounding_cup(tmp_path)
    marks = json.loads((folder / "marks.json").read_text())
    marks["flights"][0]["scenario"]["wind"]["file"] = "/etc/passwd"
    (folder / "marks.json").write_text(json.dumps(marks))
    result = run("replay", str(folder), "--out", str(tmp_path / "r.html"))
    assert (
        result.exit_code == 2 and "lies outside the folder this scenario came with" in result.output
    )
    assert "root:" not in result.output


def test_damaged_marks_records_are_left_out(tmp_path):
    folder = sounding_cup(tmp_path)
    marks = json.loads((folder / "marks.json").read_text())
    marks["flights"][0]["balloons"][0]["task"] = {
        "declared": {"step": "soon", "point": [0.1, 0.2, 0.3]},
        "other": {"point": 5, "step": 1},
        "marks": [["a", 0.1, 0.2, 0.3], [4, 0.1, 0.2, 0.3]],
    }
    (folder / "marks.json").write_text(json.dumps(marks))
    result = run("replay", str(folder), "--out", str(tmp_path / "r.html"))
    assert result.exit_code == 0, result.output
    (balloon, _) = page_data(tmp_path / "r.html")["scenes"][0]["balloons"]
    assert balloon["marks"] == [{"label": "marks 2", "step": 4, "point": [0.1, 0.2, 0.3]}]


def test_markup_in_names_never_reaches_the_page_as_markup(tmp_path):
    from ballooncomp.pilots.by_name import make_pilot
    from ballooncomp.report.flights import fly_one
    from ballooncomp.viewer.model import Entry, replay, scene
    from ballooncomp.viewer.page import render_page

    scenario = load_scenario("paper", vertical_speed=0.25)
    flight = fly_one(scenario, make_pilot("planner", scenario), 0)
    name = "<!--<script></script>&"
    text = render_page(replay("t", [scene("s", scenario, [Entry(name, flight)])]))
    data = text[text.index('id="replay-data">') :]
    data = data[: data.index("</script>")]
    assert "<!--" not in data and "<script" not in data and "&" not in data.replace("&quot;", "")
    assert page_data_of(text)["scenes"][0]["balloons"][0]["name"] == name


def page_data_of(text: str) -> dict:
    found = re.search(
        r'<script type="application/json" id="replay-data">(.*?)</script>', text, re.S
    )
    return json.loads(found.group(1))


def test_a_runs_replay_flies_each_agent_version_on_its_own_task(tmp_path):
    from ballooncomp.train.config import TrainConfig
    from ballooncomp.train.runner import Trial

    short = {
        "preset": "paper",
        "ppo": {"steps_per_iteration": 250, "epochs": 2},
        "curriculum": {
            "schedule": "custom",
            "values": [0.25, 0.125],
            "max_iterations": 2,
            "test": {"steps": 400, "envs": 5},
        },
        "seed": 3,
    }
    Trial(TrainConfig(**short), tmp_path / "run").run()
    result = run(
        "replay", str(tmp_path / "run"), "--out", str(tmp_path / "r.html"), "--attempts", "3"
    )
    assert result.exit_code == 0, result.output
    scenes = page_data(tmp_path / "r.html")["scenes"]
    assert [s["name"] for s in scenes] == ["version 1: 0.25", "version 2: 0.125"]
    speeds = [s["balloons"][0]["track"][1][2] - s["balloons"][0]["track"][0][2] for s in scenes]
    assert [abs(v) for v in speeds] == pytest.approx([0.25, 0.125])  # each its own task's speed
