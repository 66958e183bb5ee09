"""Flying a competition: every flight with the whole field in one world, scored as the FAI
rules score a task (docs/paper.md §6), and the competition by the sum of points.

Everything is checked before the first flight (each flight's scenario, each pilot for each
flight: a trained agent must observe and act as the scenario asks), so a bad file fails at
once and nothing is half done.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ballooncomp.competition.model import SCRIPTED, Competition, Entry, FlightSpec
from ballooncomp.core.errors import ConfigError, UserError
from ballooncomp.core.files import confined
from ballooncomp.envs.rollout import Flight, Pilot, Rollout
from ballooncomp.envs.simulator import Simulator
from ballooncomp.pilots.by_name import make_pilot
from ballooncomp.scenario import Scenario, load_scenario, load_shared_scenario
from ballooncomp.scenario.builtin import is_name
from ballooncomp.task.scoring import FlightScores, rank_results


@dataclass(frozen=True)
class Balloon:
    """One balloon of the field: its scoreboard name and its pilot's entry."""

    name: str
    entry: Entry


@dataclass
class FlightOutcome:
    """One flight of the competition: its scenario, every balloon's flight, and the scores."""

    name: str
    scenario: Scenario
    task: str  # the task's name
    flights: list[Flight]  # one per balloon, in field order
    records: list[dict[str, Any]]  # the task's record of each balloon (marks, declarations)
    scores: FlightScores
    #: where each balloon touched down, (x, y, z), or None if it did not land
    landings: list[list[float] | None]


@dataclass
class CompetitionOutcome:
    """The whole competition: the field, every flight, and the totals."""

    name: str
    balloons: list[Balloon]
    flights: list[FlightOutcome]

    @property
    def competition_penalties(self) -> np.ndarray:
        """Each balloon's competition penalty points, summed over every flight."""
        return np.sum([f.scores.points - f.scores.score for f in self.flights], axis=0)

    @property
    def totals(self) -> np.ndarray:
        """Each balloon's competition score: the sum of its points over every task, less its
        competition penalties (which may make a flight's contribution negative)."""
        return np.sum([flight.scores.score for flight in self.flights], axis=0)

    @property
    def ranks(self) -> np.ndarray:
        """Competition ranks by total points (ties share the best rank)."""
        return rank_results(self.totals, "larger")


def field_of(competition: Competition, balloons: int | None = None) -> list[Balloon]:
    """The field, balloon by balloon: each entry ``count`` times; with ``balloons``, that many,
    the entries taken in turn. Entries of several balloons are numbered."""
    if balloons is None:
        chosen = [entry for entry in competition.field for _ in range(entry.count)]
    else:
        entries = competition.field
        chosen = [entries[number % len(entries)] for number in range(balloons)]
    counts = {id(entry): chosen.count(entry) for entry in chosen}
    seen: dict[int, int] = {}
    field = []
    for entry in chosen:
        seen[id(entry)] = seen.get(id(entry), 0) + 1
        several = counts[id(entry)] > 1
        field.append(Balloon(f"{entry.name} {seen[id(entry)]}" if several else entry.name, entry))
    return field


def flight_scenario(spec: FlightSpec, base: Path, folder: Path | None = None) -> Scenario:
    """A flight's scenario; a file name is read relative to the competition file. With
    ``folder`` (a competition file's), every file it reads must lie in that folder."""
    if folder is not None:
        scenario = load_shared_scenario(spec.scenario, folder, overrides=spec.set)
    else:
        source: Any = spec.scenario
        if isinstance(source, str) and not is_name(source):
            relative = base / source
            source = relative if relative.exists() else Path(source)
        scenario = load_scenario(source, **spec.set)
    if scenario.guide is not None:  # its pilots fly a competition's flights, no one else
        raise ConfigError(
            [
                "scenario: guide flies a share of every flight for the pilots, and a "
                "competition's flights are its pilots' alone: remove guide"
            ]
        )
    return scenario


