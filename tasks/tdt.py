"""3-D Shape (3DT): fly inside a declared airspace; the distance flown inside it scores."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from pydantic import Field

from ballooncomp.task import (
    Batch,
    Drawing,
    Learning,
    ObservationKey,
    Task,
    TaskConfig,
    TaskStep,
    constant,
    distance,
)
from ballooncomp.task.areas import (
    AREA_SIZE,
    AreaConfig,
    CylinderConfig,
    areas_vector,
    inside_any,
)
from ballooncomp.task.entries import steps_left
from ballooncomp.world import World, any_true, put_rows


class ThreeDShapeConfig(TaskConfig):
    shape: list[AreaConfig] = Field(
        [CylinderConfig(center=(0.4, 0.5), radius=0.15, floor=0.3, ceiling=0.6)],
        min_length=1,
        max_length=16,
        description="the airspace: the union of these cylinders and boxes",
    )
    time_limit: int = Field(100, ge=1, description="steps of flight; the task ends then")
    target: float = Field(
        0.2, ge=0.0, description="the sparse reward pays 1 for this distance flown inside"
    )


class ThreeDShape(Task):
    """Fly inside the airspace (the union of the ``shape`` cylinders and boxes) as long a way as
    possible: the result is the horizontal distance flown in steps that start and end inside it
    (larger). The task ends the flight after ``time_limit`` steps (a termination); a landing
    keeps the distance flown until then; leaving the cube through a side or the ceiling gives
    no result.

    No task action. Sparse reward: 1 at the time limit for a distance of at least ``target``.
    """

    Config = ThreeDShapeConfig
    better = "larger"
    name = "3-D Shape"
    #: along the planner's flight, in steps of a tenth: in steps of a fifth the handover at
    #: 40 % was never learned (docs/benchmark.md)
    learning = Learning("along_plan", stages=10)
    result_description = "distance flown inside the airspace"
    aliases = {"time_limit": "task.time_limit"}
    result_scale = 0.5

    @classmethod
    def scenario_problems(cls, config: ThreeDShapeConfig, scenario: Any) -> list:
        if config.time_limit > scenario.max_steps:
            return [
                (
                    ("time_limit",),
                    f"{config.time_limit} exceeds max_steps "
                    f"{scenario.max_steps}: the episode would end first; lower it",
                )
            ]
        return []

    @classmethod
    def reference(cls) -> dict[str, Any]:
        return {"max_steps": 100}

    def __init__(self, config: ThreeDShapeConfig, batch: Batch) -> None:
        super().__init__(config, batch)
        self.areas = [area.build("airspace") for area in config.shape]
        self.flown = np.zeros(self.shape)
        size = AREA_SIZE * len(self.areas)
        self._shape_obs = np.broadcast_to(areas_vector(self.areas), (*self.shape, size))
        self._time_left = steps_left(config.time_limit, batch.num_balloons)
        self._nobody = constant(np.zeros(self.shape, dtype=bool))

    def observation_keys(self) -> dict[str, ObservationKey]:
        return {
            "airspace": ObservationKey((AREA_SIZE * len(self.areas),), 0.0, 2.0, "the airspace"),
            "time_left": ObservationKey((1,), 0.0, 1.0, "fraction of the time limit left"),
        }

    def observe(self, world: World) -> dict[str, np.ndarray]:
        return {"airspace": self._shape_obs, "time_left": self._time_left.observe(world)}

    def reset(self, world: World, env_ids: Any, rngs: Sequence[np.random.Generator]) -> None:
        put_rows(self.flown, env_ids, 0.0)

    def step(self, world: World, left: np.ndarray, task_action: np.ndarray | None) -> TaskStep:
        # where each step started and where it ended, in one pass over the areas
        ends = inside_any(self.areas, np.stack([world.previous_coords, world.coords], axis=1))
        inside = ends[0] & ends[1] & world.alive
        if any_true(inside):  # (adding 0 to the others changes nothing)
            step = distance(world.coords, world.previous_coords, horizontal=True)
            self.flown += np.where(inside, step, 0.0)
        at_limit = world.steps >= self.config.time_limit
        if not any_true(at_limit):
            return TaskStep(np.zeros(self.shape), self._nobody)
        finished = at_limit[:, None] & world.alive
        good = finished & (self.flown >= self.config.target)
        return TaskStep(good.astype(np.float64), finished)

    def results(self, world: World) -> np.ndarray:
        return np.where(world.escaped, np.nan, self.flown)  # a landing keeps what it flew

    def flight_record(self, env: int, balloon: int) -> dict[str, Any]:
        return {"flown_inside": float(self.flown[env, balloon])}

    def drawing(self) -> Drawing:
        return Drawing(areas=tuple(self.areas))
