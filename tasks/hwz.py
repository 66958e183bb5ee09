"""Hesitation Waltz (HWZ): several goals are set; the pilot picks one in flight."""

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
    constant,
    distance,
    squared_distance,
    squared_limit,
)
from ballooncomp.world import World


class HesitationWaltzConfig(TaskConfig):
    goals: list[Point] = Field(
        min_length=1, description="the goals (x, y, z); reaching any of them counts"
    )
    radius: float = Field(0.03, gt=0.0, description="a goal is reached within this distance")


class HesitationWaltz(Task):
    """Reach any one of the goals: +1 when closer than ``radius`` to one of them.

    The observation holds every goal, so the pilot can choose. The result is the distance to the
    nearest goal from the flight's closest valid track point (smaller is better): the closest
    of its logged positions, its last one and where it touched down if it landed; a balloon
    that left the cube through a side or the ceiling has no result.
    """

    Config = HesitationWaltzConfig
    better = "smaller"
    name = "Hesitation Waltz"
    result_description = "distance nearest goal–closest track point"
    aliases = {"goals": "task.goals", "radius": "task.radius"}
    site_fields = {"goals": "points", "radius": "distance"}

    @classmethod
    def reference(cls) -> dict:
        # Both goals upwind: either needs the loop through the upper layer (a goal downwind
        # would be reached by hovering along the ground, no decision).
        return {"task": {"goals": [[0.4, 0.5, 0.0], [0.3, 0.5, 0.0]]}}

    def __init__(self, config: HesitationWaltzConfig, batch: Batch) -> None:
        super().__init__(config, batch)
        self.goals = constant(config.goals, np.float64)  # (K, 3)
        self._goals_t = self.goals.T.reshape(3, -1, 1, 1)  # (3, K, 1, 1) against (3, 1, E, N)
        self._squared_limit = squared_limit(config.radius)
        self.closest = BestTrackPoint("smaller", self.shape)
        self._goals_obs = np.broadcast_to(
            self.goals.astype(np.float32), (*self.shape, *self.goals.shape)
        )

    def reset(self, world: World, env_ids: Any, rngs: Sequence[np.random.Generator]) -> None:
        self.closest.reset(env_ids)

    def observation_keys(self) -> dict[str, ObservationKey]:
        return {"goals": ObservationKey(self.goals.shape, 0.0, 1.0, "every goal's position")}

    def observe(self, world: World) -> dict[str, np.ndarray]:
        return {"goals": self._goals_obs}

    def nearest_distance(self, world: World) -> np.ndarray:
        """(E, N) distance from each balloon to its nearest goal."""
        return distance(world.last_point()[:, None], self._goals_t).min(axis=0)

    def step(self, world: World, left: np.ndarray, task_action: np.ndarray | None) -> TaskStep:
        nearest = squared_distance(world.coords[:, None], self._goals_t).min(axis=0)
        self.closest.log(np.sqrt(nearest), world)
        reached = (nearest <= self._squared_limit) & world.alive  # distance < radius, exactly
        return TaskStep(reached.astype(np.float64), reached)

    def results(self, world: World) -> np.ndarray:
        last = self.nearest_distance(world)
        return np.where(world.escaped, np.nan, self.closest.better_of(last))

    def drawing(self) -> Drawing:
        return Drawing(self.goals, np.full(len(self.goals), self.config.radius))
