"""Wind fields: where the stations are, what wind each reports, and how a position reads them.

A wind field is split in two so that time-varying and randomised wind stay cheap:

* the *geometry* (station positions and a lookup rule) turns positions into station indices and
  weights. It never changes during a run;
* the *table* holds each station's wind as a complex number ``u + i v`` (cube units per step).
  Schedules blend tables and randomisers rotate and scale them; the geometry is untouched.

Every method works on a whole batch of positions at once: no Python loop over balloons.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import Literal

import numpy as np

Convention = Literal["math", "meteorological"]


def midpoints(coordinates: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Exact midpoints of consecutive sorted coordinates, as ``2·m = sum + error``.

    ``sum`` is the float sum of the two neighbours and ``error`` its exact rounding error
    (Knuth's TwoSum), so "is p nearer the upper neighbour?" is decided exactly, in real
    arithmetic, by ``(2p - sum) > error``: near the midpoint 2p - sum is exact (Sterbenz), far
    from it the sign cannot be wrong. A single coordinate has no midpoint: (inf, 0) means
    "never go up".
    """
    if len(coordinates) < 2:
        return np.array([np.inf]), np.zeros(1)
    low, high = coordinates[:-1], coordinates[1:]
    total = low + high
    virtual = total - low
    error = (low - (total - virtual)) + (high - virtual)
    return total, error


def wind_vectors(
    direction_deg: np.ndarray, speed: np.ndarray, convention: Convention = "math"
) -> np.ndarray:
    """Station winds as complex ``u + i v`` from directions (degrees) and speeds.

    ``math``: the direction the wind blows towards, counter-clockwise from +x (0° pushes to +x).
    ``meteorological``: the direction the wind comes from, clockwise from north (+y).
    """
    theta = np.deg2rad(np.asarray(direction_deg, dtype=np.float64))
    speed = np.asarray(speed, dtype=np.float64)
    if convention == "math":
        u, v = speed * np.cos(theta), speed * np.sin(theta)
    elif convention == "meteorological":
        u, v = -speed * np.sin(theta), -speed * np.cos(theta)
    else:
        raise ValueError(f"convention must be 'math' or 'meteorological', got {convention!r}")
    return u + 1j * v


class WindField(ABC):
    """Station geometry, a default wind table, and the lookup that reads the table.

    Subclasses implement :meth:`lookup`; :meth:`velocity` combines it with a table.
    """

    #: station positions, shape (S, 3), in the order of the wind table
    stations: np.ndarray
    #: station winds ``u + i v``, shape (S,)
    table: np.ndarray
    #: the lookup rule's name, e.g. ``"nearest"``
    lookup_mode: str

    @property
    def num_stations(self) -> int:
        return len(self.stations)

    @property
    def station_winds(self) -> np.ndarray:
        """The default table as real (u, v) pairs, shape (S, 2)."""
        return np.stack([self.table.real, self.table.imag], axis=-1)

    def same_geometry(self, other: WindField) -> bool:
        """Whether ``other`` reads its stations the same way (so tables can be swapped or blended)."""
        return (
            type(self) is type(other)
            and self.lookup_mode == other.lookup_mode
            and self.stations.shape == other.stations.shape
            and bool(np.array_equal(self.stations, other.stations))
        )

    def nearest_one(self, x: float, y: float, z: float) -> int | None:
        """The station index for one position, when the lookup reads a single station.

        A scalar shortcut for a batch of one, where numpy's per-call overhead would dominate;
        it must return what :meth:`lookup` returns (the tests hold both to it). ``None`` means
        there is no shortcut and the batched lookup is used.
        """
        return None

    @abstractmethod
    def lookup(self, coords: np.ndarray) -> tuple[np.ndarray, np.ndarray | None]:
        """Station indices and weights for M positions given as coordinates (3, M).

        Returns ``(index, weight)``: ``index`` is (M,) for single-station lookups (``weight`` is
        then ``None``) or (K, M) with ``weight`` (K, M) summing to 1 over K.
        """

    def velocity(self, positions: np.ndarray, table: np.ndarray | None = None) -> np.ndarray:
        """Horizontal wind (u, v) at positions (..., 3), shape (..., 2)."""
        positions = np.asarray(positions, dtype=np.float64)
        coords = np.ascontiguousarray(positions.reshape(-1, 3).T)
        index, weight = self.lookup(coords)
        table = self.table if table is None else table
        wind = table[index] if weight is None else (table[index] * weight).sum(axis=0)
        out = np.stack([wind.real, wind.imag], axis=-1)
        return out.reshape(*positions.shape[:-1], 2)


def grid_coordinates(count: int) -> np.ndarray:
    """Station coordinates along one grid axis: ``count`` points evenly spaced on [0, 1].

    Computed as i / (count - 1) so that both ends are exact; one station sits at 0.
    """
    if count == 1:
        return np.zeros(1)
    return np.arange(count) / (count - 1)


