"""The observation shared by every front end: per balloon, a Dict of 1-D float32 entries, or
(``observation: flat``) one float32 vector of those entries concatenated in this order:

==================  ==========  ============  ==============================================
entry               size        bounds        meaning
==================  ==========  ============  ==============================================
position            3           [-1, 2]       the balloon (x, y, z); outside [0, 1] only at
                                              the step that leaves the cube
*task entries*      ...         task's        e.g. ``goal`` (3) for JDG, ``goals`` (3 K) for
                                              HWZ; a task's (K, 3) key is flattened row by row
station_positions   3 S         [0, 1]        every wind station (x, y, z), station by station
                                              (a layer: its centre column)
station_winds       2 S         [-1, 1]       every station's wind (u, v), cube units per step:
                                              the wind flown (``wind_observation: truth``) or
                                              the one briefed (``forecast``)
vertical_speed      1           [0, 1]        the balloon's climb/sink per step (the
                                              kinematic balloon's)
envelope            3           [-1, 2]       ``balloon.kind: thermal``: the balloon's
                                              vertical speed (cube units per step), its
                                              envelope's temperature above the ambient air
                                              (units of 100 K) and the fuel left (a fraction
                                              of the launch's), each clipped to the bounds
felt_wind           3 k         [-1, 2]       with ``felt_steps`` k > 0: the wind the balloon
                                              felt in each of its last k steps and the altitude
                                              it felt it at, (u, v, z) newest first; a step not
                                              yet flown reads (0, 0, -1)
others              4 (N − 1)   [-1, 2]       parallel env with ``observe_others``: the other
                                              balloons' (x, y, z, flying) in agent order
others_felt         3 (N − 1)   [-1, 2]       ``observe_others`` with k > 0: the wind each other
                                              balloon felt in its last step, and where, (u, v, z)
==================  ==========  ============  ==============================================

On the reference scenario this is 3 + 3 + 36 + 24 + 1 = 67 floats: the paper's observation.
"""

from __future__ import annotations

import math

import numpy as np
from gymnasium import spaces

from ballooncomp.task import ObservationKey, Task
from ballooncomp.world import Forecast, World

# Positions can be seen at most one step outside the cube, and a step is at most 1 long (wind
# and vertical speed are both validated to be at most 1 cube unit per step).
POSITION_BOUNDS = (-1.0, 2.0)
ENVELOPE_BOUNDS = (-1.0, 2.0)
WORLD_KEYS = (
    "position",
    "station_positions",
    "station_winds",
    "vertical_speed",
    "envelope",
    "felt_wind",
    "others",
    "others_felt",
)
#: names no entry may have: attributes of the spec and container types clients map a Dict
#: observation to (torchrl's Composite refuses the first four as keys; TensorDict, Composite
#: and Gymnasium's Dict space would have an entry shadow the others)
RESERVED_KEYS = frozenset(
    {"shape", "device", "dtype", "space"}
    | {"batch_size", "names", "keys", "items", "values", "get", "set", "update", "spaces"}
)


def observation_keys(world: World, task: Task, others: bool = False) -> dict[str, ObservationKey]:
    """Every entry of one balloon's observation, in order, each 1-D."""
    stations = world.wind.num_stations
    keys = {"position": ObservationKey((3,), *POSITION_BOUNDS, "the balloon's position")}
    for name, key in task.observation_keys().items():
        if name in WORLD_KEYS:
            raise ValueError(f"task observation key {name!r} clashes with a world key; rename it")
        if name in RESERVED_KEYS:
            raise ValueError(
                f"task observation key {name!r} of {type(task).__name__} is the name of an "
                "attribute of spec and container types (torchrl's Composite, TensorDict, "
                f"Gymnasium's Dict): rename it; reserved: {', '.join(sorted(RESERVED_KEYS))}"
            )
        keys[name] = ObservationKey((math.prod(key.shape),), key.low, key.high, key.description)
    keys["station_positions"] = ObservationKey((3 * stations,), 0.0, 1.0, "station positions")
    keys["station_winds"] = ObservationKey((2 * stations,), -1.0, 1.0, "station winds (u, v)")
    keys["vertical_speed"] = ObservationKey((1,), 0.0, 1.0, "vertical speed per step")
    if world.thermal is not None:
        keys["envelope"] = ObservationKey((3,), *ENVELOPE_BOUNDS, "speed, envelope heat, fuel")
    felt = len(world.felt)
    if felt:
        keys["felt_wind"] = ObservationKey((3 * felt,), *POSITION_BOUNDS, "wind felt, where")
    if others:
        count = world.num_balloons - 1
        keys["others"] = ObservationKey((4 * count,), *POSITION_BOUNDS, "other balloons, flying")
        if felt:
            keys["others_felt"] = ObservationKey(
                (3 * count,), *POSITION_BOUNDS, "wind the others felt, where"
            )
    return keys


