"""Uncertain wind: per-layer errors correlated in altitude, a drift in time, ensembles of
soundings, all drawn from the environment's seeded generator; sites and their units."""

from __future__ import annotations

import numpy as np
import pytest

import ballooncomp
from ballooncomp import ConfigError, load_scenario
from ballooncomp.world import LayerWind, Site, WindRandomization, World
from ballooncomp.world.schedule import layer_basis


def layers(count: int = 11, speed: float = 0.02) -> LayerWind:
    return LayerWind(np.linspace(0, 1, count), np.zeros(count), np.full(count, speed))


def drawn_tables(randomization: WindRandomization, seed: int, envs: int = 4) -> np.ndarray:
    world = World(layers(), num_envs=envs, randomization=randomization)
    rngs = [np.random.default_rng([seed, env]) for env in range(envs)]
    world.reset(slice(None), np.array([0.5, 0.5, 0.5]), 0.1, rngs)
    return world.tables.copy()


def test_layer_errors_are_reproducible_by_seed_and_differ_between_seeds():
    randomization = WindRandomization(layer_rotation_deg=20, layer_speed_sd=0.2, correlation=0.3)
    first, again, other = (drawn_tables(randomization, seed) for seed in (3, 3, 4))
    np.testing.assert_array_equal(first, again)
    assert not np.allclose(first, other)
    assert not np.allclose(first[0], first[1])  # each environment its own draw


def test_layer_errors_follow_their_correlation_length():
    def spread(length: float) -> float:
        """Mean |angle difference| between neighbouring layers over many draws, degrees."""
        randomization = WindRandomization(layer_rotation_deg=20, correlation=length)
        angles = np.angle(drawn_tables(randomization, 0, envs=200), deg=True)
        return float(np.abs(np.diff(angles, axis=1)).mean())

    assert spread(100.0) < 1.0  # the column turns together: 20° × √(1 − e^(−0.002)) × 0.8 ≈ 0.7°
    assert spread(0.01) > 10.0  # neighbours 0.1 apart are independent
    # the AR(1) sequence has unit variance and correlation exp(−|Δz|/L) between any two levels
    levels = np.array([0.0, 0.2, 0.5])
    _, mixing = layer_basis(levels.tobytes(), 0.2)
    covariance = mixing @ mixing.T
    np.testing.assert_allclose(covariance, np.exp(-np.abs(levels[:, None] - levels) / 0.2))


def test_speed_errors_stay_within_their_clip():
    randomization = WindRandomization(layer_speed_sd=0.5)
    speeds = np.abs(drawn_tables(randomization, 1, envs=300)) / 0.02
    assert speeds.min() >= 0.0 and speeds.max() <= 2.5 + 1e-12
    assert randomization.largest_factor == pytest.approx(2.5)


def test_a_drift_turns_the_wind_linearly_in_time():
    randomization = WindRandomization(drift_deg=30, drift_speed=0.5, drift_steps=10)
    world = World(layers(), num_envs=3, randomization=randomization, max_steps=100)
    rngs = [np.random.default_rng([9, env]) for env in range(3)]
    world.reset(slice(None), np.array([0.5, 0.5, 0.5]), 0.0, rngs)
    start = world.tables.copy()
    np.testing.assert_allclose(start, 0.02)  # no drift yet
    for _ in range(10):
        world.step(np.ones((3, 1), dtype=np.intp))
    turned = np.angle(world.tables[:, 0], deg=True)
    assert np.abs(turned).max() <= 30 + 1e-9 and np.abs(turned).min() > 0
    ratio = np.abs(world.tables[:, 0]) / 0.02
    assert (ratio >= 0.5 - 1e-12).all() and (ratio <= 1.5 + 1e-12).all()
    # the drift is linear: after 5 more steps the angle has grown by half as much again
    for _ in range(5):
        world.step(np.ones((3, 1), dtype=np.intp))
    np.testing.assert_allclose(np.angle(world.tables[:, 0], deg=True), 1.5 * turned)


