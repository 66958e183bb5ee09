"""Minimum Distance (MDT): come back near the reference point after a minimum time."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from pydantic import Field

from ballooncomp.task import (
    Batch,
    BestTrackPoint,
    Learning,
    ObservationKey,
    Point,
    Task,
    TaskConfig,
    TaskStep,
    distance,
)
from ballooncomp.task.entries import LaunchPoints, steps_left
from ballooncomp.task.marks import MARK_SIZE, NOTHING, Marks, marker_step
from ballooncomp.world import World, any_true


class MinimumDistanceConfig(TaskConfig):
    min_steps: int = Field(
        40,
        ge=1,
        description="marks count from this step on: an earlier marker is invalid and the "
        "flight goes on",
    )
    reference: Point | None = Field(
        None, description="the reference point; the balloon's launch point by default"
    )
    radius: float = Field(
        0.03, gt=0.0, description="the sparse reward pays 1 for a marker this close to it"
    )


class MinimumDistance(Task):
    """After at least ``min_steps`` steps of flight, mark as near to the reference point as
    possible. The result (smaller is better) is the horizontal distance to the reference from
    the marker or the best valid track point after the minimum time, as the rules say (the
    logged positions from step ``min_steps`` on, the last one, and the landing if it came
    after the minimum time); a flight that marks nothing valid and lands earlier has none.

    Task action: 0 nothing, 1 drop the marker: from step ``min_steps`` on it ends the flight;
    earlier it is invalid (the rules give no result to a marker dropped too early, and fall
    back to the track) and the flight goes on. Sparse reward: 1 for a valid marker closer than
    ``radius``.
    """

    Config = MinimumDistanceConfig
    better = "smaller"
    task_actions = 2
    name = "Minimum Distance"
    #: learned from the flight's end back along the planner's flight, on its result: the
    #: vertical speed's curriculum did not learn it at 300,000 steps (docs/benchmark.md)
    learning = Learning("along_plan", "result")
    result_description = "distance reference–marker or best track point after the minimum time"
    aliases = {"min_steps": "task.min_steps", "radius": "task.radius"}

    @classmethod
    def scenario_problems(cls, config: MinimumDistanceConfig, scenario: Any) -> list:
        if config.min_steps >= scenario.max_steps:
            return [
                (
                    ("min_steps",),
                    f"{config.min_steps} leaves no time to mark in max_steps "
                    f"{scenario.max_steps}; lower it",
                )
            ]
        return []

    def __init__(self, config: MinimumDistanceConfig, batch: Batch) -> None:
        super().__init__(config, batch)
        self.marks = Marks(1, self.shape)
        self.closest = BestTrackPoint("smaller", self.shape)  # result-only state
        self._wait_left = steps_left(config.min_steps, batch.num_balloons)
        self._launch_points = LaunchPoints()
        self._fixed_reference = (
            None
            if config.reference is None
            else np.broadcast_to(np.float32(config.reference), (*self.shape, 3))
        )

    def _reference(self, world: World) -> np.ndarray:
        if self.config.reference is None:
            return world.start_coords
        return np.asarray(self.config.reference, np.float64).reshape(3, 1, 1)

    def observation_keys(self) -> dict[str, ObservationKey]:
        return {
            "reference": ObservationKey((3,), 0.0, 1.0, "the reference point"),
            "wait_left": ObservationKey((1,), 0.0, 1.0, "fraction of the minimum time left"),
            "marks": ObservationKey((MARK_SIZE,), 0.0, 1.0, "the marker, made"),
        }

    def observe(self, world: World) -> dict[str, np.ndarray]:
        fixed = self._fixed_reference
        return {
            "reference": self._launch_points.observe(world) if fixed is None else fixed,
            "wait_left": self._wait_left.observe(world),
            "marks": self.marks.observe(),
        }

    def reset(self, world: World, env_ids: Any, rngs: Sequence[np.random.Generator]) -> None:
        self.marks.reset(env_ids)
        self.closest.reset(env_ids)

    def step(self, world: World, left: np.ndarray, task_action: np.ndarray | None) -> TaskStep:
        late = (world.steps >= self.config.min_steps)[:, None]  # this step's end counts
        if any_true(late):  # the flying, and a landing at its own step
            flying = (world.alive | (left & world.landed)) & late
            points = self._from_reference(world, world.last_point())
            self.closest.log(points, world, flying)
        if task_action is not None:  # a marker dropped too early is invalid: not a mark
            task_action = np.where(late, task_action, NOTHING)
        return marker_step(
            self.marks, world, left, task_action, lambda: self._marked(world) < self.config.radius
        )

    def _from_reference(self, world: World, points: np.ndarray) -> np.ndarray:
        return distance(points, self._reference(world), horizontal=True)

    def _marked(self, world: World) -> np.ndarray:
        """The marker's distance (E, N); NaN where none was dropped."""
        if self.marks.none_made():  # no marker: nothing to compute
            return np.full(self.shape, np.nan)
        return self._from_reference(world, self.marks.mark(0))

    def results(self, world: World) -> np.ndarray:
        # every point after the minimum time was logged as it was flown (the last one too)
        best = self.closest.better_of(self._marked(world))
        return np.where(world.escaped, np.nan, best)

    def flight_record(self, env: int, balloon: int) -> dict[str, Any]:
        return {"marks": self.marks.record(env, balloon)}
