"""The ``site:`` section of a scenario: the competition area in metres and seconds."""

from __future__ import annotations

from typing import Any, Literal

from pydantic import Field, model_validator

from ballooncomp.core.errors import FieldProblem
from ballooncomp.core.schema import StrictModel
from ballooncomp.world.site import Site


class SiteConfig(StrictModel):
    """The area a scenario's unit cube stands for. x runs east and y north over a square
    ``size_m`` on a side; z from ``floor_m`` to ``ceiling_m``; one step lasts ``step_s``."""

    name: str = Field("", description="the site's name, for figures and listings")
    size_m: float = Field(
        gt=0.0, le=5_000_000.0, description="the side of the square area, metres (x east, y north)"
    )
    floor_m: float = Field(
        0.0, ge=-500.0, le=30_000.0, description="altitude of the cube's floor, m"
    )
    ceiling_m: float = Field(gt=-500.0, le=30_000.0, description="altitude of the cube's top, m")
    altitudes: Literal["agl", "msl"] = Field(
        "agl",
        description="what floor_m and ceiling_m are measured from: the ground (agl) or mean sea level (msl)",
    )
    ground_m: float | None = Field(
        None,
        ge=-500.0,
        le=9_000.0,
        description="the ground's height above mean sea level, m (default: a sounding's surface, else 0)",
    )
    step_s: float = Field(gt=0.0, le=86_400.0, description="the duration of one step, seconds")
    vertical_speed_ms: float | None = Field(
        None,
        gt=0.0,
        le=50.0,
        description="the balloon's climb (and descent) speed, m/s; sets balloon.vertical_speed unless that is given",
    )
    descent_speed_ms: float | None = Field(
        None,
        gt=0.0,
        le=50.0,
        description="a descent speed other than the climb's, m/s (sets balloon.descent_ratio)",
    )
    latitude: float | None = Field(
        None, ge=-89.0, le=89.0, description="the area's centre, degrees north (for model grids)"
    )
    longitude: float | None = Field(
        None, ge=-180.0, le=360.0, description="the area's centre, degrees east (for model grids)"
    )

    @model_validator(mode="after")
    def _ordered(self) -> SiteConfig:
        if self.ceiling_m <= self.floor_m:
            raise FieldProblem.at(
                ("ceiling_m",),
                f"{self.ceiling_m:g} must lie above floor_m {self.floor_m:g}; give the top of "
                "the flying height",
            )
        if self.descent_speed_ms is not None and self.vertical_speed_ms is None:
            raise FieldProblem.at(
                ("vertical_speed_ms",), "is required with descent_speed_ms: give the climb speed"
            )
        return self

    def build(self, surface_m: float | None = None) -> Site:
        """The site; ``surface_m`` (a sounding's ground) is the ground when none is given."""
        ground = self.ground_m if self.ground_m is not None else (surface_m or 0.0)
        offset = ground if self.altitudes == "agl" else 0.0
        return Site(
            size_m=self.size_m,
            floor_m=self.floor_m + offset,
            ceiling_m=self.ceiling_m + offset,
            step_s=self.step_s,
            ground_m=ground,
            name=self.name,
            latitude=self.latitude,
            longitude=self.longitude,
        )


def derived_balloon(data: dict[str, Any]) -> dict[str, Any]:
    """Raw scenario data with ``balloon.vertical_speed`` (and ``descent_ratio``) filled in from
    the site's speeds in m/s, where the balloon does not give them. Bad values are left for
    validation to report."""
    site = data.get("site")
    if not isinstance(site, dict) or site.get("vertical_speed_ms") is None:
        return data
    try:
        climb, step = float(site["vertical_speed_ms"]), float(site["step_s"])
        depth = float(site["ceiling_m"]) - float(site.get("floor_m", 0.0))
        descent = float(site.get("descent_speed_ms") or climb)
    except (KeyError, TypeError, ValueError):
        return data
    if not (depth > 0 and climb > 0 and step > 0 and descent > 0):
        return data
    balloon = data.get("balloon", {})
    if not isinstance(balloon, dict):
        return data
    balloon = dict(balloon)
    balloon.setdefault("vertical_speed", climb * step / depth)
    balloon.setdefault("descent_ratio", descent / climb)
    return {**data, "balloon": balloon}
