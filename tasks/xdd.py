"""Maximum Distance Double Drop (XDD): two markers in the scoring areas, as far apart as possible."""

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
from ballooncomp.task.areas import (
    AREA_SIZE,
    AreaConfig,
    CylinderConfig,
    areas_vector,
    inside_any,
)
from ballooncomp.task.marks import MARK_SIZE, Marks, marker_step
from ballooncomp.world import World


class MaximumDistanceDoubleDropConfig(TaskConfig):
    areas: list[AreaConfig] = Field(
        [CylinderConfig(center=(0.5, 0.5), radius=0.3)],
        min_length=1,
        max_length=16,
        description="the scoring areas: a marker outside all of them has no result",
    )
    target: float = Field(
        0.3, ge=0.0, description="the sparse reward pays 1 for markers this far apart"
    )


class MaximumDistanceDoubleDrop(Task):
    """Drop two markers, each inside a scoring area, as far apart as possible; the result is
    the distance between them on the map (larger); a marker outside every area, or a missing
    one, gives no result.

    Task action: 0 nothing, 1 drop the next marker (the second ends the flight). Sparse
    reward: 1 at the second marker for a result of at least ``target``.
    """

    Config = MaximumDistanceDoubleDropConfig
    better = "larger"
    task_actions = 2
    name = "Maximum Distance Double Drop"
    #: learned from the flight's end back along the planner's flight, on its result: the
    #: vertical speed's curriculum did not learn it at 300,000 steps (docs/benchmark.md)
    learning = Learning("along_plan", "result")
    result_description = "distance between the two markers, both inside an area"
    aliases = {"target": "task.target"}
    result_scale = 0.5

    def __init__(self, config: MaximumDistanceDoubleDropConfig, batch: Batch) -> None:
        super().__init__(config, batch)
        self.areas = [area.build() for area in config.areas]
        self.marks = Marks(2, self.shape)
        size = AREA_SIZE * len(self.areas)
        self._areas_obs = np.broadcast_to(areas_vector(self.areas), (*self.shape, size))

    def observation_keys(self) -> dict[str, ObservationKey]:
        size = AREA_SIZE * len(self.areas)
        return {
            "areas": ObservationKey((size,), 0.0, 2.0, "the scoring areas"),
            "marks": ObservationKey((2 * MARK_SIZE,), 0.0, 1.0, "the two markers, made"),
        }

    def observe(self, world: World) -> dict[str, np.ndarray]:
        return {"areas": self._areas_obs, "marks": self.marks.observe()}

    def reset(self, world: World, env_ids: Any, rngs: Sequence[np.random.Generator]) -> None:
        self.marks.reset(env_ids)

    def step(self, world: World, left: np.ndarray, task_action: np.ndarray | None) -> TaskStep:
        # the second marker ends the flight
        return marker_step(
            self.marks, world, left, task_action, lambda: self.results(world) >= self.config.target
        )

    def results(self, world: World) -> np.ndarray:
        if self.marks.none_made():  # no marker, no result: nothing to compute
            return np.full(self.shape, np.nan)
        first, second = self.marks.mark(0), self.marks.mark(1)
        inside = inside_any(self.areas, first, True) & inside_any(self.areas, second, True)
        return np.where(inside, distance(first, second, horizontal=True), np.nan)

    def flight_record(self, env: int, balloon: int) -> dict[str, Any]:
        return {"marks": self.marks.record(env, balloon)}

    def drawing(self) -> Drawing:
        return Drawing(areas=tuple(self.areas))
