"""Exploration bonuses: intrinsic rewards added to the task's while training, never tested.

``count`` (count-based exploration, as MBIE-EB and #Exploration): the cube is cut into cells of
``cell`` cube units; every time a balloon ends a step in a cell the cell's count N grows by one
and the step earns ``scale / sqrt(N)`` on top of the task's reward. New places pay, known ones
pay less and less, so a sparse task's reward is found by flying where no flight has been yet,
and the bonus fades as the places are known. The counts are one trial's (all tasks of its
curriculum), saved with its state. Episode rewards, success and every test are the task's own.
"""

from __future__ import annotations

import math
from typing import Literal

import numpy as np
from pydantic import Field

from ballooncomp.core.schema import StrictModel


class ExplorationConfig(StrictModel):
    """An exploration bonus added to training rewards (tests and results never see it)."""

    kind: Literal["none", "count"] = Field(
        "none", description="none, or count: scale / sqrt(visits) per cell of the cube"
    )
    scale: float = Field(0.05, gt=0, le=10, description="the bonus of a never-visited cell")
    cell: float = Field(
        0.05, ge=0.01, le=1, description="cell size, cube units, each axis (at most 100³ cells)"
    )


class CountBonus:
    """Visit counts over cells of the cube (positions outside it count in the border cells)."""

    def __init__(self, config: ExplorationConfig) -> None:
        self.scale, self.cell = config.scale, config.cell
        cells = math.ceil(1.0 / config.cell)
        self.counts = np.zeros((cells, cells, cells), dtype=np.int64)

    def __call__(self, positions: np.ndarray, active: np.ndarray) -> np.ndarray:
        """The bonus of each slot that flew this step, ending at ``positions`` (B, 3): the
        step's visits are counted first, so balloons sharing a new cell share its bonus."""
        index = np.clip((positions / self.cell).astype(np.int64), 0, self.counts.shape[0] - 1)
        cells = np.ravel_multi_index(index[active].T, self.counts.shape)
        counts = self.counts.reshape(-1)
        np.add.at(counts, cells, 1)
        bonus = np.zeros(len(positions))
        bonus[active] = self.scale / np.sqrt(counts[cells])
        return bonus

    def state(self) -> np.ndarray:
        return self.counts.copy()

    def restore(self, counts: np.ndarray) -> None:
        if counts.shape != self.counts.shape:
            raise ValueError(f"exploration counts of shape {counts.shape}, not {self.counts.shape}")
        self.counts[...] = counts


def make_bonus(config: ExplorationConfig) -> CountBonus | None:
    """The configured bonus, or None for no exploration bonus."""
    return CountBonus(config) if config.kind == "count" else None
