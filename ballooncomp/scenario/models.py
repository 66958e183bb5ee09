"""Scenarios: validated descriptions of a competition (wind, balloon, task, time limit).

Load one with :func:`load_scenario` from a YAML, TOML or JSON file, a mapping, or the name of a
built-in (``"paper"``, ``"hwz"``, ``"xdt"``). Bad input raises :class:`ConfigError` with one
line per problem naming the field, the bad value and what to do; nothing starts.
"""

from __future__ import annotations

import itertools
from collections.abc import Mapping
from typing import Annotated, Any, Literal

import numpy as np
from pydantic import (
    BaseModel,
    ConfigDict,
    Field,
    ValidationError,
    model_serializer,
    model_validator,
)

from ballooncomp.core.errors import ConfigError, FieldProblem, problems
from ballooncomp.core.schema import LISTS, StrictModel
from ballooncomp.scenario.site import SiteConfig, derived_balloon
from ballooncomp.scenario.weather import (
    EnsembleWindConfig,
    ModelWindConfig,
    SoundingWindConfig,
)
from ballooncomp.task import Point, TaskConfig, Unit, registry
from ballooncomp.task.rules import RulesConfig
from ballooncomp.world import GridWind, LayerWind, Site, StationWind, WindField, WindSchedule
from ballooncomp.world.schedule import WindRandomization

Speed = Annotated[float, Field(ge=0.0, le=1.0)]
ClimbSpeed = Annotated[float, Field(gt=0.0, le=1.0)]
#: the most wind stations a field may have (each is in every balloon's observation: 5 floats)
MAX_STATIONS = 10_000
Convention = Literal["math", "meteorological"]

_CONVENTION = (
    "math: the direction the wind blows towards, counter-clockwise from +x (the paper's); "
    "meteorological: where it comes from, clockwise from north"
)


def _array_problems(name: str, values: Any, shape: tuple[int, ...]) -> list:
    fix = "give shape[0] × shape[1] × shape[2] values, indexed [ix][iy][iz]"
    try:
        actual = np.shape(values)
    except ValueError:  # ragged nested lists
        return [((name,), f"rows of unequal length, but shape is {shape}: {fix}")]
    if actual != shape:
        return [((name,), f"has shape {actual} but shape is {shape}: {fix}")]
    return []


class GridWindConfig(StrictModel):
    """A regular grid of stations, evenly spaced on [0, 1] per axis, ends included."""

    kind: Literal["grid"] = "grid"
    shape: Annotated[
        tuple[
            Annotated[int, Field(ge=1, le=MAX_STATIONS)],
            Annotated[int, Field(ge=1, le=MAX_STATIONS)],
            Annotated[int, Field(ge=1, le=MAX_STATIONS)],
        ],
        LISTS,
    ] = Field(description="stations per axis (x, y, z)")
    direction_deg: list[list[list[float]]] = Field(
        description="wind direction per station, degrees, [ix][iy][iz]"
    )
    speed: list[list[list[Speed]]] = Field(
        description="wind speed per station, cube units per step, [ix][iy][iz]"
    )
    convention: Convention = Field("math", description=_CONVENTION)
    lookup: Literal["nearest", "linear"] = Field(
        "nearest", description="nearest station (the paper's) or trilinear interpolation"
    )

    @model_validator(mode="after")
    def _shapes(self) -> GridWindConfig:
        count = int(np.prod(self.shape))
        if count > MAX_STATIONS:
            raise FieldProblem.at(
                ("shape",),
                f"{list(self.shape)} makes {count:,} stations, more than {MAX_STATIONS:,}; "
                "every station is in every observation: use fewer",
            )
        problems = _array_problems("direction_deg", self.direction_deg, self.shape)
        problems += _array_problems("speed", self.speed, self.shape)
        if problems:
            raise FieldProblem(problems)
        return self

    def build(self, site: Site | None = None) -> WindField:
        return GridWind(self.shape, self.direction_deg, self.speed, self.convention, self.lookup)


class StationsWindConfig(StrictModel):
    """Stations at explicit positions."""

    kind: Literal["stations"] = "stations"
    positions: list[Point] = Field(
        min_length=1, max_length=MAX_STATIONS, description="station positions in the cube"
    )
    direction_deg: list[float] = Field(description="wind direction per station, degrees")
    speed: list[Speed] = Field(description="wind speed per station, cube units per step")
    convention: Convention = Field("math", description=_CONVENTION)
    lookup: Literal["nearest", "idw"] = Field(
        "nearest", description="nearest station, or inverse-distance weighting"
    )
    power: float = Field(
        2.0, gt=0.0, le=64.0, description="the inverse-distance exponent (idw only), at most 64"
    )

    @model_validator(mode="after")
    def _lengths(self) -> StationsWindConfig:
        count = len(self.positions)
        problems = [
            (
                (name,),
                f"has {len(values)} values but there are {count} positions; give one per station",
            )
            for name, values in (("direction_deg", self.direction_deg), ("speed", self.speed))
            if len(values) != count
        ]
        if problems:
            raise FieldProblem(problems)
        return self

    def build(self, site: Site | None = None) -> WindField:
        return StationWind(
            self.positions, self.direction_deg, self.speed, self.convention, self.lookup, self.power
        )