class _Pilots:
    """Each entry's pilot for a scenario: scripted ones made per flight (the planner plans
    each), trained agents loaded once and checked against each flight's scenario."""

    def __init__(self, base: Path, folder: Path | None) -> None:
        self.base, self.folder = base, folder
        self._policies: dict[int, tuple[Any, dict[str, Any]]] = {}

    def pilot(self, number: int, entry: Entry, scenario: Scenario) -> Pilot:
        if entry.pilot in SCRIPTED:
            return make_pilot(entry.pilot, scenario)  # type: ignore[return-value]
        from ballooncomp.train.acting import AgentPilot
        from ballooncomp.train.evaluate import check_fits, load_policy

        if number not in self._policies:
            run = self.base / entry.pilot
            if self.folder is not None:  # a competition file names runs in its folder only
                try:
                    confined(self.folder, run, "the competition file's folder", entry.pilot)
                except ConfigError as error:
                    raise UserError(f"field[{number}].pilot: {error.problems[0]}") from None
            if not run.is_dir():
                raise UserError(
                    f"field[{number}].pilot: {entry.pilot!r} is neither a scripted pilot "
                    f"({', '.join(SCRIPTED)}) nor a run directory (looked for {run})"
                )
            self._policies[number] = load_policy(run, entry.version)
        policy, checkpoint = self._policies[number]
        check_fits(scenario, checkpoint)
        return AgentPilot(policy, entry.greedy)


def fly_competition(
    competition: Competition,
    base: Path = Path(),
    *,
    balloons: int | None = None,
    seed: int | None = None,
    on_flight: Callable[[int, str], None] | None = None,
) -> CompetitionOutcome:
    """Fly every flight with the whole field and score it. ``balloons``: the field's size (the
    entries in turn); ``seed``: the first flight's (the file's by default); ``on_flight(k,
    name)`` is called as flight k (1-based) starts."""
    field = field_of(competition, balloons)
    if not field:
        raise UserError("--balloons must be at least 1")
    first_seed = competition.seed if seed is None else seed
    scenarios = []
    for number, spec in enumerate(competition.flights):
        try:
            scenarios.append(flight_scenario(spec, base, competition.folder))
        except UserError as error:
            raise UserError(f"flights[{number}] ({spec.name}): {error}") from None
    index = {id(entry): number for number, entry in enumerate(competition.field)}
    pilots = _Pilots(base, competition.folder)
    for scenario in scenarios:  # every agent fits every flight, before anything flies
        for entry in competition.field:
            if entry.pilot not in SCRIPTED:
                pilots.pilot(index[id(entry)], entry, scenario)
    outcomes = []
    for number, (spec, scenario) in enumerate(zip(competition.flights, scenarios, strict=True)):
        if on_flight is not None:
            on_flight(number + 1, spec.name)
        made: dict[int, Pilot] = {}
        for balloon in field:  # one pilot object per entry: asked once a step for its balloons
            key = index[id(balloon.entry)]
            if key not in made:
                made[key] = pilots.pilot(key, balloon.entry, scenario)
        flown = [made[index[id(balloon.entry)]] for balloon in field]
        outcomes.append(_fly(spec.name, scenario, flown, first_seed + number))
    return CompetitionOutcome(competition.name, field, outcomes)


def _fly(name: str, scenario: Scenario, pilots: list[Pilot], seed: int) -> FlightOutcome:
    sim = Simulator(scenario, 1, len(pilots))
    rollout = Rollout(sim, pilots, seed=seed, rng=np.random.default_rng([seed, 4]), restart=False)
    flights = sorted(rollout.run(len(pilots)), key=lambda flight: flight.balloon)
    records = [sim.task.flight_record(0, balloon) for balloon in range(len(pilots))]
    world = sim.world
    landings = [
        world.landing[:, 0, balloon].tolist() if world.landed[0, balloon] else None
        for balloon in range(len(pilots))
    ]
    return FlightOutcome(
        name, scenario, sim.task.name, flights, records, sim.standings(0), landings
    )
