"""Competitions: flights over (possibly different) winds, flown by a field of pilots, each task
scored by the FAI formula and the competition by the sum of task points (docs/competitions.md)."""

from ballooncomp.competition.fly import CompetitionOutcome, FlightOutcome, fly_competition
from ballooncomp.competition.model import Competition, load_competition

__all__ = [
    "Competition",
    "CompetitionOutcome",
    "FlightOutcome",
    "fly_competition",
    "load_competition",
]
