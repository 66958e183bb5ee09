"""The winds a pilot was briefed with: what the observation shows in the ``forecast`` wind
observation, while the world flies the truth (a drawn perturbation, an ensemble member, another
sounding)."""

from __future__ import annotations

import numpy as np

from ballooncomp.world.schedule import WindSchedule
from ballooncomp.world.wind import WindField, with_table


class Forecast:
    """A wind read at each environment's step count, never drawn: a field, or a schedule's
    keyframes; a schedule of several members (an ensemble) is briefed as their mean."""

    def __init__(self, wind: WindField | WindSchedule) -> None:
        if isinstance(wind, WindSchedule) and wind.num_members > 1:
            mean = wind.tables.mean(axis=0)  # (K, S): the members' mean at each keyframe
            fields = [with_table(wind.geometry, table) for table in mean]
            wind = WindSchedule(wind.steps.tolist(), fields, wind.interpolation)
        self.wind = wind
        self.geometry = wind.geometry if isinstance(wind, WindSchedule) else wind

    @property
    def varies(self) -> bool:
        """Whether the briefed wind changes with the step (a schedule's keyframes)."""
        return isinstance(self.wind, WindSchedule) and self.wind.varies

    def tables(self, steps: np.ndarray) -> np.ndarray:
        """The briefed station winds at each environment's step, (E, S) complex ``u + i v``."""
        if isinstance(self.wind, WindSchedule):
            return self.wind.table_at(np.asarray(steps))
        return np.broadcast_to(self.wind.table, (len(steps), self.wind.num_stations))

    def corrected(self, correction: np.ndarray) -> WindField | WindSchedule:
        """The briefed wind with ``correction`` (S,) complex added to every station's wind at
        every step: a forecast a pilot corrected by the winds it felt."""
        wind = self.wind
        if isinstance(wind, WindSchedule):
            fields = [with_table(self.geometry, table + correction) for table in wind.tables[0]]
            return WindSchedule(wind.steps.tolist(), fields, wind.interpolation)
        return with_table(wind, wind.table + correction)
