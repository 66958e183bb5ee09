"""The thermal balloon's physics against hand calculations and what pilots report: its hover
temperature, the lag and overshoot of its answers to the burner, its sink rates and endurance."""

from __future__ import annotations

import numpy as np
import pytest

from ballooncomp.world import Ambient, Envelope, Site, ThermalBalloon
from ballooncomp.world.thermal import GRAVITY, R_AIR

# one-second steps over a 4 km column from sea level: a pilot's schedule second by second
SITE = Site(size_m=10_000.0, floor_m=0.0, ceiling_m=4000.0, step_s=1.0)
IDLE, BURN = 1, 2  # of three actions: vent, idle, burn


def balloon(**envelope) -> ThermalBalloon:
    return ThermalBalloon(Envelope(**envelope), SITE, Ambient.standard(SITE), actions=3)


def fly(thermal: ThermalBalloon, schedule, seconds: int, z0: float = 0.1) -> dict:
    """Fly ``schedule(t) → action`` from rest at the hover temperature: per second the
    altitude (m), speed (m/s), envelope temperature (°C) and fuel (kg)."""
    z = np.array([z0])
    fuel = np.array([thermal.envelope.fuel_kg])
    temperature = thermal.hover_temperature(z, fuel).copy()
    speed = np.zeros(1)
    track = {"height": [], "speed": [], "temperature": [], "fuel": []}
    for t in range(seconds):
        z += thermal.fly(z, speed, temperature, fuel, np.array([schedule(t)]))
        track["height"].append(z[0] * SITE.depth_m)
        track["speed"].append(speed[0])
        track["temperature"].append(temperature[0] - 273.15)
        track["fuel"].append(fuel[0])
    return {name: np.array(values) for name, values in track.items()}


def duty(fraction: float, period: int = 10):
    """Burn the first ``fraction`` of every ``period`` seconds."""
    return lambda t: BURN if t % period < round(fraction * period) else IDLE


def test_the_standard_atmosphere_has_the_isa_densities():
    ambient = Ambient.standard(SITE)
    temperature, density = ambient.at(SITE.altitude_to_cube(np.array([0.0, 1000.0, 3000.0])))
    np.testing.assert_allclose(temperature, [288.15, 281.65, 268.65])
    # the ISA tables: 1.2250, 1.1117 and 0.9093 kg/m³
    np.testing.assert_allclose(density, [1.2250, 1.1117, 0.9093], atol=5e-4)


def test_a_sounding_s_temperatures_give_its_pressures_hydrostatically():
    """Norman, 22 May 2011 12Z: 966 hPa at 345 m and 890 hPa at 1054 m, 22.2 °C to 20.0 °C."""
    site = Site(size_m=10_000.0, floor_m=345.0, ceiling_m=1845.0, step_s=1.0)
    heights = np.array([345.0, 462.0, 610.0, 720.0, 914.0, 995.0, 1054.0])
    celsius = np.array([22.2, 21.4, 20.8, 20.4, 19.3, 18.8, 20.0])
    ambient = Ambient.from_temperatures(site, heights, celsius + 273.15)
    temperature, density = ambient.at(site.altitude_to_cube(np.array([345.0, 1054.0])))
    pressure = density * R_AIR * temperature
    assert pressure[1] / pressure[0] == pytest.approx(890.0 / 966.0, rel=1e-3)
    assert temperature[1] - 273.15 == pytest.approx(20.0, abs=0.05)  # on the site's table


def test_the_hover_temperature_balances_weight_and_buoyancy_by_hand():
    thermal = balloon()
    # sea level, ISA: the displaced air 1.225 × 2180 = 2670.5 kg carries 524 kg and the hot
    # air, so T_inside = 288.15 / (1 − 524 / 2670.5) = 358.5 K, 85.4 °C (Badgwell's 85 °C)
    hover = thermal.hover_temperature(np.array([0.0]), 57.0)[0]
    assert hover == pytest.approx(288.15 / (1 - 524 / (1.225 * 2180)), rel=1e-4)
    assert 80 <= hover - 273.15 <= 95  # what pilots and models report: 80–95 °C
    # at that temperature it floats: idle, only its cooling (70.4 K / 600 s = 0.117 K/s) sinks
    # it; lift falls by g ρ V T_a / T² = 58.7 N per kelvin, 6.89 N/s, over the 2670.5 kg moved:
    # after 10 s, v = −0.00258 m/s³ × 10² / 2 = −0.129 m/s
    z, fuel = np.array([0.0]), np.array([57.0])
    temperature, speed = np.array([hover]), np.zeros(1)
    for _ in range(10):
        z += thermal.fly(z, speed, temperature, fuel, np.array([IDLE]))
    lift_per_kelvin = GRAVITY * 1.225 * 2180 * 288.15 / hover**2
    expected = -lift_per_kelvin * (hover - 288.15) / 600.0 / (1.225 * 2180) * 10**2 / 2
    assert expected == pytest.approx(-0.129, rel=0.01)
    assert speed[0] == pytest.approx(expected, rel=0.15)


