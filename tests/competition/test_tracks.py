"""Real flights scored: tracks projected onto the site, flown through the task as recorded
flights, scored by the FAI formula; results checked against distances computed independently
(Vincenty's formula on WGS84, as BalloonTrackAnalyze measures) and points worked by hand from
the rule text; the round trip fly → IGC → score; the command and its refusals."""

from __future__ import annotations

import json
import math
import shlex
import subprocess
import sys
from datetime import date
from pathlib import Path

import numpy as np
import pytest
import yaml
from pydantic import Field
from typer.testing import CliRunner

from ballooncomp.cli import app
from ballooncomp.competition import fly_competition, load_competition
from ballooncomp.competition.igc import Fix, Marker, read_igc, write_igc
from ballooncomp.competition.report import MARKS, SCOREBOARD_CSV, SCOREBOARD_MD
from ballooncomp.competition.tracks import (
    Projection,
    competition_tracks,
    score_tracks,
    write_tracks,
)
from ballooncomp.core.errors import ConfigError, UserError
from ballooncomp.scenario import load_scenario
from ballooncomp.task import Batch, Point, Task, TaskConfig, TaskStep, distance, registry
from ballooncomp.task.marks import Marks

EXAMPLES = Path(__file__).resolve().parents[2] / "examples" / "tracks"


def run(*args: object):
    return CliRunner().invoke(app, [str(a) for a in args], env={"COLUMNS": "250"})


def vincenty(lat1: float, lon1: float, lat2: float, lon2: float) -> float:
    """The geodesic distance on WGS84 (Vincenty's inverse formula), metres."""
    a, f = 6_378_137.0, 1 / 298.257_223_563
    b = a * (1 - f)
    u1, u2 = (
        math.atan((1 - f) * math.tan(math.radians(lat1))),
        math.atan((1 - f) * math.tan(math.radians(lat2))),
    )
    lam = big_l = math.radians(lon2 - lon1)
    for _ in range(200):
        sin_s = math.hypot(
            math.cos(u2) * math.sin(lam),
            math.cos(u1) * math.sin(u2) - math.sin(u1) * math.cos(u2) * math.cos(lam),
        )
        if sin_s == 0:
            return 0.0
        cos_s = math.sin(u1) * math.sin(u2) + math.cos(u1) * math.cos(u2) * math.cos(lam)
        sigma = math.atan2(sin_s, cos_s)
        sin_a = math.cos(u1) * math.cos(u2) * math.sin(lam) / sin_s
        cos2a = 1 - sin_a**2
        cos2sm = cos_s - 2 * math.sin(u1) * math.sin(u2) / cos2a
        c = f / 16 * cos2a * (4 + f * (4 - 3 * cos2a))
        previous = lam
        lam = big_l + (1 - c) * f * sin_a * (
            sigma + c * sin_s * (cos2sm + c * cos_s * (-1 + 2 * cos2sm**2))
        )
        if abs(lam - previous) < 1e-13:
            break
    u_sq = cos2a * (a**2 - b**2) / b**2
    big_a = 1 + u_sq / 16384 * (4096 + u_sq * (-768 + u_sq * (320 - 175 * u_sq)))
    big_b = u_sq / 1024 * (256 + u_sq * (-128 + u_sq * (74 - 47 * u_sq)))
    delta = (
        big_b
        * sin_s
        * (
            cos2sm
            + big_b
            / 4
            * (
                cos_s * (-1 + 2 * cos2sm**2)
                - big_b / 6 * cos2sm * (-3 + 4 * sin_s**2) * (-3 + 4 * cos2sm**2)
            )
        )
    )
    return b * big_a * (sigma - delta)


