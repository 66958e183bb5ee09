"""What the pilot knows of the wind: the truth (the paper's), or the forecast it was briefed
with while the world flies another wind; the wind it felt in its last steps, and the others'."""

from __future__ import annotations

import warnings

import gymnasium
import numpy as np
import pytest
from pettingzoo.test import parallel_api_test

import ballooncomp
from ballooncomp.core.errors import ConfigError
from ballooncomp.envs.simulator import Simulator
from ballooncomp.scenario import load_scenario
from ballooncomp.scenario.builtin import builtin
from ballooncomp.world import NOT_FELT, World

PERTURBED = {"rotation_deg": 40, "speed_scale": [0.7, 1.3], "noise": 0.004}


def sounding(tmp_path, name: str, direction: float, speed: float = 5.0) -> dict:
    path = tmp_path / name
    path.write_text(
        "height_m,direction_deg,speed_ms\n"
        f"0,{direction},{speed}\n500,{direction + 30},{speed + 3}\n2000,{direction + 60},10\n"
    )
    return {"kind": "sounding", "file": str(path)}


def site_scenario(wind: dict, **fields) -> dict:
    return {
        "site": {"size_m": 10_000, "ceiling_m": 1000, "step_s": 60},
        "wind": wind,
        "task": {"id": "jdg"},
        **fields,
    }


def test_truth_is_the_default_and_keeps_the_papers_observation():
    env = gymnasium.make("ballooncomp/JDG-v0")
    assert list(env.observation_space.spaces) == [
        "position",
        "goal",
        "station_positions",
        "station_winds",
        "vertical_speed",
    ]
    assert gymnasium.make("ballooncomp/JDG-v0", observation="flat").observation_space.shape == (67,)


def test_the_forecast_shows_the_unperturbed_wind_while_the_balloon_flies_the_drawn_one():
    scenario = load_scenario("paper", wind_observation="forecast", wind_randomization=PERTURBED)
    env = ballooncomp.make(scenario)
    briefed = load_scenario("paper").build_wind().table
    expected = np.stack([briefed.real, briefed.imag], axis=-1).reshape(-1).astype(np.float32)
    observation, _ = env.reset(seed=5)
    world = env.unwrapped.sim.world
    assert not np.allclose(world.tables[0], briefed)  # the truth was drawn
    for _ in range(6):
        np.testing.assert_array_equal(observation["station_winds"], expected)
        start = world.coords[:, 0, 0].copy()
        observation, *_ = env.step(1)
        # the balloon moved by the truth, where it was, and the felt wind says so
        drift = world.coords[:2, 0, 0] - start[:2]
        truth = world.tables[0, world.wind.nearest(start.reshape(3, 1))[0]]
        np.testing.assert_allclose(drift, [truth.real, truth.imag])
        np.testing.assert_allclose(observation["felt_wind"][:3], [*drift, start[2]], rtol=1e-6)


def test_an_ensemble_is_briefed_as_its_members_mean(tmp_path):
    members = [sounding(tmp_path, f"{d}.csv", d) for d in (90, 180)]
    wind = {"kind": "ensemble", "members": members, "levels": 5}
    forecast = ballooncomp.make(load_scenario(site_scenario(wind, wind_observation="forecast")))
    truth = ballooncomp.make(load_scenario(site_scenario(wind)))
    shown = set()
    for seed in range(12):
        observed, _ = forecast.reset(seed=seed)
        flown, _ = truth.reset(seed=seed)
        shown.add(flown["station_winds"].tobytes())
        mean = forecast.unwrapped.sim.world.schedule.tables.mean(axis=0)[0]
        expected = np.stack([mean.real, mean.imag], axis=-1).reshape(-1).astype(np.float32)
        np.testing.assert_array_equal(observed["station_winds"], expected)
    assert len(shown) == 2  # the truth shows each member in turn; the forecast always the mean


def test_a_second_wind_can_be_the_briefing(tmp_path):
    data = site_scenario(
        sounding(tmp_path, "flown.csv", 200),
        wind_observation="forecast",
        forecast=sounding(tmp_path, "briefed.csv", 250, speed=7),
    )
    sim = Simulator(load_scenario(data))
    sim.reset(seed=0)
    briefed = load_scenario({**data, "wind": data["forecast"], "forecast": None})
    briefed = briefed.build_wind().table
    shown = sim.observe()["station_winds"][0, 0].reshape(-1, 2)
    np.testing.assert_allclose(shown[:, 0] + 1j * shown[:, 1], briefed, rtol=1e-6)
    assert not np.allclose(sim.world.tables[0], briefed)


