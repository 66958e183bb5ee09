"""Wind fields: where the stations are, what wind each reports, and how a position reads them.

A wind field is split in two so that time-varying and randomised wind stay cheap:

* the *geometry* (station positions and a lookup rule) turns positions into station indices and
  weights. It never changes during a run;
* the *table* holds each station's wind as a complex number ``u + i v`` (cube units per step).
  Schedules blend tables and randomisers rotate and scale them; the geometry is untouched.

Every method works on a whole batch of positions at once: no Python loop over balloons.
"""

from __future__ import annotations

import bisect
import math
from abc import ABC, abstractmethod
from fractions import Fraction
from typing import Literal

import numpy as np

Convention = Literal["math", "meteorological"]


def thresholds(coordinates: np.ndarray) -> np.ndarray:
    """Where "nearest" switches between consecutive sorted coordinates, exactly.

    ``thresholds[i]`` is the largest float that is at least as near coordinates[i] as
    coordinates[i + 1], in real arithmetic. A position p is nearer the upper neighbour exactly
    when ``p > thresholds[i]``; a position exactly on the midpoint is a tie and stays with the
    lower one. Computed with fractions, so float round-off never decides.
    """
    result = []
    for low, high in zip(coordinates[:-1].tolist(), coordinates[1:].tolist(), strict=True):
        middle = (Fraction(low) + Fraction(high)) / 2
        threshold = float(middle)  # the nearest float; step down if it lies above the midpoint
        if Fraction(threshold) > middle:
            threshold = math.nextafter(threshold, -math.inf)
        result.append(threshold)
    return np.array(result, dtype=np.float64)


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


