"""Watership Down (WSD): fly in to the hare's launch point, follow the hare and drop a marker on
the target it lays out."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from pydantic import Field

from ballooncomp.task import Batch, Learning, ObservationKey, Point
from ballooncomp.task.declarations import DECLARED_SIZE, LaunchChoice, RingConfig
from ballooncomp.task.entries import steps_left
from ballooncomp.task.marks import FIRST_CHOICE
from ballooncomp.tasks.hnh import HareAndHounds, HareAndHoundsConfig
from ballooncomp.world import World


class WatershipDownConfig(HareAndHoundsConfig, RingConfig):
    hare_start: Point = Field(  # type: ignore[assignment]  # required here: the fly-in's goal
        (0.4, 0.5, 0.0), description="the hare's launch point, the goal of the fly-in"
    )
    hare_takeoff: int = Field(
        10, ge=1, description="the step the hare takes off at, from its launch point"
    )


class WatershipDown(HareAndHounds):
    """Choose a launch point between ``min_distance`` and ``max_distance`` from the hare's
    launch point (as in a Fly In), fly to it, follow the hare, which takes off at step
    ``hare_takeoff`` and flies its plan, and drop a marker on the target it lays out where its
    plan ends; the result is the distance marker–target (smaller) (AXMER 15.7: a Fly In to the
    hare's launch point, then a Hare and Hounds).

    Task action: 0 nothing, 1 drop the marker (it ends the flight), 2 + k at the first step
    launch from candidate k (every distance in every direction from the hare's launch point,
    those outside the cube excluded). Without a choice a balloon launches where the scenario
    put it, which counts only within the rings. No target, no marker or an invalid launch: no
    result. Sparse reward: 1 for a marker closer than ``radius`` to the target.
    """

    Config = WatershipDownConfig
    name = "Watership Down"
    #: learned from the flight's end back along the planner's flight, on its result: the
    #: vertical speed's curriculum did not learn it at 300,000 steps (docs/benchmark.md)
    learning = Learning("along_plan", "result")
    aliases = {**HareAndHounds.aliases, "hare_takeoff": "task.hare_takeoff"}

    @classmethod
    def takeoff_step(cls, config: WatershipDownConfig) -> int:  # type: ignore[override]
        return config.hare_takeoff

    def __init__(self, config: WatershipDownConfig, batch: Batch) -> None:
        super().__init__(config, batch)
        self.launch = LaunchChoice(config, config.hare_start, self.shape)
        self.task_actions = FIRST_CHOICE + self.launch.count
        self._launch_obs = np.broadcast_to(
            self.launch.points.astype(np.float32), (*self.shape, *self.launch.points.shape)
        )
        self._takeoff_left = steps_left(config.hare_takeoff, batch.num_balloons)

    def observation_keys(self) -> dict[str, ObservationKey]:
        return {
            **super().observation_keys(),
            "launch_points": ObservationKey(self.launch.points.shape, 0.0, 1.0, "launch choices"),
            "launched": ObservationKey((DECLARED_SIZE,), 0.0, 1.0, "the chosen launch, chosen"),
            "takeoff_left": ObservationKey(
                (1,), 0.0, 1.0, "fraction of the wait for the hare's take-off left"
            ),
        }

    def observe(self, world: World) -> dict[str, np.ndarray]:
        return {
            **super().observe(world),
            "launch_points": self._launch_obs,
            "launched": self.launch.declaration.observe(),
            "takeoff_left": self._takeoff_left.observe(world),
        }

    def reset(self, world: World, env_ids: Any, rngs: Sequence[np.random.Generator]) -> None:
        super().reset(world, env_ids, rngs)
        self.launch.reset(env_ids)

    def decide(self, world: World, task_action: np.ndarray | None) -> None:
        self.launch.decide(world, task_action)
        super().decide(world, task_action)

    def results(self, world: World) -> np.ndarray:
        return np.where(self.launch.valid, super().results(world), np.nan)

    def flight_record(self, env: int, balloon: int) -> dict[str, Any]:
        return {
            **super().flight_record(env, balloon),
            "launch": self.launch.declaration.record(env, balloon),
        }
