"""The benchmark's protocol and its score (docs/benchmark.md has them in words).

Each task is flown on its reference scenario (``task:<id>``). An algorithm trains within a
budget of environment steps (:data:`BUDGET`), then its policy (greedy for a learner) flies
:data:`TEST_EPISODES` test episodes, seeded apart from training. Each test episode is worth
its result's ``result`` reward (:func:`~ballooncomp.task.scoring.result_rewards`: 0 without a
result; for smaller-is-better, ``1 − result / scale``, at least 0; else ``result / scale``), a
number of the task's own result alone; an algorithm's *score* is the mean over its episodes.
The *normalised* score puts the random pilot's score at 0 and the planner's at 1 on the same
task: ``(score − random) / (planner − random)``, undefined where the planner does no better
than random (or cannot fly the task).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ballooncomp.envs.rollout import Flight
from ballooncomp.envs.simulator import Simulator
from ballooncomp.scenario import Scenario, load_scenario
from ballooncomp.scenario.builtin import REFERENCE_PREFIX
from ballooncomp.task.scoring import result_rewards

#: training steps per task and seed, the same for every learner
BUDGET = 300_000
#: test episodes per task, algorithm and seed
TEST_EPISODES = 100
#: the baselines that define the normalised score's 0 and 1
ZERO, ONE = "random", "planner"
#: below this gap between the planner and random, the normalised score is undefined
MIN_GAP = 1e-9


def reference_scenario(task_id: str) -> Scenario:
    """The scenario a task is benchmarked on: its reference scenario."""
    return load_scenario(f"{REFERENCE_PREFIX}{task_id}")


def episode_values(flights: Sequence[Flight], scenario: Scenario) -> np.ndarray:
    """Each test episode's worth, (len(flights),): its result's ``result`` reward, 0 without."""
    task = Simulator(scenario, 1, 1).task
    results = np.array(
        [np.nan if flight.result is None else flight.result for flight in flights], dtype=float
    )
    return result_rewards(results, task.better, task.scale)


def normalised(score: float, zero: float | None, one: float | None) -> float | None:
    """``score`` on the scale where ``zero`` (random) is 0 and ``one`` (the planner) 1; None
    where either is missing or the planner does no better than random."""
    if zero is None or one is None or one - zero < MIN_GAP:
        return None
    return (score - zero) / (one - zero)
