"""Maximum Distance Time (XDT): fly as far from the launch as possible within a time limit."""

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
    Task,
    TaskConfig,
    TaskStep,
    constant,
    distance,
)
from ballooncomp.task.entries import LaunchPoints, steps_left
from ballooncomp.world import World, any_true


class MaximumDistanceTimeConfig(TaskConfig):
    time_limit: int = Field(
        100,
        ge=1,
        description="steps of flight; the task ends then (a termination, not a truncation)",
    )


class MaximumDistanceTime(Task):
    """No goal: the flight ends after ``time_limit`` steps, scored by the distance flown.

    The result is the horizontal distance from the launch point to the flight's furthest valid
    track point (larger is better), as the rules measure it: the furthest of its logged
    positions, its last one and where it touched down if it landed before the time limit. The time limit belongs to the task, so reaching it *terminates* the
    episode. Leaving the cube through a side or the ceiling scores nothing: no result.

    Reward: ``result`` by default (the distance flown, paid when the time is up); the
    ``sparse`` reward pays 1 for a flight that lasts the time limit inside the cube.
    """

    Config = MaximumDistanceTimeConfig
    better = "larger"
    name = "Maximum Distance Time"
    result_description = "distance launch–furthest track point on the map"
    aliases = {"time_limit": "task.time_limit"}
    reward_default = "result"
    result_scale = 1.0  # the reward is the distance flown, in cube units
    #: along the planner's flight (on its result, the default reward): five seeds 0.89–1.02,
    #: against 0.59–1.00 on the vertical speed's curriculum (docs/benchmark.md)
    learning = Learning("along_plan")

    @classmethod
    def reference(cls) -> dict[str, Any]:
        return {"max_steps": 100}

    @classmethod
    def scenario_problems(
        cls, config: MaximumDistanceTimeConfig, scenario: Any
    ) -> list[tuple[tuple[str, ...], str]]:
        max_steps = scenario.max_steps
        if config.time_limit > max_steps:
            return [
                (
                    ("time_limit",),
                    f"{config.time_limit} exceeds max_steps {max_steps}: the episode would be "
                    "truncated before the task ends; lower it or raise max_steps",
                )
            ]
        return []

    def __init__(self, config: MaximumDistanceTimeConfig, batch: Batch) -> None:
        super().__init__(config, batch)
        self._start_obs = LaunchPoints()
        self._time_left = steps_left(config.time_limit, batch.num_balloons)
        self._nobody = constant(np.zeros(self.shape, dtype=bool))
        self.furthest = BestTrackPoint("larger", self.shape)  # result-only state

    def reset(self, world: World, env_ids: Any, rngs: Sequence[np.random.Generator]) -> None:
        self.furthest.reset(env_ids)

    def observation_keys(self) -> dict[str, ObservationKey]:
        return {
            "start": ObservationKey((3,), 0.0, 1.0, "the launch point"),
            "time_left": ObservationKey((1,), 0.0, 1.0, "fraction of the time limit left"),
        }

    def observe(self, world: World) -> dict[str, np.ndarray]:
        return {
            "start": self._start_obs.observe(world),
            "time_left": self._time_left.observe(world),
        }

    def flown(self, world: World, points: np.ndarray | None = None) -> np.ndarray:
        """Horizontal distance launch–``points`` (3, E, N); by default the flight's last point."""
        points = world.last_point() if points is None else points
        return distance(points, world.start_coords, horizontal=True)

    def step(self, world: World, left: np.ndarray, task_action: np.ndarray | None) -> TaskStep:
        self.furthest.log(self.flown(world, world.coords), world)
        at_limit = world.steps >= self.config.time_limit
        if not any_true(at_limit):
            return TaskStep(np.zeros(self.shape), self._nobody)
        finished = at_limit[:, None] & world.alive
        return TaskStep(reward=finished.astype(np.float64), finished=finished)

    def results(self, world: World) -> np.ndarray:
        return np.where(world.escaped, np.nan, self.furthest.better_of(self.flown(world)))

    def success(self, world: World, episode_reward: np.ndarray) -> np.ndarray:
        # The reward is the distance flown, not a success signal: a flight succeeds when it
        # lasts the time limit inside the cube, which is what earns a result.
        return ~world.left_cube & (world.steps >= self.config.time_limit)[:, None]