# ------------------------------------------------------------------------------ projection
def test_the_projection_holds_distances_to_the_documented_error():
    """Equirectangular around the centre: a scale error of about tan(latitude) × the
    north–south offset from the centre (radians), 0.19 % at 10 km from it at 50° N."""
    projection = Projection(50.0, 8.0, 20_000.0)
    rng = np.random.default_rng(0)
    for _ in range(200):
        x, y = rng.uniform(0, 20_000, 2), rng.uniform(0, 20_000, 2)
        lat, lon = projection.degrees(x, y)
        planar = math.hypot(x[1] - x[0], y[1] - y[0])
        geodesic = vincenty(lat[0], lon[0], lat[1], lon[1])
        offset = max(abs(y - 10_000)) / 6.37e6
        assert abs(planar - geodesic) <= planar * (math.tan(math.radians(50)) * offset) + 0.01
    lat, lon = projection.degrees(np.array([3_000.0]), np.array([17_000.0]))
    back = projection.metres(lat, lon)
    assert np.allclose(np.ravel(back), [3_000.0, 17_000.0], atol=1e-6)


# ------------------------------------------------------------------- the example, by hand
def test_the_example_scores_as_the_rules_compute_it_by_hand():
    """Hesitation Waltz (AXMER 15.3): the result is the distance from the closest valid track
    point to the nearest goal, smaller is better (each fix's height counted as the cube counts
    it, size_m / depth_m times its metres: the catalogue's 3-D distance). Five pilots, four with a result (A = 4), one left the
    site (group B). P = 5, M = ⌈5/2⌉ = 3, SM = 1000·(5+1−3)/5 = 600. Formula One for L ≤ M:
    1000 − (1000 − 600)(R − W)/(RM − W); Formula Two for L > M: 1000·(6 − L)/5; group B:
    1000·(6 − 4)/5 − 200."""
    tracks = sorted(EXAMPLES.glob("*.igc"))
    outcome = score_tracks(tracks, EXAMPLES / "task.yaml")
    (flight,) = outcome.flights
    site = flight.scenario.build_site()
    projection = Projection.of(site)
    goals = [(4000.0, 6000.0), (7000.0, 6500.0)]
    goal_degrees = [projection.degrees(np.array(x), np.array(y)) for x, y in goals]
    names = [balloon.name for balloon in outcome.balloons]
    assert names == ["Alice Arnold", "Bob Brown", "Carol Clark", "Dave Dunn", "erin"]
    measured = flight.scores.results[0] * site.size_m
    stretch = site.size_m / site.depth_m
    for number, path in enumerate(tracks):
        nearest = min(
            math.hypot(
                vincenty(fix.latitude, fix.longitude, la, lo),
                max(fix.altitude_m - site.floor_m, 0.0) * stretch,
            )
            for fix in read_igc(path).fixes
            for la, lo in goal_degrees
        )
        if names[number] == "Dave Dunn":  # his track leaves the site through its east side
            assert flight.flights[number].outcome == "left_cube" and np.isnan(measured[number])
            continue
        assert flight.flights[number].outcome == "landed"
        assert measured[number] == pytest.approx(nearest, abs=1.0)  # measured to 1 m
    alice, bob, carol, _, erin = measured
    assert (alice, bob, carol, erin) == (
        40.0,
        120.0,
        250.0,
        581.0,
    )  # landings built 39.05, 120.4, 250, 583.1 m away, to the IGC; Erin passed 581 m away
    points = flight.scores.parts[0].points.tolist()
    bob_points = math.floor(1000 - 400 * (bob - alice) / (carol - alice) + 0.5)
    assert bob_points == 848
    assert points == [1000, bob_points, 600, 200, 400]


