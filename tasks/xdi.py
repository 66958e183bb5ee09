"""Maximum Distance (XDI): mark inside the scoring area, as far from the launch as possible."""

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
    distance,
)
from ballooncomp.task.areas import AREA_SIZE, AreaConfig, CylinderConfig, areas_vector
from ballooncomp.task.entries import LaunchPoints
from ballooncomp.task.marks import MARK_SIZE, Marks, marker_step
from ballooncomp.world import World


class MaximumDistanceConfig(TaskConfig):
    area: AreaConfig = Field(
        CylinderConfig(center=(0.5, 0.5), radius=0.3),
        description="the scoring area: a marker outside it has no result",
    )
    target: float = Field(
        0.2, ge=0.0, description="the sparse reward pays 1 for a marker this far from the launch"
    )


class MaximumDistance(Task):
    """Drop a marker inside the scoring area as far from the launch point as possible; the
    result is the distance launch–marker on the map (larger); outside the area, no result.

    Task action: 0 nothing, 1 drop the marker (it ends the flight). Sparse reward: 1 for a
    marker with a result of at least ``target``.
    """

    Config = MaximumDistanceConfig
    better = "larger"
    task_actions = 2
    name = "Maximum Distance"
    #: learned from the flight's end back along the planner's flight, on its result: the
    #: vertical speed's curriculum did not learn it at 300,000 steps (docs/benchmark.md)
    learning = Learning("along_plan", "result")
    result_description = "distance launch–marker, marker inside the area"
    aliases = {"target": "task.target"}
    result_scale = 0.5

    def __init__(self, config: MaximumDistanceConfig, batch: Batch) -> None:
        super().__init__(config, batch)
        self.area = config.area.build()
        self.marks = Marks(1, self.shape)
        self._start_obs = LaunchPoints()
        self._area_obs = np.broadcast_to(areas_vector([self.area]), (*self.shape, AREA_SIZE))

    def observation_keys(self) -> dict[str, ObservationKey]:
        return {
            "start": ObservationKey((3,), 0.0, 1.0, "the launch point"),
            "area": ObservationKey((AREA_SIZE,), 0.0, 2.0, "the scoring area"),
            "marks": ObservationKey((MARK_SIZE,), 0.0, 1.0, "the marker, made"),
        }

    def observe(self, world: World) -> dict[str, np.ndarray]:
        return {
            "start": self._start_obs.observe(world),
            "area": self._area_obs,
            "marks": self.marks.observe(),
        }

    def reset(self, world: World, env_ids: Any, rngs: Sequence[np.random.Generator]) -> None:
        self.marks.reset(env_ids)

    def step(self, world: World, left: np.ndarray, task_action: np.ndarray | None) -> TaskStep:
        return marker_step(
            self.marks, world, left, task_action, lambda: self.results(world) >= self.config.target
        )

    def results(self, world: World) -> np.ndarray:
        if self.marks.none_made():  # no marker, no result: nothing to compute
            return np.full(self.shape, np.nan)
        mark = self.marks.mark(0)
        inside = self.area.contains(mark, horizontal=True)
        return np.where(inside, distance(mark, world.start_coords, horizontal=True), np.nan)

    def flight_record(self, env: int, balloon: int) -> dict[str, Any]:
        return {"marks": self.marks.record(env, balloon)}

    def drawing(self) -> Drawing:
        return Drawing(areas=(self.area,))