def observation_space(keys: dict[str, ObservationKey], flat: bool) -> spaces.Space:
    """A Dict of 1-D Boxes (key order kept, not sorted), or one Box of them concatenated."""
    if flat:
        low = np.concatenate([np.full(k.shape, k.low, np.float32) for k in keys.values()])
        high = np.concatenate([np.full(k.shape, k.high, np.float32) for k in keys.values()])
        return spaces.Box(low, high, dtype=np.float32)
    return spaces.Dict(
        [
            (name, spaces.Box(key.low, key.high, key.shape, dtype=np.float32))
            for name, key in keys.items()
        ]
    )


class Observer:
    """Builds observations from a world and its task: for the whole batch, or for one balloon.

    ``forecast``: the station winds shown are this briefing's, not the world's."""

    def __init__(
        self, world: World, task: Task, others: bool = False, forecast: Forecast | None = None
    ) -> None:
        self.world, self.task = world, task
        self.keys = observation_keys(world, task, others)
        self.others = others
        self.forecast = forecast
        self._felt = len(world.felt) > 0
        self._shape = (world.num_envs, world.num_balloons)
        self._stations = world.wind.stations.astype(np.float32).reshape(-1)
        self._stations_batch = np.broadcast_to(self._stations, (*self._shape, len(self._stations)))
        self._winds_source: np.ndarray | None = None
        self._speed_launch: int | None = None
        self._task_sources: dict[str, np.ndarray] = {}
        self._task_views: dict[str, np.ndarray] = {}
        # one balloon's rows of read-only task entries, (entry, balloon, row): see _row
        self._rows: dict[str, tuple[np.ndarray, tuple[int, int], np.ndarray]] = {}
        self._speed_row: tuple[tuple[int, int, int], np.ndarray] | None = None
        if others:
            count = world.num_balloons
            columns = np.arange(count - 1)[None, :]
            # row i lists every balloon but i, in order
            self._others_index = columns + (columns >= np.arange(count)[:, None])

    def _shown_tables(self) -> np.ndarray:
        """The station winds shown, (E, S) complex: the world's, or the briefing's at each
        environment's step (one array while they stay the same: caches compare by identity)."""
        forecast = self.forecast
        if forecast is None:
            return self.world.tables
        if forecast.varies:
            steps = self.world.steps
            if self._winds_source is None or not np.array_equal(steps, self._forecast_steps):
                self._forecast_steps = steps.copy()
                return forecast.tables(steps)
            return self._winds_source
        if self._winds_source is None:
            return forecast.tables(self.world.steps)
        return self._winds_source

    def _station_winds(self) -> np.ndarray:
        """(E, 2 S) float32, recomputed only when the wind tables shown changed."""
        tables = self._shown_tables()
        if tables is not self._winds_source:
            winds = np.stack([tables.real, tables.imag], axis=-1).astype(np.float32)
            self._winds = winds.reshape(len(winds), -1)
            self._winds_batch = np.broadcast_to(
                self._winds[:, None], (*self._shape, self._winds.shape[1])
            )
            self._winds_source = tables
        return self._winds

    def batch(self) -> dict[str, np.ndarray]:
        """Every balloon's observation, each entry (E, N, size) float32.

        ``position`` (and any changing task state) is a fresh array; the other entries are
        read-only arrays, replaced (never changed in place) when their values change: cheap for
        large batches, and an observation kept from an earlier step keeps its values.
        """
        world = self.world
        values = {"position": world.coords.transpose(1, 2, 0).astype(np.float32)}
        for name, value in self.task.observe(world).items():
            if not value.flags.writeable and value is self._task_sources.get(name):
                values[name] = self._task_views[name]  # the same constant as last time
                continue
            # Read-only values are the task's constants: shared. Writable ones may be the
            # task's own state, which changes: copied.
            flat = value.astype(np.float32, copy=value.flags.writeable).reshape(*self._shape, -1)
            if not value.flags.writeable:  # one view per constant: observers compare by identity
                self._task_sources[name], self._task_views[name] = value, flat
            values[name] = flat
        self._station_winds()
        values["station_positions"] = self._stations_batch
        values["station_winds"] = self._winds_batch
        if world.launches != self._speed_launch:  # the speed changes only at a launch
            speed = world.vertical_speed.astype(np.float32)[..., None]
            speed.flags.writeable = False
            self._speed, self._speed_launch = speed, world.launches
        values["vertical_speed"] = self._speed
        if world.thermal is not None:
            values["envelope"] = envelope_gauges(world)
        if self._felt:  # (k, 3, E, N) → (E, N, 3 k), newest step first
            values["felt_wind"] = world.felt.transpose(2, 3, 0, 1).reshape(*self._shape, -1)
            values["felt_wind"] = values["felt_wind"].astype(np.float32)
        if self.others:
            mine = np.concatenate([world.coords, world.alive[None]], axis=0).astype(np.float32)
            # (4, E, N) → per balloon the others' rows, (E, N, N − 1, 4) → (E, N, 4 (N − 1))
            gathered = mine.transpose(1, 2, 0)[:, self._others_index]
            values["others"] = gathered.reshape(*self._shape, -1)
            if self._felt:
                latest = world.felt[0].transpose(1, 2, 0).astype(np.float32)  # (E, N, 3)
                values["others_felt"] = latest[:, self._others_index].reshape(*self._shape, -1)
        return values

    def flat_batch(self) -> np.ndarray:
        """Every balloon's observation as one vector, (E, N, D) float32, a fresh array."""
        return np.concatenate(list(self.batch().values()), axis=-1, dtype=np.float32)

    def one(self, env: int = 0, balloon: int = 0) -> dict[str, np.ndarray]:
        """The observation of one balloon, every entry a fresh 1-D array."""
        world = self.world
        values = {"position": world.coords[:, env, balloon].astype(np.float32)}
        for name, value in self.task.observe(world).items():
            if value.flags.writeable:  # the task's changing state: a row of its own
                values[name] = value[env, balloon].astype(np.float32).reshape(-1)
            else:
                values[name] = self._row(name, value, env, balloon)
        values["station_positions"] = self._stations.copy()
        values["station_winds"] = self._station_winds()[env].copy()
        speed = self._speed_row
        if speed is None or speed[0] != (world.launches, env, balloon):  # new at a launch
            row = world.vertical_speed[env, balloon : balloon + 1].astype(np.float32)
            speed = self._speed_row = ((world.launches, env, balloon), row)
        values["vertical_speed"] = speed[1].copy()
        if world.thermal is not None:
            values["envelope"] = envelope_gauges(world)[env, balloon]
        if self._felt:
            values["felt_wind"] = world.felt[:, :, env, balloon].astype(np.float32).reshape(-1)
        if self.others:
            batch = self.batch()
            values["others"] = batch["others"][env, balloon]
            if self._felt:
                values["others_felt"] = batch["others_felt"][env, balloon]
        return values

    def _row(self, name: str, value: np.ndarray, env: int, balloon: int) -> np.ndarray:
        """A fresh copy of one balloon's row of the read-only task entry ``name``, computed
        again only when the entry is replaced (compared by identity, as :meth:`batch` does):
        a batch of one observes the task's constants and unchanged state with a copy each."""
        kept = self._rows.get(name)
        if kept is None or kept[0] is not value or kept[1] != (env, balloon):
            row = value[env, balloon].astype(np.float32).reshape(-1)
            kept = self._rows[name] = (value, (env, balloon), row)
        return kept[2].copy()

    def one_flat(self, env: int = 0, balloon: int = 0) -> np.ndarray:
        """The observation of one balloon as one fresh vector, (D,) float32."""
        return np.concatenate(list(self.one(env, balloon).values()), dtype=np.float32)


def envelope_gauges(world: World) -> np.ndarray:
    """What a hot-air pilot reads off the instruments, (E, N, 3) float32: the variometer (cube
    units per step), the envelope's temperature above the ambient air (100 K) and the fuel
    gauge (a fraction of the launch's fuel), clipped to the entry's bounds."""
    thermal = world.thermal
    assert thermal is not None
    site = thermal.site
    ambient, _ = thermal.ambient.at(world.coords[2])
    full = thermal.envelope.fuel_kg
    gauges = np.stack(
        [
            world.speed_ms * (site.step_s / site.depth_m),
            (world.envelope_k - ambient) / 100.0,
            world.fuel_kg / full if full > 0 else np.zeros_like(world.fuel_kg),
        ],
        axis=-1,
    )
    return np.clip(gauges, *ENVELOPE_BOUNDS).astype(np.float32)