class LayersWindConfig(StrictModel):
    """Horizontally uniform layers: one wind per altitude, as in a pilots' wind briefing."""

    kind: Literal["layers"] = "layers"
    altitudes: list[Unit] = Field(
        min_length=1, max_length=MAX_STATIONS, description="layer altitudes, increasing"
    )
    direction_deg: list[float] = Field(description="wind direction per layer, degrees")
    speed: list[Speed] = Field(description="wind speed per layer, cube units per step")
    convention: Convention = Field("math", description=_CONVENTION)
    lookup: Literal["nearest", "linear"] = Field(
        "nearest", description="nearest layer, or linear in altitude"
    )

    @model_validator(mode="after")
    def _layers(self) -> LayersWindConfig:
        count = len(self.altitudes)
        problems = [
            (
                (name,),
                f"has {len(values)} values but there are {count} altitudes; give one per layer",
            )
            for name, values in (("direction_deg", self.direction_deg), ("speed", self.speed))
            if len(values) != count
        ]
        if any(b <= a for a, b in zip(self.altitudes, self.altitudes[1:], strict=False)):
            problems.append((("altitudes",), f"must increase strictly, got {self.altitudes}"))
        if problems:
            raise FieldProblem(problems)
        return self

    def build(self, site: Site | None = None) -> WindField:
        return LayerWind(
            self.altitudes, self.direction_deg, self.speed, self.convention, self.lookup
        )


StaticWindConfig = Annotated[
    GridWindConfig | StationsWindConfig | LayersWindConfig | SoundingWindConfig,
    Field(discriminator="kind"),
]


class WindKeyframe(StrictModel):
    step: int = Field(ge=0, description="the step from which this wind applies")
    wind: StaticWindConfig


class ScheduleWindConfig(StrictModel):
    """Wind that changes over an episode: keyframes held or blended linearly."""

    kind: Literal["schedule"] = "schedule"
    interpolation: Literal["hold", "linear"] = Field(
        "hold", description="hold each keyframe until the next, or blend linearly"
    )
    keyframes: list[WindKeyframe] = Field(
        min_length=1, max_length=10_000, description="the first at step 0"
    )

    @model_validator(mode="after")
    def _keyframes(self) -> ScheduleWindConfig:
        steps = [frame.step for frame in self.keyframes]
        if steps[0] != 0 or any(b <= a for a, b in itertools.pairwise(steps)):
            raise FieldProblem.at(
                ("keyframes",), f"steps must start at 0 and increase, got {steps}"
            )
        if any(getattr(frame.wind, "needs_site", False) for frame in self.keyframes):
            return self  # in metres: checked when the scenario builds it with its site
        self.check_geometry(None)
        return self

    def check_geometry(self, site: Site | None) -> None:
        first = self.keyframes[0].wind.build(site)
        for number, frame in enumerate(self.keyframes[1:], start=1):
            if not first.same_geometry(frame.wind.build(site)):
                raise FieldProblem.at(
                    ("keyframes", number, "wind"),
                    "must have the same stations and lookup as keyframe 0 (only winds may "
                    "change; give soundings the same `levels`)",
                )

    @property
    def needs_site(self) -> bool:
        return any(getattr(frame.wind, "needs_site", False) for frame in self.keyframes)

    def surface_m(self) -> float | None:
        first = self.keyframes[0].wind
        return first.surface_m() if isinstance(first, SoundingWindConfig) else None

    def build(self, site: Site | None = None) -> WindSchedule:
        if self.needs_site:
            self.check_geometry(site)
        return WindSchedule(
            [frame.step for frame in self.keyframes],
            [frame.wind.build(site) for frame in self.keyframes],
            self.interpolation,
        )


WindConfig = Annotated[
    GridWindConfig
    | StationsWindConfig
    | LayersWindConfig
    | ScheduleWindConfig
    | SoundingWindConfig
    | ModelWindConfig
    | EnsembleWindConfig,
    Field(discriminator="kind"),
]