def test_old_randomisation_draws_are_unchanged():
    """The per-layer and drift draws come after the old ones: seeded episodes stay the same."""
    old = WindRandomization(rotation_deg=90, speed_scale=(0.5, 1.5), noise=0.01)
    new = WindRandomization(rotation_deg=90, speed_scale=(0.5, 1.5), noise=0.01, layer_speed_sd=0.1)
    a = old.draw(np.random.default_rng(7), np.zeros(4))
    b = new.draw(np.random.default_rng(7), np.zeros(4))
    assert a.factor == b.factor and np.array_equal(a.noise, b.noise)


def test_the_world_state_round_trips_every_draw():
    randomization = WindRandomization(layer_rotation_deg=10, drift_deg=10, drift_steps=5)
    world = World(layers(), num_envs=2, randomization=randomization)
    world.reset(
        slice(None), np.array([0.5, 0.5, 0.5]), 0.1, [np.random.default_rng(e) for e in range(2)]
    )
    world.step(np.ones((2, 1), dtype=np.intp))
    copy = World(layers(), num_envs=2, randomization=randomization)
    copy.restore(world.state())
    np.testing.assert_array_equal(copy.tables, world.tables)
    state = world.state()
    del state["profile"]
    with pytest.raises(ValueError, match="lacks 'profile'"):
        copy.restore(state)


def sounding_file(tmp_path, name: str, direction: float) -> str:
    path = tmp_path / name
    path.write_text(
        f"height_m,direction_deg,speed_ms\n0,{direction},5\n500,{direction},8\n2000,{direction},10\n"
    )
    return str(path)


def test_an_ensemble_of_soundings_is_drawn_per_episode(tmp_path):
    members = [
        {"kind": "sounding", "file": sounding_file(tmp_path, f"{d}.csv", d)} for d in (90, 180, 270)
    ]
    data = {
        "site": {"size_m": 10_000, "ceiling_m": 1000, "step_s": 60},
        "wind": {"kind": "ensemble", "members": members, "levels": 5},
        "task": {"id": "jdg"},
    }
    env = ballooncomp.make(load_scenario(data))
    seen = set()
    for seed in range(30):
        env.reset(seed=seed)
        wind = env.unwrapped.sim.world.tables[0, 0]
        seen.add(round(np.degrees(np.angle(wind))) % 360)  # blowing west, north or east
        member = int(env.unwrapped.sim.world.member[0])
        env.reset(seed=seed)
        assert env.unwrapped.sim.world.member[0] == member  # the same seed, the same member
    assert seen == {180, 90, 0}
    bad = {
        **data,
        "wind": {
            "kind": "ensemble",
            "members": [*members[:1], {"kind": "sounding", "file": "nope.csv"}],
        },
    }
    with pytest.raises(ConfigError, match=r"wind.members\[1\].file: file not found: nope.csv"):
        load_scenario(bad)


def test_site_units_by_hand():
    site = Site(size_m=8_000, floor_m=300, ceiling_m=1_300, step_s=30, ground_m=250)
    assert site.altitude_to_cube(800) == pytest.approx(0.5) and site.altitude_m(0.5) == 800
    assert site.vertical_to_cube(2.0) == pytest.approx(0.06)  # 2 m/s × 30 s / 1000 m
    np.testing.assert_allclose(site.wind_ms(site.wind_to_cube(3.0, -4.0)), [3.0, -4.0])
    assert site.result_text(0.0125, "distance") == "100 m"  # 0.0125 × 8 km
    assert site.result_text(10, "steps") == "5 min"
    assert site.result_text(0.01, "area") == "0.64 km²"
    assert (
        site.position_text(np.array([0.5, 0.25, 0.0]))
        == "4.00 km E, 2.00 km N, 300 m MSL (50 m AGL)"
    )


