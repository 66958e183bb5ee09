"""Geometry helpers for tasks: distances between axis-first coordinates and points."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np


def distance(coords: np.ndarray, point: np.ndarray, horizontal: bool = False) -> np.ndarray:
    """Euclidean distance between coordinates (3, ...) and a point broadcastable to them.

    Pass a single point shaped (3, 1, 1) for (3, E, N) coordinates (see :func:`as_point`).
    Summed as (dx² + dy²) + dz², the order of docs/paper.md §1's exhaustive search.
    """
    # New arrays rather than in-place updates: for the small batches of a single environment,
    # numpy's in-place operations cost about twice as much.
    delta = coords[:2] - point[:2] if horizontal else coords - point
    delta = delta * delta
    squared = delta[0] + delta[1]
    if not horizontal:
        squared = squared + delta[2]
    return np.sqrt(squared)


def squared_distance(coords: np.ndarray, point: np.ndarray) -> np.ndarray:
    """The squared Euclidean distance of :func:`distance`, before its square root."""
    delta = coords - point
    delta = delta * delta
    return (delta[0] + delta[1]) + delta[2]


def squared_limit(radius: float) -> float:
    """The largest float s with sqrt(s) < radius: ``squared_distance(...) <= squared_limit(r)``
    says exactly what ``distance(...) < r`` says, without the square root."""
    limit = radius * radius
    while math.sqrt(limit) >= radius:
        limit = math.nextafter(limit, -math.inf)
    while math.sqrt(math.nextafter(limit, math.inf)) < radius:
        limit = math.nextafter(limit, math.inf)
    return limit


def as_point(point: Sequence[float] | np.ndarray) -> np.ndarray:
    """A point (x, y, z) shaped (3, 1, 1), to broadcast against (3, E, N) coordinates."""
    return np.asarray(point, dtype=np.float64).reshape(3, 1, 1)
