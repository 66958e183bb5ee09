"""Judge Declared Goal flown the real way: the pilot scores by dropping a marker.

An example third-party task plug-in for ballooncomp. It registers through the entry-point group
``ballooncomp.tasks`` (see this package's pyproject.toml) under the id ``jdm``, so a scenario
uses it with ``task: {id: jdm, goal: [0.4, 0.5, 0.0], radius: 0.03}``.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from pydantic import Field

from ballooncomp.task import (
    Batch,
    Drawing,
    ObservationKey,
    Point,
    Task,
    TaskConfig,
    TaskStep,
    as_point,
    distance,
)
from ballooncomp.world import World

__all__ = ["MarkerDrop", "MarkerDropConfig"]

#: the task action that drops the marker (0 does nothing)
DROP = 1


class MarkerDropConfig(TaskConfig):
    """The task's part of a scenario: ``task: {id: jdm, goal: [x, y, z], radius: r}``."""

    # A Point is validated inside the cube, so the observed goal stays within its [0, 1] bounds.
    goal: Point = Field(
        (0.4, 0.5, 0.0), description="the goal (x, y, z); the marker is measured to its (x, y)"
    )
    radius: float = Field(
        0.03,
        gt=0.0,
        description="reward 1 when the marker lands within this horizontal distance (strictly)",
    )


class MarkerDrop(Task):
    """Fly to the goal and drop a marker on it: the marker, not the balloon, is measured.

    Action: ``MultiDiscrete([vertical, 2])``; the task part is 0 (nothing) or 1 (drop the
    marker). The marker is dropped where the pilot decided, at the start of the step (the
    world's ``previous_coords``), and falls straight down to z = 0; so a balloon may drop it
    and still leave the cube during that step.

    Dropping finishes the balloon's flight (one marker, no second try); the reward of that step
    is 1 if the marker lies closer than ``radius`` to the goal horizontally, else 0. Merely
    flying over or touching the goal scores nothing.

    Result: the horizontal distance marker–goal (smaller is better); NaN ("no result") for a
    balloon that never dropped, whether it left the cube, ran out of time or is still flying.

    Observation keys: ``goal`` (3,) and ``marker_dropped`` (1,), 1.0 once the marker is down.
    """

    Config = MarkerDropConfig
    better = "smaller"
    task_actions = 2
    name = "Judge Declared Goal (marker drop)"
    aliases = {"goal": "task.goal", "radius": "task.radius"}

    def __init__(self, config: MarkerDropConfig, batch: Batch) -> None:
        super().__init__(config, batch)
        self.goal = as_point(config.goal)  # (3, 1, 1), broadcasts against (3, E, N)
        # The goal never changes: one read-only broadcast view serves every observation.
        self._goal_obs = np.broadcast_to(np.float32(config.goal), (*self.shape, 3))
        # Per-balloon state. The marker is stored axis-first like world.coords so that
        # `distance` applies to both; NaN until dropped, so that the result of a balloon
        # without a marker is NaN by plain arithmetic, with no mask to forget.
        self.dropped = np.zeros(self.shape, dtype=bool)
        self.marker = np.full((3, *self.shape), np.nan)

    def observation_keys(self) -> dict[str, ObservationKey]:
        return {
            "goal": ObservationKey((3,), 0.0, 1.0, "the goal's position"),
            "marker_dropped": ObservationKey((1,), 0.0, 1.0, "1 once the marker is dropped"),
        }

    def observe(self, world: World) -> dict[str, np.ndarray]:
        return {
            "goal": self._goal_obs,
            "marker_dropped": self.dropped[..., None].astype(np.float32),
        }

    def reset(self, world: World, env_ids: np.ndarray, rngs: Sequence[np.random.Generator]) -> None:
        """Clear the markers of the envs that start; the others keep flying untouched."""
        # Basic indexing on the env axis accepts an index array and a slice alike.
        self.dropped[env_ids] = False
        self.marker[:, env_ids] = np.nan

    def step(self, world: World, left: np.ndarray, task_action: np.ndarray | None) -> TaskStep:
        # Flying at the start of the step: still alive, or left the cube during it. Balloons
        # whose flight ended earlier cannot drop (nor be finished or rewarded).
        flying = world.alive | left
        drop = (task_action == DROP) & flying
        self.dropped |= drop
        self.marker[:2, drop] = world.previous_coords[:2, drop]
        self.marker[2, drop] = 0.0  # straight down to the ground
        # Measured from where the drop happened rather than from self.marker: the same (x, y)
        # where it matters, and no NaN comparisons for the balloons that did not drop.
        on_target = distance(world.previous_coords, self.goal, horizontal=True) < self.config.radius
        return TaskStep(reward=(drop & on_target).astype(np.float64), finished=drop)

    def results(self, world: World) -> np.ndarray:
        # NaN markers (never dropped: left the cube, out of time, still flying) give NaN.
        return distance(self.marker, self.goal, horizontal=True)

    def drawing(self) -> Drawing:
        return Drawing(self.goal.reshape(1, 3), np.array([self.config.radius]))
