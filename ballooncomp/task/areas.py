"""Areas in the cube: scoring areas, prohibited zones, declared airspaces.

Two shapes, both batched over axis-first coordinates (3, ...) like the world's: a vertical
:class:`Cylinder` (a circle on the map between a floor and a ceiling) and an axis-aligned
:class:`Box`. Each has a pydantic config for scenario files (``{kind: cylinder, center: [x, y],
radius: r, floor: 0, ceiling: 1}`` or ``{kind: box, low: [x, y, z], high: [x, y, z]}``) that
builds it, and an observation vector of 7 numbers, so that a task can show its areas to the
pilot whatever their kinds.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Annotated, Literal

import numpy as np
from pydantic import Field, model_validator

from ballooncomp.core.errors import FieldProblem
from ballooncomp.core.schema import LISTS, StrictModel
from ballooncomp.task.contract import Point, Unit

#: numbers per area in an observation: kind (0 cylinder, 1 box), then the shape's six
AREA_SIZE = 7


@dataclass(frozen=True)
class Cylinder:
    """A vertical cylinder: ``center`` (x, y), ``radius``, between ``floor`` and ``ceiling``."""

    center: tuple[float, float]
    radius: float
    floor: float = 0.0
    ceiling: float = 1.0
    role: str = "scoring"  # what figures call it: scoring, prohibited, airspace

    def contains(self, coords: np.ndarray, horizontal: bool = False) -> np.ndarray:
        """Whether each position (3, ...) lies inside (on the map only, with ``horizontal``)."""
        dx, dy = coords[0] - self.center[0], coords[1] - self.center[1]
        inside = dx * dx + dy * dy <= self.radius * self.radius
        if horizontal:
            return inside
        return inside & (coords[2] >= self.floor) & (coords[2] <= self.ceiling)

    def vector(self) -> list[float]:
        return [0.0, *self.center, self.radius, 0.0, self.floor, self.ceiling]


@dataclass(frozen=True)
class Box:
    """An axis-aligned box from ``low`` to ``high`` (x, y, z)."""

    low: tuple[float, float, float]
    high: tuple[float, float, float]
    role: str = "scoring"

    def contains(self, coords: np.ndarray, horizontal: bool = False) -> np.ndarray:
        axes = 2 if horizontal else 3
        inside = np.ones(np.shape(coords[0]), dtype=bool)
        for axis in range(axes):
            inside &= (coords[axis] >= self.low[axis]) & (coords[axis] <= self.high[axis])
        return inside

    def vector(self) -> list[float]:
        return [
            1.0,
            self.low[0],
            self.low[1],
            self.high[0],
            self.high[1],
            self.low[2],
            self.high[2],
        ]


Area = Cylinder | Box


class CylinderConfig(StrictModel):
    """A vertical cylinder in a scenario file."""

    kind: Literal["cylinder"] = "cylinder"
    center: Annotated[tuple[Unit, Unit], LISTS] = Field(description="its centre (x, y)")
    radius: float = Field(gt=0, le=2, description="its radius, cube units")
    floor: Unit = Field(0.0, description="its lowest altitude")
    ceiling: Unit = Field(1.0, description="its highest altitude")

    @model_validator(mode="after")
    def _ordered(self) -> CylinderConfig:
        if self.floor > self.ceiling:
            raise FieldProblem.at(("floor",), f"{self.floor} is above the ceiling {self.ceiling}")
        return self

    def build(self, role: str = "scoring") -> Cylinder:
        return Cylinder(tuple(self.center), self.radius, self.floor, self.ceiling, role)


class BoxConfig(StrictModel):
    """An axis-aligned box in a scenario file."""

    kind: Literal["box"] = "box"
    low: Point = Field(description="its lowest corner (x, y, z)")
    high: Point = Field(description="its highest corner (x, y, z)")

    @model_validator(mode="after")
    def _ordered(self) -> BoxConfig:
        if any(lo > hi for lo, hi in zip(self.low, self.high, strict=True)):
            raise FieldProblem.at(
                (), f"low {list(self.low)} exceeds high {list(self.high)} on an axis"
            )
        return self

    def build(self, role: str = "scoring") -> Box:
        return Box(tuple(self.low), tuple(self.high), role)


AreaConfig = Annotated[CylinderConfig | BoxConfig, Field(discriminator="kind")]


def areas_vector(areas: list[Area]) -> np.ndarray:
    """The areas as one observation vector, AREA_SIZE numbers each, float32."""
    return np.array([number for area in areas for number in area.vector()], dtype=np.float32)


def inside_any(areas: list[Area], coords: np.ndarray, horizontal: bool = False) -> np.ndarray:
    """Whether each position lies inside at least one of ``areas`` (none: nowhere)."""
    inside = np.zeros(np.shape(coords[0]), dtype=bool)
    for area in areas:
        inside |= area.contains(coords, horizontal)
    return inside
