"""The curricula by name: the paper's fixed schedules (the vertical speed of each task,
docs/paper.md §2) and the adaptive one.

Adding a fixed curriculum is one entry in :data:`SCHEDULES`: the training config, the CLI's
help and the reproduction's experiments take the names from here.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

START, GOAL, TASKS = 0.25, 0.025, 10


def _fast() -> list[float]:
    return [START / t for t in range(1, TASKS + 1)]


def _slow() -> list[float]:
    # The fast curriculum's steps, taken in reverse order: small steps first.
    steps = -np.diff(_fast())
    return [START, *(START - np.cumsum(steps[::-1])).tolist()]


#: the fixed curricula: name → the vertical speed per task
SCHEDULES: dict[str, Callable[[], list[float]]] = {
    "fast": _fast,
    "slow": _slow,
    "linear": lambda: np.linspace(START, GOAL, TASKS).tolist(),
    "two_steps": lambda: [START, GOAL],
    "from_scratch": lambda: [GOAL],
}
#: every named curriculum: the fixed ones, and the paper's adaptive curriculum (Algorithm 3)
CURRICULA = (*SCHEDULES, "adaptive")
#: the reverse curriculum along the planner's flight: each task starts the pilot a share of
#: the way along it (the scenario's guide flies that share), from near the goal back to the
#: launch (docs/training.md)
ALONG_PLAN = "along_plan"
#: along_plan's parameter: the share of the planner's flight the guide flies
GUIDE_PARAMETER = "guide.share"
#: along_plan's shares by default: most of the flight flown for the pilot, then less, then none
ALONG_PLAN_SHARES = [0.8, 0.6, 0.4, 0.2, 0.0]
#: the schedules whose tasks are the configuration's own `values`
VALUED = ("custom", ALONG_PLAN)


def fixed_schedule(name: str) -> list[float]:
    """The vertical speed per task of a named fixed curriculum (docs/paper.md §2)."""
    if name not in SCHEDULES:
        raise ValueError(f"unknown fixed curriculum {name!r}; use {listed(list(SCHEDULES))}")
    return SCHEDULES[name]()


def listed(names: list[str], last: str = "or") -> str:
    """``a, b, c or d``."""
    return f"{', '.join(names[:-1])} {last} {names[-1]}" if len(names) > 1 else names[0]
