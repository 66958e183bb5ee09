"""Judge Declared Goal (JDG): fly to the goal the director set; the reference task."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from pydantic import Field

from ballooncomp.task import (
    Batch,
    BestTrackPoint,
    Drawing,
    ObservationKey,
    Point,
    Task,
    TaskConfig,
    TaskStep,
    as_point,
    constant,
    distance,
    squared_distance,
    squared_limit,
)
from ballooncomp.task.areas import BoxConfig
from ballooncomp.world import World


class JudgeDeclaredGoalConfig(TaskConfig):
    goal: Point = Field((0.4, 0.5, 0.0), description="the goal (x, y, z); on the ground when z = 0")
    radius: float = Field(
        0.03, gt=0.0, description="the goal is reached within this 3-D distance (strictly less)"
    )
    goal_area: BoxConfig | None = Field(
        None,
        description="draw each episode's goal uniformly in this box instead (one per "
        "environment; the observation shows it): for goal-conditioned training",
    )


class JudgeDeclaredGoal(Task):
    """Reach the goal: +1 once the balloon is closer than ``radius`` to it, 0 otherwise.

    Reaching the goal ends the flight. The result is the distance to the goal from the
    flight's closest valid track point (smaller is better), as the rules measure a flight
    without a marker: the closest of its logged positions (one per step), its last one, and
    where it touched down if it landed. One that left the cube through a side or the ceiling
    has no result.
    """

    Config = JudgeDeclaredGoalConfig
    better = "smaller"
    name = "Judge Declared Goal"
    result_description = "distance goal–closest track point"
    aliases = {"goal": "task.goal", "radius": "task.radius"}
    site_fields = {"goal": "point", "radius": "distance"}

    def __init__(self, config: JudgeDeclaredGoalConfig, batch: Batch) -> None:
        super().__init__(config, batch)
        self._squared_limit = squared_limit(config.radius)  # distance < radius, exactly
        # the closest track point: result-only state, so the planner's search stays exact
        self.closest = BestTrackPoint("smaller", self.shape)
        if config.goal_area is None:
            self.goal = constant(as_point(config.goal))
            self._goal_obs = np.broadcast_to(np.float32(config.goal), (*self.shape, 3))
        else:  # each environment's goal, (3, E, 1), drawn at its reset: the task's state
            self.goal = np.broadcast_to(as_point(config.goal), (3, self.shape[0], 1)).copy()

    def reset(self, world: World, env_ids: np.ndarray, rngs: Sequence[np.random.Generator]) -> None:
        self.closest.reset(env_ids)
        area = self.config.goal_area
        if area is None:
            return
        for env in np.arange(self.shape[0])[env_ids]:
            self.goal[:, env, 0] = rngs[env].uniform(area.low, area.high)

    def observation_keys(self) -> dict[str, ObservationKey]:
        return {"goal": ObservationKey((3,), 0.0, 1.0, "the goal's position")}

    def episode_config(self, env: int) -> dict[str, Any]:
        if self.config.goal_area is None:
            return {}
        return {"goal": self.goal[:, env, 0].tolist(), "goal_area": None}

    def observe(self, world: World) -> dict[str, np.ndarray]:
        if self.config.goal_area is None:
            return {"goal": self._goal_obs}
        goals = np.moveaxis(self.goal, 0, -1).astype(np.float32)  # (E, 1, 3)
        return {"goal": np.broadcast_to(goals, (*self.shape, 3))}

    def step(self, world: World, left: np.ndarray, task_action: np.ndarray | None) -> TaskStep:
        squared = squared_distance(world.coords, self.goal)
        self.closest.log(np.sqrt(squared), world)
        reached = (squared <= self._squared_limit) & world.alive
        return TaskStep(reached.astype(np.float64), reached)

    def results(self, world: World) -> np.ndarray:
        last = distance(world.last_point(), self.goal)
        return np.where(world.escaped, np.nan, self.closest.better_of(last))

    def drawing(self) -> Drawing:
        # A drawn goal: the first environment's (the one a figure or a single env shows).
        return Drawing(self.goal[:, :1, 0].reshape(1, 3), np.array([self.config.radius]))
