"""Hare and Hounds (HNH): follow the hare balloon and drop a marker on the target it lays out."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Annotated, Any

import numpy as np
from pydantic import Field

from ballooncomp.task import (
    Batch,
    Learning,
    ObservationKey,
    Point,
    Task,
    TaskConfig,
    TaskStep,
    distance,
)
from ballooncomp.task.entries import ShownState
from ballooncomp.task.marks import MARK_SIZE, Marks, marker_step
from ballooncomp.world import World, any_true


class HareAndHoundsConfig(TaskConfig):
    hare_plan: list[Annotated[int, Field(ge=0, le=2)]] = Field(
        [1] * 8 + [0] * 8,
        min_length=1,
        max_length=100_000,
        description="the hare's vertical action at each step (the scenario's actions); it lays "
        "out its target on the ground below where it is when the plan ends",
    )
    hare_start: Point | None = Field(
        None, description="the hare's launch point; the first balloon's by default"
    )
    radius: float = Field(
        0.03, gt=0.0, description="the sparse reward pays 1 for a marker this close to the target"
    )


class HareAndHounds(Task):
    """A hare balloon, flown by its plan through the same wind, lays out a target where its
    plan ends; the hounds (the balloons flown) drop a marker on it; the result is the distance
    marker–target (smaller).

    The hare is not one of the balloons the agent flies: the task flies it beside the batch,
    one per environment, in each environment's wind (randomised or scheduled alike), kept inside
    the cube. The observation shows it as ``hare`` (x, y, z, 1 once the target is laid out: then
    the hare's position is the target). Task action: 0 nothing, 1 drop the marker (it ends the
    flight). No target or no marker: no result. Sparse reward: 1 for a marker closer than
    ``radius`` to the target once it is laid out.
    """

    Config = HareAndHoundsConfig
    better = "smaller"
    task_actions = 2
    name = "Hare and Hounds"
    #: learned from the flight's end back along the planner's flight, on its result: the
    #: vertical speed's curriculum did not learn it at 300,000 steps (docs/benchmark.md)
    learning = Learning("along_plan", "result")
    result_description = "distance marker–hare's target"
    aliases = {"hare_plan": "task.hare_plan", "radius": "task.radius"}

    def __init__(self, config: HareAndHoundsConfig, batch: Batch) -> None:
        super().__init__(config, batch)
        self.plan = np.array(config.hare_plan, dtype=np.intp)
        self.plan.flags.writeable = False
        #: the step the hare takes off at (Watership Down's hare waits at its launch point)
        self.takeoff = self.takeoff_step(config)
        self.hare = np.zeros((3, batch.num_envs, 1))  # axis-first, one hare per environment
        self.landed = np.zeros(batch.num_envs, dtype=bool)
        self.marks = Marks(1, self.shape)
        self._hare_shown = ShownState(self.shape, 4, self._hare_values)
        self._hare_shown.changed()

    def restore(self, state: dict[str, Any]) -> None:
        super().restore(state)
        self._hare_shown.changed()

    @classmethod
    def scenario_problems(
        cls, config: HareAndHoundsConfig, scenario: Any
    ) -> list[tuple[tuple[str, ...], str]]:
        problems = []
        if max(config.hare_plan) >= scenario.actions:
            problems.append(
                (
                    ("hare_plan",),
                    f"holds {max(config.hare_plan)}, but the scenario has "
                    f"{scenario.actions} actions (0 to {scenario.actions - 1})",
                )
            )
        landing = cls.takeoff_step(config) + len(config.hare_plan)
        if landing >= scenario.max_steps:
            problems.append(
                (
                    ("hare_plan",),
                    f"is {len(config.hare_plan)} steps long: the hare would lay out its target "
                    f"at step {landing}, after the episode's {scenario.max_steps} steps; "
                    "shorten it",
                )
            )
        return problems

    @classmethod
    def takeoff_step(cls, config: HareAndHoundsConfig) -> int:
        """The step the hare takes off at: with the hounds."""
        return 0

    def observation_keys(self) -> dict[str, ObservationKey]:
        return {
            "hare": ObservationKey((4,), 0.0, 1.0, "the hare (x, y, z), 1 once its target is out"),
            "marks": ObservationKey((MARK_SIZE,), 0.0, 1.0, "the marker, made"),
        }

    def observe(self, world: World) -> dict[str, np.ndarray]:
        return {"hare": self._hare_shown.value, "marks": self.marks.observe()}

    def _hare_values(self) -> np.ndarray:
        hare = np.concatenate([self.hare[:, :, 0].T, self.landed[:, None]], axis=1)
        return np.broadcast_to(hare.astype(np.float32)[:, None], (*self.shape, 4))

    def target(self) -> np.ndarray:
        """Each environment's target (3, E, 1), NaN until laid out."""
        return np.where(self.landed[None, :, None], self.hare, np.nan)

    def reset(self, world: World, env_ids: Any, rngs: Sequence[np.random.Generator]) -> None:
        start = self.config.hare_start
        self.hare[:, env_ids, 0] = (
            world.start_coords[:, env_ids, 0] if start is None else np.reshape(start, (3, 1))
        )
        self.landed[env_ids] = False
        self.marks.reset(env_ids)
        self._hare_shown.changed()

    def decide(self, world: World, task_action: np.ndarray | None) -> None:
        # The hare moves in the wind of the coming step, as the balloons do, from its take-off.
        flown = world.steps - self.takeoff  # steps of its plan flown: negative before take-off
        planned = (flown >= 0) & (flown < len(self.plan))
        if not any_true(planned):  # every hare is waiting, or its plan is over
            return
        flying = ~self.landed & planned
        if not any_true(flying):
            return
        wind = world.wind_at(self.hare)[:, 0]
        climb = world.climb[self.plan[np.clip(flown, 0, len(self.plan) - 1)]]
        move = np.stack([wind.real, wind.imag, climb * world.vertical_speed[:, 0]])
        self.hare[:, :, 0] = (self.hare[:, :, 0] + move * flying).clip(0.0, 1.0)
        down = flying & (flown + 1 >= len(self.plan))
        if any_true(down):
            self.hare[2, down, 0] = 0.0
            self.landed |= down
        self._hare_shown.changed()

    def step(self, world: World, left: np.ndarray, task_action: np.ndarray | None) -> TaskStep:
        return marker_step(
            self.marks, world, left, task_action, lambda: self.results(world) < self.config.radius
        )

    def results(self, world: World) -> np.ndarray:
        if self.marks.none_made():  # no marker, no result: nothing to compute
            return np.full(self.shape, np.nan)
        return distance(self.marks.mark(0), self.target(), horizontal=True)

    def flight_record(self, env: int, balloon: int) -> dict[str, Any]:
        target = self.target()[:, env, 0]
        return {
            "target": None if np.isnan(target).any() else target.tolist(),
            "marks": self.marks.record(env, balloon),
        }
