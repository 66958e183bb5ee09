"""The physical limits every number read from a wind file must respect.

A sounding or a model grid is a file from somewhere else: a damaged or hostile one can hold
``inf``, ``nan`` or ``1e30`` where a wind should be, and such a number flown would put balloons
at ``nan km E``. Each reader checks every value it uses against these limits, as the scenario's
own fields are checked, and refuses the first bad one naming the file, where in it (the line, or
the variable and cell) and the value. The limits are wide enough for any real atmosphere.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ballooncomp.core.errors import ConfigError
from ballooncomp.world.site import KNOT

#: the strongest wind read, m/s (no wind measured in the atmosphere has reached it)
MAX_WIND_MS = 150.0


@dataclass(frozen=True)
class Limit:
    """A closed range a value must lie in (NaN and infinities never do), and what it means."""

    low: float
    high: float
    meaning: str

    def holds(self, values: float | np.ndarray) -> np.ndarray:
        values = np.asarray(values, dtype=np.float64)
        return (values >= self.low) & (values <= self.high)  # False for NaN

    def check(self, value: float, where: str, fix: str = "correct it") -> float:
        """``value``, or a ConfigError naming ``where`` (the file and its place), the value,
        the range and ``fix``."""
        if not self.holds(value):
            raise ConfigError([f"{where} {value:g} {self.outside()}; {fix}"])
        return value

    def outside(self) -> str:
        return f"is not {self.meaning} ({self.low:g} to {self.high:g})"


#: heights above mean sea level: below the lowest pressure level a model extrapolates to in a
#: deep cyclone, above the top of any model or radiosonde
HEIGHT_M = Limit(-2_000.0, 100_000.0, "a height in metres above mean sea level")
#: the ground under a sounding: the range of the scenario's own ``site.ground_m``
GROUND_M = Limit(-500.0, 9_000.0, "a ground elevation in metres")
DIRECTION_DEG = Limit(0.0, 360.0, "a direction in degrees")
SPEED_MS = Limit(0.0, MAX_WIND_MS, "a wind speed in m/s")
SPEED_KT = Limit(0.0, MAX_WIND_MS / KNOT, "a wind speed in knots")
TEMPERATURE_C = Limit(-120.0, 70.0, "an air temperature in °C")
PRESSURE_HPA = Limit(0.001, 1_100.0, "a pressure in hPa")
LATITUDE_DEG = Limit(-90.0, 90.0, "a latitude in degrees")
LONGITUDE_DEG = Limit(-360.0, 360.0, "a longitude in degrees")
