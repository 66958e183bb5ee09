"""A hot-air balloon that answers late: the burner heats the envelope, the envelope's lift follows
its temperature against the ambient air's, and the balloon's vertical speed follows its lift
through its inertia and drag.

The model is T. Badgwell's hot-air balloon model of a Head Balloons AX7-77 (2,180 m³; APMonitor
course material, 2017), written in SI units with a tabulated atmosphere instead of a linear one,
and fuel that is burnt (docs/uncertainty.md, "The thermal balloon", gives the equations and the
sources of every parameter). Per balloon the state is its vertical speed (m/s), the mean
temperature of the air in the envelope (K) and the propane left (kg); the world keeps them beside
the positions. A step of ``step_s`` seconds is integrated in substeps of at most
:data:`MAX_SUBSTEP_S` (semi-implicit Euler: the speed's time constant is about 20 s; the
envelope's cooling exactly over each substep, so that no time constant makes it unstable),
the speed held within ±:data:`MAX_SPEED_MS`.

Actions: with two, 0 idle and 1 burn; with three, 0 vent (the parachute valve open), 1 idle,
2 burn. A burn runs the burner for ``burn_s`` seconds of the step (the whole step by default);
the burner does nothing once the envelope is at its ``max_temperature_c`` or the fuel is gone.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ballooncomp.world.site import Site

GRAVITY = 9.80665  # m/s²
R_AIR = 287.05  # J/(kg·K), dry air
CP_AIR = 1005.0  # J/(kg·K)
KELVIN = 273.15
#: the longest integration substep, seconds
MAX_SUBSTEP_S = 1.0
#: the fastest a thermal balloon moves, m/s: a cold envelope falls without limit in the model,
#: where a real one becomes a parachute (and no pilot lets it get cold)
MAX_SPEED_MS = 20.0
#: the ISA's sea-level pressure (Pa), temperature (K) and tropospheric lapse rate (K/m)
ISA_PRESSURE, ISA_TEMPERATURE, ISA_LAPSE = 101_325.0, 288.15, 0.0065
#: the altitude levels the ambient air is tabulated at over the site
AMBIENT_LEVELS = 257

#: burner and vent per action: with 2 actions (idle, burn), with 3 (vent, idle, burn)
BURNER = {2: np.array([0.0, 1.0]), 3: np.array([0.0, 0.0, 1.0])}
VENT = {2: np.array([0.0, 0.0]), 3: np.array([1.0, 0.0, 0.0])}


@dataclass(frozen=True)
class Envelope:
    """A hot-air balloon's physical parameters (defaults: an AX-7 of 2,180 m³ after Badgwell)."""

    volume_m3: float = 2180.0
    #: everything but the air inside and the propane: envelope, basket, burner, tanks, crew
    mass_kg: float = 467.0
    fuel_kg: float = 57.0  # three 10-gallon cylinders
    #: heat the envelope's air absorbs while the burner burns
    heating_w: float = 1.26e6
    #: propane the burner burns while it burns (1.26 MW absorbed at 70 % of 46 MJ/kg)
    fuel_use_kg_s: float = 0.039
    loss_time_s: float = 600.0  # the envelope's cooling time constant
    vent_time_s: float = 150.0  # the extra cooling time constant with the parachute valve open
    drag_area_m2: float = 37.0  # drag coefficient × area, vertical motion
    max_temperature_c: float = 120.0  # the burner is not used above it
    burn_s: float | None = None  # seconds of burner in a burn step; None: the whole step


