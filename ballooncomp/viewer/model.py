"""The replay's data: plain JSON-ready mappings the page's script draws.

A replay is a title, scenes (one per flight: a run's agent versions, a competition's flights)
and, for a competition, the overall standings. A scene holds the scenario's stations and the
winds at every step where they change, the task's goals, radii and areas, the site's units,
and each balloon's track, the wind it felt at each step, how and when its flight ended, its
result and its marks and declarations (found in the task's flight record by their shape:
``[step, x, y, z]`` lists and ``{"step", "point"}`` mappings, whatever the task).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ballooncomp.envs.rollout import Flight
from ballooncomp.envs.simulator import Simulator
from ballooncomp.scenario import Scenario
from ballooncomp.world import WindSchedule, World


@dataclass
class Entry:
    """One balloon of a scene: its name and flight, and what a competition adds."""

    name: str
    flight: Flight
    pilot: str = ""
    record: dict[str, Any] = field(default_factory=dict)
    points: float | None = None
    rank: int | None = None


def _rounded(values: Any, digits: int = 6) -> Any:
    return np.round(np.asarray(values, dtype=np.float64), digits).tolist()


def _areas(drawing_areas: Sequence[Any]) -> list[dict[str, Any]]:
    shapes = []
    for area in drawing_areas:
        role = getattr(area, "role", "area")
        if hasattr(area, "radius"):
            shapes.append(
                {
                    "kind": "cylinder",
                    "role": role,
                    "center": _rounded(area.center),
                    "radius": float(area.radius),
                    "floor": float(area.floor),
                    "ceiling": float(area.ceiling),
                }
            )
        else:
            shapes.append(
                {
                    "kind": "box",
                    "role": role,
                    "low": _rounded(area.low),
                    "high": _rounded(area.high),
                }
            )
    return shapes


def marks_of(record: Any, label: str = "") -> list[dict[str, Any]]:
    """Marks and declarations in a task's flight record, by their shape (see the module)."""
    found: list[dict[str, Any]] = []
    if isinstance(record, dict):
        if "point" in record and "step" in record and len(record["point"]) == 3:
            found.append(
                {
                    "label": label or "declared",
                    "step": int(record["step"]),
                    "point": _rounded(record["point"]),
                }
            )
        for key, value in record.items():
            if key != "point":
                found += marks_of(value, key)
    elif (
        isinstance(record, list)
        and record
        and all(isinstance(item, list) and len(item) == 4 for item in record)
    ):
        for number, (step, *point) in enumerate(record, start=1):
            found.append(
                {
                    "label": f"{label or 'mark'} {number}",
                    "step": int(step),
                    "point": _rounded(point),
                }
            )
    return found


def _winds(scenario: Scenario, steps: int) -> tuple[list[int], list[Any], World]:
    """The stations' winds (u, v) at each step where they change, and a world to read them."""
    world = World(scenario.build_wind(), 1, 1, max_steps=steps + 2, actions=scenario.actions)
    schedule = world.schedule
    varies = isinstance(schedule, WindSchedule) and schedule.varies
    keys = list(range(steps + 1)) if varies else [0]
    tables = []
    for step in keys:
        world.set_steps(step)
        tables.append(_rounded(world.station_winds()[0], 7))
    return keys, tables, world


def scene(
    name: str,
    scenario: Scenario,
    entries: Sequence[Entry],
    table: dict[str, Any] | None = None,
) -> dict[str, Any]:
    """One flight's scene. Winds are the scenario's own (a randomised wind is shown as it is
    without its per-episode draw, and said so)."""
    sim = Simulator(scenario, 1, max(1, len(entries)))
    drawing = sim.task.drawing()
    steps = max((entry.flight.steps for entry in entries), default=0)
    wind_steps, winds, world = _winds(scenario, steps)
    site = scenario.build_site()
    balloons = []
    for entry in entries:
        track = np.asarray(entry.flight.positions, dtype=np.float64).reshape(-1, 3)
        felt = []
        for step, point in enumerate(track):
            world.set_steps(min(step, steps))
            wind = world.wind_at(point.reshape(3, 1, 1))[0, 0]
            felt.append([round(float(wind.real), 7), round(float(wind.imag), 7)])
        balloons.append(
            {
                "name": entry.name,
                "pilot": entry.pilot,
                "track": _rounded(track),
                "felt": felt,
                "end": int(entry.flight.steps),
                "outcome": entry.flight.outcome,
                "success": bool(entry.flight.success),
                "result": entry.flight.result,
                "result_text": scenario.result_text(entry.flight.result),
                "points": entry.points,
                "rank": entry.rank,
                "marks": marks_of(entry.record),
            }
        )
    return {
        "name": name,
        "scenario": scenario.name,
        "task": sim.task.name or scenario.task.id,
        "steps": steps,
        "randomised": scenario.wind_randomization is not None,
        "site": None
        if site is None
        else {
            "name": site.name,
            "size_m": site.size_m,
            "floor_m": site.floor_m,
            "ceiling_m": site.ceiling_m,
            "ground_m": site.ground_m,
            "step_s": site.step_s,
        },
        "stations": _rounded(world.wind.stations),
        "wind_steps": wind_steps,
        "winds": winds,
        "goals": _rounded(drawing.goals.reshape(-1, 3)),
        "radii": None if drawing.radii is None else _rounded(drawing.radii),
        "areas": _areas(drawing.areas),
        "balloons": balloons,
        "table": table,
    }


def replay(
    title: str, scenes: list[dict[str, Any]], standings: dict[str, Any] | None = None
) -> dict[str, Any]:
    return {"title": title, "scenes": scenes, "standings": standings, "format": 1}