def test_competitors_entered_without_a_track_count_in_p(tmp_path):
    """P is the number of competitors entered (AXMER 14.4; the published WMF results count it
    so): a sixth pilot entered who did not fly is group C and changes everyone's points. P = 6,
    A = 4, M = 3, SM = round(1000 · 4/6) = 667; Bob 1000 − 333 · 80/210 = 873.1; Erin, rank 4,
    1000 · 3/6 = 500; Dave, group B, round(1000 · 3/6) − 200 = 300."""
    data = yaml.safe_load((EXAMPLES / "task.yaml").read_text())
    (tmp_path / "task.yaml").write_text(yaml.safe_dump({**data, "entered": 6}))
    tracks = sorted(EXAMPLES.glob("*.igc"))
    outcome = score_tracks(tracks, tmp_path / "task.yaml")
    scores = outcome.flights[0].scores
    assert scores.parts[0].points.tolist() == [1000, 873, 667, 300, 500]
    assert scores.parts[0].group.tolist() == ["A", "A", "A", "B", "A"]
    assert len(outcome.balloons) == len(scores.points) == 5  # the absent are not listed
    (tmp_path / "task.yaml").write_text(yaml.safe_dump({**data, "entered": 3}))
    with pytest.raises(ConfigError, match="entered: 3 competitors, fewer than the 5 tracks"):
        score_tracks(tracks, tmp_path / "task.yaml")


# ---------------------------------------------------------------------- marker drops (XDI)
SITE = {
    "size_m": 10_000,
    "latitude": 47.5,
    "longitude": 8.0,
    "ground_m": 400,
    "ceiling_m": 1500,
    "step_s": 10,
}


def straight(projection: Projection, start_s: int, legs: list[tuple[float, float, float]]):
    """Fixes every 10 s along straight legs from (5000, 3000) on the ground: (seconds, x, y)."""
    points = [(0.0, 5000.0, 3000.0, 0.0), *[(t, x, y, 200.0) for t, x, y in legs]]
    points[-1] = (*points[-1][:3], 0.0)
    table = np.array(points)
    times = np.arange(0, table[-1, 0] + 1, 10)
    x, y, h = (np.interp(times, table[:, 0], table[:, k]) for k in (1, 2, 3))
    lat, lon = projection.degrees(x, y)
    return [
        Fix(int(start_s + t), float(a), float(o), 400.0 + float(z))
        for t, a, o, z in zip(times, lat, lon, h, strict=True)
    ]


def test_marker_drops_from_the_track_or_the_task_file_are_the_task_actions(tmp_path):
    """Maximum Distance (AXMER 15.17): the distance launch–marker on the map, the marker inside
    the scoring area (here 3 km around the centre). Ann's logger drops her marker at 09:05:00,
    where she is 1200 m east and 1600 m north of the launch: 2000 m. Ben's file names no
    marker; the task file gives his at 09:05:00 too, 900 m east, 1200 north: 1500 m. Cy's
    marker, outside the area, gives no result. A = 2 of P = 3: M = 2, SM = 667: Ben 667."""
    projection = Projection(47.5, 8.0, 10_000.0)
    start = 9 * 3600
    legs = {
        "ann": [(300, 6200.0, 4600.0), (600, 6400.0, 5000.0)],
        "ben": [(300, 5900.0, 4200.0), (600, 6000.0, 4400.0)],
        "cy": [(300, 5000.0, 8500.0), (600, 5000.0, 9000.0)],
    }
    for name, leg in legs.items():
        markers = [Marker(1, start + 300)] if name != "ben" else []
        text = write_igc(straight(projection, start, leg), name.title(), date(2026, 6, 1), markers)
        (tmp_path / f"{name}.igc").write_text(text)
    task = {"site": SITE, "task": {"id": "xdi"}, "markers": {"Ben": ["09:05:00"]}}
    (tmp_path / "task.yaml").write_text(yaml.safe_dump(task))
    outcome = score_tracks(sorted(tmp_path.glob("*.igc")), tmp_path / "task.yaml")
    (flight,) = outcome.flights
    metres = flight.scores.results[0] * 10_000
    assert metres[0] == pytest.approx(2000.0, abs=2.0)  # within the IGC's resolution
    assert metres[1] == pytest.approx(1500.0, abs=2.0)
    assert np.isnan(metres[2])
    assert flight.scores.parts[0].points.tolist() == [1000, 667, 467]  # Cy: 1000·2/3 − 200
    for number in (0, 1):  # the marker ends the flight at its step
        assert flight.flights[number].outcome == "finished"
        assert flight.records[number]["marks"][0][0] == 31  # the step after the one from 300 s


