"""The thermal balloon in scenarios, front ends and pilots: validated, observed, saved and
restored, flown by PettingZoo's API test, planned and replanned from its whole state."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from pettingzoo.test import parallel_api_test

import ballooncomp
from ballooncomp.core.errors import ConfigError
from ballooncomp.envs.simulator import Simulator
from ballooncomp.pilots import replanning
from ballooncomp.pilots.episodes import fly_pilot
from ballooncomp.pilots.planner import shortest_flight
from ballooncomp.scenario import load_scenario

WINDS = Path(__file__).parents[2] / "examples" / "scenarios" / "winds"
SITE = {"size_m": 10_000, "ceiling_m": 1500, "step_s": 30}


def thermal(**fields) -> dict:
    """JDG 2 km north-east of a launch, in a wind that turns with height, a thermal balloon."""
    return {
        "site": SITE,
        "wind": {
            "kind": "layers",
            "altitudes": [0.0, 0.5, 1.0],
            "direction_deg": [0.0, 90.0, 45.0],
            "speed": [0.008, 0.008, 0.008],
        },
        "actions": 3,
        "max_steps": 60,
        "balloon": {"kind": "thermal", "start": [0.4, 0.4, 0.0], "envelope": {"burn_s": 10}},
        "task": {"id": "jdg", "goal": [0.55, 0.55, 0.0], "radius": 0.03},
        **fields,
    }


@pytest.mark.parametrize(
    ("change", "field", "hint"),
    [
        ({"site": None}, "site", "balloon.kind 'thermal'"),
        ({"balloon.descent_ratio": 2.0}, "balloon.descent_ratio", "kinematic balloon only"),
        ({"balloon.vertical_speed_range": [0.1, 0.2]}, "balloon.vertical_speed_range", "remove"),
        ({"balloon.envelope.mass_kg": 3000.0}, "balloon.envelope", "cannot float"),
        ({"balloon.kind": "kinematic"}, "balloon.envelope", "set balloon.kind: thermal"),
        ({"site.vertical_speed_ms": 2.0}, "site.vertical_speed_ms", "kinematic balloon's"),
        ({"site.step_s": 900.0, "site.ceiling_m": 30_000.0}, "site.step_s", "shorten it"),
        ({"site.step_s": 90.0}, "site.step_s", "at most 75 s, or raise ceiling_m"),
        ({"balloon.envelope.heating_w": 1e9}, "balloon.envelope.heating_w", "at most 10000000"),
    ],
)
def test_a_thermal_balloon_that_cannot_fly_is_refused_naming_the_field(change, field, hint):
    with pytest.raises(ConfigError) as raised:
        load_scenario(thermal(), **change)
    message = str(raised.value)
    assert f"{field}:" in message and hint in message


def test_the_kinematic_balloon_is_the_default_and_flies_as_before():
    scenario = load_scenario("paper")
    assert scenario.balloon.kind == "kinematic" and scenario.build_thermal() is None
    assert "envelope" not in ballooncomp.make("paper").observation_space.spaces


def test_the_air_flown_in_is_the_sounding_s_where_it_gives_temperatures(tmp_path):
    wind = {"kind": "sounding", "file": str(WINDS / "OUN_2011-05-22_12Z.txt"), "levels": 15}
    ambient = load_scenario(thermal(wind=wind)).build_thermal().ambient
    assert ambient.at(np.array([0.0]))[0][0] - 273.15 == pytest.approx(22.2, abs=0.05)
    csv = tmp_path / "warm.csv"
    csv.write_text("height_m,direction_deg,speed_ms,temperature_c\n0,90,5,30\n3000,120,8,10\n")
    ambient = load_scenario(thermal(wind={"kind": "sounding", "file": str(csv)})).build_thermal()
    assert ambient.ambient.at(np.array([1.0]))[0][0] - 273.15 == pytest.approx(30 - 20 * 0.5)
    plain = tmp_path / "plain.csv"
    plain.write_text("height_m,direction_deg,speed_ms\n0,90,5\n3000,120,8\n")
    standard = load_scenario(thermal(wind={"kind": "sounding", "file": str(plain)}))
    assert standard.build_thermal().ambient.at(np.array([0.0]))[0][0] == pytest.approx(288.15)


def test_a_sounding_temperature_out_of_range_is_refused_naming_the_line(tmp_path):
    csv = tmp_path / "hot.csv"
    csv.write_text("height_m,direction_deg,speed_ms,temperature_c\n0,90,5,30\n3000,120,8,900\n")
    with pytest.raises(ConfigError, match="line 3: temperature_c 900 is not an air temperature"):
        load_scenario(thermal(wind={"kind": "sounding", "file": str(csv)}))


def test_the_envelope_entry_reads_the_gauges_at_the_launch_and_in_flight():
    env = ballooncomp.make(thermal())
    observation, _ = env.reset(seed=0)
    world = env.unwrapped.sim.world
    ambient = world.thermal.ambient.at(np.array([0.0]))[0][0]
    hover = world.thermal.hover_temperature(np.array([0.0]), 57.0)[0]
    np.testing.assert_allclose(
        observation["envelope"], [0.0, (hover - ambient) / 100, 1.0], rtol=1e-6
    )
    for _ in range(4):
        observation, *_ = env.step(2)  # burn
    speed, excess, fuel = observation["envelope"]
    assert speed == pytest.approx(world.speed_ms[0, 0] * 30 / 1500, rel=1e-6) and speed > 0
    assert excess > (hover - ambient) / 100 and fuel == pytest.approx(1 - 4 * 10 * 0.039 / 57)


def test_the_thermal_state_is_saved_restored_and_frozen_once_a_flight_ends():
    sim = Simulator(load_scenario(thermal()), 2, 1)
    sim.reset(seed=0)
    for _ in range(3):
        sim.advance(np.array([[2], [1]]))
    saved = sim.world.state()
    assert {"speed_ms", "envelope_k", "fuel_kg"} <= set(saved)
    other = Simulator(load_scenario(thermal()), 2, 1)
    other.reset(seed=0)
    other.world.restore(saved)
    for world in (sim.world, other.world):
        world.alive[1, 0] = False  # the second flight ends here
    before = other.world.state()
    sim.advance(np.array([[2], [2]]))
    other.advance(np.array([[2], [2]]))
    for name in ("coords", "speed_ms", "envelope_k", "fuel_kg"):
        np.testing.assert_array_equal(getattr(sim.world, name), getattr(other.world, name))
        np.testing.assert_array_equal(
            getattr(other.world, name)[..., 1, :], before[name][..., 1, :]
        )


def test_pettingzoo_s_parallel_api_test_passes_with_thermal_balloons():
    parallel_api_test(ballooncomp.make_parallel(thermal(), num_balloons=3), num_cycles=40)


def test_the_planner_finds_a_thermal_flight_that_succeeds_when_flown():
    scenario = load_scenario(thermal())
    plan = shortest_flight(scenario)
    assert plan is not None and 2 in plan  # it burns
    sim = Simulator(scenario)
    sim.reset(seed=0)
    for action in plan:
        outcome = sim.advance(np.array([[action]]))
    assert outcome.terminated[0, 0] and sim.success()[0, 0]


def test_the_mpc_pilot_replans_from_the_balloon_s_whole_state(monkeypatch):
    """A perturbed wind: each replan starts from the position, speed, temperature and fuel
    the balloon has then, and the plan flown from there is a real flight."""
    scenario = load_scenario(
        thermal(
            wind_observation="forecast",
            wind_randomization={"rotation_deg": 20, "speed_scale": [0.8, 1.2]},
        )
    )
    starts = []
    planned = replanning.plan_in

    def spy(*args, **kwargs):
        if kwargs.get("start") is not None:
            starts.append(np.array(kwargs["start"]))
        return planned(*args, **kwargs)

    monkeypatch.setattr(replanning, "plan_in", spy)
    fly_pilot(scenario, "mpc", episodes=2, seed=3)
    assert starts and all(start.shape == (6,) for start in starts)
    speeds, temperatures = np.array([s[3] for s in starts]), np.array([s[4] for s in starts])
    assert np.any(speeds != 0.0) and np.all(temperatures > 300.0)


def test_eval_refuses_a_vertical_speed_for_a_thermal_balloon(tmp_path):
    from typer.testing import CliRunner

    from ballooncomp.cli import app

    scenario = tmp_path / "thermal.json"
    scenario.write_text(__import__("json").dumps(thermal()))
    tiny = ["--set", "ppo.steps_per_iteration=64", "--set", "curriculum.max_iterations=1"]
    trained = CliRunner().invoke(
        app,
        [
            "train",
            "--scenario",
            str(scenario),
            "--curriculum",
            "from_scratch",
            "--out",
            str(tmp_path / "run"),
            "--quiet",
            "--no-figure",
            *tiny,
        ],
    )
    assert trained.exit_code == 0, trained.output
    result = CliRunner().invoke(app, ["eval", str(tmp_path / "run"), "--vertical-speed", "0.1"])
    assert result.exit_code == 2 and "flies a thermal balloon" in result.output, result.output
