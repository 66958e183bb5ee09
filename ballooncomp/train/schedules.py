"""The paper's fixed curricula: the vertical speed of each task (docs/paper.md §2)."""

from __future__ import annotations

import numpy as np

START, GOAL, TASKS = 0.25, 0.025, 10


def fixed_schedule(name: str) -> list[float]:
    """The vertical speed per task of a named fixed curriculum (docs/paper.md §2)."""
    fast = [START / t for t in range(1, TASKS + 1)]
    if name == "fast":
        return fast
    if name == "slow":
        # The fast curriculum's steps, taken in reverse order: small steps first.
        steps = -np.diff(fast)
        return [START, *(START - np.cumsum(steps[::-1])).tolist()]
    if name == "linear":
        return np.linspace(START, GOAL, TASKS).tolist()
    if name == "two_steps":
        return [START, GOAL]
    if name == "from_scratch":
        return [GOAL]
    raise ValueError(
        f"unknown fixed curriculum {name!r}; use fast, slow, linear, two_steps or from_scratch"
    )
