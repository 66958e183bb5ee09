"""Scenarios: validated descriptions of a competition (wind, balloon, task, time limit).

Load one with :func:`load_scenario` from a YAML, TOML or JSON file, a mapping, or the name of a
built-in (``"paper"``, ``"hwz"``, ``"xdt"``). Bad input raises :class:`ConfigError` with one
line per problem naming the field, the bad value and what to do; nothing starts.
"""

from __future__ import annotations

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
from ballooncomp.core.schema import LISTS, Point, StrictModel
from ballooncomp.scenario.site import SiteConfig, derived_balloon
from ballooncomp.task import Batch, TaskConfig, registry
from ballooncomp.task.rules import RulesConfig
from ballooncomp.weather import WindConfig, WindRandomizationConfig
from ballooncomp.world import (
    MAX_FELT_STEPS,
    MAX_SPEED_MS,
    Ambient,
    Envelope,
    Forecast,
    Site,
    ThermalBalloon,
    WindField,
    WindSchedule,
)

#: the steps the felt_wind entry remembers by default in the forecast wind observation
FORECAST_FELT_STEPS = 4
#: the longest step a thermal balloon flies (its physics is integrated second by second)
MAX_THERMAL_STEP_S = 600.0

ClimbSpeed = Annotated[float, Field(gt=0.0, le=1.0)]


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


class EnvelopeConfig(StrictModel):
    """A hot-air balloon's physical parameters (``balloon.kind: thermal``); the defaults are an
    AX-7 competition balloon of 2,180 m³ (docs/uncertainty.md gives their sources)."""

    volume_m3: float = Field(2180.0, ge=100.0, le=20_000.0, description="envelope volume, m³")
    mass_kg: float = Field(
        467.0,
        gt=0.0,
        le=10_000.0,
        description="everything but the air inside and the fuel (envelope, basket, burner, tanks, crew), kg",
    )
    fuel_kg: float = Field(57.0, ge=0.0, le=1_000.0, description="propane at the launch, kg")
    heating_w: float = Field(
        1.26e6, gt=0.0, le=1e7, description="heat the envelope's air absorbs while burning, W"
    )
    fuel_use_kg_s: float = Field(
        0.039, ge=0.0, le=10.0, description="propane burnt while burning, kg/s"
    )
    loss_time_s: float = Field(
        600.0, gt=0.0, le=1e6, description="the envelope's cooling time constant, s"
    )
    vent_time_s: float = Field(
        150.0, gt=0.0, le=1e6, description="the extra cooling time constant, vent open, s"
    )
    drag_area_m2: float = Field(
        37.0, gt=0.0, le=10_000.0, description="drag coefficient × area in vertical motion, m²"
    )
    max_temperature_c: float = Field(
        120.0, gt=0.0, le=200.0, description="the burner is not used above this temperature, °C"
    )
    burn_s: float | None = Field(
        None,
        gt=0.0,
        le=86_400.0,
        description="seconds of burner in a burn step (default: the whole step)",
    )

    def build(self) -> Envelope:
        return Envelope(**self.model_dump())


class BalloonConfig(StrictModel):
    kind: Literal["kinematic", "thermal"] = Field(
        "kinematic",
        description="kinematic: moves ± vertical_speed the step it is told (the paper's); "
        "thermal: a hot-air balloon whose burner and vent heat and cool the envelope "
        "(needs a site)",
    )
    envelope: EnvelopeConfig | None = Field(
        None,
        description="the thermal balloon's parameters (kind: thermal; default: an AX-7 of 2,180 m³)",
    )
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