@dataclass(frozen=True)
class Ambient:
    """The ambient air over a site: temperature (K) and density (kg/m³) at cube altitudes."""

    z: np.ndarray  # (L,) cube altitudes, increasing, from below 0 to above 1
    temperature_k: np.ndarray
    density: np.ndarray

    @classmethod
    def from_temperatures(
        cls, site: Site, height_m: np.ndarray, temperature_k: np.ndarray
    ) -> Ambient:
        """Air of the given temperatures at heights (m MSL; held constant beyond the ends), its
        pressure hydrostatic from the ISA's at the site's floor."""
        depth = site.depth_m
        z = np.linspace(-0.1, 1.1, AMBIENT_LEVELS)
        heights = site.altitude_m(z)
        temperature = np.interp(heights, height_m, temperature_k)
        floor_pressure = ISA_PRESSURE * (1 - ISA_LAPSE * site.floor_m / ISA_TEMPERATURE) ** (
            GRAVITY / (R_AIR * ISA_LAPSE)
        )
        # d ln p / dh = -g / (R T), integrated by the trapezoid rule from the floor (z = 0)
        rate = -GRAVITY / (R_AIR * temperature)
        steps = np.diff(z) * depth * (rate[1:] + rate[:-1]) / 2
        log_p = np.concatenate([[0.0], np.cumsum(steps)])
        log_p -= np.interp(0.0, z, log_p)
        pressure = floor_pressure * np.exp(log_p)
        return cls(z, temperature, pressure / (R_AIR * temperature))

    @classmethod
    def standard(cls, site: Site) -> Ambient:
        """The International Standard Atmosphere's troposphere."""
        heights = site.altitude_m(np.array([-0.1, 1.1]))
        return cls.from_temperatures(site, heights, ISA_TEMPERATURE - ISA_LAPSE * heights)

    def at(self, z: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Temperature and density at cube altitudes ``z``."""
        return np.interp(z, self.z, self.temperature_k), np.interp(z, self.z, self.density)


class ThermalBalloon:
    """The vertical motion of hot-air balloons over a site: :meth:`fly` integrates one step."""

    def __init__(self, envelope: Envelope, site: Site, ambient: Ambient, actions: int) -> None:
        self.envelope, self.site, self.ambient = envelope, site, ambient
        self.substeps = max(1, math.ceil(site.step_s / MAX_SUBSTEP_S - 1e-9))
        self.dt = site.step_s / self.substeps
        burn_s = site.step_s if envelope.burn_s is None else min(envelope.burn_s, site.step_s)
        #: the fraction of each substep the burner runs in a burn step
        starts = np.arange(self.substeps) * self.dt
        self._burning = np.clip((burn_s - starts) / self.dt, 0.0, 1.0)
        self.burner, self.vent = BURNER[actions], VENT[actions]
        self.max_temperature = envelope.max_temperature_c + KELVIN

    def hover_temperature(self, z: np.ndarray, fuel_kg: np.ndarray | float) -> np.ndarray:
        """The envelope temperature at which a balloon at ``z`` floats (K): its weight (mass,
        fuel and the envelope's air) equals the air it displaces."""
        ambient, density = self.ambient.at(np.asarray(z, dtype=np.float64))
        lift_ratio = (self.envelope.mass_kg + fuel_kg) / (density * self.envelope.volume_m3)
        return ambient / (1.0 - lift_ratio)

    def fly(
        self,
        z: np.ndarray,
        speed: np.ndarray,
        temperature: np.ndarray,
        fuel: np.ndarray,
        actions: np.ndarray,
    ) -> np.ndarray:
        """One step from cube altitudes ``z``: ``speed`` (m/s), ``temperature`` (K) and ``fuel``
        (kg) updated in place; returns the climb, cube units."""
        env = self.envelope
        burn, vent = self.burner.take(actions), self.vent.take(actions)
        depth, dt = self.site.depth_m, self.dt
        height = np.zeros_like(speed)  # metres climbed this step
        for share in self._burning:
            ambient, density = self.ambient.at(z + height / depth)
            on = burn * share * ((temperature < self.max_temperature) & (fuel > 0))
            air = density * env.volume_m3 * ambient / temperature  # the envelope's air, kg
            mass = env.mass_kg + fuel + air
            lift = GRAVITY * (density * env.volume_m3 - mass)
            drag = 0.5 * density * env.drag_area_m2 * speed * np.abs(speed)
            speed += dt * (lift - drag) / mass
            np.clip(speed, -MAX_SPEED_MS, MAX_SPEED_MS, out=speed)
            height += dt * speed
            rate = 1.0 / env.loss_time_s + vent / env.vent_time_s  # the excess decays at it
            heated = dt * on * env.heating_w / (air * CP_AIR)
            temperature[...] = ambient + (temperature - ambient) * np.exp(-dt * rate) + heated
            np.maximum(fuel - dt * on * env.fuel_use_kg_s, 0.0, out=fuel)
        return height / depth
