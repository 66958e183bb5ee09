"""A wind profile: wind against height, as a sounding or a model column gives it."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ballooncomp.world.site import KNOT


def from_direction(direction_deg: np.ndarray, speed: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(u, v) towards east and north from the direction the wind comes *from* (degrees
    clockwise from north) and its speed: wind from 180° (south) blows north, +v."""
    theta = np.deg2rad(np.asarray(direction_deg, dtype=np.float64))
    speed = np.asarray(speed, dtype=np.float64)
    return -speed * np.sin(theta), -speed * np.cos(theta)


def to_direction(u: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The inverse of :func:`from_direction`: (direction from, in [0, 360), speed)."""
    direction = np.rad2deg(np.arctan2(-np.asarray(u), -np.asarray(v))) % 360.0
    return direction, np.hypot(u, v)


@dataclass(frozen=True)
class Profile:
    """Wind at strictly increasing heights (m above mean sea level), in m/s towards east (u)
    and north (v). ``surface_m`` is the ground under the launch, where the sounding starts."""

    height_m: np.ndarray
    u_ms: np.ndarray
    v_ms: np.ndarray
    surface_m: float
    label: str = ""
    #: the air's temperature at each level, °C (NaN where the file gives none); None: no column
    temperature_c: np.ndarray | None = None

    def __post_init__(self) -> None:
        if len(self.height_m) < 1 or np.any(np.diff(self.height_m) <= 0):
            raise ValueError("a profile needs at least one level, heights strictly increasing")

    @classmethod
    def from_wind(
        cls,
        height_m: np.ndarray,
        direction_deg: np.ndarray,
        speed_ms: np.ndarray,
        surface_m: float | None = None,
        label: str = "",
    ) -> Profile:
        u, v = from_direction(direction_deg, speed_ms)
        height_m = np.asarray(height_m, dtype=np.float64)
        surface = float(height_m[0]) if surface_m is None else float(surface_m)
        return cls(height_m, u, v, surface, label)

    @property
    def direction_deg(self) -> np.ndarray:
        """The direction the wind comes from at each level, degrees clockwise from north."""
        return to_direction(self.u_ms, self.v_ms)[0]

    @property
    def speed_ms(self) -> np.ndarray:
        return np.hypot(self.u_ms, self.v_ms)

    @property
    def speed_kt(self) -> np.ndarray:
        return self.speed_ms / KNOT

    @property
    def top_m(self) -> float:
        return float(self.height_m[-1])

    def at(self, height_m: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(u, v) at the given heights, linear in height on u and v (never on the angle, so
        winds from 350° and 10° average to one from the north); constant beyond the ends."""
        height_m = np.asarray(height_m, dtype=np.float64)
        return (
            np.interp(height_m, self.height_m, self.u_ms),
            np.interp(height_m, self.height_m, self.v_ms),
        )
