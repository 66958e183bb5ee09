"""A sounding: the wind above one place, as horizontally uniform layers over the site."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Literal

import numpy as np
from pydantic import Field

from ballooncomp.weather.configs.files import (
    MAX_LEVELS,
    FileWind,
    cached,
    cover,
    file_key,
    require_site,
    to_cube,
)
from ballooncomp.weather.formats import SoundingFormat, described, read_sounding
from ballooncomp.weather.profile import Profile
from ballooncomp.world import LayerWind, Site, WindField, with_table


class SoundingWindConfig(FileWind):
    """A sounding: horizontally uniform layers, linear in altitude on u and v."""

    kind: Literal["sounding"] = "sounding"
    format: SoundingFormat = Field(
        "auto",
        description=f"{described('sounding')}; auto by suffix",
    )
    heights: Literal["msl", "agl"] = Field(
        "msl", description="what the file's heights measure from: mean sea level or the ground"
    )
    levels: Annotated[int, Field(ge=2, le=MAX_LEVELS)] | None = Field(
        None,
        description="resample to this many evenly spaced layers (default: the sounding's own levels within the site, with its floor and ceiling)",
    )
    lookup: Literal["linear", "nearest"] = Field(
        "linear", description="linear in altitude between layers, or the nearest layer"
    )

    def profile(self) -> Profile:
        return cached(("sounding", self.format, *file_key(self.file)), self._read)

    def _read(self) -> Profile:
        return read_sounding(self.file, self.format)

    def surface_m(self) -> float | None:
        return None if self.heights == "agl" else self.profile().surface_m

    def air_temperature(self, site: Site) -> tuple[np.ndarray, np.ndarray] | None:
        profile = self.profile()
        if profile.temperature_c is None:
            return None
        known = np.isfinite(profile.temperature_c)
        if not known.any():
            return None
        return self._heights(site)[known], profile.temperature_c[known] + 273.15

    def layers(self, site: Site) -> np.ndarray:
        """The layers' cube altitudes: ``levels`` evenly spaced, or the sounding's own levels
        within the site with its floor (0) and ceiling (1)."""
        if self.levels is not None:
            return np.linspace(0.0, 1.0, self.levels)
        z = site.altitude_to_cube(self._heights(site))
        return np.concatenate([[0.0], z[(z > 0.0) & (z < 1.0)], [1.0]])

    def _heights(self, site: Site) -> np.ndarray:
        offset = site.ground_m if self.heights == "agl" else 0.0
        return self.profile().height_m + offset

    def build(self, site: Site | None = None) -> WindField:
        site = require_site(site, "sounding")
        profile = self.profile()
        heights = self._heights(site)
        cover(heights[0], heights[-1], site, self.extend, f"the sounding {Path(self.file).name}")
        z = self.layers(site)
        altitudes = site.altitude_m(z)
        u, v = (
            np.interp(altitudes, heights, profile.u_ms),
            np.interp(altitudes, heights, profile.v_ms),
        )
        field = LayerWind(z, np.zeros(len(z)), np.zeros(len(z)), lookup=self.lookup)
        return with_table(field, to_cube(u, v, site, f"the sounding {Path(self.file).name}"))
