"""Time-varying wind: schedules over steps and per-episode randomisation."""

from __future__ import annotations

import numpy as np
import pytest

from ballooncomp.world import LayerWind, WindRandomization, WindSchedule, World


def layers(speed: float, direction: float = 0.0) -> LayerWind:
    return LayerWind([0.0, 1.0], [direction, direction], [speed, speed])


def test_hold_keeps_each_keyframe_until_the_next():
    schedule = WindSchedule([0, 10], [layers(0.01), layers(0.03)], "hold")
    tables = schedule.table_at(np.array([0, 9, 10, 50]))
    assert tables[:, 0].real == pytest.approx([0.01, 0.01, 0.03, 0.03])


def test_linear_blends_between_keyframes_and_holds_after_the_last():
    schedule = WindSchedule([0, 10], [layers(0.01), layers(0.03)], "linear")
    tables = schedule.table_at(np.array([0, 5, 10, 99]))
    assert tables[:, 0].real == pytest.approx([0.01, 0.02, 0.03, 0.03])


def test_schedule_rejects_other_stations():
    with pytest.raises(ValueError, match="same stations"):
        WindSchedule([0, 5], [layers(0.01), LayerWind([0.0, 0.5], [0, 0], [0.1, 0.1])])


def test_world_feels_the_scheduled_wind_of_its_own_step():
    schedule = WindSchedule([0, 2], [layers(0.01), layers(0.03)], "hold")
    world = World(schedule, num_envs=1, max_steps=10, actions=3)
    world.reset(slice(None), np.array([0.5, 0.5, 0.5]), 0.1)
    hold = np.array([[1]])
    xs = []
    for _ in range(4):
        world.step(hold)
        xs.append(world.coords[0, 0, 0])
    assert np.diff([0.5, *xs]) == pytest.approx([0.01, 0.01, 0.03, 0.03])


def test_observed_winds_are_those_of_the_coming_step():
    schedule = WindSchedule([0, 2], [layers(0.01), layers(0.02)], "hold")
    for envs in (1, 3):  # the scalar and the batched path
        world = World(schedule, num_envs=envs, max_steps=10, actions=3)
        world.reset(slice(None), np.array([0.5, 0.5, 0.5]), 0.1)
        hold = np.ones((envs, 1), dtype=int)
        for _ in range(4):
            shown = world.station_winds()[0, 0, 0]
            before = world.coords[0, 0, 0]
            world.step(hold)
            assert world.coords[0, 0, 0] - before == pytest.approx(shown)


def test_resetting_one_env_does_not_change_the_others_wind():
    schedule = WindSchedule([0, 3], [layers(0.01), layers(0.03)], "linear")
    world = World(schedule, num_envs=2, max_steps=10, actions=3)
    world.reset(slice(None), np.array([0.5, 0.5, 0.5]), 0.1)
    world.step(np.ones((2, 1), dtype=int))
    before = world.station_winds()[0].copy()
    world.reset(np.array([1]), np.array([0.5, 0.5, 0.5]), 0.1)
    assert np.array_equal(world.station_winds()[0], before)
    assert world.station_winds()[1, 0, 0] == pytest.approx(0.01)


def test_set_wind_replaces_the_wind_mid_episode_and_keeps_the_stations():
    world = World(layers(0.01), max_steps=10, actions=3)
    world.reset(slice(None), np.array([0.5, 0.5, 0.5]), 0.1)
    world.step(np.array([[1]]))
    world.set_wind(layers(0.04, direction=180))
    world.step(np.array([[1]]))
    assert world.coords[0, 0, 0] == pytest.approx(0.5 + 0.01 - 0.04)
    with pytest.raises(ValueError, match="same stations"):
        world.set_wind(LayerWind([0.0, 0.3, 1.0], [0, 0, 0], [0.1] * 3))


def test_randomisation_is_drawn_from_the_given_generator():
    randomization = WindRandomization(rotation_deg=90, speed_scale=(0.5, 1.5), noise=0.01)
    first = randomization.draw(np.random.default_rng(7), np.zeros(4))
    second = randomization.draw(np.random.default_rng(7), np.zeros(4))
    assert first[0] == second[0] and np.array_equal(first[1], second[1])
    assert abs(first[1].real).max() <= 0.01 and abs(first[1].imag).max() <= 0.01
    assert 0.5 <= abs(first[0]) <= 1.5


def test_randomised_world_gives_each_env_its_own_wind_and_repeats_under_a_seed():
    def episode_winds(seed: int) -> np.ndarray:
        world = World(layers(0.02), num_envs=3, randomization=WindRandomization(rotation_deg=180))
        rngs = [np.random.default_rng([seed, env]) for env in range(3)]
        world.reset(np.arange(3), np.array([0.5, 0.5, 0.5]), 0.1, rngs)
        return world.station_winds()

    winds = episode_winds(1)
    assert not np.allclose(winds[0], winds[1])
    assert np.allclose(np.hypot(winds[..., 0], winds[..., 1]), 0.02)  # a rotation keeps speed
    assert np.array_equal(winds, episode_winds(1))