class WindRandomizationConfig(StrictModel):
    """Per-episode wind changes, drawn from the environment's seeded generator."""

    rotation_deg: float = Field(0.0, ge=0.0, le=180.0, description="turn the field by up to ± this")
    speed_scale: Annotated[
        tuple[Annotated[float, Field(ge=0.0)], Annotated[float, Field(ge=0.0)]], LISTS
    ] = Field((1.0, 1.0), description="multiply speeds by a factor drawn from [low, high]")
    noise: float = Field(0.0, ge=0.0, le=1.0, description="add up to ± this to each u and v")
    layer_rotation_deg: float = Field(
        0.0, ge=0.0, le=90.0, description="turn each altitude's wind by a Gaussian angle of this sd"
    )
    layer_speed_sd: float = Field(
        0.0, ge=0.0, le=1.0, description="scale each altitude's speed by 1 + a Gaussian of this sd"
    )
    correlation: float = Field(
        0.25,
        gt=0.0,
        le=100.0,
        description="the altitude (cube units: floor to ceiling is 1) over which layer errors decorrelate by 1/e",
    )
    drift_deg: float = Field(
        0.0,
        ge=0.0,
        le=180.0,
        description="by the episode's end the wind has turned by up to ± this",
    )
    drift_speed: float = Field(
        0.0,
        ge=0.0,
        le=1.0,
        description="by the episode's end speeds have changed by up to ± this fraction",
    )

    @model_validator(mode="after")
    def _range(self) -> WindRandomizationConfig:
        low, high = self.speed_scale
        if low > high:
            raise FieldProblem.at(
                ("speed_scale",), f"low {low} exceeds high {high}; give [low, high]"
            )
        return self

    def build(self, max_steps: int = 1) -> WindRandomization:
        return WindRandomization(
            rotation_deg=self.rotation_deg,
            speed_scale=self.speed_scale,
            noise=self.noise,
            layer_rotation_deg=self.layer_rotation_deg,
            layer_speed_sd=self.layer_speed_sd,
            correlation=self.correlation,
            drift_deg=self.drift_deg,
            drift_speed=self.drift_speed,
            drift_steps=max_steps,
        )


class LaunchArea(StrictModel):
    """Balloons launch at points drawn uniformly in this box, every episode, per balloon."""

    low: Point = Field(description="the box's lowest corner (x, y, z)")
    high: Point = Field(description="the box's highest corner (x, y, z)")

    @model_validator(mode="after")
    def _ordered(self) -> LaunchArea:
        if any(lo > hi for lo, hi in zip(self.low, self.high, strict=True)):
            raise FieldProblem.at(
                (), f"low {list(self.low)} must not exceed high {list(self.high)} on any axis"
            )
        return self


class BalloonConfig(StrictModel):
    start: Point = Field((0.5, 0.5, 0.0), description="launch position (x, y, z) in the cube")
    launch_area: LaunchArea | None = Field(
        None, description="draw each balloon's launch point in this box instead of `start`"
    )
    vertical_speed: float = Field(
        0.025,
        gt=0.0,
        le=1.0,
        description="climb or sink per step in cube units; the paper's final task uses 0.025",
    )
    descent_ratio: float = Field(
        1.0, gt=0.0, le=10.0, description="descent speed / climb speed (1: the same)"
    )
    vertical_speed_range: Annotated[tuple[ClimbSpeed, ClimbSpeed], LISTS] | None = Field(
        None,
        description="draw each balloon's vertical speed uniformly in [low, high] at every "
        "launch instead (the observation shows it): for speed-conditioned training",
    )

    @model_validator(mode="after")
    def _speed_range(self) -> BalloonConfig:
        if (
            self.vertical_speed_range
            and self.vertical_speed_range[0] > self.vertical_speed_range[1]
        ):
            raise FieldProblem.at(
                ("vertical_speed_range",),
                f"low {self.vertical_speed_range[0]} exceeds high {self.vertical_speed_range[1]}",
            )
        return self


def _task_class(task_id: Any) -> type:
    """The registered task class, or a FieldProblem at ``id`` that says what exists."""
    try:
        return registry.get_task(str(task_id))
    except (registry.UnknownTaskError, registry.TaskLoadError) as error:
        raise FieldProblem.at(("id",), str(error)) from None


class TaskSpec(BaseModel):
    """The task: ``id`` names a registered task; the other keys are its parameters."""

    model_config = ConfigDict(frozen=True)

    id: str
    params: TaskConfig

    @model_validator(mode="before")
    @classmethod
    def _resolve(cls, data: Any) -> Any:
        if isinstance(data, TaskSpec):
            return data
        if not isinstance(data, Mapping):
            raise FieldProblem.at(
                (), f"must be a mapping with 'id' and the task's parameters, got {data!r}"
            )
        data = dict(data)
        if "id" not in data:
            raise FieldProblem.at(
                ("id",), f"is required: name the task, one of {', '.join(registry.task_ids())}"
            )
        task_id = data.pop("id")
        task_class = _task_class(task_id)
        already = data.get("params")
        if set(data) == {"params"} and isinstance(already, task_class.Config):
            return {"id": task_id, "params": already}  # a TaskSpec's own fields, re-validated
        try:
            params = task_class.Config.model_validate(data)
        except ValidationError as error:
            found = problems(error, task_class.Config)
            raise FieldProblem([(tuple(path), message) for path, message in found]) from None
        return {"id": task_id, "params": params}

    @model_serializer(mode="plain")
    def _flat(self) -> dict[str, Any]:
        return {"id": self.id, **self.params.model_dump(mode="json")}


