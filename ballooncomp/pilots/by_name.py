"""The pilots that are not learned, by the names ``fly --pilot``, ``eval --pilot``, competition
files, the viewer and the benchmark give them."""

from __future__ import annotations

from collections.abc import Callable

from ballooncomp.core.errors import UserError
from ballooncomp.envs.rollout import Pilot
from ballooncomp.pilots.replanning import MPCPilot, OraclePilot
from ballooncomp.pilots.scripted import (
    RandomPilot,
    climb_then_descend_pilot,
    hover_pilot,
    planned_pilot,
)
from ballooncomp.scenario import Scenario

#: every pilot that is not learned, by name: what each is, docs/uncertainty.md for the last two
PILOTS: dict[str, Callable[[Scenario], Pilot]] = {
    "planner": planned_pilot,  # the briefing's best flight, flown open loop
    "random": RandomPilot.of,
    "hover": hover_pilot,
    "climb-then-descend": climb_then_descend_pilot,
    "mpc": MPCPilot,  # replans on the briefing corrected by the wind felt
    "mpc-every-step": lambda scenario: MPCPilot(scenario, every=1),  # at every step with news
    "oracle": OraclePilot,  # plans on the wind each episode really flies
}


def make_pilot(name: str, scenario: Scenario) -> Pilot:
    """The pilot called ``name`` for ``scenario``; a UserError naming the choices."""
    if name not in PILOTS:
        raise UserError(f"unknown pilot {name!r}; use one of {', '.join(PILOTS)}")
    return PILOTS[name](scenario)
