"""Where a replay's flights come from: a run directory, a competition's output, a scenario.

Files here are shared between people: a competition's ``marks.json`` and ``scoreboard.csv``
are read within the size limits and validated, and any damage is one UserError naming the
file and the fix, never a traceback and never code run.
"""

from __future__ import annotations

import csv
import io
from collections.abc import Sequence
from pathlib import Path
from typing import Any, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, ValidationError

from ballooncomp.competition.report import MARKS, SCOREBOARD_CSV
from ballooncomp.core.errors import ConfigError, UserError, explain
from ballooncomp.core.files import confined, read_config_file, read_text
from ballooncomp.envs.rollout import Flight
from ballooncomp.pilots.by_name import make_pilot
from ballooncomp.report.flights import agent_flights, fly_one
from ballooncomp.scenario import Scenario, load_shared_scenario
from ballooncomp.viewer.model import Entry, replay, scene

#: the most balloons × steps a replay draws (each a point of every trace it is in)
MAX_POINTS = 2_000_000


class _Loose(BaseModel):
    """Validated, ignoring keys a newer version may add."""

    model_config = ConfigDict(extra="ignore", strict=False, allow_inf_nan=False)


class _Balloon(_Loose):
    balloon: str
    pilot: str = ""
    outcome: str
    steps: int = Field(ge=0)
    results: list[float | None]
    points: list[float]
    flight_points: float
    task: dict[str, Any] = {}
    track: list[tuple[float, float, float]] = Field(min_length=1)


class _Task(_Loose):
    name: str = ""
    unit: Literal["distance", "area", "steps", "degrees", "count"] = "distance"


class _Flight(_Loose):
    name: str
    scenario: dict[str, Any]
    tasks: list[_Task] = []
    balloons: list[_Balloon] = Field(min_length=1)


class _Marks(_Loose):
    competition: str
    flights: list[_Flight] = Field(min_length=1)


def is_competition(path: Path) -> bool:
    return path.is_dir() and (path / MARKS).is_file()


def is_run(path: Path) -> bool:
    return path.is_dir() and (path / "run.json").is_file()


def _flight(balloon: _Balloon) -> Flight:
    result = balloon.results[0] if len(balloon.results) == 1 else None
    return Flight(
        env=0,
        balloon=0,
        positions=np.asarray(balloon.track, dtype=np.float64),
        actions=np.zeros(0),
        steps=balloon.steps,
        reward=0.0,
        outcome=balloon.outcome,
        result=result,
        success=False,
    )


def from_competition(folder: Path) -> dict[str, Any]:
    """Every flight of a competition's output folder, with its scoreboard; the folder is
    shared, so nothing outside it is read (a link out of it is refused)."""
    path = folder / MARKS
    for own in (path, folder / SCOREBOARD_CSV):
        confined(folder, own, "the competition's folder")
    try:
        marks = _Marks.model_validate(read_config_file(path, "marks file"))
    except ValidationError as error:
        raise ConfigError(explain(error, _Marks), str(path)) from None
    _check_size(sum(len(b.track) for f in marks.flights for b in f.balloons), path)
    standings = _standings(folder / SCOREBOARD_CSV)
    scenes = []
    for number, flight in enumerate(marks.flights, start=1):
        try:
            scenario = load_shared_scenario(flight.scenario, folder, f"{path}, flight {number}")
        except ConfigError as error:
            raise UserError(f"{path}: flight {number}'s scenario is invalid: {error}") from None
        units = [task.unit for task in flight.tasks]
        order = np.argsort([-b.flight_points for b in flight.balloons], kind="stable")
        entries = [
            Entry(b.balloon, _flight(b), b.pilot, b.task, points=b.flight_points)
            for b in flight.balloons
        ]
        rows = [
            [
                flight.balloons[i].balloon,
                entries[i].flight.result,
                ", ".join(
                    scenario.result_text(result, units[k] if k < len(units) else None)
                    for k, result in enumerate(flight.balloons[i].results)
                ),
                flight.balloons[i].flight_points,
            ]
            for i in order
        ]
        table = {"header": ["balloon", "result", "points"], "rows": rows}
        scenes.append(scene(f"flight {number}: {flight.name}", scenario, entries, table))
    return replay(marks.competition, scenes, standings)


def _standings(path: Path) -> dict[str, Any] | None:
    """The overall scoreboard as the competition's CSV has it (header and rows of text)."""
    if not path.is_file():
        return None
    reader = csv.reader(io.StringIO(read_text(path, "scoreboard")))
    try:
        rows = list(reader)
    except csv.Error as error:  # e.g. a field longer than any `compete` writes
        raise UserError(
            f"{path}, line {reader.line_num}, is not a scoreboard `compete` writes ({error}); "
            "write the competition again"
        ) from None
    if len(rows) < 2:
        raise UserError(f"{path} has no rows; write the competition again")
    header = rows[0]
    keep = [
        i
        for i, name in enumerate(header)
        if name in ("rank", "balloon", "pilot", "total")
        or (name.startswith("flight ") and name.endswith(" points") and "result" not in name)
    ]
    return {
        "header": [header[i] for i in keep],
        "rows": [[row[i] if i < len(row) else "" for i in keep] for row in rows[1:]],
    }


def from_run(run: Path, versions: Sequence[int] | None, attempts: int, seed: int) -> dict[str, Any]:
    """A run's agent versions, each flying its own task: one scene each."""
    scenes = []
    for label, flight, scenario in agent_flights(run, versions, attempts, seed):
        scenes.append(scene(label, scenario, [Entry("agent", flight, label)]))
    return replay(f"{run.name}: agent versions on their tasks", scenes)


def from_scenario(
    scenario: Scenario,
    pilots: Sequence[str],
    agent: Path | None,
    version: int | None,
    seed: int,
) -> dict[str, Any]:
    """The scenario flown by each pilot named (and a run's agent), each alone, in one scene."""
    entries = []
    for name in pilots:
        entries.append(Entry(name, fly_one(scenario, make_pilot(name, scenario), seed), name))
    if agent is not None:
        from ballooncomp.train.evaluate import check_fits, load_policy, pilot_of

        policy, checkpoint = load_policy(agent, version)
        check_fits(scenario, checkpoint)
        label = f"agent {agent.name} v{checkpoint['task']}"
        entries.append(
            Entry(label, fly_one(scenario, pilot_of(policy, True, scenario), seed), label)
        )
    if not entries:
        raise UserError("name a pilot (--pilot planner) or an agent (--agent RUN) to fly it")
    _check_size(sum(len(e.flight.positions) for e in entries), Path(scenario.name))
    return replay(f"{scenario.name}", [scene(scenario.name, scenario, entries)])


def _check_size(points: int, path: Path) -> None:
    if points > MAX_POINTS:
        raise UserError(
            f"{path}: {points:,} track points, more than the {MAX_POINTS:,} a replay draws; "
            "replay fewer balloons or shorter flights"
        )