class GuideConfig(StrictModel):
    """A handover: the first ``share`` of the flight ``actions`` describe is flown by them, the
    pilot's actions at those steps ignored, and the pilot flies on from there. A reverse
    curriculum along a known flight (``curriculum.schedule: along_plan``) starts the balloon
    near the goal so: a large share first, then smaller ones, down to 0 (the task itself)."""

    actions: list[int | Annotated[tuple[int, int], LISTS]] = Field(
        max_length=1_000_000,
        description="the flight's actions, one per step: the vertical index, or [vertical, "
        "task] for a task with an action of its own",
    )
    share: float = Field(
        0.0, ge=0.0, lt=1.0, description="the share of the flight flown by `actions` (0: none)"
    )

    @property
    def steps(self) -> int:
        """The steps of each flight the guide flies: ``share`` of its actions, rounded down."""
        return int(self.share * len(self.actions))

    def action_array(self, parts: int) -> np.ndarray:
        """The actions as (T, ``parts``) integers, a task part of 0 ("nothing") where only the
        vertical one is given."""
        rows = [(a, 0) if isinstance(a, int) else tuple(a) for a in self.actions]
        return np.array(rows, dtype=np.int64).reshape(-1, 2)[:, :parts]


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
    wind_observation: Literal["truth", "forecast"] = Field(
        "truth",
        description="what station_winds show: truth, the winds flown (the paper's); forecast, "
        "the winds the pilot was briefed with (`forecast`, else `wind` without its per-episode "
        "draws: unperturbed, an ensemble's mean)",
    )
    forecast: WindConfig | None = Field(
        None,
        description="the briefing, when it is another wind than the one flown (an earlier "
        "sounding, a model run): the same stations as `wind`; needs wind_observation: forecast",
    )
    felt_steps: int | None = Field(
        None,
        ge=0,
        le=MAX_FELT_STEPS,
        description="the felt_wind entry shows the wind felt in each of the last this many "
        "steps and its altitude (default: 4 with wind_observation: forecast, else 0: none)",
    )
    balloon: BalloonConfig = BalloonConfig()
    task: TaskSpec
    rules: RulesConfig | None = Field(
        None, description="prohibited zones, a scoring period, altitude limits (any task)"
    )
    guide: GuideConfig | None = Field(
        None,
        description="fly the first share of every flight along these actions, then hand over "
        "(a reverse curriculum's start along a known flight)",
    )

    @model_validator(mode="before")
    @classmethod
    def _site_speeds(cls, data: Any) -> Any:
        return derived_balloon(data) if isinstance(data, dict) else data

    @model_validator(mode="after")
    def _wind_builds(self) -> Scenario:
        """A wind in metres needs the site, and its files must read: refuse now, not later."""
        if not self.wind.needs_site:
            return self
        if self.site is None:
            raise FieldProblem.at(
                ("site",),
                f"is required by wind kind {self.wind.kind!r} (its winds are in metres): give "
                "size_m, ceiling_m and step_s at least",
            )
        self._built("wind", self.wind)
        return self

    def _built(self, name: str, config: WindConfig) -> WindField | WindSchedule:
        """The wind ``config`` (the scenario's field ``name``) built on the site; a problem in
        it or in a file it reads is a FieldProblem under ``name``."""
        try:
            return config.build(self.build_site())
        except FieldProblem as problem:
            raise FieldProblem(
                [((name, *path), message) for path, message in problem.problems]
            ) from None
        except (ConfigError, ValueError) as error:
            lines = error.problems if isinstance(error, ConfigError) else [str(error)]
            raise FieldProblem.at((name, "file"), "; ".join(lines)) from None

    @model_validator(mode="after")
    def _forecast_fits(self) -> Scenario:
        """A briefing is shown only in forecast mode, and must describe the same stations."""
        if self.forecast is None:
            return self
        if self.wind_observation != "forecast":
            raise FieldProblem.at(
                ("forecast",),
                "is shown only with wind_observation: forecast; set it, or remove forecast",
            )
        if self.forecast.needs_site and self.site is None:
            raise FieldProblem.at(
                ("site",),
                f"is required by forecast kind {self.forecast.kind!r}: give size_m, "
                "ceiling_m and step_s at least",
            )
        briefed = Forecast(self._built("forecast", self.forecast)).geometry
        flown = self.build_wind()
        if not briefed.same_geometry(flown.geometry if isinstance(flown, WindSchedule) else flown):
            raise FieldProblem.at(
                ("forecast",),
                f"a {self.forecast.kind} wind with other stations than the wind's "
                f"({self.wind.kind}): the observation shows both on the same stations; give the "
                "same kind and layout (soundings: the same levels)",
            )
        return self

    @model_validator(mode="after")
    def _thermal_fits(self) -> Scenario:
        """A thermal balloon flies in metres and seconds, and must float at its launch."""
        balloon = self.balloon
        if balloon.kind != "thermal":
            if balloon.envelope is not None:
                raise FieldProblem.at(
                    ("balloon", "envelope"),
                    "is read only by the thermal balloon: set balloon.kind: thermal, or remove it",
                )
            return self
        site = self.site
        if site is None:
            raise FieldProblem.at(
                ("site",),
                "is required by balloon.kind 'thermal' (its physics is in metres and seconds): "
                "give size_m, ceiling_m and step_s at least",
            )
        for name in ("vertical_speed_ms", "descent_speed_ms"):
            if getattr(site, name) is not None:
                raise FieldProblem.at(
                    ("site", name),
                    "sets the kinematic balloon's speed; a thermal balloon's follows its "
                    "envelope: remove it",
                )
        if site.step_s > MAX_THERMAL_STEP_S:
            raise FieldProblem.at(
                ("site", "step_s"),
                f"{site.step_s:g} s is longer than a thermal balloon's steps may be "
                f"({MAX_THERMAL_STEP_S:g} s: a pilot burns every minute or so); shorten it",
            )
        depth = site.ceiling_m - site.floor_m
        if MAX_SPEED_MS * site.step_s > depth:
            raise FieldProblem.at(
                ("site", "step_s"),
                f"{site.step_s:g} s: at its fastest ({MAX_SPEED_MS:g} m/s) a thermal balloon "
                f"would cross the site's {depth:g} m height in one step; shorten the step to "
                f"at most {depth / MAX_SPEED_MS:g} s, or raise ceiling_m",
            )
        kinematic = {"vertical_speed_range": None, "descent_ratio": 1.0}
        for name, default in kinematic.items():
            if getattr(balloon, name) != default:
                raise FieldProblem.at(
                    ("balloon", name),
                    "applies to the kinematic balloon only; a thermal balloon's speed follows "
                    "its envelope: remove it",
                )
        thermal = self.build_thermal()
        assert thermal is not None
        starts = (
            [balloon.start[2]]
            if balloon.launch_area is None
            else [balloon.launch_area.low[2], balloon.launch_area.high[2]]
        )
        envelope = balloon.envelope or EnvelopeConfig()
        for z in starts:
            hover = thermal.hover_temperature(np.array([z]), envelope.fuel_kg)[0]
            if not 0 < hover <= envelope.max_temperature_c + 273.15:
                raise FieldProblem.at(
                    ("balloon", "envelope"),
                    f"cannot float at its launch altitude (z {z:g}): it needs an envelope hotter than "
                    f"max_temperature_c {envelope.max_temperature_c:g} °C; lighten mass_kg or "
                    "fuel_kg, or enlarge volume_m3",
                )
        return self

    def build_thermal(self) -> ThermalBalloon | None:
        """The thermal balloon's physics over the site, in the air the wind's sounding states (else
        the International Standard Atmosphere); None for the kinematic balloon."""
        site = self.build_site()
        if self.balloon.kind != "thermal" or site is None:
            return None
        envelope = (self.balloon.envelope or EnvelopeConfig()).build()
        stated = self.wind.air_temperature(site)  # a sounding's; else the standard atmosphere
        ambient = (
            Ambient.standard(site) if stated is None else Ambient.from_temperatures(site, *stated)
        )
        return ThermalBalloon(envelope, site, ambient, self.actions)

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
    def _guide_fits(self) -> Scenario:
        """A guide's actions are actions of this scenario, at most one per step."""
        guide = self.guide
        if guide is None:
            return self
        if len(guide.actions) > self.max_steps:
            raise FieldProblem.at(
                ("guide", "actions"),
                f"{len(guide.actions)} actions for a flight of at most {self.max_steps} steps: "
                "give at most max_steps",
            )
        # the task's own choices may follow its parameters (a declaration among its points)
        task = _task_class(self.task.id)(self.task.params, Batch(1, 1, self.max_steps))
        counts = (self.actions, task.task_actions)
        for step, action in enumerate(guide.actions):
            parts = (action,) if isinstance(action, int) else action
            if len(parts) == 2 and counts[1] == 1:
                raise FieldProblem.at(
                    ("guide", "actions", step),
                    f"[vertical, task] for task {self.task.id!r}, which has no action of its "
                    "own: give the vertical index alone",
                )
            for part, (value, count) in enumerate(zip(parts, counts, strict=False)):
                if not 0 <= value < count:
                    what = ("vertical", "task")[part]
                    raise FieldProblem.at(
                        ("guide", "actions", step),
                        f"the {what} action {value} is not one of 0..{count - 1}",
                    )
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
        return self.site.build(self.wind.surface_m())

    def build_wind(self) -> WindField | WindSchedule:
        return self.wind.build(self.build_site())

    @property
    def felt_memory(self) -> int:
        """The steps the felt_wind entry remembers (``felt_steps`` or its mode's default)."""
        if self.felt_steps is not None:
            return self.felt_steps
        return FORECAST_FELT_STEPS if self.wind_observation == "forecast" else 0

    def build_forecast(self) -> Forecast:
        """The winds the pilot was briefed with: ``forecast``, else ``wind`` as built, before any
        per-episode draw (no randomisation; an ensemble's members averaged)."""
        source = self.forecast if self.forecast is not None else self.wind
        return Forecast(source.build(self.build_site()))

    def result_text(self, value: float | None, unit: str | None = None) -> str:
        """A task's result as people read it: cube units, and the site's units with a site.
        ``unit``: what it measures (a part of a multi-task flight); default the task's."""
        if value is None or not np.isfinite(value):
            return "no result"
        site = self.build_site()
        if site is None:
            return f"{value:.4g}"
        if unit is None:  # the instance's: a mixture always flying one task has that task's
            task = _task_class(self.task.id)(self.task.params, Batch(1, 1, self.max_steps))
            unit = task.result_unit
        return f"{value:.4g} ({site.result_text(value, unit)})"

    def to_dict(self) -> dict[str, Any]:
        """Plain data (JSON-safe) that :func:`load_scenario` turns back into this scenario."""
        return self.model_dump(mode="json", exclude_none=True)
