"""What every wind config answers: the wind it builds, whether it needs the scenario's site,
the ground it states, and the files it reads (which a run or a competition carries with it)."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Self

import numpy as np

from ballooncomp.core.schema import StrictModel
from ballooncomp.world import Site, WindField, WindSchedule


class WindConfigBase(StrictModel):
    """A wind of a scenario: ``kind`` names it in the file; :meth:`build` makes the wind field
    (or schedule) the world flies in. A wind given in the scenario needs nothing else."""

    @property
    def needs_site(self) -> bool:
        """Whether the wind is in metres (read from files): the scenario's site maps it."""
        return False

    def surface_m(self) -> float | None:
        """The ground the wind states (a sounding's surface), the site's default ground."""
        return None

    def air_temperature(self, site: Site) -> tuple[np.ndarray, np.ndarray] | None:
        """The air's temperature the wind's source states: heights (m above mean sea level)
        and kelvins; None when it states none (a thermal balloon then flies in the ISA)."""
        return None

    def files(self) -> list[str]:
        """The files the wind reads, as resolved when it was validated."""
        return []

    def with_files(self, renamed: Mapping[str, str]) -> Self:
        """The same wind reading each of its files under the name ``renamed`` gives it."""
        return self

    def build(self, site: Site | None = None) -> WindField | WindSchedule:
        raise NotImplementedError
