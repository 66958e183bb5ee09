"""Rule modifiers that apply to any task: prohibited zones, a scoring period, altitude limits,
and the graded distance infringements of the limits a task declares.

A scenario's ``rules`` section configures them::

    rules:
      prohibited_zones:
        - {kind: cylinder, center: [0.45, 0.5], radius: 0.03, ceiling: 0.2, penalty: no_result}
        - {kind: box, low: [0.2, 0.4, 0.6], high: [0.3, 0.6, 1.0], penalty: blue}
      observe_zones: true         # every zone in the observation (7 numbers each)
      scoring_period: {start: 10, end: 150}
      altitude: {max: 0.8, penalty: result, amount: 0.05}

:func:`with_rules` wraps a task in :class:`RuledTask`, which passes everything to the task and
adds the rules, so no task needs to know them:

* **prohibited zones**: a balloon whose logged position (its position after a step, as a
  logger records track points) lies inside a zone has infringed it;
* **altitude**: a logged position above ``max``, or below ``min`` between steps ``start`` and
  ``end``, infringes;
* an infringement's penalty (``ballooncomp.task.penalties`` for the rules' grades) is
  ``no_result`` (the flight has no result and earns no reward from then on), ``blue`` (rule
  7.5's blue prohibited zone: competition points by depth × time, 1 per 100 ft·s above the
  zone's floor, or beyond the altitude limit, rounded up to 10, at most ``amount``, default
  1000), ``points`` (``amount`` task points off the task's points, never below 0, once per
  flight), ``competition_points`` (``amount`` competition points off the competition total,
  once per flight) or ``result`` (``amount`` added to a smaller-is-better result, taken from a
  larger-is-better one);
* **distance limits** a task declares (:meth:`~ballooncomp.task.contract.Task.limits`, rule
  13.3): 20 task points per % of infringement, the task's limits added up, measured to 0.1 %;
  beyond 25 % no result;
* **scoring period**: the task's own action (a marker, a declaration) is ignored outside steps
  [start, end], and a flight that ends outside them (its mark, or the end of its time) has no
  result (rule 12.13.3: out of the scoring period, no result).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace
from typing import Annotated, Any, Literal

import numpy as np
from pydantic import Field, model_validator

from ballooncomp.core.errors import FieldProblem
from ballooncomp.core.schema import StrictModel
from ballooncomp.task.areas import AREA_SIZE, BoxConfig, CylinderConfig, areas_vector
from ballooncomp.task.contract import (
    Drawing,
    Limit,
    ObservationKey,
    Part,
    Task,
    TaskStep,
    Unit,
    constant,
)
from ballooncomp.task.penalties import (
    BLUE_CAP,
    VOID_PERCENT,
    blue_zone_points,
    distance_infringement,
    total_infringement,
)
from ballooncomp.world import World
from ballooncomp.world.site import Site

Penalty = Literal["no_result", "blue", "points", "competition_points", "result"]


class _Penalised(StrictModel):
    penalty: Penalty = Field(
        "no_result",
        description="no_result: the flight has no result; blue: competition points by depth "
        "× time (rule 7.5's blue PZ: 1 per 100 ft·s, rounded up to 10, at most `amount`, "
        "default 1000); points: `amount` task points; competition_points: `amount` "
        "competition points; result: `amount` off the result (added if smaller is better)",
    )
    amount: float = Field(
        0.0,
        ge=0.0,
        description="the penalty points, result deduction, or (blue) the cap: 0 the rule's 1000",
    )
    name: str = Field("", description="what scoreboards and records call the rule")

    @model_validator(mode="after")
    def _amount_given(self) -> _Penalised:
        if self.penalty not in ("no_result", "blue") and self.amount == 0:
            raise FieldProblem.at(
                ("amount",), f"is 0, so a {self.penalty!r} penalty would cost nothing; give it"
            )
        return self


class ProhibitedCylinder(CylinderConfig, _Penalised):
    """A prohibited vertical cylinder (a floor, a ceiling, or both) and its penalty."""


class ProhibitedBox(BoxConfig, _Penalised):
    """A prohibited box and its penalty."""


Zone = Annotated[ProhibitedCylinder | ProhibitedBox, Field(discriminator="kind")]


class ScoringPeriod(StrictModel):
    start: int = Field(0, ge=0, description="the first step at which marks count")
    end: int = Field(ge=1, description="the last step at which marks count")

    @model_validator(mode="after")
    def _ordered(self) -> ScoringPeriod:
        if self.start > self.end:
            raise FieldProblem.at(("start",), f"{self.start} is after the end {self.end}")
        return self


class AltitudeRule(_Penalised):
    min: Unit = Field(0.0, description="the lowest altitude allowed between start and end")
    max: Unit = Field(1.0, description="the highest altitude allowed, always")
    start: int = Field(0, ge=0, description="the first step the minimum applies at")
    end: int | None = Field(None, ge=0, description="the last step the minimum applies at")


class RulesConfig(StrictModel):
    """Rules for every task of a scenario (see :mod:`ballooncomp.task.rules`)."""

    prohibited_zones: list[Zone] = Field(
        [], max_length=64, description="zones a balloon must not enter"
    )
    observe_zones: bool = Field(
        False, description="add every zone to the observation (`prohibited_zones`, 7 each)"
    )
    scoring_period: ScoringPeriod | None = Field(
        None, description="steps outside which marks do not count"
    )
    altitude: AltitudeRule | None = Field(None, description="altitude limits")

    def empty(self) -> bool:
        return not self.prohibited_zones and self.scoring_period is None and self.altitude is None


@dataclass(frozen=True)
class _Rule:
    name: str
    penalty: Penalty
    amount: float


def _floor(zone: Any) -> float:
    """A zone's lowest altitude: what a blue zone's depth is measured from."""
    return zone.floor if hasattr(zone, "floor") else zone.low[2]


def _constants(rules: list[_Rule], kind: Penalty) -> np.ndarray:
    """Per rule: its amount if its penalty is ``kind``, else 0."""
    return constant([rule.amount if rule.penalty == kind else 0.0 for rule in rules], float)


class RuledTask(Task):
    """A task under rules: every call goes to ``inner``, with the rules applied around it."""

    def __init__(self, inner: Task, rules: RulesConfig, site: Site | None = None) -> None:
        super().__init__(inner.config, inner.batch)
        self.inner = inner
        self.rules_config = rules
        #: what a blue zone's depth and time are measured in (None: the cube's equivalents)
        self.site = site
        # The task's identity, per instance (a wrapper must look like what it wraps).
        self.Config, self.name, self.aliases = inner.Config, inner.name, inner.aliases
        self.better, self.task_actions = inner.better, inner.task_actions
        self.result_unit, self.result_resolution = inner.result_unit, inner.result_resolution
        self.zones = [zone.build("prohibited") for zone in rules.prohibited_zones]
        self.rules = [
            _Rule(zone.name or f"prohibited zone {i + 1}", zone.penalty, zone.amount)
            for i, zone in enumerate(rules.prohibited_zones)
        ]
        if rules.altitude is not None:
            altitude = rules.altitude
            self.rules.append(_Rule(altitude.name or "altitude", altitude.penalty, altitude.amount))
        #: per balloon and rule: infringed this flight
        self.infringed = np.zeros((*self.shape, len(self.rules)), dtype=bool)
        #: per balloon and rule: depth inside (cube units) summed over the logged positions
        #: inside, one step each, for the rules graded by depth × time (blue)
        self.exposure = np.zeros((*self.shape, len(self.rules)))
        self._graded = [rule.penalty == "blue" for rule in self.rules]
        self._caps = constant([rule.amount or BLUE_CAP for rule in self.rules], float)
        #: whether the task declares limits whose infringement is graded (rule 13.3), and by
        #: how many percent they are infringed, as of the last step (for the flight record)
        self._limited = type(inner).limits is not Task.limits
        self.limits_infringed = np.zeros(self.shape)
        #: the step each flight ended at, -1 while it flies
        self.ended_at = np.full(self.shape, -1, dtype=np.int64)
        self._zones_obs = np.broadcast_to(
            areas_vector(self.zones), (*self.shape, AREA_SIZE * len(self.zones))
        )
        self._voids = constant([rule.penalty == "no_result" for rule in self.rules], bool)
        self._points = _constants(self.rules, "points")
        self._competition_points = _constants(self.rules, "competition_points")
        sign = 1.0 if self.better == "smaller" else -1.0
        self._deduction = constant(
            [sign * rule.amount if rule.penalty == "result" else 0.0 for rule in self.rules],
            float,
        )

    def __getattr__(self, name: str) -> Any:
        """The task's own attributes (its marks, its declaration), as the task has them."""
        if name.startswith("__") or name == "inner":  # copying, and before __init__ set it
            raise AttributeError(name)
        return getattr(self.inner, name)

    # ------------------------------------------------------------------ the task's identity
    @property
    def reward_mode(self) -> Literal["sparse", "result", "rank"]:
        return self.inner.reward_mode

    @property
    def marker_action(self) -> int | None:  # a property of Task: __getattr__ would not see it
        return self.inner.marker_action

    @property
    def scale(self) -> float:
        return self.inner.scale

    # ---------------------------------------------------------------------- observation
    def observation_keys(self) -> dict[str, ObservationKey]:
        keys = dict(self.inner.observation_keys())
        if self.rules_config.observe_zones and self.zones:
            if "prohibited_zones" in keys:
                raise ValueError("the task already observes 'prohibited_zones'")
            keys["prohibited_zones"] = ObservationKey(
                (AREA_SIZE * len(self.zones),), 0.0, 2.0, "every prohibited zone, 7 numbers each"
            )
        return keys

    def observe(self, world: World) -> dict[str, np.ndarray]:
        values = self.inner.observe(world)
        if self.rules_config.observe_zones and self.zones:
            values = {**values, "prohibited_zones": self._zones_obs}
        return values

    # ------------------------------------------------------------------------- stepping
    def reset(self, world: World, env_ids: np.ndarray, rngs: Sequence[np.random.Generator]) -> None:
        self.inner.reset(world, env_ids, rngs)
        self.infringed[env_ids] = False
        self.exposure[env_ids] = 0.0
        self.limits_infringed[env_ids] = 0.0
        self.ended_at[env_ids] = -1

    def _in_period(self, steps: np.ndarray) -> np.ndarray | bool:
        period = self.rules_config.scoring_period
        if period is None:
            return True
        return (steps >= period.start) & (steps <= period.end)

    def _masked(self, world: World, task_action: np.ndarray | None, after_move: bool) -> Any:
        """The task action, 0 outside the scoring period (a step's actions happen at the
        step's start: ``world.steps`` + 1 once the world moved)."""
        if task_action is None or self.rules_config.scoring_period is None:
            return task_action
        steps = world.steps - (1 if after_move else 0)
        return np.where(self._in_period(steps)[:, None], task_action, 0)

    def decide(self, world: World, task_action: np.ndarray | None) -> None:
        self.inner.decide(world, self._masked(world, task_action, after_move=False))

    def step(self, world: World, left: np.ndarray, task_action: np.ndarray | None) -> TaskStep:
        seen = world
        if self.rules_config.scoring_period is not None:  # a point out of it is no track point
            seen = _InPeriod(world, self._in_period(world.steps)[:, None])
        verdict = self.inner.step(seen, left, self._masked(world, task_action, after_move=True))
        flying = world.alive | left
        coords = world.coords
        for number, zone in enumerate(self.zones):
            inside = zone.contains(coords) & flying
            self.infringed[..., number] |= inside
            if self._graded[number]:  # how deep, this step
                self.exposure[..., number] += np.where(inside, coords[2] - _floor(zone), 0.0)
        altitude = self.rules_config.altitude
        if altitude is not None:
            steps = world.steps[:, None]
            low = coords[2] < altitude.min
            low &= steps >= altitude.start
            if altitude.end is not None:
                low &= steps <= altitude.end
            low &= flying
            high = (coords[2] > altitude.max) & flying
            self.infringed[..., -1] |= low | high
            if self._graded[-1]:  # how far beyond the limit, this step
                depth = np.where(low, altitude.min - coords[2], 0.0)
                self.exposure[..., -1] += depth + np.where(high, coords[2] - altitude.max, 0.0)
        total = None
        if self._limited:
            total = total_infringement(self.inner.limits(world), self.shape)
            self.limits_infringed[...] = total
        ended = (verdict.finished | left) & (self.ended_at < 0)
        self.ended_at[ended] = np.broadcast_to(world.steps[:, None], self.shape)[ended]
        void = self._void(world, total)
        return TaskStep(np.where(void, 0.0, verdict.reward), verdict.finished)

    # -------------------------------------------------------------------------- scoring
    def _distance_infringement(self, world: World) -> tuple[np.ndarray, np.ndarray] | None:
        """Rule 13.3 on the task's limits: (task points, no result), or None without limits."""
        if not self._limited:
            return None
        return distance_infringement(self.inner.limits(world), self.shape)

    def _void(self, world: World, total: np.ndarray | None = None) -> np.ndarray:
        """Flights with no result by the rules: a no-result infringement, a distance limit
        infringed beyond 25 %, or ended (or, still flying, now) outside the scoring period.
        ``total``: the limits' infringement this step, when the caller has it already."""
        void = (self.infringed & self._voids).any(axis=-1)
        if total is not None:
            void |= total > VOID_PERCENT
        elif self._limited:
            void |= self._distance_infringement(world)[1]
        if self.rules_config.scoring_period is not None:
            when = np.where(self.ended_at >= 0, self.ended_at, world.steps[:, None])
            void |= ~self._in_period(when)
        return void

    def _ruled(self, results: np.ndarray, world: World) -> np.ndarray:
        results = results + self.infringed @ self._deduction if self.rules else results
        return np.where(self._void(world), np.nan, results)

    def results(self, world: World) -> np.ndarray:
        return self._ruled(self.inner.results(world), world)

    def parts(self, world: World) -> list[Part]:
        return [
            replace(part, results=self._ruled(part.results, world))
            for part in self.inner.parts(world)
        ]

    def penalties(self, world: World) -> np.ndarray:
        points = self.inner.penalties(world) + self.infringed @ self._points
        graded = self._distance_infringement(world)
        return points if graded is None else points + graded[0]

    def competition_penalties(self, world: World) -> np.ndarray:
        points = self.inner.competition_penalties(world)
        points = points + self.infringed @ self._competition_points
        for number, graded in enumerate(self._graded):
            if graded:
                exposure = self.exposure[..., number]
                points = points + blue_zone_points(exposure, self.site, self._caps[number])
        return points

    def limits(self, world: World) -> list[Limit]:
        return self.inner.limits(world)

    def success(self, world: World, episode_reward: np.ndarray) -> np.ndarray:
        return self.inner.success(world, episode_reward) & ~self._void(world)

    def flight_record(self, env: int, balloon: int) -> dict[str, Any]:
        record = dict(self.inner.flight_record(env, balloon))
        broken = [
            rule.name
            for rule, hit in zip(self.rules, self.infringed[env, balloon], strict=True)
            if hit
        ]
        percent = float(self.limits_infringed[env, balloon])
        if percent > 0:
            broken.append(f"distance limits infringed by {percent:.1f} % (rule 13.3)")
        if broken:
            record["infringements"] = broken
        return record

    def episode_config(self, env: int) -> dict[str, Any]:
        return self.inner.episode_config(env)

    def episode_label(self, env: int) -> str:
        return self.inner.episode_label(env)

    def drawing(self) -> Drawing:
        inner = self.inner.drawing()
        return Drawing(inner.goals, inner.radii, (*inner.areas, *self.zones))


def with_rules(task: Task, rules: RulesConfig | None, site: Site | None = None) -> Task:
    """``task`` under ``rules`` (``site``: what a blue zone's depth × time is measured in), or
    ``task`` itself when there are none and it declares no limits (:meth:`Task.limits`)."""
    limited = type(task).limits is not Task.limits
    if (rules is None or rules.empty()) and not limited:
        return task
    return RuledTask(task, rules or RulesConfig(), site)


class _InPeriod:
    """The world as the task sees it under a scoring period: its positions are valid track
    points only within the period (``track_valid``); everything else is the world's."""

    def __init__(self, world: World, in_period: np.ndarray) -> None:
        self._world = world
        self.track_valid = in_period if world.track_valid is None else world.track_valid & in_period

    def __getattr__(self, name: str) -> Any:
        return getattr(self._world, name)
