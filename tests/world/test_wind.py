"""Wind fields: nearest-station lookups against brute force, interpolation, conventions."""

from __future__ import annotations

from fractions import Fraction

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ballooncomp.world import GridWind, LayerWind, StationWind, wind_vectors
from ballooncomp.world.wind import thresholds


def brute_force_nearest(stations: np.ndarray, position) -> int:
    """The station at the smallest exact Euclidean distance; among those, the lowest (x, y, z)."""
    point = [Fraction(float(c)) for c in position]
    squared = [
        sum((p - Fraction(float(s))) ** 2 for p, s in zip(point, station, strict=True))
        for station in stations
    ]
    nearest = [i for i, d in enumerate(squared) if d == min(squared)]
    return min(nearest, key=lambda i: tuple(stations[i]))


def grid(shape) -> GridWind:
    return GridWind(shape, np.zeros(shape), np.zeros(shape))


@st.composite
def grid_and_positions(draw, max_stations=6):
    shape = [draw(st.integers(1, 6)) for _ in range(3)]
    shape[draw(st.integers(0, 2))] = draw(st.integers(1, max_stations))  # one axis may be long
    shape = tuple(shape)
    positions = []
    for _ in range(draw(st.integers(1, 8))):
        position = []
        for count in shape:
            kind = draw(st.sampled_from(["any", "midpoint", "beside-midpoint", "station"]))
            if kind == "any" or count == 1:
                value = draw(st.floats(-0.1, 1.1, allow_nan=False))
            else:
                cell = draw(st.integers(0, count - 2))
                low, high = cell / (count - 1), (cell + 1) / (count - 1)
                middle = (low + high) / 2
                if kind == "midpoint":
                    value = middle
                elif kind == "beside-midpoint":
                    value = float(np.nextafter(middle, draw(st.sampled_from([-1.0, 2.0]))))
                else:
                    value = low
            position.append(value)
        positions.append(position)
    return shape, np.array(positions)


@settings(max_examples=150, deadline=None)
@given(grid_and_positions())
def test_grid_nearest_equals_brute_force_including_ties(case):
    shape, positions = case
    wind = grid(shape)
    batched = wind.nearest(np.ascontiguousarray(positions.T))
    for position, index in zip(positions, batched, strict=True):
        expected = brute_force_nearest(wind.stations, position)
        assert index == expected
        assert wind.nearest_one(*position) == expected


def test_exact_midpoint_goes_to_the_lower_station():
    wind = grid((2, 2, 3))
    # (0.5, 0.5, 0.25) is equidistant from 4 x-y columns and from z = 0 and z = 0.5.
    assert wind.nearest(np.array([[0.5], [0.5], [0.25]]))[0] == 0
    assert wind.nearest_one(0.5, 0.5, 0.25) == 0
    # A hair above the z midpoint is nearer to z = 0.5, whatever float round-off would say.
    above = float(np.nextafter(0.25, 1.0))
    assert wind.nearest_one(0.5, 0.5, above) == 1


@st.composite
def layers_and_altitudes(draw):
    altitudes = sorted(
        set(draw(st.lists(st.floats(0, 1, allow_nan=False), min_size=1, max_size=6)))
    )
    probes = draw(st.lists(st.floats(-0.2, 1.2, allow_nan=False), min_size=1, max_size=8))
    if len(altitudes) > 1:
        middle = (altitudes[0] + altitudes[1]) / 2
        probes += [middle, float(np.nextafter(middle, 2.0)), float(np.nextafter(middle, -1.0))]
    return np.array(altitudes), np.array(probes)


@settings(max_examples=200, deadline=None)
@given(layers_and_altitudes())
def test_layer_nearest_equals_brute_force(case):
    altitudes, probes = case
    wind = LayerWind(altitudes, np.zeros(len(altitudes)), np.zeros(len(altitudes)))
    coords = np.vstack([np.full(len(probes), 0.5), np.full(len(probes), 0.5), probes])
    index, weight = wind.lookup(coords)
    assert weight is None
    for z, found in zip(probes, index, strict=True):
        distances = [abs(Fraction(float(z)) - Fraction(float(a))) for a in altitudes]
        expected = distances.index(min(distances))
        assert found == expected
        assert wind.nearest_one(0.5, 0.5, float(z)) == expected


def test_thresholds_are_exact_switch_over_points():
    coordinates = np.array([0.1, 0.7, 0.70000000000000007, 1.0])
    for low, high, threshold in zip(
        coordinates[:-1], coordinates[1:], thresholds(coordinates), strict=True
    ):
        middle = (Fraction(low) + Fraction(high)) / 2
        assert Fraction(threshold) <= middle < Fraction(np.nextafter(threshold, 2.0))


@settings(max_examples=60, deadline=None)
@given(grid_and_positions(max_stations=40))
def test_large_grids_take_the_cell_path_and_agree_with_brute_force(case):
    """Long axes go through the cell path. On a regular grid the exact nearest station is the
    exact nearest along each axis (the small-grid test above checks that in 3-D), so each axis
    is searched by brute force here."""
    shape, positions = case
    wind = grid(shape)
    batched = wind.nearest(np.ascontiguousarray(positions.T))
    strides = (shape[1] * shape[2], shape[2], 1)
    for position, index in zip(positions, batched, strict=True):
        expected = 0
        for value, count, stride in zip(position, shape, strides, strict=True):
            axis = [Fraction(float(c)) for c in np.arange(count) / max(count - 1, 1)]
            gaps = [abs(Fraction(float(value)) - c) for c in axis]
            expected += gaps.index(min(gaps)) * stride  # index() takes the first: the lower
        assert index == expected


