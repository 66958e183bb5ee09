"""Shared fixtures: the reference scenario and small helpers."""

from __future__ import annotations

import matplotlib
import pytest

import ballooncomp

matplotlib.use("Agg")  # tests run without a screen


@pytest.fixture
def paper() -> ballooncomp.Scenario:
    return ballooncomp.load_scenario("paper")