class GridWind(WindField):
    """A regular grid of stations, ``shape`` per axis, evenly spaced on [0, 1] with both ends.

    Arrays are indexed ``[ix][iy][iz]``; stations are ordered the same way (x slowest), which is
    also the lexicographic order used to break ties between equidistant stations.

    Lookups: ``nearest`` (the paper's: the wind of the nearest station, lower coordinates win
    ties, found by index arithmetic) and ``linear`` (trilinear between the 8 surrounding stations).
    """

    def __init__(
        self,
        shape: tuple[int, int, int],
        direction_deg: np.ndarray,
        speed: np.ndarray,
        convention: Convention = "math",
        lookup: Literal["nearest", "linear"] = "nearest",
    ) -> None:
        self.shape = tuple(int(n) for n in shape)
        direction_deg = np.asarray(direction_deg, dtype=np.float64)
        speed = np.asarray(speed, dtype=np.float64)
        for name, values in (("direction_deg", direction_deg), ("speed", speed)):
            if values.shape != self.shape:
                raise ValueError(f"{name} has shape {values.shape}, expected {self.shape}")
        if lookup not in ("nearest", "linear"):
            raise ValueError(f"grid lookup must be 'nearest' or 'linear', got {lookup!r}")
        self.lookup_mode = lookup
        self.table = wind_vectors(direction_deg, speed, convention).reshape(-1)
        axes = [grid_coordinates(n) for n in self.shape]
        mesh = np.meshgrid(*axes, indexing="ij")
        self.stations = np.stack([m.reshape(-1) for m in mesh], axis=-1)
        counts = np.array(self.shape)
        # Per-axis constants shaped (3, 1) so that they broadcast along the batch.
        self._cells = np.maximum(counts - 1, 1).astype(np.float64)[:, None]  # cells per axis
        self._last = (counts - 1).astype(np.float64)[:, None]  # highest index per axis
        self._last_cell = np.maximum(counts - 2, 0)[:, None]  # highest lower-neighbour index
        self._strides = np.array([self.shape[1] * self.shape[2], self.shape[2], 1])
        # The midpoints of all three axes in one flat array; _cell_offset selects an axis.
        sums, errors = zip(*(midpoints(axis) for axis in axes), strict=True)
        self._mid_sum, self._mid_error = np.concatenate(sums), np.concatenate(errors)
        self._cell_offset = np.cumsum([0] + [len(x) for x in sums[:-1]])[:, None]
        self._axes = axes
        self._scalar = [
            (float(cells), int(last_cell), int(stride), total.tolist(), error.tolist())
            for cells, last_cell, stride, total, error in zip(
                self._cells[:, 0],
                self._last_cell[:, 0],
                self._strides,
                sums,
                errors,
                strict=True,
            )
        ]

    def lookup(self, coords: np.ndarray) -> tuple[np.ndarray, np.ndarray | None]:
        if self.lookup_mode == "nearest":
            return self.nearest(coords), None
        return self._trilinear(coords)

    def nearest(self, coords: np.ndarray) -> np.ndarray:
        """Flat index of the nearest station for coordinates (3, M); ties to lower coordinates.

        On a regular grid the nearest station (Euclidean, exact arithmetic) is the nearest along
        each axis: find the cell by index arithmetic, then compare with the cell's midpoint
        exactly (see :func:`midpoints`). A position exactly on a midpoint is a tie and takes the
        lower station, which is the lexicographic rule.
        """
        cell = (coords * self._cells).astype(np.intp)  # truncation; clipped just below
        np.maximum(cell, 0, out=cell)
        np.minimum(cell, self._last_cell, out=cell)
        key = cell + self._cell_offset
        cell += (coords + coords - self._mid_sum.take(key)) > self._mid_error.take(key)
        return self._strides @ cell

    def nearest_one(self, x: float, y: float, z: float) -> int | None:
        if self.lookup_mode != "nearest":
            return None
        flat = 0
        for value, (cells, last_cell, stride, total, error) in zip(
            (x, y, z), self._scalar, strict=True
        ):
            cell = min(max(int(value * cells), 0), last_cell)
            if value + value - total[cell] > error[cell]:
                cell += 1
            flat += cell * stride
        return flat

    def _trilinear(self, coords: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        scaled = np.clip(coords, 0.0, 1.0) * self._cells
        low = np.minimum(np.floor(scaled), np.maximum(self._last - 1, 0))
        frac = np.where(self._last > 0, scaled - low, 0.0)
        indices, weights = [], []
        for corner in range(8):
            bits = np.array([(corner >> 2) & 1, (corner >> 1) & 1, corner & 1])[:, None]
            index = np.minimum(low + bits, self._last)
            weight = np.prod(np.where(bits, frac, 1.0 - frac), axis=0)
            indices.append((self._strides @ index).astype(np.intp))
            weights.append(weight)
        return np.stack(indices), np.stack(weights)


class StationWind(WindField):
    """An explicit list of stations anywhere in the cube.

    Lookups: ``nearest`` (brute force over all stations, the first station wins a tie) and
    ``idw`` (inverse-distance weighting with exponent ``power``; a position on a station takes
    that station's wind).
    """

    def __init__(
        self,
        positions: np.ndarray,
        direction_deg: np.ndarray,
        speed: np.ndarray,
        convention: Convention = "math",
        lookup: Literal["nearest", "idw"] = "nearest",
        power: float = 2.0,
    ) -> None:
        self.stations = np.asarray(positions, dtype=np.float64).reshape(-1, 3)
        if lookup not in ("nearest", "idw"):
            raise ValueError(f"station lookup must be 'nearest' or 'idw', got {lookup!r}")
        self.lookup_mode = lookup
        self.power = float(power)
        self.table = wind_vectors(direction_deg, speed, convention).reshape(-1)
        if len(self.table) != len(self.stations):
            raise ValueError(f"{len(self.stations)} station positions but {len(self.table)} winds")

    def _squared_distances(self, coords: np.ndarray) -> np.ndarray:
        """(S, M) squared distances, summed as (dx² + dy²) + dz²."""
        delta = coords[None, :, :] - self.stations[:, :, None]  # (S, 3, M)
        squared = delta * delta
        return (squared[:, 0] + squared[:, 1]) + squared[:, 2]

    def lookup(self, coords: np.ndarray) -> tuple[np.ndarray, np.ndarray | None]:
        squared = self._squared_distances(coords)
        if self.lookup_mode == "nearest":
            return squared.argmin(axis=0), None
        on_station = squared == 0.0
        with np.errstate(divide="ignore"):
            weight = np.where(on_station, 0.0, squared ** (-self.power / 2))
        hit = on_station.any(axis=0)
        weight[:, hit] = on_station[:, hit]
        weight /= weight.sum(axis=0, keepdims=True)
        index = np.broadcast_to(np.arange(self.num_stations)[:, None], weight.shape)
        return index, weight


class LayerWind(WindField):
    """Horizontally uniform layers, as a wind briefing gives them: one wind per altitude.

    For observation each layer is reported as a station at the centre column (0.5, 0.5, z).
    Lookups: ``nearest`` layer by altitude (exact; the lower wins a tie) and ``linear`` in altitude
    (constant below the lowest and above the highest layer).
    """

    def __init__(
        self,
        altitudes: np.ndarray,
        direction_deg: np.ndarray,
        speed: np.ndarray,
        convention: Convention = "math",
        lookup: Literal["nearest", "linear"] = "nearest",
    ) -> None:
        self.altitudes = np.asarray(altitudes, dtype=np.float64).reshape(-1)
        if np.any(np.diff(self.altitudes) <= 0):
            raise ValueError(f"layer altitudes must increase strictly, got {self.altitudes}")
        if lookup not in ("nearest", "linear"):
            raise ValueError(f"layer lookup must be 'nearest' or 'linear', got {lookup!r}")
        self.lookup_mode = lookup
        self.table = wind_vectors(direction_deg, speed, convention).reshape(-1)
        if len(self.table) != len(self.altitudes):
            raise ValueError(f"{len(self.altitudes)} altitudes but {len(self.table)} winds")
        count = len(self.altitudes)
        self._mid_sum, self._mid_error = midpoints(self.altitudes)
        self._scalar = (self._mid_sum.tolist(), self._mid_error.tolist())
        self.stations = np.column_stack([np.full(count, 0.5), np.full(count, 0.5), self.altitudes])

    def nearest_one(self, x: float, y: float, z: float) -> int | None:
        if self.lookup_mode != "nearest":
            return None
        total, error = self._scalar
        # The layers above z's lower neighbour are those whose lower midpoint z passes.
        layer = 0
        while layer < len(total) and z + z - total[layer] > error[layer]:
            layer += 1
        return layer

    def lookup(self, coords: np.ndarray) -> tuple[np.ndarray, np.ndarray | None]:
        z = coords[2]
        if self.lookup_mode == "nearest":
            # Count the midpoints z lies strictly above (exactly: see midpoints()).
            above = (z[None, :] + z[None, :] - self._mid_sum[:, None]) > self._mid_error[:, None]
            return above.sum(axis=0), None
        if len(self.altitudes) == 1:
            return np.zeros((1, len(z)), dtype=np.intp), np.ones((1, len(z)))
        upper = np.clip(
            np.searchsorted(self.altitudes, z, side="right"), 1, len(self.altitudes) - 1
        )
        lower = upper - 1
        span = self.altitudes[upper] - self.altitudes[lower]
        frac = np.clip((z - self.altitudes[lower]) / span, 0.0, 1.0)
        return np.stack([lower, upper]), np.stack([1.0 - frac, frac])
