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


def _point(value: Any) -> list[float] | None:
    """Three finite numbers, or None."""
    if not isinstance(value, list | tuple) or len(value) != 3:
        return None
    if not all(isinstance(v, int | float) and not isinstance(v, bool) for v in value):
        return None
    return _rounded(value) if np.all(np.isfinite(value)) else None


def _step(value: Any) -> int | None:
    if isinstance(value, bool) or not isinstance(value, int | float) or not np.isfinite(value):
        return None
    return int(value)


def marks_of(record: Any, label: str = "", depth: int = 0) -> list[dict[str, Any]]:
    """Marks and declarations in a task's flight record, by their shape (see the module).
    What does not have the shape (a damaged shared file) is left out, never an error."""
    found: list[dict[str, Any]] = []
    if depth > 8:
        return found
    if isinstance(record, dict):
        point, step = _point(record.get("point")), _step(record.get("step"))
        if point is not None and step is not None:
            found.append({"label": label or "declared", "step": step, "point": point})
        for key, value in record.items():
            if key != "point":
                found += marks_of(value, str(key), depth + 1)
    elif (
        isinstance(record, list)
        and record
        and all(isinstance(item, list) and len(item) == 4 for item in record)
    ):
        for number, (step, *point) in enumerate(record, start=1):
            point, step = _point(point), _step(step)
            if point is not None and step is not None:
                found.append({"label": f"{label or 'mark'} {number}", "step": step, "point": point})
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


def _felt(world: World, track: np.ndarray) -> np.ndarray:
    """The wind (u, v) at each track point in the step it was about to fly, (T, 2)."""
    felt = np.zeros((len(track), 2))
    for step, point in enumerate(track):
        world.set_steps(min(step, world.max_steps - 1))
        wind = world.wind_at(point.reshape(3, 1, 1))[0, 0]
        felt[step] = wind.real, wind.imag
    return felt


def _flown_member(
    world: World, track: np.ndarray, steps: int, members: int
) -> tuple[int | None, list[list[float]]]:
    """The wind each track point felt; in an ensemble, of the member whose winds explain the
    track's horizontal moves best (a flight's record does not name its member)."""
    if members == 1:
        return None, np.round(_felt(world, track), 7).tolist()
    moves = np.diff(track[:, :2], axis=0)[:steps]
    best, chosen = np.inf, (0, np.zeros((len(track), 2)))
    for member in range(members):
        world.set_members(member)
        felt = _felt(world, track)
        error = float(np.abs(moves - felt[: len(moves)]).sum())
        if error < best:
            best, chosen = error, (member, felt)
    return chosen[0], np.round(chosen[1], 7).tolist()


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
    members = world.num_members
    balloons = []
    for entry in entries:
        track = np.asarray(entry.flight.positions, dtype=np.float64).reshape(-1, 3)
        member, felt = _flown_member(world, track, entry.flight.steps, members)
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
                "member": member,
            }
        )
    world.set_members(0)
    return {
        "name": name,
        "scenario": scenario.name,
        "task": sim.task.name or scenario.task.id,
        "steps": steps,
        "randomised": scenario.wind_randomization is not None,
        "members": members,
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
