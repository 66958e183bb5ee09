"""Scenarios: validated descriptions of a competition (wind, balloon, task, time limit).

Load one with :func:`load_scenario` from a YAML, TOML or JSON file, a mapping, or the name of a
built-in (``"paper"``, ``"hwz"``, ``"xdt"``). Bad input raises :class:`ConfigError` with one
line per problem naming the field, the bad value and what to do; nothing starts.
"""

from __future__ import annotations

import itertools
import json
import tomllib
from collections.abc import Mapping
from pathlib import Path
from typing import Annotated, Any, Literal

import numpy as np
import yaml
from pydantic import (
    BaseModel,
    ConfigDict,
    Field,
    ValidationError,
    model_serializer,
    model_validator,
)

from ballooncomp import registry
from ballooncomp.errors import ConfigError, FieldProblem, explain, problems
from ballooncomp.task import Point, TaskConfig, Unit
from ballooncomp.world import GridWind, LayerWind, StationWind, WindField, WindSchedule
from ballooncomp.world.schedule import WindRandomization


class StrictModel(BaseModel):
    """Unknown keys, NaN and infinities are errors; validated configs are immutable."""

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)


Speed = Annotated[float, Field(ge=0.0, le=1.0)]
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
    shape: tuple[
        Annotated[int, Field(ge=1, le=1000)],
        Annotated[int, Field(ge=1, le=1000)],
        Annotated[int, Field(ge=1, le=1000)],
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
        problems = _array_problems("direction_deg", self.direction_deg, self.shape)
        problems += _array_problems("speed", self.speed, self.shape)
        if problems:
            raise FieldProblem(problems)
        return self

    def build(self) -> WindField:
        return GridWind(self.shape, self.direction_deg, self.speed, self.convention, self.lookup)


class StationsWindConfig(StrictModel):
    """Stations at explicit positions."""

    kind: Literal["stations"] = "stations"
    positions: list[Point] = Field(min_length=1, description="station positions in the cube")
    direction_deg: list[float] = Field(description="wind direction per station, degrees")
    speed: list[Speed] = Field(description="wind speed per station, cube units per step")
    convention: Convention = Field("math", description=_CONVENTION)
    lookup: Literal["nearest", "idw"] = Field(
        "nearest", description="nearest station, or inverse-distance weighting"
    )
    power: float = Field(2.0, gt=0.0, description="the inverse-distance exponent (idw only)")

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

    def build(self) -> WindField:
        return StationWind(
            self.positions, self.direction_deg, self.speed, self.convention, self.lookup, self.power
        )


class LayersWindConfig(StrictModel):
    """Horizontally uniform layers: one wind per altitude, as in a pilots' wind briefing."""

    kind: Literal["layers"] = "layers"
    altitudes: list[Unit] = Field(min_length=1, description="layer altitudes, increasing")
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

    def build(self) -> WindField:
        return LayerWind(
            self.altitudes, self.direction_deg, self.speed, self.convention, self.lookup
        )


StaticWindConfig = Annotated[
    GridWindConfig | StationsWindConfig | LayersWindConfig, Field(discriminator="kind")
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
    keyframes: list[WindKeyframe] = Field(min_length=1, description="the first at step 0")

    @model_validator(mode="after")
    def _keyframes(self) -> ScheduleWindConfig:
        steps = [frame.step for frame in self.keyframes]
        if steps[0] != 0 or any(b <= a for a, b in itertools.pairwise(steps)):
            raise FieldProblem.at(
                ("keyframes",), f"steps must start at 0 and increase, got {steps}"
            )
        first = self.keyframes[0].wind.build()
        for number, frame in enumerate(self.keyframes[1:], start=1):
            if not first.same_geometry(frame.wind.build()):
                raise FieldProblem.at(
                    ("keyframes", number, "wind"),
                    "must have the same stations and lookup as keyframe 0 (only winds may change)",
                )
        return self

    def build(self) -> WindSchedule:
        return WindSchedule(
            [frame.step for frame in self.keyframes],
            [frame.wind.build() for frame in self.keyframes],
            self.interpolation,
        )


WindConfig = Annotated[
    GridWindConfig | StationsWindConfig | LayersWindConfig | ScheduleWindConfig,
    Field(discriminator="kind"),
]


class WindRandomizationConfig(StrictModel):
    """Per-episode wind changes, drawn from the environment's seeded generator."""

    rotation_deg: float = Field(0.0, ge=0.0, le=180.0, description="turn the field by up to ± this")
    speed_scale: tuple[Annotated[float, Field(ge=0.0)], Annotated[float, Field(ge=0.0)]] = Field(
        (1.0, 1.0), description="multiply speeds by a factor drawn from [low, high]"
    )
    noise: float = Field(0.0, ge=0.0, le=1.0, description="add up to ± this to each u and v")

    @model_validator(mode="after")
    def _range(self) -> WindRandomizationConfig:
        low, high = self.speed_scale
        if low > high:
            raise FieldProblem.at(
                ("speed_scale",), f"low {low} exceeds high {high}; give [low, high]"
            )
        return self

    def build(self) -> WindRandomization:
        return WindRandomization(self.rotation_deg, self.speed_scale, self.noise)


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
    max_steps: int = Field(200, ge=1, description="steps before an episode is truncated")
    actions: Literal[2, 3] = Field(
        2, description="2: descend, ascend (the paper's); 3: descend, hold, ascend"
    )
    wind: WindConfig
    wind_randomization: WindRandomizationConfig | None = Field(
        None, description="per-episode rotation, speed scaling and noise of the wind"
    )
    balloon: BalloonConfig = BalloonConfig()
    task: TaskSpec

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
        wind = self.wind.build()
        tables = wind.tables if isinstance(wind, WindSchedule) else wind.table[None]
        strongest = float(np.abs(tables).max()) * randomization.speed_scale[1]
        strongest += randomization.noise * np.sqrt(2)
        if strongest > 1.0:
            raise FieldProblem.at(
                ("wind_randomization",),
                f"the strongest wind could reach {strongest:.3g} cube units per step; keep "
                "speed × speed_scale[1] + noise·√2 at most 1",
            )
        return self

    def build_wind(self) -> WindField | WindSchedule:
        return self.wind.build()

    def to_dict(self) -> dict[str, Any]:
        """Plain data (JSON-safe) that :func:`load_scenario` turns back into this scenario."""
        return self.model_dump(mode="json", exclude_none=True)


# --------------------------------------------------------------------------- loading

#: short keyword overrides → dotted paths into a scenario
ALIASES = {
    "vertical_speed": "balloon.vertical_speed",
    "start": "balloon.start",
    "goal": "task.goal",
    "goals": "task.goals",
    "radius": "task.radius",
    "time_limit": "task.time_limit",
}


def read_config_file(path: Path) -> Any:
    """Parse a YAML, TOML or JSON file; syntax errors become a one-line ConfigError."""
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ConfigError([f"file not found: {path}"]) from None
    except UnicodeDecodeError:
        raise ConfigError(
            [f"{path} is not a text file (not UTF-8); give a YAML, TOML or JSON scenario"]
        ) from None
    except OSError as error:
        raise ConfigError([f"cannot read {path}: {error.strerror}"]) from None
    suffix = path.suffix.lower()
    try:
        if suffix in (".yaml", ".yml"):
            return yaml.safe_load(text)
        if suffix == ".toml":
            return tomllib.loads(text)
        if suffix == ".json":
            return json.loads(text)
    except (yaml.YAMLError, tomllib.TOMLDecodeError, json.JSONDecodeError) as error:
        detail = " ".join(str(error).split())
        raise ConfigError([f"{path} is not valid {suffix[1:].upper()}: {detail}"]) from None
    raise ConfigError([f"{path}: unknown file type {suffix!r}; use .yaml, .yml, .toml or .json"])


def set_path(data: dict[str, Any], dotted: str, value: Any) -> None:
    """Set ``data["a"]["b"] = value`` for ``dotted == "a.b"``, creating mappings on the way."""
    keys = dotted.split(".")
    node = data
    for key in keys[:-1]:
        child = node.get(key)
        if not isinstance(child, dict):
            child = {} if child is None else dict(child) if isinstance(child, Mapping) else child
            if not isinstance(child, dict):
                raise ConfigError(
                    [f"{dotted}: {key!r} is not a mapping, cannot set {keys[-1]!r} in it"]
                )
            node[key] = child
        node = child
    node[keys[-1]] = value


def changed_fields(old: Mapping[str, Any], new: Mapping[str, Any]) -> list[tuple[str, Any, Any]]:
    """(dotted path, old value, new value) for each leaf in which two nested mappings differ;
    a leaf missing on one side counts as None there."""
    flat_old, flat_new = _leaves(old), _leaves(new)
    return [
        (key, flat_old.get(key), flat_new.get(key))
        for key in sorted(flat_old.keys() | flat_new.keys())
        if flat_old.get(key) != flat_new.get(key)
    ]


def _leaves(data: Any, prefix: str = "") -> dict[str, Any]:
    if not isinstance(data, Mapping):
        return {prefix: data}
    leaves: dict[str, Any] = {}
    for key, value in data.items():
        leaves.update(_leaves(value, f"{prefix}.{key}" if prefix else str(key)))
    return leaves


def apply_overrides(data: Mapping[str, Any], overrides: Mapping[str, Any]) -> dict[str, Any]:
    """A deep copy of ``data`` with ``overrides`` (aliases or dotted paths) applied."""
    result = json.loads(json.dumps(data, default=_jsonable))
    for key, value in overrides.items():
        set_path(result, ALIASES.get(key, key), _jsonable(value))
    return result


def _jsonable(value: Any) -> Any:
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, BaseModel):
        return value.model_dump(mode="json")
    if isinstance(value, tuple):
        return list(value)
    return value


def scenario_data(source: str | Path | Mapping[str, Any] | Scenario) -> tuple[dict[str, Any], str]:
    """The raw data of a scenario source, and a label for error messages."""
    from ballooncomp import scenarios

    if isinstance(source, Scenario):
        return source.to_dict(), f"scenario {source.name!r}"
    if isinstance(source, Mapping):
        return dict(source), "the given mapping"
    if isinstance(source, str) and source in scenarios.BUILTIN:
        return scenarios.builtin(source), f"built-in scenario {source!r}"
    path = Path(source)
    if not path.exists():
        raise ConfigError(
            [
                f"no scenario file {str(source)!r} and no built-in scenario of that name; "
                f"built-ins: {', '.join(scenarios.BUILTIN)}"
            ]
        )
    data = read_config_file(path)
    if not isinstance(data, Mapping):
        raise ConfigError(
            [f"{path} must hold a mapping of scenario fields, got {type(data).__name__}"]
        )
    return {"name": path.stem, **data}, str(path)


def load_scenario(
    source: str | Path | Mapping[str, Any] | Scenario = "paper", **overrides: Any
) -> Scenario:
    """Load and validate a scenario; ``overrides`` set fields by alias or dotted path.

    >>> load_scenario("paper", vertical_speed=0.25).balloon.vertical_speed
    0.25
    >>> load_scenario("paper", **{"task.radius": 0.05}).task.params.radius
    0.05
    """
    data, label = scenario_data(source)
    if overrides:
        data = apply_overrides(data, overrides)
    try:
        return Scenario.model_validate(data)
    except ValidationError as error:
        raise ConfigError(explain(error, Scenario), label) from None