class Scenario(StrictModel):
    """A complete competition: the wind, the balloon, the task and the episode length."""

    name: str = Field(
        "custom", description="a label for listings and figures (a file's name by default)"
    )
    max_steps: int = Field(
        200, ge=1, le=1_000_000, description="steps before an episode is truncated"
    )
    actions: Literal[2, 3] = Field(
        2, description="2: descend, ascend (the paper's); 3: descend, hold, ascend"
    )
    observation: Literal["dict", "flat"] = Field(
        "dict",
        description="dict: a Dict of 1-D entries; flat: one float32 vector of them, in order",
    )
    site: SiteConfig | None = Field(
        None, description="the area in metres and seconds (needed by soundings and model grids)"
    )
    wind: WindConfig
    wind_randomization: WindRandomizationConfig | None = Field(
        None,
        description="per-episode rotation, speed scaling and noise of the wind, per-layer errors and a drift",
    )
    balloon: BalloonConfig = BalloonConfig()
    task: TaskSpec
    rules: RulesConfig | None = Field(
        None, description="prohibited zones, a scoring period, altitude limits (any task)"
    )

    @model_validator(mode="before")
    @classmethod
    def _site_speeds(cls, data: Any) -> Any:
        return derived_balloon(data) if isinstance(data, dict) else data

    @model_validator(mode="after")
    def _wind_builds(self) -> Scenario:
        """A wind in metres needs the site, and its files must read: refuse now, not later."""
        if not getattr(self.wind, "needs_site", False):
            return self
        if self.site is None:
            raise FieldProblem.at(
                ("site",),
                f"is required by wind kind {self.wind.kind!r} (its winds are in metres): give "
                "size_m, ceiling_m and step_s at least",
            )
        try:
            self.build_wind()
        except FieldProblem as problem:
            raise FieldProblem(
                [(("wind", *path), message) for path, message in problem.problems]
            ) from None
        except (ConfigError, ValueError) as error:
            lines = error.problems if isinstance(error, ConfigError) else [str(error)]
            raise FieldProblem.at(("wind", "file"), "; ".join(lines)) from None
        return self

    @model_validator(mode="after")
    def _task_fits(self) -> Scenario:
        task_class = _task_class(self.task.id)
        if not isinstance(self.task.params, task_class.Config):
            raise FieldProblem.at(
                ("task",),
                f"parameters of another task ({type(self.task.params).__name__}) for task {self.task.id!r}",
            )
        found = task_class.scenario_problems(self.task.params, self)
        if found:
            raise FieldProblem([(("task", *path), message) for path, message in found])
        return self

    @model_validator(mode="after")
    def _strongest_wind(self) -> Scenario:
        randomization = self.wind_randomization
        if randomization is None:
            return self
        wind = self.build_wind()
        tables = wind.tables if isinstance(wind, WindSchedule) else wind.table[None]
        strongest = float(np.abs(tables).max()) * randomization.build().largest_factor
        strongest += randomization.noise * np.sqrt(2)
        if strongest > 1.0:
            raise FieldProblem.at(
                ("wind_randomization",),
                f"the strongest wind could reach {strongest:.3g} cube units per step; keep "
                "speed × speed_scale[1] × (1 + 3·layer_speed_sd) × (1 + drift_speed) + noise·√2 "
                "at most 1",
            )
        return self

    def build_site(self) -> Site | None:
        """The site, its ground defaulting to the sounding's surface; None without a site."""
        if self.site is None:
            return None
        surface = getattr(self.wind, "surface_m", lambda: None)()
        return self.site.build(surface)

    def build_wind(self) -> WindField | WindSchedule:
        return self.wind.build(self.build_site())

    def result_text(self, value: float | None, unit: str | None = None) -> str:
        """A task's result as people read it: cube units, and the site's units with a site.
        ``unit``: what it measures (a part of a multi-task flight); default the task's."""
        if value is None or not np.isfinite(value):
            return "no result"
        site = self.build_site()
        if site is None:
            return f"{value:.4g}"
        unit = unit or _task_class(self.task.id).result_unit
        return f"{value:.4g} ({site.result_text(value, unit)})"

    def to_dict(self) -> dict[str, Any]:
        """Plain data (JSON-safe) that :func:`load_scenario` turns back into this scenario."""
        return self.model_dump(mode="json", exclude_none=True)
