"""Real flights scored: IGC tracks projected onto a site and flown through the task as
recorded flights, scored by the same code as simulated ones (docs/competitions.md, "Scoring
real flights").

A task file (YAML, TOML or JSON) gives the site (a scenario's ``site:`` section, with its
centre's ``latitude`` and ``longitude``), the task (a scenario's ``task:`` section, the fields
the task names in ``site_fields`` in metres and seconds) and, optionally, the competitors
entered (P, when some have no track) and each pilot's marker drops (UTC times) instead of the
markers recorded in the tracks.

Each track is resampled to the site's step and flown in an environment of its own by a
:class:`RecordedWorld`: the world of the simulator, whose balloons move along their tracks
instead of in the wind. The task sees a recorded flight as any other: its marker drops as the
task's :attr:`~ballooncomp.task.Task.marker_action` at the step they were made, its last fix as
its landing. The field is then scored by :func:`~ballooncomp.task.scoring.flight_scores` and
written by the scoreboard writers ``compete`` uses, so ``replay`` shows real flights too.

Projection: equirectangular around the site's centre on the WGS84 ellipsoid (the meridian and
prime-vertical radii of curvature at the centre's latitude). On a site tens of kilometres
across its error is a scale error in x of about tan(latitude) × (north–south distance from the
centre, in radians): 0.19 % at 10 km from the centre at 50° N, 2 m on a distance of 1 km.
"""

from __future__ import annotations

import dataclasses
import functools
import math
import re
from collections.abc import Sequence
from dataclasses import dataclass, replace
from datetime import date
from pathlib import Path
from typing import Any

import numpy as np
import yaml
from pydantic import Field, ValidationError, field_validator

from ballooncomp.competition.fly import Balloon, CompetitionOutcome, FlightOutcome
from ballooncomp.competition.igc import Fix, Marker, Track, clean_name, read_igc, write_igc
from ballooncomp.competition.model import Entry
from ballooncomp.core.errors import ConfigError, UserError, explain
from ballooncomp.core.files import atomic_write, read_config_file
from ballooncomp.core.schema import StrictModel
from ballooncomp.envs.conventions import outcome_names
from ballooncomp.envs.rollout import Flight
from ballooncomp.envs.simulator import Simulator
from ballooncomp.scenario import Scenario, load_scenario
from ballooncomp.scenario.site import SiteConfig
from ballooncomp.task import registry
from ballooncomp.task.scoring import FlightScores, flight_scores
from ballooncomp.task.site_units import task_in_cube, task_in_site
from ballooncomp.world import Site, World, WorldStep

#: the wind a recorded flight's scenario names: none (its balloons follow their tracks)
CALM = {"kind": "layers", "altitudes": [0.0], "direction_deg": [0.0], "speed": [0.0]}
#: WGS84's semi-major axis (m) and first eccentricity squared
WGS84_A, WGS84_E2 = 6_378_137.0, 6.694_379_990_14e-3
#: the most tracks scored at once (a competition's field)
MAX_TRACKS = 256
#: the most steps a recorded flight may take (a scenario's max_steps)
MAX_STEPS = 1_000_000
#: the most positions of all recorded flights together (the longest × the tracks): 240 MB
MAX_POSITIONS = 10_000_000
#: the most fixes read from the tracks together (256 two-hour flights at 1 s are 1.8 million)
MAX_FIXES = 5_000_000
_CLOCK = re.compile(r"^(\d{2}):(\d{2}):(\d{2})$")