def test_a_marker_after_the_last_fix_is_dropped_at_the_landing(tmp_path):
    """The track lands 2000 m from its launch at 300 s; a marker at 900 s is dropped there."""
    projection = Projection(47.5, 8.0, 10_000.0)
    fixes = straight(projection, 9 * 3600, [(300, 6200.0, 4600.0)])
    text = write_igc(fixes, "Late", date(2026, 6, 1), [Marker(1, 9 * 3600 + 900)])
    (tmp_path / "late.igc").write_text(text)
    (tmp_path / "task.yaml").write_text(yaml.safe_dump({"site": SITE, "task": {"id": "xdi"}}))
    outcome = score_tracks([tmp_path / "late.igc"], tmp_path / "task.yaml")
    assert outcome.flights[0].scores.results[0][0] * 10_000 == pytest.approx(2000.0, abs=2.0)


# ------------------------------------------------------------------------------ round trip
#: the tasks whose flights a track cannot hold, and why (docs/competitions.md)
NOT_IN_A_TRACK = {
    "pdg": "a declaration among the task's candidates",
    "fon": "a declaration among the task's candidates",
    "hnh": "a hare that moves in the wind (recorded flights fly in a calm)",
    "wsd": "a hare that moves in the wind (recorded flights fly in a calm)",
    "mixture": "the task drawn per episode, drawn again for each recorded flight",
    "jdm": "the example plug-in keeps no flight record of its marker",
}


@pytest.mark.parametrize("task_id", [t for t in registry.task_ids() if t not in NOT_IN_A_TRACK])
def test_simulated_flights_written_as_igc_score_as_they_flew(tmp_path, task_id):
    """fly → IGC (compete --igc: the tracks and a task file) → score: every task's reference
    scenario on a placed site, flown by a field of scripted pilots, scores again to the same
    results (to the IGC's resolution: a thousandth of a minute, 1.9 m north, 1.3 m east) and
    the same groups and points (the same where every result measures alike)."""
    scenario = load_scenario(f"task:{task_id}").to_dict()
    scenario["site"] = {**SITE, "step_s": 60}
    # launched off the 0.01 grid the reference geometry is drawn on, so that no fix lies on
    # an area's edge, where the IGC's rounding would decide whether it is in
    x, y, z = scenario["balloon"]["start"]
    scenario["balloon"]["start"] = [x + 0.00137, y + 0.00171, z]
    competition = {
        "name": "round trip",
        "seed": 1,
        "field": [
            {"name": "Hover", "pilot": "hover"},
            {"name": "Climber", "pilot": "climb-then-descend"},
            {"name": "Random", "pilot": "random", "count": 4},
        ],
        "flights": [{"name": task_id, "scenario": scenario}],
    }
    flown = fly_competition(load_competition(competition)[0])
    write_tracks(competition_tracks(flown), tmp_path)
    names = [balloon.name.replace(" ", "-") for balloon in flown.balloons]
    paths = [tmp_path / "flight-1" / f"{name}.igc" for name in names]
    scored = score_tracks(paths, tmp_path / "flight-1" / "task.yaml").flights[0]
    simulated = flown.flights[0]
    # (how a flight ended may differ where nothing is scored: a track cannot tell a flight
    # finished on the ground from a landing, and a fix on the site's edge, rounded to the IGC's
    # resolution, may lie a metre beyond it)
    before, after = np.array(simulated.scores.results), np.array(scored.scores.results)
    assert np.allclose(before, after, atol=3.0 / 10_000, equal_nan=True)  # 3 m
    # the points follow the results: equal where the results measure alike, else a point or
    # two of Formula One for a metre of difference
    for again, first in zip(scored.scores.parts, simulated.scores.parts, strict=True):
        assert np.abs(again.points - first.points).max() <= 5
        assert (again.group == first.group).all()
    if np.array_equal(before, after, equal_nan=True):
        for again, first in zip(scored.scores.parts, simulated.scores.parts, strict=True):
            assert again.points.tolist() == first.points.tolist()


