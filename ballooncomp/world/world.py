"""The batched physics: E environments × N balloons in the unit cube, pushed by the wind.

The world knows positions, vertical speeds, step counts and who is still flying. It knows
nothing of goals, rewards or observations: those belong to the task and the front ends.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, NamedTuple

import numpy as np

from ballooncomp.world.schedule import WindRandomization, WindSchedule, drift_factor
from ballooncomp.world.thermal import ThermalBalloon
from ballooncomp.world.wind import WindField, with_table

#: climb per action, in units of the balloon's vertical speed
CLIMB = {
    2: np.array([-1.0, 1.0]),  # 0 descend (no burner), 1 ascend (burner)
    3: np.array([-1.0, 0.0, 1.0]),  # 0 descend, 1 hold altitude, 2 ascend
}


class WorldStep(NamedTuple):
    """What one step changed: balloons that left the cube (E, N), landings included (see
    :attr:`World.landed`), and envs out of time (E,)."""

    left: np.ndarray
    truncated: np.ndarray


class World:
    """The state of E environments with N balloons each, and one vectorised ``step``.

    One step, in order (docs/paper.md §1): read the wind of each balloon's position *before* the
    move; move by (u, v, ±vertical_speed) in float64; a balloon with any coordinate outside
    [0, 1] by more than ``bounds_tolerance`` has left the cube. One whose step's path met the
    floor (z = 0) within the sides, sinking, has *landed*: ``landed`` says so and ``landing`` holds
    where the path met the floor; it left the cube all the same (``left_cube``),
    so a task that does not read landings gives it no result. An environment whose step count
    reaches ``max_steps`` is out of time (a truncation, not a termination).

    Balloons that are no longer alive (left, landed, finished) stay where they are.
    """

    #: which balloons' positions this step are valid track points, (E, N) bool, for a task's
    #: best track point (:class:`ballooncomp.task.marks.BestTrackPoint`); None: every one. The
    #: rules' scoring period shows the task a view of the world that sets it.
    track_valid: np.ndarray | None = None

    def __init__(
        self,
        wind: WindField | WindSchedule,
        num_envs: int = 1,
        num_balloons: int = 1,
        *,
        max_steps: int = 200,
        actions: int = 2,
        randomization: WindRandomization | None = None,
        bounds_tolerance: float = 1e-9,
        descent_ratio: float = 1.0,
        felt_steps: int = 0,
        thermal: ThermalBalloon | None = None,
    ) -> None:
        if actions not in CLIMB:
            raise ValueError(f"actions must be 2 or 3, got {actions}")
        if not descent_ratio > 0:
            raise ValueError(f"descent_ratio must be positive, got {descent_ratio}")
        if not 0 <= felt_steps <= MAX_FELT_STEPS:
            raise ValueError(f"felt_steps must lie in [0, {MAX_FELT_STEPS}], got {felt_steps}")
        if num_envs < 1 or num_balloons < 1:
            raise ValueError(f"need at least one env and balloon, got {num_envs}×{num_balloons}")
        self.num_envs, self.num_balloons = int(num_envs), int(num_balloons)
        self.max_steps = int(max_steps)
        self.num_actions = actions
        self.bounds_tolerance = float(bounds_tolerance)
        shape = (self.num_envs, self.num_balloons)
        # Coordinates are stored axis-first, (3, E, N): per-axis arithmetic then runs over
        # contiguous memory, which is several times faster in numpy than (E, N, 3).
        self.coords = np.zeros((3, *shape))
        self.previous_coords = np.zeros((3, *shape))  # where the last step started
        self.start_coords = np.zeros((3, *shape))
        self.vertical_speed = np.zeros(shape)
        self.alive = np.zeros(shape, dtype=bool)
        self.left_cube = np.zeros(shape, dtype=bool)  # left the cube this episode
        #: left it through the floor, touching down within the sides: landed (part of left_cube)
        self.landed = np.zeros(shape, dtype=bool)
        #: where each landed balloon touched the floor, (3, E, N) (meaningful where ``landed``)
        self.landing = np.zeros((3, *shape))
        self.steps = np.zeros(self.num_envs, dtype=np.int64)
        #: what each balloon measured in its last ``felt_steps`` steps, newest first, (k, 3, E,
        #: N): the wind it felt (its horizontal drift, u and v per step) and the altitude it felt
        #: it at; a step not yet flown in this episode reads (0, 0, -1); a balloon whose flight
        #: ended keeps what it felt last
        self.felt = np.zeros((felt_steps, 3, *shape))
        self.felt[:, 2] = NOT_FELT
        #: a hot-air balloon's vertical motion (None: the kinematic balloon, ± vertical_speed);
        #: its state per balloon: vertical speed (m/s), envelope temperature (K), propane (kg)
        self.thermal = thermal
        self.speed_ms = np.zeros(shape)
        self.envelope_k = np.zeros(shape)
        self.fuel_kg = np.zeros(shape)
        # Counts changes of the launch state (launch points and vertical speeds, set at a
        # reset, moved by a task, restored): values that change only with it can be cached by
        # observers until it moves.
        self.launches = 0
        self._launched: tuple[bytes, float] | None = None  # reset_one's last launch
        #: climb per action in units of the vertical speed: descending may be slower or faster
        #: than climbing (``descent_ratio``: descent speed / climb speed)
        self.climb = CLIMB[actions] * np.where(CLIMB[actions] < 0, descent_ratio, 1.0)
        self._climb = self.climb
        self._climb_list = self._climb.tolist()
        self._low, self._high = -self.bounds_tolerance, 1.0 + self.bounds_tolerance
        self.randomization = randomization
        self._set_wind_source(wind)

    @property
    def positions(self) -> np.ndarray:
        """Balloon positions, shape (E, N, 3), float64 (a view of :attr:`coords`)."""
        return self.coords.transpose(1, 2, 0)

    # ----------------------------------------------------------------- wind
    def _set_wind_source(self, wind: WindField | WindSchedule) -> None:
        self.schedule = wind if isinstance(wind, WindSchedule) else None
        geometry = wind.geometry if isinstance(wind, WindSchedule) else wind
        if hasattr(self, "wind") and not self.wind.same_geometry(geometry):
            raise ValueError(
                "the new wind must keep the same stations and lookup (the observation "
                "space depends on them); build a new environment for a different layout"
            )
        self.wind = geometry
        #: a batch of one with a single-station lookup: :meth:`step_one` can step it
        self.one_balloon = (
            self.num_envs * self.num_balloons == 1
            and self.thermal is None  # the batch-of-one seam steps the kinematic balloon
            and geometry.nearest_one(0.5, 0.5, 0.5) is not None
        )
        stations = geometry.num_stations
        self._base = geometry.table
        randomization = self.randomization
        if randomization is not None and not hasattr(self, "_factor"):
            self._factor = np.ones(self.num_envs, dtype=np.complex128)
            self._noise = np.zeros((self.num_envs, stations), dtype=np.complex128)
            if randomization.layered:
                self._profile = np.ones((self.num_envs, stations), dtype=np.complex128)
            if randomization.drifts:
                self._drift = np.zeros(self.num_envs, dtype=np.complex128)
        #: the ensemble member each environment flies in (drawn at its reset)
        members = self.num_members
        if not hasattr(self, "member"):
            self.member = np.zeros(self.num_envs, dtype=np.intp)
        np.minimum(self.member, members - 1, out=self.member)  # a new wind with fewer members
        #: whether the tables change as steps pass (a schedule's keyframes, a drifting wind)
        self._time_varying = (self.schedule is not None and self.schedule.varies) or (
            randomization is not None and randomization.drifts
        )
        # Envs read their own table when the wind varies per env or over time; otherwise all
        # share one table (no per-env memory).
        self._per_env = self.schedule is not None or randomization is not None
        self._offsets = (
            np.repeat(np.arange(self.num_envs) * stations, self.num_balloons)
            if self._per_env
            else None
        )
        self._refresh_tables()

    def _refresh_tables(self) -> None:
        if not self._per_env:
            self.tables = np.broadcast_to(self._base, (self.num_envs, len(self._base)))
            self._flat_table = self._base
            self._table_list = self._base.tolist()
            return
        base = self._drawn_tables(self.steps, slice(None))
        self.tables = np.ascontiguousarray(np.broadcast_to(base, (self.num_envs, len(self._base))))
        self._flat_table = self.tables.reshape(-1)
        self._table_list = self._flat_table.tolist() if self.one_balloon else None

    def _drawn_tables(self, steps: np.ndarray, envs: np.ndarray | slice) -> np.ndarray:
        """The station winds of environments ``envs`` at ``steps`` (one each), with their
        episodes' draws (an ensemble member, a perturbation, a drift): (len, S), or (S,)
        shared by all when nothing varies."""
        schedule = self.schedule
        base = schedule.table_at(steps, self.member[envs]) if schedule is not None else self._base
        return self._perturbed(base, steps, envs)

    def _perturbed(
        self, base: np.ndarray, steps: np.ndarray, envs: np.ndarray | slice
    ) -> np.ndarray:
        """``base`` tables with the draws of environments ``envs`` at ``steps``."""
        randomization = self.randomization
        if randomization is not None:
            if randomization.layered:
                base = self._profile[envs] * base
            base = self._factor[envs, None] * base + self._noise[envs]
            if randomization.drifts:
                base = base * drift_factor(self._drift[envs], steps)[:, None]
        return base

    def episode_wind(self, env: int) -> WindField | WindSchedule:
        """The wind environment ``env`` flies this episode, fixed as drawn at its launch: a
        field, or a schedule where it changes with time, that a world without draws flies as
        this one (exactly; a blended schedule's to rounding): what an oracle plans on. A schedule's own keyframes carry the
        draws (they are linear in the keyframes' winds); a drifting wind needs one keyframe
        per step, at most ``MAX_EPISODE_TABLE`` station winds in all, else a ValueError."""
        if not self._per_env:
            return self.wind
        if not self._time_varying:
            return with_table(self.wind, self.tables[env])
        schedule = self.schedule
        if self.randomization is not None and self.randomization.drifts:
            steps = np.arange(self.max_steps + 1)
            if len(steps) * self.wind.num_stations > MAX_EPISODE_TABLE:
                raise ValueError(
                    f"a drifting wind of {self.wind.num_stations} stations over "
                    f"{self.max_steps:,} steps is too large to plan step by step (at most "
                    f"{MAX_EPISODE_TABLE:,} station winds); shorten the episode"
                )
            interpolation = "hold"
        else:  # the schedule's keyframes, each with the episode's draws
            assert schedule is not None
            steps, interpolation = schedule.steps, schedule.interpolation
        tables = self._drawn_keyframes(steps, env)
        fields = [with_table(self.wind, table) for table in tables]
        return WindSchedule(steps.tolist(), fields, interpolation)

    def _drawn_keyframes(self, steps: np.ndarray, env: int) -> np.ndarray:
        """The drawn station winds of ``env`` at ``steps``: a schedule's keyframes themselves
        (not blended) with the episode's draws, (len, S)."""
        schedule, envs = self.schedule, np.full(len(steps), env)
        if schedule is None or schedule.interpolation == "hold":
            return self._drawn_tables(steps, envs)
        key = np.searchsorted(schedule.steps, steps, side="right") - 1
        base = schedule.tables[self.member[env], key]  # the keyframes, not blended
        return self._perturbed(base, steps, envs)

    def set_wind(self, wind: WindField | WindSchedule) -> None:
        """Replace the wind for every environment, effective from the next step.

        The stations and lookup must stay the same (observations depend on them); the winds,
        a schedule, anything else may change mid-episode.
        """
        self._set_wind_source(wind)

    def set_steps(self, steps: np.ndarray | int) -> None:
        """Set every environment's step count (planning, restoring a state): the wind follows."""
        self.steps[:] = steps
        if self._time_varying:
            self._refresh_tables()

    @property
    def num_members(self) -> int:
        """The winds an episode's is drawn from (an ensemble's members; 1 otherwise)."""
        return 1 if self.schedule is None else self.schedule.num_members

    def set_members(self, members: np.ndarray | int) -> None:
        """Choose the ensemble member each environment flies in (drawn at reset otherwise)."""
        count = self.num_members
        members = np.broadcast_to(np.asarray(members, dtype=np.intp), self.member.shape)
        if members.min() < 0 or members.max() >= count:
            raise ValueError(f"members must lie in [0, {count}), got {members.tolist()}")
        self.member[:] = members
        if self._per_env:
            self._refresh_tables()

    def wind_at(self, coords: np.ndarray) -> np.ndarray:
        """Each environment's wind at other points, (3, E, M) → (E, M) complex u + iv: what a
        balloon there would feel in the coming step (a hare flown beside the batch, a probe)."""
        count = coords.shape[2]
        index, weight = self.wind.lookup(coords.reshape(3, -1))
        if self._per_env:
            index = index + np.repeat(np.arange(self.num_envs) * self.wind.num_stations, count)
        wind = self._flat_table[index]
        if weight is not None:
            wind = (wind * weight).sum(axis=0)
        return wind.reshape(self.num_envs, count)

    def station_winds(self) -> np.ndarray:
        """Each environment's station winds as (u, v), shape (E, S, 2): the coming step's."""
        return np.stack([self.tables.real, self.tables.imag], axis=-1)

    # ---------------------------------------------------------------- reset
    def reset(
        self,
        env_ids: np.ndarray,
        start: np.ndarray,
        vertical_speed: np.ndarray | float,
        rngs: Sequence[np.random.Generator] | None = None,
    ) -> None:
        """Launch every balloon of the given environments from ``start``.

        ``env_ids``: an index array or a slice; ``start``: one point (3,) or (k, N, 3).
        ``rngs[env]`` is env's generator (a sequence over all E envs); it draws the episode's
        wind when the wind is randomised, and is not touched otherwise.
        """
        start = np.asarray(start, dtype=np.float64)
        # (3,) → (3, 1, 1); (k, N, 3) → (3, k, N): broadcast into the axis-first storage.
        start = start.reshape(3, 1, 1) if start.ndim == 1 else np.moveaxis(start, -1, 0)
        # previous_coords are written by every step before anything reads them: not here.
        put_rows(self.coords, env_ids, start)
        put_rows(self.start_coords, env_ids, start)
        put_rows(self.vertical_speed, env_ids, vertical_speed)
        if self.thermal is not None:
            self._inflate(env_ids)
        self.launches += 1
        self._launched = None
        put_rows(self.alive, env_ids, True)
        put_rows(self.left_cube, env_ids, False)
        put_rows(self.landed, env_ids, False)
        self.steps[env_ids] = 0
        if len(self.felt):
            self._forget(env_ids)
        if self.draws_at_launch:
            self._draw_winds(env_ids, rngs)
        if self._per_env:
            self._refresh_tables()

    @property
    def draws_at_launch(self) -> bool:
        """Whether a launch draws the episode's wind (a randomised wind, an ensemble member)."""
        return self.randomization is not None or self.num_members > 1

    def reset_one(self, start: np.ndarray, vertical_speed: float) -> None:
        """:meth:`reset` for a batch of one (``one_balloon``) whose launch draws no wind, in
        Python scalars, as :meth:`step_one` steps it; ``start`` (3,). The simulator takes it
        with its batch-of-one step (one seam), and a test holds it to :meth:`reset`."""
        x, y, z = start.tolist()
        coords, starts = self.coords, self.start_coords
        coords[0, 0, 0], coords[1, 0, 0], coords[2, 0, 0] = x, y, z
        launch = (start.tobytes(), vertical_speed)  # exact, the sign of a zero included
        if launch != self._launched:  # counted only when it changes
            starts[0, 0, 0], starts[1, 0, 0], starts[2, 0, 0] = x, y, z
            self.vertical_speed[0, 0] = vertical_speed
            self.launches += 1
            self._launched = launch
        self.alive[0, 0] = True
        self.left_cube[0, 0] = False
        self.landed[0, 0] = False
        self.steps[0] = 0
        if len(self.felt):
            self._forget(slice(None))
        if self._per_env:
            self._refresh_tables()

    def _inflate(self, env_ids: Any, balloons: Any = slice(None)) -> None:
        """Thermal balloons at their launch: at rest, fuel full, the envelope as hot as floating
        where they are takes."""
        fuel = self.thermal.envelope.fuel_kg
        self.speed_ms[env_ids, balloons] = 0.0
        self.fuel_kg[env_ids, balloons] = fuel
        z = self.coords[2][env_ids, balloons]
        self.envelope_k[env_ids, balloons] = self.thermal.hover_temperature(z, fuel)

    def _forget(self, env_ids: np.ndarray | slice) -> None:
        """Clear the felt winds of environments that launch: nothing measured yet."""
        self.felt[:, :2, env_ids] = 0.0
        self.felt[:, 2, env_ids] = NOT_FELT

    def _feel(self, flew: np.ndarray | None = None) -> None:
        """Remember the step just flown: each balloon's drift and the altitude it started at.
        ``flew`` (E, N): the balloons that flew it (default all); the others, whose flights
        had ended, keep what they felt last."""
        felt = self.felt
        kept = None if flew is None or flew.all() else felt[:, :, ~flew]
        felt[1:] = felt[:-1]  # numpy copies overlapping slices safely
        np.subtract(self.coords[:2], self.previous_coords[:2], out=felt[0, :2])
        felt[0, 2] = self.previous_coords[2]
        if kept is not None:
            felt[:, :, ~flew] = kept

    def _draw_winds(
        self, env_ids: np.ndarray | slice, rngs: Sequence[np.random.Generator] | None
    ) -> None:
        """Draw the episode's ensemble member and wind perturbation for each env that starts."""
        members = self.num_members
        randomization = self.randomization
        if rngs is None:
            raise ValueError("randomised wind or an ensemble needs the environments' generators")
        envs = np.arange(self.num_envs)[env_ids]
        if members > 1:  # drawn before the perturbation: a member, then how it is wrong
            # floor(u · M) of one uniform: a fifth of the cost of Generator.integers per env
            uniform = np.array([rngs[env].random() for env in envs])
            self.member[envs] = np.minimum((uniform * members).astype(np.intp), members - 1)
        if randomization is not None and len(envs):
            drawn = randomization.draw_many([rngs[env] for env in envs], self.wind.stations[:, 2])
            self._factor[envs], self._noise[envs] = drawn.factor, drawn.noise
            if drawn.profile is not None:
                self._profile[envs] = drawn.profile
            if drawn.drift is not None:
                self._drift[envs] = drawn.drift

    def launch_from(self, env: np.ndarray, balloon: np.ndarray, points: np.ndarray) -> None:
        """Move balloons' launch points before they fly, (env[i], balloon[i]) to ``points[:, i]``
        (3, M): a pilot choosing where to launch, at the first step. Their position and start
        move, and the launch state counts the change (observers caching the launch follow)."""
        self.coords[:, env, balloon] = points
        self.start_coords[:, env, balloon] = points
        if self.thermal is not None:
            self._inflate(env, balloon)
        self.launches += 1
        self._launched = None

    # ----------------------------------------------------------------- step
    def step(self, actions: np.ndarray) -> WorldStep:
        """Move every balloon by one step; ``actions`` (E, N) are indices into the climb table.

        The returned arrays are read-only: copy them to change them.
        """
        # A view made per step rather than kept: views do not survive pickling (resume).
        flat = self.coords.reshape(3, -1)
        np.copyto(self.previous_coords, self.coords)
        flew = self.alive.copy() if len(self.felt) else None  # who feels this step's wind
        index, weight = self.wind.lookup(flat)
        if self._per_env:
            index = index + self._offsets
        wind = self._flat_table[index]
        if weight is not None:
            wind = (wind * weight).sum(axis=0)
        alive = self.alive
        wind *= alive.reshape(-1)
        if self.thermal is None:
            climb = self._climb.take(actions)
            climb *= self.vertical_speed
        else:
            climb = self._thermal_climb(actions)
        climb *= alive
        flat[0] += wind.real
        flat[1] += wind.imag
        flat[2] += climb.reshape(-1)
        self.steps += 1
        if self._time_varying:
            self._refresh_tables()  # the wind of the coming step, which observations show
        if flew is not None:
            self._feel(flew)
        outside = (flat < self._low) | (flat > self._high)
        left = (outside[0] | outside[1] | outside[2]).reshape(alive.shape)
        left &= alive
        np.greater(alive, left, out=alive)  # alive and not left, in one operation
        self.left_cube |= left
        if any_true(left):  # those that ended below the floor may have touched down first
            self._land(left & (flat[2] < self._low).reshape(alive.shape))
        truncated = self.steps >= self.max_steps
        left.flags.writeable = truncated.flags.writeable = False
        return WorldStep(left, truncated)

    def _thermal_climb(self, actions: np.ndarray) -> np.ndarray:
        """The thermal balloons' climb this step, cube units (E, N); the speed, temperature and
        fuel of those still flying move with it."""
        state = (self.speed_ms, self.envelope_k, self.fuel_kg)
        speed, temperature, fuel = (array.copy() for array in state)
        climb = self.thermal.fly(self.coords[2], speed, temperature, fuel, actions)
        for array, new in zip(state, (speed, temperature, fuel), strict=True):
            np.copyto(array, new, where=self.alive)
        return climb

    def step_one(self, action: int) -> tuple[bool, bool]:
        """:meth:`step` for a batch of one (``one_balloon``), in Python floats: whether the
        balloon left the cube, and whether the env is out of time.

        For one balloon numpy's per-call overhead is most of the cost; IEEE double arithmetic
        in the same order gives bit-identical results. The simulator takes this path for a
        batch of one (its one seam), and a test holds it to the batched path.
        """
        flat = self.coords.reshape(3, -1)
        left = False
        x, y, z = flat[:, 0].tolist()
        previous = self.previous_coords
        previous[0, 0, 0], previous[1, 0, 0], previous[2, 0, 0] = x, y, z
        flew = bool(self.alive[0, 0])
        if flew:
            wind = self._table_list[self.wind.nearest_one(x, y, z)]
            x += wind.real
            y += wind.imag
            z += self._climb_list[action] * self.vertical_speed.item()
            flat[0, 0], flat[1, 0], flat[2, 0] = x, y, z
            low, high = self._low, self._high
            if not (low <= x <= high and low <= y <= high and low <= z <= high):
                left = True
                self.alive[0, 0] = False
                self.left_cube[0, 0] = True
                if z < low:
                    self._land(_FLAGS_ONE)
        steps = self.steps.item() + 1
        self.steps[0] = steps
        if self._time_varying:
            self._refresh_tables()
        if len(self.felt) and flew:
            self._feel()
        return left, steps >= self.max_steps

    def _land(self, sank: np.ndarray) -> None:
        """Record the landings among ``sank`` (E, N), balloons that just left the cube and ended
        below the floor: where the step's straight path from ``previous_coords`` met z = 0. It
        is a landing when that point lies within the sides (the balloon touched the ground
        before it crossed a side); else the balloon left through the side."""
        envs, balloons = np.nonzero(sank)  # a few: indices are cheaper than a mask of (3, E, N)
        if envs.size == 0:
            return
        before = self.previous_coords[:, envs, balloons]
        after = self.coords[:, envs, balloons]
        # the fraction of the step flown before touching down (a start a hair below the floor,
        # within the tolerance, touches down at once)
        fraction = np.clip(before[2] / (before[2] - after[2]), 0.0, 1.0)
        point = before + fraction * (after - before)
        point[2] = 0.0
        inside = (point[:2] >= self._low).all(axis=0) & (point[:2] <= self._high).all(axis=0)
        envs, balloons = envs[inside], balloons[inside]
        self.landed[envs, balloons] = True
        self.landing[:, envs, balloons] = point[:, inside]

    @property
    def escaped(self) -> np.ndarray:
        """Left the cube this episode through a side or the ceiling, (E, N): not a landing."""
        return self.left_cube & ~self.landed

    def last_point(self) -> np.ndarray:
        """Each balloon's position, or, once it landed, where it touched down, (3, E, N): the
        point a task measures a landed flight from (its mark, its last track point)."""
        return np.where(self.landed, self.landing, self.coords)

    # ----------------------------------------------------------- resume state
    _STATE = (
        "coords",
        "previous_coords",
        "start_coords",
        "vertical_speed",
        "alive",
        "left_cube",
        "landed",
        "landing",
        "steps",
    )

    def _drawn(self) -> dict[str, str]:
        """The state's names of what the episode's draws set, and their attributes."""
        names = {}
        if self.randomization is not None:
            names |= {"factor": "_factor", "noise": "_noise"}
            if self.randomization.layered:
                names["profile"] = "_profile"
            if self.randomization.drifts:
                names["drift"] = "_drift"
        if self.num_members > 1:
            names["member"] = "member"
        return names

    @property
    def _state_names(self) -> tuple[str, ...]:
        names = (*self._STATE, *(THERMAL_STATE if self.thermal is not None else ()))
        return (*names, "felt") if len(self.felt) else names

    def search_states(self) -> np.ndarray:
        """Every balloon's state as a planner searches it, (R, E, N): its position, then a
        thermal balloon's own (vertical speed, envelope temperature, fuel). Two balloons of
        equal states at the same step fly alike."""
        rows = [self.coords] if self.thermal is None else [self.coords, self._thermal_rows()]
        return np.concatenate(rows, axis=0)

    def _thermal_rows(self) -> np.ndarray:
        return np.stack([self.speed_ms, self.envelope_k, self.fuel_kg])

    def put_search_states(self, states: np.ndarray) -> None:
        """Put every balloon in the states ``states`` (R, E, N) of :meth:`search_states`."""
        self.coords[...] = states[:3]
        if self.thermal is not None:
            self.speed_ms[...], self.envelope_k[...], self.fuel_kg[...] = states[3:6]

    @property
    def search_scales(self) -> np.ndarray:
        """(R,) how far apart two search states are, per row, in units of cube distance: a
        thermal balloon's speed by the altitude it makes in a step, a kelvin as 10 m on a 1 km
        cube's side (1e-2), a kilogram of fuel as 1e-3."""
        if self.thermal is None:
            return np.ones(3)
        site = self.thermal.site
        return np.array([1.0, 1.0, 1.0, site.step_s / site.depth_m, 1e-2, 1e-3])

    def state(self) -> dict[str, np.ndarray]:
        """Everything that changes as the world flies, as arrays (copies): with the same wind,
        :meth:`restore` puts a new world where this one is."""
        state = {name: getattr(self, name).copy() for name in self._state_names}
        state["launches"] = np.array(self.launches)
        state |= {name: getattr(self, attr).copy() for name, attr in self._drawn().items()}
        return state

    def restore(self, state: dict[str, np.ndarray]) -> None:
        """Put the world where :meth:`state` was taken; arrays of other shapes or types are a
        ValueError, naming the first."""
        drawn = self._drawn()
        names = self._state_names
        missing = [name for name in [*names, "launches", *drawn] if name not in state]
        if missing:
            raise ValueError(f"the world's state lacks {missing[0]!r}")
        for name in names:
            copy_into(getattr(self, name), state[name], name)
        # The launch state changed, whatever the count saved: caches keyed on it start again.
        self.launches = max(self.launches, int(state["launches"])) + 1
        self._launched = None
        for name, attr in drawn.items():
            copy_into(getattr(self, attr), state[name], name)
        self._refresh_tables()

    # --------------------------------------------------------------- memory
    def state_nbytes(self) -> int:
        """Bytes held by the world's state arrays (shared, broadcast tables count once)."""
        arrays = [
            self.coords,
            self.previous_coords,
            self.start_coords,
            self.vertical_speed,
            self.alive,
            self.left_cube,
            self.landed,
            self.landing,
            self.steps,
            self.felt,
        ]
        if self.thermal is not None:
            arrays += [self.speed_ms, self.envelope_k, self.fuel_kg]
        if self._per_env:
            arrays += [self.tables, self._offsets]
        arrays += [getattr(self, attr) for attr in self._drawn().values()]
        return int(sum(a.nbytes for a in arrays)) + int(self._base.nbytes)


#: a thermal balloon's state arrays, beside the positions
THERMAL_STATE = ("speed_ms", "envelope_k", "fuel_kg")
#: the most station winds an episode's drifting wind is written out as, one keyframe per step
#: (16 bytes each: 80 MB)
MAX_EPISODE_TABLE = 5_000_000
#: the most steps a world remembers what its balloons felt
MAX_FELT_STEPS = 64
#: the altitude a felt-wind row reads before the balloon has flown that step: below the floor
NOT_FELT = -1.0

#: the (1, 1) mask of a batch of one's balloon
_FLAGS_ONE = np.ones((1, 1), dtype=bool)
_FLAGS_ONE.flags.writeable = False


def any_true(mask: np.ndarray) -> bool:
    """Whether any element of a bool array is true, as ``mask.any()`` says it, at a fraction
    of its cost on small arrays: numpy's reductions cost about 1.5 µs before their first
    element, a count a quarter of that, and a step of one balloon is a few tens of µs."""
    return np.count_nonzero(mask) > 0


#: from this many balloons on, put_rows writes a multi-dimensional array row by row
_ROW_BY_ROW = 256


def put_rows(array: np.ndarray, env_ids: np.ndarray | slice, value: Any) -> None:
    """``array[..., env_ids, :] = value`` for an array whose last two axes are a batch's
    (E, N): a reset's write. For an index array it writes through flat indices into 1-D views,
    numpy's fastest indexed write: an index on the environment axis of a (3, E, N) array costs
    about ten times as much per element (each 1-D write has a fixed cost, so a (3, E, N) array
    is written row by row only for many balloons). ``value``: a number, or values shaped like
    the written part (the leading axes, k, N)."""
    if isinstance(env_ids, slice) or not array.flags.c_contiguous:
        array[..., env_ids, :] = value
        return
    if array.ndim > 2 and len(env_ids) * array.shape[-1] < _ROW_BY_ROW:
        array[..., env_ids, :] = value
        return
    balloons = array.shape[-1]
    at = env_ids if balloons == 1 else (env_ids[:, None] * balloons + np.arange(balloons)).ravel()
    number = isinstance(value, int | float)
    if array.ndim == 2:
        array.ravel()[at] = value if number else np.ravel(value)
        return
    rows = array.reshape(-1, array.shape[-2] * balloons)  # a view: the array is contiguous
    if number:
        parts: Any = [value] * len(rows)
    elif np.size(value) == len(rows):  # a number per row (a launch point per axis)
        parts = np.ravel(value).tolist()
    else:
        parts = np.reshape(value, (len(rows), -1))
    for row, part in zip(rows, parts, strict=True):
        row[at] = part


def balloons_where(mask: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``np.nonzero`` of an (E, N) mask, (env, balloon) index arrays: from flat indices, at
    about half its cost for a vector env's (E, 1)."""
    flat = np.flatnonzero(mask)
    if mask.shape[1] == 1:
        return flat, np.zeros(len(flat), dtype=np.intp)
    return np.divmod(flat, mask.shape[1])


def rows_of(coords: np.ndarray) -> np.ndarray:
    """Coordinates (3, M) as a new (M, 3) array of rows (C order): written column by column,
    a third of the cost of numpy's transposing copy for thousands of points."""
    rows = np.empty(coords.shape[::-1], dtype=coords.dtype)
    for axis, values in enumerate(coords):
        rows[:, axis] = values
    return rows


def restore_arrays(owner: object, state: dict, names: Sequence[str]) -> None:
    """Copy ``state[name]`` into ``owner.name`` for each name (:func:`copy_into`); a missing
    one is a ValueError naming it."""
    for name in names:
        if name not in state:
            raise ValueError(f"the state lacks {name!r}")
        copy_into(getattr(owner, name), state[name], name)


def copy_into(target: np.ndarray, value: np.ndarray, name: str) -> None:
    """``target[...] = value`` for an array of the same shape and kind, else a ValueError."""
    value = np.asarray(value)
    if value.shape != target.shape or value.dtype.kind != target.dtype.kind:
        raise ValueError(
            f"{name} is {value.dtype} {value.shape}, expected {target.dtype} {target.shape}"
        )
    target[...] = value