# -------------------------------------------------------------------------------- projection
@dataclass(frozen=True)
class Projection:
    """Latitude and longitude ↔ metres east and north of a site's south-west corner, by an
    equirectangular projection around the site's centre (the module's note on its error)."""

    latitude: float  # the centre's, degrees
    longitude: float
    size_m: float  # the site's side

    @classmethod
    def of(cls, site: Site) -> Projection:
        if site.latitude is None or site.longitude is None:
            raise UserError(
                "the site gives no latitude and longitude (its centre): give site.latitude "
                "and site.longitude to place tracks on it"
            )
        return cls(site.latitude, site.longitude, site.size_m)

    @functools.cached_property
    def _scales(self) -> tuple[float, float]:
        """Metres per radian of longitude and of latitude at the centre."""
        phi = math.radians(self.latitude)
        w = math.sqrt(1.0 - WGS84_E2 * math.sin(phi) ** 2)
        prime, meridian = WGS84_A / w, WGS84_A * (1.0 - WGS84_E2) / w**3
        return prime * math.cos(phi), meridian

    def metres(self, latitude: np.ndarray, longitude: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Metres (east, north) of the south-west corner."""
        east, north = self._scales
        dlon = (np.asarray(longitude) - self.longitude + 180.0) % 360.0 - 180.0
        x = self.size_m / 2 + east * np.radians(dlon)
        y = self.size_m / 2 + north * np.radians(np.asarray(latitude) - self.latitude)
        return x, y

    def degrees(self, x_m: np.ndarray, y_m: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`metres` reversed: (latitude, longitude)."""
        east, north = self._scales
        latitude = self.latitude + np.degrees((np.asarray(y_m) - self.size_m / 2) / north)
        longitude = self.longitude + np.degrees((np.asarray(x_m) - self.size_m / 2) / east)
        return latitude, (longitude + 180.0) % 360.0 - 180.0


# ------------------------------------------------------------------------------ the task file
class TaskFile(StrictModel):
    """A task flown for real: the site, the task in the site's units, the marker drops."""

    name: str = Field("real flights", min_length=1, max_length=80, description="the flight's name")
    site: SiteConfig = Field(
        description="a scenario's site, with its centre's latitude and longitude; step_s is "
        "what the tracks are resampled to (1 s keeps every fix of a logger writing each second)"
    )
    task: dict[str, Any] = Field(
        description="a scenario's task section: id and parameters, those the task names in "
        "site_fields in metres (x east, y north of the site's south-west corner, z above the "
        "ground) and seconds"
    )
    entered: int | None = Field(
        None,
        ge=1,
        le=10_000,
        description="the competitors entered (P of the FAI formula), when more than the "
        "tracks: those without one did not fly (group C: 0 points) and count in P",
    )
    markers: dict[str, list[str]] = Field(
        {},
        max_length=MAX_TRACKS,
        description="per pilot (its name on the scoreboard, or its file's name), the UTC times "
        "hh:mm:ss of its marker drops, instead of those its track records",
    )

    @field_validator("site")
    @classmethod
    def _placed(cls, site: SiteConfig) -> SiteConfig:
        if site.latitude is None or site.longitude is None:
            raise ValueError("give latitude and longitude, the site's centre, to place tracks")
        return site

    @field_validator("markers")
    @classmethod
    def _times(cls, markers: dict[str, list[str]]) -> dict[str, list[str]]:
        for name, times in markers.items():
            if len(times) > 100:
                raise ValueError(f"{name!r}: at most 100 marker drops")
            for time in times:
                found = _CLOCK.match(time) if isinstance(time, str) else None
                if found is None or int(found[1]) > 23 or int(found[2]) > 59 or int(found[3]) > 59:
                    raise ValueError(f"{name!r}: marker times are UTC hh:mm:ss, e.g. '09:41:07'")
        return markers


def load_task_file(path: Path) -> TaskFile:
    """A validated task file."""
    data = read_config_file(path, "task file")
    if not isinstance(data, dict):
        raise ConfigError([f"{path} must hold a mapping: name, site, task, markers"])
    try:
        return TaskFile.model_validate(data)
    except ValidationError as error:
        raise ConfigError(explain(error, TaskFile), str(path)) from None


def _seconds(clock: str) -> int:
    hours, minutes, seconds = (int(part) for part in clock.split(":"))
    return hours * 3600 + minutes * 60 + seconds


def track_scenario(task_file: TaskFile, max_steps: int, label: str) -> Scenario:
    """The scenario a task file's flights are flown in: its site, a calm wind, its task in the
    cube's units, ``max_steps`` long."""
    site = task_file.site.build()
    params = dict(task_file.task)
    task_id = params.pop("id", None)
    if not isinstance(task_id, str):
        raise ConfigError(
            [
                f"{label}: task.id is required: name a registered task (`ballooncomp tasks` lists them)"
            ]
        )
    try:
        task_class = registry.get_task(task_id)
    except (registry.UnknownTaskError, registry.TaskLoadError) as error:
        raise ConfigError([f"{label}: task.id: {error}"]) from None
    try:
        in_cube = task_in_cube(task_class, params, site)
    except ConfigError as error:
        raise ConfigError(error.problems, label) from None
    data = {
        "name": task_file.name,
        "max_steps": max_steps,
        "site": task_file.site.model_dump(mode="json", exclude_none=True),
        "wind": CALM,
        "task": {"id": task_id, **in_cube},
    }
    try:
        return load_scenario(data)
    except ConfigError as error:
        converted = tuple(f"task.{name}" for name in task_class.site_fields)
        raise ConfigError(
            [
                f"{problem} (converted from the site's units: the site's side is 1, its "
                "ground 0 and its ceiling 1)"
                if problem.startswith(converted)
                else problem
                for problem in error.problems
            ],
            label,
        ) from None


# --------------------------------------------------------------------------- recorded flights
@dataclass(frozen=True)
class Recorded:
    """One track on the site: its positions at each step (K + 1, 3) in the cube, and the
    steps at which its marker drops were made."""

    name: str
    source: str
    positions: np.ndarray
    marker_steps: list[int]


def resample(track: Track, site: Site, projection: Projection) -> np.ndarray:
    """The track's positions at every step from its first fix, (K + 1, 3) in the cube:
    interpolated linearly between fixes, the last one at its last fix; below the ground on the
    ground (a logger's altitude errs by metres)."""
    fixes = track.fixes
    times = np.array([fix.time_s for fix in fixes], dtype=np.float64)
    x_m, y_m = projection.metres(
        np.array([fix.latitude for fix in fixes]), np.array([fix.longitude for fix in fixes])
    )
    z = np.maximum(site.altitude_to_cube(np.array([fix.altitude_m for fix in fixes])), 0.0)
    count = math.ceil((times[-1] - times[0]) / site.step_s)
    at = np.minimum(times[0] + site.step_s * np.arange(count + 1), times[-1])
    return np.stack(
        [
            np.interp(at, times, x_m / site.size_m),
            np.interp(at, times, y_m / site.size_m),
            np.interp(at, times, z),
        ],
        axis=-1,
    )


def _marker_steps(times: Sequence[int], first_s: int, step_s: float, last: int) -> list[int]:
    """The step each marker drop starts (a marker falls from where its step starts): the
    nearest to its time, one step each in order; before the first fix the first, after the
    last fix the last (``last``, the landing's step, which starts at the last fix)."""
    steps: list[int] = []
    for moment in sorted(times):
        if moment < first_s - 43_200:  # a time of the next day UTC
            moment += 86_400
        step = min(max(round((moment - first_s) / step_s), 0), last)
        if steps and step <= steps[-1]:
            step = steps[-1] + 1
        steps.append(step)
    return [step for step in steps if step <= last]


class RecordedWorld(World):
    """A world whose balloons fly recorded tracks, one per environment (E × 1), instead of the
    wind: each step moves each balloon to its track's next position, and the step after its
    last one lands it there (so that the task judges the last fix as any other, and a marker
    may be dropped from it). Leaving the cube through a side or the ceiling is leaving it, as
    in flight. The actions are ignored."""

    def __init__(self, *args: Any, tracks: Sequence[np.ndarray], **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        if self.num_balloons != 1 or self.num_envs != len(tracks):
            raise ValueError("a recorded world flies one track per environment, E × 1")
        self.one_balloon = False  # the batched step, this class's
        self.ends = np.array([len(track) - 1 for track in tracks], dtype=np.int64)
        longest = int(self.ends.max()) + 1
        self.track = np.empty((longest, 3, self.num_envs, 1))
        for env, track in enumerate(tracks):
            padded = np.vstack([track, np.repeat(track[-1:], longest - len(track), axis=0)])
            self.track[:, :, env, 0] = padded

    def reset(self, env_ids: Any, start: np.ndarray, vertical_speed: Any, rngs: Any = None) -> None:
        firsts = np.moveaxis(self.track[0], 0, -1)[env_ids]  # (k, 1, 3): each track's first
        super().reset(env_ids, firsts, vertical_speed, rngs)

    def step(self, actions: np.ndarray) -> WorldStep:
        np.copyto(self.previous_coords, self.coords)
        alive = self.alive.copy()
        index = np.minimum(self.steps + 1, len(self.track) - 1)
        following = self.track[index, :, np.arange(self.num_envs)]  # (E, 3, 1)
        following = np.moveaxis(following, 1, 0)
        self.coords[:] = np.where(alive, following, self.coords)
        landing = alive & (self.steps >= self.ends)[:, None]  # at its last fix: down there
        self.steps += 1
        outside = (self.coords < self._low) | (self.coords > self._high)
        left = (outside[0] | outside[1] | outside[2]) & alive & ~landing
        if landing.any():
            self.landed |= landing
            self.landing[:, landing] = self.coords[:, landing]
            self.landing[2, landing] = 0.0
            left |= landing
        self.alive &= ~left
        self.left_cube |= left
        truncated = self.steps >= self.max_steps
        left.flags.writeable = truncated.flags.writeable = False
        return WorldStep(left, truncated)

    def step_one(self, action: int) -> tuple[bool, bool]:  # pragma: no cover - never taken
        raise NotImplementedError("a recorded world steps batched")


def read_tracks(paths: Sequence[Path]) -> list[Track]:
    """Every track, read and checked; pilots from the headers, else the files' names, made
    unique by the file's name where two share one."""
    if not paths:
        raise UserError("give at least one IGC track")
    if len(paths) > MAX_TRACKS:
        raise UserError(f"{len(paths)} tracks; score at most {MAX_TRACKS} at once")
    tracks, fixes = [], 0
    for path in paths:  # bounded as they are read: each file alone may hold 400,000 records
        tracks.append(read_igc(path))
        fixes += len(tracks[-1].fixes)
        if fixes > MAX_FIXES:
            raise UserError(
                f"the tracks up to {path} hold more than {MAX_FIXES:,} fixes together; "
                "score fewer at once"
            )
    names = [track.pilot or clean_name(Path(track.source).stem) or "pilot" for track in tracks]
    for track, name in zip(tracks, names, strict=True):
        unique = names.count(name) == 1
        track.pilot = name if unique else f"{name} ({clean_name(track.source)})"
    return tracks


def score_tracks(paths: Sequence[Path], task_path: Path) -> CompetitionOutcome:
    """Score the IGC tracks ``paths`` by the task file: a one-flight competition outcome."""
    task_file = load_task_file(task_path)
    tracks = read_tracks(paths)
    site = task_file.site.build()
    projection = Projection.of(site)
    # bounded before anything is resampled: a short step makes a long track many positions
    spans = [track.fixes[-1].time_s - track.fixes[0].time_s for track in tracks]
    steps = math.ceil(max(spans) / site.step_s) + 2  # the last step lands the longest flight
    if steps > MAX_STEPS or steps * len(tracks) > MAX_POSITIONS:
        raise UserError(
            f"the longest track takes {steps:,} steps of {site.step_s:g} s, more than "
            f"{min(MAX_STEPS, MAX_POSITIONS // len(tracks)):,} for {len(tracks)} tracks; give "
            f"a longer site.step_s in {task_path}"
        )
    positions = [resample(track, site, projection) for track in tracks]
    # The episode is as long as a scenario's may be, so that any time limit of the task fits
    # (its time runs from each pilot's launch); the flights end with their tracks.
    scenario = track_scenario(task_file, MAX_STEPS, str(task_path))
    markers = _markers(task_file, tracks, task_path)
    recorded = [
        Recorded(
            str(track.pilot),
            track.source,
            p,
            _marker_steps(markers[i], track.fixes[0].time_s, site.step_s, len(p) - 1),
        )
        for i, (track, p) in enumerate(zip(tracks, positions, strict=True))
    ]
    if task_file.entered is not None and task_file.entered < len(tracks):
        raise ConfigError(
            [f"entered: {task_file.entered} competitors, fewer than the {len(tracks)} tracks"],
            str(task_path),
        )
    return fly_recorded(scenario, recorded, steps, task_file.entered or 0)


def _rows(value: Any, count: int) -> Any:
    """Scores (a dataclass of arrays, lists and dataclasses of them) for the first ``count``
    competitors only."""
    if isinstance(value, np.ndarray):
        return value[:count]
    if isinstance(value, list):
        return [_rows(item, count) for item in value]
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        changes = {f.name: _rows(getattr(value, f.name), count) for f in dataclasses.fields(value)}
        return replace(value, **changes)
    return value


def _markers(task_file: TaskFile, tracks: Sequence[Track], task_path: Path) -> list[list[int]]:
    """Each track's marker drop times: the task file's for its pilot, else its own."""
    given = dict(task_file.markers)
    times = []
    for track in tracks:
        key = next((k for k in (track.pilot, track.source) if k in given), None)
        if key is None:
            times.append([marker.time_s for marker in track.markers])
        else:
            times.append([_seconds(clock) for clock in given.pop(key)])
    if given:
        raise ConfigError(
            [
                f"markers: no track is of pilot {sorted(given)[0]!r}; name a pilot as scored or a file"
            ],
            str(task_path),
        )
    return times


def _field_scores(sim: Simulator, entered: int) -> FlightScores:
    """The scores of a simulator's recorded flights, one per environment, as one field: every
    track, then the competitors entered who did not fly (group C, counted in P, not kept)."""
    count = sim.num_envs
    absent = max(entered - count, 0)
    field = [
        replace(part, results=np.concatenate([part.results[:, 0], np.full(absent, np.nan)]))
        for part in sim.task.parts(sim.world)
    ]
    penalties = np.concatenate([sim.task.penalties(sim.world)[:, 0], np.zeros(absent)])
    competition = sim.task.competition_penalties(sim.world)[:, 0]
    competition = np.concatenate([competition, np.zeros(absent)])
    flew = np.arange(count + absent) < count
    scores = flight_scores(
        field, penalties, flew=flew, site=sim.site, competition_penalties=competition
    )
    return _rows(scores, count)


def fly_recorded(
    scenario: Scenario, recorded: Sequence[Recorded], steps: int, entered: int = 0
) -> CompetitionOutcome:
    """Fly recorded flights through the scenario's task, ``steps`` at most (the longest
    track's and its landing), and score them as one flight of ``entered`` competitors (the
    tracks', if more: the others did not fly, group C, counted in P as the rules count)."""
    world = functools.partial(RecordedWorld, tracks=[r.positions for r in recorded])
    sim = Simulator(scenario, len(recorded), 1, world=world)
    sim.reset(seed=0)
    action = sim.task.marker_action
    drops = np.zeros((steps, len(recorded), 1), dtype=np.intp)
    if action is not None:
        for env, flight in enumerate(recorded):
            drops[flight.marker_steps, env, 0] = action
    vertical = np.zeros((len(recorded), 1), dtype=np.intp)
    ended = np.zeros(len(recorded), dtype=np.int64)
    for step in range(steps):
        flying = sim.world.alive[:, 0].copy()
        sim.advance(vertical, drops[step] if sim.task.task_actions > 1 else None)
        ended[flying & ~sim.world.alive[:, 0]] = step + 1
        if not sim.world.alive.any():
            break
    world_now = sim.world
    results, success = sim.results(), sim.success()
    outcomes = outcome_names(world_now.left_cube, np.zeros_like(world_now.landed), world_now.landed)
    flights, landings = [], []
    for env, flight in enumerate(recorded):
        landed = bool(world_now.landed[env, 0])
        shown = flight.positions[: min(int(ended[env]), len(flight.positions) - 1) + 1]
        if landed:
            shown = np.vstack([shown, world_now.landing[:, env, 0]])
        result = float(results[env, 0])
        flights.append(
            Flight(
                env,
                0,
                shown,
                np.zeros(0, dtype=np.intp),
                int(ended[env]),
                float(sim.episode_reward[env, 0]),
                str(outcomes[env, 0]),
                result if np.isfinite(result) else None,
                bool(success[env, 0]),
            )
        )
        landings.append(world_now.landing[:, env, 0].tolist() if landed else None)
    scores = _field_scores(sim, entered)
    records = [sim.task.flight_record(env, 0) for env in range(len(recorded))]
    outcome = FlightOutcome(
        scenario.name, scenario, sim.task.name, flights, records, scores, landings
    )
    balloons = [
        Balloon(r.name, Entry(name=r.name[:80], pilot=clean_name(r.source, 255) or "track"))
        for r in recorded
    ]
    return CompetitionOutcome(scenario.name, balloons, [outcome])


# ------------------------------------------------------------------------------ writing tracks
#: the day and UTC time a simulated flight's track starts at
SIMULATED_DAY, SIMULATED_START_S = date(2026, 1, 1), 8 * 3600


def flight_tracks(flight: FlightOutcome, names: Sequence[str]) -> dict[str, str]:
    """Each balloon's flight as an IGC track (file name → text): its positions at each step
    from 08:00:00 UTC (the landing where it landed), its marks (the task record's ``marks``)
    as marker drops. The flight's scenario needs a site placed by latitude and longitude."""
    site = flight.scenario.build_site()
    if site is None:
        raise UserError(f"flight {flight.name!r} has no site: IGC tracks need one in metres")
    projection = Projection.of(site)
    written = {}
    for number, (flown, name) in enumerate(zip(flight.flights, names, strict=True)):
        points = np.array(flown.positions, dtype=np.float64)
        landing = flight.landings[number]
        if landing is not None:
            points[-1] = landing
        latitude, longitude = projection.degrees(
            points[:, 0] * site.size_m, points[:, 1] * site.size_m
        )
        heights = site.altitude_m(np.maximum(points[:, 2], 0.0))
        times = [SIMULATED_START_S + round(k * site.step_s) for k in range(len(points))]
        fixes = [
            Fix(t, float(la), float(lo), float(h))
            for t, la, lo, h in zip(times, latitude, longitude, heights, strict=True)
        ]
        marks = flight.records[number].get("marks", [])
        # a mark's step is the step just taken when it was made, from where that step began
        markers = [
            Marker(k + 1, SIMULATED_START_S + round((int(mark[0]) - 1) * site.step_s))
            for k, mark in enumerate(marks)
        ]
        slug = re.sub(r"[^A-Za-z0-9]+", "-", name).strip("-") or "balloon"
        if f"{slug}.igc" in written:  # two names alike once made file names
            slug = f"{slug}-{number + 1}"
        written[f"{slug}.igc"] = write_igc(fixes, name, SIMULATED_DAY, markers)
    return written


def flight_task_file(flight: FlightOutcome) -> str:
    """The task file that scores a flight's tracks (YAML): its site and its task, the task's
    ``site_fields`` in the site's units. The scenario's rules are not in it (a task file has
    none)."""
    scenario = flight.scenario
    site = scenario.build_site()
    if scenario.site is None or site is None:
        raise UserError(f"flight {flight.name!r} has no site: IGC tracks need one in metres")
    task_class = registry.get_task(scenario.task.id)
    params = scenario.task.params.model_dump(mode="json")
    data = {
        "name": flight.name,
        "site": {
            **scenario.site.model_dump(mode="json", exclude_none=True),
            "ground_m": site.ground_m,
        },
        "task": {"id": scenario.task.id, **task_in_site(task_class, params, site)},
    }
    return yaml.safe_dump(data, sort_keys=False)


def competition_tracks(outcome: CompetitionOutcome) -> dict[Path, str]:
    """Every balloon's track of every flight, ``flight-K/<balloon>.igc`` → its IGC text, and
    each flight's ``flight-K/task.yaml`` (:func:`flight_task_file`): made before anything is
    written, so that a flight without a placed site refuses at once."""
    names = [balloon.name for balloon in outcome.balloons]
    made: dict[Path, str] = {}
    for number, flight in enumerate(outcome.flights, start=1):
        folder = Path(f"flight-{number}")
        made |= {folder / file: text for file, text in flight_tracks(flight, names).items()}
        made[folder / "task.yaml"] = flight_task_file(flight)
    return made


def write_tracks(tracks: dict[Path, str], folder: Path) -> list[Path]:
    """:func:`competition_tracks` into ``folder``."""
    made = []
    for relative, text in tracks.items():
        path = folder / relative
        path.parent.mkdir(parents=True, exist_ok=True)
        atomic_write(path, text.encode("ascii"))
        made.append(path)
    return made