def test_a_short_burn_is_answered_a_minute_or_more_later():
    """A 10 s full burn from hover, then the burner at the hover duty: the climb peaks 60–90 s
    after the burn began (the lag pilots fly with), not at its end."""
    thermal = balloon()
    track = fly(thermal, lambda t: BURN if t < 10 else duty(0.2)(t), 300)
    peak = int(np.argmax(track["speed"])) + 1
    assert 60 <= peak <= 90
    assert track["speed"][9] < 0.3 * track["speed"].max()  # little climb at the burn's end


def test_a_climb_goes_on_long_after_the_burner_stops():
    """Climbing at about 5 m/s, the burner off: it climbs on for one to three minutes."""
    thermal = balloon()
    climb = fly(thermal, duty(0.3), 150)
    assert 4.0 <= climb["speed"][-1] <= 6.5
    track = fly(thermal, lambda t: duty(0.3)(t) if t < 150 else IDLE, 500)
    coast = int(np.argmax(track["speed"][150:] < 0))
    assert 60 <= coast <= 180
    assert track["height"].max() - track["height"][149] > 200  # it overshoots


def test_idle_sinks_like_a_rapid_descent_and_the_vent_sinks_faster():
    """From hover, burner off: about 3.6 m/s (700 ft/min, a rapid descent) after a minute."""
    thermal = balloon()
    idle = fly(thermal, lambda t: IDLE, 60, z0=0.9)
    vent = fly(thermal, lambda t: 0, 60, z0=0.9)
    assert -4.5 <= idle["speed"][-1] <= -2.5
    assert vent["speed"][-1] < 1.5 * idle["speed"][-1]


def test_fuel_lasts_about_two_hours_at_the_hover_duty():
    thermal = balloon()
    track = fly(thermal, duty(0.2), 2 * 3600)
    burnt = 57.0 - track["fuel"][-1]
    assert burnt == pytest.approx(0.2 * 0.039 * 7200, rel=1e-6)  # burnt while burning only
    assert 1.6 <= 57.0 / (0.2 * 0.039) / 3600 <= 2.4


def test_the_burner_stops_at_the_maximum_temperature_and_without_fuel():
    thermal = balloon(max_temperature_c=100.0)
    track = fly(thermal, lambda t: BURN, 120)
    assert track["temperature"].max() < 100.0 + 0.6  # one second's heating above, at most
    dry = fly(balloon(fuel_kg=0.5), lambda t: BURN, 60)
    assert dry["fuel"][-1] == 0.0
    assert dry["temperature"][-1] < dry["temperature"].max()  # then it cools


def test_a_burn_step_burns_for_burn_s_of_it():
    site = Site(size_m=10_000.0, floor_m=0.0, ceiling_m=4000.0, step_s=30.0)
    thermal = ThermalBalloon(Envelope(burn_s=6.0), site, Ambient.standard(site), actions=2)
    fuel = np.array([57.0])
    z, speed = np.array([0.1]), np.zeros(1)
    temperature = thermal.hover_temperature(z, fuel).copy()
    thermal.fly(z, speed, temperature, fuel, np.array([1]))  # of two actions: 1 burns
    assert 57.0 - fuel[0] == pytest.approx(6.0 * 0.039)


def test_any_cooling_time_constant_is_stable_and_the_speed_is_bounded():
    """The envelope's cooling is integrated exactly: a vent of 0.01 s cools it to the ambient
    air, never below nor to a blow-up; a cold envelope falls at most MAX_SPEED_MS."""
    from ballooncomp.world.thermal import MAX_SPEED_MS

    thermal = balloon(vent_time_s=0.01, loss_time_s=0.01)
    track = fly(thermal, lambda t: 0, 600, z0=1.0)  # vent, from the top
    ambient = thermal.ambient.at(SITE.altitude_to_cube(track["height"]))[0] - 273.15
    assert np.all(np.isfinite(track["temperature"]))
    np.testing.assert_allclose(track["temperature"], ambient, atol=0.5)
    assert track["speed"].min() > -MAX_SPEED_MS  # drag holds this one at about 18 m/s
    heavy = balloon(mass_kg=1500.0, vent_time_s=0.01, loss_time_s=0.01)  # would fall at 26 m/s
    heavy = fly(heavy, lambda t: 0, 300, z0=1.0)
    assert heavy["speed"].min() == -MAX_SPEED_MS