@settings(max_examples=150, deadline=None)
@given(
    stations=st.lists(
        st.tuples(*[st.sampled_from([0.0, 0.25, 0.5, 0.75, 1.0, 1 / 3])] * 3),
        min_size=1,
        max_size=8,
        unique=True,
    ),
    positions=st.lists(
        st.tuples(
            *[st.sampled_from([0.0, 0.125, 0.5, 0.625, 1 / 6, float(np.nextafter(0.5, 1))])] * 3
        ),
        min_size=1,
        max_size=6,
    ),
)
def test_station_list_nearest_equals_brute_force_including_ties(stations, positions):
    wind = StationWind(list(reversed(stations)), [0] * len(stations), [0.1] * len(stations))
    index, _ = wind.lookup(np.ascontiguousarray(np.array(positions).T))
    for position, found in zip(positions, index, strict=True):
        assert found == brute_force_nearest(wind.stations, position)


def test_a_station_list_of_the_grid_stations_reads_like_the_grid():
    grid_wind = grid((2, 2, 3))
    listed = StationWind(grid_wind.stations[::-1], [0] * 12, [0.1] * 12)
    rng = np.random.default_rng(0)
    coords = np.round(rng.random((3, 400)) * 4) / 4  # many exact midpoints and ties
    expected = grid_wind.stations[grid_wind.nearest(coords)]
    assert np.array_equal(listed.stations[listed.lookup(coords)[0]], expected)


def test_station_list_nearest_takes_the_first_of_equidistant_stations():
    stations = StationWind(
        [[0.2, 0.5, 0.5], [0.8, 0.5, 0.5], [0.5, 0.5, 0.9]], [0, 90, 180], [0.1, 0.2, 0.3]
    )
    index, weight = stations.lookup(np.array([[0.5, 0.79], [0.5, 0.5], [0.5, 0.5]]))
    assert weight is None
    assert index.tolist() == [0, 1]


def test_idw_takes_a_station_wind_on_the_station_and_averages_between():
    stations = StationWind([[0.0, 0.5, 0.5], [1.0, 0.5, 0.5]], [0, 0], [0.1, 0.3], lookup="idw")
    velocity = stations.velocity(np.array([[0.0, 0.5, 0.5], [0.5, 0.5, 0.5], [0.25, 0.5, 0.5]]))
    assert velocity[0] == pytest.approx([0.1, 0.0])
    assert velocity[1] == pytest.approx([0.2, 0.0])  # equidistant: the plain mean
    # Weights 1/d²: 1/0.0625 and 1/0.5625, i.e. 9:1.
    assert velocity[2] == pytest.approx([(9 * 0.1 + 0.3) / 10, 0.0])


def test_trilinear_matches_stations_and_is_linear_between():
    shape = (2, 2, 3)
    speed = np.zeros(shape)
    speed[1, :, :] = 0.1  # u grows linearly along x
    wind = GridWind(shape, np.zeros(shape), speed, lookup="linear")
    at = wind.velocity(np.array([[0.0, 0.3, 0.2], [1.0, 0.3, 0.2], [0.25, 0.7, 0.9]]))
    assert at[:, 0] == pytest.approx([0.0, 0.1, 0.025])
    _index, weight = wind.lookup(np.random.default_rng(0).random((3, 50)))
    assert np.allclose(weight.sum(axis=0), 1.0)


def test_layers_linear_interpolates_in_altitude_and_holds_outside():
    wind = LayerWind([0.2, 0.6], [0, 0], [0.1, 0.3], lookup="linear")
    velocity = wind.velocity(np.array([[0.5, 0.5, 0.0], [0.5, 0.5, 0.4], [0.5, 0.5, 1.0]]))
    assert velocity[:, 0] == pytest.approx([0.1, 0.2, 0.3])


@pytest.mark.parametrize(
    ("convention", "direction", "expected"),
    [
        ("math", 0, (1, 0)),  # towards +x: a west wind
        ("math", 90, (0, 1)),
        ("math", 180, (-1, 0)),
        ("meteorological", 0, (0, -1)),  # from the north, blowing south
        ("meteorological", 90, (-1, 0)),  # from the east, blowing west
        ("meteorological", 270, (1, 0)),
    ],
)
def test_direction_conventions(convention, direction, expected):
    wind = wind_vectors(np.array([direction]), np.array([2.0]), convention)[0]
    assert (wind.real, wind.imag) == pytest.approx((2 * expected[0], 2 * expected[1]), abs=1e-12)


def test_paper_grid_stations_are_evenly_spaced_with_both_ends():
    wind = grid((2, 2, 3))
    assert sorted(set(wind.stations[:, 2])) == [0.0, 0.5, 1.0]
    assert sorted(set(wind.stations[:, 0])) == [0.0, 1.0]
    # Ordered [ix][iy][iz], x slowest.
    assert wind.stations[:4].tolist() == [[0, 0, 0], [0, 0, 0.5], [0, 0, 1], [0, 1, 0]]
