"""Scenarios: loading every format, overrides, and a clear error for every kind of bad input."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
import yaml

import ballooncomp
from ballooncomp import ConfigError, load_scenario
from ballooncomp.scenario.builtin import builtin, reference

EXAMPLES = Path(__file__).parents[2] / "examples" / "scenarios"

# The form the issue requires to be accepted as written.
AS_WRITTEN = """
max_steps: 200
wind:
  kind: grid
  shape: [2, 2, 3]
  direction_deg: [[[0, 180, 180], [0, 180, 180]], [[0, 180, 180], [0, 180, 180]]]
  speed: [[[0.01, 0.05, 0.05], [0.01, 0.05, 0.05]], [[0.01, 0.05, 0.05], [0.01, 0.05, 0.05]]]
  convention: math
  lookup: nearest
balloon:
  start: [0.5, 0.5, 0.0]
  vertical_speed: 0.025
task:
  id: jdg
  goal: [0.4, 0.5, 0.0]
  radius: 0.03
"""


def problems(data: dict) -> str:
    with pytest.raises(ConfigError) as caught:
        load_scenario(data)
    return str(caught.value)


def test_the_reference_form_is_accepted_as_written_and_is_the_paper_scenario():
    written = load_scenario({"name": "paper", **yaml.safe_load(AS_WRITTEN)})
    assert written == load_scenario("paper")
    assert load_scenario(EXAMPLES / "paper.yaml") == load_scenario("paper")


def test_paper_scenario_numbers(paper):
    assert paper.max_steps == 200 and paper.actions == 2
    assert paper.balloon.start == (0.5, 0.5, 0.0) and paper.balloon.vertical_speed == 0.025
    assert paper.task.id == "jdg"
    assert paper.task.params.goal == (0.4, 0.5, 0.0) and paper.task.params.radius == 0.03
    wind = paper.build_wind()
    u = wind.table.real.reshape(2, 2, 3)
    assert (u[..., 0] == 0.01).all() and (u[..., 1:] == -0.05).all()


@pytest.mark.parametrize("suffix", [".yaml", ".toml", ".json"])
def test_every_file_format_loads_the_same_scenario(tmp_path, suffix):
    data = builtin("paper")
    path = tmp_path / f"paper{suffix}"
    if suffix == ".yaml":
        path.write_text(yaml.safe_dump(data))
    elif suffix == ".json":
        path.write_text(json.dumps(data))
    else:
        import tomllib  # noqa: F401 - reading is tested; write TOML by hand

        path.write_text(
            'name = "paper"\nmax_steps = 200\n[wind]\nkind = "grid"\nshape = [2, 2, 3]\n'
            f"direction_deg = {data['wind']['direction_deg']}\nspeed = {data['wind']['speed']}\n"
            "[balloon]\nstart = [0.5, 0.5, 0.0]\nvertical_speed = 0.025\n"
            '[task]\nid = "jdg"\ngoal = [0.4, 0.5, 0.0]\nradius = 0.03\n'
        )
    assert load_scenario(path) == load_scenario("paper")


@pytest.mark.parametrize("path", sorted(EXAMPLES.glob("*.*")), ids=lambda p: p.name)
def test_example_scenarios_load(path):
    scenario = load_scenario(path)
    assert scenario.name == path.stem
    ballooncomp.make(scenario).reset(seed=0)


def test_overrides_by_alias_and_dotted_path():
    scenario = load_scenario("paper", vertical_speed=0.25, **{"task.radius": 0.05, "max_steps": 50})
    assert scenario.balloon.vertical_speed == 0.25
    assert scenario.task.params.radius == 0.05 and scenario.max_steps == 50
    assert load_scenario("paper").balloon.vertical_speed == 0.025  # built-ins are not changed


def test_round_trip_through_plain_data(paper):
    assert load_scenario(paper.to_dict()) == paper
    assert load_scenario(paper, radius=0.1).task.params.radius == 0.1


@pytest.mark.parametrize(
    ("change", "expected"),
    [
        # arrays whose shape does not match `shape`
        (
            {"wind.shape": [2, 2, 2]},
            "wind.direction_deg: has shape (2, 2, 3) but shape is (2, 2, 2)",
        ),
        (
            {"wind.speed": [[[0.01, 0.05], [0.01, 0.05]], [[0.01, 0.05], [0.01, 0.05]]]},
            "wind.speed: has shape (2, 2, 2)",
        ),
        # NaN or infinite numbers
        (
            {"balloon.vertical_speed": float("nan")},
            "balloon.vertical_speed: must be a finite number",
        ),
        ({"task.radius": float("inf")}, "task.radius: must be a finite number"),
        (
            {"wind.direction_deg": [[[0, 180, float("nan")]] * 2] * 2},
            "wind.direction_deg[0][0][2]: must be a finite number",
        ),
        # negative speeds
        (
            {"wind.speed": [[[0.01, -0.05, 0.05]] * 2] * 2},
            "wind.speed[0][0][1]: must be at least 0.0, got -0.05",
        ),
        # positions outside the cube
        ({"balloon.start": [0.5, 1.5, 0.0]}, "balloon.start[1]: must be at most 1.0, got 1.5"),
        ({"balloon.start": [-0.1, 0.5, 0.0]}, "balloon.start[0]: must be at least 0.0, got -0.1"),
        ({"task.goal": [0.4, 0.5, -0.2]}, "task.goal[2]: must be at least 0.0, got -0.2"),
        # vertical speed ≤ 0, radius ≤ 0, max_steps < 1
        ({"balloon.vertical_speed": 0}, "balloon.vertical_speed: must be greater than 0.0, got 0"),
        ({"task.radius": -0.03}, "task.radius: must be greater than 0.0, got -0.03"),
        ({"max_steps": 0}, "max_steps: must be at least 1, got 0"),
        # unknown keys, at every level
        ({"max_step": 10}, "max_step: unknown key; valid keys here: "),
        ({"balloon.vertical_sped": 0.1}, "did you mean 'vertical_speed'?"),
        ({"wind.lookups": "nearest"}, "wind.lookups: unknown key"),
        (
            {"task.raduis": 0.1},
            "task.raduis: unknown key; valid keys here: goal, goal_area, radius, result_scale, reward; did you mean 'radius'?",
        ),
        # an unknown task id lists the known ones
        (
            {"task": {"id": "jdgx"}},
            "task.id: unknown task id 'jdgx'; did you mean 'jdg'? known task ids: 3dt, ang,",
        ),
        # other clear cases
        (
            {"wind.kind": "cloud"},
            "wind: unknown kind 'cloud'; use one of 'grid', 'stations', 'layers', 'schedule'",
        ),
        ({"wind.lookup": "cubic"}, "wind.lookup: must be 'nearest' or 'linear', got 'cubic'"),
        ({"actions": 4}, "actions: must be 2 or 3, got 4"),
    ],
)
def test_bad_input_names_the_field_and_the_value(change, expected):
    key, value = next(iter(change.items()))
    data = builtin("paper")
    ballooncomp.scenario.overrides.set_path(data, key, value)
    assert expected in problems(data)


@pytest.mark.parametrize(
    ("task", "expected"),
    [
        (
            {"id": "jdg", "params": {}},
            "task.params: unknown key; valid keys here: goal, goal_area, radius",
        ),
        ({"id": "nope", "radius": 1}, "task.id: unknown task id 'nope'"),
    ],
)
def test_task_parameters_cannot_bypass_validation(task, expected):
    assert expected in problems({**builtin("paper"), "task": task})


def test_ragged_arrays_and_a_missing_kind_say_what_to_do():
    data = builtin("paper")
    data["wind"]["direction_deg"][0][1] = [0, 180]
    assert "wind.direction_deg: rows of unequal length" in problems(data)
    data = builtin("paper")
    del data["wind"]["kind"]
    assert "wind: needs a kind key, one of grid, stations, layers, schedule" in problems(data)


@pytest.mark.parametrize(
    ("edit", "expected"),
    [
        (
            lambda data: data["wind"].pop("kind"),
            "wind: needs a kind key, one of grid, stations, layers, schedule, sounding, model, "
            "ensemble",
        ),
        (
            lambda data: data.update(
                wind={"kind": "schedule", "keyframes": [{"step": 0, "wind": {}}]}
            ),
            "wind.keyframes[0].wind: needs a kind key, one of grid, stations, layers, sounding",
        ),
        (
            lambda data: data.update(rules={"prohibited_zones": [{"center": [0.5, 0.5]}]}),
            "rules.prohibited_zones[0]: needs a kind key, one of cylinder, box",
        ),
    ],
    ids=["wind", "keyframe", "zone"],
)
def test_a_missing_kind_is_told_the_kinds_of_its_own_union(edit, expected):
    data = builtin("paper")
    edit(data)
    assert expected in problems(data)


def test_built_in_data_can_be_edited_station_by_station():
    data = builtin("paper")
    data["wind"]["speed"][0][0][2] = 0.5
    speeds = load_scenario(data).build_wind().table.real.reshape(2, 2, 3)
    assert abs(speeds[0, 0, 2]) == 0.5 and abs(speeds[1, 1, 2]) == 0.05


def test_a_binary_file_is_a_config_error(tmp_path):
    path = tmp_path / "scenario.yaml"
    path.write_bytes(b"\xff\xfe\x00binary")
    with pytest.raises(ConfigError, match="not a text file"):
        load_scenario(path)


def test_several_problems_are_reported_together():
    data = builtin("paper")
    data["max_steps"] = 0
    data["balloon"]["vertical_speed"] = -1
    message = problems(data)
    assert "max_steps" in message and "balloon.vertical_speed" in message


def test_task_limits_are_checked_against_the_scenario():
    message = problems({**reference("xdt"), "max_steps": 50})
    assert "task.time_limit: 100 exceeds max_steps 50" in message


def test_randomised_wind_must_stay_within_a_cube_per_step():
    data = {**builtin("paper"), "wind_randomization": {"speed_scale": [1, 30]}}
    assert "wind_randomization: the strongest wind could reach 1.5" in problems(data)
    data["wind_randomization"] = {"speed_scale": [2, 1]}
    assert "wind_randomization.speed_scale: low 2.0 exceeds high 1.0" in problems(data)


def test_schedule_keyframes_must_share_stations():
    layers = {"kind": "layers", "altitudes": [0, 1], "direction_deg": [0, 0], "speed": [0.1, 0.1]}
    other = {**layers, "altitudes": [0, 0.5]}
    data = {
        **builtin("paper"),
        "wind": {
            "kind": "schedule",
            "keyframes": [{"step": 0, "wind": layers}, {"step": 5, "wind": other}],
        },
    }
    assert "wind.keyframes[1].wind: must have the same stations" in problems(data)
    data["wind"]["keyframes"][0]["step"] = 3
    assert "wind.keyframes: steps must start at 0" in problems(data)


@pytest.mark.parametrize(
    ("content", "suffix", "expected"),
    [
        ("max_steps: [1,\n", ".yaml", "is not valid YAML"),
        ("max_steps = ", ".toml", "is not valid TOML"),
        ("{", ".json", "is not valid JSON"),
        ("- 1\n- 2\n", ".yaml", "must hold a mapping of scenario fields"),
        ("x", ".ini", "unknown file type '.ini'"),
    ],
)
def test_unreadable_files_are_one_clear_error(tmp_path, content, suffix, expected):
    path = tmp_path / f"bad{suffix}"
    path.write_text(content)
    with pytest.raises(ConfigError, match=expected):
        load_scenario(path)


def test_missing_files_and_unknown_names():
    with pytest.raises(ConfigError, match="no scenario file 'nowhere.yaml' and no built-in"):
        load_scenario("nowhere.yaml")


def test_every_documented_field_is_in_docs():
    """docs/scenarios.md stays true to the pydantic models: every field is documented."""
    from ballooncomp.scenario import models as config
    from ballooncomp.scenario import site
    from ballooncomp.task import rules
    from ballooncomp.weather import configs as weather

    text = (Path(__file__).parents[2] / "docs" / "scenarios.md").read_text()
    models = [
        config.Scenario,
        config.BalloonConfig,
        config.EnvelopeConfig,
        config.LaunchArea,
        weather.GridWindConfig,
        weather.StationsWindConfig,
        weather.LayersWindConfig,
        weather.ScheduleWindConfig,
        weather.WindKeyframe,
        weather.WindRandomizationConfig,
        rules.RulesConfig,
        config.GuideConfig,
        rules.ProhibitedCylinder,
        rules.ProhibitedBox,
        rules.ScoringPeriod,
        rules.AltitudeRule,
        site.SiteConfig,
        weather.SoundingWindConfig,
        weather.ModelWindConfig,
        weather.EnsembleWindConfig,
    ]
    for task_id in ("jdg", "hwz", "xdt"):  # the built-ins; plug-ins document their own
        models.append(ballooncomp.get_task(task_id).Config)
    missing = [
        f"{m.__name__}.{name}" for m in models for name in m.model_fields if f"`{name}`" not in text
    ]
    assert not missing, f"undocumented fields: {missing}"
