"""The competition file: the field of pilots and the flights, validated before anything flies.

A YAML, TOML or JSON file (read safely: no code, bounded size)::

    name: Spring Cup
    seed: 0
    field:                      # the balloons, in order
      - {name: Planner, pilot: planner}
      - {name: Hover, pilot: hover}
      - {name: Random, pilot: random, count: 3}
      - {name: Agent, pilot: runs/trial}        # a run directory: its last agent
    flights:
      - name: Morning
        scenario: task:pdg      # a built-in, task:<id>, a file (relative to this one), or a mapping
      - name: Evening
        scenario: scenarios/hwz.yaml
        set: {max_steps: 150}   # overrides, as --set gives them

A competition file is shared: what it names (scenario files, their soundings and model grids,
run directories) is read only inside its own folder (docs/competitions.md).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from pydantic import Field, PrivateAttr, ValidationError

from ballooncomp.core.errors import ConfigError, explain
from ballooncomp.core.files import read_config_file
from ballooncomp.core.schema import Seed, StrictModel
from ballooncomp.pilots.by_name import PILOTS

#: the pilots that are not learned a field may name; anything else is a run directory
SCRIPTED = tuple(PILOTS)


class Entry(StrictModel):
    """One pilot of the field, flying ``count`` balloons."""

    name: str = Field(min_length=1, max_length=80, description="the name on the scoreboard")
    pilot: str = Field(
        min_length=1,
        max_length=4096,  # the longest path Linux opens (PATH_MAX)
        description=f"one of {', '.join(SCRIPTED)}, or a run directory (a trained agent)",
    )
    count: int = Field(1, ge=1, le=1000, description="balloons this pilot flies")
    version: int | None = Field(
        None, ge=0, description="a run's agent version to fly (its last by default)"
    )
    greedy: bool = Field(True, description="a trained agent's most likely actions, or sampled")


class FlightSpec(StrictModel):
    """One flight: a scenario (its wind, launch and task, one task or several in order)."""

    name: str = Field(min_length=1, max_length=80, description="the flight's name")
    scenario: str | dict[str, Any] = Field(
        description="a built-in name, task:<id>, a scenario file (relative to the competition "
        "file) or a scenario mapping"
    )
    set: dict[str, Any] = Field({}, description="overrides, as `--set key=value` gives them")


class Competition(StrictModel):
    """A competition: a field of pilots and the flights they fly."""

    name: str = Field("competition", max_length=120, description="its name")
    seed: Seed = Field(0, description="seed of flight 1; flight k uses seed + k - 1")
    field: list[Entry] = Field(min_length=1, max_length=256, description="the pilots, in order")
    flights: list[FlightSpec] = Field(min_length=1, max_length=100, description="the flights")
    _folder: Path | None = PrivateAttr(None)

    @property
    def folder(self) -> Path | None:
        """The folder of the file it was read from, in which everything it names must lie;
        None for a mapping given in Python (the caller's own, read as given)."""
        return self._folder

    def balloons(self) -> int:
        return sum(entry.count for entry in self.field)


def load_competition(source: str | Path | dict[str, Any]) -> tuple[Competition, Path]:
    """A validated competition and the folder its relative paths start from."""
    if isinstance(source, dict):
        data, base, label = source, Path.cwd(), "the given mapping"
    else:
        path = Path(source)
        if not path.is_file():
            raise ConfigError([f"no competition file {str(path)!r}"])
        data, base, label = read_config_file(path, "competition"), path.parent, str(path)
    if not isinstance(data, dict):
        raise ConfigError([f"{label} must hold a mapping of competition fields"])
    try:
        competition = Competition.model_validate(data)
    except ValidationError as error:
        raise ConfigError(explain(error, Competition), label) from None
    if not isinstance(source, dict):
        competition._folder = base.resolve()
    return competition, base
