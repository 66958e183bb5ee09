"""Minimum Distance Double Drop (MDD): two markers in different scoring areas, as near to each
other as possible."""

from __future__ import annotations

import numpy as np
from pydantic import Field

from ballooncomp.task import Learning, TaskStep, distance
from ballooncomp.task.areas import AreaConfig, BoxConfig
from ballooncomp.task.marks import marker_step
from ballooncomp.tasks.xdd import MaximumDistanceDoubleDrop, MaximumDistanceDoubleDropConfig
from ballooncomp.world import World


class MinimumDistanceDoubleDropConfig(MaximumDistanceDoubleDropConfig):
    areas: list[AreaConfig] = Field(
        # two strips across the wind, downwind of the launch and 0.05 apart: the best pair
        # lies on their near edges, and neither holds the launch point
        [
            BoxConfig(low=(0.605, 0.4, 0.0), high=(0.695, 0.6, 1.0)),
            BoxConfig(low=(0.745, 0.4, 0.0), high=(0.835, 0.6, 1.0)),
        ],
        min_length=2,
        max_length=16,
        description="the scoring areas: the two markers must lie in two different ones",
    )
    target: float = Field(
        0.08,
        gt=0.0,
        description="the sparse reward pays 1 for markers closer than this to each other",
    )


class MinimumDistanceDoubleDrop(MaximumDistanceDoubleDrop):
    """Drop two markers, each in a different scoring area, as near to each other as possible;
    the result is the distance between them on the map (smaller); without marks in two
    different areas, no result (AXMER 15.15).

    Task action: 0 nothing, 1 drop the next marker (the second ends the flight). Sparse
    reward: 1 at the second marker for a result closer than ``target``.
    """

    Config = MinimumDistanceDoubleDropConfig
    better = "smaller"
    name = "Minimum Distance Double Drop"
    #: not its parent's: along the planner's flight on its result was no better here at
    #: seed 0 (docs/benchmark.md), so the default curriculum
    learning = Learning()
    result_description = "distance between the two markers, in two different areas"

    def step(self, world: World, left: np.ndarray, task_action: np.ndarray | None) -> TaskStep:
        # the second marker ends the flight
        return marker_step(
            self.marks, world, left, task_action, lambda: self.results(world) < self.config.target
        )

    def in_different_areas(self) -> np.ndarray:
        """(E, N) whether some area holds the first mark and another area the second (a mark
        on a shared border counts for both)."""
        inside = np.stack(
            [
                np.stack(
                    [area.contains(self.marks.mark(k), horizontal=True) for area in self.areas]
                )
                for k in (0, 1)
            ]
        )  # (2, A, E, N)
        pairs = inside[0][:, None] & inside[1][None, :]  # (A, A, E, N): A at most 16
        count = len(self.areas)
        return (pairs & ~np.eye(count, dtype=bool).reshape(count, count, 1, 1)).any(axis=(0, 1))

    def results(self, world: World) -> np.ndarray:
        if self.marks.none_made():  # no marker, no result: nothing to compute
            return np.full(self.shape, np.nan)
        apart = distance(self.marks.mark(0), self.marks.mark(1), horizontal=True)
        return np.where(self.in_different_areas(), apart, np.nan)
