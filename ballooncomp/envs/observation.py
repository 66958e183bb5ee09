"""The observation shared by every front end: a Dict of float32 arrays per balloon.

Keys, in this order (so that ``FlattenObservation`` gives the paper's vector):

==================  ========  ============  ==============================================
key                 shape     bounds        meaning
==================  ========  ============  ==============================================
position            (3,)      [-1, 2]       the balloon (x, y, z); outside [0, 1] only at
                                            the step that leaves the cube
*task keys*         ...       task's        e.g. ``goal`` (3,) for JDG
station_positions   (S, 3)    [0, 1]        every wind station (a layer: its centre column)
station_winds       (S, 2)    [-1, 1]       every station's wind (u, v), cube units per step
vertical_speed      (1,)      [0, 1]        the balloon's climb/sink per step
==================  ========  ============  ==============================================

On the reference scenario this is 3 + 3 + 36 + 24 + 1 = 67 floats, as in the paper.
"""

from __future__ import annotations

import numpy as np
from gymnasium import spaces

from ballooncomp.envs.simulator import Simulator
from ballooncomp.task import ObservationKey

# Positions can be seen at most one step outside the cube, and a step is at most 1 long (wind
# and vertical speed are both validated to be at most 1 cube unit per step).
POSITION_BOUNDS = (-1.0, 2.0)


def observation_keys(sim: Simulator) -> dict[str, ObservationKey]:
    """Every key of one balloon's observation, in order."""
    stations = sim.world.wind.num_stations
    keys = {"position": ObservationKey((3,), *POSITION_BOUNDS, "the balloon's position")}
    for name, key in sim.task.observation_keys().items():
        if name in ("position", "station_positions", "station_winds", "vertical_speed"):
            raise ValueError(f"task observation key {name!r} clashes with a world key; rename it")
        keys[name] = key
    keys["station_positions"] = ObservationKey((stations, 3), 0.0, 1.0, "station positions")
    keys["station_winds"] = ObservationKey((stations, 2), -1.0, 1.0, "station winds (u, v)")
    keys["vertical_speed"] = ObservationKey((1,), 0.0, 1.0, "vertical speed per step")
    return keys


def balloon_space(sim: Simulator) -> spaces.Dict:
    """The observation space of one balloon (key order kept, not sorted)."""
    return spaces.Dict(
        [
            (name, spaces.Box(key.low, key.high, key.shape, dtype=np.float32))
            for name, key in observation_keys(sim).items()
        ]
    )


class Observer:
    """Builds observations from a simulator's state, for the whole batch or one balloon."""

    def __init__(self, sim: Simulator) -> None:
        self.sim = sim
        self.keys = observation_keys(sim)
        world = sim.world
        self._shape = (world.num_envs, world.num_balloons)
        self._stations = world.wind.stations.astype(np.float32)
        self._stations_batch = np.broadcast_to(
            self._stations, (*self._shape, *self._stations.shape)
        )
        self._winds_source: np.ndarray | None = None
        self._speed_launch: int | None = None

    def __setstate__(self, state: dict) -> None:
        # Unpickled (a resumed run): broadcast views came back as copies; make them views again.
        self.__dict__.update(state)
        self._stations_batch = np.broadcast_to(
            self._stations, (*self._shape, *self._stations.shape)
        )
        self._winds_source = None
        self._speed_launch = None

    def _station_winds(self) -> np.ndarray:
        """(E, S, 2) float32, recomputed only when the world's wind tables changed."""
        tables = self.sim.world.tables
        if tables is not self._winds_source:
            self._winds = self.sim.world.station_winds().astype(np.float32)
            self._winds_batch = np.broadcast_to(
                self._winds[:, None], (*self._shape, *self._winds.shape[1:])
            )
            self._winds_source = tables
        return self._winds

    def batch(self) -> dict[str, np.ndarray]:
        """Every balloon's observation, each entry (E, N, *shape) float32.

        ``position`` (and any task state) is a fresh array; the other entries are read-only
        arrays, replaced (never changed in place) when their values change: cheap for large
        batches, and an observation kept from an earlier step keeps its values.
        """
        world = self.sim.world
        values = {"position": world.coords.transpose(1, 2, 0).astype(np.float32)}
        for name, value in self.sim.task.observe(world).items():
            shape = (*self._shape, *self.keys[name].shape)
            # Read-only values are the task's constants: shared. Writable ones may be the
            # task's own state, which changes: copied.
            value = value.astype(np.float32, copy=value.flags.writeable)
            values[name] = value if value.shape == shape else np.broadcast_to(value, shape)
        self._station_winds()
        values["station_positions"] = self._stations_batch
        values["station_winds"] = self._winds_batch
        if world.launches != self._speed_launch:  # the speed changes only at a launch
            speed = world.vertical_speed.astype(np.float32)[..., None]
            speed.flags.writeable = False
            self._speed, self._speed_launch = speed, world.launches
        values["vertical_speed"] = self._speed
        return values

    def one(self, env: int = 0, balloon: int = 0) -> dict[str, np.ndarray]:
        """The observation of one balloon, every entry a fresh array."""
        world = self.sim.world
        values = {"position": world.coords[:, env, balloon].astype(np.float32)}
        for name, value in self.sim.task.observe(world).items():
            values[name] = value[env, balloon].astype(np.float32)
        values["station_positions"] = self._stations.copy()
        values["station_winds"] = self._station_winds()[env].copy()
        values["vertical_speed"] = world.vertical_speed[env, balloon : balloon + 1].astype(
            np.float32
        )
        return values