#: up to this many thresholds in all (e.g. a 9 × 9 × 9 grid has 8 + 8 + 8 = 24), a grid's
#: nearest station is found by comparing every coordinate with every threshold of its axis;
#: beyond, by locating the cell first (fewer operations per balloon, more per call).
_COMPARE_ALL_UP_TO = 24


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
    #: winds drawn from per episode: one for a field (a :class:`WindSchedule` may hold more)
    num_members: int = 1

    @property
    def num_stations(self) -> int:
        return len(self.stations)

    def same_geometry(self, other: WindField) -> bool:
        """Whether ``other`` reads its stations the same way (so tables can be swapped or blended)."""
        return (
            type(self) is type(other)
            and self.lookup_mode == other.lookup_mode
            and getattr(self, "power", None) == getattr(other, "power", None)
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
        self._strides = np.array([self.shape[1] * self.shape[2], self.shape[2], 1])
        self._scalar_strides = self._strides.tolist()
        per_axis = [thresholds(axis) for axis in axes]
        self._thresholds = [t.tolist() for t in per_axis]  # for nearest_one
        # All axes' thresholds in one column, with the axis each belongs to and its stride:
        # the flat index is the sum of the strides of the thresholds a position lies above.
        flat = np.concatenate(per_axis) if any(len(t) for t in per_axis) else np.zeros(0)
        self._threshold_column = flat[:, None]
        self._threshold_axis = np.repeat(np.arange(3), [len(t) for t in per_axis])
        self._threshold_weight = self._strides[self._threshold_axis].astype(np.float64)
        # For large grids: the cell (lower neighbour) by index arithmetic, then one threshold.
        self._last_cell = np.maximum(counts - 2, 0)[:, None]
        self._cell_offset = np.cumsum([0] + [max(len(t), 1) for t in per_axis[:-1]])[:, None]
        self._cell_threshold = np.concatenate([t if len(t) else [np.inf] for t in per_axis])

    def lookup(self, coords: np.ndarray) -> tuple[np.ndarray, np.ndarray | None]:
        if self.lookup_mode == "nearest":
            return self.nearest(coords), None
        return self._trilinear(coords)

    def nearest(self, coords: np.ndarray) -> np.ndarray:
        """Flat index of the nearest station for coordinates (3, M); ties to lower coordinates.

        On a regular grid the nearest station (Euclidean, exact arithmetic) is the nearest along
        each axis, and along an axis the nearest is decided by the exact switch-over points of
        :func:`thresholds`. A position exactly between stations takes the lower one: the
        lexicographic rule for ties.
        """
        if len(self._threshold_column) <= _COMPARE_ALL_UP_TO:
            above = coords[self._threshold_axis] > self._threshold_column
            # A float product is exact for these small integers, and faster than an int one.
            return np.dot(self._threshold_weight, above).astype(np.intp)
        cell = (coords * self._cells).astype(np.intp)  # truncation, then clipped
        np.clip(cell, 0, self._last_cell, out=cell)
        cell += coords > self._cell_threshold.take(cell + self._cell_offset)
        return self._strides @ cell

    def nearest_one(self, x: float, y: float, z: float) -> int | None:
        if self.lookup_mode != "nearest":
            return None
        first, second, third = self._thresholds
        stride_x, stride_y, _ = self._scalar_strides
        return (
            bisect.bisect_left(first, x) * stride_x
            + bisect.bisect_left(second, y) * stride_y
            + bisect.bisect_left(third, z)
        )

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

    Lookups: ``nearest`` (exact Euclidean distance; among equidistant stations the lowest
    (x, y, z) wins, as on a grid) and ``idw`` (inverse-distance weighting with exponent ``power``; a position on a station takes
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
        # Stations in lexicographic (x, y, z) order, for the tie rule of the nearest lookup.
        self._order = np.lexsort(self.stations.T[::-1])

    def _squared_distances(self, coords: np.ndarray) -> np.ndarray:
        """(S, M) squared distances, summed as (dx² + dy²) + dz²."""
        delta = coords[None, :, :] - self.stations[:, :, None]  # (S, 3, M)
        squared = delta * delta
        return (squared[:, 0] + squared[:, 1]) + squared[:, 2]

    def lookup(self, coords: np.ndarray) -> tuple[np.ndarray, np.ndarray | None]:
        squared = self._squared_distances(coords)
        if self.lookup_mode == "nearest":
            return self._nearest(coords, squared), None
        on_station = squared == 0.0
        # Weights d^-p, normalised, computed as logs less their maximum: d^-p itself under- or
        # overflows for a large power (every weight 0, or infinite), and 0/0 is NaN.
        with np.errstate(divide="ignore"):
            log_weight = -(self.power / 2) * np.log(squared)
        hit = on_station.any(axis=0)  # on a station: its wind alone
        log_weight[:, hit] = np.where(on_station[:, hit], 0.0, -np.inf)
        log_weight -= log_weight.max(axis=0, keepdims=True)
        weight = np.exp(log_weight)
        weight /= weight.sum(axis=0, keepdims=True)
        index = np.broadcast_to(np.arange(self.num_stations)[:, None], weight.shape)
        return index, weight

    def _nearest(self, coords: np.ndarray, squared: np.ndarray) -> np.ndarray:
        """The nearest station in exact arithmetic; among equidistant ones the lowest (x, y, z).

        Float distances decide unless two stations come within round-off of each other; those
        few positions are settled with exact fractions, as on a grid.
        """
        ranked = squared[self._order]  # stations in lexicographic order, so ties go lowest
        nearest = self._order[ranked.argmin(axis=0)]
        best = ranked.min(axis=0)
        close = np.count_nonzero(ranked <= best * (1 + 1e-12) + 1e-300, axis=0) > 1
        for column in np.flatnonzero(close):
            point = [Fraction(float(c)) for c in coords[:, column]]
            exact = [
                sum(
                    (p - Fraction(float(s))) ** 2
                    for p, s in zip(point, self.stations[i], strict=True)
                )
                for i in self._order
            ]
            nearest[column] = self._order[exact.index(min(exact))]
        return nearest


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
        self._thresholds = thresholds(self.altitudes)
        self._threshold_list = self._thresholds.tolist()
        self.stations = np.column_stack([np.full(count, 0.5), np.full(count, 0.5), self.altitudes])

    def nearest_one(self, x: float, y: float, z: float) -> int | None:
        if self.lookup_mode != "nearest":
            return None
        return bisect.bisect_left(self._threshold_list, z)

    def lookup(self, coords: np.ndarray) -> tuple[np.ndarray, np.ndarray | None]:
        z = coords[2]
        if self.lookup_mode == "nearest":
            # The number of switch-over points z lies strictly above (see thresholds()).
            return np.searchsorted(self._thresholds, z, side="left"), None
        if len(self.altitudes) == 1:
            return np.zeros((1, len(z)), dtype=np.intp), np.ones((1, len(z)))
        upper = np.clip(
            np.searchsorted(self.altitudes, z, side="right"), 1, len(self.altitudes) - 1
        )
        lower = upper - 1
        span = self.altitudes[upper] - self.altitudes[lower]
        frac = np.clip((z - self.altitudes[lower]) / span, 0.0, 1.0)
        return np.stack([lower, upper]), np.stack([1.0 - frac, frac])


def with_table(field: WindField, table: np.ndarray) -> WindField:
    """A copy of ``field`` (same stations and lookup) whose winds are ``table`` (S,) complex
    ``u + i v``: how measured winds, already in cube units, become a field."""
    table = np.asarray(table, dtype=np.complex128).reshape(-1)
    if table.shape != field.table.shape:
        raise ValueError(f"{len(table)} winds for {field.num_stations} stations")
    copy = object.__new__(type(field))
    copy.__dict__.update(field.__dict__)
    copy.table = table
    return copy
