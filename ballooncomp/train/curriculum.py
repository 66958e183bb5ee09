"""Curricula: the paper's fixed schedules and its adaptive curriculum (Algorithm 3).

A curriculum is a sequence of tasks, each the final scenario with one parameter changed (by
default the vertical speed: a faster balloon reaches the upper wind and the goal in fewer
steps, so rewards come sooner). This module holds the schedules and the adaptive choice; the
runner (:mod:`ballooncomp.train.runner`) trains, tests and moves on.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from ballooncomp.scenario import Scenario, load_scenario
from ballooncomp.train.config import AdaptiveConfig, CurriculumConfig
from ballooncomp.train.schedules import VALUED, fixed_schedule


def schedule_values(config: CurriculumConfig) -> list[Any]:
    """The parameter's value per task, for a fixed (or custom) curriculum."""
    if config.schedule in VALUED:
        return list(config.values or [])
    return fixed_schedule(config.schedule)


def task_scenario(final: Scenario, parameter: str, value: Any) -> Scenario:
    """The final scenario with ``parameter`` (a dotted path) set to ``value``."""
    return load_scenario(final, **{parameter: value})


def interpolate(goal: Any, current: Any, fraction: float) -> Any:
    """goal + fraction · (current − goal), for numbers and points alike."""
    if isinstance(goal, (int, float)):
        return goal + fraction * (current - goal)
    return (
        np.asarray(goal, float) + fraction * (np.asarray(current, float) - np.asarray(goal, float))
    ).tolist()


def near_goal(value: Any, goal: Any, snap: float) -> bool:
    """The paper's snap: a sample within ``snap`` × the goal (1.01: 1 %) becomes the goal."""
    distance = float(np.linalg.norm(np.asarray(value, float) - np.asarray(goal, float)))
    return distance <= (snap - 1.0) * float(np.linalg.norm(np.asarray(goal, float)))


def draw_candidates(config: AdaptiveConfig, current: Any, rng: np.random.Generator) -> list[Any]:
    """``samples`` tasks drawn uniformly between the goal and the current task; near-goal ones snap."""
    fractions = rng.uniform(0.0, 1.0, size=config.samples)
    candidates = [interpolate(config.goal, current, float(f)) for f in fractions]
    return [config.goal if near_goal(c, config.goal, config.snap) else c for c in candidates]


def choose_candidate(
    candidates: Sequence[Any], rewards: Sequence[float], config: AdaptiveConfig
) -> int:
    """Index of the chosen candidate: the one nearest the goal whose test reward R satisfies
    R_min ≤ R < R_max; if none does, the one with the highest R (the first among equals)."""
    distances = [
        float(np.linalg.norm(np.asarray(c, float) - np.asarray(config.goal, float)))
        for c in candidates
    ]
    in_band = [i for i, r in enumerate(rewards) if config.reward_min <= r < config.reward_max]
    if in_band:
        return min(in_band, key=lambda i: (distances[i], i))
    return int(np.argmax(rewards))
