"""Shortest Flight (SFL): mark inside the scoring area, as near to the launch as possible."""

from __future__ import annotations

import numpy as np
from pydantic import Field

from ballooncomp.task import Learning, TaskStep
from ballooncomp.task.areas import AreaConfig, CylinderConfig
from ballooncomp.task.marks import marker_step
from ballooncomp.tasks.xdi import MaximumDistance, MaximumDistanceConfig
from ballooncomp.world import World


class ShortestFlightConfig(MaximumDistanceConfig):
    area: AreaConfig = Field(
        # upwind of the launch: the area's near edge (x = 0.395) is reached only through the
        # upper layer, so the shortest flight is a decision, not a drop at once
        CylinderConfig(center=(0.295, 0.5), radius=0.1),
        description="the scoring area: a marker outside it has no result",
    )
    target: float = Field(
        0.12,
        gt=0.0,
        description="the sparse reward pays 1 for a marker inside the area at most this far "
        "from the launch",
    )


class ShortestFlight(MaximumDistance):
    """Drop a marker inside the scoring area as near to the launch point as possible; the
    result is the distance launch–marker on the map (smaller); outside the area, no result
    (AXMER 15.14: the Maximum Distance task's rule, scored to the nearest mark instead of the
    furthest; here, as in XDI, the launch point is the reference point).

    Task action: 0 nothing, 1 drop the marker (it ends the flight). Sparse reward: 1 for a
    marker with a result of at most ``target``.
    """

    Config = ShortestFlightConfig
    better = "smaller"
    name = "Shortest Flight"
    #: XDI's, with a fresh policy that rarely drops: without it three seeds of five ended
    #: without a result, with it all five scored 0.92 or more (docs/benchmark.md)
    learning = Learning("along_plan", "result", task_action_prior=0.95)

    def step(self, world: World, left: np.ndarray, task_action: np.ndarray | None) -> TaskStep:
        return marker_step(
            self.marks, world, left, task_action, lambda: self.results(world) <= self.config.target
        )
