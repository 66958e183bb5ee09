"""Time-varying and randomised wind: schedules of tables over steps, per-episode randomisation.

Both act on station tables only (see :mod:`ballooncomp.world.wind`): a schedule's keyframes share
one geometry, and a randomiser rotates, scales and perturbs a table. So the wind felt by a balloon
and the wind it observes always come from the same numbers.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Literal

import numpy as np

from ballooncomp.world.wind import WindField


class WindSchedule:
    """Wind tables keyed by step: held until the next keyframe, or blended linearly between them.

    ``steps[0]`` must be 0; after the last keyframe its wind holds.
    """

    def __init__(
        self,
        steps: Sequence[int],
        fields: Sequence[WindField],
        interpolation: Literal["hold", "linear"] = "hold",
    ) -> None:
        if len(steps) != len(fields) or not fields:
            raise ValueError("a schedule needs one field per keyframe step, at least one")
        self.steps = np.asarray(steps, dtype=np.int64)
        if self.steps[0] != 0 or np.any(np.diff(self.steps) <= 0):
            raise ValueError(f"keyframe steps must start at 0 and increase, got {list(steps)}")
        for field in fields[1:]:
            if not fields[0].same_geometry(field):
                raise ValueError(
                    "every keyframe must use the same stations and lookup as the first"
                )
        if interpolation not in ("hold", "linear"):
            raise ValueError(f"interpolation must be 'hold' or 'linear', got {interpolation!r}")
        self.geometry = fields[0]
        self.interpolation = interpolation
        self.tables = np.stack([field.table for field in fields])  # (K, S)

    def table_at(self, step: np.ndarray) -> np.ndarray:
        """Tables for each environment's step count, shape (E, S)."""
        step = np.asarray(step)
        key = np.searchsorted(self.steps, step, side="right") - 1
        if self.interpolation == "hold" or len(self.steps) == 1:
            return self.tables[key]
        following = np.minimum(key + 1, len(self.steps) - 1)
        span = np.maximum(self.steps[following] - self.steps[key], 1)
        frac = np.where(following > key, (step - self.steps[key]) / span, 0.0)
        return self.tables[key] * (1.0 - frac[:, None]) + self.tables[following] * frac[:, None]


@dataclass(frozen=True)
class WindRandomization:
    """Per-episode changes to the wind, drawn from the environment's generator.

    Each episode the whole field is turned by an angle uniform in ±``rotation_deg``, its speeds
    multiplied by a factor uniform in ``speed_scale``, and each station's (u, v) moved by a
    uniform amount in ±``noise`` per component.
    """

    rotation_deg: float = 0.0
    speed_scale: tuple[float, float] = (1.0, 1.0)
    noise: float = 0.0

    def draw(self, rng: np.random.Generator, num_stations: int) -> tuple[complex, np.ndarray]:
        """One episode's (factor, additive noise): table' = factor · table + noise."""
        angle = np.deg2rad(rng.uniform(-self.rotation_deg, self.rotation_deg))
        scale = rng.uniform(*self.speed_scale)
        noise = rng.uniform(-self.noise, self.noise, size=(num_stations, 2))
        return scale * np.exp(1j * angle), noise[:, 0] + 1j * noise[:, 1]
