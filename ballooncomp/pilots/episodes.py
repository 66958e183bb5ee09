"""Flying a pilot that is not learned over drawn episodes: ``ballooncomp eval --pilot``.

Episode i is launched in an environment seeded with ``seed + i``, so every pilot meets the same
episodes (the same drawn winds, launch points and goals), and each is counted once, however
long it flies.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ballooncomp.envs.rollout import ALONE, Fleet, Flight, Pilot, Rollout
from ballooncomp.pilots.by_name import make_pilot
from ballooncomp.scenario import Scenario

#: episodes flown side by side in one batch
BATCH = 25


@dataclass(frozen=True)
class PilotReport:
    """A pilot's flights over drawn episodes, in the order of their seeds."""

    pilot: str
    flights: list[Flight]
    #: balloons per episode's world (each flight one balloon's)
    balloons: int = 1

    @property
    def episodes(self) -> int:
        """The flights flown (each balloon's episode)."""
        return len(self.flights)

    @property
    def worlds(self) -> int:
        """The drawn episodes (worlds) they were flown in."""
        return len(self.flights) // self.balloons

    @property
    def successes(self) -> int:
        return sum(flight.success for flight in self.flights)

    @property
    def success(self) -> float:
        return self.successes / max(1, self.episodes)

    @property
    def median_result(self) -> float:
        """The median competition result of the flights that have one (NaN: none has)."""
        results = [flight.result for flight in self.flights if flight.result is not None]
        return float(np.median(results)) if results else float("nan")

    @property
    def mean_length(self) -> float:
        return float(np.mean([flight.steps for flight in self.flights]))


def fly_pilot(
    scenario: Scenario,
    pilot: str | Callable[[Scenario], Pilot],
    episodes: int,
    seed: int = 0,
    progress: Callable[[int], None] | None = None,
    name: str | None = None,
    fleet: Fleet = ALONE,
) -> PilotReport:
    """Fly the pilot called ``pilot`` (or the one ``pilot(scenario)`` makes, e.g. an agent,
    called ``name``) over ``episodes`` episodes of ``scenario``, episode i in an environment
    seeded with ``seed + i``; ``progress(n)`` hears each batch's n episodes. ``fleet``: the
    balloons of each episode's world, every one flown by the pilot and reported (an agent
    trained with ``observe_others`` flies in a fleet like its training's)."""
    make = (lambda scene: make_pilot(pilot, scene)) if isinstance(pilot, str) else pilot
    flights: list[Flight] = []
    for first in range(0, episodes, BATCH):
        count = min(BATCH, episodes - first)
        sim = fleet.simulator(scenario, count)
        rollout = Rollout(sim, make(scenario), seed=seed + first, restart=False)
        batch = rollout.run_each()
        flights += batch
        if progress is not None:
            progress(count)
    return PilotReport(name or str(pilot), flights, fleet.balloons)
