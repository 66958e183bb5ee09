"""Measured and forecast winds: sounding and model-grid readers, and wind profiles.

Readers turn files into :class:`Profile` objects (heights in metres above mean sea level, wind in
m/s towards east and north); :mod:`ballooncomp.scenario` maps them onto a site's cube. Imports
numpy and the core only; xarray (the ``[weather]`` extra) only when a model grid is read.
"""

from ballooncomp.weather.profile import Profile
from ballooncomp.weather.sounding import read_csv, read_sounding, read_wyoming

__all__ = ["Profile", "read_csv", "read_sounding", "read_wyoming"]