def test_a_briefing_needs_the_forecast_mode_and_the_same_stations(tmp_path):
    flown = sounding(tmp_path, "flown.csv", 200)
    with pytest.raises(ConfigError, match="forecast: is shown only with wind_observation"):
        load_scenario(site_scenario(flown, forecast=sounding(tmp_path, "b.csv", 250)))
    other = {**sounding(tmp_path, "c.csv", 250), "levels": 4}
    with pytest.raises(ConfigError, match="forecast: a sounding wind with other stations"):
        load_scenario(site_scenario(flown, wind_observation="forecast", forecast=other))
    with pytest.raises(ConfigError, match="forecast.file: file not found: nope.csv"):
        load_scenario(
            site_scenario(
                flown,
                wind_observation="forecast",
                forecast={"kind": "sounding", "file": "nope.csv"},
            )
        )
    with pytest.raises(ConfigError, match="wind_observation: .*'truth' or 'forecast'"):
        load_scenario("paper", wind_observation="oracle")
    with pytest.raises(ConfigError, match="felt_steps: must be at most 64, got 65"):
        load_scenario("paper", felt_steps=65)


def test_the_felt_wind_by_hand():
    """Two steps of a known grid wind: rows newest first, (0, 0, -1) for steps not flown."""
    data = builtin("paper")
    env = ballooncomp.make(load_scenario(data, felt_steps=3))
    observation, _ = env.reset(seed=0)
    np.testing.assert_array_equal(observation["felt_wind"], np.tile([0, 0, NOT_FELT], 3))
    world = env.unwrapped.sim.world
    first = world.coords[:, 0, 0].copy()
    observation, *_ = env.step(1)  # up
    second = world.coords[:, 0, 0].copy()
    observation, *_ = env.step(0)  # down
    third = world.coords[:, 0, 0]
    expected = [*(third - second)[:2], second[2], *(second - first)[:2], first[2], 0, 0, NOT_FELT]
    np.testing.assert_allclose(observation["felt_wind"], np.float32(expected), atol=1e-7)
    observation, _ = env.reset(seed=1)  # a new launch has felt nothing
    np.testing.assert_array_equal(observation["felt_wind"], np.tile([0, 0, NOT_FELT], 3))


def test_others_felt_shows_each_other_balloons_last_drift():
    scenario = load_scenario("paper", wind_observation="forecast")
    env = ballooncomp.make_parallel(scenario, num_balloons=3, observe_others=True)
    env.reset(seed=0)
    observations, *_ = env.step({agent: 1 for agent in env.agents})
    felt = env.sim.world.felt[0, :, 0]  # (3, N): the newest row of every balloon
    first, second, third = env.possible_agents
    np.testing.assert_array_equal(
        observations[first]["others_felt"], felt[:, 1:].T.reshape(-1).astype(np.float32)
    )
    np.testing.assert_array_equal(
        observations[second]["others_felt"],
        felt[:, [0, 2]].T.reshape(-1).astype(np.float32),
    )
    assert observations[third]["felt_wind"].shape == (12,)


def test_the_felt_wind_is_part_of_the_worlds_state():
    wind = load_scenario("paper").build_wind()
    world = World(wind, num_envs=2, felt_steps=2)
    world.reset(slice(None), np.array([0.5, 0.5, 0.0]), 0.025)
    world.step(np.ones((2, 1), dtype=np.intp))
    copy = World(wind, num_envs=2, felt_steps=2)
    copy.restore(world.state())
    np.testing.assert_array_equal(copy.felt, world.felt)
    state = world.state()
    del state["felt"]
    with pytest.raises(ValueError, match="lacks 'felt'"):
        copy.restore(state)


@pytest.mark.parametrize("observation", ["dict", "flat"])
@pytest.mark.parametrize("env_id", ["ballooncomp/JDG-v0", "ballooncomp/HWZ-v0"])
def test_the_forecast_mode_passes_gymnasiums_sb3s_and_pettingzoos_checks(env_id, observation):
    """(Gymnasium's and SB3's checkers take every id in forecast mode, Dict observations:
    tests/envs/test_clients.py.)"""
    from gymnasium.utils.env_checker import check_env as gymnasium_check_env
    from stable_baselines3.common.env_checker import check_env as sb3_check_env

    options = {"wind_observation": "forecast", "observation": observation}
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        gymnasium_check_env(gymnasium.make(env_id, **options).unwrapped)
        sb3_check_env(gymnasium.make(env_id, **options))
    assert [str(w.message) for w in caught] == []
    parallel = ballooncomp.make_parallel(env_id, num_balloons=3, observe_others=True, **options)
    parallel_api_test(parallel, num_cycles=30)
