"""Race to an Area (RTA): reach an area as fast as possible."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from pydantic import Field

from ballooncomp.task import Batch, Drawing, ObservationKey, Task, TaskConfig, TaskStep
from ballooncomp.task.areas import AREA_SIZE, AreaConfig, CylinderConfig, areas_vector
from ballooncomp.world import World, any_true, put_rows


class RaceToAnAreaConfig(TaskConfig):
    area: AreaConfig = Field(
        CylinderConfig(center=(0.3, 0.5), radius=0.05),
        description="the area to reach (a logged position inside it)",
    )


class RaceToAnArea(Task):
    """Reach the area as fast as possible: the result is the number of steps from launch to
    the first logged position inside it (smaller). Reaching it ends the flight; a balloon that
    never does has no result. Sparse reward: 1 on reaching the area.
    """

    Config = RaceToAnAreaConfig
    better = "smaller"
    name = "Race to an Area"
    result_description = "steps to reach the area"
    result_unit = "steps"
    # the result is in steps: the reference episode's 200 earn nothing (at 1, the default for
    # cube distances, every arrival earned 0 and the result reward could not tell them apart)
    result_scale = 200.0

    def __init__(self, config: RaceToAnAreaConfig, batch: Batch) -> None:
        super().__init__(config, batch)
        self.area = config.area.build()
        self.reached_at = np.full(self.shape, -1, dtype=np.int64)
        self._area_obs = np.broadcast_to(areas_vector([self.area]), (*self.shape, AREA_SIZE))

    def observation_keys(self) -> dict[str, ObservationKey]:
        return {"area": ObservationKey((AREA_SIZE,), 0.0, 2.0, "the area to reach")}

    def observe(self, world: World) -> dict[str, np.ndarray]:
        return {"area": self._area_obs}

    def reset(self, world: World, env_ids: Any, rngs: Sequence[np.random.Generator]) -> None:
        put_rows(self.reached_at, env_ids, -1)

    def step(self, world: World, left: np.ndarray, task_action: np.ndarray | None) -> TaskStep:
        reached = self.area.contains(world.coords) & world.alive
        if any_true(reached):
            self.reached_at[reached] = np.broadcast_to(world.steps[:, None], self.shape)[reached]
        return TaskStep(reached.astype(np.float64), reached)

    def results(self, world: World) -> np.ndarray:
        return np.where(self.reached_at >= 0, self.reached_at.astype(np.float64), np.nan)

    def flight_record(self, env: int, balloon: int) -> dict[str, Any]:
        step = int(self.reached_at[env, balloon])
        return {"reached_at": None if step < 0 else step}

    def drawing(self) -> Drawing:
        return Drawing(areas=(self.area,))