def test_a_sites_speeds_set_the_balloon_unless_it_gives_its_own(tmp_path):
    data = {
        "site": {
            "size_m": 10_000,
            "ceiling_m": 1500,
            "step_s": 60,
            "vertical_speed_ms": 2.0,
            "descent_speed_ms": 3.0,
        },
        "wind": {"kind": "sounding", "file": sounding_file(tmp_path, "s.csv", 180)},
        "task": {"id": "jdg"},
        "balloon": {"start": [0.5, 0.5, 0.5]},
    }
    scenario = load_scenario(data)
    assert scenario.balloon.vertical_speed == pytest.approx(0.08)  # 2 m/s × 60 s / 1500 m
    assert scenario.balloon.descent_ratio == pytest.approx(1.5)
    sim = ballooncomp.make(scenario).unwrapped.sim
    sim.reset(seed=0)
    sim.step(np.array([[0]]))  # descend: 3 m/s × 60 s = 180 m = 0.12
    assert sim.world.coords[2, 0, 0] == pytest.approx(0.5 - 0.12)
    assert load_scenario(data, vertical_speed=0.05).balloon.vertical_speed == 0.05  # a curriculum's
    with pytest.raises(ConfigError, match="site.ceiling_m: 100 must lie above floor_m 200"):
        load_scenario({**data, "site": {**data["site"], "floor_m": 200, "ceiling_m": 100}})


def test_the_whole_field_draws_are_the_uniforms_they_always_were():
    """One random() call per generator gives the very numbers three uniform() calls gave."""
    rng = np.random.default_rng(7)
    angle, scale = rng.uniform(-90, 90), rng.uniform(0.5, 1.5)
    noise = rng.uniform(-0.01, 0.01, size=(4, 2))
    drawn = WindRandomization(90, (0.5, 1.5), 0.01).draw(np.random.default_rng(7), np.zeros(4))
    assert drawn.factor == scale * np.exp(1j * np.deg2rad(angle))
    np.testing.assert_array_equal(drawn.noise, noise[:, 0] + 1j * noise[:, 1])


def ensemble_scenario(tmp_path) -> dict:
    members = [
        {"kind": "sounding", "file": sounding_file(tmp_path, f"{d}.csv", d)} for d in (90, 270)
    ]
    return {
        "site": {"size_m": 10_000, "ceiling_m": 1000, "step_s": 60},
        "wind": {"kind": "ensemble", "members": members, "levels": 5},
        "task": {"id": "jdg"},
        "actions": 3,
    }


def test_the_planner_plans_an_ensemble_on_its_members_mean(tmp_path):
    from ballooncomp.core.errors import UserError
    from ballooncomp.pilots.by_name import make_pilot
    from ballooncomp.pilots.planner import shortest_flight
    from ballooncomp.pilots.search import search_flight

    scenario = load_scenario(ensemble_scenario(tmp_path))
    with pytest.raises(UserError, match="this ensemble draws one of 2 per episode"):
        shortest_flight(scenario)  # the search itself plans one wind only
    # the members blow from 90° and 270°: their mean is calm, nothing reaches the goal, and
    # the planner flies the best attempt the cross-entropy search finds in the mean
    mean = scenario.build_forecast().wind
    np.testing.assert_allclose(mean.tables[0], scenario.build_wind().tables.mean(axis=0))
    expected = search_flight(scenario, wind=mean).actions
    np.testing.assert_array_equal(make_pilot("planner", scenario).plan[:-1], expected)


def test_steering_in_each_member_of_an_ensemble(tmp_path):
    from ballooncomp.report.wind import steering

    scenario = load_scenario(ensemble_scenario(tmp_path))
    east, _ = steering(scenario, 5, 2, member=0)  # from 90°: blows west
    west, _ = steering(scenario, 5, 2, member=1)
    assert east[0].drift.real < 0 < west[0].drift.real
    from ballooncomp.core.errors import UserError

    with pytest.raises(UserError, match="has 2 member"):
        steering(scenario, 5, 2, member=2)


def test_a_replay_finds_the_member_each_balloon_flew(tmp_path):
    from ballooncomp.pilots.by_name import make_pilot
    from ballooncomp.report.flights import fly_one
    from ballooncomp.viewer.model import Entry, scene

    scenario = load_scenario(ensemble_scenario(tmp_path))
    entries = []
    for seed in range(8):
        flight = fly_one(scenario, make_pilot("hover", scenario), seed)
        entries.append(Entry(f"seed {seed}", flight))
    data = scene("s", scenario, entries)
    for entry, balloon in zip(entries, data["balloons"], strict=True):
        moves = np.diff(entry.flight.positions[:, :2], axis=0)[: entry.flight.steps]
        np.testing.assert_allclose(np.array(balloon["felt"])[: len(moves)], moves, atol=1e-6)
    assert {b["member"] for b in data["balloons"]} == {0, 1}
