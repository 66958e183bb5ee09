"""The distance helpers tasks share."""

from __future__ import annotations

import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from ballooncomp.task import as_point, distance, squared_distance, squared_limit


@settings(max_examples=300, deadline=None)
@given(radius=st.floats(1e-6, 2.0), offset=st.integers(-4, 4))
def test_squared_limit_says_exactly_what_the_distance_says(radius, offset):
    limit = squared_limit(radius)
    squared = limit
    for _ in range(abs(offset)):
        squared = math.nextafter(squared, math.inf if offset > 0 else -math.inf)
    assert (math.sqrt(squared) < radius) == (squared <= limit)


def test_distances_of_a_batch():
    coords = np.array([[[0.4, 0.7]], [[0.5, 0.1]], [[0.0, 0.2]]])  # (3, E=1, N=2)
    goal = as_point([0.4, 0.5, 0.0])
    assert distance(coords, goal)[0].tolist() == [0.0, math.sqrt((0.3**2 + 0.4**2) + 0.2**2)]
    assert np.sqrt(squared_distance(coords, goal)).tolist() == distance(coords, goal).tolist()
    assert distance(coords, goal, horizontal=True)[0, 1] == 0.5