# ------------------------------------------------------------------------------ the command
def test_the_command_scores_the_example_and_its_outputs_replay(tmp_path):
    from ballooncomp.viewer.sources import from_competition

    tracks = sorted(EXAMPLES.glob("*.igc"))
    out = tmp_path / "scored"
    result = run("score", *tracks, "--task", EXAMPLES / "task.yaml", "--out", out, "--no-figures")
    assert result.exit_code == 0, result.output
    assert "5 tracks scored" in result.output
    assert (out / SCOREBOARD_MD).read_text().count("Alice Arnold") == 2
    rows = (out / SCOREBOARD_CSV).read_text().splitlines()
    assert rows[1].startswith("1,Alice Arnold,alice.igc,")
    marks = json.loads((out / MARKS).read_text())
    alice = marks["flights"][0]["balloons"][0]
    assert alice["outcome"] == "landed" and alice["results_site"] == [40.0]
    assert alice["landing"] is not None and len(alice["track"]) > 200
    page = from_competition(out)  # what `ballooncomp replay` shows
    assert page  # the viewer reads the real flights
    again = run("score", *tracks, "--task", EXAMPLES / "task.yaml", "--out", out)
    refused(again, "already holds a scoreboard")


def test_the_documented_command_scores_the_example(tmp_path):
    """Exactly the command docs/competitions.md gives, the shell expanding the glob."""
    root = EXAMPLES.parents[1]
    command = (
        f"{shlex.quote(sys.executable)} -m ballooncomp score examples/tracks/*.igc "
        f"--task examples/tracks/task.yaml --out {shlex.quote(str(tmp_path / 'scored'))}"
    )
    done = subprocess.run(command, shell=True, cwd=root, capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    assert "5 tracks scored" in done.stdout
    assert (tmp_path / "scored" / SCOREBOARD_MD).is_file()


def test_compete_writes_the_tracks_score_reads(tmp_path):
    scenario = {
        "max_steps": 30,
        "site": {**SITE, "step_s": 60},
        "wind": {"kind": "layers", "altitudes": [0.0], "direction_deg": [0.0], "speed": [0.01]},
        "task": {"id": "jdg", "goal": [0.6, 0.5, 0.0]},
    }
    competition = {"field": [{"name": "Hover", "pilot": "hover"}], "flights": []}
    competition["flights"] = [{"name": "one", "scenario": scenario}]
    (tmp_path / "cup.yaml").write_text(yaml.safe_dump(competition))
    result = run(
        "compete", tmp_path / "cup.yaml", "--out", tmp_path / "out", "--igc", tmp_path / "igc",
        "--no-figures", "--quiet",
    )  # fmt: skip
    assert result.exit_code == 0, result.output
    track = read_igc(tmp_path / "igc" / "flight-1" / "Hover.igc")
    flown = json.loads((tmp_path / "out" / MARKS).read_text())["flights"][0]["balloons"][0]
    assert track.pilot == "Hover" and len(track.fixes) == flown["steps"] + 1 == len(flown["track"])


def refused(result, *fragments: str) -> None:
    assert result.exit_code == 2, result.output
    assert "Traceback" not in result.output
    for fragment in fragments:
        assert fragment in result.output, result.output


def test_the_command_refuses_bad_tracks_and_task_files_and_writes_nothing(tmp_path):
    tracks = sorted(EXAMPLES.glob("*.igc"))
    task = EXAMPLES / "task.yaml"
    out = tmp_path / "out"
    damaged = tmp_path / "damaged.igc"
    lines = (EXAMPLES / "bob.igc").read_text().splitlines()
    lines[9] = lines[9][:7] + "9" + lines[9][8:]  # a latitude of 97 degrees
    damaged.write_text("\n".join(lines))
    refused(run("score", tracks[0], damaged, "--task", task, "--out", out), "damaged.igc, line 10")
    foreign = tmp_path / "notes.igc"
    foreign.write_text("some notes\n")
    refused(run("score", foreign, "--task", task, "--out", out), "notes.igc, line 1")
    data = yaml.safe_load(task.read_text())
    for change, fragment in (
        ({"site": {**data["site"], "latitude": None}}, "latitude and longitude"),
        ({"markers": {"Nobody": ["07:00:00"]}}, "no track is of pilot 'Nobody'"),
        ({"markers": {"Bob Brown": ["7 o'clock"]}}, "hh:mm:ss"),
        ({"task": {"id": "hwz", "goals": "north"}}, "task.goals"),
        ({"task": {"goals": []}}, "task.id is required"),
        ({"site": {**data["site"], "step_s": 0.001}}, "longer site.step_s"),
    ):
        bad = tmp_path / "task.yaml"
        bad.write_text(yaml.safe_dump({**data, **change}))
        refused(run("score", *tracks, "--task", bad, "--out", out), fragment)
    assert not out.exists()
    scenario = {"max_steps": 5, "wind": {"kind": "layers", "altitudes": [0.0]}}
    scenario["wind"] |= {"direction_deg": [0.0], "speed": [0.01]}
    scenario["task"] = {"id": "jdg"}
    competition = {"field": [{"name": "H", "pilot": "hover"}]}
    competition["flights"] = [{"name": "one", "scenario": scenario}]
    (tmp_path / "cup.yaml").write_text(yaml.safe_dump(competition))
    result = run("compete", tmp_path / "cup.yaml", "--out", out, "--igc", tmp_path / "igc")
    refused(result, "has no site")
    assert not out.exists() and not (tmp_path / "igc").exists()


def test_the_library_refusals_are_user_errors(tmp_path, monkeypatch):
    from ballooncomp.competition import tracks

    monkeypatch.setattr(tracks, "MAX_POSITIONS", 1000)  # 5 tracks of 212 steps: 1060
    with pytest.raises(UserError, match="more than 200 for 5 tracks; give a longer site.step_s"):
        score_tracks(sorted(EXAMPLES.glob("*.igc")), EXAMPLES / "task.yaml")
    with pytest.raises(UserError, match="at least one IGC track"):
        score_tracks([], EXAMPLES / "task.yaml")
    (tmp_path / "task.yaml").write_text("- a list\n")
    with pytest.raises(ConfigError, match="must hold a mapping"):
        score_tracks(sorted(EXAMPLES.glob("*.igc")), tmp_path / "task.yaml")


# ------------------------------------------------------------- a third party's task, scored
class _DropNearConfig(TaskConfig):
    goal: Point = (0.5, 0.5, 0.0)
    window: int = Field(10, ge=1)


class _DropNear(Task):
    """A plug-in with its own action convention (3 drops) and fields in site units: the
    distance marker–goal on the map, for a marker dropped within ``window`` steps."""

    Config = _DropNearConfig
    task_actions = 4
    name = "Drop Near"
    site_fields = {"goal": "point", "window": "duration"}

    @property
    def marker_action(self) -> int:
        return 3

    def __init__(self, config: _DropNearConfig, batch: Batch) -> None:
        super().__init__(config, batch)
        self.marks = Marks(1, self.shape)

    def observation_keys(self) -> dict:
        return {}

    def observe(self, world) -> dict:
        return {}

    def reset(self, world, env_ids, rngs) -> None:
        self.marks.reset(env_ids)

    def step(self, world, left, task_action) -> TaskStep:
        dropping = (task_action == 3) & (world.alive | left)
        marked = self.marks.add(dropping, world.previous_coords, world)
        return TaskStep(np.zeros(self.shape), marked)

    def results(self, world) -> np.ndarray:
        goal = np.array(self.config.goal).reshape(3, 1, 1)
        near = distance(self.marks.mark(0), goal, horizontal=True)
        return np.where(self.marks.steps[0] <= self.config.window, near, np.nan)


def drop_near_tracks(tmp_path: Path, monkeypatch, task_id: str, task_class: type) -> Path:
    """``task_class`` registered as ``task_id``, and two pilots' tracks to it in ``tmp_path``:
    one drops its marker 300 s after 09:00 at (6200, 4600), inside the task's 600 s window,
    the other at 900 s, after it; returns the task file (goal (6200, 4300))."""
    registry.task_ids()  # the built-ins scanned, then a copy of the registry to add to
    monkeypatch.setattr(registry.tasks, "entries", dict(registry.tasks.entries))
    registry.register_task(task_id, task_class, source="a test")
    projection = Projection(47.5, 8.0, 10_000.0)
    start = 9 * 3600
    for name, at in (("early", 300), ("late", 900)):
        fixes = straight(projection, start, [(300, 6200.0, 4600.0), (1200, 7000.0, 6000.0)])
        text = write_igc(fixes, name, date(2026, 6, 1), [Marker(1, start + at)])
        (tmp_path / f"{name}.igc").write_text(text)
    task = {"id": task_id, "goal": [6200, 4300, 0], "window": 600}  # 600 s: 60 steps
    (tmp_path / "task.yaml").write_text(yaml.safe_dump({"site": SITE, "task": task}))
    return tmp_path / "task.yaml"


def test_a_third_party_task_is_scored_through_its_own_contract(tmp_path, monkeypatch):
    task_file = drop_near_tracks(tmp_path, monkeypatch, "drop-near", _DropNear)
    outcome = score_tracks(sorted(tmp_path.glob("*.igc")), task_file)
    early, late = outcome.flights[0].scores.results[0] * 10_000
    assert early == pytest.approx(300.0, abs=2.0)  # dropped at (6200, 4600), in the window
    assert np.isnan(late)  # dropped at step 91, after it
    assert outcome.flights[0].records == [{}, {}]


class _DropNearFined(_DropNear):
    """A third party's competition penalty: 100 points off the total for a late marker."""

    def competition_penalties(self, world) -> np.ndarray:
        return np.where(self.marks.steps[0] > self.config.window, 100.0, 0.0)


def test_a_tracks_competition_penalties_come_off_its_score(tmp_path, monkeypatch):
    task_file = drop_near_tracks(tmp_path, monkeypatch, "drop-near-fined", _DropNearFined)
    scores = score_tracks(sorted(tmp_path.glob("*.igc")), task_file).flights[0].scores
    assert scores.competition_penalties.tolist() == [0.0, 100.0]
    # early: the only result, 1000; late: no result, group B (P = 2, A = 1):
    # 1000 · (2 + 1 − 1) / 2 − 200 = 800, and its 100 competition points off the total
    assert scores.points.tolist() == [1000.0, 800.0]
    assert scores.score.tolist() == [1000.0, 700.0]


def test_track_names_are_safe_in_tables_and_spreadsheets_and_fixes_bounded_as_read(
    tmp_path, monkeypatch
):
    import ballooncomp.competition.tracks as tracks

    fix = "B0600014739000N00800000EA0040000410"
    text = f"AXXX1\nHFPLTPILOT:=HYPERLINK(1)\n{fix}\n"
    first, second = tmp_path / "a|b.igc", tmp_path / "c.igc"
    first.write_text(text)
    second.write_text(text)
    names = [track.pilot for track in tracks.read_tracks([first, second])]
    assert names == ["HYPERLINK(1) (a b.igc)", "HYPERLINK(1) (c.igc)"]  # no formula, no "|"
    monkeypatch.setattr(tracks, "MAX_FIXES", 1)
    with pytest.raises(UserError, match=r"the tracks up to .*c\.igc hold more than 1 fixes"):
        tracks.read_tracks([first, second])
